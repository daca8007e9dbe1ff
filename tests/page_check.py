"""Reading exported meshcat pages in the tests: their commands, their links, their pixels.

A page records every meshcat command as base64 msgpack; :func:`commands` decodes
them so a test can count the objects drawn and read their data. Chromium
(Debian's, headless) renders a page for :func:`changed_pixels`; the browser tests
are skipped without it unless ``PINIK_REQUIRE_BROWSER`` is set (``.ci/run`` sets it).
"""

from __future__ import annotations

import base64
import os
import re

import numpy as np
import pytest
import umsgpack
from PIL import Image

from pinik.viz import Scene, chromium, render_png

needs_browser = pytest.mark.skipif(
    chromium() is None and not os.environ.get("PINIK_REQUIRE_BROWSER"),
    reason="Chromium is not installed (.ci/run installs it; PINIK_REQUIRE_BROWSER=1 requires it)",
)
BLOB = re.compile(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"')


def commands(page: str) -> list[dict]:
    """The meshcat commands embedded in an exported page, decoded from base64 msgpack."""
    return [umsgpack.unpackb(base64.b64decode(b)) for b in BLOB.findall(page)]


def objects(cmds: list[dict], prefix: str) -> dict[str, dict]:
    """The ``set_object`` commands whose node path starts with ``prefix``, by path."""
    return {
        c["path"]: c for c in cmds if c["type"] == "set_object" and c["path"].startswith(prefix)
    }


def ghosts(cmds: list[dict], path: str = "/meshcat/solutions") -> dict[str, list[dict]]:
    """The ghosts of :meth:`pinik.viz.Scene.add_ghosts` at ``path``: ghost name -> its meshes.

    Each mesh is a three.js JSON child (``name``, ``geometry`` and ``material``
    uuids, ``matrix``) with its ``material`` resolved to the material's JSON.
    Empty when the page has no ghosts there.
    """
    found = objects(cmds, path).get(path)
    if found is None:
        return {}
    tree = found["object"]
    materials = {m["uuid"]: m for m in tree["materials"]}
    return {
        ghost["name"]: [{**m, "material": materials[m["material"]]} for m in ghost["children"]]
        for ghost in tree["object"]["children"]
    }


def offline(page: str) -> bool:
    """No network URL is fetched or linked by the page."""
    return not re.search(r'(src|href)\s*=\s*["\']?(https?:)?//', page) and not re.search(
        r'fetch\(\s*["\']https?:', page
    )


def changed_pixels(page, folder, size=(1000, 700)) -> np.ndarray:
    """Where a Chromium screenshot of ``page`` differs from one of an empty scene (h × w bools)."""
    assert chromium() is not None, "PINIK_REQUIRE_BROWSER is set but Chromium is missing"
    empty = Scene().export_html(folder / "empty.html")
    a, b = (
        np.asarray(Image.open(render_png(p, folder / f"{k}.png", size=size)).convert("RGB"))
        for k, p in enumerate((empty, page))
    )
    return np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > 30
