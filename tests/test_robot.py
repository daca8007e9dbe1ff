from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers import prismatic_urdf, robot

import pinik
from pinik.core.resources import shipped_names
from pinik.model.loading import example_robot_names


def test_panda_with_hand_tip_has_seven_joints(panda):
    assert panda.dof == 7 and panda.nq == 7
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert panda.tip == "panda_hand"


def test_default_tip_is_deepest_frame_of_longest_chain(ur5):
    assert robot("ur5").tip == "tool0"
    assert robot("paper_arm").tip == "tool"


def test_tree_gives_one_arm():
    baxter = robot("baxter")
    assert baxter.dof == 8  # seven arm joints and the gripper finger on its path
    side = baxter.joint_names[0].split("_")[0]
    assert all(
        name.startswith(side) or name.startswith(side[0] + "_") for name in baxter.joint_names
    )


def test_base_frame_locks_upstream_joints_and_expresses_targets_in_it():
    full = robot("panda", "panda_hand")
    sub = pinik.load_robot("panda", tip="panda_hand", base="panda_link2")
    assert sub.joint_names == tuple(f"panda_joint{i}" for i in range(3, 8))
    # FK of the sub-chain equals the full chain's link2→hand transform at the same joint values
    q_full = full.neutral()
    q_full[2:] = [0.3, -1.2, 0.4, 1.5, -0.7]
    pin.framesForwardKinematics(full.model, full.data, q_full)
    expected = (
        full.data.oMf[full.model.getFrameId("panda_link2")].inverse() * full.data.oMf[full.tip_id]
    )
    assert np.allclose(sub.fk(q_full[2:]).homogeneous, expected.homogeneous, atol=1e-12)


def test_base_must_be_upstream_of_tip():
    with pytest.raises(pinik.PinikError, match="not on the path"):
        pinik.load_robot("baxter", tip="left_hand_link", base="right_upper_shoulder")


def test_free_flyer_loader_gives_fixed_base():
    talos = pinik.load_robot("talos", tip="gripper_left_base_link")
    assert talos.model.joints[1].shortname() != "JointModelFreeFlyer"
    assert talos.dof == 9  # torso 2 + arm 7
    # FK against plain Pinocchio on the full model (free flyer at the origin, the other
    # joints at neutral), built here from example-robot-data without pinik
    import example_robot_data

    full = example_robot_data.load("talos").model
    data = full.createData()
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = talos.random_configuration(rng)
        q_full = pin.neutral(full)
        for j, name in enumerate(talos.joint_names):
            q_full[full.joints[full.getJointId(name)].idx_q] = q[talos.model.joints[j + 1].idx_q]
        pin.framesForwardKinematics(full, data, q_full)
        expected = data.oMf[full.getFrameId("gripper_left_base_link")]
        assert np.allclose(talos.fk(q).homogeneous, expected.homogeneous, atol=1e-12)


def test_continuous_joints_have_two_entries_and_one_turn(kinova):
    assert kinova.nq == kinova.dof + int(kinova.continuous.sum())
    assert kinova.continuous.sum() == 3
    assert np.allclose(kinova.lower[kinova.continuous], -np.pi)
    assert np.allclose(kinova.upper[kinova.continuous], np.pi)
    assert kinova.periodic[kinova.continuous].all()


def test_theta_q_round_trip(kinova, rprr):
    rng = np.random.default_rng(3)
    for r in (kinova, rprr):
        theta = rng.uniform(r.lower, r.upper, size=(5, r.dof))
        q = r.q_from_theta(theta)
        assert q.shape == (5, r.nq)
        assert np.allclose(r.theta_from_q(q), theta)
        for qi in q:  # a valid Pinocchio configuration: normalised cos/sin pairs
            assert np.allclose(pin.normalize(r.model, qi), qi)


def test_prismatic_and_continuous_urdf_text(rprr):
    assert rprr.name == "URDF text"
    assert rprr.dof == 4 and rprr.nq == 5
    assert not rprr.periodic[1] and rprr.upper[1] == pytest.approx(0.4)
    assert rprr.continuous[3] and not rprr.continuous[:3].any()


def test_urdf_file_path(tmp_path):
    path = tmp_path / "rprr.urdf"
    path.write_text(prismatic_urdf())
    r = pinik.load_robot(path)
    assert r.dof == 4 and r.name == str(path)


def test_paper_arm_is_the_papers_arm(paper_arm):
    assert paper_arm.dof == 6
    assert np.allclose(paper_arm.lower, 0.0) and np.allclose(paper_arm.upper, 2 * np.pi)
    assert paper_arm.periodic.all()
    # 300 mm between consecutive joint origins, consecutive axes perpendicular
    chain = paper_arm.chain
    assert np.allclose(np.linalg.norm(chain.links[1:, 9:], axis=1), 0.3)
    rng = np.random.default_rng(0)
    q = rng.uniform(0, 2 * np.pi, 6)
    pin.forwardKinematics(paper_arm.model, paper_arm.data, q)
    axes = [paper_arm.data.oMi[j].rotation[:, 2] for j in range(1, 7)]
    for a, b in zip(axes, axes[1:]):
        assert abs(a @ b) < 1e-12


def test_paper_arm_generator_is_up_to_date():
    import runpy

    script = Path(__file__).resolve().parent.parent / "scripts" / "make_paper_arm.py"
    gen = runpy.run_path(str(script))
    assert gen["main"](["--check"]) == 0


def test_unknown_robot_lists_names():
    with pytest.raises(pinik.UnknownRobotError) as err:
        pinik.load_robot("ur55")
    assert "ur5" in str(err.value) and "paper_arm" in str(err.value)
    assert "paper_arm" in shipped_names() and "ur5" in example_robot_names()


def test_frame_not_found_lists_frames():
    with pytest.raises(pinik.FrameNotFoundError) as err:
        pinik.load_robot("ur5", tip="tool7")
    assert "tool0" in str(err.value) and "tool7" in str(err.value)


@pytest.mark.parametrize(
    "source, reason",
    [
        (
            "<robot name='x'><link name='a'/><joint name='j' type='revolute'></joint></robot>",
            "URDF text",
        ),
        ("<robot name='x'><link", "URDF text"),
    ],
)
def test_invalid_urdf(source, reason):
    with pytest.raises(pinik.InvalidURDFError, match=reason):
        pinik.load_robot(source)


def test_fk_matches_pinocchio(ur5):
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = ur5.random_configuration(rng)
        data = ur5.model.createData()
        pin.framesForwardKinematics(ur5.model, data, q)
        assert np.allclose(ur5.fk(q).homogeneous, data.oMf[ur5.tip_id].homogeneous, atol=1e-14)


def test_bad_configuration_shape(ur5):
    with pytest.raises(pinik.InvalidArgumentError, match="shape"):
        ur5.fk(np.zeros(5))
    with pytest.raises(pinik.InvalidArgumentError, match="NaN"):
        ur5.fk(np.full(6, np.nan))


def test_distance_is_periodic(ur5):
    a = np.zeros(6)
    b = np.zeros(6)
    b[0] = 2 * np.pi - 0.1
    assert ur5.distance(a, b) == pytest.approx(0.1)
