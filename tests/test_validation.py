"""Never wrong in silence: checkpoints keyed by their work, honest time limits, checked inputs.

Answers are checked with Pinocchio's own forward kinematics, not with pinik's flags.
"""

import os
import textwrap
import time
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from helpers import interrupted_run

import pinik
from pinik.batch.solve import solve_many
from pinik.core.box import Box
from pinik.core.errors import CheckpointMismatchError, InvalidArgumentError, InvalidTargetError
from pinik.model import urdfgen


def _fk_position(r, q):
    """Tip position by plain Pinocchio (no pinik code), in the robot's base frame."""
    data = r.model.createData()
    pin.framesForwardKinematics(r.model, data, q)
    return (r.base_placement.inverse() * data.oMf[r.model.getFrameId(r.tip)]).translation


def _planar_urdf(l1=0.5, l2=0.3) -> str:
    links = [
        yourdfpy.Link(name=n, inertial=urdfgen.inertial()) for n in ("base", "l1", "l2", "tip")
    ]
    limit = yourdfpy.Limit(effort=1, velocity=1, lower=-np.pi, upper=np.pi)
    joints = [
        yourdfpy.Joint(
            name="j1",
            type="revolute",
            parent="base",
            child="l1",
            origin=np.eye(4),
            axis=np.array([0, 0, 1.0]),
            limit=limit,
        ),
        yourdfpy.Joint(
            name="j2",
            type="revolute",
            parent="l1",
            child="l2",
            origin=urdfgen.placement((l1, 0, 0)),
            axis=np.array([0, 0, 1.0]),
            limit=limit,
        ),
        yourdfpy.Joint(
            name="tip_joint",
            type="fixed",
            parent="l2",
            child="tip",
            origin=urdfgen.placement((l2, 0, 0)),
        ),
    ]
    return urdfgen.to_xml(yourdfpy.Robot(name="planar", links=links, joints=joints))


def _long_chain_urdf(n=60, link=0.05) -> str:
    """A serial chain of n revolute joints (alternating z and y axes)."""
    names = ["base", *(f"l{k}" for k in range(1, n + 1)), "tip"]
    links = [yourdfpy.Link(name=x, inertial=urdfgen.inertial()) for x in names]
    limit = yourdfpy.Limit(effort=1, velocity=1, lower=-2.0, upper=2.0)
    joints = [
        yourdfpy.Joint(
            name=f"j{k + 1}",
            type="revolute",
            parent=names[k],
            child=names[k + 1],
            origin=urdfgen.placement((0, 0, link if k else 0.0)),
            axis=np.array([0, 0, 1.0]) if k % 2 == 0 else np.array([0, 1.0, 0]),
            limit=limit,
        )
        for k in range(n)
    ]
    joints.append(
        yourdfpy.Joint(
            name="tip_joint",
            type="fixed",
            parent=names[n],
            child="tip",
            origin=urdfgen.placement((0, 0, link)),
        )
    )
    return urdfgen.to_xml(yourdfpy.Robot(name="long", links=links, joints=joints))


def _pose_targets(r, n, seed):
    rng = np.random.default_rng(seed)
    return [pinik.Target.pose(r.fk(r.random_configuration(rng))) for _ in range(n)]


# ------------------------------------------------------------------ checkpoints
def _on_target(r, results, targets, tol=1e-5):
    for res, t in zip(results, targets):
        assert res.reached
        assert np.linalg.norm(_fk_position(r, res.best.q) - t.position_goal) <= tol


def test_checkpoint_refuses_other_work_and_resumes_its_own(ur5, tmp_path):
    folder = tmp_path / "ck"
    targets = _pose_targets(ur5, 12, seed=0)
    kw = dict(workers=1, chunk_size=4, progress=False, checkpoint=folder)
    first = solve_many(ur5, targets, **kw)
    _on_target(ur5, first, targets)

    others = _pose_targets(ur5, 12, seed=1)
    with pytest.raises(CheckpointMismatchError, match="targets") as info:
        solve_many(ur5, others, **kw)
    assert "another folder" in str(info.value) and "delete" in str(info.value)
    assert isinstance(info.value, ValueError) and isinstance(info.value, pinik.PinikError)
    with pytest.raises(CheckpointMismatchError, match="settings"):
        solve_many(ur5, targets, tolerance=1e-3, **kw)
    with pytest.raises(CheckpointMismatchError, match="settings"):
        solve_many(ur5, targets, preset="paper", **kw)
    with pytest.raises(CheckpointMismatchError, match="seed"):
        solve_many(ur5, targets, seed=3, **kw)
    with pytest.raises(CheckpointMismatchError, match="several"):
        solve_many(ur5, targets, all_solutions=True, **kw)

    # the same work resumes: a lost chunk is solved again, the others are read back
    (folder / "chunk_000001.npz").unlink()
    again = solve_many(ur5, targets, **kw)
    for a, b in zip(first, again):
        assert np.array_equal(a.best.q, b.best.q)
    _on_target(ur5, again, targets)
    # and the refused calls solved their own targets correctly in a fresh folder
    fresh = solve_many(ur5, others, workers=1, progress=False, checkpoint=tmp_path / "ck2")
    _on_target(ur5, fresh, others)


def test_checkpoint_tells_urdf_text_robots_apart(tmp_path):
    short, long_ = (
        pinik.load_robot(_planar_urdf(0.5, 0.3)),
        pinik.load_robot(_planar_urdf(0.9, 0.3)),
    )
    assert short.name == long_.name  # both "URDF text": the name cannot tell them apart
    targets = [pinik.Target.position([0.6, 0.3, 0.0]), pinik.Target.position([0.5, 0.45, 0.0])]
    kw = dict(workers=1, progress=False, checkpoint=tmp_path / "ck")
    solve_many(short, targets, **kw)
    with pytest.raises(CheckpointMismatchError, match="model"):
        solve_many(long_, targets, **kw)
    res = solve_many(long_, targets, workers=1, progress=False, checkpoint=tmp_path / "other")
    _on_target(long_, res, targets, tol=1e-6)


def test_checkpoint_folder_without_its_key_is_refused(ur5, tmp_path):
    folder = tmp_path / "ck"
    targets = _pose_targets(ur5, 4, seed=0)
    solve_many(ur5, targets, workers=1, progress=False, checkpoint=folder)
    (folder / "batch.json").write_text('{"targets": 4}')  # a folder of an older format
    with pytest.raises(CheckpointMismatchError):
        solve_many(ur5, targets, workers=1, progress=False, checkpoint=folder)
    (folder / "batch.json").unlink()
    with pytest.raises(CheckpointMismatchError, match="batch.json"):
        solve_many(ur5, targets, workers=1, progress=False, checkpoint=folder)


# ------------------------------------------------------------------ time limits
def _within(call, limit, tries=2):
    """Run ``call`` (after a warm-up) until its wall time is within 1.5·limit + slack."""
    call()  # compiles / loads the numba kernels
    allowed = 1.5 * limit + 0.03
    for _ in range(tries):
        began = time.perf_counter()
        out = call()
        wall = time.perf_counter() - began
        if wall <= allowed:
            return out, wall
    pytest.fail(f"{wall:.3f} s for a time limit of {limit} s (allowed {allowed:.3f} s)")


def _distinct(r, solutions, u):
    thetas = np.array([r.theta_from_q(s.q) for s in solutions])
    for i in range(1, len(thetas)):
        assert np.all(r.distance(thetas[:i], thetas[i]) >= u - 1e-12)


@pytest.mark.parametrize("limit", [0.05, 0.2])
def test_all_solutions_of_a_redundant_position_target_keep_the_time_limit(panda, limit):
    target = pinik.Target.position([0.4, 0.1, 0.5])
    res, wall = _within(
        lambda: pinik.solve(panda, target, all_solutions=True, time_limit=limit, seed=1), limit
    )
    # the limit stops the search, or the search ends on its own budget first
    assert res.stats.stop_reason in ("time_limit", "max_rounds", "max_local"), res.stats
    assert len(res.solutions) > 10
    assert res.stats.elapsed <= wall and res.stats.elapsed >= 0.7 * wall  # the call's true time
    _distinct(panda, res.solutions, 0.2)
    for s in res.solutions[::7]:
        assert np.linalg.norm(_fk_position(panda, s.q) - target.position_goal) <= 1e-6


def test_sixty_joint_chain_keeps_the_time_limit():
    r = pinik.load_robot(_long_chain_urdf(60))
    assert r.dof == 60
    M = r.fk(r.random_configuration(np.random.default_rng(0)))
    target = pinik.Target.pose(M)
    res, _ = _within(
        lambda: pinik.solve(r, target, all_solutions=True, time_limit=0.1, seed=2), 0.1
    )
    assert res.reached and len(res.solutions) > 1
    _distinct(r, res.solutions, 0.2)
    assert np.linalg.norm(_fk_position(r, res.best.q) - M.translation) <= 1e-6


def _stretched_goals(hand, seed):
    """Fingertips of a random posture, pulled 5 cm further apart per digit: out of reach."""
    rng = np.random.default_rng(seed)
    q = hand.lower + rng.uniform(0.05, 0.7, size=hand.nq) * (hand.upper - hand.lower)
    wrist = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.2, size=3))
    return hand.fingertips(q, wrist) + np.array([0.05, 0.0, 0.0]) * np.arange(5)[:, None]


@pytest.mark.parametrize("limit", [0.01, 0.05])
def test_grasp_keeps_short_time_limits(limit):
    hand = pinik.load_hand("human_hand")
    for seed in (2, 3, 5):
        goals = _stretched_goals(hand, seed)
        g, _ = _within(
            lambda g=goals: pinik.grasp(hand, g[0], g[1:], seed=0, time_limit=limit), limit
        )
        assert not g.reached  # and the closest posture found is a real one:
        assert np.all(g.q >= hand.lower - 1e-12) and np.all(g.q <= hand.upper + 1e-12)
        errors = np.linalg.norm(hand.fingertips(g.q, g.wrist) - goals, axis=1)
        assert np.allclose(errors, g.fingertip_errors)


def test_track_keeps_its_time_limit(ur5):
    q0 = ur5.random_configuration(np.random.default_rng(0))
    p0 = ur5.fk(q0).translation
    points = [p0 + [0.0, 0.3 * s, 0.1 * s] for s in np.linspace(0, 1, 20)]  # partly out of reach
    res, _ = _within(lambda: pinik.track(ur5, points, seed=1, time_limit=0.05), 0.05)
    assert res.stop_reason == "time_limit" and not res.all_reached
    for q, t, ok in zip(res.q, points, res.reached):  # what is marked reached is reached
        if ok:
            assert np.linalg.norm(_fk_position(ur5, q) - t) <= 1e-6


# ------------------------------------------------------------------ boxes and targets
def test_nan_box_is_refused(ur5):
    target = pinik.Target.position([0.3, 0.2, 0.4])
    whole = Box.from_array(ur5.chain.box)
    nan = np.full(ur5.dof, np.nan)
    with pytest.raises(InvalidArgumentError, match="box"):
        pinik.solve(ur5, target, box=replace(whole, lower=nan))
    for n in (2, ur5.dof + 1):  # one row per joint
        with pytest.raises(InvalidArgumentError, match="box"):
            pinik.solve(ur5, target, box=Box(np.zeros(n), np.ones(n), np.zeros(n), np.zeros(n)))
    lower, upper = whole.lower.copy(), whole.upper.copy()
    lower[1], upper[1] = whole.upper[1], whole.lower[1]  # lower above upper
    with pytest.raises(InvalidArgumentError, match="lower"):
        pinik.solve(ur5, target, box=replace(whole, lower=lower, upper=upper))
    periodic = np.zeros(ur5.dof, bool)
    periodic[2] = True  # a bounded joint with less than a full turn around the centre
    center = whole.center.copy()
    center[2] = whole.upper[2] - 1.0
    with pytest.raises(InvalidArgumentError, match="periodic"):
        pinik.solve(ur5, target, box=replace(whole, periodic=periodic, center=center))
    lower, upper = whole.lower.copy(), whole.upper.copy()
    lower[0], upper[0] = 10.0, 11.0  # beyond the joint's limits: nothing left
    with pytest.raises(InvalidArgumentError, match="limits"):
        pinik.solve(ur5, target, box=replace(whole, lower=lower, upper=upper))
    with pytest.raises(InvalidArgumentError, match="box"):
        pinik.solve(ur5, target, box="all")
    with pytest.raises(InvalidArgumentError):
        Box(np.array([0.0, np.nan]), np.ones(2), np.zeros(2, bool), np.zeros(2))


def test_box_is_cut_at_the_limits_and_answers_stay_inside(panda):
    q = panda.random_configuration(np.random.default_rng(4))
    theta = panda.theta_from_q(q)
    target = pinik.Target.position(_fk_position(panda, q))
    lower, upper = theta - 0.3, theta + 0.3
    lower[0], upper[0] = -10.0, 10.0  # wider than the joint's range: cut there
    box = Box(lower, upper, np.zeros(panda.dof, bool), theta)
    res = pinik.solve(panda, target, box=box, seed=0)
    assert res.reached
    t = panda.theta_from_q(res.best.q)
    assert np.all(t >= np.maximum(lower, panda.lower) - 1e-12)
    assert np.all(t <= np.minimum(upper, panda.upper) + 1e-12)
    assert np.linalg.norm(_fk_position(panda, res.best.q) - target.position_goal) <= 1e-6


def test_box_as_an_array_is_deprecated_and_gives_the_same_answer(panda):
    q = panda.random_configuration(np.random.default_rng(4))
    theta = panda.theta_from_q(q)
    target = pinik.Target.position(_fk_position(panda, q))
    array = np.column_stack([theta - 0.3, theta + 0.3, np.zeros(panda.dof), theta])
    with pytest.warns(DeprecationWarning, match="Box"):
        old = pinik.solve(panda, target, box=array, seed=0)
    new = pinik.solve(panda, target, box=Box.from_array(array), seed=0)
    assert np.array_equal(old.best.q, new.best.q) and old.reached == new.reached
    array[2, 2] = 0.5  # the array layout's own checks still hold
    with pytest.warns(DeprecationWarning), pytest.raises(InvalidArgumentError, match="periodic"):
        pinik.solve(panda, target, box=array)


def test_plain_target_constructor_checks_like_the_classmethods():
    kind = pinik.TargetKind
    with pytest.raises(InvalidTargetError, match="NaN"):
        pinik.Target(kind.POSITION, np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(InvalidTargetError, match="shape"):
        pinik.Target(kind.POSITION, np.zeros(2))
    with pytest.raises(InvalidTargetError, match="rotation"):
        pinik.Target(kind.POSE, np.zeros(3))
    with pytest.raises(InvalidTargetError, match="not a rotation"):
        pinik.Target(kind.POSE, np.zeros(3), np.ones((3, 3)))
    with pytest.raises(InvalidTargetError, match="no rotation_goal"):
        pinik.Target(kind.POSITION, np.zeros(3), np.eye(3))
    with pytest.raises(InvalidTargetError, match="non-zero"):
        pinik.Target(kind.UPRIGHT, np.zeros(3), axis=np.zeros(3))
    with pytest.raises(InvalidTargetError, match="kind"):
        pinik.Target("sideways", np.zeros(3))
    t = pinik.Target(kind.UPRIGHT, [0.1, 0.2, 0.3], axis=[0, 0, 2.0])
    ref = pinik.Target.upright([0.1, 0.2, 0.3])
    assert np.array_equal(t.goal, ref.goal) and np.array_equal(t.axis, [0, 0, 1.0])


def test_upright_axis_with_huge_entries_is_a_direction(ur5):
    t = pinik.Target.upright([0.3, 0.2, 0.4], axis=(1e200, 1e200, 0))
    assert np.allclose(t.axis, [2**-0.5, 2**-0.5, 0.0])
    assert np.allclose(pinik.Target.upright([0, 0, 0], axis=(1e-310, 0, 0)).axis, [1, 0, 0])
    for axis in ((0, 0, 0), (np.nan, 0, 1), (np.inf, 0, 0)):
        with pytest.raises(InvalidTargetError):
            pinik.Target.upright([0, 0, 0], axis=axis)
    res = pinik.solve(ur5, t, seed=0)
    assert res.reached
    M = ur5.fk(res.best.q)
    assert M.rotation[:, 2] @ t.axis == pytest.approx(1.0, abs=1e-9)


# ------------------------------------------------------------------ arguments
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"time_limit": "1"}, "time_limit"),
        ({"time_limit": True}, "time_limit"),
        ({"time_limit": float("nan")}, "time_limit"),
        ({"max_solutions": "3"}, "max_solutions"),
        ({"max_solutions": True}, "max_solutions"),
        ({"max_solutions": 2.5}, "max_solutions"),
        ({"all_solutions": "yes"}, "all_solutions"),
        ({"seed": -1}, "seed"),
        ({"seed": float("nan")}, "seed"),
        ({"seed": True}, "seed"),
        ({"seed": "7"}, "seed"),
        ({"seed": 2**64}, "seed"),
        ({"tolerance": True}, "tolerance"),
        ({"tolerance": "0.01"}, "tolerance"),
        ({"distinct": -0.1}, "distinct"),
    ],
)
def test_solve_arguments_raise_one_clear_error(ur5, kwargs, match):
    target = pinik.Target.position([0.3, 0.2, 0.4])
    with pytest.raises(InvalidArgumentError, match=match) as info:
        pinik.solve(ur5, target, **kwargs)
    assert isinstance(info.value, ValueError)


def test_whole_number_arguments_still_accept_numpy_and_integral_floats(ur5):
    target = pinik.Target.pose(ur5.fk(ur5.random_configuration(np.random.default_rng(1))))
    a = pinik.solve(
        ur5, target, max_solutions=np.int64(3), seed=np.uint32(5), time_limit=np.float32(1)
    )
    b = pinik.solve(ur5, target, max_solutions=3.0, seed=5)
    assert a.reached and b.reached and len(a.solutions) == len(b.solutions) == 3


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"workers": 0}, "workers"),
        ({"workers": "2"}, "workers"),
        ({"chunk_size": 0}, "chunk_size"),
        ({"chunk_size": 2.5}, "chunk_size"),
        ({"max_solutions": "3"}, "max_solutions"),
        ({"seed": -1}, "seed"),
        ({"seed": None}, "seed"),
        ({"retries": -1}, "retries"),
        ({"all_solutions": 1}, "all_solutions"),
        ({"tolerance": True}, "tolerance"),
    ],
)
def test_solve_many_arguments(ur5, kwargs, match):
    targets = _pose_targets(ur5, 3, seed=0)
    with pytest.raises(InvalidArgumentError, match=match):
        solve_many(ur5, targets, progress=False, **{"workers": 1, **kwargs})


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"time_limit": "1"}, "time_limit"),
        ({"k_best": 0}, "k_best"),
        ({"k_best": "3"}, "k_best"),
        ({"seed": -1}, "seed"),
        ({"l_c": "0.1"}, "l_c"),
        ({"m": -1.0}, "m"),
        ({"tunnel": 3}, "tunnel"),
    ],
)
def test_track_arguments(ur5, kwargs, match):
    with pytest.raises(InvalidArgumentError, match=match):
        pinik.track(ur5, [[0.3, 0.2, 0.4], [0.3, 0.25, 0.4]], **kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"time_limit": "1"}, "time_limit"),
        ({"time_limit": 0}, "time_limit"),
        ({"seed": -1}, "seed"),
        ({"tolerance": "1e-4"}, "tolerance"),
        ({"candidates": 0}, "candidates"),
        ({"restarts": -1}, "restarts"),
        ({"fallback_time": float("nan")}, "fallback_time"),
    ],
)
def test_grasp_arguments(kwargs, match):
    hand = pinik.load_hand("human_hand")
    with pytest.raises(InvalidArgumentError, match=match):
        pinik.grasp(hand, np.zeros(3), np.full((4, 3), 0.05), **kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"seed": -1}, "seed"),
        ({"max_solutions": 0}, "max_solutions"),
        ({"orientations": "4"}, "orientations"),
        ({"orientations": np.eye(3)}, "orientations"),
        ({"resolution": 1e-9}, "cells"),
        ({"resolution": (2, 2, 2.5)}, "counts"),
        ({"workers": 0}, "workers"),
    ],
)
def test_reachability_arguments(kwargs, match):
    arm = pinik.load_robot(_planar_urdf())
    region = ([-0.9, -0.9, 0.0], [0.9, 0.9, 0.0])
    with pytest.raises(InvalidArgumentError, match=match):
        pinik.reachability(arm, region, **{"resolution": (3, 3, 1), "progress": False, **kwargs})


def test_settings_refuse_booleans_and_strings():
    wrong = [
        ("tolerance", True),
        ("max_rounds", "3"),
        ("samples_per_round", 0),
        ("keep_fraction", 2.0),
        ("sigma", float("nan")),
        ("metric", 3),
    ]
    for name, value in wrong:
        with pytest.raises(InvalidArgumentError, match=name):
            pinik.Settings(**{name: value})
    # a cached override with the value 1 is not the answer to True
    from pinik.ik.settings import resolve_settings

    assert resolve_settings(None, tolerance=1).tolerance == 1.0
    with pytest.raises(InvalidArgumentError):
        resolve_settings(None, tolerance=True)


# ------------------------------------------------------------------ Ctrl-C
_INTERRUPTED = textwrap.dedent(
    """
    import sys
    import numpy as np
    import pinik

    robot = pinik.load_robot("ur5", tip="tool0")
    rng = np.random.default_rng(0)
    targets = [pinik.Target.pose(robot.fk(robot.random_configuration(rng))) for _ in range(4000)]
    pinik.solve_many(robot, targets[:2], all_solutions=True, workers=1, progress=False)
    print("ready", flush=True)
    out = pinik.solve_many(
        robot, targets, all_solutions=True, workers=2, chunk_size=4, progress=False,
        checkpoint=sys.argv[1],
    )
    done = sum(r is not None for r in out)
    print("done", done, len(out), flush=True)
    """
)


@pytest.mark.skipif(os.name != "posix", reason="process groups and SIGINT")
def test_ctrl_c_stops_the_batch_quietly_and_returns_what_is_done(tmp_path):
    code, out, err = interrupted_run(_INTERRUPTED, tmp_path / "chunks", timeout=20)
    assert code == 0, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    _, done, total = out.split()
    assert 0 < int(done) < int(total) == 4000
