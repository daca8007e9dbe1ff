"""pinik against oracles that share none of its code: analytic inverse kinematics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import linear_sum_assignment

import pinik


def _wrap(d: np.ndarray) -> np.ndarray:
    """Joint differences folded into [-π, π)."""
    return np.mod(d + np.pi, 2 * np.pi) - np.pi


def _dedupe(solutions: list[np.ndarray], u: float) -> list[np.ndarray]:
    """Near-singular twins closer than u (modulo 2π) counted as one."""
    kept: list[np.ndarray] = []
    for s in solutions:
        if all(np.linalg.norm(_wrap(s - k)) >= u for k in kept):
            kept.append(s)
    return kept


def test_ur5_all_solutions_are_the_analytic_set(ur5):
    """Full recall and no extras against ur-analytic-ik on 36 poses (6 near-singular)."""
    ur_analytic_ik = pytest.importorskip("ur_analytic_ik")
    turn = pin.SE3(pin.utils.rotate("z", np.pi), np.zeros(3))  # its base: base_link turned by Rz(π)
    u = pinik.PRESETS["precise"].distinct
    rng = np.random.default_rng(2024)
    configurations = [ur5.random_configuration(rng) for _ in range(30)]
    for k in range(6):  # elbow almost straight: near-singular twins 0.074 apart, one solution
        q = ur5.random_configuration(rng)
        q[2] = 0.03 if k % 2 else -0.03
        configurations.append(q)
    counts = []
    for i, q in enumerate(configurations):
        M = ur5.fk(q)
        analytic = ur_analytic_ik.ur5.inverse_kinematics((turn * M).homogeneous)
        truth = [np.asarray(s) for s in analytic]
        assert truth
        for s in truth:  # the oracle agrees with Pinocchio's FK
            F = ur5.fk(ur5.q_from_theta(s))
            assert np.linalg.norm(F.translation - M.translation) < 1e-6
            assert np.linalg.norm(pin.log3(F.rotation.T @ M.rotation)) < 1e-6
        res = pinik.solve(ur5, pinik.Target.pose(M), all_solutions=True, seed=i)
        found = [ur5.theta_from_q(s.q) for s in res.solutions]
        for sol in res.solutions:  # every returned solution holds by Pinocchio's FK
            F = ur5.fk(sol.q)
            assert np.linalg.norm(F.translation - M.translation) < 1e-5
            assert np.linalg.norm(pin.log3(F.rotation.T @ M.rotation)) < 1e-5
        # no extras: each found solution is an analytic one (modulo 2π), and none twice
        D = np.array([[np.linalg.norm(_wrap(t - f)) for f in found] for t in truth])
        assert D.min(axis=0).max() < 1e-4, f"pose {i}: a solution outside the analytic set"
        twins = [np.linalg.norm(_wrap(a - b)) for k, a in enumerate(found) for b in found[:k]]
        assert not twins or min(twins) > 1e-3, f"pose {i}: one solution returned twice"
        # full recall: every analytic solution (twins closer than u as one) was found
        distinct = _dedupe(truth, u)
        Dd = np.array([[np.linalg.norm(_wrap(t - f)) for f in found] for t in distinct])
        rows, cols = linear_sum_assignment(Dd)
        assert len(rows) == len(distinct) and np.all(Dd[rows, cols] < u), f"pose {i}: missed"
        assert len(found) == len(distinct), f"pose {i}: twins closer than u returned twice"
        counts.append(len(distinct))
    assert sum(c == 8 for c in counts[:30]) >= 20  # mostly generic poses with all eight branches
    assert all(c < 8 for c in counts[30:])  # the twins were merged in the count


def test_critical_distance_ball_holds_its_share_of_the_cube():
    """r_k is the radius of a ball of volume σ·log(kN)/(kN) (hand-written ball volumes)."""
    from pinik.search.minimize import critical_distance

    volume = {1: lambda r: 2 * r, 2: lambda r: np.pi * r**2, 3: lambda r: 4 / 3 * np.pi * r**3}
    for k in (10, 100, 5000):
        for sigma in (1.0, 4.0):
            share = sigma * np.log(k) / k
            for d, ball in volume.items():
                assert ball(critical_distance(k, d, sigma)) == pytest.approx(share, rel=1e-12)
    # 6 dimensions: V = π³ r⁶ / 6
    r6 = critical_distance(1000, 6, 2.0)
    assert np.pi**3 * r6**6 / 6 == pytest.approx(2.0 * np.log(1000) / 1000, rel=1e-12)
    assert critical_distance(1, 3, 1.0) == np.inf


def test_bayes_estimate_hand_values():
    """W = w(n − 1)/(n − w − 2), worked by hand; no estimate while n ≤ w + 2."""
    from pinik.search.minimize import bayes_estimate

    assert bayes_estimate(2, 20) == pytest.approx(2.375)  # 2·19/16
    assert bayes_estimate(5, 30) == pytest.approx(145 / 23)
    assert bayes_estimate(1, 4) == pytest.approx(3.0)  # 1·3/1
    assert bayes_estimate(3, 5) == np.inf and bayes_estimate(3, 4) == np.inf
    assert bayes_estimate(4, 10**6) == pytest.approx(4.0, rel=1e-5)  # → w with many searches


def test_compiled_repulsion_is_eq2_by_hand(ur5):
    """The compiled objective's repulsion, worked by hand: gated by the whole distance < u."""
    from pinik.ik.local import ChainProblem

    settings = pinik.Settings()
    u, gamma = settings.distinct, settings.gamma
    known = np.array([[0.4, -1.1, 1.3, -0.9, 1.2, 0.5]])
    target = pinik.Target.position(ur5.fk(ur5.q_from_theta(known[0])).translation)
    problem = ChainProblem(ur5, target, settings)
    offsets = np.zeros((3, 6))
    offsets[0, 0] = 0.01  # every joint below u/M: each adds γ|e_j − u/M|
    offsets[1, 0] = 1.5 * u  # beyond u as a whole: none, though five joints are at 0
    offsets[2, :] = 0.9 * u / np.sqrt(6)  # within u, but no joint below u/M = u/6: none
    thetas = known + offsets
    extra = problem.objective(thetas, known) - problem.objective(thetas, np.empty((0, 6)))
    expected = [gamma * ((u / 6 - 0.01) + 5 * u / 6), 0.0, 0.0]
    assert np.allclose(extra, expected, atol=1e-12)
