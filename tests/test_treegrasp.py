"""Grasping with the arm: arm and hand joints solved as one tree against the fingertip goals.

Answers are re-checked independently: fingertips by plain Pinocchio FK on the
joined model, collisions by ``grasp_check`` (coal on the hand's URDF shapes).
"""

import itertools
import time

import numpy as np
import pinocchio as pin
import pytest
from grasp_check import assert_valid_grasp

import pinik
from pinik.apps.rig import attach_hand
from pinik.apps.transport import transport
from pinik.apps.treegrasp import arm_hand_tree, grasp_with_arm
from pinik.collision.shapes import Cylinder


@pytest.fixture(scope="module")
def rig():
    return attach_hand(pinik.load_robot("paper_arm"), pinik.load_hand("human_hand"))


def test_the_tree_keeps_every_arm_and_finger_joint(rig):
    tree = arm_hand_tree(rig)
    assert tree.dof == rig.arm.dof + rig.hand.model.nv
    assert tree.tips == (rig.hand.thumb, *rig.hand.fingers)
    assert arm_hand_tree(rig) is tree  # kept


@pytest.mark.parametrize("side", [(0, 1, 0), (1, 0, 0), (-1, 0, 0)])
def test_grasp_with_arm_puts_every_fingertip_on_its_goal(rig, side):
    obj = Cylinder(pin.SE3(np.eye(3), np.array([0.4, 0.3, 0.15])), radius=0.03, length=0.12)
    found = grasp_with_arm(rig, obj, side, seed=0)
    g = found.grasp
    assert g.reached and g.collision_free
    assert_valid_grasp(rig.hand, g, obj, tolerance=1e-3)
    # the arm really puts the hand there: plain FK of the joined model
    q = rig.configuration(found.q_arm, g.q)
    data = rig.model.createData()
    pin.framesForwardKinematics(rig.model, data, q)
    for tip, goal in zip(g.tips, g.goals):
        assert np.linalg.norm(data.oMf[rig.model.getFrameId(tip)].translation - goal) <= 1e-3
    arm = rig.arm
    assert np.all(found.q_arm >= arm.model.lowerPositionLimit - 1e-12)
    assert np.all(found.q_arm <= arm.model.upperPositionLimit + 1e-12)


def test_goals_beyond_the_arm_and_finger_are_refused_at_once(rig):
    far = Cylinder(pin.SE3(np.eye(3), np.array([3.0, 0.0, 0.2])), radius=0.03, length=0.12)
    assert grasp_with_arm(rig, far, (0, 1, 0)) is None


def test_transport_grasps_with_the_arm_where_two_stages_find_no_arm_solution(rig):
    centre = np.array([1.8, 0.0, 0.3])  # the virtual shut grasp's wrist is out of reach here
    points = np.array([centre, centre + [0, 0, 0.02], centre + [0, 0, 0.04]])
    obj = Cylinder(pin.SE3.Identity(), radius=0.03, length=0.12)
    two_stage = transport(rig, obj, points, with_arm=False, seed=0)
    assert not two_stage.ok and two_stage.failed == "arm"
    res = transport(rig, obj, points, seed=0)
    assert res.ok and res.with_arm and res.path.reached.all()
    assert_valid_grasp(rig.hand, res.grasp, res.obj, tolerance=1e-3)
    # the arm's first carried configuration holds the hand where the grasp says
    wrist = rig.wrist(res.path.q[0])
    assert np.allclose(wrist.homogeneous, res.grasp.wrist.homogeneous, atol=1e-5)


def test_grasp_with_arm_does_not_depend_on_the_clock(rig, monkeypatch):
    # the searches end after a number of local searches, not a time: a clock running a
    # second per reading (a very busy machine, as the searches see it) gives the same grasp
    obj = Cylinder(pin.SE3(np.eye(3), np.array([0.4, 0.3, 0.15])), radius=0.03, length=0.12)
    here = grasp_with_arm(rig, obj, (-1, 0, 0), seed=0)
    readings = itertools.count()
    monkeypatch.setattr(time, "perf_counter", lambda: float(next(readings)))
    slow = grasp_with_arm(rig, obj, (-1, 0, 0), seed=0)
    monkeypatch.undo()
    assert next(readings) > 10  # the clock was read, and ran on
    assert slow.grasp.reached and slow.grasp.collision_free
    assert np.array_equal(slow.q_arm, here.q_arm) and np.array_equal(slow.grasp.q, here.grasp.q)
    assert_valid_grasp(rig.hand, slow.grasp, obj, tolerance=1e-3)


def test_grasp_with_arm_checks_its_budgets(rig):
    obj = Cylinder(pin.SE3(np.eye(3), np.array([0.4, 0.3, 0.15])), radius=0.03, length=0.12)
    with pytest.raises(pinik.InvalidArgumentError, match="max_local"):
        grasp_with_arm(rig, obj, max_local=0)
    with pytest.raises(pinik.InvalidArgumentError, match="time_limit"):
        grasp_with_arm(rig, obj, time_limit=-1.0)
