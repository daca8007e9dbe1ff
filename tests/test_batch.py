"""solve_many on processes and Dask, faults, checkpoints, and reachability maps."""

import os

import numpy as np
import pytest
import yourdfpy

import pinik
from pinik import urdfgen
from pinik.batch import ErrorResult, solve_many
from pinik.reach import ReachabilityMap, reachability


def _targets(robot, n, seed=0):
    rng = np.random.default_rng(seed)
    return [pinik.Target.pose(robot.fk(robot.random_configuration(rng))) for _ in range(n)]


def _same(a, b):
    assert a.reached == b.reached and len(a.solutions) == len(b.solutions)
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

    targets = _targets(ur5, 120, seed=3)
    killed = []

    def kill_one():
        deadline = time.time() + 20
        while time.time() < deadline and not killed:
            children = multiprocessing.active_children()
            if children:
                time.sleep(0.3)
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
    for i in (0, 57, 119):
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


def _planar_arm(l1=0.5, l2=0.3):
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
    return pinik.load_robot(
        urdfgen.to_xml(yourdfpy.Robot(name="planar", links=links, joints=joints))
    )


def test_reachability_of_a_planar_arm_is_its_annulus(tmp_path):
    arm = _planar_arm(0.5, 0.3)
    rmap = reachability(
        arm, ([-0.9, -0.9, 0.0], [0.9, 0.9, 0.0]), (18, 18, 1), progress=False, workers=1
    )
    r = np.linalg.norm(rmap.centers[..., :2], axis=-1)
    inside = (r > 0.2 + 0.03) & (r < 0.8 - 0.03)
    outside = (r < 0.2 - 0.03) | (r > 0.8 + 0.03)
    assert np.all(rmap.fraction[inside] == 1.0) and np.all(rmap.fraction[outside] == 0.0)
    # inside the annulus a 2R arm reaches a point with its elbow up or down: two solutions
    assert np.all(rmap.solutions[inside] == 2)
    back = ReachabilityMap.load(rmap.save(tmp_path / "map.npz"))
    assert np.array_equal(back.fraction, rmap.fraction)
    pytest.importorskip("matplotlib")
    png = rmap.plot_slice(tmp_path / "slice.png")
    assert png.stat().st_size > 5000


def test_reachability_with_orientations(ur5):
    rmap = reachability(
        ur5, ([0.2, -0.2, 0.2], [0.6, 0.2, 0.4]), 0.2, orientations=4, progress=False, workers=1
    )
    assert rmap.fraction.shape == (2, 2, 1) and rmap.orientations.shape == (4, 3, 3)
    assert np.all((rmap.fraction >= 0) & (rmap.fraction <= 1)) and rmap.fraction.max() > 0
    # the page's point cloud is decoded and checked in test_pages.py
