"""The IK problem the global search sees: a robot, a target and settings as a box and a function.

:class:`ChainProblem` packages them as the "box and function" that
:func:`pinik.search.minimize.minimize` needs; its objective and its local searches
(Levenberg-Marquardt on the target's residual, ``½‖e(θ)‖²``) are the compiled
kernels of :mod:`pinik.kernels`, on the chain read off the Pinocchio model.
Its hooks (:meth:`ChainProblem.quick_answer`, :meth:`ChainProblem.package`, ...) are
the steps of :func:`pinik.ik.problems.run` that the other problems (target sets,
collision checks) change. :func:`nearest_solution` slides a solution of a redundant target towards a
reference configuration.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import time
from collections.abc import Callable

import numpy as np

from pinik import kernels
from pinik.core.box import Box
from pinik.core.checks import check_box
from pinik.core.stream import Stream
from pinik.ik.options import SolveOptions, mode_options
from pinik.ik.result import IKResult, Solution, assemble
from pinik.ik.settings import Settings
from pinik.ik.targets import Target
from pinik.kernels.layout import WEIGHT
from pinik.model.robot import Robot
from pinik.search.minimize import (
    LocalRuns,
    Minimum,
    SearchOptions,
    SearchResult,
    SearchStats,
    default_samples,
)


@functools.lru_cache(maxsize=64)
def kernel_options(settings: Settings) -> np.ndarray:
    """The kernels' ``opts`` array for a set of settings (cached and read-only)."""
    tol_p, tol_o = settings.local_tolerances
    return kernels.Options(
        tol_position=tol_p,
        tol_orientation=tol_o,
        weight=settings.weight,
        max_iterations=settings.max_iterations,
        damping=settings.damping,
        alpha=settings.alpha,
        metric=settings.metric.value,
        reach_position=settings.tolerance,
        reach_orientation=settings.orientation_tolerance,
    ).array()


_LAST_ARGUMENTS: dict[SearchOptions, tuple[Box, kernels.SearchArguments]] = {}


def search_arguments(box: Box, options: SearchOptions) -> kernels.SearchArguments:
    """:func:`pinik.search.minimize.minimize`'s options for the compiled searches.

    The last arguments made for each set of options are kept with their box: a run
    of solves on one robot's whole joint box builds them once.
    """
    last = _LAST_ARGUMENTS.get(options)
    if last is not None and last[0] is box:
        return last[1]
    n_round = options.samples_per_round or default_samples(box.dim, options.first_only)
    made = kernels.search_arguments(box, options, n_round)
    if len(_LAST_ARGUMENTS) > 64:
        _LAST_ARGUMENTS.clear()
    _LAST_ARGUMENTS[options] = (box, made)
    return made


def first_result(
    found: kernels.FirstSolution, search: kernels.SearchArguments, elapsed: float
) -> SearchResult:
    """The :class:`SearchResult` of a compiled first-solution search."""
    best = None
    if found.x is not None:
        errors = np.array([found.position_error, found.orientation_error])
        best = Minimum(found.x, found.f, found.success, info=errors)
    return SearchResult(
        minima=[best] if found.found and best is not None else [],
        rounds=found.rounds,
        samples=found.rounds * search.samples_per_round,
        local_searches=found.local_searches,
        successes=found.successes,
        stop_reason=first_stop_reason(
            found.found, found.local_searches, search.max_local, found.stalled
        ),
        elapsed=elapsed,
        closest=best,
    )


def all_result(
    found: kernels.AllSolutions, search: kernels.SearchArguments, elapsed: float
) -> SearchResult:
    """The :class:`SearchResult` of a compiled several-solutions search."""
    info = np.column_stack([found.position_error, found.orientation_error])
    minima = [
        Minimum(x, f, True, hits, row)
        for x, f, hits, row in zip(found.x, found.f.tolist(), found.hits.tolist(), info)
    ]
    closest = None
    if found.closest is not None:
        errors = np.array([found.closest_position_error, found.closest_orientation_error])
        closest = Minimum(found.closest, found.closest_f, found.closest_success, info=errors)
    return SearchResult(
        minima=minima,
        rounds=found.rounds,
        samples=found.rounds * search.samples_per_round,
        local_searches=found.local_searches,
        successes=found.successes,
        stop_reason=found.stop_reason,
        elapsed=elapsed,
        closest=closest,
    )


def first_stop_reason(
    found: bool, local_searches: int, max_local: int, stalled: bool = False
) -> str:
    """Why a first-solution search stopped: a solution, its converged closest minimum, a budget."""
    if found:
        return "first_solution"
    if stalled:
        return "closest_converged"
    return "max_local" if local_searches >= max_local else "max_rounds"


@functools.lru_cache(maxsize=16)
def no_hints(d: int) -> np.ndarray:
    """An empty (0, d) array of start points (shared; do not modify it)."""
    return np.empty((0, d))


def _hints(hints: np.ndarray | None, d: int) -> np.ndarray:
    if hints is None:
        return no_hints(d)
    return np.ascontiguousarray(hints, dtype=float).reshape(-1, d)


class ChainProblem:
    """A robot, a target and settings as a box and a function (a search ``Problem``).

    Args:
        robot: the chain.
        target: the goal of its tip.
        settings: tolerances and weights.
        box: search box, a :class:`pinik.core.box.Box` (a (dof, 4) array of rows
            (lower, upper, periodic, centre) is still accepted but deprecated);
            default: the robot's whole joint box. It is checked
            (:func:`pinik.core.checks.check_box`) and cut at the joint limits; local
            searches stay inside it.

    Attributes:
        box: the search box.
        kernel: the compiled kernels' view of the problem (:class:`pinik.kernels.Kernel`),
            made when first read.
        compiled: the compiled searches run this problem (:meth:`first_solution`,
            :meth:`all_solutions`); else only :func:`~pinik.search.minimize.minimize` does.
        stop_check: a function the search asks after each round whether to stop, or None.
        stops_on_closest: the search may stop once its local searches keep ending at
            the closest minimum without a success (``SearchOptions.stall_repeats``):
            the objective's minima are the answer for a target out of reach.
    """

    compiled: bool = True
    stop_check: Callable[[], str | None] | None = None
    stops_on_closest: bool = True

    def __init__(
        self,
        robot: Robot,
        target: Target,
        settings: Settings,
        box: Box | np.ndarray | None = None,
    ) -> None:
        self.robot = robot
        self.target = target
        self.settings = settings
        self.box_array = self._search_box(box)

    def aimed_at(self, target: Target) -> ChainProblem:
        """This problem (robot, settings, box) for another target, its box not checked again."""
        other = copy.copy(self)
        other.target = target
        other.__dict__.pop("kernel", None)  # made again for the new goal when first read
        return other

    @functools.cached_property
    def kernel(self) -> kernels.Kernel:
        """The compiled kernels' view of the problem (made once, when first read)."""
        options = kernel_options(self.settings)
        return kernels.kernel(self.robot.chain, self.target.goal, options, self.box_array)

    def _search_box(self, box: Box | np.ndarray | None) -> np.ndarray | None:
        """Set :attr:`box` from ``box`` (checked and cut at the joint limits); its kernel array.

        None (the robot's whole joint box) gives None: the kernels then read the chain's.
        """
        robot = self.robot
        if box is None:
            self.box = robot.box
            return None
        box_array = check_box(box, robot.lower, robot.upper, robot.continuous)
        if isinstance(box, Box) and (
            np.array_equal(box_array[:, 0], box.lower)
            and np.array_equal(box_array[:, 1], box.upper)
        ):
            self.box = box  # already inside the joint limits: no second copy
        else:
            self.box = Box.from_array(box_array)
        return box_array

    def plain_answer(self, stream: Stream, options: SolveOptions, began: float) -> IKResult:
        """The compiled first-solution search's answer over the whole joint box, packaged."""
        return first_answer(self.robot, self.target, self.settings, stream, began)

    def quick_answer(self, stream: Stream, options: SolveOptions, began: float) -> IKResult | None:
        """The answer of a whole search without the general pipeline, or None.

        Asked when :attr:`~pinik.ik.options.SolveOptions.whole_search`; for a
        chain, :meth:`plain_answer` with the closest configuration of an
        unreachable target polished (:meth:`polish_closest`).
        """
        return first_answer(self.robot, self.target, self.settings, stream, began, self)

    def package(self, found: SearchResult, options: SolveOptions, began: float) -> IKResult:
        """The search's result as the answer of a solve (:func:`pinik.ik.result.assemble`).

        Without a success, the closest end point is polished first (:meth:`polish_closest`).
        """
        if found.closest is not None and not found.successes:
            found = self.polish_closest(found)
        return assemble(
            self.robot, self.target, self.settings, found, options.max_solutions, began=began
        )

    def polish_closest(self, found: SearchResult) -> SearchResult:
        """The search's result with its closest end point moved to the objective's own minimum.

        See :func:`polished`; the result is unchanged unless that lowers the objective.
        """
        closest = found.closest
        if closest is None:
            return found
        better = polished(self, closest)
        if better is closest:
            return found
        return dataclasses.replace(found, closest=better)

    def measured(self, result: IKResult, began: float) -> IKResult:
        """``result`` with what this problem measures on its own added (a chain: nothing)."""
        return result

    def beyond_reach(self) -> float:
        """How far the target's position lies outside the robot's reach bound [m] (≤ 0: inside).

        The bound is :attr:`pinik.model.chain.Chain.reach_bound`: no configuration
        brings the tip closer to the target's position than this.
        """
        return self.robot.chain.reach_bound.beyond(self.target.position_goal)

    def objective(self, x: np.ndarray, known: np.ndarray) -> np.ndarray:
        """The paper's objective (with the repulsion r from ``known``) at each row of ``x``."""
        return kernels.objective(self.kernel, x, known, self.settings.gamma, self.settings.distinct)

    def local(self, x0: np.ndarray, first_only: bool) -> LocalRuns:
        """Levenberg-Marquardt from each row of ``x0``."""
        return self.ended(kernels.local_searches(self.kernel, x0, first_only))

    def ended(self, ends: kernels.LocalEnds) -> LocalRuns:
        """Local searches' end points as the search sees them: objective values and successes."""
        perr, oerr = ends.position_error, ends.orientation_error
        success = (
            ends.converged
            & (perr <= self.settings.tolerance)
            & (oerr <= self.settings.orientation_tolerance)
        )
        if self.kernel.geodesic:
            f = perr + self.settings.alpha * oerr
        else:
            f = self.objective(ends.x, np.empty((0, ends.x.shape[1])))
        return LocalRuns(ends.x, f, success, np.column_stack([perr, oerr]))

    @property
    def curves(self) -> bool:
        """The solutions form curves: the chain has one joint more than the target constrains."""
        return kernels.has_curves(self.kernel)

    def neighbours(self, x: np.ndarray, step: float, away: np.ndarray | None) -> np.ndarray:
        """Start points a ``step`` along the curve of solutions through ``x``.

        See :func:`pinik.kernels.walk` (none at a singular ``x`` or without :attr:`curves`).
        """
        return kernels.walk(self.kernel, x, step, away)

    def neighbours_of(self, X: np.ndarray, step: float) -> np.ndarray:
        """:meth:`neighbours` of every row of ``X`` (m, d), either way, one row after another."""
        return kernels.walk_all(self.kernel, X, step)

    @property
    def rank(self) -> int:
        """Rows of the residual that constrain the robot (position 3, pose 6, upright 5)."""
        return int(kernels.task_rank(self.kernel.goal))

    def residual_and_jacobian(self, x: np.ndarray, weight: float) -> tuple[np.ndarray, np.ndarray]:
        """The target's residual at ``x`` (orientation rows times ``weight``) and its Jacobian."""
        k = self.kernel
        x = np.asarray(x, dtype=float)
        e, J = np.empty(6), np.empty((6, x.shape[0]))
        m, _, _ = kernels.residual_and_jacobian(x, k.links, k.axes, k.goal, weight, e, J)
        return e[:m], J[:m]

    def measure(self, x: np.ndarray) -> LocalRuns:
        """The target's errors at one configuration ``x`` (as if a local search ended there)."""
        k = self.kernel
        x = np.asarray(x, dtype=float)
        e, J = np.empty(6), np.empty((6, x.shape[0]))
        _, perr, oerr = kernels.residual_and_jacobian(
            x, k.links, k.axes, k.goal, self.settings.weight, e, J
        )
        ok = perr <= self.settings.tolerance and oerr <= self.settings.orientation_tolerance
        if self.kernel.geodesic:
            f = perr + self.settings.alpha * oerr
        else:
            f = float(self.objective(x[None], np.empty((0, x.shape[0])))[0])
        return LocalRuns(x[None].copy(), np.array([f]), np.array([ok]), np.array([[perr, oerr]]))

    def first_solution(
        self, stream: Stream, options: SearchOptions, hints: np.ndarray | None = None
    ) -> SearchResult:
        """The first-solution search of :func:`pinik.search.minimize.minimize` in one compiled call.

        Gives the same result as ``minimize(self, self.box, stream, options)`` with
        ``options.first_only`` (the tests hold the two to each other); it cannot
        watch a time limit, so callers with one use :func:`~pinik.search.minimize.minimize`.
        """
        start = time.perf_counter()
        search = search_arguments(self.box, options)
        found = kernels.first_solution(
            self.kernel, search, stream.state, _hints(hints, self.box.dim)
        )
        return first_result(found, search, time.perf_counter() - start)

    def all_solutions(
        self, stream: Stream, options: SearchOptions, hints: np.ndarray | None = None
    ) -> SearchResult:
        """The several-solutions search of :func:`~pinik.search.minimize.minimize`, compiled.

        Gives the same result as ``minimize(self, self.box, stream, options,
        hints=hints)`` (the same rounds, samples, local searches, stop reason and
        minima, in the same order; the tests hold the two to each other). With
        ``options.first_only`` it is :meth:`first_solution`. It cannot watch a
        time limit (``options.time_limit`` is not read), so callers with one use
        :func:`~pinik.search.minimize.minimize`.
        """
        if options.first_only:
            return self.first_solution(stream, options, hints)
        start = time.perf_counter()
        search = search_arguments(self.box, options)
        found = kernels.all_solutions(
            self.kernel,
            search,
            stream.state,
            _hints(hints, self.box.dim),
            max_minima=options.max_minima,
            distinct=options.distinct,
            bayes=options.bayes,
            stop_value=options.stop_value,
            gamma=self.settings.gamma,
            u=self.settings.distinct,
            unseen=options.unseen,
            walk=options.walk,
        )
        return all_result(found, search, time.perf_counter() - start)


def nearest_solution(
    problem: ChainProblem, theta: np.ndarray, reference: np.ndarray, iterations: int = 12
) -> np.ndarray:
    """Slide a solution along the target's solution set towards ``reference``.

    For a redundant target (a 7-joint arm, an upright target on a 6-joint arm)
    the solutions form a continuum; this moves ``theta`` to the one nearest
    ``reference`` (in joint space) by steps ``δ = −J⁺e + (I − J⁺J)(reference − θ)``:
    a Gauss-Newton correction of the residual plus the part of the way to the
    reference that does not disturb it. Joints stay inside the problem's box.
    The result is returned only if it still meets the tolerances and is nearer;
    otherwise ``theta`` comes back unchanged.
    """
    k = problem.kernel
    box = problem.box
    x = np.array(theta, dtype=float)
    ref = np.ascontiguousarray(reference, dtype=float)
    start_dist = float(np.linalg.norm(box.delta(x, ref)))
    if start_dist < 1e-9:
        return x
    kernels.slide(
        k.links,
        k.axes,
        k.goal,
        float(problem.settings.weight),
        box.lower,
        box.upper,
        np.ascontiguousarray(box.periodic),
        x,
        ref,
        int(iterations),
    )
    # finish on the solution set with Levenberg-Marquardt from the slid point
    runs = problem.local(x[None], True)
    x_final = runs.x[0]
    if runs.success[0] and np.linalg.norm(box.delta(x_final, ref)) < start_dist:
        return x_final
    return np.array(theta, dtype=float)


POLISH_ROUNDS = 2
"""Re-weighted local searches :func:`polished` runs at most on an unreachable target's closest
configuration; each may only lower its objective (``scripts/bench_unreachable.py`` measures it)."""


def polished(problem: ChainProblem, closest: Minimum) -> Minimum:
    """The closest end point of an unreached target, moved to a minimum of the objective itself.

    A local search minimises ``½(‖e_p‖² + w²‖e_o‖²)`` (``w``: the settings' weight),
    whose minima are not those of the objective ``f = ‖e_p‖ + α·‖e_o‖`` that ranks
    the end points: an unreachable target's end points stop at the least squares
    trade-off between position and orientation. With ``w² = α·‖e_p‖/‖e_o‖`` the two
    have parallel gradients, so local searches re-weighted so from the closest end
    point (iteratively reweighted least squares, at most :data:`POLISH_ROUNDS`, each
    kept only if it lowers ``f``) end at the objective's own minimum nearby. Only
    for the geodesic metric (the objective is then exactly ``f``); the closest
    end point is returned unchanged (the same object) when nothing lowers ``f``.
    """
    k = problem.kernel
    if not k.geodesic or closest.info is None or len(closest.info) != 2:
        return closest
    alpha = problem.settings.alpha
    opts = k.opts.copy()
    best = closest
    position_error, orientation_error = (float(v) for v in closest.info)
    for _ in range(POLISH_ROUNDS):
        if not (position_error > 0.0 and orientation_error > 0.0):
            break
        opts[WEIGHT] = (alpha * position_error / orientation_error) ** 0.5
        ends = kernels.local_searches(k._replace(opts=opts), best.x[None], True)
        pe, oe = float(ends.position_error[0]), float(ends.orientation_error[0])
        f = pe + alpha * oe
        if not f < best.f:
            break
        best = Minimum(ends.x[0], f, False, info=np.array([pe, oe]))
        position_error, orientation_error = pe, oe
    return best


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
    robot: Robot,
    target: Target,
    settings: Settings,
    stream: Stream,
    began: float,
    problem: ChainProblem | None = None,
) -> IKResult:
    """:func:`pinik.solve` for one solution over the whole joint box, without a time limit.

    The same answer as :func:`pinik.ik.result.assemble` of :meth:`ChainProblem.first_solution`
    (the tests hold them to each other), made without the intermediate search
    result when the search found a solution. Without one, the closest end point
    is polished by ``problem`` (:meth:`ChainProblem.polish_closest`), when given.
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
        if problem is not None and not result.successes:
            result = problem.polish_closest(result)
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
