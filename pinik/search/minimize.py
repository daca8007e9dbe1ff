"""A global stochastic minimiser over a box: multi-level single linkage (MLSL).

This is the method the paper builds on (its ref. [1]: Boender, Rinnooy Kan,
Timmer & Stougie 1982; Rinnooy Kan & Timmer 1987). It knows nothing of robots:
it sees a box and a :class:`Problem` that can evaluate an objective on many
points at once and run local searches from many starts at once.

One round k of the search:

1. draw N new points uniformly in the box and evaluate the objective (which may
   include a repulsion from minima already found);
2. keep the best fraction γ of all kN points drawn so far (the reduced sample);
3. start a local search from a reduced point only if no better reduced point
   and no known minimum lies within the critical distance
   ``r_k = π^(-1/2) (Γ(1 + d/2) σ log(kN) / (kN))^(1/d)`` (single linkage in the
   box scaled to the unit cube; r_k shrinks as samples accumulate);
4. merge the local minima that coincide (closer than ``distinct``); where the
   problem's solutions form curves (``Problem.curves``: a chain with one joint
   more than its target constrains) and all minima are wanted, walk from each
   new minimum along its curve in steps of ``walk·distinct`` while the steps
   find new minima, so that the minima cover the curve;
5. stop when a Bayesian rule says no minimum is left: the estimate of the
   number of minima, ``W = w(n − 1)/(n − w − 2)`` after n successful local
   searches from random starts found w distinct minima (a walked curve counts
   once), is below w + 0.5, or the expected relative volume of the regions of
   attraction not yet seen, ``w(w + 1)/(n(n − 1))``, is below ``unseen``
   (Boender & Rinnooy Kan 1987); or, while no local search has succeeded, when
   the local searches keep ending at the closest minimum found so far (it was
   found again ``stall_repeats`` times, after at least ``stall_after`` local
   searches: the search has converged on the closest configuration of a target
   it cannot reach); or when a budget ends.

Periodic coordinates are compared the short way round and sampled over one turn.
Everything that grows with the number of minima or points (the merge, the
repulsion, the reduced sample, the seed selection) runs in compiled code, shared
with the fused searches of :mod:`pinik.kernels.mlsl`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from pinik.core.box import Box
from pinik.core.stream import Stream
from pinik.kernels.mlsl import (
    MERGE_MOVED,
    MERGE_NEW,
    REFINE,
    count_repeats,
    critical_distance,
    distinct_rows,
    fill_uniform,
    first_lowest,
    merge_minima,
    merged_order,
    select_seeds,
    stalled,
    stop_code,
    unseen_volume,
)

__all__ = [
    "Box",
    "LocalRuns",
    "Minimum",
    "Problem",
    "SearchOptions",
    "SearchResult",
    "SearchStats",
    "SearchTracer",
    "Stream",
    "bayes_estimate",
    "critical_distance",
    "default_samples",
    "distinct_rows",
    "fill_uniform",
    "minimize",
    "select_seeds",
    "unseen_volume",
]


@dataclass(frozen=True)
class LocalRuns:
    """What a batch of local searches returned, in the order they ran.

    ``x`` are the end points, ``f`` the objective there (without repulsion) and
    ``success`` whether the end point meets the problem's tolerance. ``info``
    (optional, one row per run) is carried to the minima untouched, for the
    problem's own use (an IK problem keeps its position and orientation errors).
    """

    x: np.ndarray
    f: np.ndarray
    success: np.ndarray
    info: np.ndarray | None = None


class Problem(Protocol):
    """What the search needs from a problem: a batched objective and batched local searches.

    A problem whose solutions form curves may say so with ``curves = True`` and
    give ``neighbours(x, step, away) -> (k, d) array``: start points for local
    searches a ``step`` along the curve through the solution ``x``, leaving out
    the way back towards ``away`` (None at the start of a walk); :func:`minimize`
    then walks along them (``SearchOptions.walk``).
    """

    def objective(self, x: np.ndarray, known: np.ndarray) -> np.ndarray:
        """Objective at each row of ``x`` (n, d), repelled from the rows of ``known`` (k, d)."""
        ...

    def local(self, x0: np.ndarray, first_only: bool) -> LocalRuns:
        """Local searches from each row of ``x0``; with ``first_only``, stop after one success."""
        ...


class SearchTracer(Protocol):
    """What :func:`minimize` reports, round by round, to a ``trace=`` object.

    The arrays passed are the search's own (views or arrays it may reuse): a
    tracer that keeps them copies them. Round 0 is the local searches from
    ``hints`` before the first round. A search without a tracer makes none of
    these calls and runs exactly as with one.
    """

    def samples(self, round: int, x: np.ndarray, f: np.ndarray) -> None:
        """The round's new points (N, d) and their objective (with the repulsion)."""
        ...

    def reduced(self, round: int, x: np.ndarray, f: np.ndarray) -> None:
        """The reduced sample after the round's points were merged, best first."""
        ...

    def seeds(self, round: int, x: np.ndarray) -> None:
        """The points (k, d) the round's local searches start from."""
        ...

    def local_ends(self, round: int, runs: LocalRuns, walk: bool) -> None:
        """A batch of local searches' ends (``walk``: steps along a curve of solutions)."""
        ...

    def minima(self, round: int, x: np.ndarray, solutions: int, w: int, n: int) -> None:
        """The distinct minima (count, d) after the round and the counts of the stopping rule.

        ``solutions`` counts the distinct successful minima, ``w`` those found by
        the ``n`` successful local searches from random starts (see
        :func:`bayes_estimate`).
        """
        ...


@dataclass(slots=True)
class Minimum:
    """A local minimum found by the search (``info``: the problem's extra values, see LocalRuns)."""

    x: np.ndarray
    f: float
    success: bool
    hits: int = 1
    info: np.ndarray | None = None


@dataclass(frozen=True)
class SearchOptions:
    """Budgets and parameters of :func:`minimize`.

    The defaults of the fields it shares with :class:`pinik.Settings` (``distinct``,
    ``samples_per_round``, ``keep_fraction``, ``sigma``, ``max_rounds``,
    ``max_local``) are defined here only; ``Settings`` reads them.

    Attributes:
        first_only: stop at the first successful local search.
        max_minima: stop once this many distinct successful minima are known.
        distinct: two minima closer than this are the same [box units, e.g. rad].
        samples_per_round: N, points drawn per round (default 10·d + 20).
        keep_fraction: γ, fraction of all points kept in the reduced sample.
        sigma: σ of the critical distance; larger is more cautious.
        max_rounds: rounds before giving up (the paper stops after 200 iterations).
        max_local: local searches before giving up.
        time_limit: wall-clock budget [s], checked between slices of local searches.
        stop_value: stop when a round finds no new minimum with an objective
            below this (the paper's 2.5·t rule); None disables it.
        bayes: use the Bayesian stopping rules.
        unseen: with ``bayes``, also stop once the expected relative volume of the
            regions of attraction not yet seen (:func:`unseen_volume`) is below
            this; None: only the estimate of the number of minima stops. The
            default 0.015 stops a search that keeps finding the same w minima
            after about 8·w successful local searches instead of 2·w² (UR5 poses:
            about 75 local searches instead of 155; of the analytic solutions of
            1500 targets it missed 8 of about 10 600, the estimate alone 4; see
            ``scripts/bench_ik.py``).
        walk: with a problem that has curves (see :class:`Problem`) and no ``max_minima``, walk
            from every new minimum along its curve of solutions in steps of
            ``walk·distinct`` (above 1, so that each step can be a new minimum);
            None: no walks. A random local search lands at a random point of a
            curve, so random searches alone leave gaps for long; the walks cover
            each curve they touch. A search for a few minima does not walk: its
            minima stay spread over the curves rather than next to each other.
        stall_after: while no local search has succeeded, local searches before the
            search may stop on its converged closest minimum (stop reason
            ``"closest_converged"``).
        stall_repeats: stop then once an end point within ``stall_tolerance`` of
            the closest one (relative to its objective) has been found this many
            times since the closest last improved by more; None (default): never
            stop so. The rule suits problems whose objective's minima above the
            tolerance are the answer for a target that cannot be met;
            :func:`pinik.solve` turns it on for chains
            (:data:`pinik.ik.options.STALL_REPEATS`).
        stall_tolerance: the relative difference of objectives within which an
            end point is the closest minimum found again.
    """

    first_only: bool = False
    max_minima: int | None = None
    distinct: float = 0.2
    samples_per_round: int | None = None
    keep_fraction: float = 0.1
    sigma: float = 0.25
    max_rounds: int = 200
    max_local: int = 2000
    time_limit: float | None = None
    stop_value: float | None = None
    bayes: bool = True
    unseen: float | None = 0.015
    walk: float | None = 1.2
    stall_after: int = 12
    stall_repeats: int | None = None
    stall_tolerance: float = 0.03


class SearchStats(NamedTuple):
    """How a search went, without its minima (the statistics a result carries).

    Attributes:
        rounds: rounds run.
        samples: points drawn.
        local_searches: local searches run.
        successes: local searches that met the tolerance.
        stop_reason: why the search stopped: ``"first_solution"``,
            ``"max_minima"``, ``"bayes"``, ``"stop_value"``, ``"time_limit"``,
            ``"max_rounds"``, ``"max_local"``, ``"closest_converged"`` (no local
            search succeeded and they kept ending at the same closest minimum, see
            :class:`SearchOptions` ``stall_repeats``) or, from :func:`pinik.solve`,
            ``"beyond_reach"`` (the target lies beyond the robot's reach bound,
            :meth:`pinik.model.chain.Chain.reach_bound`: no search for a solution ran,
            only a short one for the closest configuration) or ``"closed_form"``
            (the closed form answered, no search ran;
            :data:`pinik.ik.options.ANSWERED_IN_CLOSED_FORM`).
        elapsed: wall-clock time [s].
        solutions: distinct successful minima found.
        compile_time: the part of ``elapsed`` spent compiling kernels [s]: 0 once
            they are compiled (see :mod:`pinik.kernels.jit`).
    """

    rounds: int
    samples: int
    local_searches: int
    successes: int
    stop_reason: str
    elapsed: float
    solutions: int = 0
    compile_time: float = 0.0

    @property
    def estimated_minima(self) -> float:
        """Bayesian estimate of the number of distinct successful minima."""
        return bayes_estimate(self.solutions, self.successes)


@dataclass(slots=True)
class SearchResult:
    """Minima found (best first) and how the search went."""

    minima: list[Minimum]
    rounds: int
    samples: int
    local_searches: int
    successes: int
    stop_reason: str
    elapsed: float
    closest: Minimum | None = None
    exhaustive: bool = False
    """The minima are every solution there is (a closed form's answers, none of them
    standing for a family of solutions): a search's never are."""

    @property
    def solutions(self) -> list[Minimum]:
        """The minima that meet the problem's tolerance."""
        return [m for m in self.minima if m.success]

    @property
    def estimated_minima(self) -> float:
        """Bayesian estimate of the number of distinct successful minima."""
        return bayes_estimate(len(self.solutions), self.successes)

    def stats(self, elapsed: float | None = None) -> SearchStats:
        """The statistics of this search (``elapsed`` [s] replaces its own time if given)."""
        return SearchStats(
            self.rounds,
            self.samples,
            self.local_searches,
            self.successes,
            self.stop_reason,
            self.elapsed if elapsed is None else elapsed,
            len(self.solutions),
        )


def bayes_estimate(w: int, n: int) -> float:
    """Posterior estimate W = w(n − 1)/(n − w − 2) of the number of minima (∞ if n ≤ w + 2)."""
    if n <= w + 2:
        return math.inf
    return w * (n - 1) / (n - w - 2)


def default_samples(dim: int, first_only: bool) -> int:
    """Points per round: a few for a single solution, 10·d + 20 when looking for all."""
    return dim + 4 if first_only else 10 * dim + 20


class _Found:
    """The minima found so far (arrays, merged by compiled code), the closest end point, counts."""

    def __init__(
        self,
        box: Box,
        distinct: float,
        known: list[Minimum] | None,
        walking: bool = False,
        stall_tolerance: float = 0.0,
    ) -> None:
        self.box, self.distinct = box, distinct
        self.stall_tolerance = stall_tolerance
        self.walking = walking
        self.near = REFINE * distinct if walking else distinct  # see pinik.kernels.mlsl.REFINE
        known = list(known or [])
        self.count = len(known)
        cap = max(16, 2 * self.count)
        self._x = np.empty((cap, box.dim))
        self._f = np.empty(cap)
        self._hits = np.zeros(cap, dtype=np.int64)
        self._success = np.zeros(cap, dtype=bool)
        self._parent = np.full(cap, -1, dtype=np.int64)  # the minimum a walk came from
        self._info: list[np.ndarray | None] = [m.info for m in known]
        self.walked = self.count  # minima before this one have been walked from (or were known)
        self.walk_minima = 0  # minima found by walks
        self.walk_successes = 0  # successful local searches of walks
        for i, m in enumerate(known):
            self._x[i], self._f[i], self._hits[i], self._success[i] = m.x, m.f, m.hits, m.success
        self.closest: Minimum | None = None
        self.repeats = 0  # re-finds of the closest end point (see pinik.kernels.mlsl.repeats_after)
        self.local_count = 0
        self.success_count = 0
        self.solutions = int(self._success[: self.count].sum())

    @property
    def x(self) -> np.ndarray:
        """The minima's points (count, d), a view."""
        return self._x[: self.count]

    @property
    def minima(self) -> list[Minimum]:
        """The minima in the order they were found (copies)."""
        n = self.count
        xs, fs = self._x[:n].copy(), self._f[:n].tolist()
        hits, ok = self._hits[:n].tolist(), self._success[:n].tolist()
        return [Minimum(xs[i], fs[i], ok[i], hits[i], self._info[i]) for i in range(n)]

    def best_first(self) -> list[Minimum]:
        """The minima sorted by objective, best first (a stable sort, as the compiled search)."""
        minima = self.minima
        return [minima[i] for i in np.argsort(self._f[: self.count], kind="stable").tolist()]

    def _reserve(self, more: int) -> None:
        need = self.count + more
        if need <= self._x.shape[0]:
            return
        cap = max(need, 2 * self._x.shape[0])
        for name in ("_x", "_f", "_hits", "_success", "_parent"):
            old = getattr(self, name)
            fill = -1 if name == "_parent" else 0
            grown = np.full((cap, *old.shape[1:]), fill, dtype=old.dtype)
            grown[: self.count] = old[: self.count]
            setattr(self, name, grown)

    def parent(self, i: int) -> int:
        """The minimum a walk came from to minimum i, or −1."""
        return int(self._parent[i])

    def absorb(self, runs: LocalRuns, parent: int = -1) -> float:
        """Merge a batch of local searches; returns the best objective among new minima.

        New minima remember ``parent``, the minimum a walk came from (−1: none).
        """
        k = runs.x.shape[0]
        self.local_count += k
        if k == 0:
            return math.inf
        x = np.ascontiguousarray(runs.x, dtype=float)
        f = np.ascontiguousarray(runs.f, dtype=float)
        ok = np.ascontiguousarray(runs.success, dtype=bool)
        have = self.closest is not None
        current = self.closest.f if self.closest is not None else math.inf
        self.repeats = count_repeats(f, current, have, self.repeats, self.stall_tolerance)
        j = first_lowest(f, current, have)
        if j >= 0:
            info = None if runs.info is None else runs.info[j]
            self.closest = Minimum(x[j].copy(), float(f[j]), bool(ok[j]), info=info)
        self._reserve(k)
        what = np.empty(k, dtype=np.int64)
        where = np.empty(k, dtype=np.int64)
        before = self.count
        self.count = merge_minima(
            x,
            f,
            ok,
            self._x,
            self._f,
            self._hits,
            before,
            self.distinct,
            self.near,
            self.box.periodic,
            what,
            where,
        )
        self.success_count += int(ok.sum())
        self.solutions += self.count - before
        if parent >= 0:
            self.walk_successes += int(ok.sum())
            self.walk_minima += self.count - before
        self._success[before : self.count] = True
        self._parent[before : self.count] = parent
        self._info.extend([None] * (self.count - before))
        for i in np.flatnonzero(what >= MERGE_MOVED).tolist():
            self._info[where[i]] = None if runs.info is None else runs.info[i]
        new = what == MERGE_NEW
        return float(f[new].min()) if new.any() else math.inf

    def done(self, options: SearchOptions) -> str | None:
        """The reason to stop now, if any (first solution, enough minima, Bayes)."""
        if options.first_only and self.solutions:
            return "first_solution"
        max_minima = -1 if options.max_minima is None else options.max_minima
        unseen = 0.0 if options.unseen is None else options.unseen
        code = stop_code(
            self.solutions,
            self.solutions - self.walk_minima,
            self.success_count - self.walk_successes,
            max_minima,
            options.bayes,
            unseen,
        )
        return None if code < 0 else _STOP_REASONS[code]

    def stalled(self, options: SearchOptions) -> bool:
        """No success yet, and the local searches keep ending at the closest minimum."""
        needed = options.stall_repeats or 0
        return stalled(
            self.success_count, self.local_count, self.repeats, options.stall_after, needed
        )


_STOP_REASONS = {2: "max_minima", 3: "bayes"}  # the codes stop_code returns


def _timed_local(
    problem: Problem,
    x0: np.ndarray,
    first_only: bool,
    found: _Found,
    deadline: float,
    trace: SearchTracer | None = None,
    round_: int = 0,
) -> tuple[float, int]:
    """Local searches from the rows of ``x0`` in slices, until done or ``deadline``.

    Each slice is sized from the time per local search measured so far, to end
    at about half the time left; returns (best new objective, rows run).
    """
    best_new = math.inf
    ran = 0
    per_run = None
    while ran < x0.shape[0]:
        now = time.perf_counter()
        if ran and now >= deadline:
            break
        size = 1 if per_run is None else int(0.5 * (deadline - now) / per_run)
        size = min(max(size, 1), x0.shape[0] - ran)
        runs = problem.local(x0[ran : ran + size], first_only)
        count = runs.x.shape[0]
        best_new = min(best_new, found.absorb(runs))
        if trace is not None:
            trace.local_ends(round_, runs, False)
        ran += size
        per_run = max((time.perf_counter() - now) / max(count, 1), 1e-7)
        if first_only and runs.success.any():
            break
    return best_new, ran


class _Reduced:
    """The reduced sample: the best fraction γ of all kN points drawn so far, best first.

    Points that fall out of it are dropped, so it is kept incrementally from the
    previous reduced sample and each round's new points.
    """

    def __init__(self, dim: int) -> None:
        self.xs = np.empty((0, dim))
        self.fs = np.empty(0)
        self.used = np.empty(0, dtype=bool)  # a local search started there
        self.block = np.empty(0)  # squared distance of what blocked it (see select_seeds)

    def add(self, new_x: np.ndarray, new_f: np.ndarray, keep_fraction: float, total: int) -> None:
        """Merge a round's points and keep the best ``keep_fraction`` of ``total`` points drawn."""
        n_round = new_x.shape[0]
        xs = np.concatenate([self.xs, new_x]) if self.xs.shape[0] else new_x
        fs = np.concatenate([self.fs, new_f]) if self.fs.shape[0] else new_f
        used = np.concatenate([self.used, np.zeros(n_round, dtype=bool)])
        block = np.concatenate([self.block, np.full(n_round, np.inf)])
        keep = min(xs.shape[0], max(1, int(math.ceil(keep_fraction * total))))
        order = np.empty(keep, dtype=np.int64)
        merged_order(self.fs, np.ascontiguousarray(new_f, dtype=float), keep, order)
        self.xs, self.fs, self.used, self.block = xs[order], fs[order], used[order], block[order]

    def seeds(self, radius: float, box: Box, found: _Found, room: int) -> np.ndarray:
        """Start points of this round's local searches (marked used), at most ``room``."""
        seeds = np.empty(min(room, self.xs.shape[0]), dtype=np.int64)
        nseeds = select_seeds(
            self.xs,
            self.used,
            self.block,
            radius,
            box.scale,
            box.periodic,
            found.x,
            found.x.shape[0],
            seeds.shape[0],
            seeds,
        )
        if nseeds == 0 and found.solutions == 0 and not self.used.all():
            # no seed yet: start from the best unused point so the search makes progress
            seeds[0] = int(np.argmin(self.used))
            nseeds = 1
        seeds = seeds[:nseeds]
        self.used[seeds] = True
        return seeds


def _walk(
    problem: Problem,
    found: _Found,
    options: SearchOptions,
    deadline: float | None,
    trace: SearchTracer | None = None,
    round_: int = 0,
) -> None:
    """Walk along the curves of solutions from the minima not walked from yet.

    Each minimum's ``neighbours`` (away from the minimum the walk came from) are
    local search starts; the new minima they find are walked from in turn, in the
    order they were found, until no step finds a new minimum or a budget ends.
    """
    if not found.walking:
        found.walked = found.count
        return
    neighbours = problem.neighbours  # type: ignore[attr-defined]
    step = float(options.walk or 0.0) * options.distinct
    i = found.walked
    while i < found.count and found.local_count < options.max_local:
        if deadline is not None and time.perf_counter() >= deadline:
            break
        p = found.parent(i)
        starts = neighbours(found.x[i].copy(), step, None if p < 0 else found.x[p].copy())
        starts = starts[: options.max_local - found.local_count]
        if len(starts):
            runs = problem.local(starts, False)
            found.absorb(runs, parent=i)
            if trace is not None:
                trace.local_ends(round_, runs, True)
        i += 1
    found.walked = i


def _trace_minima(trace: SearchTracer, round_: int, found: _Found) -> None:
    """Tell ``trace`` the minima after a round and the counts of the stopping rule."""
    w = found.solutions - found.walk_minima
    trace.minima(round_, found.x, found.solutions, w, found.success_count - found.walk_successes)


def _deadline(start: float, options: SearchOptions, deadline: float | None) -> float | None:
    """The earlier of ``deadline`` and the end of ``options.time_limit``."""
    if options.time_limit is None:
        return deadline
    limit = start + options.time_limit
    return limit if deadline is None else min(deadline, limit)


def _stop_reason(
    found: _Found, options: SearchOptions, nseeds: int, best_new: float, late: bool
) -> str | None:
    """Why to stop after a round, if at all."""
    reason = found.done(options)
    if (
        reason is None
        and options.stop_value is not None
        and nseeds
        and found.solutions
        and best_new > options.stop_value
    ):
        return "stop_value"
    if reason is None and found.stalled(options):
        return "closest_converged"
    if reason is None and late:
        return "time_limit"
    return reason


def _run_hints(
    problem: Problem,
    box: Box,
    hints: np.ndarray | None,
    found: _Found,
    options: SearchOptions,
    trace: SearchTracer | None,
) -> str | None:
    """Local searches from the hints before the first round; why to stop already, if at all."""
    if hints is None or not len(hints):
        return None
    starts = np.asarray(hints, dtype=float).reshape(-1, box.dim)
    first = problem.local(starts, options.first_only)
    found.absorb(first)
    if trace is not None:
        trace.local_ends(0, first, False)
        _trace_minima(trace, 0, found)
    return found.done(options)


def _sample_round(
    problem: Problem,
    box: Box,
    stream: Stream,
    n_round: int,
    round_: int,
    sample: _Reduced,
    found: _Found,
    options: SearchOptions,
    trace: SearchTracer | None,
) -> np.ndarray:
    """Sample a round's points, merge them into the reduced sample, and choose the seeds.

    Returns:
        The rows of ``sample`` to start local searches from (at most the local
        searches left in the budget).
    """
    room = options.max_local - found.local_count
    new_x = box.sample(stream, n_round)
    total = round_ * n_round
    new_f = problem.objective(new_x, found.x)
    sample.add(new_x, new_f, options.keep_fraction, total)
    radius = critical_distance(total, box.dim, options.sigma)
    seeds = sample.seeds(radius, box, found, room)
    if trace is not None:
        trace.samples(round_, new_x, new_f)
        trace.reduced(round_, sample.xs, sample.fs)
        trace.seeds(round_, sample.xs[seeds])
    return seeds


def _local_round(
    problem: Problem,
    sample: _Reduced,
    seeds: np.ndarray,
    found: _Found,
    options: SearchOptions,
    deadline: float | None,
    trace: SearchTracer | None,
    round_: int,
) -> tuple[float, int]:
    """A round's local searches from the seeds, merged into the minima.

    With a deadline they run in slices sized to the time left, and the seeds
    not reached are free again for later rounds.

    Returns:
        The lowest objective of the round's new minima (∞: none) and how many
        seeds were searched from.
    """
    if deadline is not None:
        best_new, ran = _timed_local(
            problem, sample.xs[seeds], options.first_only, found, deadline, trace, round_
        )
        sample.used[seeds[ran:]] = False
        return best_new, ran
    if not seeds.size:
        return math.inf, 0
    runs = problem.local(sample.xs[seeds], options.first_only)
    best_new = found.absorb(runs)
    if trace is not None:
        trace.local_ends(round_, runs, False)
    return best_new, int(seeds.size)


def minimize(
    problem: Problem,
    box: Box,
    stream: Stream,
    options: SearchOptions = SearchOptions(),
    *,
    known: list[Minimum] | None = None,
    hints: np.ndarray | None = None,
    on_round: Callable[[int, list[Minimum]], None] | None = None,
    deadline: float | None = None,
    should_stop: Callable[[], str | None] | None = None,
    trace: SearchTracer | None = None,
) -> SearchResult:
    """Find the minima of ``problem`` in ``box`` by multi-level single linkage.

    Args:
        problem: the batched objective and local search.
        box: where to search.
        stream: the random numbers (the search is deterministic given the
            stream's seed, unless a time limit cuts it short).
        options: budgets and parameters.
        known: minima found earlier (e.g. in another box) to merge with and repel from.
        hints: points (k, d) to start local searches from before the first round,
            e.g. a configuration the answer should preferably be near.
        on_round: called after every round with the round number and the minima so far.
        deadline: a ``time.perf_counter()`` time to stop at, besides
            ``options.time_limit`` (the earlier of the two counts). With either, a
            round's local searches run in slices sized to the time left, so the
            search ends within about one local search of it.
        should_stop: called after every round; a reason it returns ends the search
            (a problem that knows it has nothing left to find says so this way).
        trace: a :class:`SearchTracer` told what each round did (samples, reduced
            sample, seeds, local ends, minima); None (default) costs nothing and
            the result is the same with or without one.

    Returns:
        A :class:`SearchResult` with the minima sorted by objective, best first.
    """
    start = time.perf_counter()
    deadline = _deadline(start, options, deadline)
    n_round = options.samples_per_round or default_samples(box.dim, options.first_only)
    walking = bool(options.walk) and options.max_minima is None and not options.first_only
    curves = walking and getattr(problem, "curves", False)
    found = _Found(box, options.distinct, known, curves, options.stall_tolerance)
    sample = _Reduced(box.dim)
    reason = _run_hints(problem, box, hints, found, options, trace)
    rounds = 0
    while reason is None and rounds < options.max_rounds:
        rounds += 1
        room = options.max_local - found.local_count
        if room <= 0:
            reason = "max_local"
            break
        seeds = _sample_round(problem, box, stream, n_round, rounds, sample, found, options, trace)
        best_new, ran = _local_round(
            problem, sample, seeds, found, options, deadline, trace, rounds
        )
        if not options.first_only:
            _walk(problem, found, options, deadline, trace, rounds)
        if trace is not None:
            _trace_minima(trace, rounds, found)
        late = deadline is not None and (ran < seeds.size or time.perf_counter() >= deadline)
        if on_round is not None:
            on_round(rounds, found.minima)
        reason = _stop_reason(found, options, seeds.size, best_new, late)
        if reason is None and should_stop is not None:
            reason = should_stop()
    return SearchResult(
        minima=found.best_first(),
        rounds=rounds,
        samples=rounds * n_round,
        local_searches=found.local_count,
        successes=found.success_count,
        stop_reason=reason or "max_rounds",
        elapsed=time.perf_counter() - start,
        closest=found.closest,
    )
