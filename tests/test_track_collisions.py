"""track(world=): every configuration of a path and the motion between them free of collisions.

Re-checked with plain Pinocchio + coal (tests/collision_check.py:
the robot's own meshes, the SRDF's pairs, obstacles built as coal shapes).
"""

import numpy as np
import pinocchio as pin
import pytest
from collision_check import IndependentCheck

import pinik

BLOCK = ((0.12, 0.12, 0.12), (0.1, -0.25, 0.55))  # where the elbow swings without a world


def _circle(n: int) -> list[pinik.Target]:
    down = pin.rpy.rpyToMatrix(np.pi, 0, 0)
    angles = np.linspace(0, 2 * np.pi, n)
    return [
        pinik.Target.pose(np.array([0.5, 0.15 * np.cos(a), 0.45 + 0.15 * np.sin(a)]), down)
        for a in angles
    ]


def test_a_path_past_a_block(panda):
    targets = _circle(40)
    world = pinik.World()
    world.add_box("block", *BLOCK)
    check = IndependentCheck(panda, [BLOCK])
    first = pinik.solve(panda, targets[0], all_solutions=True, seed=0)
    assert any(not check.free(s.q) for s in first.solutions)  # some arm poses hit the block
    path = pinik.track(
        panda, targets, seed=0, world=world, tolerance=1e-5, orientation_tolerance=1e-5
    )
    assert path.all_reached
    assert path.max_joint_step <= 0.12
    for q, t in zip(path.q, targets):
        assert check.free(q)
        err = pin.log6(panda.fk(q).actInv(pin.SE3(t.rotation_goal, t.position_goal))).vector
        assert np.linalg.norm(err[:3]) <= 1e-5 and np.linalg.norm(err[3:]) <= 1e-5
    for a, b in zip(path.q[:-1], path.q[1:]):  # the motion between, finer than track checks it
        for s in np.linspace(0, 1, 9)[1:-1]:
            assert check.free(pin.interpolate(panda.model, a, b, s))


def test_motion_check_finds_a_collision_between_free_ends(panda):
    from pinik.path.tunnel import PathCollisions

    wall = ((0.04, 0.3, 0.6), (0.5, 0.0, 0.5))
    world = pinik.World()
    world.add_box("wall", *wall)
    check = IndependentCheck(panda, [wall])
    q0 = panda.neutral()
    q0[1], q0[3] = 0.8, -1.0  # reaching forward
    q0[0] = -1.2  # to one side of the wall
    q1 = q0.copy()
    q1[0] = 1.2  # to the other: the arm sweeps through the wall between
    assert check.free(q0) and check.free(q1)
    between = [pin.interpolate(panda.model, q0, q1, s) for s in np.linspace(0, 1, 200)]
    assert any(not check.free(q) for q in between)
    assert not PathCollisions(world, True, 0.0, 0.05).motion_free(panda, q0, q1)
    q2 = q0.copy()
    q2[0] = -0.9  # a short move that stays clear of it
    assert all(check.free(pin.interpolate(panda.model, q0, q2, s)) for s in np.linspace(0, 1, 50))
    assert PathCollisions(world, True, 0.0, 0.05).motion_free(panda, q0, q2)


def test_track_with_collisions_rejects_bad_input(panda):
    targets = _circle(5)
    with pytest.raises(pinik.InvalidArgumentError):
        pinik.track(panda, targets, world=pinik.World(), motion_step=0.0)
    with pytest.raises(pinik.InvalidArgumentError):
        pinik.track(panda, targets, world="scene.json")
