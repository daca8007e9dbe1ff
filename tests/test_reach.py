"""Reachability maps through the public API: a planar 2R arm reaches an annulus."""

from __future__ import annotations

import helpers
import numpy as np
import pinocchio as pin
import pytest
from helpers import PLANAR_L1, PLANAR_L2, planar_urdf

import pinik
from pinik.kernels.layout import GOAL_POSITION, GOAL_ROTATION

L1, L2 = PLANAR_L1, PLANAR_L2  # the annulus |L1 − L2| ≤ r ≤ L1 + L2


def _planar_urdf(elbow=(-np.pi, np.pi)) -> str:
    """Two revolute joints about z, links L1 and L2 along x; the elbow range given."""
    return planar_urdf(elbow=elbow)


def _planar_arm(elbow=(-np.pi, np.pi)) -> pinik.Robot:
    return pinik.load_robot(_planar_urdf(elbow))


PLANAR_URDF = _planar_urdf()


REGION = ([-0.9, -0.9, -0.1], [0.9, 0.9, 0.1])


@pytest.fixture(scope="module")
def annulus_map():
    return pinik.reachability(_planar_arm(), REGION, (12, 12, 3), progress=False, workers=1)


def test_cells_inside_the_annulus_are_reached_and_outside_are_not(annulus_map):
    rmap = annulus_map
    assert rmap.shape == (12, 12, 3) and rmap.centers.shape == (12, 12, 3, 3)
    r = np.linalg.norm(rmap.centers[..., :2], axis=-1)
    plane = np.isclose(rmap.centers[..., 2], 0.0)
    inside = plane & (r > L1 - L2 + 0.02) & (r < L1 + L2 - 0.02)
    outside = ~plane | (r < L1 - L2 - 0.02) | (r > L1 + L2 + 0.02)
    assert inside.sum() > 40 and outside.sum() > 300  # both kinds are tested
    assert np.all(rmap.fraction[inside] == 1.0)
    assert np.all(rmap.fraction[outside] == 0.0)
    assert np.all(rmap.solutions[outside] == 0.0)
    # inside, strictly away from the rims, the elbow bends either way: two solutions
    assert np.all(rmap.solutions[inside] == 2)
    # the map's cells are the grid over the region: centres of 0.15 m cells, z layers ±0.0667, 0
    assert np.allclose(np.unique(rmap.centers[..., 0]), -0.9 + 0.075 + 0.15 * np.arange(12))
    assert np.allclose(np.unique(rmap.centers[..., 2]), [-0.2 / 3, 0.0, 0.2 / 3])


def test_an_elbow_bent_one_way_leaves_one_solution():
    arm = _planar_arm(elbow=(0.05, np.pi - 0.05))
    rmap = pinik.reachability(arm, REGION, (12, 12, 1), progress=False, workers=1)
    r = np.linalg.norm(rmap.centers[..., :2], axis=-1)
    # the elbow's range [0.05, π − 0.05] reaches L1² + L2² + 2·L1·L2·cos θ₂ over that range
    r_min = np.sqrt(L1**2 + L2**2 + 2 * L1 * L2 * np.cos(np.pi - 0.05))
    r_max = np.sqrt(L1**2 + L2**2 + 2 * L1 * L2 * np.cos(0.05))
    inside = (r > r_min + 0.02) & (r < r_max - 0.02)
    assert inside.sum() > 20
    assert np.all(rmap.fraction[inside] == 1.0) and np.all(rmap.solutions[inside] == 1)
    assert np.all(rmap.fraction[(r < r_min - 0.02) | (r > r_max + 0.02)] == 0.0)


def test_reached_cells_are_verified_by_forward_kinematics(annulus_map):
    """Each reached cell really has a configuration putting the tip there (Pinocchio FK)."""
    arm = _planar_arm()
    for c in annulus_map.centers[annulus_map.fraction > 0][:10]:
        res = pinik.solve(arm, pinik.Target.position(c), seed=0)
        data = arm.model.createData()
        pin.framesForwardKinematics(arm.model, data, res.best.q)
        assert np.linalg.norm(data.oMf[arm.model.getFrameId(arm.tip)].translation - c) < 1e-6


def test_save_and_load_round_trip(annulus_map, tmp_path):
    path = annulus_map.save(tmp_path / "maps" / "annulus.npz")
    assert path.exists()
    back = pinik.ReachabilityMap.load(path)
    assert np.array_equal(back.centers, annulus_map.centers)
    assert np.array_equal(back.fraction, annulus_map.fraction)
    assert np.array_equal(back.solutions, annulus_map.solutions)
    assert back.orientations is None and back.robot == annulus_map.robot
    rotations = np.stack([np.eye(3), pin.utils.rotate("z", 0.3)])
    with_orientations = pinik.ReachabilityMap(
        annulus_map.centers, annulus_map.fraction, annulus_map.solutions, rotations, "x"
    )
    again = pinik.ReachabilityMap.load(with_orientations.save(tmp_path / "o.npz"))
    assert np.array_equal(again.orientations, rotations)


def test_pose_targets_of_a_planar_arm_need_a_turn_about_z():
    """With orientations, only rotations a planar arm can make count (fraction 1/2 here)."""
    arm = _planar_arm()
    # a cell at r = 0.6 on the x axis; the tip's heading there is fixed by the elbow's branch
    c = np.array([0.6, 0.0, 0.0])
    cos2 = (0.6**2 - L1**2 - L2**2) / (2 * L1 * L2)
    t2 = np.arccos(cos2)
    t1 = -np.arctan2(L2 * np.sin(t2), L1 + L2 * np.cos(t2))
    heading = pin.utils.rotate("z", t1 + t2)  # elbow-up branch: a reachable orientation
    tilted = pin.utils.rotate("x", 0.5)  # no planar arm turns its tip about x
    rmap = pinik.reachability(
        arm, (c, c), (1, 1, 1), orientations=np.stack([heading, tilted]), progress=False, workers=1
    )
    assert rmap.fraction[0, 0, 0] == pytest.approx(0.5)
    assert rmap.solutions[0, 0, 0] == 1  # a full pose fixes the branch


def test_bad_regions_are_errors():
    arm = _planar_arm()
    with pytest.raises(pinik.PinikError, match="lower <= upper"):
        pinik.reachability(arm, ([1, 0, 0], [0, 0, 0]), 0.1, progress=False)
    with pytest.raises(pinik.PinikError, match="cells"):
        pinik.reachability(arm, ([-10, -10, -10], [10, 10, 10]), 1e-3, progress=False)
    with pytest.raises(pinik.PinikError, match="orientations"):
        pinik.reachability(arm, REGION, 0.5, orientations=np.eye(3), progress=False)


def test_slice_plot_is_written(annulus_map, tmp_path):
    pytest.importorskip("matplotlib")
    png = annulus_map.plot_slice(tmp_path / "slice.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000


# ------------------------------------------------------------ at scale
def _same_map(a, b):
    assert np.array_equal(a.centers, b.centers)
    assert np.array_equal(a.fraction, b.fraction)
    assert np.array_equal(a.solutions, b.solutions)


@pytest.fixture
def small_blocks(monkeypatch):
    """Blocks of a few samples, so that a small map runs as many solve_many calls."""
    monkeypatch.setattr(pinik.analysis.reach, "REACHED_BLOCK", 50)
    monkeypatch.setattr(pinik.analysis.reach, "COUNTED_BLOCK", 30)


def test_blocks_do_not_change_the_map(annulus_map, small_blocks):
    blocked = pinik.reachability(_planar_arm(), REGION, (12, 12, 3), progress=False, workers=1)
    _same_map(blocked, annulus_map)


def test_blocks_on_one_pool_give_the_same_map(annulus_map, small_blocks):
    with pinik.Pool(2) as pool:
        on_pool = pinik.reachability(_planar_arm(), REGION, (12, 12, 3), progress=False, pool=pool)
    _same_map(on_pool, annulus_map)
    # workers=2: one pool of two processes for every block
    _same_map(
        pinik.reachability(_planar_arm(), REGION, (12, 12, 3), progress=False, workers=2),
        annulus_map,
    )


def _chunks(folder):
    return {p.relative_to(folder): p.stat().st_mtime_ns for p in folder.rglob("chunk_*.npz")}


def test_a_map_resumes_from_its_checkpoint(annulus_map, small_blocks, tmp_path):
    folder = tmp_path / "map"
    run = dict(progress=False, workers=1, checkpoint=folder)
    first = pinik.reachability(_planar_arm(), REGION, (12, 12, 3), **run)
    _same_map(first, annulus_map)
    # one sub-folder per pass, one per block in it: 4 blocks of 50 samples, 3 of 30 reached
    assert sorted(p.name for p in folder.iterdir()) == ["reached", "solutions"]
    reached_blocks = sorted(p.name for p in (folder / "reached").iterdir())
    assert reached_blocks[0] == "block_00000" and len(reached_blocks) >= 2
    assert len(list((folder / "solutions").iterdir())) >= 2
    saved = _chunks(folder)
    lost = [
        next((folder / "reached" / "block_00001").glob("chunk_*.npz")),
        next((folder / "solutions" / "block_00000").glob("chunk_*.npz")),
    ]
    for p in lost:
        p.unlink()
    again = pinik.reachability(_planar_arm(), REGION, (12, 12, 3), **run)
    _same_map(again, annulus_map)
    now = _chunks(folder)
    assert now.keys() == saved.keys()
    gone = {p.relative_to(folder) for p in lost}
    # the chunks left were read back, not solved again; the lost ones were solved again
    assert all(now[k] == saved[k] for k in saved if k not in gone)
    assert all(now[k] != saved[k] for k in gone)
    with pytest.raises(pinik.CheckpointMismatchError):
        pinik.reachability(_planar_arm(), REGION, (12, 12, 3), seed=1, **run)


def test_an_interrupted_map_raises_and_resumes(annulus_map, small_blocks, tmp_path, monkeypatch):
    real = pinik.analysis.reach.solve_many
    calls = []

    def interrupted_on_the_third_block(*args, **kwargs):
        result = real(*args, **kwargs)
        calls.append(kwargs["checkpoint"])
        if len(calls) == 3:
            result.interrupted = True  # what solve_many returns after Ctrl-C
        return result

    folder = tmp_path / "map"
    monkeypatch.setattr(pinik.analysis.reach, "solve_many", interrupted_on_the_third_block)
    with pytest.raises(KeyboardInterrupt):
        pinik.reachability(
            _planar_arm(), REGION, (12, 12, 3), progress=False, workers=1, checkpoint=folder
        )
    monkeypatch.setattr(pinik.analysis.reach, "solve_many", real)
    assert calls[:2] == [folder / "reached" / "block_00000", folder / "reached" / "block_00001"]
    saved = _chunks(folder / "reached" / "block_00000")
    resumed = pinik.reachability(
        _planar_arm(), REGION, (12, 12, 3), progress=False, workers=1, checkpoint=folder
    )
    _same_map(resumed, annulus_map)
    assert _chunks(folder / "reached" / "block_00000") == saved


def test_a_map_on_dask_equals_the_local_one(annulus_map, small_blocks):
    distributed = pytest.importorskip("dask.distributed")
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        rmap = pinik.reachability(_planar_arm(), REGION, (12, 12, 3), progress=False, client=client)
    _same_map(rmap, annulus_map)


def test_one_solution_counted_needs_no_second_pass(annulus_map, tmp_path):
    rmap = pinik.reachability(
        _planar_arm(),
        REGION,
        (12, 12, 3),
        max_solutions=1,
        progress=False,
        workers=1,
        checkpoint=tmp_path,
    )
    assert np.array_equal(rmap.fraction, annulus_map.fraction)
    assert np.array_equal(rmap.solutions, (annulus_map.fraction > 0).astype(float))
    assert [p.name for p in tmp_path.iterdir()] == ["reached"]


# ------------------------------------------------------------ the command
def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_cli_reach_on_a_scheduler_equals_the_map_here(tmp_path, capsys):
    distributed = pytest.importorskip("dask.distributed")
    from pinik.cli.main import main

    urdf = tmp_path / "planar.urdf"
    urdf.write_text(PLANAR_URDF)
    region = ["--region", *(str(v) for v in REGION[0] + REGION[1]), "--resolution", "0.15"]
    common = ["reach", str(urdf), *region, "--orientations", "0", "--json"]
    assert main([*common, "--workers", "1", "--npz", str(tmp_path / "here.npz")]) == 0
    with (
        distributed.LocalCluster(
            n_workers=1,
            threads_per_worker=2,
            processes=False,
            protocol="tcp://",
            dashboard_address=None,
        ) as cluster,
    ):
        there = ["--npz", str(tmp_path / "there.npz"), "--checkpoint", str(tmp_path / "ck")]
        code = main([*common, "--scheduler", cluster.scheduler_address, *there])
    assert code == 0
    capsys.readouterr()
    here = pinik.ReachabilityMap.load(tmp_path / "here.npz")
    there = pinik.ReachabilityMap.load(tmp_path / "there.npz")
    _same_map(here, there)
    assert here.fraction.max() == 1.0
    assert (tmp_path / "ck" / "reached" / "block_00000" / "batch.json").is_file()


def test_cli_reach_with_a_wrong_scheduler_fails_at_once(tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    from pinik.cli.main import main

    urdf = tmp_path / "planar.urdf"
    urdf.write_text(PLANAR_URDF)
    address = f"tcp://127.0.0.1:{_free_port()}"  # nothing listens there
    code = main(
        [
            "reach",
            str(urdf),
            "--resolution",
            "0.5",
            "--scheduler",
            address,
            "--scheduler-timeout",
            "0.5",
            "--npz",
            str(tmp_path / "m.npz"),
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and "cannot connect to the Dask scheduler" in err and address in err
    assert "after 0.5 s" in err  # the timeout given, not a default
    assert not (tmp_path / "m.npz").exists()
    code = main(["reach", str(urdf), "--scheduler", "no-port-here", "--scheduler-timeout", "0.5"])
    assert code == 2 and "--scheduler" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        main(["reach", str(urdf), "--scheduler", address, "--workers", "2"])
    assert exit_.value.code == 2 and "not allowed with" in capsys.readouterr().err


# ------------------------------------------------------------ the reach sphere
def _tip_positions(robot: pinik.Robot, count: int, seed: int) -> np.ndarray:
    """Tip positions of random configurations inside the joint limits, by plain Pinocchio FK."""
    model = robot.model
    data = model.createData()
    frame = model.getFrameId(robot.tip)
    np.random.seed(seed)  # pin.randomConfiguration draws from numpy's global stream
    out = []
    for _ in range(count):
        q = pin.randomConfiguration(model)
        pin.framesForwardKinematics(model, data, q)
        out.append(data.oMf[frame].translation.copy())
    return np.array(out)


@pytest.mark.parametrize("name", ["ur5", "planar", "prismatic"])
def test_the_reach_sphere_holds_every_tip_position(name):
    """Sound bound: no configuration puts the tip outside the sphere, or outside the grid."""
    robot = {
        "ur5": lambda: helpers.robot("ur5", "tool0"),
        "planar": _planar_arm,
        "prismatic": lambda: pinik.load_robot(helpers.prismatic_urdf()),
    }[name]()
    centre, radius = pinik.analysis.reach.reach_sphere(robot)
    # the centre is the first joint's origin (Pinocchio's placement of the chain's first joint)
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, pin.randomConfiguration(robot.model))
    assert np.allclose(centre, data.oMi[1].translation, atol=1e-12)
    tips = _tip_positions(robot, 3000, seed=7)
    distance = np.linalg.norm(tips - centre, axis=1)
    assert distance.max() <= radius + 1e-12
    assert not pinik.analysis.reach.beyond_reach(robot, tips).any()
    assert distance.max() > 0.5 * radius  # the configurations reach far out: a real test
    # every tip position lies in a cell of the sphere's grid
    lower, upper = pinik.analysis.reach.sphere_region(robot)
    side = 9
    index = np.floor((tips - lower) / (upper - lower) * side).astype(int)
    assert np.all((index >= 0) & (index < side))


@pytest.fixture(scope="module")
def ur5_sphere():
    robot = helpers.robot("ur5", "tool0")
    return robot, pinik.reachability(robot, cells=216, seed=5, progress=False, workers=1)


def test_a_sphere_map_searches_only_the_cells_in_the_sphere(monkeypatch):
    arm = _planar_arm()
    centre, radius = pinik.analysis.reach.reach_sphere(arm)
    searched_points = []
    solve_many = pinik.analysis.reach.solve_many

    def counting(robot, targets, **kw):
        searched_points.append(targets.goals[:, GOAL_POSITION:GOAL_ROTATION])
        return solve_many(robot, targets, **kw)

    monkeypatch.setattr(pinik.analysis.reach, "solve_many", counting)
    rmap = pinik.reachability(arm, cells=11**3, progress=False, workers=1)
    assert rmap.shape == (11, 11, 11)  # an odd side: the middle layer is the arm's plane
    inside = np.linalg.norm(rmap.centers - centre, axis=-1) <= radius
    assert 0 < inside.sum() < inside.size
    within = ~pinik.analysis.reach.beyond_reach(arm, rmap.centers.reshape(-1, 3))
    assert np.array_equal(rmap.searched.reshape(-1), within)
    assert not rmap.searched[~inside].any()  # nothing outside the sphere is searched
    assert np.all(rmap.fraction[~rmap.searched] == 0)
    assert np.all(rmap.solutions[~rmap.searched] == 0)
    points = np.concatenate(searched_points)
    assert len(points) == rmap.searched.sum()  # one search per cell within reach, no other
    assert np.linalg.norm(points - centre, axis=1).max() <= radius
    # the reach sphere asks "reached or not": one solution counted per reached cell
    assert set(np.unique(rmap.solutions)) == {0.0, 1.0}


def test_reached_cells_of_a_sphere_map_are_reached_by_pinocchio_fk(ur5_sphere, tmp_path):
    robot, rmap = ur5_sphere
    reached = rmap.fraction > 0
    assert 10 < reached.sum() < rmap.searched.sum()  # both verdicts occur
    model = robot.model
    data = model.createData()
    frame = model.getFrameId(robot.tip)
    for c, q in zip(rmap.centers[reached], rmap.configurations[reached]):
        assert np.all(q >= model.lowerPositionLimit - 1e-12)
        assert np.all(q <= model.upperPositionLimit + 1e-12)
        pin.framesForwardKinematics(model, data, q)
        assert np.linalg.norm(data.oMf[frame].translation - c) <= 1e-6
    assert np.all(np.isnan(rmap.configurations[~reached]))
    back = pinik.ReachabilityMap.load(rmap.save(tmp_path / "sphere.npz"))
    assert np.array_equal(back.searched, rmap.searched)
    assert np.array_equal(back.configurations, rmap.configurations, equal_nan=True)


def test_a_sphere_map_equals_solve_cell_by_cell(ur5_sphere):
    """The j-th cell in the sphere is ``solve(robot, its centre, seed=seed + j)``."""
    robot, rmap = ur5_sphere
    centres = rmap.centers.reshape(-1, 3)
    searched = rmap.searched.reshape(-1)
    reached = rmap.fraction.reshape(-1) > 0
    for j, cell in enumerate(np.flatnonzero(searched)):
        res = pinik.solve(robot, pinik.Target.position(centres[cell]), seed=5 + j)
        assert res.reached == reached[cell], cell
    for cell in np.flatnonzero(~searched)[::20]:  # outside: no configuration comes there either
        res = pinik.solve(robot, pinik.Target.position(centres[cell]), seed=0)
        assert not res.reached and not reached[cell]


def test_sphere_maps_reproduce_with_their_seed(ur5_sphere):
    robot, rmap = ur5_sphere
    again = pinik.reachability(robot, cells=216, seed=5, progress=False, workers=2)
    assert np.array_equal(again.fraction, rmap.fraction)
    assert np.array_equal(again.configurations, rmap.configurations, equal_nan=True)
    other = pinik.reachability(robot, cells=216, seed=6, progress=False, workers=1)
    both = (other.fraction > 0) & (rmap.fraction > 0)
    assert not np.allclose(other.configurations[both], rmap.configurations[both])


def test_cells_size_the_grid():
    arm = _planar_arm()
    box = ([-0.9, -0.9, -0.3], [0.9, 0.9, 0.3])
    rmap = pinik.reachability(arm, box, cells=72, max_solutions=1, progress=False, workers=1)
    assert rmap.shape == (6, 6, 2)  # cubic cells of (1.8 · 1.8 · 0.6 / 72)^(1/3) = 0.3 m
    with pytest.raises(pinik.PinikError, match="resolution or cells"):
        pinik.reachability(arm, cells=100, resolution=0.1, progress=False)
    with pytest.raises(pinik.PinikError, match="volume"):
        pinik.reachability(arm, ([0, 0, 0], [1, 1, 0]), cells=100, progress=False)
    with pytest.raises(pinik.PinikError, match="cells"):
        pinik.reachability(arm, cells=0, progress=False)
