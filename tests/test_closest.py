"""The closest free configuration of a target reached only in collision (pinik.ik.closest).

Each case's answer is held to a witness: the same target moved out of the
obstacle step by step (the issue's table and shelf; up for the table, out of
the shelf for its back), each step solved with ``world=``; the first step
reached free gives a free configuration that must not beat pinik's ``best``:
be as close to the unmoved target on both position and orientation and closer
on one (beyond 1 mm and 0.01 rad). ``best`` is
checked free again with plain Pinocchio + coal on the robot's meshes, and its
errors with Pinocchio's forward kinematics.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from collision_check import IndependentCheck
from scipy.optimize import linprog, nnls

import pinik
from pinik.ik.closest import least_squares_above

BOXES = [  # (size, centre) [m], in the robot's base frame
    ((0.8, 1.2, 0.05), (0.6, 0.0, 0.175)),  # a thin table top
    ((0.6, 0.02, 0.8), (0.3, 0.75, 0.6)),  # the shelf's back
    ((0.6, 0.3, 0.02), (0.3, 0.6, 0.5)),  # its boards
    ((0.6, 0.3, 0.02), (0.3, 0.6, 0.8)),
]
DOWN = np.diag([1.0, -1.0, -1.0])  # the hand pointing down
INTO_SHELF = np.column_stack([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # along +y
UP, OUT_OF_SHELF = (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)
LOSES = (1e-3, 1e-2)  # [m], [rad]: the tolerances of the comparison with a witness
COARSE, FINE, FARTHEST = 0.02, 0.005, 0.3  # [m] witness steps


@pytest.fixture(scope="module")
def world() -> pinik.World:
    world = pinik.World()
    for k, (size, centre) in enumerate(BOXES):
        world.add_box(f"box{k}", size, centre)
    return world


@pytest.fixture(scope="module")
def check(panda) -> IndependentCheck:
    return IndependentCheck(panda, BOXES)


def moved(target: pinik.Target, shift) -> pinik.Target:
    position = target.position_goal + np.asarray(shift, dtype=float)
    if target.rotation_goal is None:
        return pinik.Target.position(position)
    return pinik.Target.pose(position, target.rotation_goal)


def witness(robot, world, target: pinik.Target, out) -> np.ndarray:
    """The first free solution of ``target`` moved out along ``out``.

    Steps of 20 mm until one is reached free, then 5 mm steps over the last
    20 mm; the first of those reached free (or the coarse one).
    """
    out = np.asarray(out, dtype=float)
    for k in range(1, int(FARTHEST / COARSE) + 1):
        far = pinik.solve(robot, moved(target, k * COARSE * out), world=world, seed=0)
        if far.reached:
            break
    else:
        raise AssertionError("no witness within 0.3 m")
    for j in range(1, int(COARSE / FINE)):
        near = pinik.solve(
            robot, moved(target, ((k - 1) * COARSE + j * FINE) * out), world=world, seed=0
        )
        if near.reached:
            return near.best.q
    return far.best.q


def errors(robot, target: pinik.Target, q) -> tuple[float, float]:
    """Position [m] and orientation [rad] errors of the tip at ``q``, by Pinocchio's FK."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    M = data.oMf[robot.model.getFrameId("panda_hand")]
    perr = float(np.linalg.norm(M.translation - target.position_goal))
    if target.rotation_goal is None:
        return perr, 0.0
    return perr, float(np.linalg.norm(pin.log3(target.rotation_goal.T @ M.rotation)))


def assert_free_and_measured(robot, world, check, target, res) -> tuple[float, float]:
    """``res`` keeps the contract of a target reached only in collision; ``best``'s errors."""
    assert res.status == "only_in_collision" and not res.reached and res.solutions == ()
    best = res.best
    assert not best.reached
    assert check.free(best.q), "best collides by plain Pinocchio + coal"
    assert best.clearance is not None and best.clearance >= 0.0
    assert best.clearance == pytest.approx(robot.clearance(best.q, world), abs=1e-6)
    perr, oerr = errors(robot, target, best.q)
    assert best.position_error == pytest.approx(perr, abs=1e-9)
    assert best.orientation_error == pytest.approx(oerr, abs=1e-9)
    return perr, oerr


def assert_not_beaten(robot, target, mine: tuple[float, float], q_witness) -> None:
    """The witness is not as good on both errors and better on one (beyond the tolerances)."""
    theirs = errors(robot, target, q_witness)
    as_good = all(t <= m + tol for t, m, tol in zip(theirs, mine, LOSES))
    better = any(t < m - tol for t, m, tol in zip(theirs, mine, LOSES))
    assert not (as_good and better), f"the witness {theirs} beats pinik's closest {mine}"


ISSUE = pinik.Target.pose([0.55, 0.1, 0.25], DOWN)


@pytest.fixture(scope="module")
def issue_witness(panda, world, check) -> np.ndarray:
    q = witness(panda, world, ISSUE, UP)
    assert check.free(q)
    return q


def test_the_issue_pose_gets_a_free_answer_no_witness_beats(panda, world, check, issue_witness):
    res = pinik.solve(panda, ISSUE, world=world, seed=0)
    mine = assert_free_and_measured(panda, world, check, ISSUE, res)
    assert_not_beaten(panda, ISSUE, mine, issue_witness)


@pytest.mark.parametrize(
    ("target", "out"),
    [
        (pinik.Target.position([0.45, 0.0, 0.2]), UP),  # the hand's frame in the table top
        (pinik.Target.pose([0.2, 0.72, 0.65], INTO_SHELF), OUT_OF_SHELF),  # fingers in the back
        (pinik.Target.pose([0.436, 0.123, 0.197], pin.utils.rotate("z", 1.05) @ DOWN), UP),
    ],
    ids=["position-in-table", "pose-into-shelf-back", "turned-pose-in-table"],
)
def test_other_targets_reached_only_in_collision(panda, world, check, target, out):
    res = pinik.solve(panda, target, world=world, seed=0)
    mine = assert_free_and_measured(panda, world, check, target, res)
    q = witness(panda, world, target, out)
    assert check.free(q)
    assert_not_beaten(panda, target, mine, q)


def test_a_free_start_is_never_lost(panda, world, check, issue_witness):
    """``start=`` a free configuration: the answer is at least as close as it (by the objective)."""
    res = pinik.solve(panda, ISSUE, world=world, seed=3, start=issue_witness)
    mine = assert_free_and_measured(panda, world, check, ISSUE, res)
    perr, oerr = errors(panda, ISSUE, issue_witness)
    assert res.best.cost <= perr + 0.3 * oerr + 1e-9
    assert_not_beaten(panda, ISSUE, mine, issue_witness)


def test_a_target_set_gets_the_closest_free_answer_too(panda, world, check, issue_witness):
    res = pinik.solve(panda, {"panda_hand": ISSUE}, world=world, seed=0)
    mine = assert_free_and_measured(panda, world, check, ISSUE, res)
    assert_not_beaten(panda, ISSUE, mine, issue_witness)


@pytest.mark.parametrize("time_limit", [0.02, 0.5])
def test_a_time_limit_still_gives_a_free_answer(panda, world, check, time_limit):
    res = pinik.solve(panda, ISSUE, world=world, seed=1, time_limit=time_limit)
    assert not res.reached and res.status in ("only_in_collision", "out_of_reach")
    assert check.free(res.best.q) and res.best.clearance >= 0.0


def test_least_squares_above_meets_the_optimality_conditions():
    """Random small problems: feasible, and the KKT conditions hold (a convex problem's optimum).

    The gradient 2·Aᵀ(A·x − b) must be a non-negative combination of the rows of
    the constraints that are active at x.
    """
    rng = np.random.default_rng(0)
    for _ in range(50):
        A = rng.normal(size=(6, 4))
        b = rng.normal(size=6)
        C = rng.normal(size=(10, 4))
        d = C @ rng.normal(size=4) + rng.uniform(-1.0, 1.0, 10)  # about half cannot be met
        x = least_squares_above(A, b, C, d)
        feasible = linprog(np.zeros(4), A_ub=-C, b_ub=-d, bounds=(None, None)).status != 2
        assert (x is not None) == feasible
        if x is None:
            continue
        slack = C @ x - d
        assert np.all(slack >= -1e-9)
        active = slack < 1e-7
        gradient = 2 * A.T @ (A @ x - b)
        if active.any():  # a non-negative combination of the active rows, to rounding
            _, residual = nnls(C[active].T, gradient)
            assert residual < 1e-7 * max(1.0, float(np.linalg.norm(gradient)))
        else:  # the unconstrained minimum
            assert np.linalg.norm(gradient) < 1e-8
    # x ≥ 1 and −x ≥ 0 at once: nothing meets both
    none = least_squares_above(
        np.eye(2), np.zeros(2), np.array([[1.0, 0], [-1.0, 0]]), np.array([1.0, 0.0])
    )
    assert none is None
