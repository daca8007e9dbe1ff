"""Arm + hand as one model, and the grasp-and-transport pipeline end to end."""

import functools

import numpy as np
import pinocchio as pin
import pytest
from grasp_check import assert_valid_grasp

import pinik
from pinik.apps.datasets import load_dataset
from pinik.apps.rig import attach_hand
from pinik.apps.transport import transport


@functools.cache
def rig():
    return attach_hand(pinik.load_robot("paper_arm"), pinik.load_hand("human_hand"))


def test_attached_hand_follows_the_arm_tip():
    r = rig()
    assert r.model.nq == r.arm.nq + r.hand.nq
    rng = np.random.default_rng(0)
    q_arm, q_hand = r.arm.random_configuration(rng), r.hand.neutral() + 0.3
    q = r.configuration(q_arm, np.clip(q_hand, r.hand.lower, r.hand.upper))
    data = r.model.createData()
    pin.framesForwardKinematics(r.model, data, q)
    wrist = r.wrist(q_arm)
    tips = r.hand.fingertips(q[r.arm.nq :], wrist)
    for name, tip in zip(r.hand.tips, tips):
        assert np.allclose(data.oMf[r.model.getFrameId(name)].translation, tip, atol=1e-12)
    assert r.visual_model.ngeoms == r.arm.geometry("visual").ngeoms + r.hand.visual_model.ngeoms


def test_one_task_end_to_end():
    data = load_dataset("I")
    trajectory = data.trajectory(0)
    points = data.in_base_frame(trajectory.points)
    obj = pinik.Cylinder(radius=0.03, length=0.12)
    res = transport(rig(), obj, points, seed=0)
    assert res.ok and res.failed is None
    assert res.grasp.reached and res.grasp.collision_free
    held = pinik.Cylinder(pin.SE3(obj.placement.rotation, points[0]), 0.03, 0.12)
    assert_valid_grasp(rig().hand, res.grasp, held)
    assert res.arm.reached and len(res.arm.solutions) >= 1
    assert res.path.all_reached and res.path.max_joint_step < 0.25
    # the held object follows the trajectory and stays upright (within tolerance)
    for p, M in zip(points, res.object_placements(rig())):
        assert np.linalg.norm(M.translation - p) < 1e-5
        assert M.rotation[:, 2] @ [0, 0, 1] > np.cos(1e-5)
    # the hand keeps its grasp: fingertips stay on the object's surface goals, moved with it
    r = rig()
    first = res.object_placements(r)[0]
    for q_arm, M in zip(res.path.q[::5], res.object_placements(r)[::5]):
        tips = r.hand.fingertips(res.grasp.q, r.wrist(q_arm))
        expected = np.array([(M * first.inverse()).act(gl) for gl in res.grasp.goals])
        assert np.allclose(tips, expected, atol=2e-4)


def test_bad_points_are_rejected():
    with pytest.raises(pinik.PinikError, match="points"):
        transport(rig(), pinik.Cylinder(), np.zeros((3, 2)))
