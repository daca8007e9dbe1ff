"""Closed-form answers of pose targets, for chains whose geometry decomposes.

Where ``robot.kinematic_family`` has a closed form (:mod:`pinik.model.families`),
a pose target's solutions come from :mod:`pinik.kernels.analytic` instead of the
global search, and :func:`exact_search` returns them as a search result:

* a six-joint arm: every solution (up to 8), exact;
* a seven-joint arm: its solutions form curves; the held joint is swept over its
  range at the ``distinct`` spacing, and wherever two neighbouring samples of one
  branch lie more than ``distinct`` apart, between them again (:data:`REFINE`
  times), so the samples cover the curves at that spacing.

Each answer then gets its joints' turns inside their limits (periodic joints in
the search box's turn) and is polished by the chain's Levenberg-Marquardt local
search, which measures its errors; answers outside the joint limits are left
out. When no branch reaches the target, the polished least-squares answers are
the closest configurations.
"""

from __future__ import annotations

import time

import numpy as np

from pinik import kernels
from pinik.core.box import Box
from pinik.core.errors import InvalidArgumentError
from pinik.core.kinds import OrientationMetric, TargetKind
from pinik.ik.collisionproblem import CollisionProblem
from pinik.ik.local import ChainProblem, kernel_options
from pinik.ik.options import ANSWERED_IN_CLOSED_FORM, CLOSED_FORM, GLOBAL_SEARCH, SolveOptions
from pinik.ik.result import COST_RESOLUTION, IKResult, Solution
from pinik.ik.settings import Settings
from pinik.ik.targets import Target
from pinik.kernels import box_array
from pinik.kernels.analytic import (
    MAX_SOLUTIONS,
    answers,
    fit_box,
    polished,
    sweep_7r,
    thin_branches,
)
from pinik.kernels.layout import GOAL_POSITION, GOAL_ROTATION
from pinik.model.families import KinematicFamily, Lines
from pinik.model.robot import Robot
from pinik.search.minimize import LocalRuns, Minimum, SearchResult, SearchStats, distinct_rows

BOTH = "closed form + global search"
"""``IKResult.method`` where the global search went on from the closed form's answers.

No answer reached the target (the search finds the closest configuration), or
on a redundant arm none was free of collisions."""

REFINE = 12
"""How many times a seven-joint sweep may halve its step where a branch is sampled too thinly."""

SAMPLES_PER_SPACING = 3
"""A seven-joint sweep samples each branch this many times per ``distinct`` before thinning.

Thinned to samples ``distinct`` apart, consecutive kept samples are then at most
about 4/3 ``distinct`` apart, so every point of a curve lies within about
2/3 ``distinct`` of one."""

MAX_ANGLES = 4096
"""The most held angles one seven-joint sweep evaluates."""


class ClosedForm:
    """The closed form of one robot's chain: its family and the lines its kernel solves.

    Args:
        family: the chain's family (``closed_form`` must be True).
        lines: the chain's lines (:meth:`pinik.model.families.Lines.of`).
    """

    def __init__(self, family: KinematicFamily, lines: Lines) -> None:
        assert family.code is not None
        self.family = family
        self.code = family.code
        if family.held_joint is None and family.reversed:
            lines = lines.reversed()
        self.axes = np.ascontiguousarray(lines.axes)
        self.points = np.ascontiguousarray(lines.points)
        self.tip0 = np.ascontiguousarray(lines.tip0)
        self.lines = (self.code, family.reversed, self.axes, self.points, self.tip0)
        """What :func:`pinik.kernels.analytic.answers` reads of the lines."""
        self._options: dict[int, tuple[Settings, np.ndarray]] = {}

    def ends(
        self, problem: ChainProblem, deadline: float | None = None
    ) -> tuple[kernels.LocalEnds, np.ndarray, bool, bool]:
        """The answers of ``problem``'s pose target, turned into its box and polished there.

        Args:
            problem: a pose problem of the chain.
            deadline: when a seven-joint sweep stops refining its grid
                (``time.perf_counter()`` time; None: no limit).

        Returns:
            Their local searches' ends, the geodesic objective at each, whether
            one is singular (a six-joint answer that stands for a family), and
            whether the deadline cut a seven-joint sweep short.
        """
        robot, settings, box = problem.robot, problem.settings, problem.box_array
        chain = robot.chain
        box = chain.box if box is None else box
        goal = problem.target.goal
        opts = kernel_options(settings)
        held = self.family.held_joint
        rows, cut = None, False
        if held is not None:
            rows, cut = self.sweep(goal, problem.box, settings.distinct, deadline)
        size = MAX_SOLUTIONS if rows is None else len(rows)
        out = np.empty((size, problem.box.dim))
        status = np.empty(size, dtype=np.int64)
        perr, oerr, cost = np.empty(size), np.empty(size), np.empty(size)
        arrays = (chain.links, chain.axes, box, goal, opts)
        degenerate = np.zeros(1, dtype=np.bool_)
        if rows is None:
            n = answers(*arrays, self.lines, out, status, perr, oerr, cost, degenerate)
        else:
            n = polished(arrays, rows, out, status, perr, oerr, cost)
        ends = kernels.LocalEnds(out[:n], status[:n] == 1, perr[:n], oerr[:n])
        return ends, cost[:n], bool(degenerate[0]), cut

    def best(self, problem: ChainProblem) -> tuple:
        """The best answer of a six-joint ``problem`` alone, for a single solve.

        Returns:
            (x, position error, orientation error, cost, answers, reaching
            answers), or, when the best answer does not reach the target,
            (None, every polished answer, answers): start points for the search.
        """
        settings, box = problem.settings, problem.box_array
        chain = problem.robot.chain
        out = np.empty((MAX_SOLUTIONS, chain.dof))
        status = np.empty(MAX_SOLUTIONS, dtype=np.int64)
        perr, oerr, cost = np.empty(MAX_SOLUTIONS), np.empty(MAX_SOLUTIONS), np.empty(MAX_SOLUTIONS)
        degenerate = np.zeros(1, dtype=np.bool_)
        box = chain.box if box is None else box
        arrays = (chain.links, chain.axes, box, problem.target.goal, self.options(settings))
        n = answers(*arrays, self.lines, out, status, perr, oerr, cost, degenerate)
        if n == 0 or status[0] != 1:
            return None, out[:n], n
        hits = int(np.count_nonzero(status[:n] == 1))
        return out[0], float(perr[0]), float(oerr[0]), float(cost[0]), n, hits

    def options(self, settings: Settings) -> np.ndarray:
        """The kernels' options for ``settings`` (:func:`pinik.ik.local.kernel_options`), kept."""
        kept = self._options.get(id(settings))
        if kept is None or kept[0] is not settings:
            kept = (settings, kernel_options(settings))
            if len(self._options) > 16:
                self._options.clear()
            self._options[id(settings)] = kept
        return kept[1]

    def sweep(
        self, goal: np.ndarray, box: Box, spacing: float, deadline: float | None = None
    ) -> tuple[np.ndarray, bool]:
        """A seven-joint chain's exact answers, the held joint on a grid refined to ``spacing``.

        The grid starts at ``spacing`` over the held joint's range (one turn at
        most). Then, up to :data:`REFINE` times, the midpoint of two neighbouring
        angles is added wherever a branch moves more than ``spacing /``
        :data:`SAMPLES_PER_SPACING` between them, or exists at one and not the
        other (its curve turns back in between, at a fold, where the held joint is
        a poor measure of the way along the curve). Each branch is then thinned
        to samples ``spacing`` apart (:func:`thinned`).

        Returns:
            The thinned rows, and whether ``deadline`` (a ``time.perf_counter()``
            time) stopped the refinement while gaps remained.
        """
        held = self.family.held_joint
        assert held is not None
        pose = np.eye(4)
        pose[:3, 3] = goal[GOAL_POSITION:GOAL_ROTATION]
        pose[:3, :3] = goal[GOAL_ROTATION : GOAL_ROTATION + 9].reshape(3, 3)
        low = box.center[held] - np.pi if box.periodic[held] else box.lower[held]
        high = min(box.upper[held], low + 2 * np.pi)
        angles = np.linspace(low, high, max(2, int(np.ceil((high - low) / spacing)) + 1))
        rows, exact = self._at(pose, angles, box)
        cut = False
        for _ in range(REFINE):
            between = gaps(angles, rows, exact, spacing / SAMPLES_PER_SPACING)
            if between.size == 0 or len(angles) > MAX_ANGLES:
                break
            if deadline is not None and time.perf_counter() > deadline:
                cut = True
                break
            more, more_exact = self._at(pose, between, box)
            angles = np.concatenate([angles, between])
            rows = np.concatenate([rows, more])
            exact = np.concatenate([exact, more_exact])
        return thinned(angles, rows, exact, spacing), cut

    def _at(self, pose: np.ndarray, angles: np.ndarray, box: Box) -> tuple[np.ndarray, np.ndarray]:
        """The rows (len(angles), 8, 7) with the held joint at each angle, and which count.

        A row counts when it is exact and some turn of its joints brings it inside
        ``box`` (it is then turned so): a curve is thinned only where it is inside
        the limits, so it is sampled up to where it leaves them.
        """
        size = len(angles) * MAX_SOLUTIONS
        out = np.empty((size, 7))
        exact = np.empty(size, dtype=np.bool_)
        branch = np.empty(size, dtype=np.int64)
        family = self.family
        lines = (self.code, family.reversed, family.held_joint, self.axes, self.points, self.tip0)
        angles = np.ascontiguousarray(angles, dtype=float)
        sweep_7r(*lines, pose, angles, out, exact, branch)
        inside = np.empty(size, dtype=np.bool_)
        fit_box(out, box_array(box), inside)
        exact &= inside
        return out.reshape(len(angles), MAX_SOLUTIONS, 7), exact.reshape(len(angles), -1)


def thinned(angles: np.ndarray, rows: np.ndarray, exact: np.ndarray, spacing: float) -> np.ndarray:
    """The exact rows, each branch thinned along its curve to samples ``spacing`` apart.

    Along a branch (in the order of the held angle) a sample is kept when it lies
    at least ``spacing`` from the last one kept (joint distance, angles modulo
    2π), and the first and last of every run are kept, so consecutive kept
    samples are never much more than ``spacing`` apart
    (:func:`pinik.kernels.analytic.thin_branches`).
    """
    order = np.argsort(angles)
    r = np.ascontiguousarray(rows[order])
    e = np.ascontiguousarray(exact[order])
    keep = np.empty(e.shape, dtype=np.bool_)
    thin_branches(r, e, float(spacing), keep)
    return r[keep]


def gaps(angles: np.ndarray, rows: np.ndarray, exact: np.ndarray, spacing: float) -> np.ndarray:
    """Held angles to add: midpoints of neighbours between which some branch is not yet sampled.

    Args:
        angles: (m,) the held angles evaluated [rad].
        rows: (m, 8, 7) the answers at each, in fixed branch places.
        exact: (m, 8) which are exact.
        spacing: the spacing the samples of a branch should keep [rad].
    """
    order = np.argsort(angles)
    a, r, e = angles[order], rows[order], exact[order]
    step = np.mod(r[1:] - r[:-1] + np.pi, 2 * np.pi) - np.pi
    jumps = np.linalg.norm(step, axis=2)
    both = e[1:] & e[:-1]
    need = (e[1:] != e[:-1]) | (both & (jumps > spacing))
    wanted = need.any(axis=1) & (np.diff(a) > 1e-7)
    return 0.5 * (a[1:] + a[:-1])[wanted]


_MADE: dict[int, tuple[object, ClosedForm | None]] = {}


def closed_form_of(robot: Robot) -> ClosedForm | None:
    """``robot``'s closed form, or None where its family has none (made once per chain)."""
    chain = robot.chain
    kept = _MADE.get(id(chain))
    if kept is not None and kept[0] is chain:
        return kept[1]
    family = robot.kinematic_family
    made = ClosedForm(family, Lines.of(chain)) if family.closed_form else None
    if len(_MADE) > 64:
        _MADE.clear()
    _MADE[id(chain)] = (chain, made)
    return made


def applies(problem: ChainProblem, options: SolveOptions) -> ClosedForm | None:
    """The closed form that answers ``problem``, or None (another target, chain or method).

    A seven-joint arm's sampled curves answer a search for several solutions
    over the whole joint box without start configurations or collision checks
    (one solution is any point of a curve: the search's first local search finds
    one in a fraction of a sweep's time); inside a box, or near a
    start, the search's local steps find the nearest point of a curve, which a
    sample only comes within ``distinct`` of, and among obstacles the search
    slides its end points along the curves to free ones.

    Raises:
        InvalidArgumentError: ``method="closed form"`` where none applies.
    """
    if options.method == GLOBAL_SEARCH:
        return None
    form = answering(problem, options)
    if form is None and options.method == CLOSED_FORM:
        family = problem.robot.kinematic_family
        raise InvalidArgumentError(
            f"method='closed form' needs a pose target for the tip of a chain with a "
            f"closed form (and, for a seven-joint arm, the whole joint box and no start); "
            f"this robot's kinematic_family is {family}: use method='auto'"
        )
    return form


def answering(problem: ChainProblem, options: SolveOptions) -> ClosedForm | None:
    """:func:`applies` without the check of ``method``."""
    target = problem.target
    if not isinstance(target, Target) or target.kind is not TargetKind.POSE or target.frame:
        return None
    form = closed_form_of(problem.robot)
    if form is None or form.family.held_joint is None:
        return form
    whole = problem.box_array is None and options.start is None
    checked = isinstance(problem, CollisionProblem)
    return form if whole and options.several and not checked else None


def exact_search(
    problem: ChainProblem, options: SolveOptions, began: float | None = None
) -> SearchResult | None:
    """The closed-form answers of ``problem`` as a search result, or None where there is none.

    The minima are the answers, polished, inside the problem's box (for a
    collision-checked problem, checked and, on a redundant arm, repaired as the
    search's end points are); those that reach the target are marked
    successful, and ``closest`` is the best of them all. The result is
    ``exhaustive`` for a six-joint chain without a singular answer. ``stop_reason`` is
    :data:`pinik.ik.options.ANSWERED_IN_CLOSED_FORM`, or ``"time_limit"`` where
    the time limit (counted from ``began``) cut a seven-joint sweep short.
    """
    form = applies(problem, options)
    if form is None:
        return None
    start = time.perf_counter()
    deadline = None if began is None else options.search_deadline(began)
    ends, _, degenerate, cut = form.ends(problem, deadline)
    if isinstance(problem, CollisionProblem):
        runs = checked(problem, ends.x, options.several or options.start is not None)
    else:
        runs = problem.ended(ends)
    success, f, info = runs.success.tolist(), runs.f.tolist(), runs.info
    assert info is not None  # the chain's local searches carry their errors
    minima = [Minimum(runs.x[i], f[i], success[i], 1, info[i]) for i in range(len(f))]
    if len(minima) > 1:
        minima = [minima[i] for i in ranked(runs.f, runs.x, problem.box)]
    closest = None
    if f:
        i = int(np.argmin(runs.f))
        closest = Minimum(runs.x[i], f[i], success[i], 1, info[i])
    elapsed = time.perf_counter() - start
    stop = "time_limit" if cut else ANSWERED_IN_CLOSED_FORM
    every = not degenerate and not cut and form.family.held_joint is None
    return SearchResult(minima, 0, 0, len(f), sum(success), stop, elapsed, closest, every)


def checked(problem: CollisionProblem, x: np.ndarray, every: bool) -> LocalRuns:
    """The answers ``x`` (best first) checked for collisions: all, or up to the first free one."""
    if every or len(x) < 2:
        return problem.local(x, False)
    runs = []
    for i in range(len(x)):
        runs.append(problem.local(x[i : i + 1], False))
        if runs[-1].success[0]:
            break
    info = [r.info for r in runs if r.info is not None]
    return LocalRuns(
        np.vstack([r.x for r in runs]),
        np.concatenate([r.f for r in runs]),
        np.concatenate([r.success for r in runs]),
        np.vstack(info) if info else None,
    )


def single_answer(
    problem: ChainProblem, form: ClosedForm, began: float
) -> tuple[IKResult | None, np.ndarray | None]:
    """:func:`exact_answer` of a single solve of a six-joint chain: its best answer alone."""
    found = form.best(problem)
    if found[0] is None:
        return None, np.array(found[1])
    x, perr, oerr, cost, n, hits = found
    robot = problem.robot
    q = robot.q_from_theta(x)
    solution = Solution(q, perr, oerr, cost, True, angles=robot.angles(q))
    elapsed = time.perf_counter() - began
    stats = SearchStats(0, 0, n, hits, ANSWERED_IN_CLOSED_FORM, elapsed, 1)
    result = IKResult(True, solution, (solution,), problem.target, stats, method=CLOSED_FORM)
    return result, None


def exact_answer(
    problem: ChainProblem, options: SolveOptions, began: float, every: bool = False
) -> tuple[IKResult | None, np.ndarray | None]:
    """The closed form's answer of a chain problem without start configurations, made directly.

    The same answer as packaging :func:`exact_search` (the solutions that reach,
    best first, pairwise ``distinct`` apart, as many as asked), without the
    intermediate search result: the kernel returns its answers best first
    (:func:`pinik.kernels.analytic.answers`), and the result is built from them.

    With ``every``, the answer holds every distinct solution whatever
    ``options`` ask (a collision-checked single solve tries them in turn).

    Returns:
        The answer, or None where the closed form does not apply or reaches
        nothing, or where several solutions are wanted and one is at a wrist
        singularity (it stands for a curve of them, which the search samples);
        and the polished answers (search coordinates), start points for the
        search that then finds the closest configuration (None: no closed form).
    """
    form = applies(problem, options)
    if form is None:
        return None, None
    geodesic = problem.settings.metric is OrientationMetric.GEODESIC
    if not options.several and not every and geodesic and form.family.held_joint is None:
        return single_answer(problem, form, began)
    ends, f, degenerate, cut = form.ends(problem, options.search_deadline(began))
    x = ends.x
    if not geodesic:
        f = problem.ended(ends).f
        order = ranked(f, x, problem.box)
        x, f = x[order], f[order]
        ends = kernels.LocalEnds(
            x, ends.converged[order], ends.position_error[order], ends.orientation_error[order]
        )
    hits = int(np.count_nonzero(ends.converged))  # converged: within the local tolerances
    if hits == 0 or (degenerate and options.several):
        return None, x  # out of reach, or a family: the search goes on from these answers
    robot = problem.robot
    limit = hits if every else 1 if not options.several else options.max_solutions or hits
    keep = np.arange(min(hits, limit))
    if hits > 1 and limit > 1:
        keep = distinct_rows(x[:hits], robot.periodic, float(problem.settings.distinct), limit)
    q = robot.q_from_theta(x[keep])
    angles = robot.angles(q)
    perr, oerr = ends.position_error[keep].tolist(), ends.orientation_error[keep].tolist()
    costs = f[keep].tolist()
    solutions = tuple(
        Solution(q[i], perr[i], oerr[i], costs[i], True, angles=angles[i])
        for i in range(len(costs))
    )
    elapsed = time.perf_counter() - began
    stop = "time_limit" if cut else ANSWERED_IN_CLOSED_FORM
    stats = SearchStats(0, 0, len(f), hits, stop, elapsed, len(costs))
    result = IKResult(True, solutions[0], solutions, problem.target, stats, method=CLOSED_FORM)
    return result, x


def exact_rows(robot: Robot, goals: np.ndarray, settings: Settings) -> tuple[np.ndarray, ...]:
    """The best closed-form answer of each pose goal (rows of ``goals``) over the whole box.

    Row i is what :func:`exact_answer` gives ``solve`` for that goal alone (the
    same kernel call on the same arrays), for a batch of single solutions.

    Returns:
        ``x`` (m, dof) the best answers, their ``reached`` flags (False: the row
        needs the search, out of reach or not a six-joint closed form), position
        and orientation errors, costs, and how many answers each had and reached.
    """
    m, dof = len(goals), robot.dof
    x, reached = np.zeros((m, dof)), np.zeros(m, dtype=bool)
    perr, oerr, cost = np.zeros(m), np.zeros(m), np.zeros(m)
    answered, hits = np.zeros(m, dtype=np.int64), np.zeros(m, dtype=np.int64)
    form = closed_form_of(robot)
    if form is None or form.family.held_joint is not None:
        return x, reached, perr, oerr, cost, answered, hits
    chain = robot.chain
    opts = kernel_options(settings)
    out = np.empty((MAX_SOLUTIONS, dof))
    status = np.empty(MAX_SOLUTIONS, dtype=np.int64)
    pe, oe, c = np.empty(MAX_SOLUTIONS), np.empty(MAX_SOLUTIONS), np.empty(MAX_SOLUTIONS)
    degenerate = np.zeros(1, dtype=np.bool_)
    for i in range(m):
        goal = np.ascontiguousarray(goals[i])
        n = answers(
            chain.links,
            chain.axes,
            chain.box,
            goal,
            opts,
            form.lines,
            out,
            status,
            pe,
            oe,
            c,
            degenerate,
        )
        answered[i] = n
        hits[i] = int(np.count_nonzero(status[:n] == 1))
        if n and status[0] == 1:
            x[i], reached[i] = out[0], True
            perr[i], oerr[i], cost[i] = pe[0], oe[0], c[0]
    return x, reached, perr, oerr, cost, answered, hits


def ranked(f: np.ndarray, x: np.ndarray, box: Box) -> np.ndarray:
    """The order of answers, best first: by cost, then nearest the middle of the box.

    Costs count to :data:`~pinik.ik.result.COST_RESOLUTION`: exact answers tie
    (they differ by rounding, which would otherwise pick among them at random).
    """
    middle = np.where(box.periodic, box.center, 0.5 * (box.lower + box.upper))
    return np.lexsort((box.distance(x, middle), np.round(f / COST_RESOLUTION)))


def reached(found: SearchResult) -> bool:
    """The closed form's answers (:func:`exact_search`) reach the target."""
    return any(m.success for m in found.minima)
