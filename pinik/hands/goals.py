"""Fingertip goals on the surface of an object to grasp (a :mod:`pinik.collision.shapes` shape).

:func:`grasp_goals` puts the thumb on one side of an object and the fingers on
the opposite side, spread along the object's vertical axis by the hand's finger
spacing, each goal lifted off the surface by the fingertip's radius so the pads
touch without pressing in. The shapes also give the coal geometry that the
collision check of a grasp uses.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import coal
import numpy as np

from pinik.collision.shapes import Shape
from pinik.core.errors import InvalidArgumentError
from pinik.model.frames import find_frame

if TYPE_CHECKING:
    from pinik.hands.hand import Hand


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
