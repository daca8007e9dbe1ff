"""Compiled parts of the global search, and whole searches fused with the chain.

:func:`pinik.search.minimize.minimize` calls the first functions (critical distance,
seed selection, the merge of the reduced sample and of the minima, the
repulsion, the stop rules, the walks along curves of solutions, the random
stream), so that nothing on its path grows with the number of minima in Python;
:func:`first_solution` is the same search in first-solution mode in one
compiled call, for :func:`pinik.solve` without a time limit and for
:func:`pinik.batch.solve.solve_many`, and :func:`all_solutions` the same search
looking for several or all minima (the repulsion from the minima found so far,
their merging, the walks, the Bayesian and ``stop_value`` rules), for
:func:`pinik.solve` without a time limit or start. Both give what
:func:`pinik.search.minimize.minimize` gives, bit for bit (the tests hold them together).
"""

import math
from typing import NamedTuple

import numpy as np

from pinik.kernels.curves import joint_distance, wrap
from pinik.kernels.descent import Work
from pinik.kernels.jit import kernel
from pinik.kernels.layout import (
    ALPHA,
    BOX_PERIODIC,
    GEODESIC,
    METRIC,
    REACH_ORIENTATION,
    REACH_POSITION,
)
from pinik.kernels.problems import (
    problem_lm,
    problem_objective,
    problem_rank,
    problem_sums,
    problem_walk_starts,
    problem_work,
)


@kernel
def critical_distance(k_samples: int, dim: int, sigma: float) -> float:
    """MLSL critical distance in the unit cube for kN points in d dimensions."""
    if k_samples < 2:
        return np.inf
    value = math.gamma(1 + dim / 2) * sigma * math.log(k_samples) / k_samples
    return value ** (1.0 / dim) / math.sqrt(math.pi)


@kernel
def _sq_distance(a, b, scale, periodic, limit):
    """Squared scaled distance of a and b, or a value above ``limit`` once it exceeds it."""
    s = 0.0
    for c in range(a.shape[0]):
        t = a[c] - b[c]
        if periodic[c]:
            t = wrap(t)
        t /= scale[c]
        s += t * t
        if s > limit:
            return s
    return s


@kernel
def select_seeds(xs, used, block, radius, scale, periodic, minima, nminima, max_seeds, out):
    """Seeds among the reduced points (best first): no better point, no minimum within radius.

    ``block[i]`` remembers the squared distance of a point or minimum that blocked
    point i; better points never leave the reduced sample and minima are never
    dropped, so the point stays blocked while that distance is within the
    (shrinking) radius, and is not scanned again.
    """
    r2 = radius * radius
    count = 0
    for i in range(xs.shape[0]):
        if used[i] or block[i] <= r2:
            continue
        blocked = False
        for j in range(i):
            s = _sq_distance(xs[i], xs[j], scale, periodic, r2)
            if s <= r2:
                block[i] = s
                blocked = True
                break
        if not blocked:
            for j in range(nminima):
                s = _sq_distance(xs[i], minima[j], scale, periodic, r2)
                if s <= r2:
                    block[i] = s
                    blocked = True
                    break
        if blocked:
            continue
        out[count] = i
        count += 1
        if count >= max_seeds:
            break
    return count


@kernel
def distinct_rows(xs, periodic, distinct, limit):
    """Indices of the rows of ``xs`` (sorted best first) kept by a greedy merge.

    A row is kept when it is at least ``distinct`` (Euclidean, periodic
    coordinates modulo 2π) from every row kept before it; at most ``limit`` rows.
    The compiled form of ``[x for x in xs if all(dist(x, k) >= distinct for k in kept)]``.
    """
    n, d = xs.shape
    kept = np.empty(n, dtype=np.int64)
    count = 0
    r2 = distinct * distinct
    for i in range(n):
        if count >= limit:
            break
        near = False
        for k in range(count):
            j = kept[k]
            s = 0.0
            for c in range(d):
                t = xs[i, c] - xs[j, c]
                if periodic[c]:
                    t = wrap(t)
                s += t * t
                if s >= r2:
                    break
            if s < r2:
                near = True
                break
        if not near:
            kept[count] = i
            count += 1
    return kept[:count]


@kernel
def next_u64(state):
    """Next 64-bit word of a splitmix64 stream (state: one uint64, advanced in place)."""
    z = state[0] + np.uint64(0x9E3779B97F4A7C15)
    state[0] = z
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@kernel
def next_uniform(state):
    """Next number in [0, 1) of the stream."""
    return float(next_u64(state) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@kernel
def fill_uniform(state, low, span, out):
    """Fill ``out`` (n, d) with points drawn uniformly in ``low + [0, span)``."""
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = low[j] + next_uniform(state) * span[j]


@kernel
def repeats_after(f, current, have, repeats, tolerance):
    """The count of re-finds of the closest end point after one more end point of objective ``f``.

    The closest so far has objective ``current`` (if ``have``). An end point within
    ``tolerance·current`` of it (relative) is the same closest minimum found again
    and counts one more; one lower by more than that is a new closest minimum and
    starts the count again at 0; a higher one leaves it. The first end point starts it at 0.
    """
    if not have or not current < np.inf:
        return 0
    margin = tolerance * abs(current)
    if f < current - margin:
        return 0
    if f <= current + margin:
        return repeats + 1
    return repeats


@kernel
def count_repeats(f, current, have, repeats, tolerance):
    """:func:`repeats_after` over the end points ``f`` in order (the closest updated as it goes).

    The closest is replaced by a strictly lower end point, as :func:`first_lowest`
    does. Returns the count after the last one.
    """
    for k in range(f.shape[0]):
        repeats = repeats_after(f[k], current, have, repeats, tolerance)
        if not have or f[k] < current:
            current = f[k]
            have = True
    return repeats


@kernel
def stalled(successes, local_count, repeats, after, needed):
    """The search has converged on its closest minimum without a success: stop it.

    No local search succeeded, at least ``after`` ran, and the closest end point
    was found again (:func:`repeats_after`) at least ``needed`` times (0: never stop so).
    """
    return successes == 0 and needed > 0 and local_count >= after and repeats >= needed


class _Scratch(NamedTuple):
    """Scratch arrays of the local searches of :func:`first_solution`."""

    work: Work
    trial: np.ndarray  # the end point being computed (d,)
    one: np.ndarray  # it as a batch of one, for the Euler objective (1, d)
    one_f: np.ndarray  # (1,)
    no_minima: np.ndarray  # (0, d): no repulsion


class _Reduced(NamedTuple):
    """The reduced sample (best first) and room to merge a round's points into it."""

    xs: np.ndarray
    fs: np.ndarray
    used: np.ndarray  # a local search started there
    block: np.ndarray  # squared distance of the point that blocked it (see select_seeds)
    tmp_x: np.ndarray
    tmp_f: np.ndarray
    tmp_u: np.ndarray
    tmp_b: np.ndarray


@kernel
def _round_buffers(keep_fraction, n_round, max_rounds, d):
    """The reduced sample with room for every round, a round's points, and seed scratch."""
    cap = int(math.ceil(keep_fraction * n_round * max_rounds)) + n_round + 1
    sample = _Reduced(
        np.empty((cap, d)),
        np.empty(cap),
        np.zeros(cap, dtype=np.bool_),
        np.full(cap, np.inf),
        np.empty((cap, d)),
        np.empty(cap),
        np.zeros(cap, dtype=np.bool_),
        np.full(cap, np.inf),
    )
    seeds = np.empty(cap, dtype=np.int64)
    order = np.empty(cap, dtype=np.int64)
    return sample, np.empty((n_round, d)), np.empty(n_round), seeds, order


@kernel
def _descend(start, problem, scratch, out, best_f, repeats, tolerance):
    """One local search of :func:`first_solution`; keeps the closest end point in ``out``.

    Returns (success, the best objective so far, the re-finds of the closest
    (:func:`repeats_after`)).
    """
    ok, f, pe, oe = _end_point(start, problem, scratch)
    repeats = repeats_after(f, best_f, best_f < np.inf, repeats, tolerance)
    trial = scratch.trial
    d = trial.shape[0]
    if ok or f < best_f:
        best_f = f
        for j in range(d):
            out[j] = trial[j]
        out[d] = f
        out[d + 1] = 1.0 if ok else 0.0
        out[d + 2] = pe
        out[d + 3] = oe
    return ok, best_f, repeats


@kernel
def _before(a, b):
    """``a`` sorts before ``b`` in numpy's ascending order (NaN last)."""
    return a < b or (b != b and a == a)


@kernel
def merged_order(old_f, new_f, keep, order):
    """The first ``keep`` indices of a stable ascending sort of ``old_f ++ new_f``.

    ``old_f`` is already sorted (the reduced sample, best first), so one merge of it
    with the sorted new values gives what ``np.argsort(np.concatenate([old_f, new_f]),
    kind="stable")[:keep]`` gives, in O(old + new log new) instead of a full sort.
    Indices of new values are offset by ``len(old_f)``; ``order`` (at least keep)
    receives them.
    """
    n_old = old_f.shape[0]
    n_new = new_f.shape[0]
    new_order = np.argsort(new_f, kind="mergesort")
    i = 0
    j = 0
    for k in range(keep):
        if j < n_new and (i >= n_old or _before(new_f[new_order[j]], old_f[i])):
            order[k] = n_old + new_order[j]
            j += 1
        else:
            order[k] = i
            i += 1


@kernel
def _reduce(sample, count, new_x, new_f, keep_fraction, total, order):
    """Merge a round's points into the reduced sample, keep the best fraction; returns its size."""
    n_round = new_x.shape[0]
    merged = count + n_round
    keep = min(merged, max(1, int(math.ceil(keep_fraction * total))))
    merged_order(sample.fs[:count], new_f, keep, order)
    for i in range(keep):
        k = order[i]
        if k < count:
            sample.tmp_x[i] = sample.xs[k]
            sample.tmp_f[i] = sample.fs[k]
            sample.tmp_u[i] = sample.used[k]
            sample.tmp_b[i] = sample.block[k]
        else:
            sample.tmp_x[i] = new_x[k - count]
            sample.tmp_f[i] = new_f[k - count]
            sample.tmp_u[i] = False
            sample.tmp_b[i] = np.inf
    for i in range(keep):
        sample.xs[i] = sample.tmp_x[i]
        sample.fs[i] = sample.tmp_f[i]
        sample.used[i] = sample.tmp_u[i]
        sample.block[i] = sample.tmp_b[i]
    return keep


@kernel
def _seeds(sample, count, radius, scale, periodic, no_minima, max_seeds, seeds):
    """Seeds of one round (marked used): :func:`select_seeds`, or the best unused point."""
    used = sample.used[:count]
    nseeds = select_seeds(
        sample.xs[:count],
        used,
        sample.block[:count],
        radius,
        scale,
        periodic,
        no_minima,
        0,
        max_seeds,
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
    return nseeds


@kernel
def first_solution(problem, state, search, hints, out):
    """:func:`pinik.search.minimize.minimize` in first-solution mode, fused with the chain kernels.

    The same rounds, in the same order, with the same random stream: sample N
    points, keep the best fraction of all points so far, seed local searches from
    reduced points with no better point within the critical distance, stop at the
    first local search that meets the tolerances, or after a round once the
    search has converged on its closest minimum (:func:`stalled`). ``problem`` and ``search`` are
    a :class:`pinik.kernels.Kernel` and :class:`pinik.kernels.SearchArguments`
    as plain tuples; ``hints`` (k, d) are tried first. ``out`` (d + 4) receives
    x, f, success, position and orientation error of the solution or, without
    one, of the closest end point.

    Returns (found, rounds, local searches, successes, stalled).
    """
    low, span, scale, periodic, n_round, keep_fraction, sigma, max_rounds, max_local = search[:9]
    stall_after, stall_repeats, stall_tolerance = search[9:]
    d = low.shape[0]
    no_minima = np.empty((0, d))
    scratch = _Scratch(
        problem_work(d, problem), np.empty(d), np.empty((1, d)), np.empty(1), no_minima
    )
    local_count = 0
    best_f = np.inf
    repeats = 0
    for k in range(hints.shape[0]):
        local_count += 1
        ok, best_f, repeats = _descend(
            hints[k], problem, scratch, out, best_f, repeats, stall_tolerance
        )
        if ok:
            return True, 0, local_count, 1, False
    sample, new_x, new_f, seeds, order = _round_buffers(keep_fraction, n_round, max_rounds, d)
    count = 0
    rounds = 0
    for rounds in range(1, max_rounds + 1):
        room = max_local - local_count
        if room <= 0:
            break
        fill_uniform(state, low, span, new_x)
        problem_objective(problem, new_x, no_minima, 0, 0.0, 1.0, new_f)
        total = rounds * n_round
        count = _reduce(sample, count, new_x, new_f, keep_fraction, total, order)
        radius = critical_distance(total, d, sigma)
        nseeds = _seeds(sample, count, radius, scale, periodic, no_minima, min(room, count), seeds)
        for k in range(nseeds):
            local_count += 1
            ok, best_f, repeats = _descend(
                sample.xs[seeds[k]], problem, scratch, out, best_f, repeats, stall_tolerance
            )
            if ok:
                return True, rounds, local_count, 1, False
        if stalled(0, local_count, repeats, stall_after, stall_repeats):
            return False, rounds, local_count, 0, True
    return False, rounds, local_count, 0, False


@kernel
def first_solution_batch(problem, seeds, search, hints, out, meta):
    """:func:`first_solution` for many targets: ``problem``'s goal holds one row per target.

    Target i runs with stream seed ``seeds[i]``; ``out[i]`` gets its (x, f,
    success, errors) and ``meta[i]`` its (found, rounds, local searches,
    successes): exactly what one call per target would give, without the
    per-call overhead.
    """
    links, axes, box, goals, opts = problem
    state = np.empty(1, dtype=np.uint64)
    for i in range(goals.shape[0]):
        state[0] = seeds[i]
        found, rounds, local_count, successes, stop = first_solution(
            (links, axes, box, goals[i], opts), state, search, hints, out[i]
        )
        meta[i, 0] = 1 if found else 0
        meta[i, 1] = rounds
        meta[i, 2] = local_count
        meta[i, 3] = successes
        meta[i, 4] = 1 if stop else 0


# why a several-solutions search stopped (AllSolutions' stop codes)
STOP_MAX_ROUNDS, STOP_MAX_LOCAL, STOP_MAX_MINIMA, STOP_BAYES, STOP_VALUE = 0, 1, 2, 3, 4
STOP_CLOSEST = 5  # converged on the closest minimum without a success (see stalled)


class Minima(NamedTuple):
    """The distinct successful minima of :func:`all_solutions`, in the order they were found."""

    x: np.ndarray  # (cap, d)
    f: np.ndarray  # (cap,)
    hits: np.ndarray  # successful local searches merged into each (cap,)
    info: np.ndarray  # position and orientation error (cap, 2)


@kernel
def _end_point(start, problem, scratch):
    """One local search from ``start``, its end point left in ``scratch.trial``.

    Returns (success, objective without repulsion, position error, orientation
    error), as :meth:`pinik.ik.local.ChainProblem.local` measures them.
    """
    opts = problem[4]
    trial = scratch.trial
    d = trial.shape[0]
    for j in range(d):
        trial[j] = start[j]
    st, pe, oe, _ = problem_lm(trial, problem, scratch.work)
    if int(opts[METRIC]) == GEODESIC and not problem_sums(problem):
        f = pe + opts[ALPHA] * oe
    else:
        for j in range(d):
            scratch.one[0, j] = trial[j]
        problem_objective(problem, scratch.one, scratch.no_minima, 0, 0.0, 1.0, scratch.one_f)
        f = scratch.one_f[0]
    ok = st == 1 and pe <= opts[REACH_POSITION] and oe <= opts[REACH_ORIENTATION]
    return ok, f, pe, oe


@kernel
def _absorb(x, f, pe, oe, minima, count, distinct, near, periodic, squares):
    """Merge a successful end point into the minima (as :func:`merge_minima` does).

    The nearest known minimum closer than ``distinct`` takes a hit, and the end
    point's place (with its errors) if it is better and closer than ``near``;
    otherwise the end point is a
    new minimum. Returns the number of minima.
    """
    j, moved = _merge(
        x, f, minima.x, minima.f, minima.hits, count, distinct, near, periodic, squares
    )
    if moved:
        minima.info[j, 0] = pe
        minima.info[j, 1] = oe
    return count + 1 if j == count else count


@kernel
def repel(thetas, known, nknown, box, gamma, u, out):
    """Add the paper's repulsion r (Eq. 2) from ``known[:nknown]`` to ``out``, row by row.

    The same value as :func:`pinik.kernels.kinematics.repulsion`, bit for bit
    (``objective_batch`` with and without known minima differ by exactly this
    sum); a known minimum is dropped as soon as the partial squared distance
    reaches u², which the full sum then does too.
    """
    if nknown == 0:
        return
    d = thetas.shape[1]
    per_joint = u / d
    u2 = u * u
    periodic = np.empty(d, dtype=np.bool_)
    for j in range(d):
        periodic[j] = box[j, BOX_PERIODIC] > 0.5
    for s in range(thetas.shape[0]):
        theta = thetas[s]
        r = 0.0
        for k in range(nknown):
            row = known[k]
            d2 = 0.0
            near = True
            for j in range(d):
                t = theta[j] - row[j]
                if periodic[j]:
                    t = wrap(t)
                d2 += t * t
                if d2 >= u2:
                    near = False
                    break
            if not near:
                continue
            for j in range(d):
                t = theta[j] - row[j]
                if periodic[j]:
                    t = wrap(t)
                t = abs(t)
                if t < per_joint:
                    r += gamma * (per_joint - t)
        out[s] += r


REFINE = 0.1
"""In a search that walks along curves of solutions, a better end point takes a minimum's place
only if closer than this share of ``distinct``.

That is the same minimum found again, more precisely. Farther end points (on a curve of
solutions, where every point is as good) leave the minimum where it is, so minima found
``distinct`` apart stay so and cover the curve without gaps. Other searches (isolated minima)
let any better end point merged into a minimum take its place."""

# what merge_minima did with each end point
MERGE_FAILED, MERGE_HIT, MERGE_MOVED, MERGE_NEW = 0, 1, 2, 3


@kernel
def merge_minima(
    x, f, success, minima_x, minima_f, hits, count, distinct, near, periodic, what, where
):
    """Merge a batch of local search end points into the minima, in order (compiled).

    The merge of :func:`all_solutions` for :func:`pinik.search.minimize.minimize`: each
    successful end point x[k] is a hit of the nearest minimum closer than
    ``distinct`` (periodic coordinates modulo 2π), and takes its place if its
    objective is lower and it is closer than ``near`` (``distinct``, or
    ``REFINE·distinct`` in a search that walks along curves); otherwise it
    becomes a new minimum at row ``count``.
    The minima are the first ``count`` rows of ``minima_x`` (with room for k more),
    ``minima_f`` and ``hits``, updated in place. ``what[k]`` receives
    :data:`MERGE_FAILED`, :data:`MERGE_HIT`, :data:`MERGE_MOVED` or
    :data:`MERGE_NEW`, ``where[k]`` the row of its minimum (−1 if it failed).

    Returns the new number of minima.
    """
    squares = np.empty(x.shape[1])
    for k in range(x.shape[0]):
        if not success[k]:
            what[k] = MERGE_FAILED
            where[k] = -1
            continue
        j, moved = _merge(
            x[k], f[k], minima_x, minima_f, hits, count, distinct, near, periodic, squares
        )
        if j == count:
            count += 1
            what[k] = MERGE_NEW
        else:
            what[k] = MERGE_MOVED if moved else MERGE_HIT
        where[k] = j
    return count


@kernel
def first_lowest(f, current, have):
    """The end point that becomes the closest one, scanning ``f`` in order, or −1.

    An end point replaces the closest one so far (objective ``current``, if
    ``have``) when its objective is strictly lower; the first one always does
    when there is none yet.
    """
    j = -1
    for k in range(f.shape[0]):
        if not have or f[k] < current:
            current = f[k]
            have = True
            j = k
    return j


@kernel
def _keep_closest(closest, x, f, ok, pe, oe, have):
    """Make the end point x the closest one if its objective is lower (or it is the first).

    ``closest`` holds (x, f, success, errors) of the closest end point so far
    (if ``have``: there is one).
    """
    d = x.shape[0]
    if have and not f < closest[d]:
        return
    closest[:d] = x
    closest[d] = f
    closest[d + 1] = 1.0 if ok else 0.0
    closest[d + 2] = pe
    closest[d + 3] = oe


@kernel
def _merge(x, f, minima_x, minima_f, hits, count, distinct, near, periodic, squares):
    """Merge one successful end point into the first ``count`` minima (see :func:`merge_minima`).

    Returns (its row, whether the end point took that row's place); the row is
    ``count`` when it is a new minimum (the caller counts it).
    """
    if count:
        best = np.inf
        j = 0
        for k in range(count):
            s = joint_distance(x, minima_x[k], periodic, squares)
            if s < best:
                best = s
                j = k
        if best < distinct:
            hits[j] += 1
            if f < minima_f[j] and best < near:
                minima_x[j, :] = x
                minima_f[j] = f
                return j, True
            return j, False
    minima_x[count, :] = x
    minima_f[count] = f
    hits[count] = 1
    return count, True


@kernel
def unseen_volume(w, n):
    """Posterior expected relative volume of the regions of attraction not yet seen.

    ``w(w + 1)/(n(n − 1))`` after n successful local searches found w distinct
    minima (Boender & Rinnooy Kan 1987, with a uniform prior on the relative
    sizes of the regions); 1 while n ≤ 1.
    """
    if n <= 1:
        return 1.0
    return w * (w + 1.0) / (n * (n - 1.0))


@kernel
def stop_code(solutions, w, n, max_minima, bayes, unseen):
    """The stop code after a batch of local searches (enough minima, Bayes), or -1.

    ``solutions`` counts the distinct minima; ``w`` those found by the n
    successful local searches from random starts (the rest were found by walks
    along curves of solutions, which are not random draws: a curve counts once,
    as the minimum its walk started from). The Bayesian rules (with ``bayes``):
    the estimate of the number of regions ``W = w(n − 1)/(n − w − 2)`` is below
    w + 0.5, or (with ``unseen`` > 0) the expected volume of the regions of
    attraction not yet seen (:func:`unseen_volume`) is below ``unseen``. The
    second stops much sooner once many local searches keep finding the same few
    minima (it needs about w/√unseen successes, the first about 2w²).
    """
    if max_minima >= 0 and solutions >= max_minima:
        return STOP_MAX_MINIMA
    if bayes and w:
        if n > w + 2:
            estimate = w * (n - 1) / (n - w - 2)
            if estimate < w + 0.5:
                return STOP_BAYES
        if unseen > 0.0 and unseen_volume(w, n) < unseen:
            return STOP_BAYES
    return -1


# what all_solutions counts as it goes (entries of its tally)
TALLY_MINIMA, TALLY_LOCAL, TALLY_SUCCESSES, TALLY_WALK_MINIMA, TALLY_WALK_SUCCESSES = 0, 1, 2, 3, 4
TALLY_RAN = 5  # 1 once any local search ran
TALLY_REPEATS = 6  # re-finds of the closest end point (see repeats_after)
TALLY_SIZE = 7


class _Run(NamedTuple):
    """What the local searches of :func:`all_solutions` need and fill.

    ``distinct`` and ``near`` are how successful end points merge into the
    minima (see :func:`_absorb`).
    """

    problem: tuple
    scratch: _Scratch
    minima: Minima
    closest: np.ndarray  # x, f, success and errors of the closest end point (d + 4,)
    tally: np.ndarray  # counts, at the TALLY_ entries
    distinct: float
    near: float
    periodic: np.ndarray
    squares: np.ndarray  # scratch (d,)
    stall_tolerance: float  # see repeats_after


@kernel
def _local_into_minima(start, run):
    """One local search of :func:`all_solutions` from ``start``, counted in ``run.tally``.

    Its end point becomes the closest one if it is (:func:`_keep_closest`), and
    is merged into the minima if it succeeds (:func:`_absorb`). Returns
    (success, objective, whether it is a new minimum).
    """
    tally = run.tally
    tally[TALLY_LOCAL] += 1
    ok, f, pe, oe = _end_point(start, run.problem, run.scratch)
    trial = run.scratch.trial
    have = tally[TALLY_RAN] > 0
    d = trial.shape[0]
    tally[TALLY_REPEATS] = repeats_after(
        f, run.closest[d], have, tally[TALLY_REPEATS], run.stall_tolerance
    )
    _keep_closest(run.closest, trial, f, ok, pe, oe, have)
    tally[TALLY_RAN] = 1
    if not ok:
        return False, f, False
    tally[TALLY_SUCCESSES] += 1
    before = tally[TALLY_MINIMA]
    count = _absorb(
        trial, f, pe, oe, run.minima, before, run.distinct, run.near, run.periodic, run.squares
    )
    tally[TALLY_MINIMA] = count
    return True, f, count > before


@kernel
def _tally_stop(tally, max_minima, bayes, unseen):
    """:func:`stop_code` of the tally: the minima and successes of walks do not count as draws."""
    count = tally[TALLY_MINIMA]
    return stop_code(
        count,
        count - tally[TALLY_WALK_MINIMA],
        tally[TALLY_SUCCESSES] - tally[TALLY_WALK_SUCCESSES],
        max_minima,
        bayes,
        unseen,
    )


@kernel
def _round_seeds(state, search, gamma, u, rounds, room, buffers, count, run):
    """A round of :func:`all_solutions`: sample, merge into the reduced sample, choose the seeds.

    The round's N points are evaluated repelled (γ, u) from the minima found so
    far; at most ``room`` seeds, marked used. Returns (points in the reduced
    sample, seeds, in the seed rows of ``buffers``).
    """
    low, span, scale, periodic, n_round, keep_fraction, sigma = search[:7]
    sample, new_x, new_f, seeds, order = buffers
    problem, minima, nminima = run.problem, run.minima, run.tally[TALLY_MINIMA]
    fill_uniform(state, low, span, new_x)
    problem_objective(problem, new_x, run.scratch.no_minima, 0, 0.0, 1.0, new_f)
    repel(new_x, minima.x, nminima, problem[2], gamma, u, new_f)
    total = rounds * n_round
    count = _reduce(sample, count, new_x, new_f, keep_fraction, total, order)
    radius = critical_distance(total, low.shape[0], sigma)
    used = sample.used[:count]
    nseeds = select_seeds(
        sample.xs[:count],
        used,
        sample.block[:count],
        radius,
        scale,
        periodic,
        minima.x,
        nminima,
        min(room, count),
        seeds,
    )
    if nseeds == 0 and nminima == 0:
        # no seed yet: start from the best unused point so the search makes progress
        for i in range(count):
            if not used[i]:
                seeds[0] = i
                nseeds = 1
                break
    for k in range(nseeds):
        used[seeds[k]] = True
    return count, nseeds


@kernel
def _search_from_seeds(buffers, nseeds, run):
    """The round's local searches from its seeds; the lowest objective of a new minimum, or ∞."""
    sample, seeds = buffers[0], buffers[3]
    best_new = np.inf
    for k in range(nseeds):
        ok, f, new = _local_into_minima(sample.xs[seeds[k]], run)
        if new and f < best_new:
            best_new = f
    return best_new


@kernel
def _walk_curves(walked, parent, starts, step, max_local, run):
    """Walk along the curves of solutions from the minima not walked from yet, in order.

    Each step (:func:`problem_walk_starts`, ``step`` long, away from the minimum
    the walk came from, ``parent``) starts local searches; the new minima they
    find are walked from in turn, until the budget of local searches ends.
    Returns the number of minima walked from.
    """
    tally, x = run.tally, run.minima.x
    i = walked
    while i < tally[TALLY_MINIMA] and tally[TALLY_LOCAL] < max_local:
        p = parent[i]
        nstarts = problem_walk_starts(run.problem, x[i], step, x[max(p, 0)], p >= 0, starts)
        for k in range(min(nstarts, max_local - tally[TALLY_LOCAL])):
            ok, f, new = _local_into_minima(starts[k], run)
            if ok:
                tally[TALLY_WALK_SUCCESSES] += 1
            if new:
                parent[tally[TALLY_MINIMA] - 1] = i
                tally[TALLY_WALK_MINIMA] += 1
        i += 1
    return i


@kernel
def all_solutions(problem, state, search, several, hints, minima, closest, meta):
    """:func:`~pinik.search.minimize.minimize` for several minima, fused with the chain kernels.

    The same rounds, in the same order, with the same random stream: sample N
    points and evaluate the objective repelled from the minima found so far,
    keep the best fraction of all points so far, seed local searches from reduced
    points with no better point and no minimum within the critical distance
    (:func:`_round_seeds`), merge successful end points closer than ``distinct``
    to a minimum into it (:func:`_search_from_seeds`), walk (without a limit on
    the minima) from each new minimum along its curve of solutions
    (:func:`_walk_curves`, steps of ``walk·distinct``) while the steps find new
    minima, and stop on the Bayesian rules (:func:`stop_code`), enough minima, a
    round whose new minima are all above ``stop_value``, a round after which the
    search has converged on its closest minimum without a success (:func:`stalled`),
    or a budget.
    ``problem`` and ``search`` are a :class:`pinik.kernels.Kernel` and
    :class:`pinik.kernels.SearchArguments` as plain tuples; ``several`` is
    (max_minima (−1: no limit), distinct, bayes, stop_value (∞: none), γ, u,
    unseen (0: off), walk (0: off)); ``hints`` (k, d) are tried first. ``minima``
    (a :class:`Minima` of at least ``max_local + k`` rows) receives the minima
    in the order they were found, ``closest`` (d + 4) the x, f, success and
    errors of the end point with the lowest objective, and ``meta`` (6) the
    rounds, local searches, successes, minima, stop code and whether any local
    search ran.
    """
    low, span, scale, periodic, n_round, keep_fraction, sigma, max_rounds, max_local = search[:9]
    stall_after, stall_repeats, stall_tolerance = search[9:]
    max_minima, distinct, bayes, stop_value, gamma, u, unseen, walk = several
    d = low.shape[0]
    walking = walk > 0.0 and max_minima < 0 and d - problem_rank(problem) == 1
    near = REFINE * distinct if walking else distinct  # see REFINE
    scratch = _Scratch(
        problem_work(d, problem), np.empty(d), np.empty((1, d)), np.empty(1), np.empty((0, d))
    )
    tally = np.zeros(TALLY_SIZE, dtype=np.int64)
    run = _Run(
        problem,
        scratch,
        minima,
        closest,
        tally,
        distinct,
        near,
        periodic,
        np.empty(d),
        stall_tolerance,
    )
    reason = -1
    for k in range(hints.shape[0]):
        _local_into_minima(hints[k], run)
    if hints.shape[0]:
        reason = _tally_stop(tally, max_minima, bayes, unseen)
    buffers = _round_buffers(keep_fraction, n_round, max_rounds, d)
    parent = np.full(minima.x.shape[0], -1, dtype=np.int64)  # the minimum a walk came from
    starts = np.empty((2, d))
    count = 0  # points in the reduced sample
    walked = 0  # minima before this one have been walked from
    rounds = 0
    while reason < 0 and rounds < max_rounds:
        rounds += 1
        room = max_local - tally[TALLY_LOCAL]
        if room <= 0:
            reason = STOP_MAX_LOCAL
            break
        count, nseeds = _round_seeds(state, search, gamma, u, rounds, room, buffers, count, run)
        best_new = _search_from_seeds(buffers, nseeds, run)
        if walking:
            # follow the curves of solutions through the new minima, a step at a time
            walked = _walk_curves(walked, parent, starts, walk * distinct, max_local, run)
        reason = _tally_stop(tally, max_minima, bayes, unseen)
        if reason < 0 and nseeds and tally[TALLY_MINIMA] and best_new > stop_value:
            reason = STOP_VALUE
        successes, local_count = tally[TALLY_SUCCESSES], tally[TALLY_LOCAL]
        if reason < 0 and stalled(
            successes, local_count, tally[TALLY_REPEATS], stall_after, stall_repeats
        ):
            reason = STOP_CLOSEST
    meta[0] = rounds
    meta[1] = tally[TALLY_LOCAL]
    meta[2] = tally[TALLY_SUCCESSES]
    meta[3] = tally[TALLY_MINIMA]
    meta[4] = STOP_MAX_ROUNDS if reason < 0 else reason
    meta[5] = tally[TALLY_RAN]
