"""Which closed form a chain allows: its joint axes as lines, and the family they make.

A six-joint revolute arm has closed-form inverse kinematics when its axes meet
or run parallel in the right places (the subproblem decompositions of Paden,
Kahan and IK-Geo; :mod:`pinik.kernels.analytic` solves them). This module reads
the axes off the chain the kernels use (itself read off the Pinocchio model,
:meth:`pinik.model.chain.Chain.from_model`) as lines at the zero configuration,
checks the relations to a tolerance, and names what it found
(:class:`KinematicFamily`, ``robot.kinematic_family``):

* a spherical wrist (axes 4, 5, 6 meet in one point) with axes 2 ∥ 3, or with
  axes 1 and 2 meeting;
* three parallel axes 2 ∥ 3 ∥ 4 with axes 5 and 6 meeting (UR-type);
* any of these read from the tip to the base (a spherical shoulder, ...);
* for a seven-joint arm, one joint which, held at any value, leaves a six-joint
  chain of one of these families (its solutions form curves swept by that joint).

A fixed tool transform after the last joint is part of the tip's placement at
zero, so it is folded in. Chains with prismatic or mimic joints, or other
geometry, are ``"general"``: the global search solves them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pinik.kernels.analytic import THREE_PARALLEL, WRIST_MEETING, WRIST_PARALLEL
from pinik.kernels.layout import AXIS_OFFSET, AXIS_PRISMATIC, AXIS_SCALING, LINK_TRANSLATION
from pinik.model.chain import Chain

TOLERANCE = 1e-6
"""How near axes must come to count as meeting [m], or as parallel [rad].

Answers are polished on the chain itself afterwards, so a URDF rounded to about
this much still gets exact solutions."""

FAMILY_NAMES = {
    WRIST_PARALLEL: "spherical wrist, axes 2 ∥ 3",
    WRIST_MEETING: "spherical wrist, axes 1 and 2 meet",
    THREE_PARALLEL: "axes 2 ∥ 3 ∥ 4, axes 5 and 6 meet",
}
"""What each family of :mod:`pinik.kernels.analytic` is called."""


@dataclass(frozen=True)
class Lines:
    """A revolute chain's joint axes as lines at the zero configuration, in the base frame.

    Attributes:
        axes: (n, 3) unit directions.
        points: (n, 3) a point on each axis (the joint's origin) [m].
        tip0: (4, 4) the tip's placement at zero.
    """

    axes: np.ndarray
    points: np.ndarray
    tip0: np.ndarray

    @classmethod
    def of(cls, chain: Chain) -> Lines:
        """The lines of ``chain``'s joints (its placements composed at zero)."""
        links = chain.links
        n = links.shape[0] - 1
        frame = np.eye(4)
        axes, points = np.empty((n, 3)), np.empty((n, 3))
        for k in range(n + 1):
            frame = frame @ _placement(links[k])
            if k < n:
                axes[k] = frame[:3, :3] @ chain.axes[k, :3]
                points[k] = frame[:3, 3]
        return cls(axes, points, frame)

    def reversed(self) -> Lines:
        """The chain read from the tip to the base, in the tip's frame at zero.

        Joint k of the reversed chain is joint n + 1 − k turned the other way:
        its solutions are this chain's with the joints in reverse order and negated,
        for the inverse target (the closed-form kernel maps them back).
        """
        inverse = np.linalg.inv(self.tip0)
        r, t = inverse[:3, :3], inverse[:3, 3]
        axes = (self.axes[::-1] @ r.T).copy()
        points = (self.points[::-1] @ r.T + t).copy()
        return Lines(axes, points, inverse)

    def holding(self, joint: int, angle: float) -> Lines:
        """The chain without ``joint``, held at ``angle`` [rad]: the joints after it turned."""
        turn = _turn(self.axes[joint], self.points[joint], angle)
        after = slice(joint + 1, None)
        axes = self.axes.copy()
        points = self.points.copy()
        axes[after] = axes[after] @ turn[:3, :3].T
        points[after] = points[after] @ turn[:3, :3].T + turn[:3, 3]
        keep = np.arange(len(axes)) != joint
        return Lines(
            np.ascontiguousarray(axes[keep]),
            np.ascontiguousarray(points[keep]),
            turn @ self.tip0,
        )


@dataclass(frozen=True)
class KinematicFamily:
    """What a chain's geometry allows: a closed form, and which one.

    Attributes:
        name: the family in words ("spherical wrist, axes 2 ∥ 3", ...), or
            ``"general"`` when no closed form applies.
        code: the family's code in :mod:`pinik.kernels.analytic`, or None.
        reversed: the closed form solves the chain read from the tip to the base.
        held_joint: for a seven-joint arm, the joint (0-based) swept over its range;
            each of its values leaves a six-joint chain of the family. None otherwise.
        reason: for ``"general"``, why (e.g. "a prismatic joint", "no decomposable
            axes"); empty for a family with a closed form.
    """

    name: str
    code: int | None = None
    reversed: bool = False
    held_joint: int | None = None
    reason: str = ""

    @property
    def closed_form(self) -> bool:
        """The chain's 6D targets have closed-form solutions."""
        return self.code is not None

    def __str__(self) -> str:
        if not self.closed_form:
            return f"general ({self.reason})" if self.reason else "general"
        words = self.name + (", read from the tip" if self.reversed else "")
        if self.held_joint is not None:
            words += f", joint {self.held_joint + 1} swept"
        return words


def find_family(chain: Chain, tolerance: float = TOLERANCE) -> KinematicFamily:
    """The family of ``chain``'s geometry (:class:`KinematicFamily`).

    Args:
        chain: the chain the kernels use.
        tolerance: how near axes must come to meet or be parallel [m, rad].
    """
    axes = chain.axes
    n = axes.shape[0]
    if n != chain.dof:
        return KinematicFamily(
            "general", reason=f"{n} joint axes for {chain.dof} coordinates (mimic joints)"
        )
    if np.any(axes[:, AXIS_PRISMATIC] > 0.5):
        return KinematicFamily("general", reason="a prismatic joint")
    if np.any(axes[:, AXIS_SCALING] != 1.0) or np.any(axes[:, AXIS_OFFSET] != 0.0):
        return KinematicFamily("general", reason="coupled joints")
    lines = Lines.of(chain)
    if n == 6:
        return six_joint_family(lines, tolerance)
    if n == 7:
        return seven_joint_family(lines, tolerance)
    return KinematicFamily("general", reason=f"{n} joints (closed forms are for 6 or 7)")


def six_joint_family(lines: Lines, tolerance: float = TOLERANCE) -> KinematicFamily:
    """The family of six lines, read from the base or else from the tip."""
    for backwards in (False, True):
        code = family_code(lines.reversed() if backwards else lines, tolerance)
        if code is not None:
            return KinematicFamily(FAMILY_NAMES[code], code, backwards)
    return KinematicFamily("general", reason="no decomposable axes")


def seven_joint_family(lines: Lines, tolerance: float = TOLERANCE) -> KinematicFamily:
    """The family of a seven-joint chain with one joint held (the first that works).

    A joint qualifies when the six-joint chain left is of one family whatever
    the held joint's angle (checked at three angles). The outer joints are
    tried first: they are the usual redundancy parameters (Panda: joint 7).
    """
    for joint in (6, 0, 2, 4, 1, 3, 5):
        found = [six_joint_family(lines.holding(joint, a), tolerance) for a in (0.0, 1.1, -2.3)]
        if found[0].closed_form and all(f == found[0] for f in found):
            f = found[0]
            return KinematicFamily(f.name, f.code, f.reversed, joint)
    return KinematicFamily("general", reason="7 joints, none of which held leaves a closed form")


def family_code(lines: Lines, tolerance: float = TOLERANCE) -> int | None:
    """The code of the family six lines read from the base make, or None."""
    axes, points = lines.axes, lines.points
    if meet(axes[3:], points[3:], tolerance):
        if parallel(axes[1:3], tolerance):
            return WRIST_PARALLEL
        if meet(axes[:2], points[:2], tolerance):
            return WRIST_MEETING
    if parallel(axes[1:4], tolerance) and meet(axes[4:], points[4:], tolerance):
        return THREE_PARALLEL
    return None


def parallel(axes: np.ndarray, tolerance: float = TOLERANCE) -> bool:
    """All the directions are parallel (or opposite) within ``tolerance`` [rad]."""
    return all(np.linalg.norm(np.cross(axes[0], a)) <= tolerance for a in axes[1:])


def meet(axes: np.ndarray, points: np.ndarray, tolerance: float = TOLERANCE) -> bool:
    """The lines (two or more, not all parallel) pass through one point within ``tolerance`` [m].

    Two of them may coincide (a wrist's first and last axes at the zero
    configuration): the point is then where the others cross them.
    """
    projections = np.eye(3) - axes[:, :, None] * axes[:, None, :]
    total = projections.sum(0)
    if np.linalg.cond(total) > 1e8:
        return False  # all parallel: no single point
    point = np.linalg.solve(total, np.einsum("kij,kj->i", projections, points))
    gaps = np.einsum("kij,kj->ki", projections, point - points)
    return bool(np.max(np.linalg.norm(gaps, axis=1)) <= tolerance)


def _placement(row: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = row[:LINK_TRANSLATION].reshape(3, 3)
    out[:3, 3] = row[LINK_TRANSLATION:]
    return out


def _turn(axis: np.ndarray, point: np.ndarray, angle: float) -> np.ndarray:
    """The rigid motion turning by ``angle`` about the line through ``point`` along ``axis``."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    r = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
    out = np.eye(4)
    out[:3, :3] = r
    out[:3, 3] = point - r @ point
    return out
