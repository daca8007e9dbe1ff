"""track's ladder: continuous paths, the shortest, honest breaks, and obstacles re-checked by coal.

Poses are checked with plain Pinocchio forward kinematics, steps with
``pinocchio.difference``, and collisions with ``coal`` on the robot's own
collision geometry placed by ``pinocchio.updateGeometryPlacements``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from helpers import CoalBoxes, carried_box_path, frame_in_base

import pinik

DOWN = pin.rpy.rpyToMatrix(np.pi, 0.0, 0.0)
SEVEN_DEGREES = math.radians(7.0)


def circle(n, centre=(0.4, 0.0, 0.3), radius=0.1):
    a = np.linspace(0, 2 * np.pi, n)
    c = np.asarray(centre)
    return [c + radius * np.array([np.cos(t), np.sin(t), 0.0]) for t in a]


def poses(points):
    return [pinik.Target.pose(pin.SE3(DOWN, p)) for p in points]


def tip_errors(robot, q, target):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    F = data.oMf[robot.model.getFrameId(robot.tip)]
    M = pin.SE3(target.rotation_goal, target.position_goal)  # the pose asked for
    return np.linalg.norm(F.translation - M.translation), np.linalg.norm(
        pin.log3(F.rotation.T @ M.rotation)
    )


def moves(robot, q):
    return np.array([np.abs(pin.difference(robot.model, a, b)).max() for a, b in zip(q, q[1:])])


def length(robot, q):
    return float(sum(np.linalg.norm(pin.difference(robot.model, a, b)) for a, b in zip(q, q[1:])))


def test_a_ladder_path_reaches_every_point_in_small_steps_and_is_no_longer_than_the_tunnel(ur5):
    targets = poses(circle(120))
    path = pinik.track(ur5, targets, ladder="always", seed=0)
    assert path.method == "ladder" and path.status == "reached" and not path.breaks
    for q, t in zip(path.q, targets):
        perr, oerr = tip_errors(ur5, q, t)
        assert perr < 1e-6 and oerr < 1e-6
    assert moves(ur5, path.q).max() <= SEVEN_DEGREES
    tunnel = pinik.track(ur5, targets, ladder="never", seed=0)
    assert tunnel.method == "tunnel" and tunnel.status == "reached"
    # every configuration of a six-joint arm's tunnel is one of the ladder's rungs
    assert length(ur5, path.q) <= length(ur5, tunnel.q) * (1 + 1e-6)


def test_the_largest_step_objective_makes_no_larger_steps(ur5):
    targets = poses(circle(80, radius=0.12))
    shortest = pinik.track(ur5, targets, ladder="always", seed=0)
    smooth = pinik.track(ur5, targets, ladder="always", objective="largest_step", seed=0)
    assert smooth.status == shortest.status == "reached"
    assert moves(ur5, smooth.q).max() <= moves(ur5, shortest.q).max() + 1e-9
    assert length(ur5, shortest.q) <= length(ur5, smooth.q) + 1e-9


def test_a_point_beyond_reach_breaks_the_path_there_and_nowhere_else(ur5):
    points = circle(60)
    points[30] = np.array([1.5, 0.0, 0.3])  # beyond the UR5's reach
    path = pinik.track(ur5, poses(points), ladder="always", seed=0)
    assert path.status == "unreachable"
    assert path.statuses[30] == "out_of_reach" and not path.reached[30]
    assert sum(path.reached) == 59
    assert [(b.index, b.reason) for b in path.breaks if b.reason == "out_of_reach"] == [
        (30, "out_of_reach")
    ]
    perr, _ = tip_errors(ur5, path.q[30], poses(points)[30])
    assert perr > 0.3


def test_a_jump_the_path_cannot_avoid_is_a_break_with_its_index(ur5):
    first = circle(30, centre=(0.4, 0.0, 0.3), radius=0.05)
    second = circle(30, centre=(-0.3, 0.3, 0.4), radius=0.05)  # far away: a jump between
    path = pinik.track(ur5, poses(first + second), ladder="always", seed=0)
    assert path.status == "discontinuous" and path.all_reached
    steps = moves(ur5, path.q)
    big = [i + 1 for i, m in enumerate(steps) if m > SEVEN_DEGREES]
    assert big == [30]
    assert [b.index for b in path.breaks] == [30] and path.breaks[0].reason == "step"
    assert "joint" in path.breaks[0].detail
    assert path.to_dict()["breaks"][0]["index"] == 30


def test_a_panda_path_past_blocks_is_free_by_coal_at_and_between_points(panda):
    boxes = [((0.25, 0.4, 0.5), (0.325, 0.32, 0.8)), ((0.25, 0.4, 0.5), (0.675, -0.32, 0.8))]
    world = pinik.World()
    for k, (size, centre) in enumerate(boxes):
        world.add_box(f"block{k}", size, (centre, [0.0, 0.0, 0.0]))
    x = np.linspace(0.35, 0.6, 60)
    targets = poses(np.column_stack([x, np.zeros_like(x), np.full_like(x, 0.3)]))
    path = pinik.track(panda, targets, world=world, self_collision=False, seed=0)
    assert path.method == "ladder" and path.status == "reached"
    check = CoalBoxes(
        panda,
        [
            (f"block{k}", size, pin.SE3(np.eye(3), np.asarray(c)))
            for k, (size, c) in enumerate(boxes)
        ],
    )
    for q, t in zip(path.q, targets):
        perr, oerr = tip_errors(panda, q, t)
        assert perr < 1e-6 and oerr < 1e-6
        assert not check.collide(q)
    for a, b in zip(path.q, path.q[1:]):
        for s in np.linspace(0, 1, 6):
            assert not check.collide(pin.interpolate(panda.model, a, b, s))
    assert moves(panda, path.q).max() <= SEVEN_DEGREES


def test_a_time_limit_ends_the_ladder_and_says_so(panda):
    targets = poses(circle(200))
    path = pinik.track(panda, targets, ladder="always", time_limit=1e-3, seed=0)
    assert path.stop_reason == "time_limit" and "time_limit" in path.statuses
    assert path.status == "not_reached"
    assert any(b.reason == "time_limit" for b in path.breaks)


@pytest.mark.parametrize(
    "keywords, words",
    [
        ({"ladder": "sometimes"}, "ladder must be one of"),
        ({"objective": "fastest"}, "objective must be one of"),
        ({"max_step": -1.0}, "max_step"),
    ],
)
def test_bad_ladder_options_are_refused_before_any_search(ur5, keywords, words):
    with pytest.raises(pinik.InvalidArgumentError, match=words):
        pinik.track(ur5, poses(circle(5)), **keywords)


def test_a_box_carried_by_both_hands_gets_a_continuous_ladder_path():
    """Baxter's two grippers hold a box that turns and rises: a target set per point."""
    baxter = pinik.load_robot("baxter", tips=["left_gripper", "right_gripper"])
    theta = np.array([0.3, -0.5, 0, 1.2, 0, 0.8, 0, -0.3, -0.5, 0, 1.2, 0, 0.8, 0])
    path, _, _ = carried_box_path(baxter, theta, 40)
    res = pinik.track(baxter, path, ladder="always", seed=0)
    assert res.method == "ladder" and res.status == "reached" and not res.breaks
    for qi, goals in zip(res.q, path):
        for frame, goal in goals.items():
            M = frame_in_base(baxter, qi, frame)
            assert np.linalg.norm(M.translation - goal.translation) <= 1e-6
            assert np.linalg.norm(pin.log3(M.rotation.T @ goal.rotation)) <= 1e-6
    assert moves(baxter, res.q).max() <= SEVEN_DEGREES


@pytest.mark.parametrize("head", [0, 1, 3])
def test_rungs_are_taken_farthest_first(head):
    """The compiled order of the rungs: the first ``head`` rows, then each time the row
    whose distance to all those taken is largest (largest joint difference, a
    continuous joint the short way round), as plain numpy computes it."""
    from pinik.kernels import farthest_first

    rng = np.random.default_rng(head)
    theta = rng.uniform(-4.0, 4.0, (30, 5))
    theta[7] = theta[3]  # a duplicate
    periodic = np.array([True, False, False, True, False])
    order, gap = farthest_first(theta, periodic, head)
    d = theta[None, :, :] - theta[:, None, :]
    d[..., periodic] = np.mod(d[..., periodic] + np.pi, 2 * np.pi) - np.pi
    expected_gap = np.abs(d).max(-1)
    assert np.allclose(gap, expected_gap, atol=1e-12)
    h = max(head, 1)
    assert order[:h].tolist() == list(range(h))
    assert sorted(order.tolist()) == list(range(len(theta)))
    for n in range(h, len(theta)):
        before = order[:n]
        near = expected_gap[before].min(axis=0)
        near[before] = -1.0
        assert near[order[n]] == pytest.approx(near.max(), abs=1e-12)


def test_auto_runs_the_ladder_first_with_a_world_for_poses_or_a_closed_form():
    """``ladder="auto"``'s first search (the other one runs only after a miss or a jump):
    with a world, the ladder for a chain with a closed form or for poses, else the tunnel;
    without one, the ladder only for a six-joint closed form's poses."""
    arm = pinik.load_robot("paper_arm")  # a general six-joint arm: no closed form
    q = np.array([0.3, 1.2, -0.8, 0.5, 0.9, -0.4])
    world = pinik.World()
    world.add_box("far", (0.1, 0.1, 0.1), ((2.0, 2.0, 2.0), (0.0, 0.0, 0.0)))
    M = [arm.fk(q + 0.005 * i) for i in range(5)]
    pose = [pinik.Target.pose(m) for m in M]
    upright = [pinik.Target.upright(m.translation, axis=m.rotation[:, 2]) for m in M]
    assert pinik.track(arm, pose, world=world, seed=0).method == "ladder"
    assert pinik.track(arm, upright, world=world, seed=0).method == "tunnel"
    assert pinik.track(arm, pose, seed=0).method == "tunnel"
