"""Hands: loading, digits, palm joints, fingertips and the hand's own caches."""

import numpy as np
import pinocchio as pin
import pytest
from grasp_check import hand

import pinik
from pinik.hands.hand import load_hand


def test_human_hand_structure():
    h = hand("human_hand")
    assert h.nq == 20 and h.thumb == "thumb_tip"
    assert h.fingers == ("index_tip", "middle_tip", "ring_tip", "little_tip")
    assert [h.model.names[j] for j in h.palm_joints] == ["palm_arch"]
    assert len(h.digits["thumb_tip"].own) == 3
    assert all(len(h.digits[f].own) == 4 for f in h.fingers)
    assert hand("paper_hand").nq == 16


def test_allegro_hand_structure():
    h = hand("allegro")
    assert h.thumb == "link_15.0_tip" and len(h.fingers) == 3 and h.nq == 16
    assert h.palm_joints == ()  # the fingers branch at the palm


def test_load_hand_errors_name_the_frames():
    with pytest.raises(pinik.InvalidHandError, match="link_15.0_tip"):
        load_hand("allegro_right_hand")  # no tip is called thumb: the message lists the tips
    with pytest.raises(pinik.InvalidHandError, match="both as the thumb and as a finger"):
        load_hand("human_hand", thumb="thumb_tip", fingers=["thumb_tip", "index_tip"])
    with pytest.raises(pinik.InvalidHandError, match="fixed to the hand's root"):
        load_hand("human_hand", wrist="index_tip")
    with pytest.raises(pinik.FrameNotFoundError, match="thumb_tip"):
        load_hand("human_hand", thumb="thumbtip")
    with pytest.raises(pinik.UnknownRobotError):
        load_hand("no_such_hand")


def test_fingertips_are_pinocchio_frames_moved_by_the_wrist():
    h = hand("human_hand")
    rng = np.random.default_rng(0)
    q = rng.uniform(h.lower, h.upper)
    wrist = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
    model = h.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    expected = [wrist.act(data.oMf[model.getFrameId(t)].translation) for t in h.tips]
    assert np.allclose(h.fingertips(q, wrist), expected, atol=1e-12)
    with pytest.raises(pinik.InvalidArgumentError, match="shape"):
        h.fingertips(np.zeros(3))


def test_digit_robots_reach_the_same_tips():
    h = hand("human_hand")
    rng = np.random.default_rng(1)
    q = rng.uniform(h.lower, h.upper)
    h.fingertips(q)
    for tip in h.tips:
        robot = h.digit_robot(tip)
        assert robot is h.digit_robot(tip)  # built once
        idx = [h.model.joints[h.model.getJointId(n)].idx_q for n in robot.joint_names]
        base = h.data.oMf[h.model.getFrameId(h.digits[tip].base)]
        local = robot.fk(robot.q_from_theta(q[idx])).translation
        assert np.allclose(base.act(local), h.data.oMf[h.model.getFrameId(tip)].translation)


def test_collision_checker_and_source_are_declared():
    h = hand("human_hand")
    assert h.collisions is h.collisions
    assert h.source is not None and h.source.label == h.name
