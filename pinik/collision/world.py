"""Static obstacles in the frame targets are given in: boxes, spheres, cylinders, capsules, meshes.

A :class:`World` is an ordered set of named :class:`Obstacle` objects. An
obstacle is a shape of :mod:`pinik.collision.shapes` (the family the grasp
objects belong to) with a name: the shape gives coal a new collision geometry
(:meth:`Obstacle.shape`), its entry of a world file and its drawing; the world
gives Pinocchio one ``pin.GeometryObject`` per obstacle
(:meth:`World.geometry_objects`), fixed to the universe, so that a robot's
collision checks can add them to its geometry model. A new kind of obstacle is
one class in :mod:`pinik.collision.shapes`.

A placement argument is any of: a ``pin.SE3``; a 4x4 homogeneous matrix; a
``(position, rpy)`` pair (roll, pitch, yaw [rad], as ``pin.rpy.rpyToMatrix``);
a ``(position, rotation)`` pair with a 3x3 rotation matrix; a position alone
(3 numbers [m]); or None (the identity). Numbers must be finite and a rotation
proper (orthonormal with determinant +1, to 1e-6; it is stored projected onto
the nearest exact rotation). See :func:`pinik.collision.placement.as_placement`.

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
from dataclasses import dataclass, field
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from pinik.collision.placement import as_placement, placement_from_entry
from pinik.collision.shapes import (
    SHAPES,
    Solid,
    entry_class,
    primitive_class,
    shape_class,
    size_tuple,
)
from pinik.core.errors import InvalidWorldError, OutputPathError

KINDS = tuple(SHAPES)
"""The obstacle kinds, as written in ``Obstacle.kind`` and in a file's ``"type"``."""

OBSTACLE_COLOR = (0.6, 0.6, 0.6, 1.0)
"""The RGBA colour of obstacle geometry objects (a neutral grey)."""


@dataclass(frozen=True)
class Obstacle:
    """One named static obstacle: a shape (:attr:`solid`) with a name, checked when it is made.

    Attributes:
        name: a non-empty name, unique in its world.
        kind: ``"box"``, ``"sphere"``, ``"cylinder"``, ``"capsule"`` or ``"mesh"``
            (a name of :data:`pinik.collision.shapes.SHAPES`).
        size: box: (x, y, z) full edge lengths [m]; sphere: (radius,) [m];
            cylinder and capsule: (radius, length) [m] (length along the local z
            axis, centred); mesh: (scale,) or (sx, sy, sz).
        placement: the obstacle's frame in the world's frame (the frame targets
            are given in); any placement argument (see :func:`as_placement`) is
            accepted and stored as a ``pin.SE3``.
        path: the mesh file (STL, OBJ, DAE, ... as coal loads them), stored
            absolute; None for the primitive kinds.
        solid: the shape of :mod:`pinik.collision.shapes` the obstacle is (made
            from the fields above; see :meth:`of` for the other way round).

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
    solid: Solid = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise InvalidWorldError(f"an obstacle needs a non-empty name, got {self.name!r}")
        label = f"obstacle {self.name!r}"
        cls = shape_class(self.kind, label)
        size = cls.checked_size(self.size, label)
        placement = as_placement(self.placement, f"{label} placement")
        try:
            solid = cls.from_size(size, placement, self.path)
        except InvalidWorldError as exc:
            raise InvalidWorldError(f"{label}: {exc}") from None
        object.__setattr__(self, "solid", solid)
        object.__setattr__(self, "size", solid.size)
        object.__setattr__(self, "placement", solid.placement)
        object.__setattr__(self, "path", solid.path)

    @classmethod
    def of(cls, name: str, solid: Solid) -> Obstacle:
        """The obstacle called ``name`` that is ``solid`` (e.g. a grasp object left on a table)."""
        return cls(name, solid.kind, solid.size, solid.placement, solid.path)

    @property
    def mesh_scale(self) -> np.ndarray:
        """The scale of each axis, (sx, sy, sz) (meshes; ones for the primitive kinds)."""
        return self.solid.mesh_scale

    def shape(self) -> coal.CollisionGeometry:
        """A new coal geometry of the obstacle, in its own frame (place it with ``placement``).

        Returns:
            ``coal.Box``, ``coal.Sphere``, ``coal.Cylinder``, ``coal.Capsule``, or the
            mesh loaded by ``coal.MeshLoader`` with its scale (a ``BVHModelOBBRSS``).
        """
        return self.solid.geometry()

    def to_dict(self) -> dict[str, Any]:
        """The obstacle as one entry of the JSON file format (mesh path absolute)."""
        return {"name": self.name, **self.solid.to_dict()}


def _obstacle_from_entry(entry: Any, folder: str) -> Obstacle:
    """One obstacle of a JSON file; mesh paths relative to ``folder``."""
    cls = entry_class(entry, leading=("name",))
    if "name" not in entry:
        raise InvalidWorldError(f"a {cls.kind} entry needs the field 'name'")
    placement = placement_from_entry(entry)
    size, path = cls.size_from_entry(entry, folder)
    return Obstacle(entry["name"], cls.kind, size, placement, path)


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
        return self.add(Obstacle(name, "box", size_tuple(size), placement))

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
        size = size_tuple(scale)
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
            obj = obstacle.solid.geometry_object(f"world/{obstacle.name}", base)
            obj.meshColor = np.array(OBSTACLE_COLOR)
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
            primitive = primitive_class(obj.geometry)
            if primitive is not None:
                world.add(
                    Obstacle(name, primitive.kind, primitive.size_of(obj.geometry), root * oMg)
                )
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
