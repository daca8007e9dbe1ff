"""meshcat scenes of pinik's results: robots, hands, objects, data sets, tunnels, animations.

A :class:`Scene` draws into meshcat. By default it records offline
(:class:`pinik.viz.recorder.RecordingWindow`) and :meth:`Scene.export_html` writes one
self-contained page that works without network or server; ``Scene(live=True)``
starts meshcat's server for a live viewer at a desk (:meth:`Scene.open`).
Robot geometry is drawn by Pinocchio's own ``MeshcatVisualizer``, meshes
thinned on a grid (:func:`thin_visuals`, :data:`SOLID_CELL`) so that a page stays
small and quick to draw; many translucent copies of a robot are drawn at once by
:meth:`Scene.add_ghosts`, which sends each mesh once; a
:class:`pinik.World`'s obstacles by :meth:`Scene.add_world` (nodes
``world/<name>``). With ``show_collisions=True`` the links of a robot whose
collision shapes are in contact (:meth:`pinik.Robot.collisions`, margin 0) are
drawn red, and get their own colour back once they are free. Visualisation
only reads results; nothing here changes them.
"""

from __future__ import annotations

import contextlib
import html
import io
import uuid
from pathlib import Path
from typing import TYPE_CHECKING

import meshcat
import meshcat.animation
import meshcat.geometry as g
import meshcat.transformations as tf
import numpy as np
import pinocchio as pin
import umsgpack
from pinocchio.visualize import MeshcatVisualizer
from pinocchio.visualize.meshcat_visualizer import (
    applyScalingOnHomegeneousTransform,
    loadMesh,
    loadPrimitive,
)

from pinik.collision.placement import as_placement
from pinik.collision.shapes import Solid
from pinik.collision.world import OBSTACLE_COLOR, World
from pinik.core.errors import InvalidArgumentError
from pinik.viz.recorder import RecordingWindow

if TYPE_CHECKING:
    from pinik.model.robot import Robot

ORANGE = (0.95, 0.45, 0.1, 1.0)
PALETTE = [
    (0.2, 0.45, 0.85, 0.55),
    (0.85, 0.2, 0.25, 0.55),
    (0.2, 0.7, 0.35, 0.55),
    (0.6, 0.3, 0.8, 0.55),
    (0.9, 0.75, 0.1, 0.55),
    (0.1, 0.7, 0.75, 0.55),
]
LIFT_COLOR = 0xD62728  # lifted objects' trajectories (red, as in the paper's Fig. 4)
PUSH_COLOR = 0x2CA02C  # pushed objects' trajectories (green)
PLACE_COLOR = 0x1F77B4
TABLE_COLOR = 0xC8B49A
CONTACT_COLOR = (0.9, 0.05, 0.05, 1.0)
"""RGBA of a link whose collision shapes are in contact (``show_collisions=True``)."""


def _hex(rgba) -> int:
    r, gg, b = (int(round(255 * c)) for c in rgba[:3])
    return (r << 16) | (gg << 8) | b


def _material(color, opacity: float = 1.0):
    color = _hex(color) if isinstance(color, (tuple, list, np.ndarray)) else int(color)
    return g.MeshLambertMaterial(color=color, opacity=opacity, transparent=opacity < 1.0)


def _matrix(placement) -> np.ndarray:
    if isinstance(placement, pin.SE3):
        return placement.homogeneous
    M = np.eye(4)
    M[:3, 3] = placement
    return M


def _is_dae(obj: pin.GeometryObject) -> bool:
    """A visual loaded from a DAE file (a group of meshes with their own materials)."""
    return Path(obj.meshPath).suffix.lower() == ".dae"


SOLID_CELL = 0.003
"""Grid [m] a page's solid robot's meshes are thinned on (:func:`thin_visuals`)."""
GHOST_CELL = 0.004
"""Grid [m] the ghosts' meshes are thinned on (they are translucent: detail does not show)."""


def _tag(element) -> str:
    return str(element.tag).rsplit("}", 1)[-1]


def _area(tris, ids: dict) -> float:
    """The area of a DAE ``<triangles>`` element in the file's units (0 if it cannot be read)."""
    inputs = [e for e in tris if _tag(e) == "input"]
    vertex = next((e for e in inputs if e.get("semantic") == "VERTEX"), None)
    p = next((e for e in tris if _tag(e) == "p"), None)
    if vertex is None or p is None or not p.text:
        return 0.0
    vertices = ids.get(str(vertex.get("source", "")).lstrip("#"))
    position = (
        next((e for e in vertices if e.get("semantic") == "POSITION"), None)
        if vertices is not None
        else None
    )
    source = ids.get(str(position.get("source", "")).lstrip("#")) if position is not None else None
    floats = (
        next((e for e in source.iter() if _tag(e) == "float_array"), None)
        if source is not None
        else None
    )
    if floats is None or not floats.text:
        return 0.0
    points = np.array(floats.text.split(), dtype=float).reshape(-1, 3)
    stride = 1 + max(int(e.get("offset", 0)) for e in inputs)
    index = np.array(p.text.split(), dtype=np.int64)[int(vertex.get("offset", 0)) :: stride]
    corners = points[index[: len(index) // 3 * 3].reshape(-1, 3)]
    sides = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    return 0.5 * float(np.linalg.norm(sides, axis=1).sum())


def _diffuse(material: str, ids: dict) -> tuple[float, float, float, float] | None:
    effect = (
        next((e for e in ids[material].iter() if _tag(e) == "instance_effect"), None)
        if material in ids
        else None
    )
    node = ids.get(str(effect.get("url", "")).lstrip("#")) if effect is not None else None
    for diffuse in (e for e in (node.iter() if node is not None else ()) if _tag(e) == "diffuse"):
        color = [e for e in diffuse if _tag(e) == "color"]
        if color and color[0].text:
            r, gg, b = (float(v) for v in color[0].text.split()[:3])
            return (r, gg, b, 1.0)
    return None


def dae_color(path: str | Path) -> tuple[float, float, float, float] | None:
    """The diffuse colour (RGBA) of the material that covers the most area of a DAE file.

    None when the file names no diffuse colour (or cannot be read as XML).
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(str(path)).getroot()
    except (OSError, ET.ParseError):
        return None
    ids = {e.get("id"): e for e in root.iter() if e.get("id")}
    areas: dict[str, float] = {}
    for inst in (e for e in root.iter() if _tag(e) == "instance_geometry"):
        bound = {
            m.get("symbol"): str(m.get("target", "")).lstrip("#")
            for m in inst.iter()
            if _tag(m) == "instance_material"
        }
        geometry = ids.get(str(inst.get("url", "")).lstrip("#"))
        for tris in (
            e for e in (geometry.iter() if geometry is not None else ()) if _tag(e) == "triangles"
        ):
            material = bound.get(tris.get("material"), "")
            areas[material] = areas.get(material, 0.0) + _area(tris, ids)
    for material in sorted(areas, key=areas.__getitem__, reverse=True):
        if (color := _diffuse(material, ids)) is not None:
            return color
    return None


def thin_visuals(visual_model: pin.GeometryModel, cell: float) -> pin.GeometryModel:
    """A light copy of a visual model for pages: meshes thinned by vertex clustering.

    Every mesh's vertices are snapped to a grid of ``cell`` [m] and merged, and
    the triangles that collapse are dropped (and the points only they used); the
    copy draws the mesh coal loaded (already scaled) as a triangle buffer instead
    of the mesh file. A DAE visual, drawn in one colour now, takes that of the
    material covering most of its surface (:func:`dae_color`). Primitives are kept.
    """
    import coal

    light = pin.GeometryModel()
    for obj in visual_model.geometryObjects:
        copy = pin.GeometryObject(obj)
        mesh = obj.geometry
        if isinstance(mesh, coal.BVHModelBase) and mesh.num_tris > 0:
            V = np.asarray(mesh.vertices(), dtype=float)
            tris = (mesh.tri_indices(k) for k in range(mesh.num_tris))
            F = np.array([(t[0], t[1], t[2]) for t in tris], dtype=np.int64)
            grid, inverse = np.unique(np.round(V / cell), axis=0, return_inverse=True)
            F = inverse.reshape(-1)[F]
            F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])]
            used, F = np.unique(F, return_inverse=True)  # the grid points a triangle keeps
            grid, F = grid[used], F.reshape(-1, 3)
            thin = coal.BVHModelOBBRSS()
            thin.beginModel(len(F), len(grid))
            thin.addVertices(grid * cell)
            thin.addTriangles(F)
            thin.endModel()
            if _is_dae(obj) and (color := dae_color(obj.meshPath)) is not None:
                copy.meshColor = np.array(color)
            copy.geometry = thin
            copy.meshPath = ""  # drawn from the triangles, not the file
            copy.meshScale = np.ones(3)  # coal's vertices are scaled already
        light.addGeometryObject(copy)
    return light


def png_bytes(fig, dpi: float | None = None) -> bytes:
    """A matplotlib figure as PNG bytes, at ``dpi`` (default: the figure's own).

    What :meth:`Scene.add_image` takes, or what a ``--plots`` file holds.
    """
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()


def _shape(obj: pin.GeometryObject) -> g.Geometry:
    """The meshcat geometry of a visual, as Pinocchio's meshcat viewer draws it."""
    import coal

    if isinstance(obj.geometry, coal.BVHModelBase):
        return loadMesh(obj.geometry)
    return loadPrimitive(obj)


class _Ghosts(g.Object):
    """Copies of a visual model in three.js JSON: one object, each geometry and material once.

    Args:
        visual_model: the geometry drawn (meshes as coal loaded them).
        placements: per copy, the scene placement (4 × 4, scale included) of every visual.
        colors: RGBA of each copy.
    """

    def __init__(self, visual_model: pin.GeometryModel, placements, colors) -> None:
        g.SceneElement.__init__(self)  # a whole tree: no one geometry and material of its own
        self.shapes = [_shape(obj) for obj in visual_model.geometryObjects]
        self.names = [obj.name for obj in visual_model.geometryObjects]
        self.placements = placements
        self.materials = [_phong(color) for color in colors]

    def lower(self) -> dict:
        """The copies as one three.js object (a group of groups of meshes)."""
        data: dict = {
            "metadata": {"version": 4.5, "type": "Object"},
            "geometries": [],
            "materials": [],
        }
        for shape in self.shapes:
            shape.lower_in_object(data)
        for geometry in data["geometries"]:
            _add_normals(geometry)
        children = []
        for k, (placements, material) in enumerate(zip(self.placements, self.materials), start=1):
            material.lower_in_object(data)
            meshes = [
                {
                    "uuid": str(uuid.uuid1()),
                    "type": "Mesh",
                    "name": name,
                    "geometry": shape.uuid,
                    "material": material.uuid,
                    "matrix": list((M @ shape.intrinsic_transform()).T.flatten()),
                }
                for name, shape, M in zip(self.names, self.shapes, placements)
            ]
            children.append(
                {"uuid": str(uuid.uuid1()), "type": "Group", "name": str(k), "children": meshes}
            )
        data["object"] = {"uuid": self.uuid, "type": "Group", "children": children}
        return data


_INT8 = 17
"""msgpack extension type of an Int8Array in meshcat's viewer."""


def _add_normals(geometry: dict) -> None:
    """Give a lowered triangle buffer without normals its vertex normals (8-bit, normalised).

    meshcat's viewer computes missing normals only for an object's own
    geometry, not for the children of a group; a mesh without them is drawn
    black. Each vertex's normal is the area-weighted mean of its triangles' (one
    of its triangles' where opposite faces cancel; +z where all have no area).
    """
    data = geometry.get("data") if geometry.get("type") == "BufferGeometry" else None
    if not isinstance(data, dict):
        return
    attributes, index = data.get("attributes", {}), data.get("index")
    if "position" not in attributes or "normal" in attributes or index is None:
        return
    V = np.frombuffer(attributes["position"]["array"].data, dtype=np.float32).reshape(-1, 3)
    F = np.frombuffer(index["array"].data, dtype=np.uint32).reshape(-1, 3)
    sides = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N, one = np.zeros_like(V, dtype=float), np.zeros_like(V, dtype=float)
    for k in range(3):
        np.add.at(N, F[:, k], sides)
        one[F[:, k]] = sides  # one of its triangles', where opposite faces cancel
    cancelled = np.linalg.norm(N, axis=1) < 1e-3 * np.linalg.norm(one, axis=1)
    N[cancelled] = one[cancelled]
    N[np.linalg.norm(N, axis=1) == 0] = (0.0, 0.0, 1.0)  # only on triangles of no area
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    packed = np.round(127 * N).astype(np.int8)
    attributes["normal"] = {
        "itemSize": 3,
        "type": "Int8Array",
        "normalized": True,
        "array": umsgpack.Ext(_INT8, packed.tobytes()),
    }


SMALL_SPHERE = 0.02
"""Radius [m] below which :meth:`Scene.add_sphere` draws 10 × 8 segments, not 20 × 20."""


class _Sphere(g.Sphere):
    """The meshcat sphere, with fewer segments when it is small."""

    def lower(self, object_data):
        """The sphere as three.js JSON."""
        data = super().lower(object_data)
        if self.radius < SMALL_SPHERE:
            data.update(widthSegments=10, heightSegments=8)
        return data


def _phong(color) -> g.MeshPhongMaterial:
    alpha = float(color[3]) if len(color) > 3 else 1.0
    return g.MeshPhongMaterial(color=_hex(color), opacity=alpha, transparent=alpha < 1.0)


class RobotView:
    """A Pinocchio model drawn in a scene (Pinocchio's MeshcatVisualizer under one node).

    Args:
        scene: the scene drawn into.
        name: the view's node.
        model: the model drawn.
        visual_model: its visual geometry.
        base: placement of the model's universe in the scene (default identity).
        color: RGBA for every visual (default: the geometry's own colours); an
            alpha below 1 draws the model translucent.
        robot: the pinik robot ``model`` belongs to (its model or a model with
            the same frames); needed to show collisions.
        world: obstacles the collisions are checked against (the robot's base
            frame, as for :meth:`pinik.Robot.collisions`).
        show_collisions: the default of :meth:`show` and :meth:`record`.
        cell: draw the meshes thinned on a grid of ``cell`` [m] (:func:`thin_visuals`)
            instead of from their files (default: the files).
    """

    def __init__(
        self,
        scene: Scene,
        name: str,
        model: pin.Model,
        visual_model: pin.GeometryModel,
        base: pin.SE3 | None = None,
        color=None,
        *,
        robot: Robot | None = None,
        world: World | None = None,
        show_collisions: bool = False,
        cell: float | None = None,
    ) -> None:
        self.scene = scene
        self.name = name
        self.robot = robot
        self.world = world
        self.show_collisions = bool(show_collisions)
        self.color = None if color is None else list(color)
        if cell is not None:
            visual_model = thin_visuals(visual_model, cell)
        self.viz = MeshcatVisualizer(model, None, visual_model)
        with contextlib.redirect_stdout(io.StringIO()):
            self.viz.initViewer(viewer=scene.vis)
            self.viz.loadViewerModel(rootNodeName=name, visual_color=self.color)
        if self.color is not None:
            self._color_dae_visuals()
        scene.vis[name].set_transform(_matrix(base if base is not None else pin.SE3.Identity()))
        self._links: dict[str, str] | None = None  # collision shape -> link frame
        self._twins: str | None = None  # node of the red copies animations show
        self.red: frozenset[str] = frozenset()
        """Visual geometry names drawn red now (their links are in contact)."""
        self._check(show_collisions)

    def _color_dae_visuals(self) -> None:
        """Draw the DAE visuals in the view's colour, translucent when its alpha is below 1.

        meshcat draws a DAE file with the file's own materials and ignores any
        material sent with it, so a coloured view would show DAE links opaque in
        their own colours. Each DAE visual is drawn instead as meshcat's geometry
        of the same file (the same triangles, placed and scaled as before) with
        one material of the view's colour and opacity.
        """
        rgba = [float(c) for c in self.color or ()]
        alpha = rgba[3] if len(rgba) > 3 else 1.0
        material = g.MeshPhongMaterial(color=_hex(rgba), opacity=alpha, transparent=alpha < 1.0)
        for obj in self._visuals():
            if _is_dae(obj):
                geometry = g.DaeMeshGeometry.from_file(obj.meshPath)
                self.scene.vis[self._node(obj)].set_object(geometry, material)

    def _check(self, show_collisions: bool) -> None:
        if show_collisions and self.robot is None:
            raise InvalidArgumentError(
                "show_collisions needs robot= (the pinik.Robot whose collision geometry is "
                "checked) when the robot is added to the scene"
            )

    def _visuals(self) -> list[pin.GeometryObject]:
        return list(self.viz.visual_model.geometryObjects)

    def _node(self, obj: pin.GeometryObject) -> str:
        return self.viz.getViewerNodeName(obj, pin.GeometryType.VISUAL)

    def links_in_contact(self, q: np.ndarray) -> set[str]:
        """Names of the links (frames) whose collision shapes are in contact at ``q``.

        Contacts are those of :meth:`pinik.Robot.collisions` with margin 0, against
        the view's world and the robot itself.
        """
        if self.robot is None:
            raise InvalidArgumentError("links_in_contact needs the view's robot= (a pinik.Robot)")
        robot = self.robot
        if self._links is None:
            frames = robot.model.frames
            self._links = {
                o.name: frames[o.parentFrame].name
                for o in robot.geometry("collision").geometryObjects
            }
        links = set()
        for contact in robot.collisions(q, self.world):
            for shape in (contact.first, contact.second):
                if shape in self._links:
                    links.add(self._links[shape])
        return links

    def _red_visuals(self, q: np.ndarray) -> frozenset[str]:
        links = self.links_in_contact(q)
        frames = self.viz.model.frames
        return frozenset(o.name for o in self._visuals() if frames[o.parentFrame].name in links)

    def _recolor(self, red: frozenset[str]) -> None:
        """Draw the visuals in ``red`` red and give the others that were red their own look.

        Needs the placements of the last display. A DAE visual (whose materials
        meshcat loads after any colour sent) is swapped for its red copy instead.
        """
        vis = self.scene.vis
        for k, obj in enumerate(self._visuals()):
            node, now, before = self._node(obj), obj.name in red, obj.name in self.red
            if _is_dae(obj) and now != before:
                if self._twins is None:  # drawn now: hidden until shown
                    for other in self._visuals():
                        vis[f"{self._red_copies()}/{other.name}"].set_property("visible", False)
                copy = vis[f"{self._red_copies()}/{obj.name}"]
                if now:
                    M = self.viz.visual_data.oMg[k].homogeneous
                    copy.set_transform(M)
                copy.set_property("visible", now)
                vis[node].set_property("visible", not now)
            elif now and not before:
                vis[node].set_property("color", list(CONTACT_COLOR))
            elif before and not now:  # loaded again: its own material
                self.viz.loadViewerGeometryObject(obj, pin.GeometryType.VISUAL, self.color)
        self.red = red

    def _red_copies(self) -> str:
        """Node of a red copy of every visual (drawn once, on first use).

        Animations leave the copies visible: three.js saves a node's state when an
        animation binds to it (in an exported page, before the nodes are drawn)
        and writes only values that differ from it, so a node hidden after that
        would stay hidden. The animation's visibility keys show each copy only
        while its link is in contact. (:meth:`show` hides the copies it draws
        for DAE visuals; an animation recorded after that cannot show them.)
        """
        if self._twins is None:
            own, group = self.viz.viewerVisualGroupName, f"{self.name}/contact_visuals"
            self.viz.viewerVisualGroupName = group
            try:
                for obj in self._visuals():
                    red = pin.GeometryObject(obj)
                    if _is_dae(obj):  # the triangles coal loaded: a DAE file keeps its materials
                        red.meshPath = ""
                    self.viz.loadViewerGeometryObject(
                        red, pin.GeometryType.VISUAL, list(CONTACT_COLOR)
                    )
            finally:
                self.viz.viewerVisualGroupName = own
            self._twins = group
        return self._twins

    def show(self, q: np.ndarray, show_collisions: bool | None = None) -> None:
        """Draw the model at configuration ``q``.

        Args:
            q: the configuration.
            show_collisions: draw the links in contact red (default: the view's
                setting); links drawn red before and free now get their colour back.

        Raises:
            InvalidArgumentError: ``show_collisions`` without the view's ``robot``.
        """
        q = np.asarray(q, dtype=float)
        show = self.show_collisions if show_collisions is None else bool(show_collisions)
        self._check(show)
        self.viz.display(q)
        self._recolor(self._red_visuals(q) if show else frozenset())

    def record(self, frame, q: np.ndarray, show_collisions: bool | None = None) -> None:
        """Draw ``q`` into an animation frame.

        With ``show_collisions`` (default: the view's setting), a link in contact
        is shown by a red copy of its visuals in that frame, the link itself being
        hidden (an animation can show and hide nodes, not recolour the meshes
        meshcat loads); the copies are drawn once, under ``<name>/contact_visuals``.
        """
        q = np.asarray(q, dtype=float)
        show = self.show_collisions if show_collisions is None else bool(show_collisions)
        self._check(show)
        viewer = self.viz.viewer
        self.viz.viewer = frame
        try:
            self.viz.display(q)
        finally:
            self.viz.viewer = viewer
        if not show:
            return
        copies = self._red_copies()
        red = self._red_visuals(q)
        placements = self.viz.visual_data.oMg
        for k, obj in enumerate(self._visuals()):
            hit = obj.name in red
            frame[self._node(obj)].set_property("visible", "boolean", not hit)
            copy = frame[f"{copies}/{obj.name}"]
            copy.set_property("visible", "boolean", hit)
            scale = np.ones(3) if _is_dae(obj) else obj.meshScale  # coal's triangles are scaled
            copy.set_transform(applyScalingOnHomegeneousTransform(placements[k].homogeneous, scale))


class Scene:
    """A meshcat scene.

    Args:
        title: the page's title (and the caption's first line).
        live: start meshcat's server for a live viewer instead of recording offline.
    """

    def __init__(self, title: str = "pinik", live: bool = False) -> None:
        self.title = title
        self.caption = ""
        self.live = live
        if live:
            with contextlib.redirect_stdout(io.StringIO()):
                self.vis = meshcat.Visualizer()
            self.window = self.vis.window
        else:
            self.window = RecordingWindow()
            self.vis = meshcat.Visualizer(window=self.window)
        self.robots: dict[str, RobotView] = {}
        self._animation: meshcat.animation.Animation | None = None
        self.images: list[tuple[str, bytes]] = []
        """Pictures shown beside the scene in the page (:meth:`add_image`)."""

    # ------------------------------------------------------------- drawing
    def add_robot(
        self,
        name: str,
        model: pin.Model,
        visual_model: pin.GeometryModel,
        q: np.ndarray | None = None,
        base: pin.SE3 | None = None,
        color=None,
        *,
        robot: Robot | None = None,
        world: World | None = None,
        show_collisions: bool = False,
        cell: float | None = SOLID_CELL,
    ) -> RobotView:
        """Draw a model (arm, hand, arm with hand) at configuration ``q``.

        Args:
            name: the robot's node.
            model: the Pinocchio model drawn.
            visual_model: its visual geometry.
            q: the configuration (default neutral).
            base: placement of the model's universe in the scene (default identity).
            color: RGBA for every visual (default: the geometry's own colours); an
                alpha below 1 draws the model translucent (ghosts).
            robot: the pinik robot of ``model``, whose collision geometry
                ``show_collisions`` checks.
            world: obstacles checked with ``show_collisions`` (in the robot's base
                frame; draw them with :meth:`add_world`).
            show_collisions: draw the links in contact red, here and in later
                :meth:`RobotView.show` and :meth:`animate` calls.
            cell: draw the meshes thinned on this grid [m] (:func:`thin_visuals`;
                default :data:`SOLID_CELL`), which keeps a page of a robot with
                large mesh files small and quick to draw; None: send the mesh
                files (a DAE file with its own materials; headless Chromium can
                take minutes to draw a page of them).

        Raises:
            InvalidArgumentError: ``show_collisions`` without ``robot``.
        """
        view = RobotView(
            self,
            name,
            model,
            visual_model,
            base,
            color,
            robot=robot,
            world=world,
            show_collisions=show_collisions,
            cell=cell,
        )
        view.show(pin.neutral(model) if q is None else q)
        self.robots[name] = view
        return view

    def add_ghosts(
        self,
        name: str,
        model: pin.Model,
        visual_model: pin.GeometryModel,
        qs,
        colors,
        base: pin.SE3 | None = None,
        cell: float = GHOST_CELL,
    ) -> None:
        """Draw a model at many configurations, each in its colour (translucent ghosts).

        The ghosts are one meshcat object: each visual's geometry is sent once and
        every ghost's copy of it refers to it, so a page grows by a ghost's poses
        and colour only. In the object, ghost ``k`` (from 1) is a group named
        ``k`` whose meshes are named as the visual model's geometry objects;
        meshcat's scene tree shows the ghosts as the one node ``name`` (they are
        hidden and shown together). The ghosts do not move in animations.

        Args:
            name: the ghosts' node.
            model: the Pinocchio model drawn.
            visual_model: its visual geometry.
            qs: the configurations, one ghost each.
            colors: RGBA of each ghost (an alpha below 1 draws it translucent).
            base: placement of the model's universe in the scene (default identity).
            cell: the grid [m] the meshes are thinned on (:func:`thin_visuals`).
        """
        qs, colors = list(qs), list(colors)
        if len(qs) != len(colors):
            raise InvalidArgumentError(f"{len(qs)} ghost configurations but {len(colors)} colours")
        light = thin_visuals(visual_model, cell)
        base_M = (pin.SE3.Identity() if base is None else base).homogeneous
        data, gdata = model.createData(), light.createData()
        ghosts = []
        for q in qs:
            pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
            pin.updateGeometryPlacements(model, data, light, gdata)
            ghosts.append(
                [
                    base_M @ applyScalingOnHomegeneousTransform(M.homogeneous, o.meshScale)
                    for M, o in zip(gdata.oMg, light.geometryObjects)
                ]
            )
        self.vis[name].set_object(_Ghosts(light, ghosts, colors))

    def add_world(
        self,
        world: World,
        placement=None,
        color=OBSTACLE_COLOR,
        opacity: float = 1.0,
    ) -> list[str]:
        """Draw every obstacle of a world, at ``placement * obstacle.placement``.

        Boxes, spheres, cylinders and capsules are drawn as meshcat geometry;
        meshes by meshcat's STL, OBJ and DAE loaders (other formats from the
        triangles coal loaded), scaled as the obstacle is.

        Args:
            world: the obstacles.
            placement: the world's frame in the scene (any placement argument of
                :class:`pinik.World`; default identity). For a robot with a base
                frame, pass the scene placement of the robot's universe times
                ``robot.base_placement``: obstacles are given in the base frame.
            color: RGBA tuple or 0xRRGGBB (default grey).
            opacity: 0 (invisible) to 1 (opaque).

        Returns:
            The obstacles' node names, ``"world/<name>"``.
        """
        if not isinstance(world, World):
            raise InvalidArgumentError(f"add_world needs a pinik.World, got {type(world).__name__}")
        base = as_placement(placement, "world placement").homogeneous
        names = []
        for obstacle in world:
            node = f"world/{obstacle.name}"
            geometry, local = obstacle.solid.drawing()
            self.vis[node].set_object(geometry, _material(color, float(opacity)))
            self.vis[node].set_transform(base @ obstacle.placement.homogeneous @ local)
            names.append(node)
        return names

    def add_box(
        self, name: str, size, placement=None, color=TABLE_COLOR, opacity: float = 1.0
    ) -> None:
        """A box of ``size`` (x, y, z) [m] at ``placement`` (an SE3 or a position)."""
        self.vis[name].set_object(g.Box(list(map(float, size))), _material(color, opacity))
        self.vis[name].set_transform(_matrix(placement if placement is not None else np.zeros(3)))

    def add_cylinder(
        self,
        name: str,
        radius: float,
        length: float,
        placement=None,
        color=ORANGE,
        opacity: float = 1.0,
    ) -> None:
        """A cylinder along the placement's z axis (meshcat's own cylinders run along y)."""
        self.vis[name].set_object(
            g.Cylinder(float(length), float(radius)), _material(color, opacity)
        )
        M = _matrix(placement if placement is not None else np.zeros(3)) @ tf.rotation_matrix(
            np.pi / 2, [1, 0, 0]
        )
        self.vis[name].set_transform(M)

    def add_sphere(
        self, name: str, radius: float, position, color=PLACE_COLOR, opacity: float = 1.0
    ) -> None:
        """A sphere of ``radius`` [m] at ``position``.

        One below :data:`SMALL_SPHERE` is drawn with fewer triangles (a path's
        points and tunnel are a hundred or more of them, drawn again every frame).
        """
        self.vis[name].set_object(_Sphere(float(radius)), _material(color, opacity))
        self.vis[name].set_transform(_matrix(np.asarray(position, dtype=float)))

    def add_shape(
        self,
        name: str,
        shape: Solid,
        color=(0.9, 0.8, 0.2, 1.0),
        placement: pin.SE3 | None = None,
        opacity: float = 1.0,
    ) -> None:
        """Draw a shape of :mod:`pinik.collision.shapes` (a grasp object such as a pinik Box).

        Args:
            name: the node's name.
            shape: a :class:`~pinik.collision.shapes.Solid` (Box, Cylinder, Sphere,
                Capsule, Mesh); its :meth:`~pinik.collision.shapes.Solid.drawing` is drawn.
            color: RGBA tuple or 0xRRGGBB.
            placement: where to draw it in the scene (default the shape's own placement).
            opacity: 0 (invisible) to 1 (opaque).

        Raises:
            InvalidArgumentError: ``shape`` is not a shape of :mod:`pinik.collision.shapes`.
        """
        if not isinstance(shape, Solid):
            raise InvalidArgumentError(f"cannot draw {type(shape).__name__}")
        M = shape.placement if placement is None else placement
        geometry, local = shape.drawing()
        self.vis[name].set_object(geometry, _material(color, float(opacity)))
        self.vis[name].set_transform(M.homogeneous @ local)

    def add_line(self, name: str, points, color=LIFT_COLOR) -> None:
        """A polyline through ``points`` (n × 3) [m]."""
        pts = np.asarray(points, dtype=float).T
        self.vis[name].set_object(
            g.Line(g.PointsGeometry(pts), g.LineBasicMaterial(color=int(color)))
        )

    def add_points(self, name: str, points, radius: float = 0.006, color=0x333333) -> None:
        """A small sphere at each of ``points`` (n × 3) [m]."""
        for i, p in enumerate(np.asarray(points, dtype=float)):
            self.add_sphere(f"{name}/{i}", radius, p, color)

    def add_dataset(self, data, height_offset: float = 0.0) -> None:
        """The table, the characteristic places and the trajectories of a data set (world frame)."""
        t = data.table
        top = np.array([t.center[0], t.center[1], t.height - 0.01 + height_offset])
        self.add_box("table", [t.size[0] + 0.2, t.size[1] + 0.2, 0.02], top, TABLE_COLOR)
        for place in data.places:
            self.vis[f"places/{place.name}"].set_object(
                g.Cylinder(0.004, 0.03), _material(PLACE_COLOR, 0.8)
            )
            M = _matrix(np.array([place.position[0], place.position[1], t.height + 0.002]))
            self.vis[f"places/{place.name}"].set_transform(
                M @ tf.rotation_matrix(np.pi / 2, [1, 0, 0])
            )
        for trajectory in data.trajectories:
            color = LIFT_COLOR if trajectory.kind == "lift" else PUSH_COLOR
            self.add_line(f"trajectories/{trajectory.name}", trajectory.points, color)

    def add_tunnel(
        self, name: str, robot, path, base: pin.SE3 | None = None, color=0x7F7FFF
    ) -> None:
        """The tunnel of a tracked path as the tool sees it (paper Fig. 2, in task space).

        At every point, a translucent sphere whose radius is how far the search
        box around the previous configuration lets the tip move, to first order:
        ``Σ_j |J_j| l_j`` (Jacobian columns times the box half-widths).
        """
        base = pin.SE3.Identity() if base is None else base
        for i, (q, half) in enumerate(zip(path.q, path.box_sizes)):
            if i == 0:
                continue
            J = robot.jacobian(q)[:3]
            radius = float(min(np.sum(np.linalg.norm(J, axis=0) * half), 0.05))
            self.add_sphere(
                f"{name}/{i}", max(radius, 1e-3), base.act(robot.fk(q).translation), color, 0.12
            )

    def set_camera(self, position, target) -> None:
        """Look at ``target`` from ``position`` (world frame) [m]."""
        self.vis["/Cameras/default"].set_transform(tf.translation_matrix(np.asarray(target, float)))
        offset = np.asarray(position, float) - np.asarray(target, float)
        # meshcat's camera is y-up inside its rotated node: (x, y, z) → (x, z, −y)
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
        )

    def add_image(self, png: bytes, title: str = "") -> None:
        """Show a PNG picture (a plot) beside the scene, in a panel at the page's top left.

        The picture is embedded in the exported page as a ``data:`` URI (offline;
        the page grows by about 4/3 of the PNG's size). Each picture can be
        folded away by its title. A live viewer does not show pictures.

        Args:
            png: the PNG file's bytes.
            title: the picture's title.
        """
        data = bytes(png)
        if not data.startswith(b"\x89PNG"):
            raise InvalidArgumentError("add_image needs the bytes of a PNG file")
        self.images.append((str(title), data))

    def _image_panel(self) -> str:
        """The pictures of :meth:`add_image` as the HTML of one panel (empty without any)."""
        if not self.images:
            return ""
        import base64

        parts = []
        for title, data in self.images:
            uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
            name = html.escape(title)
            parts.append(
                f'<details open><summary>{name}</summary><img alt="{name}" src="{uri}" '
                'style="display:block;max-width:100%"></details>'
            )
        style = (
            "position:fixed;left:12px;top:12px;max-width:34vw;max-height:75vh;overflow:auto;"
            "padding:6px;background:rgba(255,255,255,0.9);border-radius:4px"
        )
        return f'<div class="pinik-images" style="{style}">{"".join(parts)}</div>'

    # ------------------------------------------------------------ animation
    def animate(
        self,
        tracks,
        objects=(),
        frames_per_step: int = 8,
        fps: int = 30,
        show_collisions: bool | None = None,
        play: bool = True,
    ) -> None:
        """Record an animation.

        Args:
            tracks: pairs (robot name, configurations (n × nq)); all as long as each other.
            objects: pairs (node name, placements (n,)) moved along.
            frames_per_step: animation frames between consecutive configurations
                (meshcat interpolates between the key frames).
            fps: frames per second of playback.
            show_collisions: colour links in contact red in every frame (default:
                each robot's setting from :meth:`add_robot`).
            play: play it (looping) when the page opens; False: the page opens on
                the scene as drawn, and the animation runs once its play button is pressed.
        """
        anim = meshcat.animation.Animation(default_framerate=fps)
        lengths = {len(qs) for _, qs in tracks} | {len(p) for _, p in objects}
        if len(lengths) != 1:
            raise InvalidArgumentError(
                "every track and object of an animation needs the same length"
            )
        for k in range(lengths.pop()):
            with anim.at_frame(self.vis, k * frames_per_step) as frame:
                for name, qs in tracks:
                    self.robots[name].record(frame, qs[k], show_collisions)
                for node, placements in objects:
                    frame[node].set_transform(_matrix(placements[k]))
        self._animation = anim
        self.vis.set_animation(anim, play=play, repetitions=1000)

    # ----------------------------------------------------------------- output
    def html(self) -> str:
        """The scene as one self-contained HTML page (recorded scenes only)."""
        if self.live:
            return self.vis.static_html()
        caption = "<br>".join(html.escape(line) for line in self.caption.splitlines())
        caption += self._image_panel()
        return self.window.get_scene(title=html.escape(self.title), caption=caption)

    def export_html(self, path: str | Path) -> Path:
        """Write :meth:`html` to ``path`` (folders created) and return the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.html())
        return path

    def open(self) -> str:
        """Open a live viewer in the browser (live scenes only); returns its URL."""
        if not self.live:
            raise InvalidArgumentError(
                "this scene records offline; build it with Scene(live=True) to open it"
            )
        self.vis.open()
        return self.vis.url()

    def serve(self, out=None) -> None:
        """Open the live viewer, say where it is, and keep it up until Ctrl-C (live scenes only).

        Args:
            out: stream for the address line (default standard output).
        """
        import sys
        import time

        url = self.open()
        print(f"live viewer at {url} (Ctrl-C to stop)", file=out or sys.stdout, flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        finally:
            self.close()

    def close(self) -> None:
        """Stop the live server, if any."""
        proc = getattr(self.window, "server_proc", None)
        if proc is not None:
            proc.kill()
            proc.wait()


CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
)
"""Flags for a headless Chromium that makes no network connections of its own."""


def chromium() -> str | None:
    """Path of Debian's Chromium (or ``chromium-browser``), or None."""
    import shutil

    return shutil.which("chromium") or shutil.which("chromium-browser")


def render_png(page: str | Path, out: str | Path, size=(1200, 800), wait_ms: int = 6000) -> Path:
    """Screenshot of an exported page by headless Chromium (software WebGL), written to ``out``."""
    import subprocess
    import tempfile

    browser = chromium()
    if browser is None:
        raise InvalidArgumentError(
            "rendering a page needs Chromium (Debian: apt-get install chromium)"
        )
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                browser,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={profile}",
                f"--window-size={size[0]},{size[1]}",
                f"--virtual-time-budget={wait_ms}",
                f"--screenshot={out.resolve()}",
                Path(page).resolve().as_uri(),
            ],
            check=True,
            capture_output=True,
            timeout=300,
        )
    return out
