"""Closed-form IK: the chain's lines, the subproblems, the families, and the answers checked by FK.

The answers are checked with plain Pinocchio forward kinematics, against
ur-analytic-ik (an independent closed form) in tests/test_oracles.py, and
against the global search here (a different method).
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

import pinik
from pinik.core.box import Box
from pinik.ik.analytic import exact_search
from pinik.ik.options import SolveOptions
from pinik.ik.problems import make_problem
from pinik.kernels.analytic import (
    THREE_PARALLEL,
    WRIST_MEETING,
    WRIST_PARALLEL,
    _into_box,
    sp1,
    sp2,
    sp3,
    sp4,
)
from pinik.kernels.layout import BOX_CENTER, BOX_LOWER, BOX_SIZE, BOX_UPPER
from pinik.model.families import Lines

PI = np.pi
KUKA = (
    [0.025, 0.455, 0.035, 0, 0, 0],
    [0.4, 0, 0, 0.42, 0, 0.08],
    [-PI / 2, 0, -PI / 2, PI / 2, -PI / 2, 0],
)
PUMA = (
    [0, 0.4318, 0.0203, 0, 0, 0],
    [0, 0, 0.15, 0.4318, 0, 0],
    [PI / 2, 0, -PI / 2, PI / 2, -PI / 2, 0],
)
GENERAL = (
    [0.1, 0.4, 0.05, 0.03, 0.02, 0],
    [0.3, 0.05, 0.1, 0.35, 0.04, 0.1],
    [1.2, 0.3, -1.1, 0.9, -1.3, 0],
)


def dh_robot(a, d, alpha, limit=PI, tool=None) -> pinik.Robot:
    """A revolute arm from standard DH parameters (written here, not by pinik), tip ``tool0``."""
    model = pin.Model()
    parent, place = 0, pin.SE3.Identity()
    for i in range(len(a)):
        lim = np.full(1, limit)
        j = model.addJoint(
            parent,
            pin.JointModelRZ(),
            place,
            f"j{i + 1}",
            np.full(1, 100.0),
            np.full(1, 10.0),
            -lim,
            lim,
        )
        model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
        place = pin.SE3(np.eye(3), np.array([0, 0, d[i]])) * pin.SE3(
            pin.rpy.rpyToMatrix(alpha[i], 0, 0), np.array([a[i], 0, 0])
        )
        parent = j
    if tool is not None:
        place = place * tool
    model.addFrame(pin.Frame("tool0", parent, 0, place, pin.FrameType.OP_FRAME))
    return pinik.load_robot(model, tip="tool0")


def wrapped(d):
    return np.mod(d + PI, 2 * PI) - PI


def fk_errors(robot, q, M):
    """Position and orientation error of configuration q for pose M, by Pinocchio alone."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    F = data.oMf[robot.model.getFrameId(robot.tip)]
    return np.linalg.norm(F.translation - M.translation), np.linalg.norm(
        pin.log3(F.rotation.T @ M.rotation)
    )


# ------------------------------------------------------------------- the lines
def test_lines_are_the_pinocchio_axes_and_origins_at_zero(ur5, panda):
    for robot in (ur5, panda):
        lines = Lines.of(robot.chain)
        data = robot.model.createData()
        q0 = robot.q_from_theta(np.zeros(robot.dof))
        pin.forwardKinematics(robot.model, data, q0)
        pin.updateFramePlacements(robot.model, data)
        joints = [j for j in range(1, robot.model.njoints) if robot.model.joints[j].nv]
        for k, j in enumerate(joints):
            S = np.asarray(data.joints[j].S).reshape(6)[3:]
            assert np.allclose(
                lines.axes[k], data.oMi[j].rotation @ (S / np.linalg.norm(S)), atol=1e-12
            )
            assert np.allclose(lines.points[k], data.oMi[j].translation, atol=1e-12)
        tip = data.oMf[robot.model.getFrameId(robot.tip)]
        assert np.allclose(lines.tip0, tip.homogeneous, atol=1e-12)


def test_reversed_and_held_lines_give_the_same_tip(panda):
    """The chain read backwards, and with a joint held, reproduces Pinocchio's FK."""
    lines = Lines.of(panda.chain)
    rng = np.random.default_rng(0)
    theta = rng.uniform(panda.lower, panda.upper)
    M = panda.fk(panda.q_from_theta(theta)).homogeneous

    def product(ls, angles):
        T = np.eye(4)
        for axis, point, angle in zip(ls.axes, ls.points, angles):
            R = pin.exp3(axis * angle)
            step = np.eye(4)
            step[:3, :3], step[:3, 3] = R, point - R @ point
            T = T @ step
        return T @ ls.tip0

    assert np.allclose(product(lines, theta), M, atol=1e-12)
    assert np.allclose(product(lines.reversed(), -theta[::-1]), np.linalg.inv(M), atol=1e-12)
    held = lines.holding(6, theta[6])
    assert np.allclose(product(held, theta[:6]), M, atol=1e-12)


# ------------------------------------------------------------------- subproblems
def rotate(k, theta, p):
    return pin.exp3(k * theta) @ p


def unit(v):
    return v / np.linalg.norm(v)


def test_subproblems_solve_their_equations():
    rng = np.random.default_rng(1)
    for _ in range(200):
        k, h, k2 = (unit(rng.normal(size=3)) for _ in range(3))
        p, p2 = rng.normal(size=3), rng.normal(size=3)
        theta, theta2 = rng.uniform(-PI, PI, 2)
        t, exact = sp1(k, p, rotate(k, theta, p))
        assert exact and abs(wrapped(t - theta)) < 1e-9
        out = np.empty(2)
        n = sp4(h, k, p, h @ rotate(k, theta, p), out)
        assert n in (1, 2) and min(abs(wrapped(out[:n] - theta))) < 1e-7
        assert all(abs(h @ rotate(k, x, p) - h @ rotate(k, theta, p)) < 1e-9 for x in out[:n])
        d = np.linalg.norm(rotate(k, theta, p) - p2)
        n = sp3(k, p, p2, d, out)
        assert n in (1, 2) and all(
            abs(np.linalg.norm(rotate(k, x, p) - p2) - d) < 1e-9 for x in out[:n]
        )
        pairs = np.empty((2, 2))
        v = rotate(k, theta, p)
        q = rotate(k2, -theta2, v)  # so that rot(k, θ) p = rot(k2, θ2) q
        n, exact = sp2(k, p, k2, q, pairs)
        assert exact
        for t1, t2 in pairs[:n]:
            assert np.allclose(rotate(k, t1, p), rotate(k2, t2, q), atol=1e-8)


def test_subproblems_say_when_the_target_is_out_of_reach():
    k = np.array([0.0, 0.0, 1.0])
    p = np.array([1.0, 0.0, 0.0])
    out = np.empty(2)
    assert sp3(k, p, np.zeros(3), 2.0, out) == 0  # |rot p| is 1, never 2
    assert abs(np.linalg.norm(rotate(k, out[0], p)) - 1.0) < 1e-12
    assert sp4(np.array([1.0, 0, 0]), k, p, 3.0, out) == 0
    assert abs(wrapped(out[0])) < 1e-12  # the least-squares angle: as near 3 as can be
    _, exact = sp1(k, p, np.array([0.0, 2.0, 0.0]))
    assert not exact


# ------------------------------------------------------------------- families
def test_families_are_recognised(ur5, panda, paper_arm):
    assert ur5.kinematic_family.code == THREE_PARALLEL
    assert dh_robot(*KUKA).kinematic_family.code == WRIST_PARALLEL
    assert dh_robot(*PUMA).kinematic_family.code in (WRIST_PARALLEL, WRIST_MEETING)
    family = panda.kinematic_family
    assert (family.code, family.reversed, family.held_joint) == (WRIST_MEETING, True, 6)
    assert "joint 7 swept" in str(family)
    general = dh_robot(*GENERAL).kinematic_family
    assert not general.closed_form and str(general).startswith("general")
    if paper_arm.dof not in (6, 7):
        assert not paper_arm.kinematic_family.closed_form


def test_a_tool_beyond_the_last_joint_is_folded_in():
    tool = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([0.02, -0.01, 0.15]))
    robot = dh_robot(*KUKA, tool=tool)
    assert robot.kinematic_family.code == WRIST_PARALLEL
    check_all_solutions(robot, n=20, seed=5)


# ------------------------------------------------------------------- answers
def check_all_solutions(robot, n=30, seed=0):
    """solve(FK(q)) in closed form holds q among its solutions, each exact by Pinocchio's FK.

    ``distinct`` is small, so that near-singular twins (two solutions a few
    hundredths apart, which the default ``distinct`` merges) are both kept.
    """
    rng = np.random.default_rng(seed)
    for i in range(n):
        theta = rng.uniform(robot.lower, robot.upper)
        M = robot.fk(robot.q_from_theta(theta))
        result = pinik.solve(robot, M, all_solutions=True, distinct=1e-4)
        assert result.reached and result.method == "closed form"
        assert result.stats.stop_reason == "closed_form"
        found = np.array([robot.theta_from_q(s.q) for s in result.solutions])
        assert np.linalg.norm(wrapped(found - theta), axis=1).min() < 1e-6, f"target {i}"
        for s in result.solutions:
            perr, oerr = fk_errors(robot, s.q, M)
            assert perr < 1e-10 and oerr < 1e-10
            assert np.all(s.angles >= robot.lower - 1e-12) and np.all(
                s.angles <= robot.upper + 1e-12
            )


@pytest.mark.parametrize("arm", [KUKA, PUMA])
def test_spherical_wrist_arms_hold_every_configuration(arm):
    check_all_solutions(dh_robot(*arm), n=40, seed=3)


def test_closed_form_set_holds_the_global_search_set():
    """Every solution the global search finds is one of the closed form's (a second method)."""
    robot = dh_robot(*KUKA)
    rng = np.random.default_rng(11)
    for i in range(8):
        M = robot.fk(robot.q_from_theta(rng.uniform(robot.lower, robot.upper)))
        exact = pinik.solve(robot, M, all_solutions=True)
        search = pinik.solve(robot, M, all_solutions=True, method="global search", seed=i)
        assert search.method == "global search"
        A = np.array([robot.theta_from_q(s.q) for s in exact.solutions])
        for s in search.solutions:
            assert np.linalg.norm(wrapped(A - robot.theta_from_q(s.q)), axis=1).min() < 1e-5
        assert len(exact) >= len(search)


def test_one_solution_is_the_best_and_start_picks_the_nearest(ur5):
    rng = np.random.default_rng(4)
    q = ur5.random_configuration(rng)
    M = ur5.fk(q)
    every = pinik.solve(ur5, M, all_solutions=True)
    one = pinik.solve(ur5, M)
    assert one.method == "closed form" and len(one) == 1
    assert one.best.cost <= min(s.cost for s in every.solutions) + 1e-15
    start = every.solutions[-1].q
    near = pinik.solve(ur5, M, start=start)
    thetas = np.array([ur5.theta_from_q(s.q) for s in every.solutions])
    nearest = np.argmin(ur5.box.distance(thetas, ur5.theta_from_q(start)))
    assert ur5.box.distance(ur5.theta_from_q(near.best.q), thetas[nearest]) < 1e-6


def test_start_picks_the_nearest_free_answer_when_the_nearest_collides(ur5):
    """An obstacle on the elbow of the answer nearest the start: the nearest free one comes."""
    rng = np.random.default_rng(12)
    geom = ur5.geometry("collision")
    gdata, data = geom.createData(), ur5.model.createData()
    elbow = ur5.model.getJointId("elbow_joint")
    ball = coal.Sphere(0.06)

    def touches(q, centre):
        pin.updateGeometryPlacements(ur5.model, data, geom, gdata, q)
        for i, g in enumerate(geom.geometryObjects):
            if g.parentJoint == 0:
                continue
            Mg, result = gdata.oMg[i], coal.CollisionResult()
            coal.collide(
                g.geometry,
                coal.Transform3s(Mg.rotation, Mg.translation),
                ball,
                coal.Transform3s(np.eye(3), centre),
                coal.CollisionRequest(),
                result,
            )
            if result.isCollision():
                return True
        return False

    for _ in range(20):
        M = ur5.fk(ur5.random_configuration(rng))
        every = pinik.solve(ur5, M, all_solutions=True)
        start = every.solutions[0].q
        pin.forwardKinematics(ur5.model, data, start)
        centre = data.oMi[elbow].translation.copy()  # in the model's frame
        free = [s.q for s in every.solutions if not touches(s.q, centre)]
        if touches(start, centre) and free:
            break
    else:
        pytest.fail("no pose with a free answer beside the blocked one")
    world = pinik.World()
    world.add_sphere("ball", 0.06, ur5.base_placement.inverse() * pin.SE3(np.eye(3), centre))
    near = pinik.solve(ur5, M, start=start, world=world, self_collision=False)
    assert near.reached and near.method == "closed form"
    assert not touches(near.best.q, centre)
    gaps = [ur5.box.distance(ur5.theta_from_q(q), ur5.theta_from_q(start)) for q in free]
    got = ur5.box.distance(ur5.theta_from_q(near.best.q), ur5.theta_from_q(start))
    assert got <= min(gaps) + 1e-6


def test_bounded_joints_take_the_turn_inside_their_limits():
    """Whatever the angle's magnitude, a whole turn brings it inside, or none fits."""
    rng = np.random.default_rng(13)
    two_pi = 2 * PI
    for _ in range(300):
        low = rng.uniform(-2 * two_pi, two_pi)
        high = low + rng.uniform(0.1, 1.5 * two_pi)
        box = np.zeros((1, BOX_SIZE))
        box[0, BOX_LOWER], box[0, BOX_UPPER], box[0, BOX_CENTER] = low, high, (low + high) / 2
        angle = rng.uniform(-5 * two_pi, 5 * two_pi)
        row = np.array([angle])
        fits = any(low <= angle + two_pi * k <= high for k in range(-8, 9))
        assert _into_box(row, box) == fits
        if fits:
            assert low <= row[0] <= high
            assert abs(np.mod(row[0] - angle + PI, two_pi) - PI) < 1e-9


def test_a_search_box_keeps_the_answers_inside(ur5):
    rng = np.random.default_rng(6)
    theta = ur5.theta_from_q(ur5.random_configuration(rng))
    M = ur5.fk(ur5.q_from_theta(theta))
    box = Box(theta - 0.3, theta + 0.3, np.zeros(6, bool), theta)
    result = pinik.solve(ur5, M, all_solutions=True, box=box)
    assert result.reached and result.method == "closed form"
    for s in result.solutions:
        x = ur5.theta_from_q(s.q)
        assert np.all(x >= box.lower - 1e-9) and np.all(x <= box.upper + 1e-9)


def test_out_of_reach_is_flagged_with_a_closest_no_worse_than_the_search(ur5):
    M = pin.SE3(np.eye(3), np.array([2.0, 0.3, 0.4]))
    exact = pinik.solve(ur5, M)
    search = pinik.solve(ur5, M, method="global search", seed=1)
    assert not exact.reached and exact.status == "out_of_reach"
    assert exact.method == "closed form + global search"  # the search finds the closest
    assert np.isfinite(exact.best.cost)
    # the closest minimum lies in a flat valley: searches stop within 0.1 % of its cost
    assert exact.best.cost <= search.best.cost * (1 + 1e-3)
    perr, _ = fk_errors(ur5, exact.best.q, M)
    assert abs(perr - exact.best.position_error) < 1e-9


def test_method_is_checked_before_any_search(ur5):
    general = dh_robot(*GENERAL)
    M = general.fk(general.neutral())
    with pytest.raises(pinik.InvalidArgumentError, match="kinematic_family"):
        pinik.solve(general, M, method="closed form")
    with pytest.raises(pinik.InvalidArgumentError, match="method must be one of"):
        pinik.solve(ur5, ur5.fk(ur5.neutral()), method="analytic")
    assert pinik.solve(general, M).method == "global search"
    assert (
        pinik.solve(ur5, pinik.Target.position(np.array([0.3, 0.2, 0.4]))).method == "global search"
    )


# ------------------------------------------------------------------- redundant arms
def test_a_time_limit_cuts_the_seven_joint_sweep_and_says_so(panda):
    """A limit far below one sweep's refinement: fewer samples, every one exact, marked."""
    rng = np.random.default_rng(14)
    M = panda.fk(panda.q_from_theta(rng.uniform(panda.lower, panda.upper)))
    whole = pinik.solve(panda, M, all_solutions=True)
    cut = pinik.solve(panda, M, all_solutions=True, time_limit=1e-6)
    assert whole.stats.stop_reason == "closed_form"
    assert cut.method == "closed form" and cut.stats.stop_reason == "time_limit"
    assert cut.reached and 0 < len(cut) <= len(whole)
    for s in cut.solutions:
        perr, oerr = fk_errors(panda, s.q, M)
        assert perr < 1e-6 and oerr < 1e-6


def test_a_batch_asking_for_the_closed_form_is_checked_like_solve(ur5, paper_arm):
    M = paper_arm.fk(paper_arm.neutral())
    with pytest.raises(pinik.InvalidArgumentError, match="kinematic_family"):
        pinik.solve_many(paper_arm, [M], method="closed form", progress=False)
    targets = [ur5.fk(ur5.neutral()), pinik.Target.position(np.array([0.3, 0.2, 0.4]))]
    batch = pinik.solve_many(ur5, targets, method="closed form", workers=1, progress=False)
    assert batch[0].reached and batch[0].method == "closed form"
    assert isinstance(batch[1], pinik.ErrorResult) and "pose target" in batch[1].message


def test_a_seven_joint_arm_gets_its_curves_sampled_at_distinct(panda):
    rng = np.random.default_rng(8)
    u = pinik.PRESETS["precise"].distinct
    for i in range(3):
        theta = rng.uniform(panda.lower, panda.upper)
        M = panda.fk(panda.q_from_theta(theta))
        result = pinik.solve(panda, M, all_solutions=True)
        assert result.reached and result.method == "closed form"
        found = np.array([panda.theta_from_q(s.q) for s in result.solutions])
        # the configuration the pose came from lies on a sampled curve
        assert panda.box.distance(found, theta).min() < u
        for s in result.solutions:
            perr, oerr = fk_errors(panda, s.q, M)
            assert perr < 1e-10 and oerr < 1e-10
        search = pinik.solve(panda, M, all_solutions=True, method="global search", seed=i)
        near = [panda.box.distance(found, panda.theta_from_q(s.q)).min() for s in search.solutions]
        assert np.mean(np.array(near) < 1.5 * u) >= 0.95


def test_rotation_angles_are_resolved_down_to_rounding():
    """The kernels' log3 measures tiny angles exactly (arccos alone stops near 1e-8)."""
    from pinik.kernels.kinematics import log3

    rng = np.random.default_rng(2)
    out = np.empty(3)
    for angle in (1e-12, 1e-10, 1e-8, 1e-6, 1e-3, 1.0, 3.0, PI - 1e-6):
        w = unit(rng.normal(size=3)) * angle
        R = pin.exp3(w)
        theta = log3(np.ascontiguousarray(R), out)
        assert abs(theta - angle) <= 1e-9 * angle + 1e-15
        assert np.allclose(out, pin.log3(R), rtol=1e-6, atol=1e-15)


def test_closed_form_errors_are_measured_at_rounding_level(ur5):
    rng = np.random.default_rng(12)
    for _ in range(10):
        M = ur5.fk(ur5.random_configuration(rng))
        for s in pinik.solve(ur5, M, all_solutions=True).solutions:
            assert s.position_error < 1e-12 and s.orientation_error < 1e-12


@pytest.mark.parametrize(
    "name", ["abb_irb120", "kuka_kr6_r900_sixx", "fanuc_lrmate200id", "staubli_tx2_60", "ur10"]
)
def test_industrial_arms_hold_every_configuration(name):
    robot = pinik.load_robot(name, tip="tool0")
    assert robot.kinematic_family.closed_form
    check_all_solutions(robot, n=15, seed=7)


def test_a_wrist_singularity_gets_its_family_sampled(ur5):
    """At q5 = 0 joints 4 and 6 turn as one: a curve of solutions, which the search samples."""
    rng = np.random.default_rng(9)
    theta = rng.uniform(ur5.lower, ur5.upper)
    theta[4] = 0.0
    M = ur5.fk(ur5.q_from_theta(theta))
    every = pinik.solve(ur5, M, all_solutions=True, seed=0)
    assert every.reached and every.method == "closed form + global search"
    assert len(every) > 8  # more than the eight isolated solutions a regular pose has
    for s in every.solutions:
        perr, oerr = fk_errors(ur5, s.q, M)
        assert perr < 1e-6 and oerr < 1e-6
    one = pinik.solve(ur5, M)
    assert one.reached and one.method == "closed form"
    # its answers are not all there is: none free among them would not mean none is
    problem = make_problem(ur5, M, SolveOptions.of())
    assert not exact_search(problem, SolveOptions.of()).exhaustive
    theta[4] = 0.4
    regular = make_problem(ur5, ur5.fk(ur5.q_from_theta(theta)), SolveOptions.of())
    assert exact_search(regular, SolveOptions.of()).exhaustive
