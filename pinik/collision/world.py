"""Static obstacles in the frame targets are given in: boxes, spheres, cylinders, capsules, meshes.

A :class:`World` is an ordered set of named :class:`Obstacle` objects. Each
obstacle gives coal a new collision geometry (:meth:`Obstacle.shape`), and the
world gives Pinocchio one ``pin.GeometryObject`` per obstacle
(:meth:`World.geometry_objects`), fixed to the universe, so that a robot's
collision checks can add them to its geometry model.

A placement argument is any of: a ``pin.SE3``; a 4x4 homogeneous matrix; a
``(position, rpy)`` pair (roll, pitch, yaw [rad], as ``pin.rpy.rpyToMatrix``);
a ``(position, rotation)`` pair with a 3x3 rotation matrix; a position alone
(3 numbers [m]); or None (the identity). Numbers must be finite and a rotation
proper (orthonormal with determinant +1, to 1e-6; it is stored projected onto
the nearest exact rotation).

Sizes follow coal's conventions: a box has full edge lengths (x, y, z) [m]; a
sphere a radius [m]; a cylinder and a capsule a radius and a length [m] along
their local z axis, centred on their placement (a capsule's length is that of
its cylindrical part, without the two half-spheres); a mesh a scale, one factor
or three (sx, sy, sz), applied to the file's coordinates.

JSON file format (:meth:`World.from_file`, :meth:`World.to_file`)::

    {"obstacles": [
      {"name": "table", "type": "box", "size": [1.0, 0.6, 0.04],
       "position": [0.5, 0.0, 0.38], "rpy": [0.0, 0.0, 0.0]},
      {"name": "ball", "type": "sphere", "radius": 0.05, "position": [0.4, 0.2, 0.45]},
      {"name": "post", "type": "cylinder", "radius": 0.02, "length": 0.3,
       "position": [0.2, -0.2, 0.55], "quaternion": [0.0, 0.0, 0.0, 1.0]},
      {"name": "rail", "type": "capsule", "radius": 0.01, "length": 0.4},
      {"name": "bin", "type": "mesh", "path": "meshes/bin.stl", "scale": 0.001}
    ]}

``position`` [m] defaults to the origin; the rotation is given by ``rpy`` [rad]
or ``quaternion`` (x, y, z, w; normalised when within 1e-3 of unit length) or
neither (no rotation). A mesh ``path`` is relative to the JSON file's folder or
absolute; ``scale`` is one number or three and defaults to 1. Fields other than
these are refused (a misspelt field is not silently ignored). ``to_file``
writes ``position`` and ``rpy`` (a ``quaternion`` where roll-pitch-yaw cannot
reproduce the rotation to 1e-12) and mesh paths relative to the file's folder.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from pinik.core.errors import InvalidWorldError, OutputPathError

KINDS = ("box", "sphere", "cylinder", "capsule", "mesh")
"""The obstacle kinds, as written in ``Obstacle.kind`` and in a file's ``"type"``."""

OBSTACLE_COLOR = (0.6, 0.6, 0.6, 1.0)
"""The RGBA colour of obstacle geometry objects (a neutral grey)."""

ROTATION_TOLERANCE = 1e-6
"""Largest deviation of a rotation matrix from orthonormality that is accepted."""

_SIZE_FIELDS = {
    "box": "(x, y, z) full edge lengths [m]",
    "sphere": "(radius,) [m]",
    "cylinder": "(radius, length) [m]",
    "capsule": "(radius, length) [m]",
    "mesh": "(scale,) or (sx, sy, sz)",
}
_SIZE_COUNTS = {"box": (3,), "sphere": (1,), "cylinder": (2,), "capsule": (2,), "mesh": (1, 3)}


def _finite_array(value: Any, what: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidWorldError(f"{what} must be numbers, got {value!r}") from None
    if not np.all(np.isfinite(array)):
        raise InvalidWorldError(f"{what} must be finite numbers (no NaN or inf), got {value!r}")
    return array


def _rotation(matrix: np.ndarray, what: str) -> np.ndarray:
    """A proper rotation matrix (projected onto the nearest exact one) or an error."""
    deviation = float(np.abs(matrix.T @ matrix - np.eye(3)).max())
    if deviation > ROTATION_TOLERANCE or np.linalg.det(matrix) <= 0.0:
        raise InvalidWorldError(
            f"{what} is not a rotation (orthonormal with determinant +1, to "
            f"{ROTATION_TOLERANCE:g}; deviation {deviation:.3g}, determinant "
            f"{np.linalg.det(matrix):.6g}): give a rotation matrix, rpy angles or a quaternion"
        )
    if deviation > 1e-12:
        u, _, vt = np.linalg.svd(matrix)
        matrix = u @ vt
    return matrix


def as_placement(value: Any, what: str = "placement") -> pin.SE3:
    """A placement argument as a new ``pin.SE3``, checked.

    Args:
        value: a ``pin.SE3``, a 4x4 homogeneous matrix, a ``(position, rpy)`` pair
            (position [m], roll-pitch-yaw [rad]), a ``(position, rotation)`` pair
            with a 3x3 rotation matrix, a position alone (3 numbers [m]) or None
            (the identity).
        what: how the error message names the value (e.g. ``obstacle 'table' placement``).

    Returns:
        The placement (a copy: later changes to ``value`` do not reach it).

    Raises:
        InvalidWorldError: NaN or infinite numbers, a wrong shape, or a matrix that
            is not a proper rotation.
    """
    if value is None:
        return pin.SE3.Identity()
    if isinstance(value, pin.SE3):
        rotation = _rotation(_finite_array(value.rotation, what), what)
        return pin.SE3(rotation, _finite_array(value.translation, what).copy())
    if isinstance(value, (tuple, list)) and len(value) == 2 and np.shape(value[1]) == (3, 3):
        position = _finite_array(value[0], f"{what} position").reshape(-1)
        rotation = _rotation(_finite_array(value[1], f"{what} rotation"), what)
        if position.shape != (3,):
            raise InvalidWorldError(f"{what} position must be 3 numbers [m], got {value[0]!r}")
        return pin.SE3(rotation, position.copy())
    array = _finite_array(value, what)
    if array.shape == (3,):
        return pin.SE3(np.eye(3), array.copy())
    if array.shape == (2, 3):
        return pin.SE3(pin.rpy.rpyToMatrix(array[1]), array[0].copy())
    if array.shape == (4, 4):
        if np.abs(array[3] - (0.0, 0.0, 0.0, 1.0)).max() > ROTATION_TOLERANCE:
            raise InvalidWorldError(
                f"{what}: the last row of a 4x4 homogeneous matrix must be (0, 0, 0, 1), "
                f"got {array[3].tolist()}"
            )
        return pin.SE3(_rotation(array[:3, :3], what), array[:3, 3].copy())
    raise InvalidWorldError(
        f"{what} of shape {array.shape} is not a placement: give a pin.SE3, a 4x4 matrix, "
        "a (position, rpy) pair, a position (3 numbers) or None"
    )


def _sizes(value: Any) -> tuple[Any, ...]:
    """A size or scale argument as a tuple (a single number as a 1-tuple), checked later."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        return (value,)
    return tuple(value)


def _coal_reason(exc: Exception) -> str:
    """The message of a coal loader error without its source location, resource line and hint."""
    text = str(exc).split("message:")[-1].split("Hint:")[0]
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    kept = [ln for ln in lines if not ln.startswith("Could not load resource")]
    return "; ".join(kept or lines) or type(exc).__name__


def _load_mesh(path: str, scale: np.ndarray) -> coal.BVHModelBase:
    mesh = coal.MeshLoader().load(path, scale)
    if mesh.num_tris == 0:
        raise ValueError("the file holds no triangles")
    return mesh


@dataclass(frozen=True)
class Obstacle:
    """One named static obstacle, checked when it is made.

    Attributes:
        name: a non-empty name, unique in its world.
        kind: ``"box"``, ``"sphere"``, ``"cylinder"``, ``"capsule"`` or ``"mesh"``.
        size: box: (x, y, z) full edge lengths [m]; sphere: (radius,) [m];
            cylinder and capsule: (radius, length) [m] (length along the local z
            axis, centred); mesh: (scale,) or (sx, sy, sz).
        placement: the obstacle's frame in the world's frame (the frame targets
            are given in); any placement argument (see :func:`as_placement`) is
            accepted and stored as a ``pin.SE3``.
        path: the mesh file (STL, OBJ, DAE, ... as coal loads them), stored
            absolute; None for the primitive kinds.

    Raises:
        InvalidWorldError: an empty name, an unknown kind, sizes that are not
            positive finite numbers, a bad placement, or a mesh file that is
            missing or that coal cannot load.
    """

    name: str
    kind: str
    size: tuple[float, ...]
    placement: pin.SE3
    path: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise InvalidWorldError(f"an obstacle needs a non-empty name, got {self.name!r}")
        label = f"obstacle {self.name!r}"
        if self.kind not in KINDS:
            raise InvalidWorldError(
                f"{label}: unknown kind {self.kind!r}; the kinds are {', '.join(KINDS)}"
            )
        size = _finite_array(self.size, f"{label} ({self.kind}) size").reshape(-1)
        if size.size not in _SIZE_COUNTS[self.kind] or np.any(size <= 0.0):
            raise InvalidWorldError(
                f"{label}: a {self.kind} size must be {_SIZE_FIELDS[self.kind]}, "
                f"all positive, got {self.size!r}"
            )
        object.__setattr__(self, "size", tuple(float(s) for s in size))
        object.__setattr__(self, "placement", as_placement(self.placement, f"{label} placement"))
        if self.kind == "mesh":
            object.__setattr__(self, "path", self._checked_mesh(label))
        elif self.path is not None:
            raise InvalidWorldError(
                f"{label}: a {self.kind} has no mesh path (got {self.path!r}); "
                "use kind 'mesh' for a mesh file"
            )

    def _checked_mesh(self, label: str) -> str:
        if not isinstance(self.path, (str, os.PathLike)) or not str(self.path).strip():
            raise InvalidWorldError(
                f"{label}: a mesh needs the path of its file (STL, OBJ, DAE), got {self.path!r}"
            )
        path = os.path.abspath(os.fspath(self.path))
        if not os.path.isfile(path):
            raise InvalidWorldError(f"{label}: mesh file {path} does not exist: fix the path")
        try:
            _load_mesh(path, self.mesh_scale)
        except ValueError as exc:
            reason = _coal_reason(exc)
            raise InvalidWorldError(
                f"{label}: coal cannot load mesh file {path} ({reason}): give an STL, OBJ or "
                "DAE file with triangles"
            ) from None
        return path

    @property
    def mesh_scale(self) -> np.ndarray:
        """The scale of each axis, (sx, sy, sz) (meshes; ones for the primitive kinds)."""
        if self.kind != "mesh":
            return np.ones(3)
        return np.broadcast_to(np.asarray(self.size, dtype=float), (3,)).copy()

    def shape(self) -> coal.CollisionGeometry:
        """A new coal geometry of the obstacle, in its own frame (place it with ``placement``).

        Returns:
            ``coal.Box``, ``coal.Sphere``, ``coal.Cylinder``, ``coal.Capsule``, or the
            mesh loaded by ``coal.MeshLoader`` with its scale (a ``BVHModelOBBRSS``).
        """
        if self.kind == "box":
            return coal.Box(*self.size)
        if self.kind == "sphere":
            return coal.Sphere(self.size[0])
        if self.kind == "cylinder":
            return coal.Cylinder(*self.size)
        if self.kind == "capsule":
            return coal.Capsule(*self.size)
        return _load_mesh(str(self.path), self.mesh_scale)

    def to_dict(self) -> dict[str, Any]:
        """The obstacle as one entry of the JSON file format (mesh path absolute)."""
        entry: dict[str, Any] = {"name": self.name, "type": self.kind}
        if self.kind == "box":
            entry["size"] = list(self.size)
        elif self.kind == "sphere":
            entry["radius"] = self.size[0]
        elif self.kind in ("cylinder", "capsule"):
            entry["radius"], entry["length"] = self.size
        else:
            entry["path"] = self.path
            entry["scale"] = self.size[0] if len(self.size) == 1 else list(self.size)
        entry["position"] = (self.placement.translation + 0.0).tolist()
        entry.update(_rotation_entry(self.placement.rotation))
        return entry


def _rotation_entry(rotation: np.ndarray) -> dict[str, list[float]]:
    """``rpy`` for a rotation, or ``quaternion`` where rpy cannot reproduce it to 1e-12."""
    rpy = pin.rpy.matrixToRpy(rotation)
    if np.abs(pin.rpy.rpyToMatrix(rpy) - rotation).max() <= 1e-12:
        return {"rpy": (rpy + 0.0).tolist()}  # + 0.0: no -0.0 in files
    return {"quaternion": pin.Quaternion(rotation).normalized().coeffs().tolist()}


_COMMON_FIELDS = ("name", "type", "position", "rpy", "quaternion")
_KIND_FIELDS = {
    "box": ("size",),
    "sphere": ("radius",),
    "cylinder": ("radius", "length"),
    "capsule": ("radius", "length"),
    "mesh": ("path", "scale"),
}


def _file_placement(entry: dict[str, Any]) -> pin.SE3:
    position = entry.get("position", (0.0, 0.0, 0.0))
    if "rpy" in entry and "quaternion" in entry:
        raise InvalidWorldError("give either 'rpy' or 'quaternion', not both")
    if "quaternion" in entry:
        quat = _finite_array(entry["quaternion"], "'quaternion'")
        norm = float(np.linalg.norm(quat)) if quat.shape == (4,) else 0.0
        if abs(norm - 1.0) > 1e-3:
            raise InvalidWorldError(
                f"'quaternion' must be 4 numbers (x, y, z, w) of unit length, "
                f"got {entry['quaternion']!r}"
            )
        x, y, z, w = quat / norm
        return as_placement((position, pin.Quaternion(w, x, y, z).matrix()), "'position'")
    rpy = _finite_array(entry.get("rpy", (0.0, 0.0, 0.0)), "'rpy'")
    if rpy.shape != (3,):
        raise InvalidWorldError(f"'rpy' must be 3 angles [rad], got {entry['rpy']!r}")
    return as_placement((position, pin.rpy.rpyToMatrix(rpy)), "'position'")


def _required(entry: dict[str, Any], field: str, kind: str) -> Any:
    if field not in entry:
        raise InvalidWorldError(f"a {kind} entry needs the field {field!r}")
    return entry[field]


def _obstacle_from_entry(entry: Any, folder: str) -> Obstacle:
    """One obstacle of a JSON file; mesh paths relative to ``folder``."""
    if not isinstance(entry, dict):
        raise InvalidWorldError(f"an obstacle entry must be a JSON object, got {entry!r}")
    kind = entry.get("type")
    if kind not in KINDS:
        raise InvalidWorldError(f"unknown or missing 'type' {kind!r}; the types are {KINDS}")
    allowed = _COMMON_FIELDS + _KIND_FIELDS[kind]
    unknown = sorted(set(entry) - set(allowed))
    if unknown:
        raise InvalidWorldError(
            f"unknown field(s) {', '.join(unknown)} for a {kind}; the fields are "
            f"{', '.join(allowed)}"
        )
    name = _required(entry, "name", kind)
    placement = _file_placement(entry)
    path = None
    if kind == "box":
        size = _sizes(_required(entry, "size", kind))
    elif kind == "sphere":
        size = (_required(entry, "radius", kind),)
    elif kind in ("cylinder", "capsule"):
        size = (_required(entry, "radius", kind), _required(entry, "length", kind))
    else:
        raw = _required(entry, "path", kind)
        if not isinstance(raw, str):
            raise InvalidWorldError(f"a mesh 'path' must be a string, got {raw!r}")
        path = os.path.join(folder, os.path.expanduser(raw))
        size = _sizes(entry.get("scale", 1.0))
    return Obstacle(name, kind, size, placement, path)


def _primitive_of(geometry: coal.CollisionGeometry) -> tuple[str, tuple[float, ...]] | None:
    if isinstance(geometry, coal.Box):
        return "box", tuple(2.0 * geometry.halfSide)
    if isinstance(geometry, coal.Sphere):
        return "sphere", (geometry.radius,)
    if isinstance(geometry, coal.Capsule):
        return "capsule", (geometry.radius, 2.0 * geometry.halfLength)
    if isinstance(geometry, coal.Cylinder):
        return "cylinder", (geometry.radius, 2.0 * geometry.halfLength)
    return None


class World:
    """Named static obstacles in the world's frame (the frame targets are given in).

    Obstacles are kept in insertion order; names are unique. ``len(world)``,
    ``for obstacle in world``, ``"table" in world`` and ``world["table"]`` work as
    for a mapping from names to :class:`Obstacle` (iteration yields obstacles).

    Args:
        obstacles: obstacles to start with.

    Raises:
        InvalidWorldError: two obstacles with one name.

    """

    def __init__(self, obstacles: Iterable[Obstacle] = ()) -> None:
        self._obstacles: dict[str, Obstacle] = {}
        for obstacle in obstacles:
            self.add(obstacle)

    def add(self, obstacle: Obstacle) -> Obstacle:
        """Add an obstacle made beforehand; returns it.

        Raises:
            InvalidWorldError: not an :class:`Obstacle`, or its name is taken.
        """
        if not isinstance(obstacle, Obstacle):
            raise InvalidWorldError(f"a world holds Obstacle objects, got {obstacle!r}")
        if obstacle.name in self._obstacles:
            raise InvalidWorldError(
                f"obstacle name {obstacle.name!r} is already in the world: choose another "
                f"name, or remove({obstacle.name!r}) first"
            )
        self._obstacles[obstacle.name] = obstacle
        return obstacle

    def add_box(self, name: str, size: Sequence[float], placement: Any = None) -> Obstacle:
        """Add a box of full edge lengths ``size`` = (x, y, z) [m], centred on its placement."""
        return self.add(Obstacle(name, "box", _sizes(size), placement))

    def add_sphere(self, name: str, radius: float, placement: Any = None) -> Obstacle:
        """Add a sphere of ``radius`` [m] centred on its placement."""
        return self.add(Obstacle(name, "sphere", (radius,), placement))

    def add_cylinder(
        self, name: str, radius: float, length: float, placement: Any = None
    ) -> Obstacle:
        """Add a cylinder of ``radius`` and ``length`` [m] along its local z axis, centred."""
        return self.add(Obstacle(name, "cylinder", (radius, length), placement))

    def add_capsule(
        self, name: str, radius: float, length: float, placement: Any = None
    ) -> Obstacle:
        """Add a capsule: a cylinder of ``radius``, ``length`` [m] along z, half-sphere caps."""
        return self.add(Obstacle(name, "capsule", (radius, length), placement))

    def add_mesh(
        self, name: str, path: str | os.PathLike[str], placement: Any = None, scale: Any = 1.0
    ) -> Obstacle:
        """Add a mesh file (STL, OBJ, DAE) loaded by coal, scaled by ``scale`` (1 or 3 factors).

        A relative ``path`` is taken from the current folder and stored absolute.
        """
        size = _sizes(scale)
        return self.add(Obstacle(name, "mesh", size, placement, os.fspath(path)))

    def remove(self, name: str) -> None:
        """Remove the obstacle called ``name``.

        Raises:
            InvalidWorldError: no obstacle has that name (the message lists the names).
        """
        del self._obstacles[self[name].name]

    @property
    def names(self) -> tuple[str, ...]:
        """The obstacles' names, in insertion order."""
        return tuple(self._obstacles)

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        """The obstacles, in insertion order."""
        return tuple(self._obstacles.values())

    def __len__(self) -> int:
        return len(self._obstacles)

    def __iter__(self) -> Iterator[Obstacle]:
        return iter(self.obstacles)

    def __contains__(self, name: object) -> bool:
        return name in self._obstacles

    def __getitem__(self, name: str) -> Obstacle:
        try:
            return self._obstacles[name]
        except (KeyError, TypeError):
            known = ", ".join(self._obstacles) or "none"
            raise InvalidWorldError(
                f"no obstacle called {name!r} in the world; its obstacles: {known}"
            ) from None

    def __repr__(self) -> str:
        return f"World({len(self)} obstacles: {', '.join(self._obstacles) or '-'})"

    def copy(self) -> World:
        """A new world with the same obstacles (obstacles are immutable, so they are shared)."""
        return World(self.obstacles)

    def geometry_objects(self, placement: Any = None) -> list[pin.GeometryObject]:
        """One Pinocchio geometry object per obstacle, fixed to the universe.

        Args:
            placement: the pose of the world's frame in the frame of the model the
                objects join (its universe): world coordinates ``p`` become
                ``placement.act(p)``. A robot passes its ``base_placement`` (targets
                and obstacles are both given in its base frame). Any placement
                argument; default the identity.

        Returns:
            Objects named ``"world/<name>"`` with parent joint and frame 0, placement
            ``placement * obstacle.placement``, a new coal geometry each, a grey
            ``meshColor``, and for meshes their ``meshPath`` and ``meshScale``.
        """
        base = as_placement(placement, "world placement")
        objects = []
        for obstacle in self._obstacles.values():
            obj = pin.GeometryObject(
                f"world/{obstacle.name}", 0, 0, base * obstacle.placement, obstacle.shape()
            )
            obj.meshColor = np.array(OBSTACLE_COLOR)
            if obstacle.kind == "mesh":
                obj.meshPath = str(obstacle.path)
                obj.meshScale = obstacle.mesh_scale
            objects.append(obj)
        return objects

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> World:
        """Read a world from a JSON file (format: see the module's documentation).

        Raises:
            InvalidWorldError: the file cannot be read, is not JSON, or an entry is
                wrong (unknown type, missing or unknown field, bad values, a mesh that
                cannot be loaded); the message names the file and the entry.
        """
        source = os.path.abspath(os.fspath(path))
        try:
            with open(source, encoding="utf-8") as stream:
                data = json.load(stream)
        except OSError as exc:
            raise InvalidWorldError(f"cannot read world file {source}: {exc.strerror}") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InvalidWorldError(f"world file {source} is not JSON: {exc}") from None
        entries = data.get("obstacles") if isinstance(data, dict) else data
        if not isinstance(entries, list):
            raise InvalidWorldError(
                f'world file {source} must hold {{"obstacles": [...]}} (a list of obstacles)'
            )
        world = cls()
        folder = os.path.dirname(source)
        for index, entry in enumerate(entries):
            label = entry.get("name") if isinstance(entry, dict) else None
            try:
                world.add(_obstacle_from_entry(entry, folder))
            except InvalidWorldError as exc:
                named = f" ({label!r})" if label is not None else ""
                raise InvalidWorldError(
                    f"world file {source}, obstacle {index}{named}: {exc}"
                ) from None
        return world

    def to_file(self, path: str | os.PathLike[str]) -> None:
        """Write the world as a JSON file that :meth:`from_file` reads back unchanged.

        Placements are written as ``position`` and ``rpy``; mesh paths relative to
        the file's folder.

        Raises:
            OutputPathError: the file cannot be written.
        """
        target = os.path.abspath(os.fspath(path))
        folder = os.path.dirname(target)
        entries = []
        for obstacle in self._obstacles.values():
            entry = obstacle.to_dict()
            if obstacle.path is not None:
                try:
                    entry["path"] = os.path.relpath(obstacle.path, folder)
                except ValueError:  # another drive: keep the absolute path
                    pass
            entries.append(entry)
        lines = ",\n".join("    " + json.dumps(entry) for entry in entries)
        text = '{"obstacles": [\n' + lines + "\n]}\n" if entries else '{"obstacles": []}\n'
        try:
            with open(target, "w", encoding="utf-8") as stream:
                stream.write(text)
        except OSError as exc:
            raise OutputPathError(target, str(exc.strerror), what="world file") from None

    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike[str],
        placement: Any = None,
        *,
        package_dirs: Sequence[str] = (),
    ) -> World:
        """The collision geometry of an environment URDF as obstacles.

        Every collision geometry of every link, placed at the model's neutral
        configuration, becomes one obstacle named ``"<link>/<k>"`` (the k-th
        collision element of that link, from 0). Boxes, spheres, cylinders and
        capsules stay primitives; meshes stay meshes (path and scale kept).

        Args:
            path: the URDF file; meshes are looked up beside it and in ``package_dirs``.
            placement: the URDF's root frame in the world's frame (default identity).
            package_dirs: further folders that ``package://`` mesh paths resolve against.

        Raises:
            InvalidWorldError: the file cannot be read as a URDF, a mesh is missing,
                or a geometry is of a kind a world cannot hold.
        """
        source = os.path.abspath(os.fspath(path))
        root = as_placement(placement, "URDF placement")
        dirs = [os.path.dirname(source), *map(os.fspath, package_dirs)]
        if not os.path.isfile(source):
            raise InvalidWorldError(f"environment URDF {source} does not exist: fix the path")
        try:
            model = pin.buildModelFromUrdf(source)
            geometry = pin.buildGeomFromUrdf(model, source, pin.COLLISION, package_dirs=dirs)
        except (ValueError, RuntimeError) as exc:
            reason = " ".join(str(exc).split("Error:")[0].split())
            raise InvalidWorldError(f"cannot read environment URDF {source}: {reason}") from None
        data, gdata = model.createData(), geometry.createData()
        pin.updateGeometryPlacements(model, data, geometry, gdata, pin.neutral(model))
        world = cls()
        counts: dict[str, int] = {}
        for obj, oMg in zip(geometry.geometryObjects, gdata.oMg):
            link = model.frames[obj.parentFrame].name
            name = f"{link}/{counts.get(link, 0)}"
            counts[link] = counts.get(link, 0) + 1
            primitive = _primitive_of(obj.geometry)
            if primitive is not None:
                world.add(Obstacle(name, primitive[0], primitive[1], root * oMg))
            elif isinstance(obj.geometry, coal.BVHModelBase) and obj.meshPath:
                scale = np.asarray(obj.meshScale, dtype=float)
                size = (scale[0],) if np.all(scale == scale[0]) else tuple(scale)
                world.add(Obstacle(name, "mesh", size, root * oMg, obj.meshPath))
            else:
                raise InvalidWorldError(
                    f"environment URDF {source}: link {link!r} has a collision geometry of "
                    f"type {type(obj.geometry).__name__}, which a world cannot hold "
                    "(use a box, sphere, cylinder, capsule or mesh)"
                )
        return world
