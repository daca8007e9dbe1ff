"""Search boxes hold: a tunnel box narrower than a turn never wraps, and solve(box=) stays inside.

Every answer is re-read from its configuration vector q (a continuous joint's
angle from its (cos, sin) pair) and compared with the box's bounds directly.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import prismatic_urdf

import pinik
from pinik.core.box import Box
from pinik.path.tunnel import tunnel_box


@pytest.fixture(scope="module")
def arm() -> pinik.Robot:
    """The R P R R arm: its last joint (about x, the tool off its axis) is continuous."""
    return pinik.load_robot(prismatic_urdf())


def _angles_from_q(robot: pinik.Robot, q: np.ndarray) -> np.ndarray:
    """Each joint's coordinate read from q by hand: a continuous joint's from (cos, sin)."""
    out = []
    for j in robot.model.joints[1:]:
        if j.nq == 2:
            out.append(np.arctan2(q[j.idx_q + 1], q[j.idx_q]))
        else:
            out.append(q[j.idx_q])
    return np.array(out)


def _inside(robot: pinik.Robot, box: Box, q: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Per joint: is q's coordinate in the box (a continuous one on the arc lower → upper)?"""
    x = _angles_from_q(robot, q)
    arc = np.mod(x - box.lower + tol, 2 * np.pi) <= box.upper - box.lower + 2 * tol
    plain = (x >= box.lower - tol) & (x <= box.upper + tol)
    return np.where(robot.continuous, arc | box.periodic, plain)


@pytest.mark.parametrize("half", [0.1, 1.0, 3.0, np.pi - 1e-9])
def test_a_tunnel_box_narrower_than_a_turn_is_not_periodic(arm, half):
    theta = np.array([0.3, 0.2, 0.5, 3.0])
    box, whole = tunnel_box(arm, theta, np.full(arm.dof, half))
    cont = arm.continuous
    assert cont.any() and not box.periodic.any() and not whole
    # the continuous joint's box is [θ − l, θ + l] itself, never cut nor wrapped
    assert np.allclose(box.lower[cont], theta[cont] - half)
    assert np.allclose(box.upper[cont], theta[cont] + half)
    # the bounded joints are cut at their limits
    assert np.all(box.lower[~cont] >= arm.lower[~cont]) and np.all(
        box.upper[~cont] <= arm.upper[~cont]
    )


def test_a_tunnel_box_of_a_whole_turn_is_periodic(arm):
    theta = np.array([0.3, 0.2, 0.5, 3.0])
    box, whole = tunnel_box(arm, theta, np.full(arm.dof, np.pi))
    assert np.array_equal(box.periodic, arm.continuous)
    assert whole  # and the bounded joints span their limits


@pytest.mark.parametrize("seed", range(6))
def test_solve_keeps_every_joint_inside_its_box(arm, seed):
    # a position target leaves the continuous joint free: it has answers all round the
    # turn, and the box (across ±π, where a wrong wrap shows) must keep only its arc
    rng = np.random.default_rng(seed)
    theta = np.array(
        [rng.uniform(-2, 2), rng.uniform(0.05, 0.35), rng.uniform(-1.5, 1.5), rng.uniform(2.6, 3.6)]
    )
    q_goal = arm.q_from_theta(theta)
    data = arm.model.createData()
    pin.framesForwardKinematics(arm.model, data, q_goal)
    target = pinik.Target.position(data.oMf[arm.model.getFrameId(arm.tip)].translation)
    box, _ = tunnel_box(arm, theta, np.array([0.3, 0.1, 0.3, 0.5]))
    assert not box.periodic.any()
    res = pinik.solve(arm, target, box=box, max_solutions=5, seed=seed)
    assert res.reached  # the goal configuration itself is in the box
    for s in res.solutions:
        assert _inside(arm, box, s.q).all(), (_angles_from_q(arm, s.q), box)


def test_solve_with_a_box_off_the_answer_stays_inside_and_says_so(arm):
    # the box holds no answer of this pose target: solve must not leave it to find one
    theta = np.array([0.3, 0.2, 0.5, 3.0])
    q_goal = arm.q_from_theta(theta)
    target = pinik.Target.pose(arm.fk(q_goal))
    lower = theta + np.array([-0.2, -0.05, -0.2, 1.0])  # the continuous joint 1 rad off
    box = Box(lower, lower + np.array([0.4, 0.1, 0.4, 0.5]), np.zeros(4, bool), theta)
    res = pinik.solve(arm, target, box=box, max_solutions=3, seed=0)
    assert not res.reached
    assert _inside(arm, box, res.best.q).all()
