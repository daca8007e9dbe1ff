"""Property test: solve() reaches the FK of random configurations, checked with plain Pinocchio."""

from __future__ import annotations

import os

import numpy as np
import pinocchio as pin
import pytest
from helpers import robot
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pinik

# a fixed, derandomised set so CI is stable; PINIK_EXAMPLES=1000 explores more
EXAMPLES = int(os.environ.get("PINIK_EXAMPLES", 100))
ROBOTS = [
    ("ur5", "tool0"),
    ("panda", "panda_hand"),
    ("kinova", None),
    ("paper_arm", None),
    ("rprr", None),
]


def _pinocchio_pose(r: pinik.Robot, q: np.ndarray) -> pin.SE3:
    """The tip pose by Pinocchio directly (not through pinik's fk)."""
    data = r.model.createData()
    pin.framesForwardKinematics(r.model, data, q)
    return data.oMf[r.model.getFrameId(r.tip)]


@pytest.mark.parametrize("name, tip", ROBOTS)
@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(fraction=st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8), seed=st.integers(0, 2**31))
def test_solve_reaches_fk_of_random_configurations(name, tip, rprr, fraction, seed):
    r = rprr if name == "rprr" else robot(name, tip)
    theta = r.lower + np.array(fraction[: r.dof]) * (r.upper - r.lower)
    M = _pinocchio_pose(r, r.q_from_theta(theta))
    # the R P R R arm has 4 joints: a full pose is over-determined, its position is not
    target = pinik.Target.position(M.translation) if r.dof < 6 else pinik.Target.pose(M)
    res = pinik.solve(r, target, seed=seed)
    assert res.reached
    F = _pinocchio_pose(r, res.best.q)
    assert np.linalg.norm(F.translation - M.translation) <= 1e-6
    if r.dof >= 6:
        assert np.linalg.norm(pin.log3(F.rotation.T @ M.rotation)) <= 1e-6
    theta_found = r.theta_from_q(res.best.q)
    assert np.all(theta_found >= r.lower - 1e-12) and np.all(theta_found <= r.upper + 1e-12)


@pytest.mark.xfail(strict=False, reason="known miss: a Panda pose with five joints at a limit")
def test_panda_pose_in_a_joint_limit_corner(panda):
    """Found by the property test at 200 examples: seeds 1 and 6 of 0–9 miss by ~0.7 mm."""
    theta = panda.lower + np.array([0.5, 0.0, 0.0, 0.9375, 0.0, 0.0, 0.0]) * (
        panda.upper - panda.lower
    )
    M = _pinocchio_pose(panda, panda.q_from_theta(theta))
    for seed in range(10):
        res = pinik.solve(panda, pinik.Target.pose(M), seed=seed)
        F = _pinocchio_pose(panda, res.best.q)
        assert np.linalg.norm(F.translation - M.translation) <= 1e-6, f"seed {seed}"
