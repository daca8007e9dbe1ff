"""Objects to grasp (box, cylinder, sphere with a placement) and fingertip goals on their surfaces.

:func:`grasp_goals` puts the thumb on one side of an object and the fingers on
the opposite side, spread along the object's vertical axis by the hand's finger
spacing, each goal lifted off the surface by the fingertip's radius so the pads
touch without pressing in. The shapes also give the coal geometry that the
collision check of a grasp uses.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin

from .errors import InvalidArgumentError
from .robot import find_frame

if TYPE_CHECKING:
    from .hand import Hand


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


def finger_spacing(hand: Hand) -> float:
    """Mean distance between the roots of neighbouring fingers [m]."""
    model = hand.model
    roots = [model.jointPlacements[hand.digits[f].own[0]].translation for f in hand.fingers]
    if len(roots) < 2:
        return 0.02
    return float(np.mean([np.linalg.norm(a - b) for a, b in zip(roots, roots[1:])]))


def fingertip_radius(hand: Hand, tip: str) -> float:
    """Radius of the sphere that ends a digit's last phalanx (0 if its geometry has none) [m]."""
    model = hand.model
    fid = find_frame(model, tip, "tip frame")
    joint = model.frames[fid].parentJoint
    tip_pos = model.frames[fid].placement.translation
    radii = [
        obj.geometry.radius
        for obj in hand.collision_model.geometryObjects
        if obj.parentJoint == joint
        and isinstance(obj.geometry, coal.Sphere)
        and np.linalg.norm(obj.placement.translation - tip_pos) < obj.geometry.radius + 1e-6
    ]
    return float(max(radii)) if radii else 0.0


def grasp_goals(
    obj: Shape,
    hand: Hand,
    *,
    side=(0.0, 1.0, 0.0),
    height: float | None = None,
    spacing: float | None = None,
    pad: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Thumb and finger goals on the surface of ``obj`` for ``hand`` (world frame).

    The thumb goes on the ``side`` of the object (a horizontal direction in the
    object's frame), the fingers on the opposite side, index highest and the last
    finger lowest, ``spacing`` apart along the object's z axis around ``height``.

    Args:
        obj: the object.
        hand: the hand (for the number of fingers, their spacing and fingertip radius).
        side: direction from the object's axis to the thumb, in the object frame.
        height: height of the grasp above the object's centre [m] (default: the centre).
        spacing: vertical distance between fingers [m] (default: the hand's root spacing).
        pad: distance of the tip frames from the surface [m] (default: each digit's
            fingertip radius, so the pads touch the surface).

    Returns:
        ``(thumb_goal (3,), finger_goals (fingers, 3))``.
    """
    side = np.asarray(side, dtype=float)
    side[2] = 0.0
    if np.linalg.norm(side) < 1e-9:
        raise InvalidArgumentError("side must have a horizontal component")
    side /= np.linalg.norm(side)
    n = len(hand.fingers)
    spacing = finger_spacing(hand) if spacing is None else float(spacing)
    pads = [fingertip_radius(hand, t) if pad is None else float(pad) for t in hand.tips]
    z0 = 0.0 if height is None else float(height)
    half = obj.height / 2
    zs = z0 + spacing * ((n - 1) / 2 - np.arange(n))
    if np.any(np.abs(zs) > half):
        raise InvalidArgumentError(
            f"the fingers span {spacing * (n - 1) * 1e3:.0f} mm around z = {z0:.3f} m, "
            f"more than the object's {obj.height * 1e3:.0f} mm"
        )
    thumb_z = float(np.mean(zs[: max(1, n // 2)]))
    thumb = side * (obj.surface_offset(thumb_z, side) + pads[0]) + np.array([0, 0, thumb_z])
    fingers = np.array(
        [
            -side * (obj.surface_offset(z, -side) + r) + np.array([0, 0, z])
            for z, r in zip(zs, pads[1:])
        ]
    )
    M = obj.placement
    return M.act(thumb), np.array([M.act(f) for f in fingers])
