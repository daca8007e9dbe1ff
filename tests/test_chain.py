"""The compiled kernels against Pinocchio: FK, Jacobians, SO(3) maps, residuals."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import robot

from pinik import kernels as K
from pinik.ik import local

ROBOTS = [
    ("ur5", "tool0"),
    ("panda", "panda_hand"),
    ("kinova", None),
    ("talos_arm", None),
    ("paper_arm", None),
    ("baxter", None),
]


def _random_theta(r, rng, n):
    return rng.uniform(r.lower, r.upper, size=(n, r.dof))


@pytest.mark.parametrize("name, tip", ROBOTS)
def test_fk_and_jacobian_match_pinocchio(name, tip):
    r = robot(name, tip)
    rng = np.random.default_rng(7)
    thetas = _random_theta(r, rng, 25)
    Rs, ps = np.empty((25, 3, 3)), np.empty((25, 3))
    K.fk_batch(thetas, r.chain.links, r.chain.axes, Rs, ps)
    for theta, R, p in zip(thetas, Rs, ps):
        q = r.q_from_theta(theta)
        M = r.fk(q)
        assert np.allclose(R, M.rotation, atol=1e-12) and np.allclose(p, M.translation, atol=1e-12)
        J = np.empty((6, r.dof))
        K.tip_jacobian(theta, r.chain.links, r.chain.axes, J)
        assert np.allclose(J, r.jacobian(q), atol=1e-12)


def test_fk_with_base_frame(rprr):
    import pinik

    r = pinik.load_robot("panda", tip="panda_hand", base="panda_link3")
    rng = np.random.default_rng(2)
    for theta in _random_theta(r, rng, 10):
        R, p = np.empty((1, 3, 3)), np.empty((1, 3))
        K.fk_batch(theta[None], r.chain.links, r.chain.axes, R, p)
        M = r.fk(r.q_from_theta(theta))
        assert np.allclose(R[0], M.rotation, atol=1e-12) and np.allclose(
            p[0], M.translation, atol=1e-12
        )


def test_prismatic_and_continuous_kernel(rprr):
    rng = np.random.default_rng(4)
    for theta in _random_theta(rprr, rng, 10):
        R, p = np.empty((1, 3, 3)), np.empty((1, 3))
        K.fk_batch(theta[None], rprr.chain.links, rprr.chain.axes, R, p)
        q = rprr.q_from_theta(theta)
        assert np.allclose(p[0], rprr.fk(q).translation, atol=1e-12)
        J = np.empty((6, rprr.dof))
        K.tip_jacobian(theta, rprr.chain.links, rprr.chain.axes, J)
        assert np.allclose(J, rprr.jacobian(q), atol=1e-12)


def _rotations(rng, n):
    out = [pin.exp3(rng.normal(size=3)) for _ in range(n)]
    # near identity and near a half turn, where log3 needs care
    for angle in (0.0, 1e-9, 1e-6, np.pi - 1e-9, np.pi - 1e-5, np.pi - 1e-3, np.pi):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        out.append(pin.exp3(angle * axis))
    return out


def test_log3_matches_pinocchio():
    rng = np.random.default_rng(0)
    out = np.empty(3)
    for R in _rotations(rng, 200):
        theta = K.kinematics.log3(R, out)
        ref = pin.log3(R)
        assert theta == pytest.approx(np.linalg.norm(ref), abs=1e-9)
        # at exactly π both ±axis are valid logs
        if np.linalg.norm(ref) < np.pi - 1e-6:
            assert np.allclose(out, ref, atol=1e-8)
        assert np.allclose(pin.exp3(out), R, atol=1e-8)


def test_left_jacobian_inverse_by_finite_differences():
    rng = np.random.default_rng(1)
    out = np.empty((3, 3))
    for R in _rotations(rng, 50):
        w = pin.log3(R)
        if np.linalg.norm(w) > np.pi - 1e-2:  # finite differences would cross the cut at π
            continue
        K.kinematics.jlog_left_inverse(w, out)
        h = 1e-7
        fd = np.column_stack(
            [
                (pin.log3(pin.exp3(h * e) @ R) - pin.log3(pin.exp3(-h * e) @ R)) / (2 * h)
                for e in np.eye(3)
            ]
        )
        assert np.allclose(out, fd, atol=1e-5)
        assert np.allclose(out, pin.Jlog3(R).T, atol=1e-9)


def test_lm_reaches_fk_targets_and_stays_in_box(panda):
    import pinik

    rng = np.random.default_rng(5)
    settings = pinik.Settings()
    opts = local.kernel_options(settings)
    ok = 0
    for _ in range(30):
        goal_theta = rng.uniform(panda.lower, panda.upper)
        target = pinik.Target.pose(panda.fk(panda.q_from_theta(goal_theta)))
        x = rng.uniform(panda.lower, panda.upper, size=(20, panda.dof))
        k = K.kernel(panda.chain, target.goal, opts)
        ends = K.local_searches(k, x, True)
        x, perr, ran = ends.x, ends.position_error, ends.x.shape[0]
        status = ends.converged
        assert np.all(x[:ran] >= panda.lower - 1e-12) and np.all(x[:ran] <= panda.upper + 1e-12)
        if status[ran - 1]:
            ok += 1
            p, o = target.errors(panda, panda.q_from_theta(x[ran - 1]))
            assert p <= settings.tolerance and o <= settings.orientation_tolerance
            assert p == pytest.approx(perr[ran - 1], abs=1e-12)
    assert ok >= 28
