"""One family of shapes: the obstacles of a world and the objects a hand grasps.

Each kind of shape is one class (:class:`Box`, :class:`Sphere`,
:class:`Cylinder`, :class:`Capsule`, :class:`Mesh`) with a placement of its
centre (its frame) and its size, and it knows

* its coal collision geometry (:meth:`Solid.geometry`) and the Pinocchio
  geometry object that carries it (:meth:`Solid.geometry_object`);
* its dict form, the entry of a world file (:meth:`Solid.to_dict`,
  :func:`solid_from_dict`);
* what a meshcat scene draws (:meth:`Solid.drawing`).

:class:`Shape` is the part of the family a hand can grasp (:class:`Box`,
:class:`Cylinder`, :class:`Sphere`): it also knows its surface around its z
axis, where fingertip goals go (:mod:`pinik.hands.goals`). A
:class:`pinik.Obstacle` is a shape with a name. A new kind of shape is one
class here and one entry of :data:`SHAPES`.

Sizes follow coal's conventions: a box has full edge lengths (x, y, z) [m]; a
sphere a radius [m]; a cylinder and a capsule a radius and a length [m] along
their local z axis, centred on their placement (a capsule's length is that of
its cylindrical part, without the two half-spheres); a mesh a scale, one factor
or three (sx, sy, sz), applied to the file's coordinates.

:func:`parse_object` reads a grasp object from a short text such as
``"box:0.05,0.05,0.2"``.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import coal
import numpy as np
import pinocchio as pin

from pinik.collision.placement import (
    PLACEMENT_FIELDS,
    finite_array,
    placement_entry,
    placement_from_entry,
)
from pinik.core.errors import InvalidArgumentError, InvalidWorldError


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (value > 0 and np.isfinite(value)):
        raise InvalidArgumentError(f"{name} must be a positive length [m], got {value!r}")
    return value


def size_tuple(value: Any) -> tuple[Any, ...]:
    """A size or scale argument as a tuple (a single number as a 1-tuple), checked later."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        return (value,)
    return tuple(value)


def _required(entry: dict[str, Any], name: str, kind: str) -> Any:
    if name not in entry:
        raise InvalidWorldError(f"a {kind} entry needs the field {name!r}")
    return entry[name]


def _no_path(kind: str, path: str | None) -> None:
    if path is not None:
        raise InvalidWorldError(
            f"a {kind} has no mesh path (got {path!r}); use kind 'mesh' for a mesh file"
        )


def _y_to_z():
    """The 4x4 transform that turns meshcat's cylinders (along y) onto z."""
    import meshcat.transformations as tf

    return tf.rotation_matrix(np.pi / 2, [1, 0, 0])


@dataclass(frozen=True)
class Solid:
    """Base of every shape: the placement of the shape's centre (its frame) in the world.

    Class attributes (one set per kind):
        kind: the name of the kind, as in a world file's ``"type"``.
        size_form: what :attr:`size` holds, for error messages.
        size_counts: how many numbers :attr:`size` may have.
        file_fields: the kind's fields in a world file (besides ``type`` and the placement).
        coal_type: the coal class of the geometry (None: not a primitive).
    """

    placement: pin.SE3 = field(default_factory=pin.SE3.Identity)

    kind: ClassVar[str] = ""
    size_form: ClassVar[str] = ""
    size_counts: ClassVar[tuple[int, ...]] = ()
    file_fields: ClassVar[tuple[str, ...]] = ()
    coal_type: ClassVar[type | None] = None

    @property
    def size(self) -> tuple[float, ...]:  # pragma: no cover - implemented by the shapes
        """The size in :attr:`size_form` (e.g. a sphere's ``(radius,)``)."""
        raise NotImplementedError

    @property
    def path(self) -> str | None:
        """The mesh file (meshes only; None for the primitives)."""
        return None

    @property
    def mesh_scale(self) -> np.ndarray:
        """The scale of each axis, (sx, sy, sz) (meshes; ones for the primitives)."""
        return np.ones(3)

    @classmethod
    def checked_size(cls, size: Any, what: str) -> tuple[float, ...]:
        """``size`` as positive finite numbers of this kind's count, or an error naming ``what``.

        Raises:
            InvalidWorldError: not numbers, NaN or infinite, the wrong count, or not positive.
        """
        array = finite_array(size, f"{what} ({cls.kind}) size").reshape(-1)
        if array.size not in cls.size_counts or np.any(array <= 0.0):
            raise InvalidWorldError(
                f"{what}: a {cls.kind} size must be {cls.size_form}, all positive, got {size!r}"
            )
        return tuple(float(s) for s in array)

    @classmethod
    def from_size(
        cls, size: tuple[float, ...], placement: pin.SE3, path: str | None = None
    ) -> Solid:
        """The shape of a checked ``size`` (see :meth:`checked_size`) at ``placement``.

        Raises:
            InvalidWorldError: a ``path`` for a kind that is not a mesh.
        """
        _no_path(cls.kind, path)
        return cls(placement, *size)

    @classmethod
    def size_of(cls, geometry: coal.CollisionGeometry) -> tuple[float, ...]:  # pragma: no cover
        """The size of a coal geometry of :attr:`coal_type` (a URDF's primitive)."""
        raise NotImplementedError

    def geometry(self) -> coal.CollisionGeometry:  # pragma: no cover - implemented by the shapes
        """A new coal geometry of the shape, in its own frame (place it with ``placement``)."""
        raise NotImplementedError

    def geometry_object(self, name: str, frame: pin.SE3) -> pin.GeometryObject:
        """A Pinocchio geometry object of the shape, fixed to the universe (joint and frame 0).

        Args:
            name: the object's name.
            frame: the pose of the shape's world frame in the model's universe; the
                object's placement is ``frame * placement``.
        """
        return pin.GeometryObject(name, 0, 0, frame * self.placement, self.geometry())

    def size_entry(self) -> dict[str, Any]:
        """The kind's fields of the dict form (e.g. ``{"radius": 0.05}``)."""
        return dict(zip(self.file_fields, self.size))

    @classmethod
    def size_from_entry(
        cls, entry: dict[str, Any], folder: str
    ) -> tuple[tuple[Any, ...], str | None]:
        """The size (unchecked) and mesh path of a dict form's entry (paths relative to ``folder``).

        Raises:
            InvalidWorldError: a field of the kind is missing.
        """
        return tuple(_required(entry, name, cls.kind) for name in cls.file_fields), None

    def to_dict(self) -> dict[str, Any]:
        """The dict form: ``type``, the kind's fields, ``position`` and ``rpy`` (or ``quaternion``).

        This is a world file's obstacle entry without its name (a mesh path is absolute).
        """
        return {"type": self.kind, **self.size_entry(), **placement_entry(self.placement)}

    def drawing(self) -> tuple[Any, np.ndarray]:  # pragma: no cover - implemented by the shapes
        """What a meshcat scene draws: the meshcat geometry, and the 4x4 transform to it.

        The transform takes the drawn geometry's frame to the shape's frame (meshcat's
        cylinders run along y, coal's along z).
        """
        raise NotImplementedError


@dataclass(frozen=True)
class Shape(Solid):
    """Base of the shapes a hand grasps: a solid that knows its surface around its z axis."""

    def half_width(self, direction: np.ndarray) -> float:  # pragma: no cover
        """Distance from the centre to the surface along a horizontal unit direction.

        ``direction`` is in the object frame.
        """
        raise NotImplementedError

    @property
    def height(self) -> float:  # pragma: no cover
        """Extent along the object's z axis [m]."""
        raise NotImplementedError

    def surface_offset(self, z: float, direction: np.ndarray) -> float:
        """Distance from the axis to the surface at height z along ``direction`` (object frame)."""
        return self.half_width(direction)


@dataclass(frozen=True)
class Box(Shape):
    """A box of ``size`` (x, y, z) full edge lengths [m], centred at its placement."""

    size: tuple[float, float, float] = (0.05, 0.05, 0.1)

    kind: ClassVar[str] = "box"
    size_form: ClassVar[str] = "(x, y, z) full edge lengths [m]"
    size_counts: ClassVar[tuple[int, ...]] = (3,)
    file_fields: ClassVar[tuple[str, ...]] = ("size",)
    coal_type: ClassVar[type | None] = coal.Box

    def __post_init__(self) -> None:
        object.__setattr__(self, "size", tuple(_positive("box size", s) for s in self.size))

    @classmethod
    def from_size(
        cls, size: tuple[float, ...], placement: pin.SE3, path: str | None = None
    ) -> Solid:
        """The box of edge lengths ``size`` at ``placement``."""
        _no_path(cls.kind, path)
        return cls(placement, (size[0], size[1], size[2]))

    @classmethod
    def size_of(cls, geometry: coal.CollisionGeometry) -> tuple[float, ...]:
        """The edge lengths: twice coal's half sides."""
        return tuple(2.0 * np.asarray(geometry.halfSide, dtype=float))

    def geometry(self) -> coal.CollisionGeometry:
        """The shape as coal's box."""
        return coal.Box(*self.size)

    def size_entry(self) -> dict[str, Any]:
        """``{"size": [x, y, z]}``."""
        return {"size": list(self.size)}

    @classmethod
    def size_from_entry(
        cls, entry: dict[str, Any], folder: str
    ) -> tuple[tuple[Any, ...], str | None]:
        """The entry's ``size`` (three edge lengths)."""
        return size_tuple(_required(entry, "size", cls.kind)), None

    def drawing(self) -> tuple[Any, np.ndarray]:
        """A meshcat box of the same edge lengths."""
        import meshcat.geometry as g

        return g.Box(list(self.size)), np.eye(4)

    def half_width(self, direction: np.ndarray) -> float:
        """Distance to the side faces along ``direction`` (the nearer face's)."""
        d = np.abs(np.asarray(direction, float))
        hx, hy = self.size[0] / 2, self.size[1] / 2
        return float(
            min(hx / d[0] if d[0] > 1e-12 else np.inf, hy / d[1] if d[1] > 1e-12 else np.inf)
        )

    @property
    def height(self) -> float:
        """The box's z size [m]."""
        return self.size[2]


@dataclass(frozen=True)
class Cylinder(Shape):
    """A cylinder of ``radius`` and ``length`` [m] along its placement's z axis, centred."""

    radius: float = 0.03
    length: float = 0.12

    kind: ClassVar[str] = "cylinder"
    size_form: ClassVar[str] = "(radius, length) [m]"
    size_counts: ClassVar[tuple[int, ...]] = (2,)
    file_fields: ClassVar[tuple[str, ...]] = ("radius", "length")
    coal_type: ClassVar[type | None] = coal.Cylinder

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive("cylinder radius", self.radius))
        object.__setattr__(self, "length", _positive("cylinder length", self.length))

    @property
    def size(self) -> tuple[float, ...]:
        """``(radius, length)`` [m]."""
        return (self.radius, self.length)

    @classmethod
    def size_of(cls, geometry: coal.CollisionGeometry) -> tuple[float, ...]:
        """The radius and length (twice coal's half length)."""
        return (float(geometry.radius), 2.0 * float(geometry.halfLength))

    def geometry(self) -> coal.CollisionGeometry:
        """The shape as coal's cylinder."""
        return coal.Cylinder(self.radius, self.length)

    def drawing(self) -> tuple[Any, np.ndarray]:
        """A meshcat cylinder, turned from meshcat's y axis onto z."""
        import meshcat.geometry as g

        return g.Cylinder(self.length, self.radius), _y_to_z()

    def half_width(self, direction: np.ndarray) -> float:
        """The radius, in every horizontal direction."""
        return self.radius

    @property
    def height(self) -> float:
        """The cylinder's length [m]."""
        return self.length


@dataclass(frozen=True)
class Sphere(Shape):
    """A sphere of ``radius`` [m] centred at its placement."""

    radius: float = 0.04

    kind: ClassVar[str] = "sphere"
    size_form: ClassVar[str] = "(radius,) [m]"
    size_counts: ClassVar[tuple[int, ...]] = (1,)
    file_fields: ClassVar[tuple[str, ...]] = ("radius",)
    coal_type: ClassVar[type | None] = coal.Sphere

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive("sphere radius", self.radius))

    @property
    def size(self) -> tuple[float, ...]:
        """``(radius,)`` [m]."""
        return (self.radius,)

    @classmethod
    def size_of(cls, geometry: coal.CollisionGeometry) -> tuple[float, ...]:
        """The radius."""
        return (float(geometry.radius),)

    def geometry(self) -> coal.CollisionGeometry:
        """The shape as coal's sphere."""
        return coal.Sphere(self.radius)

    def drawing(self) -> tuple[Any, np.ndarray]:
        """A meshcat sphere."""
        import meshcat.geometry as g

        return g.Sphere(self.radius), np.eye(4)

    def half_width(self, direction: np.ndarray) -> float:
        """The radius, in every horizontal direction."""
        return self.radius

    @property
    def height(self) -> float:
        """The diameter [m]."""
        return 2 * self.radius

    def surface_offset(self, z: float, direction: np.ndarray) -> float:
        """Radius of the sphere's horizontal circle at height z [m]."""
        return float(np.sqrt(max(self.radius**2 - z * z, 0.0)))


@dataclass(frozen=True)
class Capsule(Solid):
    """A capsule: a cylinder of ``radius``, ``length`` [m] along z, capped by half-spheres.

    ``length`` is that of the cylindrical part; the capsule is ``length + 2 radius`` long.
    """

    radius: float = 0.02
    length: float = 0.1

    kind: ClassVar[str] = "capsule"
    size_form: ClassVar[str] = "(radius, length) [m]"
    size_counts: ClassVar[tuple[int, ...]] = (2,)
    file_fields: ClassVar[tuple[str, ...]] = ("radius", "length")
    coal_type: ClassVar[type | None] = coal.Capsule

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive("capsule radius", self.radius))
        object.__setattr__(self, "length", _positive("capsule length", self.length))

    @property
    def size(self) -> tuple[float, ...]:
        """``(radius, length)`` [m]."""
        return (self.radius, self.length)

    @classmethod
    def size_of(cls, geometry: coal.CollisionGeometry) -> tuple[float, ...]:
        """The radius and length (twice coal's half length)."""
        return (float(geometry.radius), 2.0 * float(geometry.halfLength))

    def geometry(self) -> coal.CollisionGeometry:
        """The shape as coal's capsule."""
        return coal.Capsule(self.radius, self.length)

    def drawing(self) -> tuple[Any, np.ndarray]:
        """Pinocchio's capsule mesh for meshcat, along z like coal's."""
        from pinocchio.visualize.meshcat_visualizer import createCapsule

        return createCapsule(self.length, self.radius), np.eye(4)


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


_MESHCAT_LOADERS = {".stl": "StlMeshGeometry", ".obj": "ObjMeshGeometry", ".dae": "DaeMeshGeometry"}
"""The mesh files meshcat reads itself, by suffix (the class of ``meshcat.geometry``)."""


@dataclass(frozen=True)
class Mesh(Solid):
    """A mesh file (STL, OBJ, DAE, ... as coal loads them), scaled, placed: an obstacle only.

    Attributes:
        path: the file, stored absolute (a relative path is taken from the current folder).
        scale: one factor or three (sx, sy, sz), applied to the file's coordinates.

    Raises:
        InvalidWorldError: no path, a missing file, a file coal cannot load, or a
            scale that is not one or three positive numbers.
    """

    path: str = ""
    scale: tuple[float, ...] = (1.0,)

    kind: ClassVar[str] = "mesh"
    size_form: ClassVar[str] = "(scale,) or (sx, sy, sz)"
    size_counts: ClassVar[tuple[int, ...]] = (1, 3)
    file_fields: ClassVar[tuple[str, ...]] = ("path", "scale")

    def __post_init__(self) -> None:
        object.__setattr__(self, "scale", self.checked_size(size_tuple(self.scale), "mesh scale"))
        path = self.path
        if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
            raise InvalidWorldError(
                f"a mesh needs the path of its file (STL, OBJ, DAE), got {path!r}"
            )
        path = os.path.abspath(os.fspath(path))
        if not os.path.isfile(path):
            raise InvalidWorldError(f"mesh file {path} does not exist: fix the path")
        try:
            _load_mesh(path, self.mesh_scale)
        except ValueError as exc:
            raise InvalidWorldError(
                f"coal cannot load mesh file {path} ({_coal_reason(exc)}): give an STL, OBJ or "
                "DAE file with triangles"
            ) from None
        object.__setattr__(self, "path", path)

    @property
    def size(self) -> tuple[float, ...]:
        """The scale, ``(s,)`` or ``(sx, sy, sz)``."""
        return self.scale

    @property
    def mesh_scale(self) -> np.ndarray:
        """The scale of each axis, (sx, sy, sz)."""
        return np.broadcast_to(np.asarray(self.scale, dtype=float), (3,)).copy()

    @classmethod
    def from_size(
        cls, size: tuple[float, ...], placement: pin.SE3, path: str | None = None
    ) -> Solid:
        """The mesh of file ``path`` scaled by ``size``, at ``placement``."""
        return cls(placement, path, size)  # type: ignore[arg-type]

    def geometry(self) -> coal.CollisionGeometry:
        """The mesh loaded by ``coal.MeshLoader`` with its scale (a ``BVHModelOBBRSS``)."""
        return _load_mesh(self.path, self.mesh_scale)

    def geometry_object(self, name: str, frame: pin.SE3) -> pin.GeometryObject:
        """The Pinocchio geometry object, with the file's ``meshPath`` and ``meshScale``."""
        obj = super().geometry_object(name, frame)
        obj.meshPath = self.path
        obj.meshScale = self.mesh_scale
        return obj

    def size_entry(self) -> dict[str, Any]:
        """``{"path": ..., "scale": s}`` (or ``[sx, sy, sz]``); the path absolute."""
        return {
            "path": self.path,
            "scale": self.scale[0] if len(self.scale) == 1 else list(self.scale),
        }

    @classmethod
    def size_from_entry(
        cls, entry: dict[str, Any], folder: str
    ) -> tuple[tuple[Any, ...], str | None]:
        """The entry's ``scale`` (default 1) and ``path`` (relative to ``folder`` or absolute)."""
        raw = _required(entry, "path", cls.kind)
        if not isinstance(raw, str):
            raise InvalidWorldError(f"a mesh 'path' must be a string, got {raw!r}")
        return size_tuple(entry.get("scale", 1.0)), os.path.join(folder, os.path.expanduser(raw))

    def drawing(self) -> tuple[Any, np.ndarray]:
        """The file as meshcat loads it, scaled (other formats: the triangles coal loaded)."""
        import meshcat.geometry as g
        from pinocchio.visualize.meshcat_visualizer import loadMesh

        loader = _MESHCAT_LOADERS.get(Path(self.path).suffix.lower())
        if loader is None:  # a format meshcat cannot read: the triangles coal loaded
            return loadMesh(self.geometry()), np.eye(4)
        return getattr(g, loader).from_file(self.path), np.diag([*self.mesh_scale, 1.0])


SHAPES: dict[str, type[Solid]] = {cls.kind: cls for cls in (Box, Sphere, Cylinder, Capsule, Mesh)}
"""Every kind of shape, by the name a world file gives it as ``"type"``."""


def entry_class(entry: Any, leading: tuple[str, ...] = ()) -> type[Solid]:
    """The class of a dict form's entry, its fields checked (``leading``: further allowed fields).

    Raises:
        InvalidWorldError: not a dict, an unknown or missing ``type``, or a field the
            kind does not have (a misspelt field is not silently ignored).
    """
    if not isinstance(entry, dict):
        raise InvalidWorldError(f"an obstacle entry must be a JSON object, got {entry!r}")
    kind = entry.get("type")
    if kind not in SHAPES:
        raise InvalidWorldError(
            f"unknown or missing 'type' {kind!r}; the types are {tuple(SHAPES)}"
        )
    cls = SHAPES[kind]
    allowed = (*leading, "type", *PLACEMENT_FIELDS, *cls.file_fields)
    unknown = sorted(set(entry) - set(allowed))
    if unknown:
        raise InvalidWorldError(
            f"unknown field(s) {', '.join(unknown)} for a {kind}; the fields are "
            f"{', '.join(allowed)}"
        )
    return cls


def solid_from_dict(entry: Any, folder: str | os.PathLike[str] = ".") -> Solid:
    """The shape of a dict form (:meth:`Solid.to_dict`), mesh paths relative to ``folder``.

    Raises:
        InvalidWorldError: not a dict, an unknown ``type``, a field the kind does not
            have, a missing field, or bad values.
    """
    cls = entry_class(entry)
    placement = placement_from_entry(entry)
    size, path = cls.size_from_entry(entry, os.fspath(folder))
    return cls.from_size(cls.checked_size(size, cls.kind), placement, path)


def shape_class(kind: Any, what: str = "shape") -> type[Solid]:
    """The class of the shapes of ``kind`` (a name of :data:`SHAPES`).

    Args:
        kind: the name of the kind.
        what: how the error message names the shape (e.g. ``obstacle 'table'``).

    Raises:
        InvalidWorldError: an unknown kind (the message lists the kinds).
    """
    cls = SHAPES.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise InvalidWorldError(f"{what}: unknown kind {kind!r}; the kinds are {', '.join(SHAPES)}")
    return cls


def primitive_class(geometry: coal.CollisionGeometry) -> type[Solid] | None:
    """The class of the shapes whose coal geometry is of ``geometry``'s type (None: none is)."""
    return next((c for c in SHAPES.values() if c.coal_type is type(geometry)), None)


def parse_object(text: str, placement: pin.SE3 | None = None) -> Shape:
    """A grasp object from ``cylinder:R,H``, ``box:X,Y,Z`` or ``sphere:R`` (metres)."""
    kind, _, numbers = text.partition(":")
    try:
        values = [float(v) for v in numbers.split(",")] if numbers else []
    except ValueError:
        raise InvalidArgumentError(f"bad numbers in object {text!r}") from None
    placement = placement if placement is not None else pin.SE3.Identity()
    cls: type[Shape] | None = {"cylinder": Cylinder, "box": Box, "sphere": Sphere}.get(kind)
    if cls is None or len(values) not in cls.size_counts:
        raise InvalidArgumentError(
            f"object {text!r}: use cylinder:RADIUS,LENGTH, box:X,Y,Z or sphere:RADIUS (metres)"
        )
    return cls.from_size(tuple(values), placement)  # type: ignore[return-value]
