"""The chain's joint records, checked against Pinocchio's own joint models and kinematics.

:func:`pinik.model.joints.joint_records` reads one record per joint; the robot's joint box
and its maps between search coordinates ``theta`` and Pinocchio's ``q`` are derived from
them. Here the records are held to Pinocchio's joint indices, ``q_from_theta`` to
``pinocchio.integrate`` from the neutral configuration, and a planar base's (x, y, yaw) to
the placement Pinocchio's forward kinematics gives the link it carries.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import planar_urdf, prismatic_urdf

import pinik
from pinik.model.joints import joint_records
from pinik.model.urdfgen import on_planar_base

FIXED_BASE = {
    "ur5": lambda: pinik.load_robot("ur5"),
    "panda": lambda: pinik.load_robot("panda"),
    "continuous": lambda: pinik.load_robot(planar_urdf(kind="continuous")),
    "prismatic": lambda: pinik.load_robot(prismatic_urdf()),
    "mimic": lambda: pinik.load_robot("panda", tip="panda_rightfinger"),
}


@pytest.fixture(scope="module")
def mobile() -> pinik.Robot:
    ur5 = pinik.load_robot("ur5")
    text = on_planar_base(ur5.urdf_path.read_text(), height=0.1)
    return pinik.load_robot(text, tip="tool0", base_box=((-1.0, -2.0), (1.0, 2.0)))


@pytest.mark.parametrize("name", sorted(FIXED_BASE))
def test_records_cover_every_degree_of_freedom_once(name):
    robot = FIXED_BASE[name]()
    model = robot.model
    records = joint_records(model)
    moving = [j for j in range(1, model.njoints) if model.joints[j].nv]
    assert [r.index for r in records] == moving  # mimic joints (nv = 0) have none
    columns = []
    for r in records:
        joint = model.joints[r.index]
        assert (r.name, r.idx_q, r.idx_v) == (model.names[r.index], joint.idx_q, joint.idx_v)
        size = len(r.coordinates)
        assert size == joint.nv == len(r.lower) == len(r.upper) == len(r.periodic)
        columns += range(r.idx_v, r.idx_v + size)
    assert columns == list(range(model.nv))
    assert robot.joint_names == tuple(n for r in records for n in r.coordinates)


@pytest.mark.parametrize("name", sorted(FIXED_BASE))
def test_q_from_theta_is_pinocchio_integrate_from_neutral(name):
    # every joint but a planar one: theta is the tangent vector from the neutral q
    robot = FIXED_BASE[name]()
    rng = np.random.default_rng(3)
    for _ in range(20):
        theta = rng.uniform(robot.lower, robot.upper)
        expected = pin.integrate(robot.model, pin.neutral(robot.model), theta)
        assert np.allclose(robot.q_from_theta(theta), expected, atol=1e-12)
        assert np.allclose(robot.theta_from_q(expected), theta, atol=1e-12)


@pytest.mark.parametrize("name", sorted(FIXED_BASE))
def test_joint_box_is_the_urdf_limits(name):
    robot = FIXED_BASE[name]()
    model = robot.model
    for r in joint_records(model):
        k = model.joints[r.index].idx_q
        lo, hi = float(model.lowerPositionLimit[k]), float(model.upperPositionLimit[k])
        if model.joints[r.index].nq == 2:  # continuous: one turn, periodic
            assert (r.kind, r.lower, r.upper, r.periodic) == (
                "continuous",
                (-np.pi,),
                (np.pi,),
                (True,),
            )
            continue
        assert (r.lower, r.upper) == ((lo,), (hi,))
        assert r.periodic == ((r.kind == "revolute" and hi - lo >= 2 * np.pi - 1e-9),)


def test_a_planar_base_is_x_y_and_a_periodic_yaw(mobile):
    (base, *arm) = joint_records(mobile.model)
    assert base.kind == "planar" and all(r.kind == "revolute" for r in arm)
    assert base.coordinates == ("base_planar_x", "base_planar_y", "base_planar_yaw")
    assert (base.lower, base.upper) == ((-1.0, -2.0, -np.pi), (1.0, 2.0, np.pi))
    assert base.periodic == (False, False, True) and base.prismatic == (True, True, False)
    assert mobile.joint_names[:3] == base.coordinates
    assert np.array_equal(mobile.periodic[:3], [False, False, True])
    assert np.array_equal(mobile.prismatic[:3], [True, True, False])


def test_a_planar_base_theta_places_the_link_it_carries(mobile):
    model, data = mobile.model, mobile.model.createData()
    (base, *_) = joint_records(mobile.model)
    child = next(f for f in model.frames if f.parentJoint == base.index and f.type == pin.BODY)
    rng = np.random.default_rng(11)
    for _ in range(10):
        theta = rng.uniform(mobile.lower, mobile.upper)
        x, y, yaw = theta[base.idx_v : base.idx_v + 3]
        pin.framesForwardKinematics(model, data, mobile.q_from_theta(theta))
        placed = data.oMf[model.getFrameId(child.name)]
        expected = model.jointPlacements[base.index] * pin.SE3(
            pin.rpy.rpyToMatrix(0.0, 0.0, yaw), np.array([x, y, 0.0])
        )
        expected = expected * child.placement
        assert np.allclose(placed.homogeneous, expected.homogeneous, atol=1e-12)
        assert np.allclose(mobile.theta_from_q(mobile.q_from_theta(theta)), theta, atol=1e-12)
