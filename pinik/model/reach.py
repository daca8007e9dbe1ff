"""A sound bound on where a serial chain's tip can be, from its link geometry alone.

The tip of a chain lies within a distance of its first joint that no
configuration can exceed: the sum of the lengths from joint to joint, plus the
travel of every prismatic joint. :func:`reach_bound` makes that bound tighter
in two ways that stay exact upper bounds:

* the first revolute joint turns everything after it about its axis, so the
  second joint's origin moves on a circle about that axis; the tip lies within
  the rest of the chain's reach of that circle (a solid torus, which leaves out
  a hole about the axis when the circle is wider than the rest's reach);
* across a revolute joint, the largest distance spanned by the link before it
  and the link after it is known exactly: the link after turns about the joint's
  axis, so only its component across the axis can line up with the link before
  (``sqrt((a∥ + b∥)² + (|a⊥| + |b⊥|)²)`` instead of ``|a| + |b|``). The chain is
  cut into single links and such pairs, whichever sums least.

A target position farther than the bound from the circle cannot be reached by
any configuration inside the joint box the strokes were read from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pinik.kernels.layout import AXIS_PRISMATIC, LINK_ROTATION, LINK_TRANSLATION

__all__ = ["ReachBound", "reach_bound"]


@dataclass(frozen=True)
class ReachBound:
    """Every tip position lies within ``radius`` of a circle (a point when ``ring`` is 0).

    Attributes:
        center: the circle's centre, in the frame targets are given in [m] (3,).
        axis: the circle's axis (unit), the first joint's; zeros when the first
            joint slides (the bound is then a ball about ``center``) (3,).
        ring: the circle's radius [m].
        radius: the largest distance of the tip from the circle [m].
    """

    center: np.ndarray
    axis: np.ndarray
    ring: float
    radius: float
    _plain: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # centre and axis as plain floats: a solve asks beyond() of every target
        plain = (*np.asarray(self.center, float).tolist(), *np.asarray(self.axis, float).tolist())
        object.__setattr__(self, "_plain", plain)

    def beyond(self, position: np.ndarray) -> float:
        """How far ``position`` lies outside the bound [m] (≤ 0: inside).

        No configuration brings the tip closer to ``position`` than this.
        """
        x, y, z = position.tolist() if isinstance(position, np.ndarray) else position
        cx, cy, cz, ax, ay, az = self._plain
        x, y, z = x - cx, y - cy, z - cz
        along = x * ax + y * ay + z * az
        across = math.sqrt(max(x * x + y * y + z * z - along * along, 0.0))
        return math.hypot(along, across - self.ring) - self.radius

    def beyond_each(self, positions: np.ndarray) -> np.ndarray:
        """:meth:`beyond` of each row of ``positions`` (n, 3) [m], at once."""
        x = np.asarray(positions, float) - self.center
        along = x @ self.axis
        across = np.sqrt(np.maximum(np.einsum("ij,ij->i", x, x) - along * along, 0.0))
        return np.hypot(along, across - self.ring) - self.radius

    @property
    def max_distance(self) -> float:
        """The largest distance from ``center`` the bound allows [m]."""
        return self.ring + self.radius


def reach_bound(links: np.ndarray, axes: np.ndarray, strokes: np.ndarray) -> ReachBound:
    """The reach bound of a chain from its kernel arrays (see the module's text).

    Args:
        links: the chain's placements (n + 1, LINK_SIZE): joint k in joint k − 1
            (joint 0 in the base frame of the targets), the tip in the last joint.
        axes: the joints' axes (n, AXIS_SIZE), each in its own joint frame.
        strokes: the largest travel of each prismatic joint, in chain order [m].
    """
    rotations = links[:, LINK_ROTATION:LINK_TRANSLATION].reshape(-1, 3, 3)
    shifts = links[:, LINK_TRANSLATION:]
    slides = axes[:, AXIS_PRISMATIC] > 0.5
    travel = float(np.sum(strokes))
    center = shifts[0].copy()
    if slides[0] or len(axes) == 1:
        rest = _chain_span(rotations, shifts, axes, slides, 1)
        return ReachBound(center, np.zeros(3), 0.0, rest + travel)
    axis = rotations[0] @ axes[0, :3]
    axis = axis / np.linalg.norm(axis)
    second = rotations[0] @ shifts[1]  # the second joint's origin, before the first turns
    along = float(second @ axis)
    ring = float(np.linalg.norm(second - along * axis))
    rest = _chain_span(rotations, shifts, axes, slides, 2)
    return ReachBound(center + along * axis, axis, ring, rest + travel)


def _chain_span(
    rotations: np.ndarray, shifts: np.ndarray, axes: np.ndarray, slides: np.ndarray, first: int
) -> float:
    """Largest distance from joint ``first − 1``'s origin to the tip, without prismatic travel [m].

    ``best[k]`` bounds the span of the links k … n (link k: joint k − 1 to joint k,
    link n: the last joint to the tip): a single link, or link k and k + 1 paired
    across the revolute joint k (:func:`_pair_span`), whichever gives the smaller sum.
    """
    n = shifts.shape[0] - 1
    best = np.zeros(n + 2)
    for k in range(n, first - 1, -1):
        best[k] = np.linalg.norm(shifts[k]) + best[k + 1]
        if k < n and not slides[k]:
            paired = _pair_span(rotations[k], shifts[k], shifts[k + 1], axes[k, :3])
            best[k] = min(best[k], paired + best[k + 2])
    return float(best[first])


def _pair_span(
    rotation: np.ndarray, before: np.ndarray, after: np.ndarray, axis: np.ndarray
) -> float:
    """Largest length of ``before + R·Rot(axis, q)·after`` over q (exact) [m].

    ``before`` is the link into a revolute joint (in the frame before it), ``rotation``
    the joint's placement rotation, ``after`` the next link in the joint's frame,
    where ``axis`` is the joint's axis.
    """
    a = rotation.T @ before  # the link before, in the joint's frame
    u = axis / np.linalg.norm(axis)
    a_along, b_along = float(a @ u), float(after @ u)
    a_across = float(np.linalg.norm(a - a_along * u))
    b_across = float(np.linalg.norm(after - b_along * u))
    return float(np.hypot(a_along + b_along, a_across + b_across))
