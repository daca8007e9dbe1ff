"""Levenberg–Marquardt frees a joint resting on its limit when the target needs it to move away.

Each local search starts exactly on a joint limit, and the target can only be
reached by moving that joint off it: the distance from the shoulder to the
wrist (the planar arm's tip, the Panda's wrist centre) is set by the elbow
alone. The answer is re-checked with Pinocchio's forward kinematics.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import planar_urdf, robot

import pinik
from pinik.ik.local import ChainProblem
from pinik.ik.settings import resolve_settings


def _tip(r: pinik.Robot, q: np.ndarray) -> pin.SE3:
    data = r.model.createData()
    pin.framesForwardKinematics(r.model, data, q)
    return data.oMf[r.model.getFrameId(r.tip)]


def _local_from(r: pinik.Robot, target: pinik.Target, start: np.ndarray, first_only: bool):
    problem = ChainProblem(r, target, resolve_settings(None))
    return problem.local(start[None], first_only)


@pytest.fixture(scope="module")
def planar() -> pinik.Robot:
    # the elbow bends one way only, between -2.5 and -0.3 rad
    return pinik.load_robot(planar_urdf(elbow=(-2.5, -0.3)))


@pytest.mark.parametrize("first_only", [True, False])
@pytest.mark.parametrize("limit, goal_elbow", [("upper", -1.0), ("lower", -1.9)])
def test_the_planar_elbow_leaves_its_limit(planar, first_only, limit, goal_elbow):
    goal = np.array([0.4, goal_elbow])
    position = _tip(planar, planar.q_from_theta(goal)).translation
    target = pinik.Target.position(position)
    elbow = planar.upper[1] if limit == "upper" else planar.lower[1]
    start = np.array([0.4, elbow])  # the shoulder right, the elbow on its limit
    assert np.linalg.norm(_tip(planar, planar.q_from_theta(start)).translation - position) > 0.05
    runs = _local_from(planar, target, start, first_only)
    assert runs.success[0]
    end = runs.x[0]
    assert planar.lower[1] <= end[1] <= planar.upper[1] and abs(end[1] - elbow) > 0.3
    tip = _tip(planar, planar.q_from_theta(end)).translation
    assert np.linalg.norm(tip - position) <= 1e-6


@pytest.mark.parametrize("first_only", [True, False])
def test_the_panda_elbow_leaves_its_upper_limit(first_only):
    panda = robot("panda", "panda_hand")
    rng = np.random.default_rng(4)
    goal = np.clip(rng.uniform(-0.5, 0.5, 7), panda.lower, panda.upper)
    goal[3] = panda.upper[3] - 0.7  # the elbow (joint 4, limits -3.07 to -0.07 rad) 0.7 rad in
    goal[5] = 1.5  # joint 6 inside its limits (-0.02 to 3.75 rad)
    pose = _tip(panda, panda.q_from_theta(goal))
    start = goal.copy()
    start[3] = panda.upper[3]  # exactly on the limit: the wrist centre too far from the shoulder
    runs = _local_from(panda, pinik.Target.pose(pose), start, first_only)
    assert runs.success[0]
    end = runs.x[0]
    assert np.all(end >= panda.lower) and np.all(end <= panda.upper)
    assert end[3] < panda.upper[3] - 0.3
    reached = _tip(panda, panda.q_from_theta(end))
    assert np.linalg.norm(reached.translation - pose.translation) <= 1e-6
    assert np.linalg.norm(pin.log3(reached.rotation.T @ pose.rotation)) <= 1e-6
