"""Targets: validation, residuals, Jacobians by finite differences, objectives and the repulsion."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import robot

import pinik
from pinik import kernels as K
from pinik.core.kinds import OrientationMetric
from pinik.ik.targets import objective, repulsion


def _targets_for(r, rng):
    M = r.fk(r.random_configuration(rng))
    axis = rng.normal(size=3)
    body = rng.normal(size=3)
    return [
        pinik.Target.position(M.translation + rng.normal(scale=0.05, size=3)),
        pinik.Target.pose(M.translation + 0.02, pin.exp3(rng.normal(size=3)) @ M.rotation),
        pinik.Target.upright(M.translation, axis=axis, body_axis=body),
    ]


@pytest.mark.parametrize("name, tip", [("ur5", "tool0"), ("kinova", None), ("paper_arm", None)])
def test_residual_jacobians_by_finite_differences(name, tip):
    r = robot(name, tip)
    rng = np.random.default_rng(11)
    for _ in range(5):
        for target in _targets_for(r, rng):
            theta = rng.uniform(r.lower, r.upper)
            q = r.q_from_theta(theta)
            J = target.jacobian(r, q, weight=0.7)
            h = 1e-6
            fd = np.column_stack(
                [
                    (
                        target.residual(r, r.q_from_theta(theta + h * e), 0.7)
                        - target.residual(r, r.q_from_theta(theta - h * e), 0.7)
                    )
                    / (2 * h)
                    for e in np.eye(r.dof)
                ]
            )
            assert np.allclose(J, fd, atol=2e-6), target.kind
            # the compiled residual and Jacobian agree with the Pinocchio reference
            e = np.empty(6)
            Jr = np.empty((6, r.dof))
            m, perr, oerr = K.residual_and_jacobian(
                theta, r.chain.links, r.chain.axes, target.goal, 0.7, e, Jr
            )
            assert m == target.rows
            assert np.allclose(e[:m], target.residual(r, q, 0.7), atol=1e-12)
            assert np.allclose(Jr[:m], J, atol=1e-10)
            assert (perr, oerr) == pytest.approx(target.errors(r, q), abs=1e-10)


def test_residual_vanishes_at_fk(ur5):
    rng = np.random.default_rng(2)
    q = ur5.random_configuration(rng)
    M = ur5.fk(q)
    for target in (
        pinik.Target.pose(M),
        pinik.Target.position(M.translation),
        pinik.Target.upright(M.translation, axis=M.rotation[:, 2]),
    ):
        assert np.allclose(target.residual(ur5, q), 0, atol=1e-12)
        assert target.errors(ur5, q) == pytest.approx((0, 0), abs=1e-7)


def test_upright_ignores_rotation_about_the_axis(ur5):
    q = ur5.neutral()
    q[5] = 0.3
    M = ur5.fk(q)
    target = pinik.Target.upright(M.translation, axis=M.rotation[:, 2])
    q2 = q.copy()
    q2[5] = 1.7  # wrist 3 turns about the tool z axis
    assert target.errors(ur5, q2) == pytest.approx((0, 0), abs=1e-9)
    tilted = q.copy()
    tilted[4] += 0.2
    assert target.errors(ur5, tilted)[1] == pytest.approx(0.2, abs=1e-9)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: pinik.Target.position([0, np.nan, 0]), "NaN"),
        (lambda: pinik.Target.position([0, 1]), "shape"),
        (lambda: pinik.Target.position("abc"), "3 numbers"),
        (lambda: pinik.Target.pose([0, 0, 0], np.ones((3, 3))), "not a rotation"),
        (lambda: pinik.Target.pose([0, 0, 0], -np.eye(3)), "not a rotation"),
        (lambda: pinik.Target.pose([0, 0, 0], np.eye(2)), "shape"),
        (lambda: pinik.Target.pose([0, 0, 0]), "needs a rotation"),
        (lambda: pinik.Target.upright([0, 0, 0], axis=[0, 0, 0]), "non-zero"),
        (lambda: pinik.Target.position([np.inf, 0, 0]), "infinite"),
    ],
)
def test_invalid_targets(make, match):
    with pytest.raises(pinik.InvalidTargetError, match=match):
        make()


def test_repulsion_is_the_papers_eq2(ur5):
    known = np.zeros((1, 6))
    u, gamma = 0.2, 1.0 / 3.0
    # one joint off by 0.01 rad: every joint is below u/M = 0.0333, each adds γ|e_j − u/M|
    theta = np.array([0.01, 0, 0, 0, 0, 0])
    expected = gamma * ((u / 6 - 0.01) + 5 * (u / 6))
    assert repulsion(ur5, theta, known, gamma, u) == pytest.approx(expected)
    # farther than u in joint space: no penalty
    assert repulsion(ur5, np.full(6, 0.1), known, gamma, u) == 0.0
    # periodic joints: 2π − 0.01 is 0.01 away
    theta2 = np.array([2 * np.pi - 0.01, 0, 0, 0, 0, 0])
    assert repulsion(ur5, theta2, known, gamma, u) == pytest.approx(expected)


def test_compiled_objective_matches_reference(ur5):
    rng = np.random.default_rng(9)
    thetas = rng.uniform(ur5.lower, ur5.upper, size=(40, 6))
    known = thetas[:3] + rng.normal(scale=0.005, size=(3, 6))
    thetas[5] = known[0] + 0.004
    for metric in OrientationMetric:
        settings = pinik.Settings(metric=metric)
        from pinik.ik.local import ChainProblem

        for target in _targets_for(ur5, rng):
            problem = ChainProblem(ur5, target, settings)
            got = problem.objective(thetas, known)
            ref = [
                objective(
                    ur5,
                    target,
                    ur5.q_from_theta(t),
                    alpha=settings.alpha,
                    metric=metric,
                    known=known,
                    gamma=settings.gamma,
                    u=settings.distinct,
                )
                for t in thetas
            ]
            assert np.allclose(got, ref, atol=1e-10)


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def test_euler_metric_is_zyx_distance(ur5):
    """Hand-computed Z-Y-X angles: the UR5's tool0 at neutral is Rz(π)·Rx(π/2)."""
    q = ur5.neutral()
    assert np.allclose(ur5.fk(q).rotation, _rz(np.pi) @ _rx(np.pi / 2), atol=1e-9)
    q[0] = 0.3  # the shoulder turns the tool about the base z: yaw π + 0.3 ≡ −π + 0.3
    target_R = _rz(np.pi - 0.1) @ _ry(0.05) @ _rx(np.pi / 2 + 0.02)
    target = pinik.Target.pose(ur5.fk(q).translation, target_R)
    # yaw differs by 0.4 only modulo 2π, pitch by −0.05, roll by −0.02
    expected = np.sqrt(0.4**2 + 0.05**2 + 0.02**2)
    assert target.orientation_term(ur5, q, OrientationMetric.EULER_ZYX) == pytest.approx(expected)
    # a turn about the tool z by 0.1: geodesic distance 0.1
    M = ur5.fk(ur5.neutral())
    turned = pinik.Target.pose(M.translation, M.rotation @ _rz(0.1))
    assert turned.orientation_term(ur5, ur5.neutral()) == pytest.approx(0.1)
    # Rz(π)·Rx(π/2)·Rz(0.1) = Rz(π)·Ry(−0.1)·Rx(π/2): the tool z turn is a pitch here
    assert turned.orientation_term(
        ur5, ur5.neutral(), OrientationMetric.EULER_ZYX
    ) == pytest.approx(0.1)


def test_compiled_repulsion_equals_eq2(ur5):
    """The search's own repulsion kernel (it drops a known point once it is u away) gives
    Eq. 2 of the reference, for known points inside, near and beyond u."""
    from pinik import kernels
    from pinik.ik.local import kernel_options
    from pinik.ik.settings import resolve_settings

    rng = np.random.default_rng(3)
    target = pinik.Target.position([0.3, 0.2, 0.4])
    k = kernels.kernel(ur5.chain, target.goal, kernel_options(resolve_settings(None)))
    gamma, u = 1.0 / 3.0, 0.2
    x = rng.uniform(ur5.lower, ur5.upper, size=(40, ur5.dof))
    for scale in (0.02, 0.07, 0.12):  # known points about 0.05–0.3 rad away: both sides of u
        known = x[rng.integers(0, 40, size=5)] + rng.normal(scale=scale, size=(5, ur5.dof))
        repelled = kernels.objective(k, x, known, gamma, u)
        plain = kernels.objective(k, x, np.empty((0, ur5.dof)), gamma, u)
        expected = [repulsion(ur5, t, known, gamma, u) for t in x]
        assert np.allclose(repelled - plain, expected, rtol=1e-12, atol=1e-12)
        assert any(e > 0 for e in expected) and any(e == 0 for e in expected)
