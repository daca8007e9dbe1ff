"""The closest collision-free configuration to a target that is reached only in collision.

When every configuration that meets a target collides, the answer is the free
configuration nearest the target: the minimum of the target's residual
``½‖e(θ)‖²`` subject to every checked pair keeping the clearance. :func:`slide`
searches it locally by sequential quadratic programming: each step is the
Gauss-Newton step of the residual under the linearised signed distances
(``dₖ + ∇dₖ·δ ≥ clearance`` for the pairs closer than a margin, the gradients from
coal's witness points and Pinocchio's joint Jacobians, as in
:mod:`pinik.ik.collisionproblem`), the joint box and a trust region; a step is taken only
when the configuration it reaches is free and nearer the target. Started on a
free configuration that touches the obstacle, it slides along the obstacle
towards the target.

:func:`closest_free` gives it its starts: for each of the configurations that
reach the target in collision (the least penetrating first), one with the tip
withdrawn out of the obstacles (the target moved out along
the contacts' normals, or in random directions, and Levenberg-Marquardt towards
it) and the last free configuration on the joint-space segment from a free
configuration drawn near it, so the slide begins at the obstacle
on the side the robot can be; and the free configurations known already (the
search's best, the caller's start; else the best of a few random free ones).

A penetration depth is no guide out of a thin obstacle: a finger that has
passed the middle of a table top is pushed out through its underside, while the
hand above it is pushed up. Starting from free configurations keeps every
distance the slide linearises a true clearance, with its normal on the free side.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from pinik.collision.model import CollisionModel, OutOfTime
from pinik.core.box import Box
from pinik.core.stream import Stream
from pinik.ik.collisionproblem import inside_box
from pinik.ik.local import ChainProblem
from pinik.ik.targets import Target

BUFFER = 2e-4
"""How much farther than the clearance a slide aims to keep each pair [m] (so it stays free)."""

MARGIN = 0.05
"""Pairs closer than the clearance plus this enter a step's constraints [m]."""

RADIUS = 0.2
"""First trust region of a slide: the largest joint step [rad]."""

EDGE_STEPS = 12
"""Bisections that find the last free configuration on a segment (2⁻¹² of its length)."""

NEAR_RADII = (0.05, 0.1, 0.2, 0.4, 0.8)
"""Half-widths [rad] of the joint cubes a free configuration near a colliding one is drawn in."""

NEAR_DRAWS = 6
"""Draws in each cube."""

COLLIDING_STARTS = 4
"""Configurations in collision that a search for the closest free one starts from."""

WITHDRAW_CONTACTS = 3
"""Deepest contacts whose normals a tip is withdrawn along."""

WITHDRAW_SCALES = (1.0, 1.5, 2.5)
"""Multiples of a contact's depth the tip is withdrawn by along its normal."""

WITHDRAW_RADII = (0.02, 0.05, 0.1, 0.2)
"""Distances [m] the tip is then moved by in random directions."""

WITHDRAW_DRAWS = 4
"""Random directions at each distance."""

FREE_SAMPLES = 64
"""Random configurations drawn for the free start of last resort."""


@dataclass(frozen=True)
class Closest:
    """A free configuration near a target, as :func:`closest_free` found it.

    Attributes:
        x: the configuration (search coordinates, one angle per joint) [rad].
        f: the target's objective there (``position_error + alpha·orientation_error``).
        position_error: [m].
        orientation_error: [rad].
        clearance: its smallest signed distance [m].
    """

    x: np.ndarray
    f: float
    position_error: float
    orientation_error: float
    clearance: float


def least_squares_above(
    A: np.ndarray, b: np.ndarray, C: np.ndarray, d: np.ndarray
) -> np.ndarray | None:
    """The minimiser of ``‖A·δ − b‖`` subject to ``C·δ ≥ d`` (None when no δ meets them).

    ``A`` must have full column rank. The problem becomes a least-distance
    programme (``z = R·δ − Qᵀb``) solved by non-negative least squares, as in
    Lawson and Hanson, *Solving Least Squares Problems* (1974), chapter 23.
    """
    from scipy.optimize import nnls  # imported here: scipy.optimize adds 0.3 s to importing pinik

    Q, R = np.linalg.qr(A)
    c = Q.T @ b
    E = np.linalg.solve(R.T, C.T).T  # C·R⁻¹
    f = d - E @ c
    n = A.shape[1]
    G = np.vstack([E.T, f[None]])
    target = np.zeros(n + 1)
    target[n] = 1.0
    u, _ = nnls(G, target, maxiter=50 * G.shape[1])
    r = G @ u - target
    if abs(r[n]) < 1e-12:
        return None
    z = -r[:n] / r[n]
    return np.linalg.solve(R, z + c)


class _Slide:
    """One slide's problem: the target's residual and the pairs near a configuration."""

    def __init__(
        self,
        problem: ChainProblem,
        collisions: CollisionModel,
        clearance: float,
        deadline: float | None,
    ) -> None:
        self.problem, self.collisions = problem, collisions
        self.clearance, self.deadline = clearance, deadline
        self.want = clearance + BUFFER
        self.weight = problem.settings.weight

    def cost(self, x: np.ndarray) -> float:
        e, _ = self.problem.residual_and_jacobian(x, self.weight)
        return float(e @ e)

    def free(self, x: np.ndarray) -> bool:
        return self.collisions.free(self.problem.robot.q_from_theta(x), self.clearance)

    def constraints(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gradients (rows) and distances of the pairs closer than the margin at ``x``."""
        q = self.problem.robot.q_from_theta(x)
        close = self.collisions.near(q, self.want + MARGIN, self.deadline)
        G = np.empty((len(close), x.shape[0]))
        if close:
            pin.computeJointJacobians(self.collisions.model, self.collisions.data, q)
            for i, p in enumerate(close):
                G[i] = self.collisions.gradient(p)
        return G, np.array([p.distance for p in close])

    def step(self, x: np.ndarray, box: Box, radius: float) -> tuple[np.ndarray, float]:
        """The Gauss-Newton step under the linearised distances, the box and ``radius``.

        Also returns the cost the linearised residual predicts at its end.
        """
        e, J = self.problem.residual_and_jacobian(x, self.weight)
        G, distance = self.constraints(x)
        n = x.shape[0]
        low = np.where(box.periodic, -radius, np.maximum(box.lower - x, -radius))
        high = np.where(box.periodic, radius, np.minimum(box.upper - x, radius))
        eye = np.eye(n)
        A = np.vstack([J, 1e-4 * eye])  # a little damping: full column rank on a redundant arm
        b = np.concatenate([-e, np.zeros(n)])
        C = np.vstack([G, eye, -eye])
        want = self.want - distance
        for gap in (want, np.minimum(want, 0.0)):  # the clearance, else no deeper than now
            bound = np.concatenate([gap, low, -high])
            step = least_squares_above(A, b, C, bound)
            if step is not None and np.all(C @ step >= bound - 1e-9):
                return step, float(np.sum((e + J @ step) ** 2))
        return np.zeros(n), float(e @ e)


def slide(
    problem: ChainProblem,
    collisions: CollisionModel,
    theta: np.ndarray,
    clearance: float = 0.0,
    deadline: float | None = None,
    iterations: int = 40,
) -> np.ndarray:
    """Slide a free configuration along the obstacles towards ``problem``'s target.

    Sequential quadratic programming with a trust region (see the module's
    docstring). Every point it moves to is free by ``clearance`` [m]; it returns
    the last one (``theta`` itself if no step was taken or ``theta`` is not free).
    """
    fit = _Slide(problem, collisions, clearance, deadline)
    box = problem.box
    x = np.array(theta, dtype=float)
    if not fit.free(x):
        return x
    cost, radius = fit.cost(x), RADIUS
    try:
        for _ in range(iterations):
            if radius < 1e-5 or cost < 1e-20:
                break
            if deadline is not None and time.perf_counter() > deadline:
                break
            step, predicted = fit.step(x, box, radius)
            if predicted >= cost * (1.0 - 1e-9):  # no way nearer the target to first order
                break
            moved = inside_box(box, x + step)
            new = fit.cost(moved)
            if new < cost and fit.free(moved):
                x, cost = moved, new
                radius = min(2.0 * radius, 4.0 * RADIUS)
            else:
                radius = 0.25 * min(radius, float(np.abs(step).max()))
    except OutOfTime:  # the last free point so far
        pass
    return x


def _edge(fit: _Slide, box: Box, free: np.ndarray, colliding: np.ndarray) -> np.ndarray:
    """The last free configuration on the joint-space segment from ``free`` to ``colliding``.

    Found by bisection (:data:`EDGE_STEPS`); periodic joints go the short way round.
    """
    delta = box.delta(free, colliding)
    low, high = 0.0, 1.0
    for _ in range(EDGE_STEPS):
        middle = 0.5 * (low + high)
        if fit.free(inside_box(box, free + middle * delta)):
            low = middle
        else:
            high = middle
    return inside_box(box, free + low * delta)


def _free_near(fit: _Slide, box: Box, theta: np.ndarray, stream: Stream) -> np.ndarray | None:
    """A free configuration drawn near ``theta``, in ever larger joint cubes (None if none)."""
    d = theta.shape[0]
    for radius in NEAR_RADII:
        if fit.deadline is not None and time.perf_counter() > fit.deadline:
            return None
        draws = stream.uniform(np.full(d, -radius), np.full(d, 2 * radius), NEAR_DRAWS)
        for offset in draws:
            x = inside_box(box, theta + offset)
            if fit.free(x):
                return x
    return None


def closest_free(
    problem: ChainProblem,
    collisions: CollisionModel,
    stream: Stream,
    colliding: Sequence[np.ndarray] | np.ndarray = (),
    free: Sequence[np.ndarray] = (),
    clearance: float = 0.0,
    deadline: float | None = None,
) -> Closest | None:
    """The free configuration nearest ``problem``'s target that slides from the starts reach.

    Args:
        problem: the target's problem (its residual, errors and box).
        collisions: the pairs to keep apart.
        stream: random numbers for the free configurations drawn near colliding ones.
        colliding: configurations (search coordinates) that reach the target in
            collision; the :data:`COLLIDING_STARTS` least penetrating are used.
        free: free configurations known to be near the target (others are skipped).
        clearance: the distance every pair keeps [m].
        deadline: a ``time.perf_counter()`` time after which no slide starts or goes on.

    Returns:
        The best of the starts and the end points of their slides (by the target's
        objective), or None if no free configuration was found. Without any
        start, the best of :data:`FREE_SAMPLES` random free configurations is slid.
    """
    fit = _Slide(problem, collisions, clearance, deadline)
    starts = [np.asarray(x, dtype=float) for x in free if fit.free(np.asarray(x, dtype=float))]
    starts += _edges(fit, problem, colliding, stream)
    if not starts:
        sample = _best_free_sample(fit, problem, stream)
        starts = [] if sample is None else [sample]
    best: Closest | None = None
    for x0 in starts:
        if best is not None and deadline is not None and time.perf_counter() > deadline:
            break
        for x in (x0, slide(problem, collisions, x0, clearance, deadline)):
            runs = problem.measure(x)
            assert runs.info is not None
            if best is None or float(runs.f[0]) < best.f:
                perr, oerr = (float(v) for v in runs.info[0][:2])
                best = Closest(x, float(runs.f[0]), perr, oerr, math.nan)
    if best is None:
        return None
    gap = collisions.clearance(problem.robot.q_from_theta(best.x))
    return Closest(best.x, best.f, best.position_error, best.orientation_error, gap)


def _edges(
    fit: _Slide, problem: ChainProblem, colliding: Sequence[np.ndarray] | np.ndarray, stream: Stream
) -> list[np.ndarray]:
    """Free starts beside the least penetrating colliding configurations.

    For each: the tip withdrawn out of the obstacles (:func:`_withdrawn`), and the
    edge of the obstacle on the way from a free configuration drawn near it.
    """
    if not len(colliding):
        return []
    robot, box = problem.robot, problem.box
    depth = [fit.collisions.clearance(robot.q_from_theta(x)) for x in colliding]
    order = np.argsort(depth)[::-1][:COLLIDING_STARTS]
    out = []
    for k in order.tolist():
        inside = np.asarray(colliding[k], dtype=float)
        try:
            out += [x for x in (_withdrawn(fit, problem, inside, stream),) if x is not None]
        except OutOfTime:  # the deadline passed during a distance query
            break
        near = _free_near(fit, box, inside, stream)
        if near is not None:
            out.append(_edge(fit, box, near, inside))
    return out


def _withdrawn(
    fit: _Slide, problem: ChainProblem, theta: np.ndarray, stream: Stream
) -> np.ndarray | None:
    """A free configuration near ``theta`` with the tip moved out of the obstacles, or None.

    Levenberg-Marquardt from ``theta`` towards the target moved by a shift: first
    out along the normals of the deepest contacts with obstacles (by their depth,
    then further), then in random directions ever farther (:data:`WITHDRAW_RADII`).
    The first end point that is free is returned. Only for a single target (a
    target set has no one tip to move).
    """
    target, robot = problem.target, problem.robot
    if not isinstance(target, Target):
        return None
    collisions = fit.collisions
    contacts = [
        p
        for p in collisions.near(robot.q_from_theta(theta), 0.0, fit.deadline)
        if collisions.second[p.pair] >= collisions.robot_shapes
    ]
    contacts.sort(key=lambda p: p.distance)
    shifts = [
        -p.normal * (fit.want - p.distance) * scale
        for p in contacts[:WITHDRAW_CONTACTS]
        for scale in WITHDRAW_SCALES
    ]
    for radius in WITHDRAW_RADII:
        directions = stream.uniform(np.full(3, -1.0), np.full(3, 2.0), WITHDRAW_DRAWS)
        shifts += [radius * u / max(float(np.linalg.norm(u)), 1e-9) for u in directions]
    box = None if problem.box is robot.box else problem.box
    for shift in shifts:
        if fit.deadline is not None and time.perf_counter() > fit.deadline:
            return None
        moved = replace(target, position_goal=target.position_goal + shift)
        x = ChainProblem(robot, moved, problem.settings, box).local(theta[None], True).x[0]
        if fit.free(x):
            return x
    return None


def _best_free_sample(fit: _Slide, problem: ChainProblem, stream: Stream) -> np.ndarray | None:
    """The free configuration nearest the target among the neutral one and random ones."""
    robot = problem.robot
    thetas = np.vstack(
        [robot.theta_from_q(robot.neutral())[None], problem.box.sample(stream, FREE_SAMPLES)]
    )
    best, best_f = None, math.inf
    for k, x in enumerate(thetas):
        if k and fit.deadline is not None and time.perf_counter() > fit.deadline:
            break  # (the neutral configuration is always tried)
        if not fit.free(x):
            continue
        f = float(problem.measure(x).f[0])
        if f < best_f:
            best, best_f = x, f
    return best
