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
nearest the previous configuration (:func:`pinik.ik.local.nearest_solution`), which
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

import inspect
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from pinik.collision.model import collision_model
from pinik.core.box import Box
from pinik.core.checks import (
    check_count,
    check_number,
    check_options_alone,
    check_seed,
    check_time_limit,
)
from pinik.core.errors import InvalidArgumentError, InvalidPoseError
from pinik.core.kinds import TargetKind
from pinik.core.stream import Stream
from pinik.ik.local import ChainProblem, nearest_solution
from pinik.ik.options import CollisionOptions, SolveOptions
from pinik.ik.problems import make_problem, run
from pinik.ik.result import IKResult, Solution, json_distance
from pinik.ik.settings import Settings, resolve_settings
from pinik.ik.targets import Target, Targets, as_target, is_numeric
from pinik.ik.targetset import TargetSet
from pinik.model.robot import Robot
from pinik.path.ladder import (
    OBJECTIVES,
    ONLY_IN_COLLISION,
    OUT_OF_REACH,
    Ladder,
    LadderPath,
    PathBreak,
    path_breaks,
)

if TYPE_CHECKING:
    from pinik.collision.world import World

MOTION_IN_COLLISION = "motion_in_collision"
"""Status of a step whose configuration is free but whose motion from the previous one is not."""
NOT_SEARCHED = "time_limit"
"""Status of a point the time limit left unsearched (the path stays at the last configuration)."""
PATH_REACHED = "reached"
"""Status of a path whose every point was reached."""
PATH_NOT_REACHED = "not_reached"
"""Status of a path with a point missed for another reason than the two below (a motion in
collision, the time limit): :attr:`PathResult.statuses` says which."""
PATH_UNREACHABLE = "unreachable"
"""Status of a path with a point no configuration reaches."""
PATH_ONLY_IN_COLLISION = "only_in_collision"
"""Status of a path with a point reached only by configurations in collision."""
PATH_DISCONTINUOUS = "discontinuous"
"""Status of a path that reaches every point but moves a joint more than ``max_step`` in a
step (:attr:`PathResult.breaks` says where and why)."""
LADDERS = ("auto", "always", "never")
"""``track(ladder=)``: the ladder where it is the faster way (falling back on the tunnel where it
breaks, and the other way round), always the ladder, or only the tunnel."""
DEFAULT_MAX_STEP = math.radians(7.0)
"""``track(max_step=)``'s default: 7° per joint per step (CppFlow's criterion)."""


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
        others: the other runs that went the whole way (other starts, or the same
            start without sliding), as paths of their own (without ``others``),
            for comparing them with the kept one (``pinik.viz.show_path`` plots them).
        angles: the configurations as one joint value per degree of freedom
            (n × dof), :meth:`pinik.Robot.angles` of ``q`` [rad or m].
        statuses: each point's answer (n,): ``"reached"``, ``"out_of_reach"``,
            ``"only_in_collision"`` (reached only by configurations in collision),
            ``"motion_in_collision"`` (reached, but not by a free motion from the
            previous point) or ``"time_limit"`` (not searched: the budget ended).
        clearances: with collision checking, each configuration's clearance (n,):
            its smallest signed distance to the world and itself [m] (inf where no
            pair is checked); None without.
        breaks: where the path breaks and why (:class:`pinik.path.ladder.PathBreak`):
            each missed point, and each step that moves a joint more than ``max_step``.
        max_step: the largest joint move per step the path was asked to keep [rad or m].
        method: ``"tunnel"`` or ``"ladder"``: which search made the path.
        ladder: for the ladder, each point's rungs: the configurations (k, nq)
            that reach it free (``pinik.viz.show_path`` plots them); :attr:`rungs`
            counts them.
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
    others: tuple[PathResult, ...] = field(default=(), repr=False)
    angles: np.ndarray | None = field(default=None, repr=False)
    statuses: tuple[str, ...] = ()
    clearances: np.ndarray | None = field(default=None, repr=False)
    breaks: tuple[PathBreak, ...] = ()
    max_step: float = DEFAULT_MAX_STEP
    method: str = "tunnel"
    ladder: tuple[np.ndarray, ...] | None = field(default=None, repr=False)

    @classmethod
    def of_run(cls, run: PathCandidate, **extra) -> PathResult:
        """The path of one tunnel run."""
        return cls(
            q=run.q,
            reached=run.reached,
            position_errors=run.position_errors,
            orientation_errors=run.orientation_errors,
            joint_steps=run.joint_steps,
            box_sizes=run.box_sizes,
            attempts=run.attempts,
            start_index=run.index,
            slid=run.slid,
            stop_reason=run.stop_reason,
            angles=run.angles,
            statuses=run.statuses,
            **extra,
        )

    @property
    def rungs(self) -> np.ndarray | None:
        """For the ladder, how many configurations each point's rung held (n,); else None."""
        return None if self.ladder is None else np.array([len(q) for q in self.ladder])

    @property
    def all_reached(self) -> bool:
        """Every target of the path was reached."""
        return bool(np.all(self.reached))

    @property
    def status(self) -> str:
        """The path in a word.

        ``"reached"``: every point, no step above ``max_step``;
        ``"unreachable"``: a point no configuration reaches;
        ``"only_in_collision"``: a point reached only in collision;
        ``"not_reached"``: a point missed otherwise (a motion in collision, the
        time limit); ``"discontinuous"``: every point reached, with a larger step.
        ``statuses`` says why each missed point was missed; ``breaks`` where the
        path breaks.
        """
        said = set(self.statuses)
        if OUT_OF_REACH in said:
            return PATH_UNREACHABLE
        if ONLY_IN_COLLISION in said:
            return PATH_ONLY_IN_COLLISION
        if not self.all_reached:
            return PATH_NOT_REACHED
        if self.breaks or self.max_joint_step > self.max_step:
            return PATH_DISCONTINUOUS
        return PATH_REACHED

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
        """The path as a JSON-ready dictionary, its keys the names of the attributes.

        ``clearances`` (with collision checking) holds None where no pair was
        checked (JSON has no infinity).
        """
        out = {
            "q": self.q.tolist(),
            **({} if self.angles is None else {"angles": self.angles.tolist()}),
            "reached": self.reached.tolist(),
            "status": self.status,
            "statuses": list(self.statuses),
            "position_errors": self.position_errors.tolist(),
            "orientation_errors": self.orientation_errors.tolist(),
            "max_joint_step": self.max_joint_step,
            "mean_joint_step": self.mean_joint_step,
            "attempts": self.attempts.tolist(),
            "start_index": self.start_index,
            "elapsed": self.elapsed,
            "stop_reason": self.stop_reason,
            "method": self.method,
            "max_step": self.max_step,
            "breaks": [b.to_dict() for b in self.breaks],
        }
        if self.clearances is not None:
            out["clearances"] = [json_distance(c) for c in self.clearances.tolist()]
        return out


def as_targets(targets) -> list[Target]:
    """A path's targets from Targets, poses in any form, (n, 3) positions or (n, 4, 4) poses.

    Raises:
        InvalidArgumentError: one target or pose instead of a sequence, an empty
            path, or an array of another shape.
        InvalidPoseError: an entry that is neither a target nor a pose (the
            message names it and the accepted forms).
    """
    if isinstance(targets, (Target, pin.SE3)):
        raise InvalidArgumentError("track needs a sequence of targets, not a single Target or pose")
    if isinstance(targets, Targets):
        targets = list(targets)
    elif isinstance(targets, np.ndarray) or (isinstance(targets, Sequence) and is_numeric(targets)):
        points = np.asarray(targets, dtype=float)
        if points.ndim == 3 and points.shape[1:] == (4, 4) and len(points):
            return list(Targets.poses(points))
        if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
            raise InvalidArgumentError(
                "targets must be Targets, poses, an (n, 3) array of positions or an (n, 4, 4) "
                f"array of poses, got shape {points.shape}"
            )
        return [Target.position(p) for p in points]
    targets = list(targets)
    if not targets:
        raise InvalidArgumentError("track needs at least one target")
    out = []
    for i, t in enumerate(targets):
        try:
            out.append(as_target(t))
        except InvalidPoseError as exc:
            raise InvalidPoseError(f"targets[{i}]: {exc}") from None
    return out


def _target_sets(robot: Robot, targets) -> list | None:
    """The path as target sets when its points are sets (mappings, lists, TargetSets), else None."""
    if isinstance(targets, (np.ndarray, Target)) or not isinstance(targets, Sequence):
        return None
    if not targets or not isinstance(targets[0], (Mapping, list, tuple, TargetSet)):
        return None
    if not isinstance(targets[0], (Mapping, TargetSet)) and not all(
        isinstance(t, Target) for t in targets[0]
    ):
        return None  # rows of positions
    return [TargetSet.of(robot, t) for t in targets]


def tunnel_box(robot: Robot, theta: np.ndarray, half: np.ndarray) -> tuple[Box, bool]:
    """The search box of Eq. 4 around ``theta`` (a :class:`~pinik.core.box.Box`); is it whole?

    Bounded joints (revolute with limits, prismatic) are cut at their limits;
    a continuous joint's box is periodic once it spans a full turn.
    """
    lo = theta - half
    hi = theta + half
    cont = robot.continuous
    box = Box(
        np.where(cont, lo, np.maximum(robot.lower, lo)),
        np.where(cont, hi, np.minimum(robot.upper, hi)),
        cont & (half >= np.pi),
        np.array(theta, dtype=float),
    )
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


@dataclass(frozen=True)
class PathCollisions:
    """What a tracked path keeps clear of: the world, the robot itself, and the motion between.

    Attributes:
        world: static obstacles (None: only the robot itself).
        self_collision: check the robot against itself.
        clearance: distance every configuration keeps [m].
        motion_step: configurations between consecutive path points are checked at
            most this joint step apart [rad or m].
    """

    world: World | None
    self_collision: bool
    clearance: float
    motion_step: float

    def options(self) -> CollisionOptions:
        """The collision options of the solves that search free configurations."""
        return CollisionOptions(self.world, self.self_collision, self.clearance)

    def free(self, robot: Robot, q: np.ndarray) -> bool:
        """``q`` keeps the clearance."""
        return collision_model(robot, self.world, self.self_collision).free(q, self.clearance)

    def motion_free(self, robot: Robot, q0: np.ndarray, q1: np.ndarray) -> bool:
        """The straight joint motion from ``q0`` to ``q1`` collides nowhere.

        Checked at configurations at most :attr:`motion_step` apart (both ends excluded:
        they are checked as path points).
        """
        model = collision_model(robot, self.world, self.self_collision)
        largest = float(np.abs(pin.difference(robot.model, q0, q1)).max())
        n = int(math.ceil(largest / self.motion_step))
        return all(model.free(pin.interpolate(robot.model, q0, q1, k / n)) for k in range(1, n))


@dataclass(frozen=True)
class _Start:
    """Where one tunnel starts: a joint vector, the first target's result if it was solved."""

    theta: np.ndarray
    first: IKResult | None
    half: np.ndarray


@dataclass(frozen=True)
class PathCandidate:
    """One tunnel run along the whole path, before the best one is kept.

    Attributes:
        index: which start the run began from.
        slid: whether the run slid its solutions towards the previous configuration.
        q: configurations (n × nq).
        reached: whether each target was reached (n,).
        position_errors: tip position residual per target [m] (n,).
        orientation_errors: orientation residual per target [rad] (n,).
        joint_steps: ``pin.difference`` between consecutive configurations (n − 1 × dof).
        box_sizes: half-widths of the box in which each target was found (n × dof).
        attempts: boxes tried per target (n,).
        stop_reason: ``"done"`` or ``"time_limit"``.
        angles: ``q`` as joint values (n × dof).
        statuses: each point's status (see :attr:`PathResult.statuses`).
    """

    index: int
    slid: bool
    q: np.ndarray
    reached: np.ndarray
    position_errors: np.ndarray
    orientation_errors: np.ndarray
    joint_steps: np.ndarray
    box_sizes: np.ndarray
    attempts: np.ndarray
    stop_reason: str
    angles: np.ndarray
    statuses: tuple[str, ...]

    @property
    def misses(self) -> int:
        """How many targets the run missed."""
        return int((~self.reached).sum())

    @property
    def max_step(self) -> float:
        """Largest joint move between consecutive targets [rad or m]."""
        return float(np.abs(self.joint_steps).max()) if self.joint_steps.size else 0.0

    def order_key(self) -> tuple[int, float, float, float]:
        """Ranking, smaller is better: misses, largest step, orientation, position residual."""
        return (
            self.misses,
            self.max_step,
            float(self.orientation_errors.max()),
            float(self.position_errors.max()),
        )


class _Tracker:
    """One run of the tunnel along the targets from one start."""

    def __init__(
        self,
        robot: Robot,
        targets: list[Target],
        settings: Settings,
        params: TunnelParameters,
        stream: Stream,
        deadline: float | None,
        slide: bool = True,
        collisions: PathCollisions | None = None,
    ) -> None:
        self.robot, self.targets, self.settings = robot, targets, settings
        self.params, self.stream, self.deadline = params, stream, deadline
        self.slide = slide
        self.collisions = collisions
        self.collision = CollisionOptions() if collisions is None else collisions.options()
        self.box_settings = settings.with_(max_rounds=min(params.box_rounds, settings.max_rounds))

    def time_left(self) -> float | None:
        """Seconds to the deadline (at least 1 ms), or None without one."""
        if self.deadline is None:
            return None
        return max(self.deadline - time.perf_counter(), 1e-3)

    def expired(self) -> bool:
        """Whether the deadline has passed."""
        return self.deadline is not None and time.perf_counter() > self.deadline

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
            options = SolveOptions(
                preset=preset,
                box=box,
                start=q_prev,
                seed=self.stream.next_seed(),
                time_limit=self.time_left(),
                collision=self.collision,
            )
            res = solved(robot, target, options)
            if res.reached and self.slide:
                res = self.nearest(res, target, preset, box, theta_prev)
            if res.reached and self.collisions is not None:
                if not self.collisions.motion_free(robot, q_prev, res.best.q):
                    res = replace(res, reached=False, solutions=(), status=MOTION_IN_COLLISION)
            if res.reached:
                return res, half, attempts
            if whole or self.expired():
                return res, half, attempts
            e = res.best.cost
            delta = params.m * abs(e - settings.tolerance) / robot.dof
            half = half + np.maximum(delta, params.min_growth * half)

    def nearest(
        self,
        res: IKResult,
        target: Target,
        preset: Settings,
        box: Box,
        theta_prev: np.ndarray,
    ) -> IKResult:
        """The solution nearest the previous configuration on the target's solution set."""
        if isinstance(target, TargetSet):  # sets do not slide (see _best_run)
            return res
        robot = self.robot
        problem = ChainProblem(robot, target, preset, box)
        theta = robot.theta_from_q(res.best.q)
        moved = nearest_solution(problem, theta, theta_prev)
        if moved is theta or np.array_equal(moved, theta):
            return res
        q = robot.q_from_theta(moved)
        gap = None
        if self.collisions is not None:
            if not self.collisions.free(robot, q):
                return res  # the nearer configuration collides: keep the free one
            gap = robot.clearance(
                q, self.collisions.world, self_collision=self.collisions.self_collision
            )
        perr, oerr = target.errors(robot, q)
        best = Solution(q, perr, oerr, perr + preset.alpha * oerr, True, gap, None, robot.angles(q))
        return replace(res, best=best, solutions=(best,))

    def run(
        self, index: int, start: _Start, bound: tuple[int, float] | None = None
    ) -> PathCandidate | None:
        """The tunnel from ``start``; returns None as soon as it is worse than ``bound``.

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
        statuses = [NOT_SEARCHED] * n
        reason = "done"
        begin = 0
        if start.first is not None:
            thetas[0], reached[0] = start.theta, start.first.reached
            statuses[0] = start.first.status
            perr[0], oerr[0] = targets[0].errors(robot, robot.q_from_theta(start.theta))
            halves[0], attempts[0] = start.half, 1
            begin = 1
        prev = start.theta
        misses = int(begin and not reached[0])
        largest = 0.0
        for i in range(begin, n):
            if self.expired():
                thetas[i:] = prev
                for j in range(i, n):
                    perr[j], oerr[j] = targets[j].errors(robot, robot.q_from_theta(prev))
                reason = "time_limit"
                break
            res, half, tries = self.step(targets[i], prev)
            misses += not res.reached
            step = pin.difference(robot.model, robot.q_from_theta(prev), res.best.q)
            largest = max(largest, float(np.abs(step).max()))
            if bound is not None and (misses, largest) > bound:
                return None
            theta = robot.theta_from_q(res.best.q)
            thetas[i], reached[i], statuses[i] = theta, res.reached, res.status
            perr[i], oerr[i] = res.best.position_error, res.best.orientation_error
            halves[i], attempts[i] = half, tries
            prev = theta
        q = robot.q_from_theta(thetas)
        steps, angles = _steps(robot, q), robot.angles(q)
        return PathCandidate(
            index,
            self.slide,
            q,
            reached,
            perr,
            oerr,
            steps,
            halves,
            attempts,
            reason,
            angles,
            tuple(statuses),
        )


def _steps(robot: Robot, q: np.ndarray) -> np.ndarray:
    if len(q) < 2:
        return np.zeros((0, robot.dof))
    return np.array([pin.difference(robot.model, q[i], q[i + 1]) for i in range(len(q) - 1)])


def _tunnel_parameters(
    preset: str | Settings | None,
    tunnel: str | TunnelParameters | None,
    l_c: float | None,
    m: float | None,
) -> TunnelParameters:
    """The tunnel parameters: a preset by name (default: the solver preset's), then overrides."""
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
        params = replace(
            params, l_c=params.l_c if l_c is None else l_c, m=params.m if m is None else m
        )
    return params


@dataclass(frozen=True)
class TrackOptions:
    """Everything :func:`pinik.track` is asked besides the robot and the targets.

    The fields are :func:`pinik.track`'s keywords, with the same defaults and
    meanings (see there), and the collision keywords gathered in ``collision``;
    ``track(robot, targets, k_best=3, world=w)`` is ``track(robot, targets,
    options=TrackOptions(k_best=3, collision=CollisionOptions(world=w)))``. The
    value is checked when it is made, so a bad one is refused before any search.

    Attributes:
        start: configuration(s) (nq,) or (k, nq) to tunnel from, or None.
        k_best: how many of the first target's solutions to start tunnels from.
        seed: seed of the searches.
        time_limit: wall-clock budget of the whole call [s], or None.
        preset: solver settings preset (``"precise"`` or ``"paper"``) or a Settings.
        tunnel: tunnel parameters or a preset name (None: the solver preset's).
        tolerance: position tolerance [m] (None: the preset's).
        orientation_tolerance: orientation tolerance [rad] (None: the preset's).
        l_c: initial box half-width [rad or m] (None: the tunnel preset's).
        m: the box's growth per metre of residual [rad/m] (None: the tunnel preset's).
        collision: what the path keeps clear of (:class:`pinik.CollisionOptions`).
        motion_step: with collisions, the joint step [rad or m] at which the motion
            between path points is checked.
        max_step: the largest joint move per step of a continuous path [rad or m].
        ladder: ``"auto"``, ``"always"`` or ``"never"`` (see :func:`pinik.track`).
        objective: what the ladder minimises after its breaks: ``"length"`` or
            ``"largest_step"``.
        settings: the solver settings the preset and overrides resolve to (read only).
        params: the tunnel parameters (read only).
        collisions: the path's collision checks, None without any (read only).

    Raises:
        InvalidArgumentError: a count, seed, time limit, preset, tunnel or step of
            the wrong kind (the messages of :func:`pinik.track`'s keywords).
    """

    start: np.ndarray | None = None
    k_best: int = 8
    seed: int | None = None
    time_limit: float | None = None
    preset: str | Settings | None = None
    tunnel: str | TunnelParameters | None = None
    tolerance: float | None = None
    orientation_tolerance: float | None = None
    l_c: float | None = None
    m: float | None = None
    collision: CollisionOptions = field(default_factory=CollisionOptions)
    motion_step: float = 0.05
    max_step: float = DEFAULT_MAX_STEP
    ladder: str = "auto"
    objective: str = "length"
    settings: Settings = field(init=False, repr=False, compare=False)
    params: TunnelParameters = field(init=False, repr=False, compare=False)
    collisions: PathCollisions | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        fields = self.__dict__
        fields["k_best"] = check_count(self.k_best, "k_best")
        fields["max_step"] = check_number(self.max_step, "max_step")
        if self.ladder not in LADDERS:
            raise InvalidArgumentError(
                f"ladder must be one of {list(LADDERS)}, got {self.ladder!r}"
            )
        if self.objective not in OBJECTIVES:
            raise InvalidArgumentError(
                f"objective must be one of {list(OBJECTIVES)}, got {self.objective!r}"
            )
        fields["time_limit"] = check_time_limit(self.time_limit)
        fields["seed"] = check_seed(self.seed)
        fields["settings"] = resolve_settings(
            self.preset, tolerance=self.tolerance, orientation_tolerance=self.orientation_tolerance
        )
        fields["params"] = _tunnel_parameters(self.preset, self.tunnel, self.l_c, self.m)
        if not isinstance(self.collision, CollisionOptions):
            raise InvalidArgumentError(
                f"collision must be a pinik.CollisionOptions, got {type(self.collision).__name__}"
            )
        checked = self.collision
        fields["collisions"] = None
        if checked.enabled:
            fields["motion_step"] = check_number(self.motion_step, "motion_step")
            fields["collisions"] = PathCollisions(
                checked.world if checked.with_world else None,
                checked.with_self,
                checked.clearance,
                self.motion_step,
            )

    @classmethod
    def of(
        cls,
        world: World | None = None,
        self_collision: bool | None = None,
        clearance: float = 0.0,
        **keywords,
    ) -> TrackOptions:
        """The options of :func:`pinik.track`'s keywords.

        ``world``, ``self_collision`` and ``clearance`` are among them, as
        :func:`pinik.track` takes them; they make the ``collision`` field.
        """
        return cls(**keywords, collision=CollisionOptions(world, self_collision, clearance))


def solved(robot: Robot, target: Target, options: SolveOptions) -> IKResult:
    """One point's solve: :func:`pinik.ik.problems.make_problem`, then its ``run``."""
    began = time.perf_counter()
    return run(make_problem(robot, target, options, began=began), options, began)


def _starts(
    robot: Robot,
    first_target: Target,
    start: np.ndarray | None,
    k_best: int,
    settings: Settings,
    params: TunnelParameters,
    stream: Stream,
    time_limit: float | None,
    collisions: PathCollisions | None = None,
) -> list[_Start]:
    """Where the tunnels start: the given configurations, or k diverse first-target solutions."""
    if start is not None:
        return [
            _Start(robot.theta_from_q(robot.check_q(q_start)), None, np.zeros(robot.dof))
            for q_start in np.atleast_2d(np.asarray(start, dtype=float))
        ]
    options = SolveOptions(
        max_solutions=params.first_solutions,
        preset=settings,
        seed=stream.next_seed(),
        time_limit=None if time_limit is None else max(time_limit / 4, 1e-3),
        collision=CollisionOptions() if collisions is None else collisions.options(),
    )
    first = solved(robot, first_target, options)
    pool = first.solutions if first.reached else (first.best,)
    thetas = [robot.theta_from_q(s.q) for s in pool]
    full = np.where(robot.continuous, np.pi, robot.upper - robot.lower)
    return [_Start(thetas[i], first, full) for i in _diverse(thetas, robot, k_best)]


def _best_run(
    robot: Robot,
    targets: list[Target],
    starts: list[_Start],
    settings: Settings,
    params: TunnelParameters,
    stream: Stream,
    deadline: float | None,
    collisions: PathCollisions | None = None,
) -> tuple[PathCandidate, tuple[tuple[int, float], ...], list[PathCandidate]]:
    """Tunnel from every start, with and without sliding.

    Returns the best run, every run's summary, and the runs that went the whole way.
    """
    best: PathCandidate | None = None
    summaries: list[tuple[int, float]] = []
    complete: list[PathCandidate] = []
    slides = (False,) if isinstance(targets[0], TargetSet) else (True, False)
    runs = [(i, begin, slide) for i, begin in enumerate(starts) for slide in slides]
    for index, begin, slide in runs:
        seed = stream.next_seed()
        tracker = _Tracker(
            robot, targets, settings, params, Stream(seed), deadline, slide, collisions
        )
        bound = None if best is None else (best.misses, best.max_step)
        run = tracker.run(index, begin, bound)
        if run is None:  # pruned: already worse than the best path
            summaries.append((-1, math.inf))
            continue
        summaries.append((run.misses, run.max_step))
        complete.append(run)
        if best is None or run.order_key() < best.order_key():
            best = run
        if tracker.expired():
            break
    if best is None:  # the first run is never pruned
        raise RuntimeError("no tunnel was run")
    return best, tuple(summaries), complete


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
    world: World | None = None,
    self_collision: bool | None = None,
    clearance: float = 0.0,
    motion_step: float = 0.05,
    max_step: float = DEFAULT_MAX_STEP,
    ladder: str = "auto",
    objective: str = "length",
    options: TrackOptions | None = None,
) -> PathResult:
    """Track a path of targets with smooth joint motion: a ladder of solutions, or the tunnel.

    Two searches make paths. The *tunnel* (adaptive tunneling, the paper's
    method) keeps each configuration in a box around the previous one. The
    *ladder* (:mod:`pinik.path.ladder`) holds, for every point, configurations of
    every branch (every solution at anchor points, continued along the path),
    and picks by dynamic programming the path with the fewest breaks, then the
    shortest. A path is continuous when no joint moves more than ``max_step`` in
    a step; where none is, ``status`` is ``"discontinuous"`` and ``breaks`` says
    where and why (never a silent jump).

    Args:
        robot: the chain (or a tree robot, for target sets).
        targets: a sequence of :class:`~pinik.Target` (all kinds may be mixed), an
            (n, 3) array of positions, or a sequence of target sets (mappings
            ``{frame: Target}``, lists of targets with ``frame=``, or
            :class:`~pinik.TargetSet`; e.g. both hands carrying one box: the
            two hand poses move together). A set's path is tunneled like a
            target's, without sliding along the solution set.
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
        world: static obstacles (:class:`pinik.World`); every configuration of the
            path is then free of collisions (see :func:`pinik.solve`), and so is the
            joint motion between consecutive ones.
        self_collision: check the robot against itself (default: True with a world).
        clearance: distance every configuration keeps from obstacles and itself [m].
        motion_step: with collision checking, the motion between path points is
            checked at configurations at most this far apart [rad or m].
        max_step: the largest joint move per step of a continuous path [rad or m]
            (default 7°: CppFlow's criterion). Points must lie close enough for
            it: a path of a few far-apart points moves more than that per step.
        ladder: ``"auto"`` (default): the ladder first where it is the faster
            search (with a world: a chain with a closed form, or poses of the
            tip; without: a six-joint closed form's poses), else the tunnel;
            the other one runs when the first misses a point
            or jumps (a step above ``max_step`` and :data:`JUMP` times the
            median step), and the path with fewer breaks (then the shorter) is
            kept. ``"always"``: the ladder alone; ``"never"``: the tunnel alone.
        objective: what the ladder's path minimises after its breaks: the total
            joint motion (``"length"``) or the largest step (``"largest_step"``).
        options: all of the above as one :class:`TrackOptions` value, instead of
            the keywords (give one or the other).

    Returns:
        A :class:`PathResult`. A target that cannot be reached even in the whole
        joint space (free of collisions, and by a free motion, when they are
        checked) is marked unreached and the path goes on from the closest
        configuration.

    Raises:
        InvalidArgumentError: a bad value (before any search).
    """
    began = time.perf_counter()
    if not isinstance(robot, Robot):
        raise InvalidArgumentError("robot must be a pinik.Robot (from pinik.load_robot)")
    targets = _target_sets(robot, targets) or as_targets(targets)
    keywords = dict(
        start=start,
        k_best=k_best,
        seed=seed,
        time_limit=time_limit,
        preset=preset,
        tunnel=tunnel,
        tolerance=tolerance,
        orientation_tolerance=orientation_tolerance,
        l_c=l_c,
        m=m,
        world=world,
        self_collision=self_collision,
        clearance=clearance,
        motion_step=motion_step,
        max_step=max_step,
        ladder=ladder,
        objective=objective,
    )
    return _track(robot, targets, _track_options(options, keywords), began)


def _track(robot: Robot, targets: list, opts: TrackOptions, began: float) -> PathResult:
    """:func:`track`'s work once its options are checked: the ladder, the tunnel, or both."""
    collisions = opts.collisions
    if collisions is not None:  # the robot has collision geometry? (refused here if not)
        collision_model(robot, collisions.world, collisions.self_collision)
    deadline = None if opts.time_limit is None else began + opts.time_limit
    first = "tunnel" if opts.ladder == "never" else "ladder"
    if opts.ladder == "auto" and not _ladder_first(robot, targets, collisions):
        first = "tunnel"
    result = (
        _laddered(robot, targets, opts, began, deadline)
        if first == "ladder"
        else (_tunneled(robot, targets, opts, began, deadline))
    )
    late = deadline is not None and time.perf_counter() > deadline
    if opts.ladder != "auto" or not _jumps(result) or late:
        return result
    other = (
        _tunneled(robot, targets, opts, began, deadline)
        if first == "ladder"
        else _laddered(robot, targets, opts, began, deadline)
    )
    better, worse = (other, result) if _path_key(other) < _path_key(result) else (result, other)
    return replace(
        better,
        others=(*better.others, replace(worse, others=())),
        elapsed=time.perf_counter() - began,
    )


def _ladder_first(robot: Robot, targets: list, collisions: PathCollisions | None) -> bool:
    """Whether the ladder is the faster first search.

    With a world (where the tunnel's searches check many configurations) it
    is on a chain with a closed form (its anchors are the closed form's
    solution sets) and for poses of the tip (a global search for a few dozen
    of them per anchor, Tiago along a shelf in ``scripts/bench_collision.py``).
    Without one, it is for the poses of a six-joint chain with a closed form
    (whole solution sets in microseconds). Elsewhere the tunnel goes first.
    """
    family = robot.kinematic_family
    poses = all(
        isinstance(t, Target) and t.kind is TargetKind.POSE and t.frame is None for t in targets
    )
    if collisions is not None and collisions.world is not None:
        return family.closed_form or poses
    return family.closed_form and family.held_joint is None and poses


JUMP = 4.0
"""A step above ``max_step`` is a jump, which ``ladder="auto"`` tries the other search for, when
it is also this many times the path's median step (a path of far-apart points makes every step
large: the other search cannot do better there)."""


def _jumps(path: PathResult) -> bool:
    """Whether ``path`` misses a point or jumps (see :data:`JUMP`)."""
    if not path.all_reached:
        return True
    steps = path.step_sizes
    if not steps.size:
        return False
    return bool(steps.max() > max(path.max_step, JUMP * float(np.median(steps))))


def _path_key(path: PathResult) -> tuple[int, float]:
    """Ranking of two paths of the same targets, smaller is better: breaks, then length."""
    length = float(np.linalg.norm(path.joint_steps, axis=1).sum()) if path.joint_steps.size else 0.0
    return len(path.breaks), length


def _tunneled(
    robot: Robot, targets: list, opts: TrackOptions, began: float, deadline: float | None
) -> PathResult:
    """The tunnel's path: starts, a tunnel from each, the best one."""
    collisions = opts.collisions
    stream = Stream(opts.seed)
    settings, params = opts.settings, opts.params
    left = None if deadline is None else max(deadline - time.perf_counter(), 1e-3)
    starts = _starts(
        robot,
        targets[0],
        opts.start,
        opts.k_best,
        settings,
        params,
        stream,
        left,
        collisions,
    )
    best, summaries, complete = _best_run(
        robot, targets, starts, settings, params, stream, deadline, collisions
    )
    others = tuple(PathResult.of_run(run) for run in complete if run is not best)
    return PathResult.of_run(
        best,
        candidates=summaries,
        elapsed=time.perf_counter() - began,
        others=others,
        clearances=_clearances(robot, best.q, collisions),
        breaks=path_breaks(robot, best.statuses, best.joint_steps, opts.max_step),
        max_step=opts.max_step,
    )


def _laddered(
    robot: Robot, targets: list, opts: TrackOptions, began: float, deadline: float | None
) -> PathResult:
    """The ladder's path (:class:`pinik.path.ladder.Ladder`) as a :class:`PathResult`."""
    collisions = opts.collisions
    ladder = Ladder(
        robot,
        targets,
        opts.settings,
        CollisionOptions() if collisions is None else collisions.options(),
        opts.motion_step,
        opts.max_step,
        opts.objective,
        seed=opts.seed,
        # a twentieth of the budget is left for the answer's clearances and measures
        deadline=None if deadline is None else deadline - 0.05 * (deadline - began),
        start=opts.start,
    )
    found: LadderPath = ladder.path()
    q = robot.q_from_theta(found.theta)
    return PathResult(
        q=q,
        reached=found.reached,
        position_errors=found.position_errors,
        orientation_errors=found.orientation_errors,
        joint_steps=_steps(robot, q),
        box_sizes=np.zeros((len(q), robot.dof)),
        attempts=np.ones(len(q), dtype=int),
        start_index=0,
        elapsed=time.perf_counter() - began,
        stop_reason=found.stop_reason,
        angles=robot.angles(q),
        statuses=found.statuses,
        clearances=_clearances(robot, q, collisions),
        breaks=found.breaks,
        max_step=opts.max_step,
        method="ladder",
        ladder=tuple(robot.q_from_theta(t).reshape(-1, robot.nq) for t in found.ladder),
    )


def _clearances(
    robot: Robot, q: np.ndarray, collisions: PathCollisions | None
) -> np.ndarray | None:
    """Each configuration's clearance with collision checking, else None."""
    if collisions is None:
        return None
    model = collision_model(robot, collisions.world, collisions.self_collision)
    return np.array([model.clearance(qi) for qi in q])


_TRACK_DEFAULTS = {
    name: parameter.default
    for name, parameter in inspect.signature(track).parameters.items()
    if parameter.kind is inspect.Parameter.KEYWORD_ONLY and name != "options"
}
""":func:`track`'s keywords (besides ``options``) and their defaults."""


def _track_options(options: TrackOptions | None, keywords: dict) -> TrackOptions:
    """``options``, or the value the keywords make; refused when both are given."""
    if options is None:
        return TrackOptions.of(**keywords)
    return check_options_alone(options, TrackOptions, keywords, _TRACK_DEFAULTS, "track's keywords")
