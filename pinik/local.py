"""Levenberg-Marquardt on a target's residual, and the IK problem the global search sees.

The local search (:func:`lm`) minimises ``½‖e(θ)‖²`` with the residual and the
Jacobian of :mod:`pinik.chain` (Pinocchio's chain, compiled): damped normal
equations ``(JᵀJ + λ(diag JᵀJ + ε)) δ = −Jᵀe``, a step kept only when it lowers
the residual, bounded joints clamped to their limits and periodic joints wrapped
into one turn. :class:`ChainProblem` packages a robot, a target and settings as
the "box and function" that :func:`pinik.search.minimize` needs.
"""

from __future__ import annotations

import functools
import math
import time

import numpy as np
from numba import njit

from . import chain as kernels
from .chain import fk, jacobian, residual, residual_jacobian
from .checks import check_box
from .robot import Robot
from .search import (
    Box,
    LocalRuns,
    Minimum,
    SearchOptions,
    SearchResult,
    Stream,
    critical_distance,
    default_samples,
    fill_uniform,
    select_seeds,
)
from .settings import Settings
from .targets import Target

_PI = np.pi
_TWO_PI = 2.0 * np.pi


@njit(cache=True)
def project(theta, box):
    """Clamp bounded joints into the box and wrap periodic joints into their window."""
    for j in range(theta.shape[0]):
        if box[j, 2] > 0.5:
            c = box[j, 3]
            theta[j] = c + (theta[j] - c + _PI) % _TWO_PI - _PI
        elif theta[j] < box[j, 0]:
            theta[j] = box[j, 0]
        elif theta[j] > box[j, 1]:
            theta[j] = box[j, 1]


@njit(cache=True)
def _solve_spd(A, b, x, n):
    """Solve A x = b for symmetric positive definite A (n × n) by Cholesky; A is overwritten."""
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if s <= 0.0:
            return False
        d = np.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= A[i, k] * A[j, k]
            A[i, j] = t / d
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= A[i, k] * x[k]
        x[i] = t / A[i, i]
    for i in range(n - 1, -1, -1):
        t = x[i]
        for k in range(i + 1, n):
            t -= A[k, i] * x[k]
        x[i] = t / A[i, i]
    return True


@njit(cache=True)
def lm(theta, links, axes, box, goal, opts, work):
    """Levenberg-Marquardt on the target residual from ``theta`` (modified in place).

    Steps that leave the box are clamped (bounded joints) or wrapped (periodic
    joints); a step is kept only if it lowers the squared residual, otherwise the
    damping grows. Once within 1000 tolerances of a solution the iteration limit
    grows fivefold: near singular solutions convergence is only linear. Returns
    (status, position error, orientation error, iterations) with status 1 when
    both tolerances are met, 0 when the search stalled.
    """
    n = box.shape[0]
    tol_p, tol_o, weight = opts[0], opts[1], opts[2]
    max_iter = int(opts[3])
    lam = opts[4]
    R, p, origins, zaxes, J, Jr, e, tmp3, tmp33, A, g, dq, trial, e2, w3, A0, g0, free = work
    fk(theta, links, axes, R, p, origins, zaxes)
    m, perr, oerr = residual(R, p, goal, weight, e, tmp3, tmp33)
    cost = 0.0
    for i in range(m):
        cost += e[i] * e[i]
    have_jac = False
    it = 0
    limit = max_iter
    while it < limit:
        if perr <= tol_p and oerr <= tol_o:
            return 1, perr, oerr, it
        if limit == max_iter and perr <= 1e3 * tol_p and oerr <= 1e3 * tol_o:
            # close to a solution but converging slowly (a singular one): allow more steps
            limit = 5 * max_iter
        if not have_jac:
            jacobian(p, origins, zaxes, axes, J)
            residual_jacobian(R, tmp3, goal, weight, J, Jr, tmp33)
            have_jac = True
        it += 1
        # normal equations: (Jr^T Jr + lam (diag + eps)) dq = -Jr^T e
        for a in range(n):
            s = 0.0
            for i in range(m):
                s += Jr[i, a] * e[i]
            g0[a] = -s
            for b in range(a + 1):
                s = 0.0
                for i in range(m):
                    s += Jr[i, a] * Jr[i, b]
                A0[a, b] = s
                A0[b, a] = s
        for a in range(n):
            A0[a, a] += lam * (A0[a, a] + 1e-6)
            free[a] = 1.0
        # active set: a bounded joint resting on a limit that the step pushes
        # against is held there and the step is solved again for the others
        solved = True
        for _ in range(3):
            for a in range(n):
                g[a] = g0[a] * free[a]
                for b in range(n):
                    A[a, b] = A0[a, b] * free[a] * free[b]
                if free[a] == 0.0:
                    A[a, a] = 1.0
            if not _solve_spd(A, g, dq, n):
                solved = False
                break
            changed = False
            for a in range(n):
                if free[a] == 1.0 and box[a, 2] < 0.5:
                    if (theta[a] <= box[a, 0] and dq[a] < 0.0) or (
                        theta[a] >= box[a, 1] and dq[a] > 0.0
                    ):
                        free[a] = 0.0
                        changed = True
            if not changed:
                break
        if not solved:
            lam *= 10.0
            continue
        for a in range(n):
            trial[a] = theta[a] + dq[a]
        project(trial, box)
        fk(trial, links, axes, R, p, origins, zaxes)
        m2, perr2, oerr2 = residual(R, p, goal, weight, e2, w3, tmp33)
        cost2 = 0.0
        for i in range(m2):
            cost2 += e2[i] * e2[i]
        if cost2 < cost:
            for a in range(n):
                theta[a] = trial[a]
            for i in range(m2):
                e[i] = e2[i]
            tmp3[0], tmp3[1], tmp3[2] = w3[0], w3[1], w3[2]
            cost, perr, oerr = cost2, perr2, oerr2
            have_jac = False
            lam = max(lam * 0.3, 1e-9)
        else:
            lam *= 6.0
            if lam > 1e8:
                break
    if perr <= tol_p and oerr <= tol_o:
        return 1, perr, oerr, it
    return 0, perr, oerr, it


@njit(cache=True)
def make_work(n, rows):
    """Scratch arrays of one Levenberg-Marquardt search: n degrees of freedom, ``rows`` joints."""
    return (
        np.empty((3, 3)),
        np.empty(3),
        np.empty((rows, 3)),
        np.empty((rows, 3)),
        np.empty((6, n)),
        np.empty((6, n)),
        np.empty(6),
        np.empty(3),
        np.empty((3, 3)),
        np.empty((n, n)),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(6),
        np.empty(3),
        np.empty((n, n)),
        np.empty(n),
        np.empty(n),
    )


@njit(cache=True)
def lm_batch(thetas, links, axes, box, goal, opts, first_only, status, perr, oerr, iters):
    """Run :func:`lm` from every row of ``thetas`` (in place), in order.

    With ``first_only`` the batch stops after the first converged row. Returns
    how many rows were run.
    """
    work = make_work(box.shape[0], axes.shape[0])
    count = 0
    for s in range(thetas.shape[0]):
        st, pe, oe, it = lm(thetas[s], links, axes, box, goal, opts, work)
        status[s] = st
        perr[s] = pe
        oerr[s] = oe
        iters[s] = it
        count += 1
        if first_only and st == 1:
            break
    return count


@functools.lru_cache(maxsize=64)
def kernel_options(settings: Settings) -> np.ndarray:
    """The kernels' ``opts`` array for a set of settings (cached; do not modify it)."""
    tol_p, tol_o = settings.local_tolerances
    opts = kernels.encode_opts(
        tol_p,
        tol_o,
        weight=settings.weight,
        max_iterations=settings.max_iterations,
        damping=settings.damping,
        alpha=settings.alpha,
        metric=settings.metric.value,
        reach_position=settings.tolerance,
        reach_orientation=settings.orientation_tolerance,
    )
    opts.flags.writeable = False
    return opts


def search_arguments(box: Box, options: SearchOptions) -> tuple:
    """The search part of :func:`first_solution`'s arguments (after links, axes, box, goal, opts, state).

    (sample low, sample span, scale, periodic, points per round, keep fraction,
    σ, rounds, local searches): :func:`pinik.search.minimize`'s options, for the
    compiled loop.
    """
    n_round = options.samples_per_round or default_samples(box.dim, True)
    return (box.sample_low, box.sample_span, box.scale, box.periodic, n_round, options.keep_fraction,
            options.sigma, options.max_rounds, options.max_local)  # fmt: skip


def first_result(
    out: np.ndarray,
    found,
    rounds,
    local_count,
    successes,
    n_round: int,
    options: SearchOptions,
    elapsed: float,
) -> SearchResult:
    """The :class:`SearchResult` of a compiled first-solution search from its ``out`` row."""
    d = out.shape[0] - 4
    best = None
    if local_count:
        best = Minimum(
            out[:d].copy(), float(out[d]), bool(out[d + 1] > 0.5), info=out[d + 2 :].copy()
        )
    if found:
        reason = "first_solution"
    elif local_count >= options.max_local:
        reason = "max_local"
    else:
        reason = "max_rounds"
    return SearchResult(
        minima=[best] if found else [],
        rounds=int(rounds),
        samples=int(rounds) * n_round,
        local_searches=int(local_count),
        successes=int(successes),
        stop_reason=reason,
        elapsed=elapsed,
        closest=best,
    )


_NO_HINTS: dict[int, np.ndarray] = {}


def _hints(hints: np.ndarray | None, d: int) -> np.ndarray:
    if hints is None:
        if d not in _NO_HINTS:
            _NO_HINTS[d] = np.empty((0, d))
        return _NO_HINTS[d]
    return np.ascontiguousarray(hints, dtype=float).reshape(-1, d)


class ChainProblem:
    """A robot, a target and settings seen as a box and a function (see :class:`pinik.search.Problem`).

    Args:
        robot: the chain.
        target: the goal of its tip.
        settings: tolerances and weights.
        box: search box as a (dof, 4) array (lower, upper, periodic, centre) or a
            :class:`pinik.search.Box`; default: the robot's whole joint box. It is
            checked (:func:`pinik.checks.check_box`) and cut at the joint limits;
            local searches stay inside it.
    """

    def __init__(
        self, robot: Robot, target: Target, settings: Settings, box: np.ndarray | None = None
    ) -> None:
        chain = robot.chain
        self.robot = robot
        self.target = target
        self.settings = settings
        self.links = chain.links
        self.axes = chain.axes
        if box is None:
            self.box_array, self.box = chain.box, chain.search_box
        else:
            self.box_array = check_box(box, robot.lower, robot.upper, robot.continuous)
            self.box = Box.from_array(self.box_array)
        self.opts = kernel_options(settings)
        self.goal = target.goal
        self._geodesic = bool(self.opts[6] == kernels.GEODESIC)

    def objective(self, x: np.ndarray, known: np.ndarray) -> np.ndarray:
        """The paper's objective (with the repulsion r from ``known``) at each row of ``x``."""
        out = np.empty(x.shape[0])
        known = np.ascontiguousarray(known, dtype=float).reshape(-1, x.shape[1])
        kernels.objective_batch(
            np.ascontiguousarray(x),
            self.links,
            self.axes,
            self.box_array,
            self.goal,
            self.opts,
            known,
            known.shape[0],
            self.settings.gamma,
            self.settings.distinct,
            out,
        )
        return out

    def local(self, x0: np.ndarray, first_only: bool) -> LocalRuns:
        """Levenberg-Marquardt from each row of ``x0``."""
        x = np.array(x0, dtype=float, order="C")
        k = x.shape[0]
        status = np.zeros(k, dtype=np.int64)
        perr = np.zeros(k)
        oerr = np.zeros(k)
        iters = np.zeros(k, dtype=np.int64)
        ran = lm_batch(
            x,
            self.links,
            self.axes,
            self.box_array,
            self.goal,
            self.opts,
            first_only,
            status,
            perr,
            oerr,
            iters,
        )
        x, perr, oerr = x[:ran], perr[:ran], oerr[:ran]
        success = (
            (status[:ran] == 1)
            & (perr <= self.settings.tolerance)
            & (oerr <= self.settings.orientation_tolerance)
        )
        if self._geodesic:
            f = perr + self.settings.alpha * oerr
        else:
            f = self.objective(x, np.empty((0, x.shape[1])))
        return LocalRuns(x, f, success, np.column_stack([perr, oerr]))

    def first_solution(
        self, stream: Stream, options: SearchOptions, hints: np.ndarray | None = None
    ) -> SearchResult:
        """The first-solution search of :func:`pinik.search.minimize` in one compiled call.

        Gives the same result as ``minimize(self, self.box, stream, options)`` with
        ``options.first_only`` (the tests hold the two to each other); it cannot
        watch a time limit, so callers with one use :func:`~pinik.search.minimize`.
        """
        start = time.perf_counter()
        d = self.box.dim
        out = np.empty(d + 4)
        search = search_arguments(self.box, options)
        found, rounds, local_count, successes = first_solution(
            self.links, self.axes, self.box_array, self.goal, self.opts, stream.state,
            *search, _hints(hints, d), out,
        )  # fmt: skip
        return first_result(out, found, rounds, local_count, successes, search[4], options,
                            time.perf_counter() - start)  # fmt: skip


@njit(cache=True)
def _descend(start, links, axes, box, goal, opts, work, trial, one, one_f, no_minima, out, best_f):
    """One local search of :func:`first_solution`; keeps the closest end point in ``out``.

    Returns (success, the best objective so far).
    """
    d = box.shape[0]
    for j in range(d):
        trial[j] = start[j]
    st, pe, oe, _ = lm(trial, links, axes, box, goal, opts, work)
    if int(opts[6]) == kernels.GEODESIC:
        f = pe + opts[5] * oe
    else:
        for j in range(d):
            one[0, j] = trial[j]
        kernels.objective_batch(one, links, axes, box, goal, opts, no_minima, 0, 0.0, 1.0, one_f)
        f = one_f[0]
    ok = st == 1 and pe <= opts[7] and oe <= opts[8]
    if ok or f < best_f:
        best_f = f
        for j in range(d):
            out[j] = trial[j]
        out[d] = f
        out[d + 1] = 1.0 if ok else 0.0
        out[d + 2] = pe
        out[d + 3] = oe
    return ok, best_f


@njit(cache=True)
def first_solution(
    links,
    axes,
    box,
    goal,
    opts,
    state,
    low,
    span,
    scale,
    periodic,
    n_round,
    keep_fraction,
    sigma,
    max_rounds,
    max_local,
    hints,
    out,
):
    """:func:`pinik.search.minimize` in first-solution mode, fused with the chain kernels.

    The same rounds, in the same order, with the same random stream: sample N
    points, keep the best fraction of all points so far, seed local searches from
    reduced points with no better point within the critical distance, stop at the
    first local search that meets the tolerances. Used by :func:`pinik.solve`
    for single solutions without a time limit, where Python's per-round overhead
    would cost more than the search itself. ``out`` receives x, f, success,
    position and orientation error of the solution or, without one, of the
    closest end point: ``out[:d]``, ``out[d]``, ``out[d + 1]``, ``out[d + 2 :]``.

    Returns (found, rounds, local searches, successes).
    """
    d = box.shape[0]
    cap = int(math.ceil(keep_fraction * n_round * max_rounds)) + n_round + 1
    xs = np.empty((cap, d))
    fs = np.empty(cap)
    used = np.zeros(cap, dtype=np.bool_)
    block = np.full(cap, np.inf)
    tmp_x = np.empty((cap, d))
    tmp_f = np.empty(cap)
    tmp_u = np.zeros(cap, dtype=np.bool_)
    tmp_b = np.full(cap, np.inf)
    new_x = np.empty((n_round, d))
    new_f = np.empty(n_round)
    no_minima = np.empty((0, d))
    seeds = np.empty(cap, dtype=np.int64)
    work = make_work(d, axes.shape[0])
    trial = np.empty(d)
    one = np.empty((1, d))
    one_f = np.empty(1)
    count = 0
    local_count = 0
    best_f = np.inf
    rounds = 0
    for k in range(hints.shape[0]):
        local_count += 1
        ok, best_f = _descend(
            hints[k], links, axes, box, goal, opts, work, trial, one, one_f, no_minima, out, best_f
        )
        if ok:
            return True, 0, local_count, 1
    for rounds in range(1, max_rounds + 1):
        room = max_local - local_count
        if room <= 0:
            break
        fill_uniform(state, low, span, new_x)
        kernels.objective_batch(new_x, links, axes, box, goal, opts, no_minima, 0, 0.0, 1.0, new_f)
        # merge the reduced sample with the new points and keep the best fraction
        for i in range(count):
            tmp_x[i] = xs[i]
            tmp_f[i] = fs[i]
            tmp_u[i] = used[i]
            tmp_b[i] = block[i]
        for i in range(n_round):
            tmp_x[count + i] = new_x[i]
            tmp_f[count + i] = new_f[i]
            tmp_u[count + i] = False
            tmp_b[count + i] = np.inf
        merged = count + n_round
        total = rounds * n_round
        keep = min(merged, max(1, int(math.ceil(keep_fraction * total))))
        order = np.argsort(tmp_f[:merged], kind="mergesort")[:keep]
        for i in range(keep):
            xs[i] = tmp_x[order[i]]
            fs[i] = tmp_f[order[i]]
            used[i] = tmp_u[order[i]]
            block[i] = tmp_b[order[i]]
        count = keep
        radius = critical_distance(total, d, sigma)
        nseeds = select_seeds(
            xs[:count],
            used[:count],
            block[:count],
            radius,
            scale,
            periodic,
            no_minima,
            0,
            min(room, keep),
            seeds,
        )
        if nseeds == 0:
            for i in range(count):
                if not used[i]:
                    seeds[0] = i
                    nseeds = 1
                    break
        for k in range(nseeds):
            used[seeds[k]] = True
        for k in range(nseeds):
            local_count += 1
            ok, best_f = _descend(
                xs[seeds[k]],
                links,
                axes,
                box,
                goal,
                opts,
                work,
                trial,
                one,
                one_f,
                no_minima,
                out,
                best_f,
            )
            if ok:
                return True, rounds, local_count, 1
    return False, rounds, local_count, 0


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
    links, axes, goal = problem.links, problem.axes, problem.goal
    box = problem.box
    weight = problem.settings.weight
    d = theta.shape[0]
    e = np.empty(6)
    J = np.empty((6, d))
    x = np.array(theta, dtype=float)
    ref = np.asarray(reference, dtype=float)
    delta = box.delta(x, ref)
    start_dist = float(np.linalg.norm(delta))
    if start_dist < 1e-9:
        return np.array(theta, dtype=float)
    for _ in range(iterations):
        m, _, _ = kernels.residual_and_jacobian(x, links, axes, goal, weight, e, J)
        Jm, em = J[:m], e[:m]
        U, S, Vt = np.linalg.svd(Jm, full_matrices=False)
        keep = S > 1e-6 * max(S[0], 1e-12)
        Vk = Vt[keep]
        correction = -Vk.T @ ((U[:, keep].T @ em) / S[keep])
        pull = box.delta(x, ref)
        pull -= Vk.T @ (Vk @ pull)
        x = x + correction + pull
        x = (
            np.clip(x, box.lower, box.upper)
            if not box.periodic.any()
            else np.where(box.periodic, x, np.clip(x, box.lower, box.upper))
        )
        if np.linalg.norm(pull) < 1e-9 and np.linalg.norm(correction) < 1e-12:
            break
    m, perr, oerr = kernels.residual_and_jacobian(x, links, axes, goal, weight, e, J)
    # finish on the solution set with Levenberg-Marquardt from the slid point
    runs = problem.local(x[None], True)
    x_final = runs.x[0]
    if runs.success[0] and np.linalg.norm(box.delta(x_final, ref)) < start_dist:
        return x_final
    return np.array(theta, dtype=float)


@njit(cache=True)
def first_solution_batch(
    links,
    axes,
    box,
    goals,
    opts,
    seeds,
    low,
    span,
    scale,
    periodic,
    n_round,
    keep_fraction,
    sigma,
    max_rounds,
    max_local,
    hints,
    out,
    meta,
):
    """:func:`first_solution` for many targets: row i of ``goals`` with stream seed ``seeds[i]``.

    ``out[i]`` gets target i's (x, f, success, errors) and ``meta[i]`` its
    (found, rounds, local searches, successes): exactly what one call per target
    would give, without the per-call overhead.
    """
    state = np.empty(1, dtype=np.uint64)
    for i in range(goals.shape[0]):
        state[0] = seeds[i]
        found, rounds, local_count, successes = first_solution(
            links,
            axes,
            box,
            goals[i],
            opts,
            state,
            low,
            span,
            scale,
            periodic,
            n_round,
            keep_fraction,
            sigma,
            max_rounds,
            max_local,
            hints,
            out[i],
        )
        meta[i, 0] = 1 if found else 0
        meta[i, 1] = rounds
        meta[i, 2] = local_count
        meta[i, 3] = successes
