"""The one solve pipeline: :func:`make_problem` builds the problem, :func:`run` solves it.

A solve is a problem and its options (:class:`pinik.ik.options.SolveOptions`):

* :func:`make_problem` checks the target and chooses the problem's type, once for
  every caller (:data:`PROBLEM_TYPES`): a chain (:class:`~pinik.ik.local.ChainProblem`),
  a target set (:class:`~pinik.ik.targetset.SetProblem`), or either checked for
  collisions (:class:`~pinik.ik.collisionproblem.CollisionProblem`,
  :class:`~pinik.ik.targetset.SetCollisionProblem`);
* :func:`run` answers it: a target beyond the robot's reach bound at once
  (:func:`out_of_reach`), the problem's quick answer when one solution over the
  whole box is wanted, else :func:`search` (the compiled searches, or
  :func:`pinik.search.minimize.minimize` under a time limit, for the collision
  checked problems or with a tracer), then the problem packages the result.
  Collision-checked problems first try the plain search's answers, and an
  unreachable one ends at the closest free configuration (:mod:`pinik.ik.closest`).

The steps a kind of problem changes are its methods (``plain_answer``,
``quick_answer``, ``package``, ``measured``); a new kind of problem is one more
class and one more row of :data:`PROBLEM_TYPES`.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import replace

import numpy as np

from pinik.core.box import Box
from pinik.core.errors import InvalidArgumentError
from pinik.core.stream import Stream
from pinik.ik.analytic import BOTH, exact_answer, exact_search, reached
from pinik.ik.closest import closest_free
from pinik.ik.collisionproblem import CollisionProblem
from pinik.ik.local import ChainProblem
from pinik.ik.options import CLOSEST_SHARE, GLOBAL_SEARCH, SolveOptions
from pinik.ik.result import ONLY_IN_COLLISION, IKResult, Solution, assemble
from pinik.ik.targets import Target, as_target
from pinik.ik.targetset import SetCollisionProblem, SetProblem, TargetSet, is_target_set
from pinik.model.robot import Robot
from pinik.search.minimize import Minimum, SearchOptions, SearchResult, SearchTracer, minimize

__all__ = ["PROBLEM_TYPES", "make_problem", "out_of_reach", "run", "search"]

PROBLEM_TYPES: dict[tuple[bool, bool], type[ChainProblem]] = {
    (False, False): ChainProblem,
    (True, False): SetProblem,
    (False, True): CollisionProblem,
    (True, True): SetCollisionProblem,
}
"""The problem's type for (a target set, collisions checked)."""

FAST_TRIES = 3
"""Single solves with collision checking first try this many answers of the compiled search
(each continuing the random stream), before the search that checks and repairs every end point."""


def check_robot(robot: object) -> Robot:
    """``robot``, checked to be a :class:`~pinik.Robot`.

    Raises:
        InvalidArgumentError: it is not one.
    """
    if not isinstance(robot, Robot):
        raise InvalidArgumentError(
            f"robot must be a pinik.Robot (from pinik.load_robot), got {type(robot).__name__}"
        )
    return robot


def check_target(robot: Robot, target: object) -> Target:
    """The checked target of a solve (a pose in any form becomes a pose target).

    Raises:
        InvalidArgumentError: ``robot`` is no :class:`~pinik.Robot`.
        InvalidPoseError: ``target`` is neither a target nor a pose
            (:func:`pinik.ik.targets.as_target` names the forms).
    """
    check_robot(robot)
    return target if type(target) is Target else as_target(target)


def make_problem(
    robot: Robot, target: object, options: SolveOptions, *, began: float | None = None
) -> ChainProblem:
    """The problem of solving ``target`` for ``robot`` as ``options`` ask.

    Args:
        robot: the robot, from :func:`pinik.load_robot`.
        target: a target or pose in any form, or a target set (see :func:`pinik.solve`).
        options: what is asked (collisions decide the type, ``box`` the search box).
        began: when the call began [s, ``time.perf_counter()``]: a collision-checked
            problem stops repairing at the time limit's search share from then.

    Returns:
        One of :data:`PROBLEM_TYPES`.

    Raises:
        InvalidArgumentError: ``robot`` is no Robot, or ``box`` is no
            :class:`pinik.core.box.Box` for a set (or fails its checks).
        InvalidPoseError, InvalidTargetError: ``target`` is no target or set.
        NoCollisionGeometryError: collisions asked of a robot without collision geometry.
    """
    check_robot(robot)
    box = options.box
    goal: Target | TargetSet
    if type(target) is Target and target.frame is None and target.relative_to is None:
        goal, is_set = target, False  # the common case: a target for the tip
    else:
        is_set = is_target_set(robot, target)
        goal = target_set(robot, target, box) if is_set else check_target(robot, target)
    if box is not None and not is_set and isinstance(box, (np.ndarray, list, tuple)):
        warnings.warn(
            "solve(box=) with a (dof, 4) array is deprecated; pass a pinik.core.box.Box "
            "(Box.from_array(array) converts one)",
            DeprecationWarning,
            stacklevel=4,
        )
    collision = options.collision
    kind = PROBLEM_TYPES[is_set, collision.enabled]
    if not collision.enabled:
        return kind(robot, goal, options.settings, box)  # type: ignore[arg-type]
    deadline = None if began is None else options.search_deadline(began)
    model = collision.model(robot)
    return kind(robot, goal, options.settings, model, collision.clearance, box, deadline)  # type: ignore[call-arg, arg-type]


def target_set(robot: Robot, targets: object, box: object) -> TargetSet:
    """The checked set of a solve (one target on another frame than the tip: a set of one).

    Raises:
        InvalidTargetError, FrameNotFoundError: see :meth:`TargetSet.of`.
        InvalidArgumentError: a ``box`` that is no :class:`pinik.core.box.Box`.
    """
    tset = TargetSet.of(robot, [targets] if isinstance(targets, Target) else targets)
    if box is not None and not isinstance(box, Box):
        raise InvalidArgumentError("box must be a pinik.core.box.Box")
    return tset


def run(problem: ChainProblem, options: SolveOptions, began: float | None = None) -> IKResult:
    """Solve ``problem`` as ``options`` ask: the answer of :func:`pinik.solve`.

    Args:
        problem: from :func:`make_problem`.
        options: the same options it was made with.
        began: when the call began [s, ``time.perf_counter()``]; a time limit and
            the result's ``stats.elapsed`` count from then (default: now).
    """
    began = time.perf_counter() if began is None else began
    if isinstance(problem, CollisionProblem):
        return run_free(problem, options, Stream(options.seed), began)
    if options.start is None:
        answer, starts = exact_answer(problem, options, began)
        if answer is not None:
            return answer
    else:
        exact = closed_form(problem, options, began)
        if exact is not None and reached(exact):
            return nearest_first(problem.package(exact, options, began), problem, options)
        starts = starts_of(exact)
    stream = Stream(options.seed)
    if problem.beyond_reach() > problem.settings.tolerance:
        return out_of_reach(problem, options, stream, began, starts)
    if starts is None and options.whole_search:
        answer = problem.quick_answer(stream, options, began)
        if answer is not None:
            return answer
    # out of reach of the closed form: the search, from its least-squares answers, finds the closest
    found, _ = searched(problem, options, stream, began, starts)
    result = problem.package(found, options, began)
    return result if starts is None else replace(result, method=BOTH)


def starts_of(exact: SearchResult | None) -> np.ndarray | None:
    """The closed form's answers as start points of a search (None: no closed form)."""
    if exact is None or not exact.minima:
        return None
    return np.array([m.x for m in exact.minima])


def search(
    problem: ChainProblem,
    options: SolveOptions,
    stream: Stream,
    began: float,
    hints: np.ndarray | None = None,
    trace: SearchTracer | None = None,
    mode: SearchOptions | None = None,
) -> SearchResult:
    """The global search of ``problem``: compiled, or :func:`~pinik.search.minimize.minimize`.

    The compiled first-solution and several-solutions searches give the same
    result as :func:`~pinik.search.minimize.minimize` (the tests hold them to each
    other) but cannot watch a clock, check collisions in Python, or record a trace.
    A time limit covers the whole call: the search stops early enough to leave time
    for packaging the answer (merging the minima, measuring them). ``mode``
    replaces the search options ``options`` give (``options.search``).
    """
    mode = options.search if mode is None else mode
    if not problem.stops_on_closest and mode.stall_repeats is not None:
        mode = replace(mode, stall_repeats=None)
    if problem.compiled and options.time_limit is None and trace is None:
        return problem.all_solutions(stream, mode, hints)
    return minimize(
        problem,
        problem.box,
        stream,
        mode,
        hints=hints,
        deadline=options.search_deadline(began),
        should_stop=problem.stop_check,
        trace=trace,
    )


def searched(
    problem: ChainProblem,
    options: SolveOptions,
    stream: Stream,
    began: float,
    more: np.ndarray | None = None,
    mode: SearchOptions | None = None,
) -> tuple[SearchResult, np.ndarray | None]:
    """:func:`search` from the start configurations (when given), and those start points.

    ``more`` are further start points (search coordinates, inside the box) after
    them; ``mode`` replaces the search options (see :func:`search`). Periodic
    joints of the minima then get the turn nearest the first start.
    """
    if options.start is None:
        return search(problem, options, stream, began, more, mode=mode), more
    robot = problem.robot
    hints = start_points(problem, options.start)
    if more is not None:
        hints = np.ascontiguousarray(np.vstack([hints, more]))
    found = search(problem, options, stream, began, hints, mode=mode)
    reference = robot.theta_from_q(np.atleast_2d(np.asarray(options.start, float))[0])
    box = None if problem.box_array is None else problem.box
    return nearest_turns(robot, found, reference, box), hints


CLOSEST_REPEATS = 4
"""A target beyond the reach bound stops its search for the closest configuration once the
closest end point has been found again this many times (``SearchOptions.stall_repeats``)."""


def out_of_reach(
    problem: ChainProblem,
    options: SolveOptions,
    stream: Stream,
    began: float,
    starts: np.ndarray | None = None,
) -> IKResult:
    """The answer for a target beyond the robot's reach bound: not reached, and the closest.

    No configuration can reach it (:meth:`ChainProblem.beyond_reach` exceeds the
    tolerance), so no search for solutions runs: a first-solution search that stops
    as soon as its local searches keep ending at the same closest minimum
    (:data:`CLOSEST_REPEATS`) gives the closest configuration, with the start
    configurations and the time limit honoured; ``starts`` (the closed form's
    least-squares answers, where the chain has one) are tried first.
    ``stats.stop_reason`` is ``"beyond_reach"``.
    """
    mode = replace(
        options.search,
        first_only=True,
        max_minima=None,
        stall_after=0,
        stall_repeats=CLOSEST_REPEATS,
    )
    found, _ = searched(problem, options, stream, began, starts, mode)
    found = replace(found, minima=[], stop_reason="beyond_reach")
    result = problem.package(found, options, began)
    return result if starts is None else replace(result, method=BOTH)


def run_free(
    problem: CollisionProblem, options: SolveOptions, stream: Stream, began: float
) -> IKResult:
    """:func:`run` for a collision-checked problem.

    Where the chain has a closed form, its answers are checked first: a free one
    answers, and on a six-joint arm (whose answers are every solution) none free
    means none is. Else one solution over the whole box is first looked for
    among the plain search's answers (most targets have free ones); else the
    search checks and repairs every end point, and an unreachable target gets
    the closest free configuration.
    """
    if options.whole_search:
        answer = first_exact_free(problem, options, began)
        if answer is not None:
            return problem.measured(answer, began)
    exact = closed_form(problem, options, began)
    method = GLOBAL_SEARCH
    if exact is not None and (reached(exact) or (problem.collided and exact.exhaustive)):
        found, hints = exact, None  # every solution: none free means none is
    else:
        if options.whole_search and exact is None:
            answer = first_free(problem, options, stream, began)
            if answer is not None:
                return problem.measured(answer, began)
        found, _ = searched(problem, options, stream, began, starts_of(exact))
        hints = None if options.start is None else start_points(problem, options.start)
        method = GLOBAL_SEARCH if exact is None else BOTH
    robot, target, settings = problem.robot, problem.target, problem.settings
    result = assemble(robot, target, settings, found, options.max_solutions, began=began)
    best = result.best
    if best.clearance is None or math.isnan(best.clearance):
        best = replace(best, clearance=problem.collisions.clearance(best.q))
    if not result.reached:
        # the free configuration nearest the target, sliding along the obstacles
        late = options.search_deadline(began, CLOSEST_SHARE)
        best = closest_solution(problem, best, hints, stream, late)
    status = ONLY_IN_COLLISION if not result.reached and problem.collided else result.status
    stats = result.stats._replace(elapsed=time.perf_counter() - began)
    method = result.method if method == GLOBAL_SEARCH else method
    result = replace(result, best=best, status=status, stats=stats, method=method)
    return problem.measured(result, began)


def closed_form(
    problem: ChainProblem, options: SolveOptions, began: float | None = None
) -> SearchResult | None:
    """The closed form's answers of ``problem`` (:func:`pinik.ik.analytic.exact_search`), or None.

    One solution wanted: the best (lowest objective), or with start
    configurations the successful one nearest the first start. With start
    configurations, the successful answers come first, nearest the first start
    first, each periodic joint on the turn nearest it.

    Raises:
        InvalidArgumentError: ``method="closed form"`` for a problem without one.
    """
    found = exact_search(problem, options, began)
    if found is None:
        return None
    if not found.minima:
        return found
    if options.start is None:
        if options.several:
            return found
        best = min((m for m in found.minima if m.success), key=lambda m: m.f, default=None)
        return replace(found, minima=[best] if best is not None else found.minima)
    robot = problem.robot
    reference = robot.theta_from_q(check_start(robot, options.start)[0])
    box = None if problem.box_array is None else problem.box
    found = nearest_turns(robot, found, reference, box)
    near = problem.box.distance(np.array([m.x for m in found.minima]), reference)
    missed = np.array([not m.success for m in found.minima])
    order = [found.minima[i] for i in np.lexsort((near, missed))]
    return replace(found, minima=order if options.several else order[:1])


def nearest_first(result: IKResult, problem: ChainProblem, options: SolveOptions) -> IKResult:
    """``result`` with the solutions nearest the first start configuration first (if given)."""
    if options.start is None or len(result.solutions) < 2:
        return result
    reference = problem.robot.theta_from_q(check_start(problem.robot, options.start)[0])
    thetas = problem.robot.theta_from_q(np.array([s.q for s in result.solutions]))
    order = np.argsort(problem.box.distance(thetas, reference), kind="stable")
    solutions = tuple(result.solutions[i] for i in order)
    return replace(result, best=solutions[0], solutions=solutions)


def first_exact_free(
    problem: CollisionProblem, options: SolveOptions, began: float
) -> IKResult | None:
    """The best closed-form solution that keeps the clearance, or None (none, or no closed form).

    Each is checked once, best first, with the clearance measured as it is
    checked (as :func:`first_free` checks the search's answers).
    """
    answer, _ = exact_answer(problem, options, began, every=True)
    if answer is None:
        return None
    for solution in answer.solutions:
        gap = problem.collisions.clearance(solution.q)
        if gap >= problem.clearance:
            best = replace(solution, clearance=gap)
            stats = answer.stats._replace(elapsed=time.perf_counter() - began)
            return IKResult(True, best, (best,), answer.target, stats, method=answer.method)
    return None


def first_free(
    problem: CollisionProblem, options: SolveOptions, stream: Stream, began: float
) -> IKResult | None:
    """The first of :data:`FAST_TRIES` plain answers that keeps the clearance, or None."""
    for _ in range(FAST_TRIES):
        result = problem.plain_answer(stream, options, began)
        if not result.reached:
            return None
        gap = problem.collisions.clearance(result.best.q)  # the free check and the value at once
        if gap >= problem.clearance:
            best = replace(result.best, clearance=gap)
            stats = result.stats._replace(elapsed=time.perf_counter() - began)
            return IKResult(True, best, (best,), result.target, stats)
    return None


def closest_solution(
    problem: CollisionProblem,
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
    robot, clearance = problem.robot, problem.clearance
    is_free = best.clearance is not None and best.clearance >= clearance
    free = [robot.theta_from_q(best.q)] if is_free else []
    free += [] if hints is None else list(hints)
    found = closest_free(
        problem, problem.collisions, stream, problem.colliding, free, clearance, deadline
    )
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


def start_points(problem: ChainProblem, start) -> np.ndarray:
    """The start configurations as search points in ``problem``'s box (k, dof).

    Periodic joints are brought into the box's turn, bounded ones clipped to it.

    Raises:
        InvalidArgumentError: ``start`` fails :func:`check_start`.
    """
    robot = problem.robot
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


def nearest_turns(
    robot: Robot, found: SearchResult, reference: np.ndarray, box: Box | None = None
) -> SearchResult:
    """The search's minima with periodic joints shifted by whole turns towards ``reference``.

    Shifts stay within the joint limits and, with a search ``box``, inside it (its
    periodic coordinates are compared modulo 2π, so any turn is inside); the minima
    are copies (``found`` is not changed).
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
    if box is not None:
        ok &= box.periodic[periodic] | (
            (shifted >= box.lower[periodic]) & (shifted <= box.upper[periodic])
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
