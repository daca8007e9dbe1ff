"""Loading robots: frame names, malformed and repairable URDFs, mimic joints, other sources.

Every kinematic check is made against a plain Pinocchio model built here, not
against pinik's own ``reached``.
"""

from __future__ import annotations

import pickle
import sys
import warnings

import numpy as np
import pinocchio as pin
import pytest

import pinik
from pinik import kernels as K
from pinik.core.errors import (
    FrameNotOnPathError,
    InvalidURDFError,
    JointLimitError,
    MissingDependencyError,
    NoMovableJointError,
    PinikError,
    PinikWarning,
)

LIMIT = '<limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/>'


def joint(
    name,
    kind,
    parent,
    child,
    xyz="0 0 0.1",
    rpy="0 0 0",
    axis="0 0 1",
    lo=-2,
    hi=2,
    extra="",
    limit=True,
):
    lim = LIMIT.format(lo=lo, hi=hi) if limit and kind != "fixed" else ""
    ax = f'<axis xyz="{axis}"/>' if kind != "fixed" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/>{ax}{lim}{extra}</joint>'
    )


def urdf(links, joints, name="test"):
    head = f'<robot name="{name}">' if name is not None else "<robot>"
    return head + "".join(f'<link name="{n}"/>' for n in links) + "".join(joints) + "</robot>"


def arm_joints():
    return [
        joint("j1", "revolute", "base", "l1", "0 0 0.1", axis="0 0 1", lo=-3, hi=3),
        joint("j2", "revolute", "l1", "l2", "0 0 0.3", "0.2 0 0", "0 1 0"),
        joint("j3", "revolute", "l2", "l3", "0.25 0 0", "0 0.3 0", "0 1 0"),
    ]


ARM_LINKS = ["base", "l1", "l2", "l3"]


def plain_placement(text_or_model, frame, q_by_name):
    """Tip placement from a plain Pinocchio model (mimic=False), joints set by name."""
    model = text_or_model
    if isinstance(text_or_model, str):
        model = pin.buildModelFromXML(text_or_model)
    q = pin.neutral(model)
    for name, value in q_by_name.items():
        q[model.joints[model.getJointId(name)].idx_q] = value
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(frame, pin.FrameType.BODY)]


def values_by_name(robot, q):
    return dict(zip(robot.urdf_joint_names, robot.urdf_q(q)))


def assert_same(a: pin.SE3, b: pin.SE3, tol=1e-9):
    assert np.allclose(a.translation, b.translation, atol=tol)
    assert np.allclose(a.rotation, b.rotation, atol=tol)


# ------------------------------------------------------------- frame names
def same_name_urdf(kind):
    joints = arm_joints() + [joint("hand", kind, "l3", "hand", "0 0 0.15", axis="1 0 0")]
    return urdf(ARM_LINKS + ["hand"], joints)


@pytest.mark.parametrize("kind", ["fixed", "revolute"])
def test_link_and_joint_with_the_same_name_load_and_solve(kind):
    text = same_name_urdf(kind)
    robot = pinik.load_robot(text, tip="hand")
    assert robot.model.frames[robot.tip_id].type == pin.FrameType.BODY
    q = robot.random_configuration(3)
    res = pinik.solve(robot, pinik.Target.pose(robot.fk(q)), seed=0)
    assert res.reached
    goal = plain_placement(text, "hand", values_by_name(robot, q))
    got = plain_placement(text, "hand", values_by_name(robot, res.best.q))
    assert_same(got, goal, 1e-4)
    # the default tip and a base of that name resolve too
    assert pinik.load_robot(text).tip == "hand"


def test_find_frame_prefers_the_link():
    from pinik.model.frames import find_frame

    model = pin.buildModelFromXML(same_name_urdf("fixed"))
    fid = find_frame(model, "hand")
    assert model.frames[fid].type == pin.FrameType.BODY
    with pytest.raises(pinik.FrameNotFoundError, match="nope"):
        find_frame(model, "nope")


# ------------------------------------------------------------ bad URDFs
def test_link_with_two_parent_joints_is_invalid_urdf():
    joints = arm_joints() + [joint("j4", "revolute", "base", "l3")]
    with pytest.raises(InvalidURDFError, match="'l3' is the child of 2 joints"):
        pinik.load_robot(urdf(ARM_LINKS, joints))


def test_malformed_xml_is_invalid_urdf():
    with pytest.raises(InvalidURDFError, match="not well-formed"):
        pinik.load_robot("<robot name='x'><link name='a'></robot>")


def test_missing_mesh_is_an_error_naming_the_source():
    visual = (
        '<visual><geometry><mesh filename="package://nowhere/missing.stl"/></geometry></visual>'
    )
    text = urdf(ARM_LINKS, arm_joints())
    text = text.replace('<link name="l3"/>', f'<link name="l3">{visual}</link>')
    robot = pinik.load_robot(text)
    with pytest.raises(InvalidURDFError, match="URDF text: cannot build visual geometry"):
        robot.geometry("visual")


@pytest.mark.parametrize("kind", ["prismatic", "revolute"])
def test_lower_above_upper_says_so(kind):
    joints = arm_joints()[:2] + [joint("j3", kind, "l2", "l3", lo=0.5, hi=0.1)]
    with pytest.raises(JointLimitError, match="lower limit 0.5 above its upper limit 0.1"):
        pinik.load_robot(urdf(ARM_LINKS, joints))


def test_binary_data_and_junk_are_not_echoed():
    rng = np.random.default_rng(0)
    junk = rng.integers(0, 256, 3800, dtype=np.uint8).tobytes()
    with pytest.raises(InvalidURDFError, match="binary data of 3800 bytes") as info:
        pinik.load_robot(junk)
    assert len(str(info.value)) < 200
    text = "".join(rng.choice(list("abcdefgh/ .,;"), 3800))
    with pytest.raises(InvalidURDFError, match=r"text of 3\d\d\d characters") as info:
        pinik.load_robot(text)
    assert len(str(info.value)) < 200
    with pytest.raises(InvalidURDFError, match="not URDF text"):
        pinik.load_robot("line one\nline two")
    robot = pinik.load_robot(urdf(ARM_LINKS, arm_joints()).encode())  # bytes of URDF text
    assert robot.dof == 3


def test_chain_errors_have_their_own_classes():
    text = urdf(ARM_LINKS + ["side"], arm_joints() + [joint("js", "revolute", "l1", "side")])
    with pytest.raises(FrameNotOnPathError, match="base 'side' is not on the path"):
        pinik.load_robot(text, tip="l3", base="side")
    fixed = urdf(["a", "b"], [joint("f", "fixed", "a", "b")])
    with pytest.raises(NoMovableJointError):
        pinik.load_robot(fixed)
    with pytest.raises(NoMovableJointError, match="no movable joint between"):
        pinik.load_robot(text, tip="l3", base="l3")
    for cls in (FrameNotOnPathError, NoMovableJointError, JointLimitError, MissingDependencyError):
        assert issubclass(cls, PinikError)


# ------------------------------------------------------------- repairs
def _loads_with_warning(text, match, **kw):
    with pytest.warns(PinikWarning, match=match) as record:
        robot = pinik.load_robot(text, **kw)
    assert all("\n" not in str(w.message) for w in record)
    return robot


def _same_kinematics(robot, reference):
    q = robot.random_configuration(1)
    assert_same(robot.fk(q), reference.fk(q), 1e-12)


def test_nameless_robot_loads_with_a_warning():
    good = pinik.load_robot(urdf(ARM_LINKS, arm_joints()))
    robot = _loads_with_warning(urdf(ARM_LINKS, arm_joints(), name=None), "no name")
    _same_kinematics(robot, good)


def test_negative_effort_and_bad_dynamics_load_with_warnings():
    good = pinik.load_robot(urdf(ARM_LINKS, arm_joints()))
    text = urdf(ARM_LINKS, arm_joints()).replace('effort="1"', 'effort="-5"', 1)
    robot = _loads_with_warning(text, "effort limit '-5' set to 5")
    _same_kinematics(robot, good)
    text = urdf(ARM_LINKS, arm_joints()).replace("</joint>", '<dynamics damping="x"/></joint>', 1)
    robot = _loads_with_warning(text, "<dynamics> damping is not a number")
    _same_kinematics(robot, good)


def test_prismatic_without_limits_off_the_chain_warns_on_it_fails():
    joints = arm_joints() + [joint("slide", "prismatic", "l1", "rail", limit=False)]
    text = urdf(ARM_LINKS + ["rail"], joints)
    robot = _loads_with_warning(text, "'slide' has no <limit>", tip="l3")
    assert robot.dof == 3
    with pytest.raises(JointLimitError, match="'slide' is on the chain but has no <limit>"):
        pinik.load_robot(text, tip="rail")


def test_kinematic_faults_are_not_repaired():
    text = urdf(ARM_LINKS, arm_joints()).replace('lower="-3"', 'lower="abc"')
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InvalidURDFError):
            pinik.load_robot(text)


# --------------------------------------------------------- mimic joints
def gripper_urdf(follower_limits=(-2, 2), swap=False):
    """An arm with a finger of two joints, ``fb`` mimics ``fa`` (1.5 fa + 0.1), and a parallel jaw.

    The jaw's ``right`` joint mimics ``a_left`` (-1 a_left). Pinocchio orders
    sibling joints by name; with ``swap`` they are called ``left`` and ``a_right``
    so that the follower comes first.
    """
    lo, hi = follower_limits
    left, right = ("left", "a_right") if swap else ("a_left", "right")
    mimic = '<mimic joint="fa" multiplier="1.5" offset="0.1"/>'
    jaw = f'<mimic joint="{left}" multiplier="-1" offset="0"/>'
    joints = arm_joints() + [
        joint("fa", "revolute", "l3", "fa_link", "0.02 0 0.1", axis="1 0 0", lo=-1, hi=1),
        joint(
            "fb",
            "revolute",
            "fa_link",
            "fb_link",
            "0 0 0.05",
            axis="1 0 0",
            lo=lo,
            hi=hi,
            extra=mimic,
        ),
        joint("tipj", "fixed", "fb_link", "finger_tip", "0 0.01 0.04"),
        joint(left, "prismatic", "l3", "left_jaw", "0 0.02 0.1", axis="0 1 0", lo=0, hi=0.04),
        joint(
            right,
            "prismatic",
            "l3",
            "right_jaw",
            "0 -0.02 0.1",
            axis="0 1 0",
            lo=-0.04,
            hi=0,
            extra=jaw,
        ),
        joint("rt", "fixed", "right_jaw", "right_tip", "0 0 0.04"),
    ]
    links = ARM_LINKS + ["fa_link", "fb_link", "finger_tip", "left_jaw", "right_jaw", "right_tip"]
    return urdf(links, joints)


MIMIC_CASES = [
    ("finger_tip", {"fb": ("fa", 1.5, 0.1)}),  # follower on the chain, after its leader
    ("right_tip", {"right": ("a_left", -1.0, 0.0)}),  # follower on the chain, leader off it
    ("fa_link", {}),  # leader on the chain, follower off it
]


def _rule_holds(robot, q, rules):
    values = values_by_name(robot, q)
    for follower, (leader, a, b) in rules.items():
        assert values[follower] == pytest.approx(a * values[leader] + b, abs=1e-12)


@pytest.mark.parametrize("tip, rules", MIMIC_CASES)
def test_mimic_follower_is_no_degree_of_freedom(tip, rules):
    text = gripper_urdf()
    robot = pinik.load_robot(text, tip=tip)
    assert not set(rules) & set(robot.joint_names)
    assert robot.nq == robot.dof == 4
    assert {m.follower for m in robot.mimic} == set(rules)
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = robot.random_configuration(rng)
        _rule_holds(robot, q, rules)
        # the plain model (every joint its own q) at the expanded configuration agrees
        assert_same(plain_placement(text, tip, values_by_name(robot, q)), robot.fk(q), 1e-12)
        assert_same(plain_placement(robot.urdf_model, tip, values_by_name(robot, q)), robot.fk(q))


@pytest.mark.parametrize("tip, rules", MIMIC_CASES)
def test_solutions_keep_the_mimic_rule(tip, rules):
    text = gripper_urdf()
    robot = pinik.load_robot(text, tip=tip)
    goal = robot.fk(robot.random_configuration(11)).translation
    res = pinik.solve(
        robot, pinik.Target.position(goal), all_solutions=True, seed=0, max_solutions=5
    )
    assert res.reached and res.solutions
    for sol in res.solutions:
        _rule_holds(robot, sol.q, rules)
        p = plain_placement(text, tip, values_by_name(robot, sol.q)).translation
        assert np.linalg.norm(p - goal) < 1e-4


@pytest.mark.parametrize("tip", ["finger_tip", "right_tip"])
def test_kernel_with_mimic_joints_matches_pinocchio_and_finite_differences(tip):
    robot = pinik.load_robot(gripper_urdf(), tip=tip)
    _check_kernel(robot)


def _check_kernel(robot, n=10, tol=1e-12):
    chain, rng = robot.chain, np.random.default_rng(2)
    for _ in range(n):
        theta = rng.uniform(robot.lower, robot.upper)
        R, p = np.empty((1, 3, 3)), np.empty((1, 3))
        K.fk_batch(theta[None], chain.links, chain.axes, R, p)
        M = robot.fk(robot.q_from_theta(theta))
        assert np.allclose(R[0], M.rotation, atol=tol)
        assert np.allclose(p[0], M.translation, atol=tol)
        J = np.empty((6, robot.dof))
        K.tip_jacobian(theta, chain.links, chain.axes, J)
        assert np.allclose(J, robot.jacobian(robot.q_from_theta(theta)), atol=tol)
        h = 1e-6
        for k in range(robot.dof):
            d = np.zeros(robot.dof)
            d[k] = h
            K.fk_batch(
                np.array([theta + d, theta - d]),
                chain.links,
                chain.axes,
                Rs := np.empty((2, 3, 3)),
                ps := np.empty((2, 3)),
            )
            assert np.allclose((ps[0] - ps[1]) / (2 * h), J[:3, k], atol=1e-6)
            w = pin.log3(Rs[0] @ Rs[1].T) / (2 * h)
            assert np.allclose(w, J[3:, k], atol=1e-6)


def test_follower_limits_narrow_the_leader_range():
    robot = pinik.load_robot(gripper_urdf(follower_limits=(-0.5, 0.5)), tip="finger_tip")
    k = robot.joint_names.index("fa")
    assert robot.lower[k] == pytest.approx((-0.5 - 0.1) / 1.5)
    assert robot.upper[k] == pytest.approx((0.5 - 0.1) / 1.5)


def test_follower_listed_before_its_leader_swaps_roles():
    # Pinocchio wants a mimic joint after the joint it follows; here the jaw
    # follower "a_right" comes first, so it becomes the degree of freedom.
    text = gripper_urdf(swap=True)
    robot = pinik.load_robot(text, tip="right_tip")
    assert "a_right" in robot.joint_names and "left" not in robot.joint_names
    (m,) = robot.mimic
    assert (m.follower, m.leader, m.multiplier) == ("left", "a_right", -1.0)
    k = robot.joint_names.index("a_right")
    assert (robot.lower[k], robot.upper[k]) == (-0.04, 0.0)
    _check_kernel(robot)
    q = robot.random_configuration(1)
    x = values_by_name(robot, q)
    assert x["left"] == -x["a_right"]
    assert_same(plain_placement(text, "right_tip", x), robot.fk(q), 1e-12)
    ours = plain_placement(robot.urdf_model, "left_jaw", x)
    assert_same(plain_placement(text, "left_jaw", x), ours)


def test_mimic_robot_pickles():
    robot = pinik.load_robot(gripper_urdf(), tip="finger_tip")
    back = pickle.loads(pickle.dumps(robot))
    q = robot.random_configuration(4)
    assert_same(back.fk(q), robot.fk(q), 0)
    assert np.array_equal(back.urdf_q(q), robot.urdf_q(q))
    assert back.urdf_model.nq == robot.nq + 1


def test_urdf_q_without_mimic_is_q(ur5):
    q = ur5.random_configuration(0)
    assert np.array_equal(ur5.urdf_q(q), q) and ur5.urdf_model is ur5.model


@pytest.mark.parametrize(
    "name, tip, base",
    [
        ("panda", "panda_rightfinger", None),
        ("talos_full", "gripper_left_fingertip_1_link", "torso_2_link"),
        ("talos_full", "gripper_left_fingertip_3_link", "torso_2_link"),
    ],
)
def test_real_grippers_with_mimic_joints(name, tip, base):
    robot = pinik.load_robot(name, tip=tip, base=base)
    assert robot.mimic
    _check_kernel(robot, n=5, tol=1e-10)
    q = robot.random_configuration(8)
    res = pinik.solve(robot, pinik.Target.pose(robot.fk(q)), seed=1)
    assert res.reached
    plain = robot.urdf_model
    for sol in (res.best,):
        x = robot.urdf_q(sol.q)
        for m in robot.mimic:
            f, l_ = plain.getJointId(m.follower), plain.getJointId(m.leader)
            assert x[plain.joints[f].idx_q] == pytest.approx(
                m.multiplier * x[plain.joints[l_].idx_q] + m.offset
            )
        data = plain.createData()
        pin.framesForwardKinematics(plain, data, x)
        fid = plain.getFrameId(tip, pin.FrameType.BODY)
        tip_pl = robot.base_placement.inverse() * data.oMf[fid]
        assert_same(tip_pl, robot.fk(q), 1e-5)


# ------------------------------------------------------------ other sources
def test_pinocchio_model_and_robot_wrapper(ur5):
    import example_robot_data

    wrapper = example_robot_data.load("ur5")
    for source in (wrapper, wrapper.model):
        robot = pinik.load_robot(source, tip="tool0")
        q = robot.random_configuration(0)
        assert_same(robot.fk(q), ur5.fk(q), 1e-12)
    robot = pinik.load_robot(wrapper, tip="tool0")
    assert robot.geometry("collision").ngeoms == ur5.geometry("collision").ngeoms > 0
    back = pickle.loads(pickle.dumps(robot))
    assert back.geometry("visual").ngeoms == wrapper.visual_model.ngeoms
    model_only = pinik.load_robot(wrapper.model, collision_model=wrapper.collision_model)
    assert model_only.geometry("collision").ngeoms > 0 and model_only.geometry("visual").ngeoms == 0


def test_free_flyer_root_of_a_model_is_held():
    text = urdf(ARM_LINKS, arm_joints())
    model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    robot = pinik.load_robot(model, tip="l3")
    fixed = pinik.load_robot(text, tip="l3")
    assert robot.dof == 3
    _same_kinematics(robot, fixed)


MJCF = """<mujoco model="arm3">
  <worldbody>
    <body name="base">
      <geom type="cylinder" size="0.05 0.02"/>
      <body name="link1" pos="0 0 0.1">
        <joint name="shoulder" type="hinge" axis="0 0 1" range="-170 170"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.3" size="0.03"/>
        <body name="link2" pos="0 0 0.3" euler="10 0 0">
          <joint name="elbow" type="hinge" axis="0 1 0" range="-120 120"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.025"/>
          <body name="link3" pos="0.25 0 0">
            <joint name="slide" type="slide" axis="1 0 0" range="0 0.1"/>
            <geom type="box" size="0.02 0.02 0.02"/>
            <body name="link4" pos="0.05 0 0">
              <joint name="wrist" type="hinge" axis="0 1 0" range="-90 90"/>
              <site name="tool" pos="0.1 0 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.mark.parametrize("suffix", [".xml", ".mjcf", None])
def test_mjcf_arm(tmp_path, suffix):
    path = tmp_path / f"arm{suffix or '.xml'}"
    path.write_text(MJCF)
    robot = pinik.load_robot(str(path) if suffix else MJCF, tip="tool")
    assert robot.joint_names == ("shoulder", "elbow", "slide", "wrist")
    assert robot.upper[0] == pytest.approx(np.deg2rad(170))
    model = pin.buildModelFromMJCF(str(path))
    data = model.createData()
    q = robot.random_configuration(2)
    pin.framesForwardKinematics(model, data, q)
    assert_same(data.oMf[model.getFrameId("tool")], robot.fk(q), 1e-12)
    res = pinik.solve(robot, pinik.Target.position(robot.fk(q).translation), seed=0)
    pin.framesForwardKinematics(model, data, res.best.q)
    reached = data.oMf[model.getFrameId("tool")].translation
    assert np.linalg.norm(reached - robot.fk(q).translation) < 1e-4
    geoms = pin.buildGeomFromMJCF(model, str(path), pin.GeometryType.COLLISION)
    assert robot.geometry("collision").ngeoms == geoms.ngeoms == 4


def test_urdf_with_xml_suffix_is_still_urdf(tmp_path):
    path = tmp_path / "arm.xml"
    path.write_text(urdf(ARM_LINKS, arm_joints()))
    assert pinik.load_robot(str(path)).dof == 3


XACRO = """<?xml version="1.0"?>
<robot name="xarm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="len" value="0.3"/>
  <xacro:macro name="seg" params="name parent child z axis">
    <joint name="${name}" type="revolute">
      <parent link="${parent}"/><child link="${child}"/>
      <origin xyz="0 0 ${z}"/><axis xyz="${axis}"/>
      <limit lower="-2" upper="2" effort="1" velocity="1"/>
    </joint>
  </xacro:macro>
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/>
  <xacro:seg name="j1" parent="base" child="l1" z="0.1" axis="0 0 1"/>
  <xacro:seg name="j2" parent="l1" child="l2" z="${len}" axis="0 1 0"/>
  <xacro:seg name="j3" parent="l2" child="l3" z="${len}" axis="0 1 0"/>
</robot>
"""


def test_xacro_file(tmp_path, monkeypatch):
    path = tmp_path / "arm.urdf.xacro"
    path.write_text(XACRO)
    robot = pinik.load_robot(path)
    assert robot.joint_names == ("j1", "j2", "j3")
    q = np.array([0.3, -0.4, 0.5])
    assert robot.fk(q).translation[2] == pytest.approx(0.4 + 0.3 * np.cos(-0.4), abs=1e-12)
    monkeypatch.setitem(sys.modules, "xacro", None)  # as if xacro were not installed
    with pytest.raises(MissingDependencyError, match=r"pinik\[xacro\]"):
        pinik.load_robot(path)


def test_hand_with_mimic_joints_is_refused_not_decoupled():
    # a grasp moves every hand joint on its own; a coupled hand must not come back decoupled
    with pytest.raises(pinik.UnsupportedJointError, match="mimic joints .*fb"):
        pinik.load_hand(gripper_urdf(), thumb="finger_tip", fingers=["right_tip", "left_jaw"])


def _paper_arm_text() -> str:
    from pinik.core.resources import models_dir

    return (models_dir() / "paper_arm.urdf").read_text()


def test_a_missing_robot_file_says_file_not_found_with_a_close_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "arm4.urdf").write_text(_paper_arm_text())
    with pytest.raises(pinik.MissingFileError) as err:
        pinik.load_robot("arm4.urfd")
    assert str(err.value) == "file not found: arm4.urfd (did you mean arm4.urdf?)"
    assert isinstance(err.value, FileNotFoundError) and err.value.suggestion == "arm4.urdf"
    assert str(pickle.loads(pickle.dumps(err.value))) == str(err.value)  # from a worker
    # the suggestion spells the folder as the path does, and loads
    with pytest.raises(pinik.MissingFileError) as err:
        pinik.load_robot(tmp_path / "arm4.urfd")
    assert err.value.suggestion == str(tmp_path / "arm4.urdf")
    assert pinik.load_robot(err.value.suggestion).dof == 6
    with pytest.raises(pinik.MissingFileError, match="there is no folder robots"):
        pinik.load_robot("robots/arm4.urdf")
    with pytest.raises(pinik.MissingFileError) as err:
        pinik.load_robot("zzz.urdf")  # nothing close: the path alone
    assert str(err.value) == "file not found: zzz.urdf" and err.value.suggestion is None


@pytest.mark.parametrize("source", ["arm4.urfd", "ur5.json", "models/ur5", "./ur5", "~/ur5.urdf"])
def test_a_source_that_looks_like_a_path_is_never_an_unknown_robot(source, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(pinik.MissingFileError, match="file not found"):
        pinik.load_robot(source)


def test_an_unknown_robot_names_the_close_ones_not_all():
    with pytest.raises(pinik.UnknownRobotError) as err:
        pinik.load_robot("pnda")
    message = str(err.value)
    assert message.startswith("unknown robot 'pnda' (did you mean panda")
    assert "pinik info" in message and len(message) < 250
    hidden = [n for n in err.value.known if n not in message]
    assert len(hidden) > 50  # the full list is behind `pinik info`, not in the message
    with pytest.raises(pinik.UnknownRobotError) as err:
        pinik.load_robot("qqqqqq")
    assert "did you mean" not in str(err.value) and "paper_arm" in str(err.value)
