"""Solving a target set: :func:`pinik.solve` with several frames (see :mod:`pinik.ik.targetset`).

The search is :func:`pinik.solve`'s on the set's problem
(:class:`~pinik.ik.targetset.SetProblem`): the compiled first-solution or
several-solutions search, or :func:`pinik.search.minimize.minimize` with a time limit
or start configurations; with a world, the collision-checked problem
(:class:`~pinik.ik.targetset.SetCollisionProblem`, through the same
:func:`pinik.ik.solve._solve_free` as a target's). Every answer's term errors are
measured with Pinocchio, or taken from the compiled chains that met them.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from pinik.core.box import Box
from pinik.core.checks import check_time_limit
from pinik.core.errors import InvalidArgumentError
from pinik.core.stream import Stream
from pinik.ik.local import kernel_options
from pinik.ik.settings import Settings
from pinik.ik.targetset import SetCollisionProblem, SetProblem, TargetError, TargetSet
from pinik.kernels import Kernel, kernel
from pinik.model.robot import Robot
from pinik.search.minimize import Minimum, SearchResult, minimize


def solve_set(
    robot: Robot,
    targets,
    *,
    all_solutions=False,
    max_solutions=None,
    distinct=None,
    tolerance=None,
    orientation_tolerance=None,
    preset=None,
    seed=None,
    time_limit=None,
    box=None,
    start=None,
    world=None,
    self_collision=None,
    clearance=0.0,
    began: float | None = None,
):
    """:func:`pinik.solve` for a target set (see there; it calls this)."""
    from pinik.ik.solve import (
        SEARCH_SHARE,
        _nearest_turns,
        _start_points,
        check_collision_options,
        mode_options,
        solve_mode,
    )

    began = time.perf_counter() if began is None else began
    checked = None
    if world is not None or self_collision is not None or clearance != 0.0:
        checked = check_collision_options(world, self_collision, clearance)
    tset = TargetSet.of(robot, targets)
    check_time_limit(time_limit)
    max_solutions, seed, settings, several = solve_mode(
        all_solutions, max_solutions, seed, preset, distinct, tolerance, orientation_tolerance
    )
    if box is not None and not isinstance(box, Box):
        raise InvalidArgumentError("box must be a pinik.core.box.Box")
    options = mode_options(settings, not several, max_solutions if several else None, time_limit)
    stream = Stream(seed)
    if checked:
        from pinik.ik.solve import _solve_free, assemble

        def first(stream: Stream):
            found = SetProblem(robot, tset, settings).first_solution(stream, options)
            return assemble(robot, tset, settings, found)  # type: ignore[arg-type]

        result = _solve_free(
            robot,
            tset,  # type: ignore[arg-type]
            settings,
            world,
            checked,
            float(clearance),
            several,
            max_solutions,
            seed,
            time_limit,
            box,
            start,
            began,
            first=first,
            problem_type=SetCollisionProblem,
        )
        return _measured(robot, tset, settings, result, began)
    groups = tset.groups(robot) if box is None and start is None and time_limit is None else []
    if options.first_only and len(groups) > 1:
        found, measured = _first_by_parts(robot, tset, settings, options, stream, groups)
        if not any(m.success for m in found.minima) and found.closest is not None:
            found, measured = _polish_closest(robot, tset, settings, found, box), None
        return _packaged(robot, tset, settings, found, max_solutions, began, measured)
    problem = SetProblem(robot, tset, settings, box)
    hints = None if start is None else _start_points(robot, problem, start)
    if time_limit is None and options.first_only:
        found = problem.first_solution(stream, options, hints)
    elif time_limit is None:
        found = problem.all_solutions(stream, options, hints)
    else:
        deadline = began + SEARCH_SHARE * time_limit
        found = minimize(problem, problem.box, stream, options, hints=hints, deadline=deadline)
    if hints is not None:
        reference = robot.theta_from_q(np.atleast_2d(np.asarray(start, float))[0])
        found = _nearest_turns(robot, found, reference)
    late = time_limit is not None and time.perf_counter() > began + SEARCH_SHARE * time_limit
    if not any(m.success for m in found.minima) and found.closest is not None and not late:
        found = _polish_closest(robot, tset, settings, found, box)
    return _packaged(robot, tset, settings, found, max_solutions, began)


def _packaged(
    robot: Robot,
    tset: TargetSet,
    settings: Settings,
    found: SearchResult,
    max_solutions: int | None,
    began: float,
    measured=None,
):
    """The search's result as an IKResult whose solutions carry every term's errors.

    The errors are measured with Pinocchio, or, with ``measured`` (each term's
    errors at the one solution, as its part's compiled chain measured them at the
    end of its local search), taken from there.
    """
    from pinik.ik.solve import assemble

    result = assemble(robot, tset, settings, found, max_solutions)  # type: ignore[arg-type]
    if measured is not None and len(result.solutions) == 1:
        tol_p, tol_o = settings.tolerance, settings.orientation_tolerance
        errors = tuple(
            TargetError(name, pe, oe, pe <= tol_p and oe <= tol_o)
            for name, (pe, oe) in zip(tset.names, measured)
        )
        solution = replace(result.best, target_errors=errors)
        stats = result.stats._replace(elapsed=time.perf_counter() - began)
        return replace(result, best=solution, solutions=(solution,), stats=stats)
    return _measured(robot, tset, settings, result, began)


def _measured(robot: Robot, tset: TargetSet, settings: Settings, result, began: float):
    """``result`` with every solution's (and the best's) term errors measured with Pinocchio."""
    solutions = tuple(_with_errors(tset, robot, settings, s) for s in result.solutions)
    best = solutions[0] if result.reached else _with_errors(tset, robot, settings, result.best)
    stats = result.stats._replace(elapsed=time.perf_counter() - began)
    return replace(result, best=best, solutions=solutions, stats=stats)


def _first_by_parts(
    robot: Robot, tset: TargetSet, settings: Settings, options, stream: Stream, groups: list
) -> tuple[SearchResult, list | None]:
    """The first solution of a set whose parts share no joint: each part on its own joints.

    Two arms on a fixed torso are two searches of 7 joints rather than one of 14:
    each part's search and local searches run over its own degrees of freedom
    only (the same compiled search, on the part's chains). The joints no term
    moves keep their neutral values. The answer is reached when every part is.
    Also returns each term's (position, orientation) errors when every part is
    one term (the chain's measure at the end of its local search), else None.
    """
    from pinik.ik.local import search_arguments
    from pinik.kernels import first_solution

    x = robot.theta_from_q(robot.neutral())
    f, ok, pe, oe = 0.0, True, 0.0, 0.0
    rounds = samples = local = successes = 0
    measured: list | None = [None] * len(tset.targets)
    began = time.perf_counter()
    for terms, cols in groups:
        part = tset.part(terms)
        box, template = _part_kernel(robot, part, cols, settings)
        goals = [t.goal for t in part.targets]
        single = isinstance(template, Kernel)  # one term on one frame: a chain's search
        k = template._replace(goal=np.array(goals[0] if single else goals, dtype=float))
        search = search_arguments(box, options)
        got = first_solution(k, search, stream.state, np.empty((0, box.dim)))
        rounds += got.rounds
        samples += got.rounds * search.samples_per_round
        local += got.local_searches
        successes += got.successes
        if got.x is None:  # no local search ran: this part stays where it was
            ok = False
            continue
        x[cols] = got.x
        f += got.f
        ok = ok and got.found and got.success
        pe, oe = max(pe, got.position_error), max(oe, got.orientation_error)
        if measured is not None and len(terms) == 1:
            measured[terms[0]] = (got.position_error, got.orientation_error)
        else:
            measured = None
    best = Minimum(x, f, ok, info=np.array([pe, oe]))
    stop = "first_solution" if ok else ("max_local" if local else "max_rounds")
    found = SearchResult(
        [best] if ok else [],
        rounds,
        samples,
        local,
        successes,
        stop,
        time.perf_counter() - began,
        best,
    )
    return found, (measured if ok else None)


_PARTS: dict[tuple, tuple[Robot, Box, object]] = {}


def _part_kernel(robot: Robot, part: TargetSet, cols: np.ndarray, settings: Settings):
    """The search box of a part's joints and its kernel (with the goals of the first call).

    A part of one target on one frame gets a chain's kernel (:class:`pinik.kernels.Kernel`),
    the same search as a single solve; a larger part, a set's.

    Kept per robot, frames, joints, target kinds and settings: a run of solves of
    the same kind of set builds its chains once; only the goals change.
    """
    kinds = tuple((t.kind, t.frame, t.relative_to) for t in part.targets)
    key = (id(robot), kinds, tuple(cols.tolist()), settings)
    kept = _PARTS.get(key)
    if kept is not None and kept[0] is robot:
        return kept[1], kept[2]
    full = robot.box
    box = Box(full.lower[cols], full.upper[cols], full.periodic[cols], full.center[cols])
    chains = [robot.frame_chain(name).on_columns(cols, box) for name in part.frames]
    if len(part.targets) == 1 and part.targets[0].relative_to is None:
        # one frame, one target: the chain's own kernels, as a single solve runs them
        template = kernel(chains[0], part.targets[0].goal, kernel_options(settings))
    else:
        template = part.kernel_on(settings, chains, chains[0].box)
    if len(_PARTS) > 64:
        _PARTS.clear()
    _PARTS[key] = (robot, box, template)
    return box, template


POLISH_ITERATIONS = 20
"""An unreachable set's closest configuration gets this many times the local search's iterations."""


def _polish_closest(robot: Robot, tset: TargetSet, settings: Settings, found, box):
    """The search's result with its closest end point refined by a longer local search.

    When one term is out of reach its residual dominates the stacked residual
    and the local searches end before the other terms are met; a longer search
    from the closest end point meets them, so that the closest configuration
    misses only what cannot be met.
    """
    longer = settings.with_(max_iterations=POLISH_ITERATIONS * settings.max_iterations)
    problem = SetProblem(robot, tset, longer, box)
    closest = found.closest
    runs = problem.local(np.asarray(closest.x, dtype=float)[None], True)
    if not runs.f[0] < closest.f:
        return found
    info = None if runs.info is None else runs.info[0]
    better = Minimum(runs.x[0], float(runs.f[0]), bool(runs.success[0]), info=info)
    minima = [better] if better.success else list(found.minima)
    return SearchResult(
        minima,
        found.rounds,
        found.samples,
        found.local_searches + 1,
        found.successes + int(better.success),
        found.stop_reason,
        found.elapsed,
        better,
    )


def _with_errors(tset: TargetSet, robot: Robot, settings: Settings, solution):
    errors = tset.target_errors(robot, solution.q, settings)
    return replace(
        solution, target_errors=errors, reached=solution.reached and all(e.reached for e in errors)
    )
