"""Design analysis on a planar 2R arm whose reach is known in closed form.

The arm (links L1 = 0.5 m, L2 = 0.3 m) reaches the annulus 0.2 m ≤ r ≤ 0.8 m
around its shoulder. Targets on a ring of radius 0.78 m around a centre c are
all reached from a base at most 2 cm from c, and not from one 5 cm away.
"""

from __future__ import annotations

import dataclasses
import inspect
import json

import numpy as np
import pinocchio as pin
import pytest
from helpers import PLANAR_L1, PLANAR_L2, planar_urdf

import pinik
from pinik.analysis.design import in_base_frame, joint_margin, manipulability
from pinik.analysis.placement import placement_scores
from pinik.cli.main import main

L1, L2 = PLANAR_L1, PLANAR_L2
CENTRE = np.array([0.3, 0.2, 0.0])
RING = 0.78
ANGLES = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
POINTS = CENTRE + RING * np.c_[np.cos(ANGLES), np.sin(ANGLES), np.zeros(12)]


def _urdf(kind: str = "revolute", capsules: bool = False) -> str:
    """The 2R arm's URDF (with capsule collision shapes)."""
    return planar_urdf(kind, capsules=capsules)


@pytest.fixture(scope="module")
def arm() -> pinik.Robot:
    return pinik.load_robot(_urdf())


def _at(xy) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([xy[0], xy[1], 0.0]))


@pytest.fixture(scope="module")
def centred(arm) -> pinik.DesignReport:
    return pinik.evaluate_design(arm, POINTS, base=_at(CENTRE))


def test_the_ring_is_reached_from_its_centre_and_not_from_5_cm_off(arm, centred):
    assert centred.reachable.all() and centred.all_reached
    # inside the annulus every target has two solutions (elbow one way or the other)
    assert np.all(centred.solutions == 2)
    off = pinik.evaluate_design(arm, POINTS, base=_at(CENTRE + [0.05, 0.0, 0.0]))
    far = np.linalg.norm(POINTS - (CENTRE + [0.05, 0, 0]), axis=1) > L1 + L2
    assert far.sum() >= 3
    assert not off.reachable[far].any() and off.reachable[~far].all()
    assert np.all(off.solutions[far] == 0) and np.isnan(off.manipulability[far]).all()
    assert not off.all_reached
    # the ranking puts the centred base first
    comparison = pinik.compare_designs(
        {"off": arm, "centred": arm},
        POINTS,
        bases={"off": _at(CENTRE + [0.05, 0, 0]), "centred": _at(CENTRE)},
    )
    assert comparison.ranking == ("centred", "off")
    assert np.array_equal(comparison.reports["centred"].solutions, centred.solutions)


def test_best_solutions_reach_the_targets_from_the_base(arm, centred):
    for i, q in enumerate(centred.q):
        tip = _at(CENTRE).act(arm.fk(q).translation)
        assert np.linalg.norm(tip - POINTS[i]) < 1e-5


def test_manipulability_is_the_closed_form_of_the_2r_arm(arm, centred):
    for i, q in enumerate(centred.q):
        assert centred.manipulability[i] == pytest.approx(abs(L1 * L2 * np.sin(q[1])), rel=1e-9)


def test_manipulability_against_a_finite_difference_jacobian(arm):
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = arm.random_configuration(rng)
        h = 1e-6
        J = np.column_stack(
            [
                (arm.fk(q + h * e).translation - arm.fk(q - h * e).translation) / (2 * h)
                for e in np.eye(2)
            ]
        )
        expected = np.sqrt(np.linalg.det(J.T @ J))  # 3 x 2: det(J Jᵀ) is 0, det(Jᵀ J) is not
        target = pinik.Target.position(arm.fk(q).translation)
        assert manipulability(arm, q, target) == pytest.approx(expected, rel=1e-6)
    # a pose's six rows: two joints cannot span them, the measure is that of a 6 x 2 matrix
    J6 = arm.jacobian(q)
    assert manipulability(arm, q) == pytest.approx(np.sqrt(np.linalg.det(J6.T @ J6)), rel=1e-9)


def test_joint_margin_is_the_distance_to_the_nearest_limit(arm, centred):
    for i, q in enumerate(centred.q):
        expected = min(np.min(q - arm.lower), np.min(arm.upper - q))
        assert centred.joint_margin[i] == pytest.approx(expected, abs=1e-12)
    assert centred.min_joint_margin == pytest.approx(np.min(centred.joint_margin))


def test_continuous_joints_have_no_margin():
    loose = pinik.load_robot(_urdf("continuous"))
    assert joint_margin(loose, loose.neutral()) == np.inf
    report = pinik.evaluate_design(loose, POINTS[:3], base=_at(CENTRE))
    assert report.reachable.all() and np.all(report.joint_margin == np.inf)


def test_targets_in_the_base_frame_are_transformed_as_se3():
    rng = np.random.default_rng(3)
    base = pin.SE3.Random()
    poses = [pin.SE3.Random() for _ in range(3)]
    local = in_base_frame([pinik.Target.pose(T) for T in poses], base)
    for T, t in zip(poses, local):
        want = base.inverse() * T
        assert np.allclose(t.position_goal, want.translation)
        assert np.allclose(t.rotation_goal, want.rotation)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    up = in_base_frame(pinik.Targets.upright(POINTS[:2], axis=axis), base)
    assert np.allclose(up[0].axis, base.rotation.T @ axis)
    assert np.allclose(up[1].position_goal, base.inverse().act(POINTS[1]))


def test_a_base_equals_targets_moved_into_its_frame(arm, centred):
    yawed = pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.7), CENTRE)
    moved = pinik.evaluate_design(arm, POINTS, base=yawed)
    local = [yawed.inverse().act(p) for p in POINTS]
    direct = pinik.evaluate_design(arm, np.array(local))
    assert np.array_equal(moved.solutions, direct.solutions)
    assert np.allclose(moved.q, direct.q)
    assert np.allclose(moved.manipulability, direct.manipulability)


def test_the_same_seed_gives_the_same_report(arm, centred):
    again = pinik.evaluate_design(arm, POINTS, base=_at(CENTRE))
    for name in ("reachable", "solutions", "manipulability", "joint_margin", "q"):
        assert np.array_equal(getattr(again, name), getattr(centred, name))


def test_place_base_finds_the_ring_centre(arm):
    region = pinik.BaseRegion(lower=(0.15, 0.05, 0.0), upper=(0.45, 0.35, 0.0))
    found = pinik.place_base(arm, POINTS, region=region, candidates=3)
    assert 1 <= len(found) <= 3
    best = found[0]
    assert best.report.all_reached
    x, y, yaw = best.xy_yaw
    assert np.hypot(x - CENTRE[0], y - CENTRE[1]) < 0.025 and yaw == 0.0
    assert np.allclose(best.placement.translation, [x, y, 0.0])
    assert np.allclose(best.report.base.homogeneous, best.placement.homogeneous)
    # its score is the score function's at that placement, and below the slack weight
    assert best.score == pytest.approx(placement_scores(arm, POINTS, [best.placement])[0])
    assert 0.0 <= best.score <= 1e-3
    again = pinik.place_base(arm, POINTS, region=region, candidates=3)
    assert [c.xy_yaw for c in again] == [c.xy_yaw for c in found]


def test_placement_scores_measure_the_reach_deficit(arm):
    # from a base d beyond the 2 cm disk, the farthest targets miss by |p - b| - 0.8
    bases = [_at(CENTRE + [d, 0.0, 0.0]) for d in (0.0, 0.05, 0.1)]
    scores = placement_scores(arm, POINTS, bases, slack_weight=0.0)
    for b, s in zip(bases, scores):
        deficit = np.maximum(np.linalg.norm(POINTS - b.translation, axis=1) - (L1 + L2), 0.0)
        assert s == pytest.approx(deficit.sum(), abs=1e-5)
    # a base's score does not depend on the others scored with it, nor on where it runs
    alone = placement_scores(arm, POINTS, bases[1:2])
    together = placement_scores(arm, POINTS, bases)
    batched = placement_scores(arm, POINTS, bases, workers=1)
    assert alone[0] == together[1] and np.array_equal(together, batched)


# ------------------------------------------------------- options as values
def test_the_options_defaults_are_the_keywords_defaults():
    # the keywords are a shorthand for the options: one name, one default
    for function, kind in (
        (pinik.evaluate_design, pinik.DesignOptions),
        (pinik.place_base, pinik.PlacementOptions),
        (placement_scores, pinik.PlacementOptions),
    ):
        parameters = inspect.signature(function).parameters
        assert parameters["options"].default is None
        names = [f.name for f in dataclasses.fields(kind) if f.name in parameters]
        assert len(names) >= 8
        for f in dataclasses.fields(kind):
            if function is not placement_scores or f.name in parameters:
                assert parameters[f.name].default == f.default, (function.__name__, f.name)


def test_place_base_with_options_finds_the_ring_centre(arm):
    region = pinik.BaseRegion(lower=(0.15, 0.05, 0.0), upper=(0.45, 0.35, 0.0))
    quick = pinik.PlacementOptions(
        candidates=2, rounds=2, samples=16, local_searches=2, local_evaluations=30, seed=2
    )
    found = pinik.place_base(arm, POINTS, region=region, options=quick)
    assert 1 <= len(found) <= 2
    best = found[0]
    x, y, _ = best.xy_yaw
    assert best.report.all_reached and np.hypot(x - CENTRE[0], y - CENTRE[1]) < 0.025
    # with w = 0 the score is the reach deficit of the 2R arm's annulus, in closed form
    b = best.placement.translation
    deficit = np.maximum(np.linalg.norm(POINTS - b, axis=1) - (L1 + L2), 0.0).sum()
    unweighted = dataclasses.replace(quick, slack_weight=0.0)
    assert placement_scores(arm, POINTS, [best.placement], options=unweighted)[0] == (
        pytest.approx(deficit, abs=1e-5)
    )
    # each candidate is evaluated with the options' seed and settings
    assert quick.design == pinik.DesignOptions(seed=2)


def test_design_options_reach_every_search(arm):
    arc = (
        CENTRE
        + 0.6 * np.c_[np.cos(np.linspace(0, 1, 8)), np.sin(np.linspace(0, 1, 8)), np.zeros(8)]
    )
    loose = pinik.DesignOptions(seed=4, tolerance=1e-3)
    report = pinik.evaluate_design(arm, POINTS[:2], paths=[arc], base=_at(CENTRE), options=loose)
    (stats,) = report.paths
    direct = pinik.track(arm, arc - CENTRE, seed=4, tolerance=1e-3)
    assert stats.all_reached and stats.max_joint_step == pytest.approx(direct.max_joint_step)
    assert report.all_reached and np.all(report.position_error <= 1e-3)
    comparison = pinik.compare_designs({"a": arm}, POINTS, bases=_at(CENTRE), options=loose)
    # two elbow branches per ring target, each within the looser tolerance
    assert np.all(comparison.reports["a"].solutions == 2)
    for i, q in enumerate(comparison.reports["a"].q):
        tip = arm.fk(q).translation
        assert np.linalg.norm(tip[:2] - (POINTS[i] - CENTRE)[:2]) <= 1e-3


def test_options_are_checked_before_any_search(arm, monkeypatch):
    import pinik.analysis.placement as placement

    def no_search(*args, **kwargs):
        raise AssertionError("the search ran before the options were checked")

    monkeypatch.setattr(placement, "minimize", no_search)
    region = pinik.BaseRegion(lower=(0.15, 0.05, 0.0), upper=(0.45, 0.35, 0.0))
    with pytest.raises(pinik.InvalidArgumentError, match="progress must be True or False"):
        pinik.place_base(arm, POINTS, region=region, progress="yes")
    with pytest.raises(pinik.InvalidArgumentError, match="local_evaluations must be at least 1"):
        pinik.place_base(arm, POINTS, region=region, local_evaluations=0)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: pinik.PlacementOptions(candidates=0), "candidates must be at least 1"),
        (lambda: pinik.PlacementOptions(slack_weight=-1.0), "slack_weight"),
        (lambda: pinik.PlacementOptions(samples=2.5), "samples must be a whole number"),
        (lambda: pinik.DesignOptions(seed=-1), "seed must be"),
        (lambda: pinik.DesignOptions(progress=1), "progress must be True or False"),
    ],
)
def test_bad_options_are_refused_when_built(call, message):
    with pytest.raises(pinik.InvalidArgumentError, match=message):
        call()


def test_a_call_takes_the_options_or_the_keywords(arm):
    region = pinik.BaseRegion(lower=(0.15, 0.05, 0.0), upper=(0.45, 0.35, 0.0))
    quick = pinik.PlacementOptions(candidates=1)
    with pytest.raises(pinik.InvalidArgumentError, match=r"seed=, rounds= came with options="):
        pinik.place_base(arm, POINTS, region=region, options=quick, seed=3, rounds=2)
    with pytest.raises(pinik.InvalidArgumentError, match="options must be a pinik.DesignOptions"):
        pinik.evaluate_design(arm, POINTS, options=quick)
    with pytest.raises(
        pinik.InvalidArgumentError, match="options must be a pinik.PlacementOptions"
    ):
        pinik.place_base(arm, POINTS, region=region, options=pinik.DesignOptions())
    with pytest.raises(pinik.InvalidArgumentError, match="workers= came with options="):
        placement_scores(arm, POINTS, [_at(CENTRE)], workers=1, options=quick)


def test_paths_are_tracked_in_the_base_frame(arm):
    arc = (
        CENTRE
        + 0.6 * np.c_[np.cos(np.linspace(0, 1, 8)), np.sin(np.linspace(0, 1, 8)), np.zeros(8)]
    )
    report = pinik.evaluate_design(arm, POINTS[:2], paths=[arc], base=_at(CENTRE), seed=4)
    (stats,) = report.paths
    direct = pinik.track(arm, arc - CENTRE, seed=4)
    assert stats.all_reached and stats.points == 8 and stats.reached == 8
    assert stats.max_joint_step == pytest.approx(direct.max_joint_step)
    assert stats.median_joint_step == pytest.approx(np.median(direct.step_sizes))


def test_a_world_counts_collision_free_solutions():
    arm = pinik.load_robot(_urdf(capsules=True))
    world = pinik.World()
    # a post beside the target at +x: one of its two elbow branches sweeps through it
    world.add_box("post", (0.06, 0.06, 0.2), pin.SE3(np.eye(3), CENTRE + [0.45, 0.22, 0.0]))
    report = pinik.evaluate_design(arm, POINTS, base=_at(CENTRE), world=world)
    assert report.free_solutions is not None and report.clearance is not None
    local = world.copy()
    local.remove("post")
    local.add_box("post", (0.06, 0.06, 0.2), pin.SE3(np.eye(3), np.array([0.45, 0.22, 0.0])))
    many = pinik.solve_many(
        arm, pinik.Targets.positions(POINTS - CENTRE), all_solutions=True, progress=False
    )
    expected = [
        sum(not arm.collisions(q, local) for q in many.solutions(i)) for i in range(len(POINTS))
    ]
    assert report.free_solutions.tolist() == expected
    assert min(expected) < 2  # the post does block some solutions
    for i in np.flatnonzero(report.reachable):
        assert report.clearance[i] == pytest.approx(arm.clearance(report.q[i], local), abs=1e-9)
        assert report.clearance[i] >= 0.0


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda arm: pinik.BaseRegion(lower=(1.0, 0.0, 0.0), upper=(0.0, 1.0, 0.0)), "above"),
        (lambda arm: pinik.BaseRegion(lower=(0.0, 0.0), upper=(1.0, 1.0, 0.0)), "three"),
        (lambda arm: pinik.evaluate_design(arm, np.zeros((0, 3))), "empty"),
        (lambda arm: pinik.evaluate_design(arm, []), "empty"),
        (lambda arm: pinik.evaluate_design("ur5", POINTS), "pinik.Robot"),
        (lambda arm: pinik.evaluate_design(arm, POINTS, base=np.eye(4)), "SE3"),
        (lambda arm: pinik.place_base(arm, POINTS, region=((0, 0, 0), (1, 1, 0))), "BaseRegion"),
        (lambda arm: pinik.place_base(object(), POINTS, region=None), "pinik.Robot"),
        (lambda arm: pinik.compare_designs({}, POINTS), "non-empty"),
        (lambda arm: pinik.compare_designs({"a": arm}, POINTS, bases={"b": _at(CENTRE)}), "b"),
        (lambda arm: pinik.evaluate_design(arm, POINTS, world=pinik.World()), "collision"),
    ],
)
def test_bad_input_says_what_to_fix(arm, call, message):
    with pytest.raises(pinik.PinikError, match=message):
        call(arm)


def test_markdown_and_page(arm, centred, tmp_path):
    text = centred.to_markdown()
    assert "| # | x [m]" in text and text.count("\n| ") >= 13
    page = centred.to_html(tmp_path / "design.html", robot=arm).read_text()
    assert page.count("data:image/png;base64,") >= 1 and "<iframe" in page
    assert "12 of 12 targets reached" in page
    comparison = pinik.compare_designs({"arm": arm}, POINTS, bases=_at(CENTRE))
    assert "| rank | design |" in comparison.to_markdown()
    assert "data:image/png" in comparison.to_html(tmp_path / "cmp.html").read_text()


def test_cli_design_and_place_print_json(tmp_path, capsys):
    urdf = tmp_path / "planar.urdf"
    urdf.write_text(_urdf())
    points = tmp_path / "ring.csv"
    np.savetxt(points, POINTS - CENTRE, delimiter=",")
    code = main(
        [
            "design",
            str(urdf),
            "--points",
            str(points),
            "--target",
            "position",
            "--json",
            "--html",
            str(tmp_path / "d.html"),
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["ranking"] == [str(urdf)]
    report = out["reports"][str(urdf)]
    assert report["all_reached"] and report["solutions"] == [2] * 12
    assert (tmp_path / "d.html").is_file()
    region = ["--region", "-0.1", "-0.1", "0.1", "0.1"]
    code = main(
        [
            "place",
            str(urdf),
            "--points",
            str(points),
            "--target",
            "position",
            *region,
            "--candidates",
            "2",
            "--json",
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and 1 <= len(out["placements"]) <= 2
    x, y, _ = out["placements"][0]["xy_yaw"]
    assert np.hypot(x, y) < 0.025 and out["placements"][0]["report"]["all_reached"]
    code = main(["place", str(urdf), "--points", str(points), "--region", "1", "0", "0", "1"])
    assert code == 2 and "swap them" in capsys.readouterr().err


# --------------------------------------------------------------- on Dask
@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("dask.distributed")
    with (
        distributed.LocalCluster(
            n_workers=1,
            threads_per_worker=2,
            processes=False,
            protocol="tcp://",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield cluster, client


def test_a_design_on_dask_equals_the_design_here(arm, centred, cluster):
    _, client = cluster
    arc = (
        CENTRE
        + 0.6 * np.c_[np.cos(np.linspace(0, 1, 5)), np.sin(np.linspace(0, 1, 5)), np.zeros(5)]
    )
    there = pinik.evaluate_design(arm, POINTS, base=_at(CENTRE), client=client, paths=[arc])
    for name in ("reachable", "solutions", "manipulability", "joint_margin", "q"):
        assert np.array_equal(getattr(there, name), getattr(centred, name))
    # paths have no Dask path: they are tracked here, as without a client
    assert (
        there.paths == pinik.evaluate_design(arm, POINTS[:1], base=_at(CENTRE), paths=[arc]).paths
    )
    comparison = pinik.compare_designs(
        {"a": arm, "b": arm}, POINTS, bases=_at(CENTRE), client=client
    )
    assert np.array_equal(comparison.reports["b"].q, centred.q)


def test_placement_on_dask_equals_the_placement_here(arm, cluster):
    _, client = cluster
    bases = [_at(CENTRE + [d, 0.01, 0.0]) for d in (0.0, 0.04, 0.08)]
    here = placement_scores(arm, POINTS, bases)
    assert np.array_equal(placement_scores(arm, POINTS, bases, client=client), here)
    region = pinik.BaseRegion(lower=(0.2, 0.1, 0.0), upper=(0.4, 0.3, 0.0))
    budget = dict(candidates=2, rounds=1, samples=8, local_searches=1, local_evaluations=12)
    local = pinik.place_base(arm, POINTS, region=region, **budget)
    remote = pinik.place_base(arm, POINTS, region=region, client=client, **budget)
    assert [c.xy_yaw for c in remote] == [c.xy_yaw for c in local]
    assert [c.score for c in remote] == [c.score for c in local]


def test_cli_design_and_place_on_a_scheduler(tmp_path, capsys, cluster):
    urdf = tmp_path / "planar.urdf"
    urdf.write_text(_urdf())
    points = tmp_path / "ring.csv"
    np.savetxt(points, POINTS - CENTRE, delimiter=",")
    task = [str(urdf), "--points", str(points), "--target", "position", "--json"]
    assert main(["design", *task]) == 0
    here = json.loads(capsys.readouterr().out)["reports"][str(urdf)]
    assert main(["design", *task, "--scheduler", cluster[0].scheduler_address]) == 0
    there = json.loads(capsys.readouterr().out)["reports"][str(urdf)]
    assert there["solutions"] == here["solutions"] and there["reachable"] == here["reachable"]
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"  # nothing listens there afterwards
    wrong = ["--scheduler", address, "--scheduler-timeout", "0.5"]
    for command in (["design", *task], ["place", *task, "--region", "0", "0", "0.1", "0.1"]):
        assert main([*command, *wrong]) == 2
        err = capsys.readouterr().err
        assert "cannot connect to the Dask scheduler" in err and "after 0.5 s" in err
