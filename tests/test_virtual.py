"""The virtual finger and the virtual shut chain (paper §III-C)."""

import numpy as np
import pytest
from grasp_check import hand

from pinik.hands.virtual import aim_direction, mean_rotation, virtual_chain


@pytest.mark.parametrize("name", ["human_hand", "paper_hand", "allegro"])
def test_virtual_chain_matches_the_real_thumb(name):
    """The hand at the chain's wrist, with the chain's thumb joints: its thumb tip on the root."""
    h = hand(name)
    chain = virtual_chain(h)
    rng = np.random.default_rng(0)
    goal = np.array([0.1, -0.2, 0.3])
    for _ in range(10):
        theta = rng.uniform(chain.robot.lower, chain.robot.upper)
        q = chain.hand_configuration(h, theta)
        wrist = chain.wrist(theta, goal)
        assert np.allclose(h.fingertips(q, wrist)[0], goal, atol=1e-12)


def test_virtual_chain_is_built_once_per_hand():
    h = hand("human_hand")
    assert virtual_chain(h) is virtual_chain(h)


def test_virtual_finger_is_the_mean_finger():
    """Every finger at the same joint values: the virtual fingertip is the real ones' mean."""
    h = hand("human_hand")
    chain = virtual_chain(h)
    rng = np.random.default_rng(1)
    for _ in range(10):
        theta = rng.uniform(chain.robot.lower, chain.robot.upper)
        q = chain.hand_configuration(h, theta)
        flex = theta[-3:]
        for f in h.fingers:
            own = h.digits[f].own
            q[h.model.joints[own[0]].idx_q] = 0.0  # abduction: folded at zero in the virtual finger
            for j, v in zip(own[1:], flex):
                q[h.model.joints[j].idx_q] = v
        wrist = chain.wrist(theta, np.zeros(3))
        virtual_tip = chain.robot.fk(chain.robot.q_from_theta(theta)).translation
        assert np.allclose(h.fingertips(q, wrist)[1:].mean(axis=0), virtual_tip, atol=1e-12)


def test_orientation_stick_is_fixed_in_the_palm():
    """The stick, carried by the virtual fingertip, keeps its direction in the palm as it flexes."""
    h = hand("human_hand")
    chain = virtual_chain(h)
    rng = np.random.default_rng(2)
    theta = rng.uniform(chain.robot.lower, chain.robot.upper)
    directions = []
    for flex in (0.0, 0.5, 1.0):
        theta[-3:] = np.clip(flex, chain.robot.lower[-3:], chain.robot.upper[-3:])
        tip = chain.robot.fk(chain.robot.q_from_theta(theta))
        wrist = chain.wrist(theta, np.zeros(3))
        directions.append(wrist.rotation.T @ tip.rotation @ chain.stick)
    assert np.allclose(directions, directions[0], atol=1e-9)
    assert np.linalg.norm(chain.stick) == pytest.approx(1.0)


def test_aim_stick_points_to_the_last_finger_side():
    goals = np.array([[0.0, 0.03, 0.0], [0.0, 0.01, 0.01], [0.0, -0.01, 0.0], [0.0, -0.03, 0.02]])
    aim = aim_direction(goals, offsets=np.array([-0.03, -0.01, 0.01, 0.03]))
    assert aim @ [0, -1, 0] > 0.95


def test_mean_rotation_of_equal_rotations_is_that_rotation():
    import pinocchio as pin

    R = pin.exp3(np.array([0.3, -0.2, 0.5]))
    assert np.allclose(mean_rotation([R, R, R]), R, atol=1e-12)
