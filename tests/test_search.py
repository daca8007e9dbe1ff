"""The global search on problems that are not robots, and its pieces."""

import math

import numpy as np
import pytest
import scipy.optimize

import pinik
from pinik.core.box import Box
from pinik.core.stream import Stream
from pinik.search.minimize import (
    LocalRuns,
    SearchOptions,
    bayes_estimate,
    critical_distance,
    minimize,
)


class Himmelblau:
    """(x² + y − 11)² + (x + y² − 7)²: four minima of value 0 in [-5, 5]²."""

    minima = np.array(
        [[3.0, 2.0], [-2.805118, 3.131312], [-3.779310, -3.283186], [3.584428, -1.848127]]
    )

    def __init__(self):
        self.local_calls = 0

    @staticmethod
    def f(x):
        x = np.atleast_2d(x)
        return (x[:, 0] ** 2 + x[:, 1] - 11) ** 2 + (x[:, 0] + x[:, 1] ** 2 - 7) ** 2

    def objective(self, x, known):
        return self.f(x)

    def local(self, x0, first_only):
        xs, fs, ok = [], [], []
        for start in x0:
            self.local_calls += 1
            res = scipy.optimize.minimize(lambda v: self.f(v)[0], start, method="BFGS", tol=1e-12)
            xs.append(res.x)
            fs.append(float(res.fun))
            ok.append(res.fun < 1e-10)
            if first_only and ok[-1]:
                break
        return LocalRuns(np.array(xs), np.array(fs), np.array(ok))


BOX = Box(np.array([-5.0, -5.0]), np.array([5.0, 5.0]), np.array([False, False]), np.zeros(2))


def test_finds_all_four_minima_and_stops_by_bayes():
    problem = Himmelblau()
    result = minimize(problem, BOX, Stream(0), SearchOptions(distinct=0.1))
    assert result.stop_reason == "bayes"
    found = np.array([m.x for m in result.solutions])
    assert len(found) == 4
    for m in Himmelblau.minima:
        assert np.min(np.linalg.norm(found - m, axis=1)) < 1e-5
    # a Bayesian rule holds when it stops: the estimate is below w + 1/2, or the expected
    # volume of unseen regions of attraction below SearchOptions.unseen
    n = result.successes
    assert result.estimated_minima < 4.5 or 4 * 5 / (n * (n - 1)) < SearchOptions().unseen
    # clustering: far fewer local searches than reduced points
    assert problem.local_calls == result.local_searches < result.samples * 0.1


def test_same_seed_same_result_other_seed_other_path():
    a = minimize(Himmelblau(), BOX, Stream(5), SearchOptions(distinct=0.1))
    b = minimize(Himmelblau(), BOX, Stream(5), SearchOptions(distinct=0.1))
    c = minimize(Himmelblau(), BOX, Stream(6), SearchOptions(distinct=0.1))
    assert [m.x.tolist() for m in a.minima] == [m.x.tolist() for m in b.minima]
    assert a.local_searches == b.local_searches
    assert (a.local_searches, a.rounds) != (c.local_searches, c.rounds) or not np.allclose(
        a.closest.x, c.closest.x
    )


def test_first_only_stops_at_first_success_and_budgets_hold():
    r = minimize(Himmelblau(), BOX, Stream(1), SearchOptions(first_only=True))
    assert r.stop_reason == "first_solution" and len(r.solutions) == 1
    r = minimize(Himmelblau(), BOX, Stream(1), SearchOptions(max_rounds=3, bayes=False))
    assert r.rounds == 3 and r.stop_reason == "max_rounds"
    r = minimize(Himmelblau(), BOX, Stream(1), SearchOptions(max_local=2, bayes=False))
    assert r.local_searches <= 2 + 40  # at most one round's seeds past the limit
    assert r.stop_reason == "max_local"


class Periodic:
    """sin²(x) + sin²(y) on one turn: minima at (0|π, 0|π), i.e. four, modulo 2π."""

    def objective(self, x, known):
        return np.sin(x[:, 0]) ** 2 + np.sin(x[:, 1]) ** 2

    def local(self, x0, first_only):
        # Newton on each coordinate: the minima of sin² are the multiples of π
        x = np.round(x0 / np.pi) * np.pi + 1e-13
        return LocalRuns(x, self.objective(x, None), np.ones(len(x), bool))


def test_periodic_coordinates_merge_modulo_two_pi():
    box = Box(
        np.array([-np.pi, -np.pi]), np.array([np.pi, np.pi]), np.array([True, True]), np.zeros(2)
    )
    result = minimize(Periodic(), box, Stream(3), SearchOptions(distinct=0.1))
    wrapped = {
        tuple(np.round(np.mod(m.x, 2 * np.pi) / np.pi).astype(int) % 2) for m in result.solutions
    }
    assert wrapped == {(0, 0), (0, 1), (1, 0), (1, 1)} and len(result.solutions) == 4


def test_bayes_estimate_and_critical_distance():
    assert bayes_estimate(3, 4) == math.inf
    assert bayes_estimate(2, 20) == pytest.approx(2 * 19 / 16)
    r = [critical_distance(n, 6, 1.0) for n in (100, 1000, 10000)]
    assert r[0] > r[1] > r[2] > 0  # shrinks as samples accumulate (values: test_oracles.py)


def test_stream_is_reproducible_and_uniform():
    low, span = np.array([0.0, -1.0]), np.array([1.0, 2.0])
    a = Stream(42).uniform(low, span, 20000)
    b = Stream(42).uniform(low, span, 20000)
    assert np.array_equal(a, b)
    assert np.all(a >= low) and np.all(a < low + span)
    assert np.allclose(a.mean(axis=0), low + span / 2, atol=0.02)
    assert not np.array_equal(Stream(43).uniform(low, span, 5), a[:5])
    with pytest.raises(pinik.InvalidArgumentError):
        Stream("seed")


def test_distinct_rows_keeps_rows_at_least_distinct_apart_modulo_two_pi():
    from pinik.search.minimize import distinct_rows

    xs = np.array(
        [
            [0.0, 0.0],
            [0.1, 0.0],  # 0.1 from the first: merged
            [0.25, 0.0],  # 0.25 from the first: kept
            [2 * np.pi - 0.05, 0.0],  # 0.05 from the first the short way round: merged
            [0.0, 2 * np.pi - 0.05],  # the second coordinate is not periodic: kept
            [1.0, 1.0],
        ]
    )
    periodic = np.array([True, False])
    assert distinct_rows(xs, periodic, 0.2, 10).tolist() == [0, 2, 4, 5]
    assert distinct_rows(xs, periodic, 0.2, 2).tolist() == [0, 2]
    assert distinct_rows(xs, np.array([False, False]), 0.2, 10).tolist() == [0, 2, 3, 4, 5]


def _wrapped_distance(a, b, periodic):
    d = np.asarray(a, float) - np.asarray(b, float)
    d[..., periodic] = np.mod(d[..., periodic] + np.pi, 2 * np.pi) - np.pi
    return np.linalg.norm(d, axis=-1)


def test_merge_minima_is_the_plain_sequential_merge_modulo_two_pi():
    """The compiled merge against a plain Python loop: hits, new minima, refinements, rows."""
    from pinik.kernels.mlsl import MERGE_FAILED, MERGE_HIT, MERGE_MOVED, MERGE_NEW, REFINE
    from pinik.search.minimize import merge_minima

    rng = np.random.default_rng(0)
    periodic = np.array([True, False, True])
    distinct = 0.3
    # end points clustered around a few centres, some across the ±π seam of the periodic axes
    centres = np.array([[np.pi - 0.01, 0.0, 0.0], [0.5, 1.0, -np.pi + 0.02], [-1.0, -1.0, 1.0]])
    x = centres[rng.integers(0, 3, 300)] + rng.normal(0, 0.08, (300, 3))
    x[:, periodic] = np.mod(x[:, periodic] + np.pi, 2 * np.pi) - np.pi
    f = rng.uniform(0, 1, 300)
    ok = rng.uniform(size=300) < 0.8
    cap = 301
    mx, mf, hits = np.empty((cap, 3)), np.empty(cap), np.zeros(cap, dtype=np.int64)
    what, where = np.empty(300, dtype=np.int64), np.empty(300, dtype=np.int64)
    near = REFINE * distinct  # as in a search that walks along curves
    count = merge_minima(x, f, ok, mx, mf, hits, 0, distinct, near, periodic, what, where)
    # the reference: nearest minimum closer than distinct takes a hit (and the place if better
    # and nearly the same point), otherwise a new minimum
    ref_x, ref_f, ref_hits, ref_what, ref_where = [], [], [], [], []
    for k in range(300):
        if not ok[k]:
            ref_what.append(MERGE_FAILED)
            ref_where.append(-1)
            continue
        if ref_x:
            dist = _wrapped_distance(np.array(ref_x), x[k], periodic)
            j = int(np.argmin(dist))
            if dist[j] < distinct:
                ref_hits[j] += 1
                moved = f[k] < ref_f[j] and dist[j] < near
                if moved:
                    ref_x[j], ref_f[j] = x[k], f[k]
                ref_what.append(MERGE_MOVED if moved else MERGE_HIT)
                ref_where.append(j)
                continue
        ref_x.append(x[k])
        ref_f.append(f[k])
        ref_hits.append(1)
        ref_what.append(MERGE_NEW)
        ref_where.append(len(ref_x) - 1)
    assert count == len(ref_x) > 3  # the clusters are wider than distinct: several minima each
    assert np.allclose(mx[:count], ref_x, atol=0, rtol=0) and mf[:count].tolist() == ref_f
    assert hits[:count].tolist() == ref_hits and hits[:count].sum() == ok.sum()
    assert what.tolist() == ref_what and where.tolist() == ref_where
    # minima stay at least distinct apart (modulo 2π): a merged point never moves far
    for i in range(count):
        assert np.all(_wrapped_distance(mx[:i], mx[i], periodic) >= distinct)


def test_merged_order_is_a_stable_sort_of_sorted_and_new_values():
    from pinik.search.minimize import merged_order

    rng = np.random.default_rng(1)
    for trial in range(50):
        old = np.sort(rng.integers(0, 6, rng.integers(0, 12)).astype(float))
        new = rng.integers(0, 6, rng.integers(1, 9)).astype(float)
        if trial % 5 == 0:
            new[0] = np.nan  # NaN sorts last, as in numpy
        if trial % 7 == 0 and old.size:
            old[-1] = np.nan
        keep = int(rng.integers(1, old.size + new.size + 1))
        order = np.empty(keep, dtype=np.int64)
        merged_order(old, new, keep, order)
        expect = np.argsort(np.concatenate([old, new]), kind="stable")[:keep]
        assert order.tolist() == expect.tolist()


def test_unseen_volume_rule_stops_sooner_than_the_estimate():
    """w(w + 1)/(n(n − 1)) < ε needs about w/√ε successes; W < w + 1/2 about 2w² + 3w + 2."""
    from pinik.search.minimize import stop_code, unseen_volume

    assert unseen_volume(8, 80) == pytest.approx(72 / 6320)
    assert unseen_volume(3, 1) == 1.0

    def first_stop(w, unseen):
        return next(n for n in range(1, 10**5) if stop_code(w, w, n, -1, True, unseen) >= 0)

    for w in (1, 4, 8, 30):
        bayes_only = first_stop(w, 0.0)
        assert bayes_only == 2 * w * w + 3 * w + 3  # the first n with W < w + 1/2
        # the first n with n(n − 1) > w(w + 1)/ε, about (w + 1/2)/√ε
        unseen_only = next(n for n in range(2, 10**5) if n * (n - 1) > w * (w + 1) / 0.015)
        assert abs(unseen_only - (w + 0.5) / math.sqrt(0.015)) < 1.5
        assert first_stop(w, 0.015) == min(bayes_only, unseen_only)
    assert first_stop(30, 0.015) < 300 < first_stop(30, 0.0)
    # no Bayesian stop without successes, max_minima counts all minima, bayes=False turns both off
    assert stop_code(0, 0, 50, -1, True, 0.5) == -1
    assert stop_code(5, 1, 2, 5, True, 0.0) == 2
    assert stop_code(5, 5, 10**4, -1, False, 0.5) == -1


class Circle:
    """(‖x‖² − 1)²: a circle of minima of value 0; its tangent gives the walk's neighbours."""

    curves = True

    def objective(self, x, known):
        return (np.sum(x * x, axis=1) - 1.0) ** 2

    def local(self, x0, first_only):
        x = x0 / np.linalg.norm(x0, axis=1, keepdims=True)  # the nearest point of the circle
        return LocalRuns(x, self.objective(x, None), np.ones(len(x), bool))

    def neighbours(self, x, step, away):
        t = np.array([-x[1], x[0]]) / np.linalg.norm(x)
        starts = np.array([x + step * t, x - step * t])
        if away is not None:
            starts = starts[[np.argmax(np.linalg.norm(starts - away, axis=1))]]
        return starts


def test_walks_cover_a_curve_of_minima_without_gaps():
    box = Box(np.array([-2.0, -2.0]), np.array([2.0, 2.0]), np.array([False, False]), np.zeros(2))
    u = 0.1
    walked = minimize(Circle(), box, Stream(4), SearchOptions(distinct=u))
    plain = minimize(Circle(), box, Stream(4), SearchOptions(distinct=u, walk=None))
    for result in (walked, plain):
        assert np.allclose([np.linalg.norm(m.x) for m in result.solutions], 1.0)
    x = np.array([m.x for m in walked.solutions])
    for i in range(len(x)):  # distinct apart: a walk's minima do not move when merged into
        assert np.all(np.linalg.norm(x[:i] - x[i], axis=1) >= u)
    angles = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    circle = np.column_stack([np.cos(angles), np.sin(angles)])
    gaps = [np.min(np.linalg.norm(x - p, axis=1)) for p in circle]
    # every point of the circle is near a minimum: within half a step (walk·distinct) along a
    # walk, within half of step + distinct where a walk ends at a minimum found before
    walk = SearchOptions().walk
    assert max(gaps) < 0.5 * (walk + 1) * u
    assert np.mean(np.array(gaps) < u) > 0.99
    assert len(x) <= 2 * np.pi / u  # ... with minima about walk·distinct apart
    # the walk counts as one region: the search stops after few random local searches
    assert walked.stop_reason == "bayes"
    assert walked.local_searches < plain.local_searches or plain.stop_reason != "bayes"
