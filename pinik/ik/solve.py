"""``solve``: one, several or all inverse kinematics solutions of a target, found globally.

The target's objective is minimised over the robot's whole joint box by the
multi-level single linkage search of :mod:`pinik.search.minimize`, with
Levenberg-Marquardt local searches (:mod:`pinik.ik.local`). No start configuration
is needed or used. Every solution returned is checked again with Pinocchio's
forward kinematics; solutions are pairwise at least ``distinct`` apart (joint
distance, periodic joints modulo 2π) and sorted best first.

When no configuration meets the tolerance, the answer is still an answer:
``reached`` is False and ``best`` is the closest configuration found.
"""

from __future__ import annotations

import functools
import inspect
import math
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from pinik import kernels
from pinik.core.box import Box
from pinik.core.checks import (
    check_box,
    check_count,
    check_flag,
    check_number,
    check_seed,
    check_time_limit,
)
from pinik.core.errors import InvalidArgumentError
from pinik.core.stream import Stream
from pinik.ik.closest import closest_free
from pinik.ik.local import ChainProblem, first_result, search_arguments
from pinik.ik.setsolve import solve_set
from pinik.ik.settings import Settings, resolve_settings
from pinik.ik.targets import Target, as_target
from pinik.ik.targetset import TargetSet, is_target_set
from pinik.kernels.jit import compile_seconds
from pinik.model.robot import Robot
from pinik.search.minimize import (
    Minimum,
    SearchOptions,
    SearchResult,
    SearchStats,
    distinct_rows,
    minimize,
)

if TYPE_CHECKING:
    from pinik.collision.model import CollisionModel
    from pinik.collision.world import World
    from pinik.ik.collisionproblem import CollisionProblem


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
        solutions: reached configurations, best first, pairwise ``distinct`` apart
            (empty when not reached).
        target: the target solved for.
        stats: how the global search went (rounds, samples, local searches,
            successful ones, stop reason, time of the whole call); see
            :class:`pinik.search.minimize.SearchStats`. The configurations are in
            ``solutions`` and ``best``, as Pinocchio ``q``.
        status: why: :data:`REACHED` (``"reached"``), :data:`OUT_OF_REACH`
            (``"out_of_reach"``) or, with collision checking, :data:`ONLY_IN_COLLISION`
            (``"only_in_collision"``: the target is reached only by configurations
            in collision; ``best`` is then the closest free one found).
    """

    reached: bool
    best: Solution
    solutions: tuple[Solution, ...]
    target: Target = field(repr=False)
    stats: SearchStats = field(repr=False)
    status: str = ""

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
            "best": self.best.to_dict(),
            "solutions": [s.to_dict() for s in self.solutions],
            **({"failed_targets": list(self.failed_targets)} if self.failed_targets else {}),
            "stats": {**self.stats._asdict(), "estimated_minima": self.stats.estimated_minima},
        }


def check_target(robot: Robot, target: object, time_limit: float | None = None) -> Target:
    """The checked target of a solve (a pose in any form becomes a pose target).

    Raises:
        InvalidArgumentError: ``robot`` is no :class:`~pinik.Robot`, or ``time_limit``
            no positive number.
        InvalidPoseError: ``target`` is neither a target nor a pose
            (:func:`pinik.ik.targets.as_target` names the forms).
    """
    if not isinstance(robot, Robot):
        raise InvalidArgumentError(
            f"robot must be a pinik.Robot (from pinik.load_robot), got {type(robot).__name__}"
        )
    if type(target) is not Target:
        target = as_target(target)
    check_time_limit(time_limit)
    return target


def solve_mode(
    all_solutions, max_solutions, seed, preset, distinct, tolerance, orientation_tolerance
) -> tuple[int | None, Any, Settings, bool]:
    """:func:`solve`'s checked mode: (max_solutions, seed, settings, several solutions wanted).

    Raises:
        InvalidArgumentError: a flag, count or seed of the wrong kind.
    """
    if all_solutions is not False:
        all_solutions = check_flag(all_solutions, "all_solutions")
    if max_solutions is not None:
        max_solutions = check_count(max_solutions, "max_solutions")
    if seed is not None and type(seed) is not int:
        seed = check_seed(seed)
    settings = resolve_settings(
        preset, distinct=distinct, tolerance=tolerance, orientation_tolerance=orientation_tolerance
    )
    several = bool(all_solutions) or (max_solutions is not None and max_solutions > 1)
    return max_solutions, seed, settings, several


@functools.lru_cache(maxsize=256)
def mode_options(
    settings: Settings,
    first_only: bool,
    max_minima: int | None = None,
    time_limit: float | None = None,
) -> SearchOptions:
    """:func:`search_options` for one mode of :func:`solve` (cached)."""
    return search_options(
        settings, first_only=first_only, max_minima=max_minima, time_limit=time_limit
    )


def search_options(settings: Settings, **changes) -> SearchOptions:
    """The global search's options for a set of solver settings."""
    stop_value = None
    if settings.stop_factor is not None:
        stop_value = settings.stop_factor * settings.tolerance
    return SearchOptions(
        distinct=settings.distinct,
        samples_per_round=settings.samples_per_round,
        keep_fraction=settings.keep_fraction,
        sigma=settings.sigma,
        max_rounds=settings.max_rounds,
        max_local=settings.max_local,
        stop_value=stop_value,
        **changes,
    )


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


def check_start(robot: Robot, start) -> np.ndarray:
    """``start`` as configurations (k, nq), checked for shape and finite entries.

    Raises:
        InvalidArgumentError: another shape, or NaN or infinite entries.
    """
    try:
        q = np.asarray(start, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgumentError(
            f"start must be configurations (numbers), got {start!r:.60}"
        ) from None
    if q.ndim == 1:
        q = q[None]
    if q.ndim != 2 or q.shape[1] != robot.nq:
        raise InvalidArgumentError(
            f"start must be a configuration of size nq={robot.nq} (or several), "
            f"got shape {np.shape(start)}"
        )
    if not np.all(np.isfinite(q)):
        raise InvalidArgumentError("start contains NaN or infinite entries")
    return q


def _start_points(robot: Robot, problem: ChainProblem, start) -> np.ndarray:
    theta = robot.theta_from_q(check_start(robot, start))
    box = problem.box
    periodic = box.periodic
    low, high = box.lower, box.upper
    c = box.center
    theta[:, periodic] = (
        c[periodic] + np.mod(theta[:, periodic] - c[periodic] + np.pi, 2 * np.pi) - np.pi
    )
    theta[:, ~periodic] = np.clip(theta[:, ~periodic], low[~periodic], high[~periodic])
    return np.ascontiguousarray(theta)


def counts_compile_time(solver: Callable[..., IKResult]) -> Callable[..., IKResult]:
    """``solver``, its result's ``stats.compile_time`` the seconds it spent compiling kernels."""

    @functools.wraps(solver)
    def counted(*args, **kwargs) -> IKResult:
        before = compile_seconds()
        result = solver(*args, **kwargs)
        spent = compile_seconds() - before
        if spent > 0.0:
            result = replace(result, stats=result.stats._replace(compile_time=spent))
        return result

    return counted


@counts_compile_time
def solve(
    robot: Robot,
    target: Target
    | pin.SE3
    | np.ndarray
    | tuple
    | TargetSet
    | Mapping[str, Target]
    | Sequence[Target],
    *,
    all_solutions: bool = False,
    max_solutions: int | None = None,
    distinct: float | None = None,
    tolerance: float | None = None,
    orientation_tolerance: float | None = None,
    preset: str | Settings | None = None,
    seed: int | np.random.Generator | None = None,
    time_limit: float | None = None,
    box: Box | np.ndarray | None = None,
    start: np.ndarray | None = None,
    world: World | None = None,
    self_collision: bool | None = None,
    clearance: float = 0.0,
) -> IKResult:
    """Find inverse kinematics solutions of ``target`` over the robot's whole joint box.

    Args:
        robot: the chain, from :func:`pinik.load_robot` (a tree with ``tips=[...]``
            for target sets).
        target: a :class:`~pinik.Target` for the tip, or a pose in any form
            (a ``pinocchio.SE3``, a 4x4 homogeneous matrix, (position, quaternion
            x y z w) or (position, 3x3 rotation); see :func:`pinik.ik.targets.as_target`);
            or a target set: a mapping ``{frame: Target}``, a list of targets
            made with ``frame=`` or :meth:`~pinik.Target.relative`, or a
            :class:`pinik.ik.targetset.TargetSet`. Every term of a set must be met;
            each solution then carries every term's errors (``target_errors``)
            and :attr:`IKResult.failed_targets` names the terms an unreachable
            set misses. Sets take every option below; with a world, both arms
            of a dual-arm robot are also checked against each other.
        all_solutions: look for every distinct solution, not only one.
        max_solutions: stop after this many distinct solutions (implies several).
        distinct: minimal joint distance between two solutions [rad] (default 0.2).
        tolerance: position tolerance [m] (default 1e-6; the paper preset: 0.02).
        orientation_tolerance: orientation tolerance [rad] (default 1e-6).
        preset: ``"precise"`` (default), ``"paper"`` or a :class:`~pinik.Settings`.
        seed: seed of the random search; the same seed gives the same result.
        time_limit: wall-clock budget [s]; the best answer so far is returned.
        box: the search box, a :class:`pinik.SearchBox` (the class
            :class:`pinik.core.box.Box`: bounds per joint coordinate), for searches
            inside part of the joint space; default the whole box. Not
            :class:`pinik.Box`, which is a grasp object (a shape). (A (dof, 4) array
            of rows (lower, upper, periodic, centre) is still accepted; it is
            deprecated.)
        start: optional configuration(s) (nq,) or (k, nq) to run local searches
            from before the global rounds: a solution near ``start`` is found
            first when one exists (useful when the robot's current configuration
            is known), and periodic joints of the answers are given the turn
            nearest the (first) start that the limits allow.
        world: static obstacles (:class:`pinik.World`, in the frame targets are
            given in). Every returned solution is then free of collisions with
            them, and with the robot itself (unless ``self_collision=False``),
            on the robot's collision geometry.
        self_collision: check the robot against itself (default: True with a
            world, False without).
        clearance: with collision checking, the distance every solution keeps
            from obstacles and between the robot's own links [m].

    Returns:
        An :class:`IKResult`. ``reached`` is False when no configuration meets the
        tolerances (free of collisions, when they are checked); ``best`` is then
        the closest configuration found (a free one, if any was met), and
        ``status`` says why.

    Raises:
        NoCollisionGeometryError: collision checking on a robot without collision geometry.
    """
    began = time.perf_counter()
    plain = type(target) is Target and target.frame is None and target.relative_to is None
    if not plain and isinstance(robot, Robot) and is_target_set(robot, target):
        return solve_set(
            robot,
            target,
            all_solutions=all_solutions,
            max_solutions=max_solutions,
            distinct=distinct,
            tolerance=tolerance,
            orientation_tolerance=orientation_tolerance,
            preset=preset,
            seed=seed,
            time_limit=time_limit,
            box=box,
            start=start,
            world=world,
            self_collision=self_collision,
            clearance=clearance,
            began=began,
        )
    target = check_target(robot, target, time_limit)
    max_solutions, seed, settings, several = solve_mode(
        all_solutions, max_solutions, seed, preset, distinct, tolerance, orientation_tolerance
    )
    checked = None
    if world is not None or self_collision is not None or clearance != 0.0:
        checked = check_collision_options(world, self_collision, clearance)
    if checked:
        return _solve_free(
            robot,
            target,
            settings,
            world,
            checked,
            clearance,
            several,
            max_solutions,
            seed,
            time_limit,
            box,
            start,
            began,
        )
    if not several and time_limit is None and box is None and start is None:
        # the common case, one solution: straight from the compiled search to the result
        return first_answer(robot, target, settings, Stream(seed), began)
    if isinstance(box, (np.ndarray, list, tuple)):
        warnings.warn(
            "solve(box=) with a (dof, 4) array is deprecated; pass a pinik.core.box.Box "
            "(Box.from_array(array) converts one)",
            DeprecationWarning,
            stacklevel=2,
        )
    problem = ChainProblem(robot, target, settings, box)
    hints = None if start is None else _start_points(robot, problem, start)
    options = mode_options(settings, not several, max_solutions if several else None, time_limit)
    stream = Stream(seed)
    if options.first_only and time_limit is None:
        found = problem.first_solution(stream, options, hints)
    elif time_limit is None and hints is None:
        # several solutions: the same search in one compiled call
        found = problem.all_solutions(stream, options)
    else:
        # a time limit covers the whole call: the search stops early enough to leave
        # time for packaging the answer (merging the minima, measuring them)
        deadline = None if time_limit is None else began + SEARCH_SHARE * time_limit
        found = minimize(problem, problem.box, stream, options, hints=hints, deadline=deadline)
    if hints is not None:
        reference = robot.theta_from_q(np.atleast_2d(np.asarray(start, float))[0])
        found = _nearest_turns(robot, found, reference)
    return assemble(robot, target, settings, found, max_solutions, began=began)


def solve_option_names() -> tuple[str, ...]:
    """The keywords :func:`solve` takes besides the robot and the target (its options)."""
    return tuple(inspect.signature(solve).parameters)[2:]


@dataclass(frozen=True)
class CheckedOptions:
    """Options of :func:`solve` checked once for many calls (a batch), and what they ask for.

    Attributes:
        options: the keywords, as given (each call passes them to :func:`solve`).
        settings: the solver settings they resolve to (preset and overrides).
        several: several solutions per target are wanted.
        max_solutions: the checked ``max_solutions`` (None: no cap).
        compiled: nothing but settings and solution counts: the compiled batch
            search gives the same answers as a :func:`solve` per target.
    """

    options: Mapping[str, Any]
    settings: Settings
    several: bool
    max_solutions: int | None
    compiled: bool


SETTINGS_OPTIONS = frozenset(
    {"all_solutions", "max_solutions", "distinct", "tolerance", "orientation_tolerance", "preset"}
)
"""The options of :func:`solve` that :class:`CheckedOptions` folds into its settings and counts."""


def check_solve_options(robot: Robot, options: Mapping[str, Any], caller: str) -> CheckedOptions:
    """Every keyword of :func:`solve` in ``options`` checked as :func:`solve` checks it.

    ``seed`` is not one of them: a batch gives every call its own.

    Raises:
        InvalidArgumentError: an unknown keyword (the message names the allowed
            ones), or a value :func:`solve` would refuse.
    """
    allowed = [name for name in solve_option_names() if name != "seed"]
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        hint = " (pass seed= itself: target i uses seed + i)" if "seed" in unknown else ""
        raise InvalidArgumentError(
            f"{caller}() got unknown option(s) {unknown}{hint}; it takes every keyword of "
            f"pinik.solve: {', '.join(allowed)}"
        )
    get = options.get
    max_solutions, _, settings, several = solve_mode(
        get("all_solutions", False),
        get("max_solutions"),
        None,
        get("preset"),
        get("distinct"),
        get("tolerance"),
        get("orientation_tolerance"),
    )
    check_time_limit(get("time_limit"))
    checked = check_collision_options(get("world"), get("self_collision"), get("clearance", 0.0))
    if get("box") is not None:
        check_box(get("box"), robot.lower, robot.upper, robot.continuous)
    if get("start") is not None:
        check_start(robot, get("start"))
    collisions = ("world", "self_collision", "clearance")  # checked is None: none are checked
    compiled = checked is None and all(
        name in SETTINGS_OPTIONS or name in collisions or get(name) is None for name in options
    )
    return CheckedOptions(dict(options), settings, several, max_solutions, compiled)


def check_collision_options(world, self_collision, clearance) -> tuple[bool, bool] | None:
    """What a solve checks: None (no collisions) or (against the world, against itself).

    Raises:
        InvalidArgumentError: ``world`` is no :class:`pinik.World`, ``self_collision``
            no bool, or ``clearance`` no finite number.
    """
    from pinik.collision.world import World

    if world is not None and not isinstance(world, World):
        raise InvalidArgumentError(f"world must be a pinik.World, got {type(world).__name__}")
    if self_collision is not None:
        self_collision = check_flag(self_collision, "self_collision")
    clearance = check_number(clearance, "clearance", minimum=0.0, strict=False)
    with_self = world is not None if self_collision is None else self_collision
    if world is None and not with_self:
        if clearance:
            raise InvalidArgumentError("clearance= needs world= or self_collision=True")
        return None
    return world is not None, with_self


def _solve_free(
    robot: Robot,
    target: Target,
    settings: Settings,
    world: World | None,
    checked: tuple[bool, bool],
    clearance: float,
    several: bool,
    max_solutions: int | None,
    seed,
    time_limit: float | None,
    box,
    start,
    began: float,
    first=None,
    problem_type=None,
) -> IKResult:
    """:func:`solve` with collision checking: the global search over a :class:`CollisionProblem`.

    A target set passes ``first`` (a stream → the plain first-solution answer) and
    ``problem_type`` (its collision-checked problem); a target's are
    :func:`first_answer` and :class:`~pinik.ik.collisionproblem.CollisionProblem`.
    """
    from pinik.collision.model import collision_model
    from pinik.ik.collisionproblem import CollisionProblem

    collisions = collision_model(robot, world if checked[0] else None, checked[1])
    stream = Stream(seed)
    if first is None:

        def first(stream: Stream) -> IKResult:
            return first_answer(robot, target, settings, stream, began)

    if not several and time_limit is None and box is None and start is None:
        # most targets have free solutions among the first ones the compiled search finds
        for _ in range(FAST_TRIES):
            result = first(stream)
            if not result.reached:
                break
            gap = collisions.clearance(result.best.q)  # the free check and the value at once
            if gap >= clearance:
                best = replace(result.best, clearance=gap)
                stats = result.stats._replace(elapsed=time.perf_counter() - began)
                return IKResult(True, best, (best,), target, stats)
    deadline = None if time_limit is None else began + SEARCH_SHARE * time_limit
    kind = CollisionProblem if problem_type is None else problem_type
    problem = kind(robot, target, settings, collisions, clearance, box, deadline)
    hints = None if start is None else _start_points(robot, problem, start)
    options = mode_options(settings, not several, max_solutions if several else None, time_limit)
    found = minimize(
        problem,
        problem.box,
        stream,
        options,
        hints=hints,
        deadline=deadline,
        should_stop=problem.exhausted,
    )
    if hints is not None:
        reference = robot.theta_from_q(np.atleast_2d(np.asarray(start, float))[0])
        found = _nearest_turns(robot, found, reference)
    result = assemble(robot, target, settings, found, max_solutions, began=began)
    best = result.best
    if best.clearance is None or math.isnan(best.clearance):
        best = replace(best, clearance=collisions.clearance(best.q))
    if not result.reached:
        # the free configuration nearest the target, sliding along the obstacles
        late = None if time_limit is None else began + CLOSEST_SHARE * time_limit
        best = _closest(problem, collisions, clearance, best, hints, stream, late)
    status = ONLY_IN_COLLISION if not result.reached and problem.collided else result.status
    stats = result.stats._replace(elapsed=time.perf_counter() - began)
    return replace(result, best=best, status=status, stats=stats)


def _closest(
    problem: CollisionProblem,
    collisions: CollisionModel,
    clearance: float,
    best: Solution,
    hints: np.ndarray | None,
    stream: Stream,
    deadline: float | None,
) -> Solution:
    """The free configuration nearest the target: ``best`` or one that slides from it does better.

    Starts (:func:`pinik.ik.closest.closest_free`): the configurations that reached the
    target in collision, ``best`` if it is free and the start configurations
    (``hints``).
    """
    robot = problem.robot
    is_free = best.clearance is not None and best.clearance >= clearance
    free = [robot.theta_from_q(best.q)] if is_free else []
    free += [] if hints is None else list(hints)
    found = closest_free(problem, collisions, stream, problem.colliding, free, clearance, deadline)
    if found is None or (is_free and best.cost <= found.f):
        return best
    q = robot.q_from_theta(found.x)
    return Solution(
        q,
        found.position_error,
        found.orientation_error,
        found.f,
        False,
        found.clearance,
        angles=robot.angles(q),
    )


FAST_TRIES = 3
"""Single solves with collision checking first try this many answers of the compiled search
(each continuing the random stream), before the search that checks and repairs every end point."""

SEARCH_SHARE = 0.85
"""Share of a ``time_limit`` given to the search; the rest is kept for packaging its answer."""

CLOSEST_SHARE = 0.95
"""Share of a ``time_limit`` after which a collision-checked solve that reached nothing
free starts no more searches for the closest free configuration."""


def _nearest_turns(robot: Robot, found: SearchResult, reference: np.ndarray) -> SearchResult:
    """The search's minima with periodic joints shifted by whole turns towards ``reference``.

    Shifts stay within the joint limits; the minima are copies (``found`` is not changed).
    """
    periodic = robot.periodic
    minima = [m for m in [*found.minima, found.closest] if m is not None]
    if not periodic.any() or not minima:
        return found
    x = np.array([m.x for m in minima], dtype=float)
    turns = np.round((reference[periodic] - x[:, periodic]) / (2 * np.pi))
    shifted = x[:, periodic] + 2 * np.pi * turns
    ok = robot.continuous[periodic] | (
        (shifted >= robot.lower[periodic]) & (shifted <= robot.upper[periodic])
    )
    x[:, periodic] = np.where(ok, shifted, x[:, periodic])
    moved = {id(m): Minimum(row, m.f, m.success, m.hits, m.info) for m, row in zip(minima, x)}
    closest = None if found.closest is None else moved[id(found.closest)]
    return SearchResult(
        [moved[id(m)] for m in found.minima],
        found.rounds,
        found.samples,
        found.local_searches,
        found.successes,
        found.stop_reason,
        found.elapsed,
        closest,
    )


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
            return IKResult(True, solution, (solution,), target, _stats(found, began))
    minima = sorted((m for m in found.minima if m.success), key=lambda m: m.f)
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
    return IKResult(bool(solutions), best, tuple(solutions), target, _stats(found, began))


_FIRST_SEARCHES: dict[tuple[int, int], tuple[object, Settings, kernels.FirstSearch]] = {}


def first_search(robot: Robot, settings: Settings) -> kernels.FirstSearch:
    """The compiled first-solution search of ``robot``'s whole joint box under ``settings``.

    The last one made for each robot and settings object is kept (settings from
    :func:`pinik.ik.settings.resolve_settings` are shared objects), so a run of
    single solves builds its search once.
    """
    key = (id(robot.chain), id(settings))
    kept = _FIRST_SEARCHES.get(key)
    if kept is not None and kept[0] is robot.chain and kept[1] is settings:
        return kept[2]
    problem = ChainProblem(robot, Target.position(np.zeros(3)), settings)
    options = mode_options(settings, True)
    made = kernels.FirstSearch(problem.kernel, search_arguments(problem.box, options))
    if len(_FIRST_SEARCHES) > 64:
        _FIRST_SEARCHES.clear()
    _FIRST_SEARCHES[key] = (robot.chain, settings, made)
    return made


def first_answer(
    robot: Robot, target: Target, settings: Settings, stream: Stream, began: float
) -> IKResult:
    """:func:`solve` for one solution over the whole joint box, without a time limit.

    The same answer as :func:`assemble` of :meth:`ChainProblem.first_solution`
    (the tests hold them to each other), made without the intermediate search
    result when the search found a solution.
    """
    search = first_search(robot, settings)
    found = search(target.goal, stream.state)
    if not (
        found.found
        and found.x is not None
        and found.position_error <= settings.tolerance
        and found.orientation_error <= settings.orientation_tolerance
    ):
        result = first_result(found, search.arguments, time.perf_counter() - began)
        return assemble(robot, target, settings, result, began=began)
    q = robot.q_from_theta(found.x)
    angles = robot.angles_of_theta(found.x)
    solution = Solution(
        q, found.position_error, found.orientation_error, found.f, True, angles=angles
    )
    stats = SearchStats(
        found.rounds,
        found.rounds * search.arguments.samples_per_round,
        found.local_searches,
        found.successes,
        "first_solution",
        time.perf_counter() - began,
        1,
    )
    return IKResult(True, solution, (solution,), target, stats)


def _stats(found: SearchResult, began: float | None) -> SearchStats:
    return found.stats(None if began is None else time.perf_counter() - began)
