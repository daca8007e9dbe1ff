"""An absolute target on one arm plus a relative target on the other, re-checked with Pinocchio.

Baxter with both grippers as tips: one gripper gets a pose in the base frame,
the other a pose in the first gripper's frame (a hand-over). Every solution is
measured with plain ``pinocchio.forwardKinematics`` and ``updateFramePlacements``
on the robot's model: the absolute term as the gripper's placement in the base
frame, the relative one as ``oMf[a].inverse() * oMf[b]``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pinik

TIPS = ("left_gripper", "right_gripper")


@pytest.fixture(scope="module")
def baxter() -> pinik.Robot:
    return pinik.load_robot("baxter", tips=list(TIPS))


def _frames(robot: pinik.Robot, q: np.ndarray) -> dict[str, pin.SE3]:
    """Each tip's placement in the world (the model's frame), by plain Pinocchio."""
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    return {f: pin.SE3(data.oMf[model.getFrameId(f)]) for f in TIPS}


def _gap(M: pin.SE3, goal: pin.SE3) -> tuple[float, float]:
    """Position [m] and orientation [rad] distance of M from goal."""
    return (
        float(np.linalg.norm(M.translation - goal.translation)),
        float(np.linalg.norm(pin.log3(goal.rotation.T @ M.rotation))),
    )


@pytest.mark.parametrize("absolute, other", [TIPS, TIPS[::-1]])
@pytest.mark.parametrize("seed", range(3))
def test_an_absolute_and_a_relative_target_on_two_arms(baxter, absolute, other, seed):
    q_goal = baxter.random_configuration(np.random.default_rng(seed))
    placed = _frames(baxter, q_goal)
    base = baxter.base_placement  # targets are given in the robot's base frame
    pose = base.inverse() * placed[absolute]
    hand_over = placed[absolute].inverse() * placed[other]
    targets = [
        pinik.Target.pose(pose, frame=absolute),
        pinik.Target.relative(absolute, other, hand_over),
    ]
    res = pinik.solve(baxter, targets, max_solutions=3, seed=seed)
    assert res.reached, res.failed_targets
    assert len(res.solutions) >= 2  # 14 joints, 12 constraints: more than one answer
    for s in res.solutions:
        assert np.all(s.q >= baxter.model.lowerPositionLimit - 1e-12)
        assert np.all(s.q <= baxter.model.upperPositionLimit + 1e-12)
        M = _frames(baxter, s.q)
        pe, oe = _gap(base.inverse() * M[absolute], pose)
        assert pe <= 1e-6 and oe <= 1e-6, (pe, oe)
        pe, oe = _gap(M[absolute].inverse() * M[other], hand_over)
        assert pe <= 1e-6 and oe <= 1e-6, (pe, oe)
