"""Tree robots and target sets: several frames at once, relative targets, elbows.

Every answer is re-measured with plain Pinocchio (``pin.framesForwardKinematics``
on the robot's model), not with the kernels that produced it.
"""

import json
import time

import coal
import numpy as np
import pinocchio as pin
import pytest
from helpers import carried_box_path, frame_in_base

import pinik
from pinik import kernels
from pinik.core.errors import FrameNotFoundError, InvalidArgumentError, InvalidTargetError
from pinik.ik.settings import resolve_settings
from pinik.ik.targetset import TargetSet

TREES = {
    "baxter": ["left_gripper", "right_gripper"],
    "tiago_dual": ["arm_left_tool_link", "arm_right_tool_link"],
    "talos": ["gripper_left_base_link", "gripper_right_base_link"],
}


@pytest.fixture(scope="module")
def trees():
    return {name: pinik.load_robot(name, tips=tips) for name, tips in TREES.items()}


@pytest.fixture(scope="module")
def baxter(trees):
    return trees["baxter"]


def _errors(M, goal: pin.SE3):
    return np.linalg.norm(M.translation - goal.translation), np.linalg.norm(
        pin.log3(M.rotation @ goal.rotation.T)
    )


def test_tips_keep_every_joint_that_moves_a_tip(trees):
    baxter, tiago, talos = trees["baxter"], trees["tiago_dual"], trees["talos"]
    assert baxter.dof == 14 and baxter.tips == tuple(TREES["baxter"])
    assert tiago.dof == 15 and "torso_lift_joint" in tiago.joint_names
    assert talos.dof == 16 and {"torso_1_joint", "torso_2_joint"} <= set(talos.joint_names)
    assert not any("leg" in n for n in talos.joint_names)  # the legs are locked


@pytest.mark.parametrize("name", sorted(TREES))
def test_frame_chains_agree_with_pinocchio(trees, name):
    robot = trees[name]
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = robot.random_configuration(rng)
        theta = robot.theta_from_q(q)[None]
        for frame in robot.tips:
            chain = robot.frame_chain(frame)
            R, p = np.empty((1, 3, 3)), np.empty((1, 3))
            kernels.fk_batch(theta, chain.links, chain.axes, R, p)
            M = frame_in_base(robot, q, frame)
            assert np.allclose(p[0], M.translation, atol=1e-12)
            assert np.allclose(R[0], M.rotation, atol=1e-12)
            J = np.empty((6, robot.dof))
            kernels.tip_jacobian(theta[0], chain.links, chain.axes, J)
            assert np.allclose(J, robot.frame_jacobian(q, frame), atol=1e-10)


def _set_kernel(robot, targets):
    tset = TargetSet.of(robot, targets)
    return tset, tset.kernel(robot, resolve_settings(None))


def test_residual_jacobians_of_every_kind_match_finite_differences(baxter):
    q = baxter.random_configuration(3)
    left, right = baxter.tips
    Ml, Mr = baxter.frame_placement(q, left), baxter.frame_placement(q, right)
    targets = [
        pinik.Target.pose(Ml, frame=left),
        pinik.Target.position(Mr.translation + 0.05, frame=right),
        pinik.Target.upright(Mr.translation, axis=(0, 0.6, 0.8), frame=right),
        pinik.Target.relative(left, right, Ml.inverse() * Mr * pin.exp6(np.full(6, 0.1))),
        pinik.Target.relative(right, left, np.array([0.1, 0.2, 0.3])),
        pinik.Target.position(np.zeros(3), frame="left_lower_elbow"),
    ]
    _, k = _set_kernel(baxter, targets)
    theta = baxter.theta_from_q(baxter.random_configuration(4))
    m = k.rows
    e, J = np.empty(m), np.empty((m, baxter.dof))
    kernels.set_residual_and_jacobian(theta, tuple(k), 0.3, e, J)
    h = 1e-6
    fd = np.empty_like(J)
    for j in range(baxter.dof):
        ep, em, scratch = np.empty(m), np.empty(m), np.empty_like(J)
        step = np.zeros(baxter.dof)
        step[j] = h
        kernels.set_residual_and_jacobian(theta + step, tuple(k), 0.3, ep, scratch)
        kernels.set_residual_and_jacobian(theta - step, tuple(k), 0.3, em, scratch)
        fd[:, j] = (ep - em) / (2 * h)
    assert m == 6 + 3 + 6 + 6 + 3 + 3
    assert np.abs(fd - J).max() < 1e-6


def test_set_residual_is_each_terms_definition(baxter):
    """The stacked residual's rows equal each term's residual measured with Pinocchio."""
    q = baxter.random_configuration(5)
    left, right = baxter.tips
    goal = pin.exp6(np.array([0.1, -0.2, 0.05, 0.3, 0.1, -0.2]))
    targets = [
        pinik.Target.relative(left, right, goal),
        pinik.Target.position([0.5, 0, 0], frame=left),
    ]
    _, k = _set_kernel(baxter, targets)
    e, J = np.empty(k.rows), np.empty((k.rows, baxter.dof))
    kernels.set_residual_and_jacobian(baxter.theta_from_q(q), tuple(k), 0.3, e, J)
    rel = frame_in_base(baxter, q, left).inverse() * frame_in_base(baxter, q, right)
    assert np.allclose(e[:3], rel.translation - goal.translation, atol=1e-12)
    assert np.allclose(e[3:6], 0.3 * pin.log3(rel.rotation @ goal.rotation.T), atol=1e-12)
    assert np.allclose(e[6:9], frame_in_base(baxter, q, left).translation - [0.5, 0, 0], atol=1e-12)


@pytest.mark.parametrize("name", sorted(TREES))
def test_solve_fk_of_random_configurations_reaches_every_tip(trees, name):
    robot = trees[name]
    rng = np.random.default_rng(7)
    for i in range(8):
        q = robot.random_configuration(rng)
        goals = {f: robot.frame_placement(q, f) for f in robot.tips}
        res = pinik.solve(robot, goals, seed=i)
        assert res.reached, (name, i, res.failed_targets)
        assert robot.model.nq == res.best.q.shape[0]
        for frame, goal, reported in zip(goals, goals.values(), res.best.target_errors):
            pe, oe = _errors(frame_in_base(robot, res.best.q, frame), goal)
            assert pe <= 1e-6 and oe <= 1e-6
            # the errors the result reports are the frame's by plain FK (an angle near 0
            # only to 1e-7: the kernels measure it through an arccos)
            assert reported.position_error == pytest.approx(pe, abs=1e-9)
            assert reported.orientation_error == pytest.approx(oe, abs=1e-7)
        assert [e.name for e in res.best.target_errors] == list(robot.tips)
        assert np.all(res.best.q >= robot.model.lowerPositionLimit - 1e-12)
        assert np.all(res.best.q <= robot.model.upperPositionLimit + 1e-12)


def test_relative_target_meets_its_definition(baxter):
    left, right = baxter.tips
    q = baxter.random_configuration(11)
    goal = baxter.frame_placement(q, left).inverse() * baxter.frame_placement(q, right)
    res = pinik.solve(baxter, [pinik.Target.relative(left, right, goal)], max_solutions=4, seed=0)
    assert res.reached and len(res.solutions) == 4
    for s in res.solutions:
        rel = frame_in_base(baxter, s.q, left).inverse() * frame_in_base(baxter, s.q, right)
        pe, oe = _errors(rel, goal)
        assert pe <= 1e-6 and oe <= 1e-6
    thetas = np.array([baxter.theta_from_q(s.q) for s in res.solutions])
    gaps = [
        np.linalg.norm(baxter.joint_delta(a, b))
        for i, a in enumerate(thetas)
        for b in thetas[i + 1 :]
    ]
    assert min(gaps) >= 0.2 - 1e-9


def test_elbow_and_hand_together(baxter):
    q = baxter.random_configuration(12)
    hand = baxter.frame_placement(q, "left_gripper").translation
    elbow = baxter.frame_placement(q, "left_lower_elbow").translation
    targets = [
        pinik.Target.position(hand, frame="left_gripper"),
        pinik.Target.position(elbow, frame="left_lower_elbow"),
    ]
    res = pinik.solve(baxter, targets, seed=1)
    assert res.reached
    assert (
        np.linalg.norm(frame_in_base(baxter, res.best.q, "left_lower_elbow").translation - elbow)
        < 1e-6
    )
    assert (
        np.linalg.norm(frame_in_base(baxter, res.best.q, "left_gripper").translation - hand) < 1e-6
    )


def test_a_set_on_a_serial_chain_elbow_up():
    ur5 = pinik.load_robot("ur5")
    q = ur5.random_configuration(2)
    tip = ur5.frame_placement(q, ur5.tip)
    elbow = ur5.frame_placement(q, "forearm_link").translation
    res = pinik.solve(
        ur5,
        {ur5.tip: tip, "forearm_link": pinik.Target.position(elbow)},
        all_solutions=True,
        seed=0,
    )
    assert res.reached and 1 <= len(res.solutions) <= 8
    for s in res.solutions:
        assert np.linalg.norm(frame_in_base(ur5, s.q, "forearm_link").translation - elbow) < 1e-6
    alone = pinik.solve(ur5, tip, all_solutions=True, seed=0)
    assert len(alone.solutions) > len(res.solutions)  # the elbow picks among the arm's solutions


def test_unreachable_set_names_the_failing_target(baxter):
    left, right = baxter.tips
    reachable = baxter.frame_placement(baxter.random_configuration(13), left).translation
    res = pinik.solve(
        baxter,
        {left: pinik.Target.position(reachable), right: pinik.Target.position([5.0, 0.0, 0.0])},
        seed=0,
    )
    assert not res.reached and res.status == "out_of_reach"
    assert res.failed_targets == (right,)
    assert np.linalg.norm(frame_in_base(baxter, res.best.q, left).translation - reachable) < 1e-6
    far = np.linalg.norm(frame_in_base(baxter, res.best.q, right).translation - [5.0, 0, 0])
    assert res.best.target_errors[1].position_error == pytest.approx(far, abs=1e-9)
    assert res.to_dict()["failed_targets"] == [right]


def test_same_seed_same_answer_and_start_hint(baxter):
    q = baxter.random_configuration(14)
    goals = {f: baxter.frame_placement(q, f) for f in baxter.tips}
    a = pinik.solve(baxter, goals, seed=3)
    b = pinik.solve(baxter, goals, seed=3)
    assert np.array_equal(a.best.q, b.best.q)
    near = pinik.solve(baxter, goals, seed=3, start=q)
    assert near.reached
    assert (
        np.linalg.norm(baxter.joint_delta(baxter.theta_from_q(q), baxter.theta_from_q(near.best.q)))
        < 0.5
    )


def test_time_limit_holds_for_a_set(baxter):
    q = baxter.random_configuration(15)
    goals = {f: baxter.frame_placement(q, f) for f in baxter.tips}
    pinik.solve(baxter, goals, all_solutions=True, seed=0, time_limit=0.05)  # compiled once
    res = pinik.solve(baxter, goals, all_solutions=True, seed=1, time_limit=0.2)
    assert res.reached and res.stats.stop_reason == "time_limit"
    assert res.stats.elapsed < 0.2 + 0.1
    far = {
        baxter.tips[0]: pinik.Target.position([4.0, 0, 0]),
        baxter.tips[1]: goals[baxter.tips[1]],
    }
    began = time.perf_counter()
    res = pinik.solve(baxter, far, seed=2, time_limit=0.2)  # out of reach: the whole budget
    assert not res.reached and time.perf_counter() - began < 0.2 + 0.1


def test_bad_sets_are_refused_before_any_search(baxter):
    left = baxter.tips[0]
    with pytest.raises(InvalidTargetError, match="empty"):
        pinik.solve(baxter, {})
    with pytest.raises(FrameNotFoundError):
        pinik.solve(baxter, {"no_such_frame": pinik.Target.position([0, 0, 0])})
    with pytest.raises(InvalidArgumentError, match="tips="):
        pinik.solve(baxter, {"head": pinik.Target.position([0, 0, 1])})  # its joint is locked
    with pytest.raises(InvalidTargetError, match="frame"):
        pinik.solve(baxter, {left: pinik.Target.position([0, 0, 0], frame="right_gripper")})
    with pytest.raises(InvalidTargetError, match="two frames"):
        pinik.Target.relative(left, left, pin.SE3.Identity())
    with pytest.raises(InvalidTargetError):
        pinik.Target.relative(left, "right_gripper", np.eye(3))
    with pytest.raises(InvalidArgumentError, match="world"):
        pinik.solve(baxter, {left: pinik.Target.position([0.5, 0, 0])}, world="table")
    with pytest.raises(InvalidArgumentError, match="not both"):
        pinik.load_robot("baxter", tip="left_gripper", tips=["right_gripper"])
    with pytest.raises(InvalidArgumentError, match="twice"):
        pinik.load_robot("baxter", tips=["left_gripper", "left_gripper"])


def test_read_target_set_kinds_and_errors(tmp_path):
    from pinik.ik.targetset import read_target_set

    path = tmp_path / "t.json"
    path.write_text(
        json.dumps(
            {
                "a": {"position": [0.1, 0.2, 0.3], "quaternion": [0, 0, 0, 1]},
                "b": {"position": [0.1, 0.2, 0.3], "upright": True},
                "c": {"position": [0.1, 0.2, 0.3], "relative_to": "a", "rpy": [0, 0, 0.5]},
                "d": {"position": [0.1, 0.2, 0.3]},
            }
        )
    )
    a, b, c, d = read_target_set(path)
    assert (a.kind.name, b.kind.name, c.kind.name, d.kind.name) == (
        "POSE",
        "UPRIGHT",
        "POSE",
        "POSITION",
    )
    assert c.frame == "c" and c.relative_to == "a"
    assert np.allclose(c.rotation_goal, pin.rpy.rpyToMatrix(0, 0, 0.5))
    path.write_text(json.dumps([{"frame": "a", "position": [0, 0], "rpy": [0, 0, 0]}]))
    with pytest.raises(InvalidTargetError, match="target 0"):
        read_target_set(path)
    path.write_text(json.dumps([{"frame": "a", "position": [0, 0, 0], "colour": "red"}]))
    with pytest.raises(InvalidTargetError, match="unknown keys"):
        read_target_set(path)
    path.write_text("{not json")
    with pytest.raises(InvalidArgumentError, match="not JSON"):
        read_target_set(path)


def test_cli_solves_a_target_set(baxter, tmp_path, capsys):
    from pinik.cli.main import main

    left, right = baxter.tips
    q = baxter.random_configuration(21)
    Ml, Mr = baxter.frame_placement(q, left), baxter.frame_placement(q, right)
    rel = Ml.inverse() * Mr
    path = tmp_path / "targets.json"
    path.write_text(
        json.dumps(
            [
                {
                    "frame": left,
                    "position": Ml.translation.tolist(),
                    "rotation": Ml.rotation.tolist(),
                },
                {
                    "frame": right,
                    "relative_to": left,
                    "position": rel.translation.tolist(),
                    "rotation": rel.rotation.tolist(),
                },
            ]
        )
    )
    code = main(["solve", "baxter", "--tips", left, right, "--targets", str(path), "--json"])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["reached"] and payload["tips"] == [left, right]
    q_found = np.array(payload["best"]["q"])
    assert np.linalg.norm(frame_in_base(baxter, q_found, left).translation - Ml.translation) < 1e-6
    got = frame_in_base(baxter, q_found, left).inverse() * frame_in_base(baxter, q_found, right)
    assert np.linalg.norm(got.translation - rel.translation) < 1e-6
    assert [t["name"] for t in payload["best"]["target_errors"]] == [left, f"{right} in {left}"]
    assert main(["solve", "baxter", "--tips", left, right, "--targets", str(path)]) == 0
    assert "right_gripper in left_gripper" in capsys.readouterr().out
    assert main(["solve", "baxter", "--tips", left, right]) == 2
    assert "--targets" in capsys.readouterr().err


def test_track_a_box_carried_by_both_hands(baxter):
    left, right = baxter.tips
    theta = np.array([0.3, -0.5, 0, 1.2, 0, 0.8, 0, -0.3, -0.5, 0, 1.2, 0, 0.8, 0])
    path, grip_l, grip_r = carried_box_path(baxter, theta, 12)
    res = pinik.track(baxter, path, seed=0)
    assert res.reached.all()
    for qi, goals in zip(res.q, path):
        for frame, goal in goals.items():
            pe, oe = _errors(frame_in_base(baxter, qi, frame), goal)
            assert pe <= 1e-6 and oe <= 1e-6
        # the two hands keep their grip on the box: their relative placement is constant
        rel = frame_in_base(baxter, qi, left).inverse() * frame_in_base(baxter, qi, right)
        assert np.allclose(rel.homogeneous, (grip_l.inverse() * grip_r).homogeneous, atol=1e-5)
    steps = np.abs(np.diff(np.array([baxter.theta_from_q(qi) for qi in res.q]), axis=0))
    assert steps.max() == pytest.approx(res.max_joint_step, abs=1e-9)
    assert res.max_joint_step < 0.2  # smooth: no jump to another solution branch


def _ur5_on_wheels(height=0.3):
    from pinik.model.urdfgen import on_planar_base

    ur5 = pinik.load_robot("ur5")
    return on_planar_base(ur5.urdf_path.read_text(), height=height)


@pytest.fixture(scope="module")
def mobile():
    return pinik.load_robot(_ur5_on_wheels(), tip="tool0", base_box=((-1.5, -1.0), (1.5, 1.0)))


def test_a_planar_base_is_three_searched_degrees_of_freedom(mobile):
    assert mobile.dof == 9 and mobile.nq == 10
    assert mobile.joint_names[:3] == ("base_planar_x", "base_planar_y", "base_planar_yaw")
    assert np.allclose(mobile.lower[:2], [-1.5, -1.0]) and np.allclose(mobile.upper[:2], [1.5, 1.0])
    assert mobile.periodic[2] and mobile.prismatic[:2].all()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = mobile.random_configuration(rng)
        theta = mobile.theta_from_q(q)
        assert np.allclose(mobile.q_from_theta(theta), q)
        c = mobile.chain
        R, p = np.empty((1, 3, 3)), np.empty((1, 3))
        kernels.fk_batch(theta[None], c.links, c.axes, R, p)
        M = frame_in_base(mobile, q, "tool0")
        assert np.allclose(p[0], M.translation, atol=1e-12) and np.allclose(
            R[0], M.rotation, atol=1e-12
        )
        # the base's placement is Pinocchio's planar joint: (x, y, 0) then the yaw about z
        base = mobile.frame_placement(q, "base_link")
        assert np.allclose(base.translation, [theta[0], theta[1], 0.3], atol=1e-12)
        assert np.allclose(base.rotation, pin.rpy.rpyToMatrix(0, 0, theta[2]), atol=1e-12)
        goal = pinik.Target.pose(
            pin.SE3(pin.rpy.rpyToMatrix(0.3, 0.2, 0.1), np.array([0.5, 0.2, 0.4]))
        )
        e, J = np.empty(6), np.empty((6, mobile.dof))
        kernels.residual_and_jacobian(theta, c.links, c.axes, goal.goal, 0.3, e, J)
        fd = np.empty_like(J)
        for j in range(mobile.dof):
            d = np.zeros(mobile.dof)
            d[j] = 1e-6
            ep, em, scratch = np.empty(6), np.empty(6), np.empty_like(J)
            kernels.residual_and_jacobian(theta + d, c.links, c.axes, goal.goal, 0.3, ep, scratch)
            kernels.residual_and_jacobian(theta - d, c.links, c.axes, goal.goal, 0.3, em, scratch)
            fd[:, j] = (ep - em) / 2e-6
        assert np.abs(fd - J).max() < 1e-6


def test_a_mobile_base_reaches_beyond_the_arm_and_stays_in_its_box(mobile):
    arm_reach = pinik.load_robot("ur5").reach
    for i, xy in enumerate([(1.3, 0.8), (-1.2, -0.9), (1.4, -0.7)]):
        goal = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0, 0.5 * i), np.array([*xy, 0.4]))
        assert np.linalg.norm(goal.translation - [0, 0, 0.3]) > arm_reach  # not from the start
        res = pinik.solve(mobile, goal, seed=i, start=mobile.neutral())
        assert res.reached
        pe, oe = _errors(frame_in_base(mobile, res.best.q, "tool0"), goal)
        assert pe <= 1e-6 and oe <= 1e-6
        x, y = res.best.q[:2]
        assert -1.5 <= x <= 1.5 and -1.0 <= y <= 1.0


def test_base_box_errors_and_a_held_planar_root():
    text = _ur5_on_wheels()
    held = pinik.load_robot(text, tip="tool0")  # without a box the planar root is held
    assert held.dof == 6
    with pytest.raises(InvalidArgumentError, match="base_box"):
        pinik.load_robot(text, tip="tool0", base_box=((1, 0), (0, 1)))
    with pytest.raises(InvalidArgumentError, match="planar"):
        pinik.load_robot("ur5", base_box=((-1, -1), (1, 1)))


def _independent_free(robot, q, table_size, table_placement):
    """Plain Pinocchio + coal: the robot's collision meshes against a box, and against
    themselves minus the SRDF's disabled pairs and shapes on one joint."""
    geom = pin.GeometryModel(robot.geometry("collision"))
    n = geom.ngeoms
    geom.addAllCollisionPairs()
    pin.removeCollisionPairs(robot.model, geom, str(robot.srdf))
    for k in reversed(range(len(geom.collisionPairs))):
        pair = geom.collisionPairs[k]
        a, b = geom.geometryObjects[pair.first], geom.geometryObjects[pair.second]
        if a.parentJoint == b.parentJoint:
            geom.removeCollisionPair(pair)
    table = pin.GeometryObject("table", 0, 0, pin.SE3(table_placement), coal.Box(*table_size))
    tid = geom.addGeometryObject(table)
    for i in range(n):
        geom.addCollisionPair(pin.CollisionPair(i, tid))
    data = geom.createData()
    pin.computeCollisions(robot.model, robot.model.createData(), geom, data, q, False)
    return not any(r.isCollision() for r in data.collisionResults)


def test_collision_free_sets_on_a_dual_arm_robot(baxter):
    size, placement = (1.0, 1.6, 0.05), pin.SE3(np.eye(3), np.array([0.8, 0.0, -0.2]))
    world = pinik.World()
    world.add_box("table", size=size, placement=placement)
    rng = np.random.default_rng(5)
    solved = 0
    while solved < 3:
        q = baxter.random_configuration(rng)
        if not _independent_free(baxter, q, size, placement):
            continue
        goals = {f: baxter.frame_placement(q, f) for f in baxter.tips}
        res = pinik.solve(baxter, goals, world=world, max_solutions=3, seed=solved)
        assert res.reached and res.best.clearance >= 0.0
        for s in res.solutions:
            assert _independent_free(baxter, s.q, size, placement)
            for frame, goal in goals.items():
                pe, oe = _errors(frame_in_base(baxter, s.q, frame), goal)
                assert pe <= 1e-6 and oe <= 1e-6
        solved += 1
    # the table through both hands' goals: every configuration that meets them collides
    inside = {f: pinik.Target.position([0.8, y, -0.2]) for f, y in zip(baxter.tips, (0.3, -0.3))}
    res = pinik.solve(baxter, inside, world=world, seed=0)
    assert not res.reached and res.status == "only_in_collision"
    assert res.best.clearance >= 0.0 and _independent_free(baxter, res.best.q, size, placement)
