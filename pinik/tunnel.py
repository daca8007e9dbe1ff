"""``track``: inverse kinematics along a whole path by adaptive tunneling (paper §III-B).

The first target is solved globally (several distinct solutions). Every next
target is searched only inside a box around the previous configuration,

    S'_j = [θ_j,i−1 − l_j, θ_j,i−1 + l_j]                       (Eq. 4)

starting with ``l_j = l_c``. While the target is missed by ``e > t`` the box
grows, ``l_j ← l_j + δ`` with ``δ = m·|e − t| / M`` (Eq. 5–6), until the target
is reached or the box is the whole joint space. Inside the box the same global
search as :func:`pinik.solve` runs (seeded with the previous configuration), so
the tunnel cannot get stuck in a local minimum the way a warm-started local
solver can; the small box is what keeps consecutive configurations close.

Where the target leaves freedom (a redundant arm, an upright target), the
solution found in the box is slid along the target's solution set to the one
nearest the previous configuration (:func:`pinik.local.nearest_solution`), which
removes the paper's zig-zag. As the nearest step at every point is not always
the path with the smallest largest step, each start is tunneled both with and
without this sliding.

The tunnel is run from the ``k_best`` most different solutions of the first
target, and the path with the best statistics is kept: fewest missed points,
then smallest largest joint step, then smallest orientation and position
residuals.

``m`` is in rad per metre of residual here (the paper's 0.2 rad/mm is 200 rad/m).
To guarantee that the box reaches the whole space in a few steps even when
``e`` is barely above ``t``, every growth is at least ``min_growth·l_j``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from .checks import check_count, check_number, check_seed, check_time_limit
from .errors import InvalidArgumentError
from .local import ChainProblem, nearest_solution
from .robot import Robot
from .search import Stream
from .settings import Settings, resolve_settings
from .solve import IKResult, Solution, solve
from .targets import Target


@dataclass(frozen=True)
class TunnelParameters:
    """Box sizes of adaptive tunneling.

    Attributes:
        l_c: initial half-width of the box around the previous configuration [rad or m].
        m: growth per metre of residual above the tolerance [rad/m] (Eq. 6).
        min_growth: smallest growth, as a fraction of the current half-width.
        first_solutions: how many distinct solutions of the first target to look for.
        box_rounds: rounds of the global search inside a box smaller than the whole
            space (a small box either holds a solution near the previous one or not;
            the whole space gets the solver's full budget).
    """

    l_c: float = 0.05
    m: float = 20.0
    min_growth: float = 0.5
    first_solutions: int = 24
    box_rounds: int = 6

    def __post_init__(self) -> None:
        object.__setattr__(self, "l_c", check_number(self.l_c, "l_c"))
        object.__setattr__(self, "m", check_number(self.m, "m", strict=False))
        object.__setattr__(self, "min_growth", check_number(self.min_growth, "min_growth"))
        for name in ("first_solutions", "box_rounds"):
            object.__setattr__(self, name, check_count(getattr(self, name), name))


TUNNEL_PRESETS: dict[str, TunnelParameters] = {
    "precise": TunnelParameters(),
    # the paper (§IV-A): l_c = 0.01, m = 0.2 (rad per mm of residual)
    "paper": TunnelParameters(l_c=0.01, m=200.0, min_growth=0.1, box_rounds=200),
}


@dataclass(frozen=True)
class PathResult:
    """A tracked path and its statistics.

    Attributes:
        q: configurations (n × nq), Pinocchio ``q`` vectors.
        reached: whether each target was reached (n,).
        position_errors: tip position residual per target [m] (n,).
        orientation_errors: orientation residual per target [rad] (n,); the tilt
            for upright targets, 0 for position targets.
        joint_steps: joint motion between consecutive targets, ``pin.difference``
            (n − 1 × dof), so continuous joints move the short way.
        box_sizes: half-widths l_j of the box in which each target was found
            (n × dof); the first row is the whole joint range when the first target
            was solved globally. Concatenated, they draw the tunnel (paper Fig. 2).
        attempts: boxes tried per target (n,).
        start_index: which solution of the first target the kept path starts from.
        slid: whether the kept path slid its solutions towards the previous configuration.
        candidates: (unreached, max joint step) of every start that was tried;
            (-1, inf) for a start abandoned once it was worse than the best path.
        elapsed: wall-clock time [s].
        stop_reason: ``"done"``, or ``"time_limit"`` if the budget ended the path early.
    """

    q: np.ndarray
    reached: np.ndarray
    position_errors: np.ndarray
    orientation_errors: np.ndarray
    joint_steps: np.ndarray
    box_sizes: np.ndarray
    attempts: np.ndarray
    start_index: int
    slid: bool = True
    candidates: tuple[tuple[int, float], ...] = field(default=())
    elapsed: float = 0.0
    stop_reason: str = "done"

    @property
    def all_reached(self) -> bool:
        """Every target of the path was reached."""
        return bool(np.all(self.reached))

    @property
    def step_sizes(self) -> np.ndarray:
        """Largest joint move of each step, max_j |Δθ_j| (n − 1,)."""
        if len(self.joint_steps) == 0:
            return np.zeros(0)
        return np.abs(self.joint_steps).max(axis=1)

    @property
    def max_joint_step(self) -> float:
        """Largest joint move between consecutive targets [rad or m]."""
        steps = self.step_sizes
        return float(steps.max()) if steps.size else 0.0

    @property
    def mean_joint_step(self) -> float:
        """Mean over the steps of the largest joint move of each step."""
        steps = self.step_sizes
        return float(steps.mean()) if steps.size else 0.0

    def to_dict(self) -> dict:
        """The path as a JSON-ready dictionary."""
        return {
            "q": self.q.tolist(),
            "reached": self.reached.tolist(),
            "position_errors": self.position_errors.tolist(),
            "orientation_errors": self.orientation_errors.tolist(),
            "max_joint_step": self.max_joint_step,
            "mean_joint_step": self.mean_joint_step,
            "attempts": self.attempts.tolist(),
            "start_index": self.start_index,
            "elapsed": self.elapsed,
            "stop_reason": self.stop_reason,
        }


def as_targets(targets) -> list[Target]:
    """A list of Targets from Targets, or from an (n, 3) array of positions."""
    if isinstance(targets, Target):
        raise InvalidArgumentError("track needs a sequence of targets, not a single Target")
    if isinstance(targets, np.ndarray) or (
        isinstance(targets, Sequence) and targets and not isinstance(targets[0], Target)
    ):
        points = np.asarray(targets, dtype=float)
        if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
            raise InvalidArgumentError(
                f"targets must be Targets or an (n, 3) array of positions, got shape {points.shape}"
            )
        return [Target.position(p) for p in points]
    targets = list(targets)
    if not targets:
        raise InvalidArgumentError("track needs at least one target")
    for t in targets:
        if not isinstance(t, Target):
            raise InvalidArgumentError(
                f"every target must be a pinik.Target, got {type(t).__name__}"
            )
    return targets


def tunnel_box(robot: Robot, theta: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, bool]:
    """The search box of Eq. 4 around ``theta`` as a (dof, 4) array, and whether it is the whole space.

    Bounded joints (revolute with limits, prismatic) are cut at their limits;
    a continuous joint's box is periodic once it spans a full turn.
    """
    lo = theta - half
    hi = theta + half
    box = np.empty((robot.dof, 4))
    cont = robot.continuous
    box[:, 0] = np.where(cont, lo, np.maximum(robot.lower, lo))
    box[:, 1] = np.where(cont, hi, np.minimum(robot.upper, hi))
    full_turn = cont & (half >= np.pi)
    box[:, 2] = full_turn
    box[:, 3] = theta
    whole = bool(np.all(np.where(cont, half >= np.pi, (lo <= robot.lower) & (hi >= robot.upper))))
    return box, whole


def _diverse(thetas: list[np.ndarray], robot: Robot, k: int) -> list[int]:
    """Indices of k mutually far solutions: the best, then farthest-point picks."""
    points = np.asarray(thetas, dtype=float)
    chosen = [0]
    nearest = robot.distance(points, points[0])  # distance of each to its nearest chosen one
    while len(chosen) < min(k, len(points)):
        pick = int(np.argmax(nearest))
        chosen.append(pick)
        nearest = np.minimum(nearest, robot.distance(points, points[pick]))
    return chosen


class _Tracker:
    """One run of the tunnel along the targets from one start."""

    def __init__(self, robot, targets, settings, params, stream, deadline, slide=True):
        self.robot, self.targets, self.settings = robot, targets, settings
        self.params, self.stream, self.deadline = params, stream, deadline
        self.slide = slide
        self.box_settings = settings.with_(max_rounds=min(params.box_rounds, settings.max_rounds))

    def time_left(self) -> float | None:
        """Seconds to the deadline (at least 1 ms), or None without one."""
        if self.deadline is None:
            return None
        return max(self.deadline - time.perf_counter(), 1e-3)

    def step(self, target: Target, theta_prev: np.ndarray) -> tuple[IKResult, np.ndarray, int]:
        """Search ``target`` in boxes growing around ``theta_prev`` (Eq. 4–6)."""
        robot, params, settings = self.robot, self.params, self.settings
        half = np.full(robot.dof, params.l_c)
        attempts = 0
        q_prev = robot.q_from_theta(theta_prev)
        while True:
            box, whole = tunnel_box(robot, theta_prev, half)
            attempts += 1
            preset = settings if whole else self.box_settings
            res = solve(
                robot,
                target,
                preset=preset,
                box=box,
                start=q_prev,
                seed=self.stream.next_seed(),
                time_limit=self.time_left(),
            )
            if res.reached:
                if self.slide:
                    res = self.nearest(res, target, preset, box, theta_prev)
                return res, half, attempts
            if whole or (self.deadline is not None and time.perf_counter() > self.deadline):
                return res, half, attempts
            e = res.best.cost
            delta = params.m * abs(e - settings.tolerance) / robot.dof
            half = half + np.maximum(delta, params.min_growth * half)

    def nearest(
        self,
        res: IKResult,
        target: Target,
        preset: Settings,
        box: np.ndarray,
        theta_prev: np.ndarray,
    ) -> IKResult:
        """The solution nearest the previous configuration on the target's solution set."""
        robot = self.robot
        problem = ChainProblem(robot, target, preset, box)
        theta = robot.theta_from_q(res.best.q)
        moved = nearest_solution(problem, theta, theta_prev)
        if moved is theta or np.array_equal(moved, theta):
            return res
        q = robot.q_from_theta(moved)
        perr, oerr = target.errors(robot, q)
        best = Solution(q, perr, oerr, perr + preset.alpha * oerr, True)
        return replace(res, best=best, solutions=(best,))

    def run(self, theta0: np.ndarray, first: IKResult | None, first_half: np.ndarray, bound=None):
        """The tunnel from ``theta0``; returns None as soon as it is worse than ``bound``.

        ``bound`` is (unreached, max joint step) of the best path so far: a path
        that already misses more targets, or as many and has already made a
        larger step, cannot become the kept one.
        """
        robot, targets = self.robot, self.targets
        n = len(targets)
        thetas = np.empty((n, robot.dof))
        reached = np.zeros(n, dtype=bool)
        perr, oerr = np.zeros(n), np.zeros(n)
        halves = np.zeros((n, robot.dof))
        attempts = np.zeros(n, dtype=int)
        reason = "done"
        begin = 0
        if first is not None:
            thetas[0] = theta0
            reached[0] = first.reached
            perr[0], oerr[0] = targets[0].errors(robot, robot.q_from_theta(theta0))
            halves[0] = first_half
            attempts[0] = 1
            begin = 1
        prev = theta0
        misses = int(begin and not reached[0])
        largest = 0.0
        for i in range(begin, n):
            if self.deadline is not None and time.perf_counter() > self.deadline:
                thetas[i:] = prev
                for j in range(i, n):
                    perr[j], oerr[j] = targets[j].errors(robot, robot.q_from_theta(prev))
                reason = "time_limit"
                break
            res, half, tries = self.step(targets[i], prev)
            theta = robot.theta_from_q(res.best.q)
            misses += not res.reached
            step = pin.difference(robot.model, robot.q_from_theta(prev), res.best.q)
            largest = max(largest, float(np.abs(step).max()))
            if bound is not None and (misses, largest) > bound:
                return None
            thetas[i], reached[i] = theta, res.reached
            perr[i], oerr[i] = res.best.position_error, res.best.orientation_error
            halves[i], attempts[i] = half, tries
            prev = theta
        return thetas, reached, perr, oerr, halves, attempts, reason


def _steps(robot: Robot, q: np.ndarray) -> np.ndarray:
    if len(q) < 2:
        return np.zeros((0, robot.dof))
    return np.array([pin.difference(robot.model, q[i], q[i + 1]) for i in range(len(q) - 1)])


def track(
    robot: Robot,
    targets,
    *,
    start: np.ndarray | None = None,
    k_best: int = 8,
    seed: int | None = None,
    time_limit: float | None = None,
    preset: str | Settings | None = None,
    tunnel: str | TunnelParameters | None = None,
    tolerance: float | None = None,
    orientation_tolerance: float | None = None,
    l_c: float | None = None,
    m: float | None = None,
) -> PathResult:
    """Track a path of targets with smooth joint motion (adaptive tunneling).

    Args:
        robot: the chain.
        targets: a sequence of :class:`~pinik.Target` (all kinds may be mixed), or an
            (n, 3) array of positions.
        start: a configuration (nq,) to start from, or several (k, nq): the first
            target is then tunneled from each instead of being solved globally, and
            the best path is kept.
        k_best: how many of the first target's solutions to start tunnels from
            (the paper uses 3; tunnels that fall behind the best path are cut short,
            so more starts cost little).
        seed: seed of the searches (same seed, same path).
        time_limit: wall-clock budget [s] for the whole call.
        preset: solver settings preset (``"precise"`` or ``"paper"``) or a Settings.
        tunnel: tunnel parameters or a preset name; default follows ``preset``.
        tolerance: override the preset's position tolerance [m].
        orientation_tolerance: override the preset's orientation tolerance [rad].
        l_c: override the initial box half-width [rad or m].
        m: override the box's growth per metre of residual [rad/m].

    Returns:
        A :class:`PathResult`. A target that cannot be reached even in the whole
        joint space is marked unreached and the path goes on from the closest
        configuration.
    """
    began = time.perf_counter()
    if not isinstance(robot, Robot):
        raise InvalidArgumentError("robot must be a pinik.Robot (from pinik.load_robot)")
    targets = as_targets(targets)
    k_best = check_count(k_best, "k_best")
    time_limit = check_time_limit(time_limit)
    seed = check_seed(seed)
    settings = resolve_settings(
        preset, tolerance=tolerance, orientation_tolerance=orientation_tolerance
    )
    name = preset if isinstance(preset, str) else "precise"
    if tunnel is None:
        params = TUNNEL_PRESETS.get(name, TUNNEL_PRESETS["precise"])
    elif isinstance(tunnel, str):
        if tunnel not in TUNNEL_PRESETS:
            raise InvalidArgumentError(
                f"unknown tunnel preset {tunnel!r}; use one of {sorted(TUNNEL_PRESETS)}"
            )
        params = TUNNEL_PRESETS[tunnel]
    elif isinstance(tunnel, TunnelParameters):
        params = tunnel
    else:
        raise InvalidArgumentError(
            f"tunnel must be a TunnelParameters or a preset name {sorted(TUNNEL_PRESETS)}, "
            f"got {type(tunnel).__name__}"
        )
    if l_c is not None or m is not None:
        params = TunnelParameters(
            l_c=params.l_c if l_c is None else l_c,
            m=params.m if m is None else m,
            min_growth=params.min_growth,
            first_solutions=params.first_solutions,
            box_rounds=params.box_rounds,
        )
    deadline = None if time_limit is None else began + time_limit
    stream = Stream(seed)
    full = np.where(robot.continuous, np.pi, robot.upper - robot.lower)

    # where the tunnels start
    starts: list[tuple[np.ndarray, IKResult | None, np.ndarray]] = []
    if start is not None:
        for q_start in np.atleast_2d(np.asarray(start, dtype=float)):
            theta_start = robot.theta_from_q(robot.check_q(q_start))
            starts.append((theta_start, None, np.zeros(robot.dof)))
    else:
        first = solve(
            robot,
            targets[0],
            max_solutions=params.first_solutions,
            preset=settings,
            seed=stream.next_seed(),
            time_limit=None if time_limit is None else max(time_limit / 4, 1e-3),
        )
        pool = first.solutions if first.reached else (first.best,)
        thetas = [robot.theta_from_q(s.q) for s in pool]
        for i in _diverse(thetas, robot, int(k_best)):
            starts.append((thetas[i], first, full))

    best: tuple | None = None
    candidates = []
    runs = [(i, start, slide) for i, start in enumerate(starts) for slide in (True, False)]
    for index, (theta0, first, half0), slide in runs:
        tracker = _Tracker(
            robot, targets, settings, params, Stream(stream.next_seed()), deadline, slide
        )
        bound = None if best is None else best[0][:2]
        run = tracker.run(theta0, first, half0, bound)
        if run is None:  # pruned: already worse than the best path
            candidates.append((-1, math.inf))
            continue
        thetas, reached, perr, oerr, halves, attempts, reason = run
        q = robot.q_from_theta(thetas)
        steps = _steps(robot, q)
        max_step = float(np.abs(steps).max()) if steps.size else 0.0
        key = (int((~reached).sum()), max_step, float(oerr.max()), float(perr.max()))
        candidates.append((key[0], max_step))
        if best is None or key < best[0]:
            best = (key, index, q, reached, perr, oerr, steps, halves, attempts, reason, slide)
        if deadline is not None and time.perf_counter() > deadline:
            break
    _, index, q, reached, perr, oerr, steps, halves, attempts, reason, slid = best
    return PathResult(
        q=q,
        reached=reached,
        position_errors=perr,
        orientation_errors=oerr,
        joint_steps=steps,
        box_sizes=halves,
        attempts=attempts,
        start_index=index,
        slid=slid,
        candidates=tuple(candidates),
        elapsed=time.perf_counter() - began,
        stop_reason=reason,
    )
