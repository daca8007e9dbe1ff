"""A meshcat window that needs no server: it keeps the scene and writes it as one HTML page.

``meshcat.Visualizer(window=...)`` sends every drawing command to its window.
The usual window forwards them to a local server process; this one stores them
in meshcat's own scene tree, exactly as that server does, and turns the tree
into the same self-contained page meshcat's ``static_html()`` produces: the
viewer's JavaScript inline, the commands as embedded ``data:`` blobs, no network
access when the page is opened, and no process left running.
"""

from __future__ import annotations

from pathlib import Path

import meshcat
import numpy as np
import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk
from meshcat.servers.zmqserver import create_command

VIEWER_JS = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
  body {{ margin: 0; font-family: sans-serif; }}
  #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
  #caption {{ position: absolute; left: 12px; bottom: 12px; max-width: 60vw; padding: 6px 10px;
             background: rgba(255, 255, 255, 0.85); border-radius: 4px; font-size: 13px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="caption">{caption}</div>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{commands}
</script>
</body>
</html>
"""


_UINT16 = 20
"""msgpack extension type of a Uint16Array in meshcat's viewer (a Uint32Array is 22)."""


def _small_indices(command: dict) -> None:
    """Store the triangle indices of every mesh with fewer than 65536 vertices as 16-bit numbers.

    meshcat packs indices as 32-bit numbers; three.js draws 16-bit ones alike,
    and they take half the bytes.
    """
    for geometry in command.get("object", {}).get("geometries", []):
        data = geometry.get("data") if isinstance(geometry, dict) else None
        index = data.get("index") if isinstance(data, dict) else None  # a mesh file's is text
        if not isinstance(index, dict) or index.get("type") != "Uint32Array":
            continue
        values = np.frombuffer(index["array"].data, dtype=np.uint32)
        if values.size and values.max() < 2**16:
            index["type"] = "Uint16Array"
            index["array"] = umsgpack.Ext(_UINT16, values.astype(np.uint16).tobytes())


class RecordingWindow:
    """Stands in for meshcat's ViewerWindow: records the scene instead of serving it."""

    def __init__(self) -> None:
        self.tree = SceneTree()
        self.web_url = None

    def send(self, command) -> None:
        """Record a meshcat command in the scene tree, as meshcat's server does."""
        data = command.lower()
        kind = data["type"]
        if kind == "set_object":
            _small_indices(data)
        path = [p for p in data["path"].split("/") if p]
        # key frames in single precision (as meshcat's viewer keeps them): half the bytes
        precision = "single" if kind == "set_animation" else "double"
        blob = umsgpack.packb(data, force_float_precision=precision)
        if kind == "set_object":
            node = find_node(self.tree, path)
            node.object = blob
            node.properties = []
        elif kind == "set_transform":
            find_node(self.tree, path).transform = blob
        elif kind == "set_property":
            find_node(self.tree, path).properties.append(blob)
        elif kind == "set_animation":
            find_node(self.tree, path).animation = blob
        elif kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()

    def commands(self) -> str:
        """The recorded scene as the page's JavaScript drawing commands."""
        parts = []
        for node in walk(self.tree):
            if node.object is not None:
                parts.append(create_command(node.object))
            parts.extend(create_command(p) for p in node.properties)
            if node.transform is not None:
                parts.append(create_command(node.transform))
            if node.animation is not None:
                parts.append(create_command(node.animation))
        return "".join(parts)

    def get_scene(self, title: str = "pinik", caption: str = "") -> str:
        """The recorded scene as one self-contained HTML page."""
        return _PAGE.format(
            title=title, caption=caption, viewer_js=VIEWER_JS.read_text(), commands=self.commands()
        )

    # the live window's other calls have no meaning without a browser attached
    def open(self):
        """Nothing to open: a recorded scene is looked at through its exported page."""
        return self

    def wait(self) -> str:
        """No browser to wait for."""
        return "ok"

    def get_image(self):
        """Not available: there is no browser to capture from."""
        raise RuntimeError("a recorded scene has no browser to capture an image from")
