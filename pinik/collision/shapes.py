"""Shapes with a placement (box, cylinder, sphere): the objects a hand grasps and carries.

Each gives its coal geometry for the collision checks of a grasp and of a
transport, and :func:`parse_object` reads one from a short text such as
``"box 0.05 0.05 0.2"``. Fingertip goals on their surfaces are
:mod:`pinik.hands.goals`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import coal
import numpy as np
import pinocchio as pin

from pinik.core.errors import InvalidArgumentError


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (value > 0 and np.isfinite(value)):
        raise InvalidArgumentError(f"{name} must be a positive length [m], got {value!r}")
    return value


@dataclass(frozen=True)
class Shape:
    """Base of the graspable shapes: a placement of the shape's centre in the world."""

    placement: pin.SE3 = field(default_factory=pin.SE3.Identity)

    def geometry(self):  # pragma: no cover - implemented by the shapes
        """The shape as a coal collision geometry."""
        raise NotImplementedError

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
    """A box of ``size`` (x, y, z) [m], centred at its placement."""

    size: tuple[float, float, float] = (0.05, 0.05, 0.1)

    def __post_init__(self) -> None:
        object.__setattr__(self, "size", tuple(_positive("box size", s) for s in self.size))

    def geometry(self):
        """The shape as coal's box."""
        return coal.Box(*self.size)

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
    """A cylinder of ``radius`` and ``length`` [m] along its placement's z axis."""

    radius: float = 0.03
    length: float = 0.12

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive("cylinder radius", self.radius))
        object.__setattr__(self, "length", _positive("cylinder length", self.length))

    def geometry(self):
        """The shape as coal's cylinder."""
        return coal.Cylinder(self.radius, self.length)

    def half_width(self, direction: np.ndarray) -> float:
        """The radius, in every horizontal direction."""
        return self.radius

    @property
    def height(self) -> float:
        """The cylinder's length [m]."""
        return self.length


@dataclass(frozen=True)
class Sphere(Shape):
    """A sphere of ``radius`` [m]."""

    radius: float = 0.04

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive("sphere radius", self.radius))

    def geometry(self):
        """The shape as coal's sphere."""
        return coal.Sphere(self.radius)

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


def parse_object(text: str, placement: pin.SE3 | None = None) -> Shape:
    """A shape from ``cylinder:R,H``, ``box:X,Y,Z`` or ``sphere:R`` (metres)."""
    kind, _, numbers = text.partition(":")
    try:
        values = [float(v) for v in numbers.split(",")] if numbers else []
    except ValueError:
        raise InvalidArgumentError(f"bad numbers in object {text!r}") from None
    placement = placement if placement is not None else pin.SE3.Identity()
    kinds = {"cylinder": (Cylinder, 2), "box": (Box, 3), "sphere": (Sphere, 1)}
    if kind not in kinds or len(values) != kinds[kind][1]:
        raise InvalidArgumentError(
            f"object {text!r}: use cylinder:RADIUS,LENGTH, box:X,Y,Z or sphere:RADIUS (metres)"
        )
    cls, _ = kinds[kind]
    if cls is Box:
        return Box(placement, (values[0], values[1], values[2]))
    if cls is Cylinder:
        return Cylinder(placement, values[0], values[1])
    return Sphere(placement, values[0])
