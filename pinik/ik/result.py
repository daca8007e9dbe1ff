r"""What :func:`pinik.solve` answers: :class:`IKResult` and its :class:`Solution`\ s.

:func:`assemble` packages the minima of a search as a result: reached ones best
first, pairwise ``distinct`` apart, else the closest configuration found.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pinik.ik.options import ANSWERED_IN_CLOSED_FORM, CLOSED_FORM, GLOBAL_SEARCH
from pinik.ik.settings import Settings
from pinik.ik.targets import Target
from pinik.kernels.analytic import COST_RESOLUTION
from pinik.model.robot import Robot
from pinik.search.minimize import Minimum, SearchResult, SearchStats, distinct_rows


@dataclass(frozen=True)
class Solution:
    """One joint configuration for a target.

    Attributes:
        q: the Pinocchio configuration (plug it into ``robot.model``).
        position_error: distance of the tip from the target position [m].
        orientation_error: rotation angle to the target orientation, or tilt of an
            upright target [rad]; 0 for position targets.
        cost: the paper's objective O_k / O_o at ``q`` (without the repulsion).
        reached: both errors are within the tolerances (and, when collisions were
            checked, no checked pair is closer than the clearance asked for).
        clearance: with collision checking, the smallest signed distance of the
            robot to the world and to itself [m] (negative: penetration); else None.
        target_errors: for a target set, every term's errors
            (:class:`pinik.ik.targetset.TargetError`); ``position_error`` and
            ``orientation_error`` are then the largest over the terms. None for one target.
        angles: one joint value per degree of freedom, :meth:`pinik.Robot.angles` of
            ``q`` [rad or m] (a continuous joint: its angle, not cos and sin).
    """

    q: np.ndarray
    position_error: float
    orientation_error: float
    cost: float
    reached: bool
    clearance: float | None = None
    target_errors: tuple | None = None
    angles: np.ndarray | None = None

    def to_dict(self) -> dict:
        """The solution as a JSON-ready dictionary, its keys the names of the attributes.

        ``clearance`` is None where nothing was near enough to measure (JSON has no
        infinity); ``clearance``, ``target_errors`` and ``angles`` are left out when unset.
        """
        out: dict[str, Any] = {"q": [float(v) for v in self.q]}
        if self.angles is not None:
            out["angles"] = [float(v) for v in self.angles]
        out.update(
            position_error=self.position_error,
            orientation_error=self.orientation_error,
            cost=self.cost,
            reached=self.reached,
        )
        if self.clearance is not None:
            out["clearance"] = json_distance(self.clearance)
        if self.target_errors is not None:
            out["target_errors"] = [e.to_dict() for e in self.target_errors]
        return out


def json_distance(distance: float) -> float | None:
    """A distance [m] for JSON, which has no infinity: None where nothing was near (inf)."""
    return None if math.isinf(distance) else float(distance)


REACHED = "reached"
"""Status of a result with a solution."""
OUT_OF_REACH = "out_of_reach"
"""Status of a result without one: no configuration met the tolerances."""
ONLY_IN_COLLISION = "only_in_collision"
"""Status of a result without one: configurations met the tolerances, all of them in collision."""


@dataclass(frozen=True)
class IKResult:
    """The answer of :func:`solve`.

    Attributes:
        reached: at least one configuration meets the tolerances.
        best: the best solution, or the closest configuration when not reached.
        solutions: reached configurations, best first (lowest cost; costs within
            :data:`COST_RESOLUTION` are equal, and equal closed-form answers come
            nearest the middle of the joint ranges first), pairwise ``distinct``
            apart (empty when not reached).
        target: the target solved for.
        stats: how the global search went (rounds, samples, local searches,
            successful ones, stop reason, time of the whole call); see
            :class:`pinik.search.minimize.SearchStats`. The configurations are in
            ``solutions`` and ``best``, as Pinocchio ``q``.
        status: why: :data:`REACHED` (``"reached"``), :data:`OUT_OF_REACH`
            (``"out_of_reach"``) or, with collision checking, :data:`ONLY_IN_COLLISION`
            (``"only_in_collision"``: the target is reached only by configurations
            in collision; ``best`` is then the closest free one found).
        method: how it was found: ``"closed form"`` (the chain's closed form,
            ``robot.kinematic_family``), ``"global search"``, or
            ``"closed form + global search"`` (no closed-form answer reached the
            target, or on a redundant arm none was free: the search went on from
            them, and finds the closest configuration).
    """

    reached: bool
    best: Solution
    solutions: tuple[Solution, ...]
    target: Target = field(repr=False)
    stats: SearchStats = field(repr=False)
    status: str = ""
    method: str = GLOBAL_SEARCH

    def __post_init__(self) -> None:
        if not self.status:
            object.__setattr__(self, "status", REACHED if self.reached else OUT_OF_REACH)

    def __len__(self) -> int:
        return len(self.solutions)

    @property
    def failed_targets(self) -> tuple[str, ...]:
        """For a target set, the terms ``best`` misses (empty when reached, or for one target)."""
        errors = self.best.target_errors
        return () if errors is None else tuple(e.name for e in errors if not e.reached)

    def to_dict(self) -> dict:
        """The result as a JSON-ready dictionary, its keys the names of the attributes.

        ``stats`` holds every field of :class:`pinik.search.minimize.SearchStats` and its
        ``estimated_minima``.
        """
        return {
            "reached": self.reached,
            "status": self.status,
            "method": self.method,
            "best": self.best.to_dict(),
            "solutions": [s.to_dict() for s in self.solutions],
            **({"failed_targets": list(self.failed_targets)} if self.failed_targets else {}),
            "stats": {**self.stats._asdict(), "estimated_minima": self.stats.estimated_minima},
        }


def cost_rank(f: float) -> float:
    """The rank of a cost: ``f`` to :data:`COST_RESOLUTION` (ties keep their order)."""
    return round(f / COST_RESOLUTION) if math.isfinite(f) else f


def make_solution(robot: Robot, target: Target, settings: Settings, minimum: Minimum) -> Solution:
    """A :class:`Solution` from a minimum of the search.

    The errors are the ones the compiled chain measured at the end of the local
    search (the tests hold them to Pinocchio's FK); without them they are
    measured with Pinocchio here.
    """
    q = robot.q_from_theta(minimum.x)
    if minimum.info is not None:
        perr, oerr = float(minimum.info[0]), float(minimum.info[1])
    else:
        perr, oerr = target.errors(robot, q)
    reached = perr <= settings.tolerance and oerr <= settings.orientation_tolerance
    if minimum.info is not None and len(minimum.info) > 2:  # collisions were checked
        reached = reached and minimum.success
        clearance = float(minimum.info[2])
        angles = robot.angles_of_theta(minimum.x)
        return Solution(q, perr, oerr, float(minimum.f), reached, clearance, None, angles)
    return Solution(
        q, perr, oerr, float(minimum.f), reached, angles=robot.angles_of_theta(minimum.x)
    )


def make_solutions(
    robot: Robot, target: Target, settings: Settings, minima: list[Minimum]
) -> list[Solution]:
    """:func:`make_solution` for many minima at once (one array conversion for all).

    Minima without the chain's measured errors (``info``) are measured with
    Pinocchio one by one.
    """
    if not minima:
        return []
    if any(m.info is None or len(m.info) > 2 for m in minima):
        return [make_solution(robot, target, settings, m) for m in minima]
    q = robot.q_from_theta(np.array([m.x for m in minima], dtype=float))
    info = np.array([m.info[:2] for m in minima if m.info is not None], dtype=float)
    reached = (
        (info[:, 0] <= settings.tolerance) & (info[:, 1] <= settings.orientation_tolerance)
    ).tolist()
    perr, oerr = info[:, 0].tolist(), info[:, 1].tolist()
    angles = robot.angles(q)
    return [
        Solution(q[i], perr[i], oerr[i], float(m.f), reached[i], angles=angles[i])
        for i, m in enumerate(minima)
    ]


def assemble(
    robot: Robot,
    target: Target,
    settings: Settings,
    found: SearchResult,
    max_solutions: int | None = None,
    *,
    began: float | None = None,
) -> IKResult:
    """Package the minima of a search as an :class:`IKResult`: reached, best first, distinct.

    With ``began`` (a ``time.perf_counter()`` time), the result's ``stats.elapsed``
    is the time since then, measured as the result is made: the whole call's time.
    """
    if len(found.minima) == 1 and found.minima[0].success and max_solutions in (None, 1):
        solution = make_solution(
            robot, target, settings, found.minima[0]
        )  # one solution: the common case
        if solution.reached:
            stats = search_stats(found, began)
            return IKResult(True, solution, (solution,), target, stats, method=found_by(found))
    minima = sorted((m for m in found.minima if m.success), key=lambda m: cost_rank(m.f))
    made = make_solutions(robot, target, settings, minima)
    hits = [i for i, s in enumerate(made) if s.reached]
    limit = len(hits) if max_solutions is None else int(max_solutions)
    if len(hits) > 1 and limit > 1:
        # merged minima may have moved: keep each at least `distinct` from better ones
        thetas = np.array([minima[i].x for i in hits], dtype=float)
        keep = distinct_rows(thetas, robot.periodic, float(settings.distinct), limit)
        solutions = [made[hits[k]] for k in keep.tolist()]
    else:
        solutions = [made[i] for i in hits[:limit]]
    if solutions:
        best = solutions[0]
    elif found.closest is not None:
        best = make_solution(robot, target, settings, found.closest)
    else:
        best = make_solution(
            robot, target, settings, Minimum(robot.theta_from_q(robot.neutral()), math.inf, False)
        )
    stats = search_stats(found, began)
    return IKResult(bool(solutions), best, tuple(solutions), target, stats, method=found_by(found))


def found_by(found: SearchResult | SearchStats) -> str:
    """How the minima of ``found`` (or a result with these stats) were found: its ``method``."""
    return CLOSED_FORM if found.stop_reason == ANSWERED_IN_CLOSED_FORM else GLOBAL_SEARCH


def search_stats(found: SearchResult, began: float | None) -> SearchStats:
    """The search's stats, its ``elapsed`` the time since ``began`` (when given)."""
    return found.stats(None if began is None else time.perf_counter() - began)
