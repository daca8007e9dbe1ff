"""Array targets, BatchResult, Pool, track_many and grasp_many: the same answers as one by one."""

import os
import signal
import textwrap

import numpy as np
import pinocchio as pin
import pytest
from grasp_check import hand, reachable_goals
from helpers import interrupted_run

import pinik
from pinik.parallel.pool import use_processes


def _poses(robot, n, seed=0):
    rng = np.random.default_rng(seed)
    return np.array([robot.fk(robot.random_configuration(rng)).homogeneous for _ in range(n)])


def _same(a, b):
    assert a.reached == b.reached and len(a.solutions) == len(b.solutions)
    assert np.array_equal(a.best.q, b.best.q)
    assert a.best.position_error == b.best.position_error
    assert a.best.orientation_error == b.best.orientation_error
    for s, t in zip(a.solutions, b.solutions):
        assert np.array_equal(s.q, t.q)


# ---------------------------------------------------------------- Targets
def test_array_targets_are_the_targets_one_by_one(ur5):
    T = _poses(ur5, 30)
    T[4, :3, :3] += 1e-9  # slightly off a rotation: re-orthonormalised as Target.pose does
    poses = pinik.Targets.poses(T)
    assert len(poses) == 30 and "30 pose" in repr(poses)
    for i in range(30):
        one = pinik.Target.pose(T[i, :3, 3], T[i, :3, :3])
        assert np.array_equal(poses.goals[i], one.goal)
        assert np.array_equal(poses[i].goal, one.goal)
        assert np.array_equal(poses[i].rotation_goal, one.rotation_goal)
    P = T[:, :3, 3]
    positions = pinik.Targets.positions(P)
    for i in range(30):
        assert np.array_equal(positions[i].goal, pinik.Target.position(P[i]).goal)
    axes = np.random.default_rng(1).normal(size=(30, 3))
    upright = pinik.Targets.upright(P, axis=axes, body_axis=(1.0, 0.0, 0.0))
    for i in range(30):
        one = pinik.Target.upright(P[i], axis=axes[i], body_axis=(1, 0, 0))
        assert np.array_equal(upright.goals[i], one.goal)
    assert isinstance(poses[3:7], pinik.Targets) and len(poses[3:7]) == 4
    assert np.array_equal(pinik.Targets.of([poses[2], pin.SE3(T[5])]).goals[1], poses.goals[5])
    with pytest.raises(IndexError):
        poses[30]


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda T: pinik.Targets.poses(T[:, :3, :3]), r"shape \(n, 4, 4\)"),
        (
            lambda T: pinik.Targets.poses(np.where(np.arange(4)[:, None, None] == 2, np.nan, T)),
            r"\[2\] contains NaN",
        ),
        (
            lambda T: pinik.Targets.poses(T * np.array([1.1, 1.1, 1.1, 1.0])[None, :, None]),
            "rotation 0 is not a rotation",
        ),
        (lambda T: pinik.Targets.poses(T * 1.1), "pose 0 is not a rigid motion"),
        (lambda T: pinik.Targets.poses(T @ np.diag([1.0, 1, -1, 1])), "rotation 0 .*reflection"),
        (lambda T: pinik.Targets.positions(T[:, :2, 3]), r"shape \(n, 3\)"),
        (lambda T: pinik.Targets.upright(T[:, :3, 3], axis=np.zeros(3)), "zero direction"),
        (lambda T: pinik.Targets.upright(T[:, :3, 3], axis=np.ones((3, 3))), r"\(4, 3\)"),
        (lambda T: pinik.Targets.of([1, 2]), r"targets\[0\]: target must be a pinik.Target"),
    ],
)
def test_bad_array_targets_name_the_row(ur5, make, match):
    T = _poses(ur5, 4)
    with pytest.raises(pinik.InvalidTargetError, match=match):
        make(T)


def test_a_raw_array_of_poses_is_taken_and_other_shapes_are_refused(ur5):
    T = _poses(ur5, 3)
    raw = pinik.solve_many(ur5, T, workers=1, progress=False)
    wrapped = pinik.solve_many(ur5, pinik.Targets.poses(T), workers=1, progress=False)
    assert np.array_equal(raw.q, wrapped.q) and raw.reached.all()
    with pytest.raises(pinik.InvalidArgumentError, match=r"\(n, 4, 4\) poses or \(n, 3\)"):
        pinik.solve_many(ur5, T[:, :3], progress=False)


# ------------------------------------------------------------ BatchResult
@pytest.mark.parametrize("workers", [None, 1, 2])
def test_batch_of_arrays_equals_one_by_one(ur5, workers):
    T = _poses(ur5, 60, seed=2)
    targets = pinik.Targets.poses(T)
    batch = pinik.solve_many(ur5, targets, seed=9, workers=workers, chunk_size=16, progress=False)
    assert isinstance(batch, pinik.BatchResult) and len(batch) == 60
    for i in range(60):
        one = pinik.solve(ur5, targets[i], seed=9 + i)
        _same(batch[i], one)
        assert np.array_equal(batch.q[i], one.best.q) and batch.reached[i] == one.reached
        assert batch.position_error[i] == one.best.position_error
        assert batch.solution_counts[i] == len(one.solutions)
        assert batch.stop_reasons[i] == one.stats.stop_reason
        assert batch.stats["local_searches"][i] == one.stats.local_searches
    # independently: Pinocchio's FK of every reached configuration is on its target
    assert batch.reached.all()
    for i in range(60):
        M = ur5.fk(batch.q[i])
        assert np.linalg.norm(M.translation - T[i, :3, 3]) <= 1e-4 + 1e-12
        assert np.linalg.norm(pin.log3(M.rotation.T @ T[i, :3, :3])) <= 1e-4 + 1e-12
    assert batch.done.all() and not batch.interrupted and batch.errors == {}
    assert "60 reached" in repr(batch)


def test_unreachable_and_bad_entries_are_flagged_in_the_arrays(ur5):
    near, far = pinik.Target.position([0.3, 0.1, 0.4]), pinik.Target.position([5.0, 0.0, 0.0])
    targets = [near, "no target", far, pinik.Target.position([0.2, 0.3, 0.3])]
    batch = pinik.solve_many(ur5, targets, workers=1, progress=False)
    assert batch.reached.tolist() == [True, False, False, True]
    assert isinstance(batch[1], pinik.ErrorResult) and "Target" in batch.errors[1]
    assert np.isnan(batch.q[1]).all() and batch.solution_counts[1] == 0
    far = batch[2]
    assert far.status == "out_of_reach" and far.solutions == () and far.best.position_error > 4
    assert batch.solution_counts[2] == 0 and batch.position_error[2] == far.best.position_error
    assert batch[0].target is targets[0]  # a list's targets come back as given


def test_several_solutions_in_arrays(ur5):
    targets = pinik.Targets.poses(_poses(ur5, 4, seed=5))
    batch = pinik.solve_many(
        ur5, targets, all_solutions=True, workers=1, chunk_size=2, progress=False
    )
    for i in range(4):
        one = pinik.solve(ur5, targets[i], all_solutions=True, seed=i)
        _same(batch[i], one)
        assert batch.solution_counts[i] == len(one.solutions) > 1
        assert np.array_equal(batch.q[i], one.best.q)  # the arrays hold the best solution
        assert batch.position_error[i] == one.best.position_error
        assert np.array_equal(batch.solutions(i), np.array([s.q for s in one.solutions]))


def test_checkpoint_of_arrays_resumes_to_the_same_answers(ur5, tmp_path):
    targets = pinik.Targets.positions(_poses(ur5, 50, seed=4)[:, :3, 3])
    folder = tmp_path / "ck"
    kw = dict(workers=1, chunk_size=12, checkpoint=folder, progress=False)
    first = pinik.solve_many(ur5, targets, **kw)
    chunks = sorted(folder.glob("chunk_*.npz"))
    assert len(chunks) == 5
    chunks[2].unlink()
    chunks[4].write_bytes(b"torn")  # a write cut short: solved again
    again = pinik.solve_many(ur5, targets, **kw)
    for name in ("reached", "q", "position_error", "solution_counts"):
        assert np.array_equal(getattr(first, name), getattr(again, name), equal_nan=True)
    assert list(again.stop_reasons) == list(first.stop_reasons)
    with pytest.raises(pinik.CheckpointMismatchError, match="targets"):
        pinik.solve_many(ur5, targets[:49], **kw)


def test_a_checkpoint_keeps_its_chunks_when_resumed_with_other_workers(ur5, tmp_path):
    targets = pinik.Targets.poses(_poses(ur5, 40, seed=12))
    folder = tmp_path / "ck"
    first = pinik.solve_many(ur5, targets, workers=1, checkpoint=folder, progress=False)
    assert first.resumed == 0
    # other workers would cut other chunks: the folder's own are kept, nothing is solved again
    again = pinik.solve_many(ur5, targets, workers=3, checkpoint=folder, progress=False)
    assert again.resumed == 40 and np.array_equal(first.q, again.q)


def test_all_solutions_as_one_array(ur5):
    targets = pinik.Targets.poses(_poses(ur5, 5, seed=13))
    for several in (True, False):
        batch = pinik.solve_many(ur5, targets, all_solutions=several, workers=1, progress=False)
        q, offsets = batch.all_solutions()
        assert offsets[-1] == len(q) == batch.solution_counts.sum()
        for i in range(5):
            assert np.array_equal(q[offsets[i] : offsets[i + 1]], batch.solutions(i))


def test_the_decision_rule():
    assert not use_processes(100, 30e-6, 2)  # 3 ms of work: starting processes costs more
    assert use_processes(100_000, 30e-6, 2)  # 3 s: two processes win
    assert not use_processes(100_000, 30e-6, 1)
    assert not use_processes(0, 1.0, 8)


# -------------------------------------------------------------------- Pool
def test_a_pool_serves_several_robots_and_batches(ur5, panda):
    u = pinik.Targets.poses(_poses(ur5, 40, seed=6))
    p = pinik.Targets.positions(_poses(panda, 40, seed=7)[:, :3, 3])
    with pinik.Pool(2) as pool:
        assert "not started" in repr(pool)
        pool.start()
        assert "running" in repr(pool)
        a = pinik.solve_many(ur5, u, pool=pool, chunk_size=8, progress=False)
        b = pinik.solve_many(panda, p, seed=3, chunk_size=8, progress=False, pool=pool)
        c = pinik.solve_many(ur5, u, pool=pool, all_solutions=True, chunk_size=8, progress=False)
    assert "closed" in repr(pool)
    for i in range(0, 40, 7):
        _same(a[i], pinik.solve(ur5, u[i], seed=i))
        _same(b[i], pinik.solve(panda, p[i], seed=3 + i))
        _same(c[i], pinik.solve(ur5, u[i], all_solutions=True, seed=i))
    with pytest.raises(pinik.InvalidArgumentError, match="closed"):
        pinik.solve_many(ur5, u, pool=pool, progress=False)


def test_pool_arguments_are_checked(ur5):
    u = pinik.Targets.poses(_poses(ur5, 2))
    with pinik.Pool(1) as pool:
        with pytest.raises(pinik.InvalidArgumentError, match="workers .* pool"):
            pinik.solve_many(ur5, u, pool=pool, workers=2, progress=False)
    with pytest.raises(pinik.InvalidArgumentError, match="pinik.Pool"):
        pinik.solve_many(ur5, u, pool="two", progress=False)
    with pytest.raises(pinik.InvalidArgumentError, match="workers"):
        pinik.Pool(0)


def test_a_pool_whose_worker_dies_reruns_its_chunks_and_goes_on(ur5):
    import threading

    u = pinik.Targets.poses(_poses(ur5, 200, seed=8))
    with pinik.Pool(2) as pool:
        pool.start()
        victim = next(iter(pool._executor._processes))  # noqa: SLF001 - a worker's pid
        timer = threading.Timer(0.05, os.kill, (victim, signal.SIGKILL))
        timer.start()
        batch = pinik.solve_many(
            ur5, u, pool=pool, all_solutions=True, chunk_size=4, progress=False
        )
        timer.join()
        assert victim not in (pool._executor._processes if pool._executor else {})  # noqa: SLF001
        after = pinik.solve_many(ur5, u[:10], pool=pool, progress=False)
    assert all(isinstance(r, pinik.IKResult) and r.reached for r in batch)
    for i in (0, 101, 199):
        _same(batch[i], pinik.solve(ur5, u[i], all_solutions=True, seed=i))
    _same(after[3], pinik.solve(ur5, u[3], seed=3))


# -------------------------------------------------- track_many, grasp_many
def test_track_many_equals_track_one_by_one(ur5):
    rng = np.random.default_rng(11)
    paths = []
    for _ in range(3):
        q0 = ur5.random_configuration(rng)
        start = ur5.fk(q0).translation
        paths.append(start + np.linspace(0, 1, 6)[:, None] * rng.normal(scale=0.03, size=3))
    paths.append("not a path")
    with pinik.Pool(2) as pool:
        many = pinik.track_many(ur5, paths, seed=4, pool=pool, tolerance=1e-4, progress=False)
    here = pinik.track_many(ur5, paths[:3], seed=4, workers=1, tolerance=1e-4, progress=False)
    for i in range(3):
        one = pinik.track(ur5, paths[i], seed=4 + i, tolerance=1e-4)
        for a in (many[i], here[i]):
            assert np.array_equal(a.reached, one.reached) and np.array_equal(a.q, one.q)
    assert isinstance(many[3], pinik.ErrorResult) and many[3].index == 3
    with pytest.raises(pinik.InvalidArgumentError, match="tolerence"):
        pinik.track_many(ur5, paths, tolerence=1e-4, progress=False)


def test_grasp_many_equals_grasp_one_by_one():
    h = hand("allegro")
    goals = [(tips[0], tips[1:]) for tips in (reachable_goals(h, s) for s in range(3))]
    # (with the default restarts no grasp falls back to the time-budgeted whole-hand search)
    many = pinik.grasp_many(h, goals, seed=2, workers=2, progress=False)
    for i, (thumb, fingers) in enumerate(goals):
        one = pinik.grasp(h, thumb, fingers, seed=2 + i)
        assert one.stats.fallback_searches == 0
        assert np.array_equal(many[i].q, one.q) and many[i].reached == one.reached
        assert np.allclose(many[i].wrist.homogeneous, one.wrist.homogeneous, atol=0, rtol=0)
    with pytest.raises(pinik.InvalidArgumentError, match=r"goals\[0\]"):
        pinik.grasp_many(h, [goals[0][0]], progress=False)


# ------------------------------------------------------------------ Ctrl-C
_INTERRUPTED_POOL = textwrap.dedent(
    """
    import sys
    import numpy as np
    import pinik

    robot = pinik.load_robot("ur5", tip="tool0")
    rng = np.random.default_rng(0)
    T = np.array([robot.fk(robot.random_configuration(rng)).homogeneous for _ in range(3000)])
    targets = pinik.Targets.poses(T)
    with pinik.Pool(2) as pool:
        pool.start()
        print("ready", flush=True)
        out = pinik.solve_many(robot, targets, all_solutions=True, pool=pool, chunk_size=4,
                               progress=False, checkpoint=sys.argv[1])
        print("done", int(out.done.sum()), len(out), out.interrupted, flush=True)
        again = pinik.solve_many(robot, targets[:8], pool=pool, progress=False)
        print("after", int(again.reached.sum()), flush=True)
    """
)


@pytest.mark.skipif(os.name != "posix", reason="process groups and SIGINT")
def test_ctrl_c_on_a_pool_returns_what_is_done_and_a_valid_checkpoint(tmp_path, ur5):
    folder = tmp_path / "chunks"
    code, out, err = interrupted_run(_INTERRUPTED_POOL, folder, chunks=3)
    assert code == 0, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    lines = dict(line.split(" ", 1) for line in out.strip().splitlines())
    done, total, interrupted = lines["done"].split()
    assert 0 < int(done) < int(total) == 3000 and interrupted == "True"
    assert lines["after"] == "8"  # the pool starts new workers for the next batch
    # the checkpoint holds valid chunks: they load as the answers of those targets
    chunks = sorted(folder.glob("chunk_*.npz"))
    assert chunks
    rng = np.random.default_rng(0)
    T = np.array([ur5.fk(ur5.random_configuration(rng)).homogeneous for _ in range(3000)])
    k = int(chunks[0].stem.split("_")[1])
    with np.load(chunks[0]) as arrays:
        assert len(arrays["reached"]) == 4
        q0 = arrays["q"][0]
    one = pinik.solve(ur5, pinik.Targets.poses(T)[4 * k], all_solutions=True, seed=4 * k)
    assert np.array_equal(q0, one.best.q)


def test_a_hand_that_has_checked_collisions_still_goes_to_workers():
    import pickle

    h = hand("allegro")
    h.collisions  # noqa: B018 - built (its GeometryData does not pickle)
    again = pickle.loads(pickle.dumps(h))
    for _ in range(5):
        q = pin.randomConfiguration(h.model)
        assert again.collisions.check(q) == h.collisions.check(q)
