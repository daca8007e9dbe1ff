"""The collision-checked IK problem: solutions free of the world and of the robot itself.

:class:`CollisionProblem` is the chain problem whose local searches are checked
against a :class:`~pinik.collision.model.CollisionModel` (signed distances of the
robot's convex hulls to itself and to a world's obstacles, with their gradients
``∂d/∂θ = nᵀ (J₂ − J₁)``). :func:`repair` uses the gradients: Levenberg-Marquardt
on the target's residual plus one row per pair that is closer than it should be,
so that a pose solution in collision slides to a free one nearby (the null space
of a redundant arm, a wrist that turns out of a shelf board). A target that no
repair frees is reached only in collision; :mod:`pinik.ik.closest` then finds the
free configuration nearest it.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from pinik.collision.model import CollisionModel, OutOfTime
from pinik.core.box import Box
from pinik.core.errors import InvalidArgumentError
from pinik.ik.local import ChainProblem
from pinik.search.minimize import LocalRuns, bayes_estimate

if TYPE_CHECKING:
    from pinik.ik.settings import Settings
    from pinik.ik.targets import Target
    from pinik.model.robot import Robot

BUFFER = 1e-3
"""How much farther than the clearance a repaired configuration is pushed [m] (so it stays free)."""

PENETRATION = 1.0
"""Weight of a missing clearance [m] against the target's residual rows in a repair."""

COLLIDED = 1.0
"""Objective added to a local end point that is in collision, so free ones always rank first."""

MAX_REPAIRS = 12
"""Repairs per search: past them, end points in collision are only counted (an unreachable
target's search then costs little more than without collisions)."""


class _Repair:
    """A target's residual plus the missing clearance of pairs too close (see :func:`repair`)."""

    def __init__(
        self,
        problem: ChainProblem,
        collisions: CollisionModel,
        clearance: float,
        deadline: float | None,
    ) -> None:
        self.problem, self.collisions = problem, collisions
        self.deadline = deadline
        self.best: np.ndarray | None = None  # the last point a step was accepted at
        self.want = clearance + BUFFER
        self.weight = problem.settings.weight
        self.missing = 0  # rows of pairs too close at the last residual

    def residual(self, theta: np.ndarray, jacobian: bool) -> tuple[np.ndarray, np.ndarray | None]:
        e, Je = self.problem.residual_and_jacobian(theta, self.weight)
        m = e.shape[0]
        q = self.problem.robot.q_from_theta(theta)
        close = self.collisions.near(q, self.want, self.deadline)
        rows = [p for p in close if p.distance < self.want]
        missing = [PENETRATION * (self.want - p.distance) for p in rows]
        self.missing = len(missing)
        r = np.concatenate([e, missing])
        if not jacobian:
            return r, None
        J = np.empty((m + len(rows), theta.shape[0]))
        J[:m] = Je
        if rows:
            pin.computeJointJacobians(self.collisions.model, self.collisions.data, q)
            for i, p in enumerate(rows):
                J[m + i] = -PENETRATION * self.collisions.gradient(p)
        return r, J


def repair(
    problem: ChainProblem,
    collisions: CollisionModel,
    theta: np.ndarray,
    clearance: float = 0.0,
    iterations: int = 30,
    deadline: float | None = None,
) -> np.ndarray:
    """Slide ``theta`` to a configuration that reaches the target and keeps ``clearance``.

    Levenberg-Marquardt on the target's residual and, for every pair closer
    than ``clearance`` plus a small buffer, the missing distance (its gradient
    from the witness points); joints stay in the problem's box. Returns the end
    point; whether it reaches the target and is free is for the caller to check.
    """
    x = np.array(theta, dtype=float)
    if deadline is not None and time.perf_counter() > deadline:
        return x
    fit = _Repair(problem, collisions, clearance, deadline)
    try:
        return _repair_steps(fit, problem.box, x, iterations, deadline)
    except OutOfTime:  # the best point so far is where the caller's time ended
        return fit.best if fit.best is not None else x


def _repair_steps(
    fit: _Repair, box, x: np.ndarray, iterations: int, deadline: float | None
) -> np.ndarray:
    """The iterations of :func:`repair` (``fit.best`` follows the accepted points)."""
    fit.best = x
    r, J = fit.residual(x, True)
    cost = float(r @ r)
    lam = 1e-3
    for _ in range(iterations):
        if deadline is not None and time.perf_counter() > deadline:
            break
        assert J is not None
        g = J.T @ r
        at_low, at_high = x <= box.lower + 1e-12, x >= box.upper - 1e-12
        free = ~(((at_low & (g > 0)) | (at_high & (g < 0))) & ~box.periodic)
        A = J[:, free].T @ J[:, free]
        while True:  # raise the damping until a step lowers the cost
            step = np.zeros_like(x)
            damped = A + lam * np.diag(np.diag(A) + 1e-9)
            step[free] = -np.linalg.solve(damped, g[free])
            x_new = inside_box(box, x + step)
            r_new, _ = fit.residual(x_new, False)
            cost_new = float(r_new @ r_new)
            if cost_new < cost:
                break
            lam *= 10.0
            if lam > 1e6 or (deadline is not None and time.perf_counter() > deadline):
                return x
        x, cost = x_new, cost_new
        fit.best = x
        lam = max(lam * 0.3, 1e-9)
        r, J = fit.residual(x, True)
        if not fit.missing and cost < 1e-24:
            break
    return x


def inside_box(box: Box, x: np.ndarray) -> np.ndarray:
    """``x`` inside ``box``: bounded joints clamped, periodic ones wrapped into their turn."""
    wrapped = box.center + np.mod(x - box.center + np.pi, 2 * np.pi) - np.pi
    return np.where(box.periodic, wrapped, np.clip(x, box.lower, box.upper))


class CollisionProblem(ChainProblem):
    """An IK problem whose solutions must be free of collisions (a search ``Problem``).

    The objective the global search samples is the target's (collisions are
    checked where they matter, at the end of local searches): every end point
    of the compiled Levenberg-Marquardt that reaches the target is checked
    against ``collisions``; on a chain with joints to spare for the target, one
    in collision is repaired (:func:`repair`) and counts as a solution only if
    the repaired point still reaches the target and keeps ``clearance``. An end
    point in collision ranks behind every free one (its objective is raised by
    :data:`COLLIDED`), so the closest configuration of an unreachable target is
    a free one when any was met.

    Attributes:
        collided: end points that reached the target but stayed in collision.
        repairs: repairs run.
    """

    compiled = False  # the end points are checked in Python: only minimize runs it
    # end points in collision are no successes, yet their objective may be the lowest:
    # the search must not stop on them as on the closest configuration of a target out of reach
    stops_on_closest = False

    def __init__(
        self,
        robot: Robot,
        target: Target,
        settings: Settings,
        collisions: CollisionModel,
        clearance: float = 0.0,
        box=None,
        deadline: float | None = None,
    ) -> None:
        super().__init__(robot, target, settings, box)
        if not (isinstance(clearance, (int, float)) and math.isfinite(clearance)):
            raise InvalidArgumentError(f"clearance must be a finite number [m], got {clearance!r}")
        self.collisions = collisions
        self.clearance = float(clearance)
        self.deadline = deadline
        self.collided = 0
        self.repairs = 0
        self.successes = 0
        self._colliding = np.empty((0, self.box.dim))  # distinct end points left in collision

    @functools.cached_property
    def redundant(self) -> bool:
        """The robot has more joints than the target constrains.

        A repair slides along the target's solution set: without joints to spare,
        solutions are isolated and there is nowhere to slide.
        """
        return self.robot.dof > self.rank

    @property
    def stop_check(self) -> Callable[[], str | None]:  # type: ignore[override]
        """:meth:`exhausted`: the search stops when every solution found collides."""
        return self.exhausted

    @property
    def colliding(self) -> np.ndarray:
        """The distinct configurations found that reach the target in collision, (k, dof)."""
        return self._colliding

    def exhausted(self) -> str | None:
        """``"only_in_collision"`` when every configuration that reaches the target collides.

        That is: none was free so far, and the Bayesian estimate of the number of
        distinct such configurations is no more than those found.
        """
        w = self._colliding.shape[0]
        if self.successes or not w:
            return None
        return "only_in_collision" if bayes_estimate(w, self.collided) < w + 0.5 else None

    def local(self, x0: np.ndarray, first_only: bool) -> LocalRuns:
        """Levenberg-Marquardt from each row of ``x0``, then the collision check and repair."""
        xs, fs, oks, infos = [], [], [], []
        start = 0
        while start < x0.shape[0]:
            runs = super().local(x0[start:], first_only)
            start += runs.x.shape[0]
            assert runs.info is not None  # the chain's local searches carry their errors
            for x, f, ok, info in zip(runs.x, runs.f, runs.success, runs.info):
                x, f, ok, info = self._checked(x, float(f), bool(ok), info)
                xs.append(x)
                fs.append(f)
                oks.append(ok)
                infos.append(info)
            if first_only and oks and oks[-1]:
                break
            if not first_only:
                break
        d = self.box.dim
        return LocalRuns(
            np.array(xs).reshape(-1, d),
            np.array(fs),
            np.array(oks, dtype=bool),
            np.array(infos).reshape(-1, 3),
        )

    def _checked(self, x, f, ok, info) -> tuple[np.ndarray, float, bool, np.ndarray]:
        q = self.robot.q_from_theta(x)
        if self.collisions.free(q, self.clearance):
            self.successes += int(ok)
            gap = self.collisions.clearance(q) if ok else math.nan  # measured where it is reported
            return x, f, ok, np.array([info[0], info[1], gap])
        known = self._colliding.shape[0] and (
            self.box.distance(self._colliding, x).min() < self.settings.distinct
        )
        closest = None
        late = self.deadline is not None and time.perf_counter() > self.deadline
        if ok and not known and self.repairs < MAX_REPAIRS and self.redundant and not late:
            # a new configuration in collision: slide it to a free one
            self.repairs += 1
            y = repair(self, self.collisions, x, self.clearance, deadline=self.deadline)
            for finish in (False, True):  # the repaired point, or LM on the target from it
                if finish:
                    y = super().local(y[None], True).x[0]
                runs = self.measure(y)
                assert runs.info is not None
                qy = self.robot.q_from_theta(y)
                if not self.collisions.free(qy, self.clearance):
                    continue
                if runs.success[0]:
                    self.successes += 1
                    gap = self.collisions.clearance(qy)
                    return y, float(runs.f[0]), True, np.array([*runs.info[0][:2], gap])
                if closest is None:  # free, near the target: what an unreachable one gets
                    closest = (y, float(runs.f[0]), False, np.array([*runs.info[0][:2], math.nan]))
        if ok:
            self._colliding = (
                np.concatenate([self._colliding, x[None]]) if not known else (self._colliding)
            )
            self.collided += 1
        if closest is not None:
            return closest
        return x, f + COLLIDED, False, np.array([info[0], info[1], math.nan])
