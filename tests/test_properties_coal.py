"""Collision answers re-checked with coal directly, on box obstacles (rotated ones too).

The robot's collision geometry is placed with ``pinocchio.updateGeometryPlacements``
and every moving shape is measured against each box with ``coal.distance`` and
``coal.collide``, boxes built here as ``coal.Box`` from their sizes. Nothing of
pinik's collision model is used: these join the tests that compare pinik's
answers with pinik's own ``clearance`` and ``collisions``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import CoalBoxes, planar_urdf

import pinik

# boxes as (name, full sizes [m], placement in the world): a post and a slanted slab
PLANAR_BOXES = [
    ("post", (0.06, 0.06, 0.2), pin.SE3(np.eye(3), np.array([0.45, 0.22, 0.0]))),
    ("slab", (0.3, 0.04, 0.2), pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.7), np.array([-0.2, 0.45, 0]))),
]
PANDA_BOXES = [
    ("table", (1.2, 1.2, 0.05), pin.SE3(np.eye(3), np.array([0.4, 0.0, -0.03]))),
    (
        "block",
        (0.15, 0.3, 0.3),
        pin.SE3(pin.rpy.rpyToMatrix(0.3, 0, 0.5), np.array([0.5, 0.2, 0.2])),
    ),
    ("wall", (0.04, 1.0, 0.8), pin.SE3(pin.rpy.rpyToMatrix(0, 0.2, 0), np.array([-0.4, 0.0, 0.4]))),
]


def _world(boxes) -> pinik.World:
    world = pinik.World()
    for name, size, M in boxes:
        world.add_box(name, size, M)
    return world


@pytest.fixture(scope="module")
def planar() -> pinik.Robot:
    return pinik.load_robot(planar_urdf(capsules=True))


def _planar_targets(n: int, seed: int) -> list[pinik.Target]:
    rng = np.random.default_rng(seed)
    r, a = rng.uniform(0.3, 0.75, n), rng.uniform(0, np.pi, n)
    return [pinik.Target.position([x, y, 0.0]) for x, y in zip(r * np.cos(a), r * np.sin(a))]


@pytest.mark.parametrize("clearance", [0.0, 0.02])
def test_planar_answers_keep_clear_of_boxes_by_coal(planar, clearance):
    check = CoalBoxes(planar, PLANAR_BOXES)
    world = _world(PLANAR_BOXES)
    blocked = 0
    for i, target in enumerate(_planar_targets(12, seed=1)):
        plain = pinik.solve(planar, target, all_solutions=True, seed=i)
        blocked += sum(check.collide(s.q) for s in plain.solutions)
        res = pinik.solve(
            planar, target, all_solutions=True, world=world, clearance=clearance, seed=i
        )
        for s in res.solutions:
            d = check.distances(s.q)
            assert not check.collide(s.q)
            assert d.min() >= clearance - 1e-6, (i, d.min())
            # capsules are convex: pinik's reported clearance is coal's smallest distance
            # (self pairs of a 2-link arm are neighbours, never checked)
            assert s.clearance == pytest.approx(d.min(), abs=1e-6)
    assert blocked > 0  # the boxes do stand in the way of some unconstrained answers


def test_a_design_report_counts_and_measures_free_solutions_by_coal(planar):
    centre = np.array([0.3, 0.2, 0.0])
    angles = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    points = centre + 0.6 * np.c_[np.cos(angles), np.sin(angles), np.zeros(12)]
    boxes = [
        (name, size, pin.SE3(M.rotation, M.translation + centre)) for name, size, M in PLANAR_BOXES
    ]
    base = pin.SE3(np.eye(3), centre)
    report = pinik.evaluate_design(planar, points, base=base, world=_world(boxes))
    # in the arm's base frame the boxes sit where PLANAR_BOXES puts them
    check = CoalBoxes(planar, PLANAR_BOXES)
    for i, p in enumerate(points):
        every = pinik.solve(planar, pinik.Target.position(p - centre), all_solutions=True, seed=0)
        free = sum(not check.collide(s.q) for s in every.solutions)
        assert report.free_solutions[i] == free, i
        if report.reachable[i]:
            assert report.clearance[i] == pytest.approx(
                check.distances(report.q[i]).min(), abs=1e-6
            )
    assert report.free_solutions.min() < report.solutions.max()  # a box blocks some


def test_panda_answers_keep_clear_of_rotated_boxes_by_coal():
    panda = pinik.load_robot("panda", tip="panda_hand")
    check = CoalBoxes(panda, PANDA_BOXES)
    world = _world(PANDA_BOXES)
    rng = np.random.default_rng(5)
    solved = 0
    for i in range(40):
        q = panda.random_configuration(rng)
        if check.collide(q):
            continue
        res = pinik.solve(
            panda,
            pinik.Target.pose(panda.fk(q)),
            max_solutions=2,
            world=world,
            self_collision=False,
            clearance=0.01,
            seed=i,
        )
        for s in res.solutions:
            # pinik measures convex hulls of the meshes; the meshes inside are at least as far
            assert check.distances(s.q).min() >= 0.01 - 1e-6
        solved += bool(res.solutions)
        if solved == 6:
            break
    assert solved == 6


def test_answers_solved_on_dask_keep_clear_of_boxes_and_reach_by_pinocchio(planar):
    # joins the Dask-equals-here tests: the answers from the cluster checked on their own
    distributed = pytest.importorskip("dask.distributed")
    check = CoalBoxes(planar, PLANAR_BOXES)
    targets = _planar_targets(8, seed=2)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        batch = pinik.solve_many(
            planar, targets, client=client, chunk_size=3, world=_world(PLANAR_BOXES), progress=False
        )
    data = planar.model.createData()
    reached = 0
    for t, res in zip(targets, batch):
        if not res.reached:
            continue
        reached += 1
        pin.framesForwardKinematics(planar.model, data, res.best.q)
        tip = data.oMf[planar.model.getFrameId(planar.tip)].translation
        assert np.linalg.norm(tip - t.position_goal) <= 1e-6
        assert not check.collide(res.best.q) and check.distances(res.best.q).min() >= -1e-9
    assert reached >= 6
