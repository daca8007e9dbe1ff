"""The global search on problems that are not robots, and its pieces."""

import math

import numpy as np
import pytest
import scipy.optimize

import pinik
from pinik.search import (
    Box,
    LocalRuns,
    SearchOptions,
    Stream,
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
    # the Bayesian estimate is below w + 1/2 when it stops
    assert result.estimated_minima < 4.5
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
    from pinik.search import distinct_rows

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
