"""solve_many on processes and Dask, faults, checkpoints, and reachability maps."""

import os

import numpy as np
import pytest

import pinik
from pinik.analysis.reach import reachability
from pinik.batch.solve import ErrorResult, solve_many


def _targets(robot, n, seed=0):
    rng = np.random.default_rng(seed)
    return [pinik.Target.pose(robot.fk(robot.random_configuration(rng))) for _ in range(n)]


def _same(a, b):
    assert a.reached == b.reached and len(a.solutions) == len(b.solutions)
    assert a.best.reached == b.best.reached == a.reached
    assert np.array_equal(a.best.q, b.best.q)
    assert a.best.position_error == b.best.position_error
    for s, t in zip(a.solutions, b.solutions):
        assert np.array_equal(s.q, t.q)


@pytest.mark.parametrize("workers", [1, 2])
def test_equal_to_one_by_one(ur5, workers):
    targets = _targets(ur5, 40)
    batch = solve_many(ur5, targets, seed=5, workers=workers, chunk_size=7, progress=False)
    for i, (t, r) in enumerate(zip(targets, batch)):
        _same(r, pinik.solve(ur5, t, seed=5 + i))


def test_all_solutions_equal_to_one_by_one(ur5):
    targets = _targets(ur5, 6, seed=1)
    batch = solve_many(ur5, targets, all_solutions=True, workers=2, chunk_size=2, progress=False)
    for i, (t, r) in enumerate(zip(targets, batch)):
        _same(r, pinik.solve(ur5, t, all_solutions=True, seed=i))


def test_bad_target_gives_an_error_result(ur5):
    targets = _targets(ur5, 10)
    targets[3] = "not a target"
    batch = solve_many(ur5, targets, workers=1, progress=False)
    assert (
        isinstance(batch[3], ErrorResult) and batch[3].index == 3 and "Target" in batch[3].message
    )
    assert all(r.reached for k, r in enumerate(batch) if k != 3)


def test_killed_worker_chunk_is_retried(ur5):
    """SIGKILL one pool process in the middle of a batch: its chunks run again, nothing is lost."""
    import multiprocessing
    import signal
    import threading
    import time

    # a batch of about a second (the compiled all-solutions search takes a few ms a
    # target), and the kill early in it: the worker dies with chunks still to come
    targets = _targets(ur5, 400, seed=3)
    killed = []

    def kill_one():
        deadline = time.time() + 20
        while time.time() < deadline and not killed:
            children = multiprocessing.active_children()
            if children:
                time.sleep(0.05)
                os.kill(children[0].pid, signal.SIGKILL)
                killed.append(children[0].pid)
                return
            time.sleep(0.01)

    thread = threading.Thread(target=kill_one)
    thread.start()
    batch = solve_many(ur5, targets, all_solutions=True, workers=2, chunk_size=4, progress=False)
    thread.join()
    assert killed, "no worker was killed"
    assert all(isinstance(r, pinik.IKResult) and r.reached for r in batch)
    for i in (0, 57, 119, 399):
        _same(batch[i], pinik.solve(ur5, targets[i], all_solutions=True, seed=i))


def test_checkpoint_resumes(ur5, tmp_path):
    targets = _targets(ur5, 25)
    first = solve_many(
        ur5, targets, workers=1, chunk_size=10, checkpoint=tmp_path / "ck", progress=False
    )
    chunks = sorted((tmp_path / "ck").glob("chunk_*.npz"))
    assert len(chunks) == 3
    chunks[1].unlink()
    again = solve_many(
        ur5, targets, workers=1, chunk_size=10, checkpoint=tmp_path / "ck", progress=False
    )
    for a, b in zip(first, again):
        _same(a, b)
    with pytest.raises(pinik.PinikError, match="another batch"):
        solve_many(
            ur5, targets, workers=1, chunk_size=5, checkpoint=tmp_path / "ck", progress=False
        )


def test_dask_local_cluster(ur5):
    distributed = pytest.importorskip("dask.distributed")
    targets = _targets(ur5, 20)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        batch = solve_many(ur5, targets, client=client, chunk_size=6, progress=False)
    for i, (t, r) in enumerate(zip(targets, batch)):
        _same(r, pinik.solve(ur5, t, seed=i))


# reachability of a planar 2R arm (the annulus in closed form): tests/test_reach.py


def test_reachability_with_orientations(ur5):
    rmap = reachability(
        ur5, ([0.2, -0.2, 0.2], [0.6, 0.2, 0.4]), 0.2, orientations=4, progress=False, workers=1
    )
    assert rmap.fraction.shape == (2, 2, 1) and rmap.orientations.shape == (4, 3, 3)
    assert np.all((rmap.fraction >= 0) & (rmap.fraction <= 1)) and rmap.fraction.max() > 0
    # the page's point cloud is decoded and checked in test_pages.py


KILL_NEAR_THE_END = """
import multiprocessing, os, signal, threading, time
import numpy as np, pinik
robot = pinik.load_robot("ur5", tip="tool0")
rng = np.random.default_rng(0)
targets = [pinik.Target.pose(robot.fk(robot.random_configuration(rng))) for _ in range(40)]
took = time.perf_counter()
pinik.solve_many(robot, targets, all_solutions=True, workers=2, chunk_size=4, progress=False)
took = time.perf_counter() - took
for k in range(30):  # kill a worker at moments spread over the end of the batch
    def kill_one(delay=took * (0.5 + 0.02 * k)):
        end = time.time() + 5
        while time.time() < end:
            children = multiprocessing.active_children()
            if children:
                time.sleep(delay)
                try:
                    os.kill(children[0].pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                return
            time.sleep(0.001)
    thread = threading.Thread(target=kill_one)
    thread.start()
    out = pinik.solve_many(robot, targets, all_solutions=True, workers=2, chunk_size=4,
                           progress=False)
    thread.join()
    assert all(isinstance(r, pinik.IKResult) for r in out)
print("done")
"""


def test_a_worker_killed_as_the_batch_ends_does_not_hang_it():
    """A worker killed while the others wait for their stop signal (it may hold the pool's
    queue): the batch still returns, with every answer."""
    import subprocess
    import sys

    run = subprocess.run(
        [sys.executable, "-c", KILL_NEAR_THE_END], capture_output=True, text=True, timeout=240
    )
    assert run.returncode == 0 and "done" in run.stdout, run.stderr[-2000:]


def test_batches_one_after_another_on_one_dask_client(ur5):
    """Each batch scatters the robot under a key of its own: the release of the previous
    batch's copy cannot take the next batch's robot with it."""
    distributed = pytest.importorskip("dask.distributed")
    targets = pinik.Targets.poses(
        np.array(
            [
                ur5.fk(q).homogeneous
                for q in (ur5.random_configuration(np.random.default_rng(s)) for s in range(6))
            ]
        )
    )
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        for _ in range(25):
            batch = solve_many(ur5, targets, client=client, chunk_size=2, progress=False)
            assert batch.done.all() and batch.reached.all()
