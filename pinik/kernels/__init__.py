"""The compiled kernels (numba), behind a typed front.

numba wants flat arrays; this package keeps them in one place. The modules
hold the compiled code:

* :mod:`~pinik.kernels.layout`: what each column of the flat arrays means,
* :mod:`~pinik.kernels.kinematics`: forward kinematics, Jacobians, residuals and
  the paper's objective of a chain read off its Pinocchio model,
* :mod:`~pinik.kernels.descent`: Levenberg-Marquardt inside a joint box,
* :mod:`~pinik.kernels.mlsl`: the compiled parts of the global search and the
  fused first-solution and several-solutions searches,
* :mod:`~pinik.kernels.sets`: the kinematics and Levenberg-Marquardt of a target
  set (several frames of a tree robot, relative targets),
* :mod:`~pinik.kernels.problems`: what lets one compiled search run a chain's
  problem or a set's.

This module is their front. Callers build a :class:`Kernel` (chain, box,
goal, options) with :func:`kernel` (or a :class:`SetKernel` with
:func:`set_kernel`) and :class:`SearchArguments` with
:func:`search_arguments`, call :func:`objective`, :func:`local_searches`,
:func:`walk`, :func:`first_solution`, :func:`first_solutions` or :func:`all_solutions`, and
get named results back (:class:`LocalEnds`, :class:`FirstSolution`,
:class:`FirstSolutions`, :class:`AllSolutions`).
Nothing outside this package indexes into the kernels' arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np

from pinik.kernels import layout
from pinik.kernels.curves import farthest_first, slide, walk_rows, walk_starts
from pinik.kernels.kinematics import fk_batch, residual_and_jacobian, task_rank, tip_jacobian
from pinik.kernels.layout import EULER_ZYX, GEODESIC, GOAL_SIZE, POSE, POSITION, UPRIGHT
from pinik.kernels.mlsl import (
    STOP_BAYES,
    STOP_CLOSEST,
    STOP_MAX_LOCAL,
    STOP_MAX_MINIMA,
    STOP_MAX_ROUNDS,
    STOP_VALUE,
    Minima,
    first_solution_batch,
    repel,
)
from pinik.kernels.mlsl import all_solutions as _all_solutions
from pinik.kernels.mlsl import first_solution as _first_solution
from pinik.kernels.problems import lm_batch, objective_rows
from pinik.kernels.sets import set_rank, set_residual_and_jacobian, term_rows

__all__ = [
    "EULER_ZYX",
    "GEODESIC",
    "GOAL_SIZE",
    "POSE",
    "POSITION",
    "UPRIGHT",
    "AllSolutions",
    "ChainArrays",
    "FirstSearch",
    "FirstSolution",
    "FirstSolutions",
    "Kernel",
    "LocalEnds",
    "Options",
    "SearchArguments",
    "SetKernel",
    "all_solutions",
    "box_array",
    "encode_goal",
    "first_solution",
    "first_solutions",
    "fk_batch",
    "has_curves",
    "kernel",
    "local_searches",
    "objective",
    "residual_and_jacobian",
    "search_arguments",
    "set_kernel",
    "set_rank",
    "set_residual_and_jacobian",
    "stack_goals",
    "task_rank",
    "tip_jacobian",
    "farthest_first",
    "slide",
    "walk",
    "walk_all",
]


class BoxBounds(Protocol):
    """A search box as the kernels read it (a :class:`pinik.core.box.Box` is one)."""

    @property
    def lower(self) -> np.ndarray: ...
    @property
    def upper(self) -> np.ndarray: ...
    @property
    def periodic(self) -> np.ndarray: ...
    @property
    def center(self) -> np.ndarray: ...
    @property
    def sample_low(self) -> np.ndarray: ...
    @property
    def sample_span(self) -> np.ndarray: ...
    @property
    def scale(self) -> np.ndarray: ...

    @property
    def dim(self) -> int:
        """Number of coordinates."""
        ...


class SearchBudget(Protocol):
    """The global search's parameters the kernels take (a ``SearchOptions`` has them)."""

    @property
    def keep_fraction(self) -> float: ...
    @property
    def sigma(self) -> float: ...
    @property
    def max_rounds(self) -> int: ...
    @property
    def max_local(self) -> int: ...
    @property
    def stall_after(self) -> int: ...
    @property
    def stall_repeats(self) -> int | None: ...
    @property
    def stall_tolerance(self) -> float: ...


class ChainArrays(Protocol):
    """What the kernels read of a chain (:class:`pinik.model.chain.Chain` has it)."""

    @property
    def links(self) -> np.ndarray:
        """Joint and tip placements (n + 1, 12), see :mod:`~pinik.kernels.layout`."""

    @property
    def axes(self) -> np.ndarray:
        """Joint axes and couplings (n, 7)."""

    @property
    def box(self) -> np.ndarray:
        """The joint box (dof, 4)."""


class Options(NamedTuple):
    """Options of the local search and of what counts as a solution.

    Attributes:
        tol_position: a local search stops once the position error is within this [m] ...
        tol_orientation: ... and the orientation error within this [rad].
        weight: weight of the orientation rows of the residual [m/rad].
        max_iterations: Levenberg-Marquardt iterations of one local search.
        damping: initial Levenberg-Marquardt damping.
        alpha: weight α of the orientation term of the objective [m/rad].
        metric: :data:`GEODESIC` or :data:`EULER_ZYX`.
        reach_position: an end point is a solution when its position error is within this [m] ...
        reach_orientation: ... and its orientation error within this [rad].
    """

    tol_position: float
    tol_orientation: float
    weight: float
    max_iterations: int
    damping: float
    alpha: float
    metric: int
    reach_position: float
    reach_orientation: float

    def array(self) -> np.ndarray:
        """The kernels' ``opts`` array (read-only)."""
        opts = np.zeros(layout.OPTS_SIZE)
        opts[layout.TOL_POSITION] = self.tol_position
        opts[layout.TOL_ORIENTATION] = self.tol_orientation
        opts[layout.WEIGHT] = self.weight
        opts[layout.MAX_ITERATIONS] = self.max_iterations
        opts[layout.DAMPING] = self.damping
        opts[layout.ALPHA] = self.alpha
        opts[layout.METRIC] = self.metric
        opts[layout.REACH_POSITION] = self.reach_position
        opts[layout.REACH_ORIENTATION] = self.reach_orientation
        opts.flags.writeable = False
        return opts


class Kernel(NamedTuple):
    """What every compiled search reads: the chain, the search box, the goal and the options.

    Built by :func:`kernel`; the arrays follow :mod:`pinik.kernels.layout`.
    ``goal`` holds one target, or one row per target for :func:`first_solutions`.

    Attributes:
        links: joint and tip placements (n + 1, 12).
        axes: joint axes and couplings (n, 7).
        box: search box (dof, 4).
        goal: the target(s) (GOAL_SIZE,) or (k, GOAL_SIZE).
        opts: :meth:`Options.array`.
    """

    links: np.ndarray
    axes: np.ndarray
    box: np.ndarray
    goal: np.ndarray
    opts: np.ndarray

    @property
    def geodesic(self) -> bool:
        """The objective's orientation term is the geodesic angle (the local search's error)."""
        return bool(self.opts[layout.METRIC] == GEODESIC)


class SetKernel(NamedTuple):
    """A target set as the compiled searches read it (see :mod:`pinik.kernels.sets`).

    Built by :func:`set_kernel`. The first five arrays mean what they mean in a
    :class:`Kernel`, for every chain one after the other and one goal row per term.

    Attributes:
        links: every chain's joint and tip placements.
        axes: every chain's joint axes and couplings.
        box: search box (dof, 4).
        goal: one goal per term (K, GOAL_SIZE).
        opts: :meth:`Options.array`.
        link_start: chain c's rows of ``links`` start at ``link_start[c]`` (C + 1,).
        axis_start: and of ``axes`` at ``axis_start[c]`` (C + 1,).
        terms: each term's chain, the chain it is measured in (-1: base), its first
            residual row (K, 3).
    """

    links: np.ndarray
    axes: np.ndarray
    box: np.ndarray
    goal: np.ndarray
    opts: np.ndarray
    link_start: np.ndarray
    axis_start: np.ndarray
    terms: np.ndarray

    @property
    def geodesic(self) -> bool:
        """False: a set's end-point objective is not read off its errors.

        A set's orientation terms are geodesic angles or tilts, but its local
        search reports the largest error of any term; the objective is the sum
        of the terms' and is measured again (:func:`objective`).
        """
        return False

    @property
    def rows(self) -> int:
        """Rows of the stacked residual."""
        return int(term_rows(self.goal)[1])


def set_kernel(
    chains: Sequence[ChainArrays],
    goals: Sequence[np.ndarray],
    frames: Sequence[tuple[int, int]],
    opts: np.ndarray,
    box: np.ndarray | None = None,
) -> SetKernel:
    """The one place a :class:`SetKernel` is built.

    Args:
        chains: one chain per frame the set touches, all over the same degrees of freedom.
        goals: each term's goal (``Target.goal``).
        frames: each term's (chain, reference chain or -1 for the base frame).
        opts: :meth:`Options.array`.
        box: the search box in the (d, 4) layout; default the first chain's.
    """
    links = np.ascontiguousarray(np.vstack([c.links for c in chains]))
    axes = np.ascontiguousarray(np.vstack([c.axes for c in chains]))
    link_start = np.cumsum([0] + [c.links.shape[0] for c in chains]).astype(np.int64)
    axis_start = np.cumsum([0] + [c.axes.shape[0] for c in chains]).astype(np.int64)
    goal = np.ascontiguousarray(np.array(goals, dtype=float).reshape(-1, GOAL_SIZE))
    rows, _ = term_rows(goal)
    terms = np.empty((len(goal), 3), dtype=np.int64)
    terms[:, :2] = np.asarray(frames, dtype=np.int64).reshape(-1, 2)
    terms[:, 2] = np.concatenate([[0], np.cumsum(rows)[:-1]])
    return SetKernel(
        links,
        axes,
        chains[0].box if box is None else box,
        goal,
        opts,
        link_start,
        axis_start,
        terms,
    )


class SearchArguments(NamedTuple):
    """The global search's options in the form of the compiled first-solution search.

    Attributes:
        low: lower corner of the sampled box (periodic coordinates: one turn) (d,).
        span: its size (d,).
        scale: coordinate scales of the clustering distance (d,).
        periodic: periodic coordinates (d,).
        samples_per_round: N, points drawn per round.
        keep_fraction: fraction of all points kept in the reduced sample.
        sigma: σ of the critical distance.
        max_rounds: rounds before giving up.
        max_local: local searches before giving up.
        stall_after: local searches before a search without a success may stop on
            its converged closest minimum (see :func:`pinik.kernels.mlsl.stalled`).
        stall_repeats: re-finds of the closest minimum that stop it (0: never).
        stall_tolerance: relative difference of objectives within which an end
            point re-finds the closest minimum.
    """

    low: np.ndarray
    span: np.ndarray
    scale: np.ndarray
    periodic: np.ndarray
    samples_per_round: int
    keep_fraction: float
    sigma: float
    max_rounds: int
    max_local: int
    stall_after: int
    stall_repeats: int
    stall_tolerance: float


class LocalEnds(NamedTuple):
    """End points of a batch of local searches, in the order they ran.

    Attributes:
        x: end points (k, d).
        converged: the local search met its stopping tolerances (k,).
        position_error: [m] (k,).
        orientation_error: [rad] (k,).
    """

    x: np.ndarray
    converged: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray


class FirstSolution(NamedTuple):
    """What a compiled first-solution search found.

    Attributes:
        found: a local search met the tolerances.
        rounds: rounds run.
        local_searches: local searches run.
        successes: successful local searches (0 or 1).
        x: the solution or, without one, the closest end point; None if no local search ran.
        f: the objective there.
        success: ``x`` meets the tolerances.
        position_error: at ``x`` [m].
        orientation_error: at ``x`` [rad].
        stalled: without a solution, the search stopped on its converged closest
            minimum (:func:`pinik.kernels.mlsl.stalled`) rather than at a budget.
    """

    found: bool
    rounds: int
    local_searches: int
    successes: int
    x: np.ndarray | None
    f: float
    success: bool
    position_error: float
    orientation_error: float
    stalled: bool = False


class FirstSolutions(NamedTuple):
    """:class:`FirstSolution` of many targets, as arrays with one row per target."""

    found: np.ndarray
    rounds: np.ndarray
    local_searches: np.ndarray
    successes: np.ndarray
    x: np.ndarray
    f: np.ndarray
    success: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    stalled: np.ndarray


def encode_goal(kind: int, position, rotation=None, axis=None, body_axis=None) -> np.ndarray:
    """Pack a target into the kernels' ``goal`` array.

    Args:
        kind: the kind's code, its row of :data:`~pinik.kernels.layout.TARGET_KINDS`.
        position: target position (3,) [m].
        rotation: target rotation (3, 3) (kinds with a rotation goal; default identity).
        axis: world axis (3,) of a kind that keeps a body axis along it (default +z).
        body_axis: tip-frame axis (3,) that must point along ``axis`` (default +z).
    """
    goal = np.zeros(GOAL_SIZE)
    goal[layout.GOAL_KIND] = kind
    goal[layout.GOAL_POSITION : layout.GOAL_ROTATION] = position
    rot = np.eye(3) if rotation is None else np.asarray(rotation)
    goal[layout.GOAL_ROTATION : layout.GOAL_AXIS] = rot.reshape(-1)
    goal[layout.GOAL_AXIS : layout.GOAL_BODY_AXIS] = (0.0, 0.0, 1.0) if axis is None else axis
    goal[layout.GOAL_BODY_AXIS :] = (0.0, 0.0, 1.0) if body_axis is None else body_axis
    return goal


def stack_goals(goals: Sequence[np.ndarray]) -> np.ndarray:
    """Goals (from :func:`encode_goal`) as one (k, GOAL_SIZE) array, for :func:`first_solutions`."""
    return np.ascontiguousarray(np.array(goals, dtype=float).reshape(-1, GOAL_SIZE))


def box_array(box: BoxBounds) -> np.ndarray:
    """A search box (a :class:`pinik.core.box.Box`) in the kernels' (d, 4) layout."""
    out = np.empty((box.dim, layout.BOX_SIZE))
    out[:, layout.BOX_LOWER] = box.lower
    out[:, layout.BOX_UPPER] = box.upper
    out[:, layout.BOX_PERIODIC] = box.periodic
    out[:, layout.BOX_CENTER] = box.center
    return out


def kernel(
    chain: ChainArrays, goal: np.ndarray, opts: np.ndarray, box: np.ndarray | None = None
) -> Kernel:
    """The one place a :class:`Kernel` is built.

    Args:
        chain: the chain's arrays (:attr:`pinik.Robot.chain`).
        goal: a target's goal (``Target.goal``) or :func:`stack_goals` of many.
        opts: :meth:`Options.array`.
        box: the search box in the (d, 4) layout (:func:`box_array`); default the chain's.
    """
    # one array type for every caller: numba compiles read-only arrays (Targets' goals)
    # and subclasses (a shared slot's memmap) apart, a fresh process would compile again
    goal = np.ascontiguousarray(goal, dtype=float)
    if not goal.flags.writeable:
        goal = goal.copy()
    return Kernel(chain.links, chain.axes, chain.box if box is None else box, goal, opts)


def search_arguments(
    box: BoxBounds, options: SearchBudget, samples_per_round: int
) -> SearchArguments:
    """The compiled search's arguments for ``box``, ``options`` and N points per round."""
    return SearchArguments(
        box.sample_low,
        box.sample_span,
        box.scale,
        box.periodic,
        int(samples_per_round),
        float(options.keep_fraction),
        float(options.sigma),
        int(options.max_rounds),
        int(options.max_local),
        int(options.stall_after),
        0 if options.stall_repeats is None else int(options.stall_repeats),
        float(options.stall_tolerance),
    )


def objective(k: Kernel, x: np.ndarray, known: np.ndarray, gamma: float, u: float) -> np.ndarray:
    """The paper's objective at each row of ``x``, repelled (γ, u; Eq. 2) from ``known``.

    The repulsion is added by the several-solutions search's own kernel, which drops
    a known point as soon as it is u away (the same value, bit for bit, as
    ``objective_batch`` with ``known``; much faster with hundreds of known points).
    """
    out = np.empty(x.shape[0])
    x = np.ascontiguousarray(x, dtype=float)
    known = np.ascontiguousarray(known, dtype=float).reshape(-1, x.shape[1])
    objective_rows(tuple(k), x, out)
    repel(x, known, known.shape[0], k.box, gamma, u, out)
    return out


def local_searches(k: Kernel, x0: np.ndarray, first_only: bool) -> LocalEnds:
    """Levenberg-Marquardt from each row of ``x0``; ``first_only``: up to the first converged."""
    x = np.array(x0, dtype=float, order="C")
    n = x.shape[0]
    status = np.zeros(n, dtype=np.int64)
    perr = np.zeros(n)
    oerr = np.zeros(n)
    iters = np.zeros(n, dtype=np.int64)
    ran = lm_batch(tuple(k), x, first_only, status, perr, oerr, iters)
    return LocalEnds(x[:ran], status[:ran] == 1, perr[:ran], oerr[:ran])


def first_solution(
    k: Kernel, search: SearchArguments, state: np.ndarray, hints: np.ndarray
) -> FirstSolution:
    """The compiled first-solution search (the stream ``state`` advances in place)."""
    d = k.box.shape[0]
    out = np.empty(d + 4)
    found, rounds, local_count, successes, stop = _first_solution(
        tuple(k), state, tuple(search), hints, out
    )
    x = out[:d].copy() if local_count else None
    f, success, position_error, orientation_error = out[d:].tolist()
    return FirstSolution(
        bool(found),
        int(rounds),
        int(local_count),
        int(successes),
        x,
        f,
        success > 0.5,
        position_error,
        orientation_error,
        bool(stop),
    )


class FirstSearch:
    """:func:`first_solution` with everything but the goal made once: one search, many targets.

    Built from a :class:`Kernel` (its goal is not used) and the search's
    arguments; calling it with a goal and a stream state runs the compiled search
    with no start points. :func:`pinik.solve` keeps one per robot and settings,
    so a run of single solutions pays only for the search itself.
    """

    __slots__ = ("_links", "_axes", "_box", "_opts", "_search", "_hints", "arguments")

    def __init__(self, k: Kernel, search: SearchArguments) -> None:
        self._links, self._axes, self._box, _, self._opts = k
        self._search = tuple(search)
        self._hints = np.empty((0, k.box.shape[0]))
        self.arguments = search

    def __call__(self, goal: np.ndarray, state: np.ndarray) -> FirstSolution:
        """The first solution of ``goal`` (the stream ``state`` advances in place)."""
        # first_solution() written out: the single solve's path makes one call less
        d = self._box.shape[0]
        out = np.empty(d + 4)
        found, rounds, local_count, successes, stop = _first_solution(
            (self._links, self._axes, self._box, goal, self._opts),
            state,
            self._search,
            self._hints,
            out,
        )
        x = out[:d] if local_count else None
        f, success, position_error, orientation_error = out[d:].tolist()
        return FirstSolution(
            bool(found),
            int(rounds),
            int(local_count),
            int(successes),
            x,
            f,
            success > 0.5,
            position_error,
            orientation_error,
            bool(stop),
        )


def first_solutions(
    k: Kernel, search: SearchArguments, seeds: np.ndarray, hints: np.ndarray
) -> FirstSolutions:
    """:func:`first_solution` for each row of ``k.goal``, target i with stream seed ``seeds[i]``."""
    d = k.box.shape[0]
    n = k.goal.shape[0]
    out = np.empty((n, d + 4))
    meta = np.zeros((n, 5), dtype=np.int64)
    first_solution_batch(
        tuple(k), np.asarray(seeds, dtype=np.uint64), tuple(search), hints, out, meta
    )
    return FirstSolutions(
        meta[:, 0] == 1,
        meta[:, 1],
        meta[:, 2],
        meta[:, 3],
        out[:, :d],
        out[:, d],
        out[:, d + 1] > 0.5,
        out[:, d + 2],
        out[:, d + 3],
        meta[:, 4] == 1,
    )


class AllSolutions(NamedTuple):
    """What a compiled several-solutions search found.

    Attributes:
        rounds: rounds run.
        local_searches: local searches run.
        successes: local searches that met the tolerances.
        stop_reason: why the search stopped, as :class:`pinik.search.minimize.SearchResult` says it.
        x: the distinct successful minima, best first (k, d).
        f: the objective at each (k,).
        hits: successful local searches merged into each (k,).
        position_error: at each [m] (k,).
        orientation_error: at each [rad] (k,).
        closest: the end point with the lowest objective; None if no local search ran.
        closest_f: the objective there.
        closest_success: ``closest`` meets the tolerances.
        closest_position_error: at ``closest`` [m].
        closest_orientation_error: at ``closest`` [rad].
    """

    rounds: int
    local_searches: int
    successes: int
    stop_reason: str
    x: np.ndarray
    f: np.ndarray
    hits: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    closest: np.ndarray | None
    closest_f: float
    closest_success: bool
    closest_position_error: float
    closest_orientation_error: float


_STOP_REASONS = {
    STOP_MAX_ROUNDS: "max_rounds",
    STOP_MAX_LOCAL: "max_local",
    STOP_MAX_MINIMA: "max_minima",
    STOP_BAYES: "bayes",
    STOP_VALUE: "stop_value",
    STOP_CLOSEST: "closest_converged",
}


def all_solutions(
    k: Kernel,
    search: SearchArguments,
    state: np.ndarray,
    hints: np.ndarray,
    *,
    max_minima: int | None,
    distinct: float,
    bayes: bool,
    stop_value: float | None,
    gamma: float,
    u: float,
    unseen: float | None = None,
    walk: float | None = None,
) -> AllSolutions:
    """The compiled several-solutions search (the stream ``state`` advances in place).

    Args:
        k: the problem.
        search: the global search's arguments (:func:`search_arguments`).
        state: the random stream's state (one uint64).
        hints: start points (h, d) of local searches run before the first round.
        max_minima: stop once this many distinct minima are known (None: no limit).
        distinct: two minima closer than this are the same [box units, e.g. rad].
        bayes: use the Bayesian stopping rule.
        stop_value: stop after a round whose new minima all lie above this (None: never).
        gamma: γ of the repulsion from the minima found so far.
        u: its radius u [box units].
        unseen: with ``bayes``, also stop once the expected volume of the regions of
            attraction not yet seen is below this (:func:`pinik.search.minimize.unseen_volume`;
            None: only the estimate of the number of minima stops).
        walk: follow curves of solutions from each new minimum in steps of
            ``walk·distinct`` (:func:`walk`; None: no walks).
    """
    d = k.box.shape[0]
    cap = int(search.max_local) + hints.shape[0] + 1
    minima = Minima(
        np.empty((cap, d)), np.empty(cap), np.empty(cap, dtype=np.int64), np.empty((cap, 2))
    )
    closest = np.empty(d + 4)
    meta = np.zeros(6, dtype=np.int64)
    several = (
        -1 if max_minima is None else int(max_minima),
        float(distinct),
        bool(bayes),
        np.inf if stop_value is None else float(stop_value),
        float(gamma),
        float(u),
        0.0 if unseen is None else float(unseen),
        0.0 if walk is None else float(walk),
    )
    _all_solutions(tuple(k), state, tuple(search), several, hints, minima, closest, meta)
    rounds, local_count, successes, count, reason, ran = meta.tolist()
    order = np.argsort(minima.f[:count], kind="stable")
    info = minima.info[order]
    f, success, position_error, orientation_error = closest[d:].tolist()
    return AllSolutions(
        int(rounds),
        int(local_count),
        int(successes),
        _STOP_REASONS[reason],
        minima.x[order],
        minima.f[order],
        minima.hits[order],
        info[:, 0],
        info[:, 1],
        closest[:d].copy() if ran else None,
        f,
        success > 0.5,
        position_error,
        orientation_error,
    )


def walk(k: Kernel, x: np.ndarray, step: float, away: np.ndarray | None = None) -> np.ndarray:
    """Start points one ``step`` along the curve of solutions through the solution ``x``.

    Where the chain has one joint more than the target constrains, the solutions
    near a regular solution ``x`` form a curve; the starts are ``x ± step·t`` for
    its unit tangent t, projected into the box, leaving out the one nearer
    ``away`` if given. Elsewhere (no curve, a singular ``x``) there are none.

    Args:
        k: the problem.
        x: a solution (d,) [box units, e.g. rad].
        step: the step along the curve [box units].
        away: the point the walk came from (d,), or None.

    Returns:
        The starts (0, 1 or 2 rows, d columns).
    """
    x = np.ascontiguousarray(x, dtype=float)
    out = np.empty((2, x.shape[0]))
    there = x if away is None else np.ascontiguousarray(away, dtype=float)
    count = walk_starts(tuple(k), x, float(step), there, away is not None, out)
    return out[:count]


def walk_all(k: Kernel, X: np.ndarray, step: float) -> np.ndarray:
    """:func:`walk`'s starts from every solution of ``X`` (m, d), either way, in one call."""
    X = np.ascontiguousarray(X, dtype=float)
    out = np.empty((2 * X.shape[0], X.shape[1]))
    count = walk_rows(tuple(k), X, float(step), out)
    return out[:count]


def has_curves(k: Kernel) -> bool:
    """The solutions form curves: the chain has one joint more than the target constrains."""
    return k.box.shape[0] - int(task_rank(k.goal)) == 1
