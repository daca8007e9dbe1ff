"""The IK problem the search sees: compiled objective and local searches against references."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from helpers import robot  # noqa: F401  (fixtures)

import pinik
from pinik.core.box import Box
from pinik.core.stream import Stream
from pinik.ik.local import ChainProblem
from pinik.ik.options import mode_options
from pinik.ik.problems import CLOSEST_REPEATS
from pinik.ik.settings import resolve_settings
from pinik.ik.targets import objective
from pinik.search.minimize import minimize


@pytest.mark.parametrize("distance", [0.05, 0.15, 0.199, 0.201, 0.25, 0.29, 0.31, 0.5])
def test_compiled_objective_matches_the_reference_around_the_repulsion_cut_off(ur5, distance):
    # Eq. 2 counts a known solution only within u = 0.2 rad (Euclidean joint distance):
    # a point 0.29 rad away along one joint is outside, although 0.29 < sqrt(u) (the
    # other joints, 0 apart, would add γ·u/M each, about 0.05 in all)
    settings = resolve_settings("paper")
    rng = np.random.default_rng(3)
    known = rng.uniform(ur5.lower + 0.6, ur5.upper - 0.6)
    target = pinik.Target.pose(ur5.fk(ur5.q_from_theta(known)))
    problem = ChainProblem(ur5, target, settings)
    for joint in range(ur5.dof):
        theta = known.copy()
        theta[joint] += distance
        compiled = problem.objective(theta[None], known[None])[0]
        plain = problem.objective(theta[None], np.empty((0, ur5.dof)))[0]
        reference = objective(
            ur5,
            target,
            ur5.q_from_theta(theta),
            alpha=settings.alpha,
            metric=settings.metric,
            known=known[None],
            gamma=settings.gamma,
            u=settings.distinct,
        )
        assert compiled == pytest.approx(reference, abs=1e-9)
        per_joint = settings.distinct / ur5.dof
        if distance < settings.distinct:
            expected = settings.gamma * ((ur5.dof - 1) * per_joint + max(per_joint - distance, 0))
            assert compiled - plain == pytest.approx(expected, abs=1e-12)
        else:
            assert compiled == plain


class _Recorder:
    """A ChainProblem that remembers the end point of every local search."""

    def __init__(self, problem):
        self.problem = problem
        self.ends = []

    def objective(self, x, known):
        return self.problem.objective(x, known)

    def local(self, x0, first_only):
        runs = self.problem.local(x0, first_only)
        self.ends.extend(zip(runs.x, runs.f))
        return runs


def test_unreachable_best_is_the_closest_of_every_local_end_point(ur5):
    settings = resolve_settings(None).with_(max_local=40)
    target = pinik.Target.position([2.0, 0.5, 0.3])  # far out of reach
    problem = ChainProblem(ur5, target, settings)
    # the whole budget: without the stop on a converged closest minimum
    options = dataclasses.replace(mode_options(settings, True), stall_repeats=None)
    recorder = _Recorder(problem)
    generic = minimize(recorder, problem.box, Stream(11), options)
    assert generic.stop_reason == "max_local" and len(recorder.ends) == 40
    f_ends = np.array([f for _, f in recorder.ends])
    assert len(np.unique(np.round(f_ends, 9))) > 1  # the end points differ: the choice matters
    closest = int(np.argmin(f_ends))
    compiled = problem.first_solution(Stream(11), options)
    assert not compiled.minima and compiled.local_searches == 40
    assert compiled.closest.f == pytest.approx(f_ends[closest], abs=1e-12)
    assert np.allclose(compiled.closest.x, recorder.ends[closest][0], atol=1e-12)
    # solve() knows the target is beyond reach and runs only the short search for the
    # closest configuration: its answer is the closest of that search's end points
    short = dataclasses.replace(options, stall_after=0, stall_repeats=CLOSEST_REPEATS)
    recorder = _Recorder(problem)
    minimize(recorder, problem.box, Stream(11), short)
    f_ends = np.array([f for _, f in recorder.ends])
    res = pinik.solve(ur5, target, seed=11, preset=settings)
    assert res.stats.stop_reason == "beyond_reach" and res.stats.local_searches == len(f_ends)
    assert not res.reached and res.best.cost == pytest.approx(f_ends.min(), abs=1e-12)
    assert res.best.cost <= f_ends.min() + 1e-12


def test_compiled_wrap_is_pythons_float_modulo_bit_for_bit():
    """The periodic difference of the compiled merge and repulsion is (t + π) % 2π − π exactly."""
    from pinik.kernels.curves import wrap

    rng = np.random.default_rng(0)
    edges = [0.0, -0.0, np.pi, -np.pi, 2 * np.pi, -2 * np.pi, 3 * np.pi, 1e300, -1e300]
    edges += [np.nextafter(v, w) for v in (np.pi, -np.pi) for w in (0.0, 10.0, -10.0)]
    values = np.concatenate([edges, rng.uniform(-12, 12, 2000), rng.uniform(-3.2, 3.2, 2000)])
    for t in values.tolist():
        expected = (t + np.pi) % (2 * np.pi) - np.pi
        got = wrap(t)
        assert got == expected and np.signbit(got) == np.signbit(expected), t
    assert np.isnan(wrap(np.nan)) and np.isnan(wrap(np.inf))


def test_the_starts_along_a_redundant_arms_curve_are_tangent_to_it():
    """``neighbours_of`` steps from each Panda solution either way along the curve of
    solutions: each start is ``step`` from its solution, and the pose error there (by
    plain Pinocchio) shrinks with the step's square (a tangent), not with the step."""
    panda = robot("panda", "panda_hand")
    settings = resolve_settings(None)
    rng = np.random.default_rng(5)
    X = rng.uniform(panda.lower + 0.5, panda.upper - 0.5)[None]
    M = panda.fk(panda.q_from_theta(X[0]))
    target = pinik.Target.pose(M)
    problem = ChainProblem(panda, target, settings)

    def errors(step):
        starts = problem.neighbours_of(X, step)
        assert starts.shape == (2, panda.dof)
        assert np.allclose(np.linalg.norm(starts - X[0], axis=1), step)
        assert np.allclose(starts[0] - X[0], X[0] - starts[1])  # either way
        return [
            np.linalg.norm(pin.log6(panda.fk(panda.q_from_theta(s)).actInv(M)).vector)
            for s in starts
        ]

    big, small = errors(0.02), errors(0.01)
    for b, s in zip(big, small):
        assert b / s == pytest.approx(4.0, rel=0.2)
        assert b < 0.02 * 0.1  # far below a step off the curve
    # the direction: the null vector of Pinocchio's tip Jacobian (numpy's SVD)
    q = panda.q_from_theta(X[0])
    data = panda.model.createData()
    J = pin.computeFrameJacobian(panda.model, data, q, panda.tip_id, pin.LOCAL)
    null = np.linalg.svd(J)[2][-1]
    tangent = problem.neighbours_of(X, 0.01)[0] - X[0]
    assert abs(null @ tangent) / 0.01 == pytest.approx(1.0, abs=1e-9)


def test_a_problem_aimed_at_another_target_reaches_that_one(ur5):
    """``aimed_at`` keeps the robot, settings and box and changes only the goal: its local
    searches reach the new target (by plain Pinocchio FK), the first problem's still its own."""
    settings = resolve_settings(None)
    rng = np.random.default_rng(2)
    x1, x2 = (rng.uniform(ur5.lower + 0.3, ur5.upper - 0.3) for _ in range(2))
    box = Box(ur5.lower, ur5.upper, np.zeros(ur5.dof, dtype=bool), np.zeros(ur5.dof))
    M1, M2 = (ur5.fk(ur5.q_from_theta(x)) for x in (x1, x2))
    first = ChainProblem(ur5, pinik.Target.pose(M1), settings, box)
    second = first.aimed_at(pinik.Target.pose(M2))
    assert second.box is first.box
    for problem, x, M in ((first, x1, M1), (second, x2, M2)):
        runs = problem.local((x + 0.05)[None], True)
        assert runs.success[0]
        err = pin.log6(ur5.fk(ur5.q_from_theta(runs.x[0])).actInv(M)).vector
        assert np.linalg.norm(err) < 1e-5
