"""The pinik command: exit codes, one-line errors, --json output."""

import importlib.metadata
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pinik
from pinik.cli.main import main


def run(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse exits itself on bad options
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_solve_json_reaches(capsys):
    code, out, err = run(
        capsys,
        "solve",
        "ur5",
        "--tip",
        "tool0",
        "--position",
        "0.4",
        "0.2",
        "0.3",
        "--rpy",
        "3.14159",
        "0",
        "0",
        "--json",
        "--seed",
        "3",
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["reached"] is True and data["tip"] == "tool0"
    r = pinik.load_robot("ur5", tip="tool0")
    q = np.array(data["solutions"][0]["q"])
    assert np.allclose(r.fk(q).translation, [0.4, 0.2, 0.3], atol=1e-6)


def test_solve_all_table(capsys):
    code, out, _ = run(
        capsys,
        "solve",
        "paper_arm",
        "--position",
        "0.5",
        "0.3",
        "0.2",
        "--upright",
        "--max-solutions",
        "4",
    )
    assert code == 0
    assert "reached: 4 distinct solution(s)" in out
    assert out.count("\n") >= 6


def test_unreachable_is_an_answer_not_an_error(capsys):
    code, out, _ = run(capsys, "solve", "ur5", "--position", "3", "0", "0", "--json")
    assert code == 0 and json.loads(out)["reached"] is False


@pytest.mark.parametrize(
    "argv, message",
    [
        (["solve", "ur55", "--position", "0", "0", "0"], "unknown robot 'ur55'"),
        (["solve", "ur5", "--tip", "nope", "--position", "0", "0", "0"], "tip frame 'nope'"),
        (["solve", "ur5", "--position", "0", "x", "0"], "not a number"),
        (["solve", "ur5", "--position", "0", "nan", "0"], "not a finite number"),
        (["solve", "ur5", "--position", "0", "0"], "expected 3 argument"),
        (["solve", "/no/file.urdf", "--position", "0", "0", "0"], "file not found: /no/file.urdf"),
        (["solve", "ur5", "--position", "0", "0", "0", "--preset", "fast"], "unknown preset"),
        (["solve", "ur5", "--position", "0", "0", "0", "--time-limit", "-1"], "must be positive"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_errors_are_one_line_with_exit_2(capsys, argv, message):
    code = None
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse exits itself
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_info_json(capsys):
    code, out, _ = run(capsys, "info", "kinova", "--json")
    data = json.loads(out)
    assert code == 0 and data["dof"] == 6 and sum(j["continuous"] for j in data["joints"]) == 3


def test_console_script_runs():
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pinik.cli.main",
            "solve",
            "ur5",
            "--position",
            "0.3",
            "0.3",
            "0.3",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0 and json.loads(proc.stdout)["reached"]
    bad = subprocess.run(
        [
            sys.executable,
            "-m",
            "pinik.cli.main",
            "solve",
            "ur5",
            "--tip",
            "hand",
            "--position",
            "0",
            "0",
            "0",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "frames that exist" in bad.stderr


def _check_demo_tasks(data):
    """Each task is done with its properties, or not done with a reason; the verdict agrees."""
    for task in data["tasks"]:
        if task["failed"] is None:
            assert task["path_reached"] and task["collision_free"], task
            assert task["max_joint_step"] < 0.25 and task["worst_overlap"] <= 1e-3, task
            assert task["arm_solutions"] >= 1 and task["fingertip_error"] < 1e-3, task
            assert task["configurations"] > 0 and task["reason"] is None, task
        else:
            assert task["failed"] in ("grasp", "arm", "path") and task["reason"], task
    assert data["all_reached"] == all(t["failed"] is None for t in data["tasks"])


def test_demo_dataset_two_json(capsys, tmp_path):
    page = tmp_path / "demo.html"
    code, out, err = run(
        capsys, "demo", "--dataset", "II", "--tasks", "4", "--json", "--export", str(page)
    )
    data = json.loads(out)
    assert data["dataset"] == "II" and len(data["tasks"]) == 4
    assert data["obstacles"] == ["table", "floor"]
    _check_demo_tasks(data)
    assert code == (0 if data["all_reached"] else 1), err
    assert any(t["failed"] is None for t in data["tasks"])
    assert page.is_file() and data["export"] == str(page)


def test_demo_world_file_blocks_a_task(capsys, tmp_path):
    # a box around the first task's start (data set I's world frame): the held object
    # would be inside it, so the task cannot be done and the summary says what collides
    scene = tmp_path / "scene.json"
    box = {
        "name": "block",
        "type": "box",
        "size": [0.12, 0.12, 0.16],
        "position": [0.33, 0.12, 0.08],
        "rpy": [0, 0, 0],
    }
    scene.write_text(json.dumps([box]))
    code, out, err = run(
        capsys, "demo", "--tasks", "1", "--world", str(scene), "--json", "--no-export"
    )
    data = json.loads(out)
    assert code == 1 and data["obstacles"] == ["table", "floor", "block"]
    _check_demo_tasks(data)
    (task,) = data["tasks"]
    assert task["failed"] == "arm" and "only in collision" in task["reason"]
    assert "world/block" in task["reason"], task["reason"]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps([dict(box, name="table")]))
    code, _, err = run(capsys, "demo", "--world", str(bad), "--no-export")
    assert code == 2 and "'table'" in err


def test_demo_table_and_bad_options(capsys, tmp_path):
    code, out, err = run(capsys, "demo", "--tasks", "1", "--export", str(tmp_path / "d.html"))
    assert code == 0 and "1/1 tasks done" in out and "[" in err  # progress on stderr
    code, _, err = run(capsys, "demo", "--arm", "nope")
    assert code == 2 and "unknown robot" in err
    code, _, err = run(capsys, "demo", "--tasks", "0")
    assert code == 2 and "--tasks" in err


def test_track_dataset_json(capsys):
    code, out, err = run(
        capsys,
        "track",
        "ur5",
        "--tip",
        "tool0",
        "--dataset",
        "I",
        "--trajectory",
        "0",
        "--json",
        "--k-best",
        "2",
    )
    assert code == 0, err
    data = json.loads(out)
    assert all(data["reached"]) and len(data["q"]) == 20 and data["max_joint_step"] < 0.25


def test_track_points_file_and_errors(capsys, tmp_path):
    pts = np.linspace([0.35, -0.2, 0.2], [0.45, 0.2, 0.2], 6)
    path = tmp_path / "p.csv"
    np.savetxt(path, pts, delimiter=",")
    code, out, _ = run(capsys, "track", "ur5", "--points", str(path), "--target", "position")
    assert code == 0 and "6 targets, 6 reached" in out
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2\n3,4\n")
    code, _, err = run(capsys, "track", "ur5", "--points", str(bad))
    assert code == 2 and "(n, 3)" in err
    code, _, err = run(capsys, "track", "ur5", "--dataset", "III")
    assert code == 2 and "unknown data set" in err


def test_track_ladder_options_and_breaks(capsys, tmp_path):
    robot = pinik.load_robot("ur5", tip="tool0")
    pts = np.linspace([0.35, -0.2, 0.3], [0.45, 0.2, 0.3], 12)
    path = tmp_path / "p.csv"
    np.savetxt(path, pts, delimiter=",")
    argv = ["track", "ur5", "--points", str(path)]  # upright: the tool z axis down
    code, out, err = run(capsys, *argv, "--ladder", "always", "--max-step", "0.02", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["method"] == "ladder" and data["max_step"] == 0.02 and all(data["reached"])
    q = np.array(data["q"])
    big = [
        i + 1
        for i in range(len(q) - 1)
        if np.abs(pin.difference(robot.model, q[i], q[i + 1])).max() > 0.02
    ]
    assert big and [b["index"] for b in data["breaks"]] == big
    assert data["status"] == "discontinuous"
    code, out, err = run(capsys, *argv, "--ladder", "never", "--max-step", "0.5")
    assert code == 0, err
    assert "status: reached" in out and "by the tunnel" in out
    code, _, err = run(capsys, *argv, "--ladder", "sometimes")
    assert code == 2 and "--ladder" in err


def test_track_cli_constants_are_the_librarys():
    from pinik.cli import track as cli
    from pinik.path.ladder import OBJECTIVES
    from pinik.path.tunnel import DEFAULT_MAX_STEP, LADDERS

    assert (cli.LADDERS, cli.OBJECTIVES, cli.DEFAULT_MAX_STEP) == (
        LADDERS,
        OBJECTIVES,
        DEFAULT_MAX_STEP,
    )


def test_grasp_json_and_errors(capsys):
    code, out, err = run(capsys, "grasp", "human_hand", "--object", "cylinder:0.03,0.15", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["reached"] and data["collision_free"] and len(data["q"]) == 20
    code, _, err = run(capsys, "grasp", "human_hand", "--object", "cone:1")
    assert code == 2 and "cylinder:RADIUS" in err
    code, _, err = run(capsys, "grasp", "allegro_right_hand")
    assert code == 2 and "--thumb" in err and "link_15.0_tip" in err


def test_reach_json(capsys, tmp_path):
    code, out, err = run(
        capsys,
        "reach",
        "ur5",
        "--tip",
        "tool0",
        "--region",
        "0.2",
        "-0.2",
        "0.2",
        "0.6",
        "0.2",
        "0.4",
        "--resolution",
        "0.2",
        "--orientations",
        "2",
        "--workers",
        "1",
        "--npz",
        str(tmp_path / "r.npz"),
        "--png",
        str(tmp_path / "r.png"),
        "--html",
        str(tmp_path / "r.html"),
        "--json",
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["cells"] == 4 and 0 < data["reachable_cells"] <= 4
    assert all(Path(p).is_file() for p in data["files"].values())
    code, _, err = run(capsys, "reach", "ur5", "--orientations", "-3")
    assert code == 2 and "--orientations" in err


def test_bench_needs_a_known_benchmark(capsys):
    try:
        code = main(["bench", "fastest"])
    except SystemExit as exc:
        code = exc.code
    assert code == 2 and "invalid choice" in capsys.readouterr().err


def test_version_is_the_package_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.strip() == f"pinik {pinik.__version__}"
    assert pinik.__version__ == importlib.metadata.version("pinik")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["solve", "ur5", "--position", "0.3", "0", "0.3", "--seed", "-1"], "--seed"),
        (["solve", "ur5", "--position", "0.3", "0", "0.3", "--max-solutions", "0"], "at least 1"),
        (["solve", "ur5", "--position", "0.3", "0", "0.3", "--max-solutions", "3x"], "whole"),
        (["demo", "--seed", "1.5"], "--seed"),
        (["reach", "ur5", "--workers", "0"], "--workers"),
    ],
)
def test_counts_and_seeds_are_checked_while_parsing(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "argv",
    [
        ["demo", "--export", "/proc/pinik/x.html"],
        ["reach", "ur5", "--npz", "/proc/x.npz"],
        ["reach", "ur5", "--png", "/proc/x.png"],
        ["reach", "ur5", "--html", "/proc/x.html"],
    ],
)
def test_unwritable_outputs_fail_before_the_work(capsys, argv, monkeypatch):
    import pinik.model.loading

    def no_work(*args, **kwargs):
        raise AssertionError("the work started before the output path was checked")

    monkeypatch.setattr(pinik.model.loading, "load_robot", no_work)
    monkeypatch.setattr(pinik, "load_robot", no_work)
    code, out, err = run(capsys, *argv)
    assert code == 2 and "cannot write" in err and "/proc/" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_output_check_leaves_no_file_and_refuses_folders(tmp_path):
    from pinik.core.errors import OutputPathError
    from pinik.core.output import writable_path

    target = tmp_path / "new" / "deeper" / "page.html"
    assert writable_path(target) == target
    assert target.parent.is_dir() and not target.exists()
    with pytest.raises(OutputPathError, match="folder"):
        writable_path(tmp_path)


def test_bench_outside_a_checkout_says_what_to_run(capsys, tmp_path, monkeypatch):
    import pinik.cli.bench

    monkeypatch.chdir(tmp_path)
    fake = tmp_path / "site" / "pinik" / "cli" / "bench.py"
    fake.parent.mkdir(parents=True)
    monkeypatch.setattr(pinik.cli.bench, "__file__", str(fake))
    code, _, err = run(capsys, "bench", "paths", "--seeds", "1")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "python scripts/bench_paths.py --seeds 1" in err


def test_bench_finds_the_scripts_of_the_checkout_from_another_folder(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no scripts/ here: the ones of the checkout pinik runs from
    with pytest.raises(SystemExit) as stop:
        main(["bench", "ik", "--help"])
    out = capsys.readouterr().out
    assert stop.value.code == 0 and "--targets" in out and "pinik: error" not in out


# ------------------------------------------------------------- collisions
PANDA_NEUTRAL = ["0", "0", "0", "-0.0698", "0", "0", "0", "0"]  # hand at (0.103, 0, 0.867)
PANDA_FREE = ["1.5", "-0.5", "0", "-1.5", "0", "1.5", "0", "0"]


def _world_file(tmp_path, obstacles, name="scene.json"):
    path = tmp_path / name
    path.write_text(json.dumps({"obstacles": obstacles}))
    return str(path)


@pytest.fixture
def block_world(tmp_path):
    block = {"name": "block", "type": "box", "size": [0.1, 0.1, 0.1], "position": [0.103, 0, 0.867]}
    return _world_file(tmp_path, [block])


def _table_rows(out):
    """The rows of the first table printed: the lines between the rule and the summary."""
    lines = out.splitlines()
    start = next(i for i, line in enumerate(lines) if set(line.replace(" ", "")) == {"-"}) + 1
    return [line.split() for line in lines[start:] if not line.startswith(("in collision", "free"))]


def test_check_prints_the_pairs_robot_collisions_finds(capsys, block_world):
    robot, world = pinik.load_robot("panda"), pinik.World.from_file(block_world)
    code, out, err = run(capsys, "check", "panda", "--q", *PANDA_NEUTRAL, "--world", block_world)
    assert code == 1, err
    expected = robot.collisions(np.array(PANDA_NEUTRAL, dtype=float), world)
    rows = _table_rows(out)
    assert [(r[0], r[1]) for r in rows] == [(c.first, c.second) for c in expected]
    assert [float(r[2]) for r in rows] == pytest.approx(
        [c.distance * 1e3 for c in expected], abs=1e-3
    )
    assert all(r[3] == "contact" for r in rows) and "world/block" in {r[1] for r in rows}
    assert f"in collision: {len(expected)} pair(s) in contact" in out
    # free: no pairs, the clearance as robot.clearance measures it
    code, out, _ = run(capsys, "check", "panda", "--q", *PANDA_FREE, "--world", block_world)
    q_free = np.array(PANDA_FREE, dtype=float)
    assert code == 0 and robot.collisions(q_free, world) == []
    assert out.startswith("no contacts; clearance ")
    assert float(out.split()[3]) == pytest.approx(robot.clearance(q_free, world) * 1e3, abs=1e-3)


def test_check_margin_and_json(capsys, block_world):
    robot, world = pinik.load_robot("panda"), pinik.World.from_file(block_world)
    q = np.array(PANDA_FREE, dtype=float)
    code, out, _ = run(
        capsys,
        "check",
        "panda",
        "--q",
        *PANDA_FREE,
        "--world",
        block_world,
        "--margin",
        "0.05",
        "--json",
    )
    data = json.loads(out)
    expected = robot.collisions(q, world, margin=0.05)
    assert code == 0 and data["free"] is True and expected
    assert [(c["first"], c["second"]) for c in data["contacts"]] == [
        (c.first, c.second) for c in expected
    ]
    assert [c["distance"] for c in data["contacts"]] == pytest.approx(
        [c.distance for c in expected]
    )
    assert data["clearance"] == pytest.approx(robot.clearance(q, world))
    assert all(0 <= c["distance"] < 0.05 for c in data["contacts"])
    # self-collision only, against the robot's own pairs
    code, out, _ = run(capsys, "check", "panda", "--q", *PANDA_NEUTRAL, "--json")
    assert code == 0 and json.loads(out)["world"] is None
    assert json.loads(out)["clearance"] == pytest.approx(robot.clearance(robot.neutral()))


@pytest.mark.parametrize(
    "argv, message",
    [
        (["check", "panda", "--q", "0", "0", "0"], "--q needs 8 values for panda"),
        (
            ["check", "panda", "--q", *PANDA_NEUTRAL, "--world", "/no/scene.json"],
            "--world: file not found: /no/scene.json",
        ),
        (["check", "panda", "--q", *PANDA_NEUTRAL, "--no-self-collision"], "nothing to check"),
        (["check", "panda", "--q", *PANDA_NEUTRAL, "--margin", "-1"], "must be at least 0"),
        (
            ["solve", "panda", "--position", "0.4", "0", "0.4", "--world", "/no/s.json"],
            "--world: file not found",
        ),
        (["solve", "panda", "--position", "0.4", "0", "0.4", "--clearance", "0.01"], "clearance="),
        (["track", "ur5", "--dataset", "I", "--world", "/no/s.json"], "file not found: /no/s.json"),
    ],
)
def test_collision_options_errors_are_one_line(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == 2 and message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_a_bad_world_file_is_one_line(capsys, tmp_path):
    wrong = _world_file(tmp_path, [{"name": "t", "type": "box", "size": [1, 1]}], "wrong.json")
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    for path, message in ((wrong, "obstacle 0 ('t')"), (str(broken), "is not JSON")):
        code, _, err = run(capsys, "check", "panda", "--q", *PANDA_NEUTRAL, "--world", path)
        assert code == 2 and message in err and len(err.strip().splitlines()) == 1


@pytest.fixture
def shelf_world(tmp_path):
    return _world_file(
        tmp_path,
        [
            {"name": "table", "type": "box", "size": [0.6, 1.0, 0.04], "position": [0.6, 0, 0.2]},
            {"name": "block", "type": "box", "size": [0.1, 0.1, 0.3], "position": [0.45, 0, 0.4]},
        ],
    )


def test_solve_with_a_world_prints_status_and_a_free_clearance(capsys, shelf_world):
    robot = pinik.load_robot("panda", tip="panda_hand")
    world = pinik.World.from_file(shelf_world)
    argv = [
        "solve",
        "panda",
        "--tip",
        "panda_hand",
        "--position",
        "0.45",
        "0.2",
        "0.45",
        "--rpy",
        "3.14159",
        "0",
        "0",
        "--world",
        shelf_world,
    ]
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["status"] == "reached" and data["world"] == shelf_world
    q = np.array(data["best"]["q"])
    assert robot.clearance(q, world) >= 0 and robot.collisions(q, world) == []
    assert data["best"]["clearance"] == pytest.approx(robot.clearance(q, world))
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "status: reached" in out and "clearance [mm]" in out
    row = _table_rows(out)[0]
    theta = robot.theta_from_q(q)
    assert [float(v) for v in row[1:8]] == pytest.approx(theta, abs=1e-4)  # same seed, same q
    assert float(row[-1]) == pytest.approx(robot.clearance(q, world) * 1e3, abs=1e-3)


def test_track_with_a_world_prints_each_clearance(capsys, shelf_world, tmp_path):
    robot = pinik.load_robot("panda", tip="panda_hand")
    world = pinik.World.from_file(shelf_world)
    points = tmp_path / "points.csv"
    np.savetxt(points, [[0.45, 0.25, 0.45], [0.45, 0.2, 0.45]], delimiter=",")
    code, out, err = run(
        capsys,
        "track",
        "panda",
        "--tip",
        "panda_hand",
        "--points",
        str(points),
        "--target",
        "position",
        "--world",
        shelf_world,
        "--k-best",
        "2",
        "--json",
    )
    assert code == 0, err
    data = json.loads(out)
    step = np.abs(pin.difference(robot.model, np.array(data["q"][0]), np.array(data["q"][1])))
    continuous = step.max() <= data["max_step"]
    expected = "reached" if continuous else "discontinuous"
    assert data["status"] == (expected if all(data["reached"]) else "not_reached")
    clearances = [robot.clearance(np.array(q), world) for q in data["q"]]
    assert data["clearances"] == pytest.approx(clearances)
    assert all(c >= 0 for c, r in zip(clearances, data["reached"]) if r)


# ------------------------------------------------------------------ pinik batch
@pytest.fixture(scope="module")
def ur5_poses():
    """UR5 tip poses from forward kinematics of random configurations, (12, 4, 4)."""
    import pinocchio as pin

    robot = pinik.load_robot("ur5", tip="tool0")
    rng = np.random.default_rng(7)
    data = robot.model.createData()
    frame = robot.model.getFrameId("tool0")
    poses = []
    for _ in range(12):
        q = robot.random_configuration(rng)
        pin.framesForwardKinematics(robot.model, data, q)
        poses.append(data.oMf[frame].homogeneous.copy())
    return robot, np.array(poses)


def fk_errors(robot, q, T):
    """Position [m] and rotation [rad] distance of tool0 at ``q`` from ``T``, by Pinocchio."""
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    M = data.oMf[robot.model.getFrameId("tool0")]
    goal = pin.SE3(T[:3, :3], T[:3, 3])
    return (
        float(np.linalg.norm(M.translation - goal.translation)),
        float(np.linalg.norm(pin.log3(goal.rotation.T @ M.rotation))),
    )


def test_batch_poses_npy_equal_solve_and_reach_the_poses(capsys, tmp_path, ur5_poses):
    robot, T = ur5_poses
    np.save(tmp_path / "T.npy", T)
    out = tmp_path / "res" / "b.npz"
    code, text, err = run(
        capsys,
        "batch",
        "ur5",
        "--tip",
        "tool0",
        "--poses",
        str(tmp_path / "T.npy"),
        "--out",
        str(out),
        "--quiet",
    )
    assert code == 0, err
    assert text.startswith("12 targets: 12 reached, 0 not reached in ") and str(out) in text
    assert err == ""  # --quiet: no progress bar
    with np.load(out) as f:
        a = {k: f[k] for k in f.files}
    assert {
        "reached",
        "done",
        "q",
        "position_error",
        "orientation_error",
        "cost",
        "solution_counts",
        "stop_reasons",
    } <= set(a)
    assert "solutions" not in a and a["q"].shape == (12, robot.nq)
    assert a["done"].all() and a["reached"].all() and (a["solution_counts"] == 1).all()
    targets = pinik.Targets.poses(T)
    for i in range(len(T)):
        one = pinik.solve(robot, targets[i], seed=i)
        assert np.array_equal(a["q"][i], one.best.q)
        assert a["stop_reasons"][i] == one.stats.stop_reason
        perr, oerr = fk_errors(robot, a["q"][i], T[i])
        assert perr <= 1e-6 and oerr <= 1e-6  # the precise preset's tolerances
        assert a["position_error"][i] == pytest.approx(perr, abs=1e-9)
        assert a["orientation_error"][i] == pytest.approx(oerr, abs=1e-7)


def test_batch_positions_csv_with_several_solutions(capsys, tmp_path, ur5_poses):
    robot, T = ur5_poses
    P = T[:6, :3, 3]
    np.savetxt(tmp_path / "P.csv", P, delimiter=",")
    out = tmp_path / "p.npz"
    code, text, err = run(
        capsys,
        "batch",
        "ur5",
        "--tip",
        "tool0",
        "--positions",
        str(tmp_path / "P.csv"),
        "--out",
        str(out),
        "--max-solutions",
        "3",
        "--seed",
        "5",
        "--json",
    )
    assert code == 0, err
    summary = json.loads(text)  # the progress bar went to stderr
    assert "6/6" in err
    assert summary["kind"] == "positions" and summary["targets"] == 6
    assert summary["reached"] == 6 and summary["solutions"] == 18
    assert summary["interrupted"] is False and summary["out"] == str(out)
    with np.load(out) as f:
        sols, offsets, counts = f["solutions"], f["solution_offsets"], f["solution_counts"]
        best = f["q"]
    assert np.array_equal(np.diff(offsets), counts) and offsets[-1] == len(sols)
    targets = pinik.Targets.positions(P)
    for i in range(len(P)):
        mine = sols[offsets[i] : offsets[i + 1]]
        one = pinik.solve(robot, targets[i], max_solutions=3, seed=5 + i)
        assert np.array_equal(mine, np.array([s.q for s in one.solutions]))
        assert np.array_equal(best[i], mine[0])
        for q in mine:  # each reaches the position (independently, with Pinocchio)
            T_goal = np.eye(4)
            T_goal[:3, 3] = P[i]
            assert fk_errors(robot, q, T_goal)[0] <= 1e-6


def test_batch_poses_csv_rows_and_upright(capsys, tmp_path, ur5_poses):
    robot, T = ur5_poses
    np.savetxt(tmp_path / "T.csv", T[:4].reshape(4, 16), delimiter=",")
    code, _, err = run(
        capsys,
        "batch",
        "ur5",
        "--tip",
        "tool0",
        "--poses",
        str(tmp_path / "T.csv"),
        "--out",
        str(tmp_path / "t.npz"),
        "--quiet",
    )
    assert code == 0, err
    with np.load(tmp_path / "t.npz") as f:
        q = f["q"]
    assert all(max(fk_errors(robot, q[i], T[i])) <= 1e-6 for i in range(4))
    np.save(tmp_path / "U.npy", T[:4, :3, 3])
    code, text, err = run(
        capsys,
        "batch",
        "ur5",
        "--tip",
        "tool0",
        "--upright",
        str(tmp_path / "U.npy"),
        "--axis",
        "0",
        "0",
        "-1",
        "--out",
        str(tmp_path / "u.npz"),
        "--json",
        "--quiet",
    )
    assert code == 0, err
    assert json.loads(text)["kind"] == "upright"
    with np.load(tmp_path / "u.npz") as f:
        q, reached = f["q"], f["reached"]
    targets = pinik.Targets.upright(T[:4, :3, 3], axis=(0, 0, -1))
    for i in range(4):
        assert np.array_equal(q[i], pinik.solve(robot, targets[i], seed=i).best.q)
        if reached[i]:  # the tip's z axis points down
            z = robot.fk(q[i]).rotation[:, 2]
            assert np.degrees(np.arccos(np.clip(-z[2], -1, 1))) < 1e-3


@pytest.mark.parametrize(
    "content, flag, message",
    [
        (np.zeros((5, 2)), "--positions", "must hold (n, 3) positions"),
        (np.zeros((5, 3, 3)), "--poses", "must hold (n, 4, 4) poses"),
        (np.zeros((0, 3)), "--positions", "holds no targets"),
        (np.tile(np.eye(4), (2, 1, 1)), "--upright", "(n, 3)"),
        (np.array([np.eye(4) + np.diag([0, 0, 0, 1.0])]), "--poses", "last row must be 0 0 0 1"),
        (np.array([np.diag([1.0, 1, -1, 1])]), "--poses", "not a rotation matrix"),
        (np.array([[0.3, 0.1, np.nan]]), "--positions", "NaN"),
    ],
)
def test_batch_bad_files_are_one_line_with_exit_2(capsys, tmp_path, content, flag, message):
    path = tmp_path / "bad.npy"
    np.save(path, content)
    code, out, err = run(capsys, "batch", "ur5", flag, str(path), "--out", str(tmp_path / "o.npz"))
    assert code == 2 and message in err and str(path) in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err and out == ""
    assert not (tmp_path / "o.npz").exists()


def test_batch_unreadable_files_and_bad_options(capsys, tmp_path):
    (tmp_path / "words.csv").write_text("a,b,c\n")
    for argv, message in [
        (["--positions", str(tmp_path / "missing.npy")], "--positions: file not found"),
        (["--positions", str(tmp_path / "words.csv")], "cannot read targets from"),
        (["--positions", str(tmp_path / "words.csv"), "--axis", "0", "0", "1"], "--axis"),
        (["--positions", "p.csv", "--poses", "t.npy"], "not allowed with"),
        (["--positions", "p.csv", "--all", "--max-solutions", "2"], "not allowed with"),
        (["--positions", "p.csv", "--workers", "0"], "--workers"),
        ([], "one of the arguments --poses --positions --upright is required"),
        (["--positions", str(tmp_path / "words.csv"), "--out", "/proc/x.npz"], "cannot write"),
    ]:
        code, _, err = run(capsys, "batch", "ur5", *argv)
        assert code == 2 and message in err and len(err.strip().splitlines()) == 1, (argv, err)


def test_batch_checkpoint_resumes_without_solving_again(capsys, tmp_path, ur5_poses):
    robot, T = ur5_poses
    np.save(tmp_path / "P.npy", T[:, :3, 3])
    folder = tmp_path / "ck"
    argv = [
        "batch",
        "ur5",
        "--tip",
        "tool0",
        "--positions",
        str(tmp_path / "P.npy"),
        "--checkpoint",
        str(folder),
        "--chunk-size",
        "5",
        "--workers",
        "1",
        "--quiet",
    ]
    code, first, err = run(capsys, *argv, "--out", str(tmp_path / "a.npz"))
    assert code == 0 and "resumed" not in first, err
    chunks = sorted(folder.glob("chunk_*.npz"))
    assert len(chunks) == 3  # 12 targets in chunks of 5
    written = {p.name: p.stat().st_mtime_ns for p in chunks}
    code, again, err = run(capsys, *argv, "--out", str(tmp_path / "b.npz"), "--json")
    assert code == 0, err
    summary = json.loads(again)
    assert summary["resumed"] == 12 and summary["reached"] == 12
    assert summary["targets_per_second"] is None  # nothing was solved: no rate
    assert {p.name: p.stat().st_mtime_ns for p in folder.glob("chunk_*.npz")} == written
    with np.load(tmp_path / "a.npz") as a, np.load(tmp_path / "b.npz") as b:
        assert np.array_equal(a["q"], b["q"]) and np.array_equal(a["reached"], b["reached"])


def test_batch_interrupted_writes_what_is_done_and_exits_130(
    capsys, tmp_path, ur5_poses, monkeypatch
):
    import pinik.batch.solve

    robot, T = ur5_poses
    np.save(tmp_path / "T.npy", T)
    calls = []

    def ctrl_c_on_the_second_chunk(solved):
        def chunk(*args, **kwargs):
            calls.append(1)
            if len(calls) == 2:
                raise KeyboardInterrupt
            return solved(*args, **kwargs)

        return chunk

    # poses of a UR5 run solve_chunk (the closed form per pose), other batches first_chunk
    chunks = {name: getattr(pinik.batch.solve, name) for name in ("first_chunk", "solve_chunk")}
    for name, solved in chunks.items():
        monkeypatch.setattr(pinik.batch.solve, name, ctrl_c_on_the_second_chunk(solved))
    out = tmp_path / "o.npz"
    argv = [
        "batch",
        "ur5",
        "--tip",
        "tool0",
        "--poses",
        str(tmp_path / "T.npy"),
        "--out",
        str(out),
        "--checkpoint",
        str(tmp_path / "ck"),
        "--chunk-size",
        "4",
        "--workers",
        "1",
    ]
    code, text, err = run(capsys, *argv)
    assert code == 130
    assert text.startswith("interrupted: 12 targets: 4 reached, 0 not reached, 8 not done")
    assert "interrupted: 4 of 12 targets done" in err and "Traceback" not in err
    with np.load(out) as f:
        done, q = f["done"], f["q"]
    assert done.tolist() == [True] * 4 + [False] * 8 and np.isnan(q[4:]).all()
    targets = pinik.Targets.poses(T)
    assert all(
        np.array_equal(q[i], pinik.solve(robot, targets[i], seed=i).best.q) for i in range(4)
    )
    for name, solved in chunks.items():
        monkeypatch.setattr(pinik.batch.solve, name, solved)
    code, text, _ = run(capsys, *argv, "--quiet")  # the same call resumes and finishes
    assert code == 0 and "4 of them resumed" in text and "12 reached" in text


@pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGINT")
def test_batch_ctrl_c_on_workers_exits_130_with_the_done_targets(tmp_path, ur5_poses):
    import os
    import signal
    import time

    robot, _ = ur5_poses
    rng = np.random.default_rng(1)
    T = np.array([robot.fk(robot.random_configuration(rng)).homogeneous for _ in range(2000)])
    np.save(tmp_path / "T.npy", T)
    env = {**os.environ, "PYTHONPATH": str(Path(pinik.__file__).resolve().parents[1])}
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "pinik.cli.main",
            "batch",
            "ur5",
            "--tip",
            "tool0",
            "--poses",
            str(tmp_path / "T.npy"),
            "--all",
            "--workers",
            "2",
            "--chunk-size",
            "4",
            "--out",
            str(tmp_path / "o.npz"),
            "--checkpoint",
            str(tmp_path / "ck"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        start_new_session=True,  # its own process group, as a terminal gives a command
    )
    try:
        waited = time.perf_counter()
        while (
            not list((tmp_path / "ck").glob("chunk_*.npz")) and time.perf_counter() - waited < 120
        ):
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C does: the whole group gets it
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert out.startswith("interrupted: 2000 targets: ") and "not done" in out
    with np.load(tmp_path / "o.npz") as f:
        done, q, offsets = f["done"], f["q"], f["solution_offsets"]
        solutions = f["solutions"]
    assert 0 < done.sum() < 2000 and np.isnan(q[~done]).all()
    i = int(np.argmax(done))
    one = pinik.solve(robot, pinik.Targets.poses(T)[i], all_solutions=True, seed=i)
    assert np.array_equal(solutions[offsets[i] : offsets[i + 1]], [s.q for s in one.solutions])


# ------------------------------------------------ orientations, pose paths, angles, files
def _fk(robot, q):
    """The tip placement of ``q`` by plain Pinocchio."""
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    return data.oMf[robot.model.getFrameId(robot.tip)]


def _rotation_angle(R, goal):
    import pinocchio as pin

    return float(np.linalg.norm(pin.log3(R.T @ goal)))


def test_quat_is_the_rotation_rpy_gives(capsys):
    from scipy.spatial.transform import Rotation

    rpy = (2.9, 0.3, -0.5)
    goal = Rotation.from_euler("xyz", rpy).as_matrix()  # roll about x, then pitch, then yaw
    quat = Rotation.from_euler("xyz", rpy).as_quat()  # x, y, z, w
    robot = pinik.load_robot("ur5", tip="tool0")
    base = ["solve", "ur5", "--tip", "tool0", "--position", "0.4", "0.2", "0.3", "--json"]
    answers = {}
    for name, flag in [
        ("rpy", ["--rpy", *map(str, rpy)]),
        ("quat", ["--quat", *map(str, quat)]),
        ("scaled", ["--quat", *map(str, -3.0 * quat)]),  # the same rotation, not unit
    ]:
        code, out, err = run(capsys, *base, *flag)
        assert code == 0, err
        data = json.loads(out)
        assert data["reached"], name
        for s in data["solutions"]:
            placement = _fk(robot, s["q"])
            assert np.allclose(placement.translation, [0.4, 0.2, 0.3], atol=1e-5)
            assert _rotation_angle(placement.rotation, goal) < 1e-4, name
        answers[name] = np.array(data["best"]["q"])
    # the same target: the same seed finds the same configuration
    assert np.allclose(answers["rpy"], answers["quat"], atol=1e-6)
    assert np.allclose(answers["quat"], answers["scaled"], atol=1e-6)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--rpy", "0", "0", "0", "--quat", "0", "0", "0", "1"], "--quat: not allowed with"),
        (["--quat", "0", "0", "0", "0"], "--quat: the quaternion"),
        (["--quat", "0", "0", "1"], "--quat: expected 4 arguments"),
        (["--quat", "0", "0", "nan", "1"], "not a finite number"),
        (["--quat", "0", "0", "0", "1", "--upright"], "not allowed with"),
    ],
)
def test_quat_errors_are_one_line(capsys, extra, message):
    code, _, err = run(capsys, "solve", "ur5", "--position", "0.4", "0.2", "0.3", *extra)
    assert code == 2 and message in err
    assert err.startswith("pinik: error: ") and err.count("\n") == 1


def _ur5_pose_path(n=8):
    """Tip poses of ur5 along a smooth joint motion (reachable, orientation changing)."""
    robot = pinik.load_robot("ur5", tip="tool0")
    q0 = np.array([0.1, -1.2, 1.4, -1.6, -1.5, 0.3])
    dq = np.array([0.5, 0.2, -0.3, 0.4, 0.3, -0.6])
    return robot, [_fk(robot, q0 + t * dq).copy() for t in np.linspace(0.0, 1.0, n)]


def _json_pose_entries(poses):
    """Each pose written with a quaternion, roll-pitch-yaw or rotation matrix in turn."""
    import pinocchio as pin

    entries = []
    for i, M in enumerate(poses):
        entry = {"position": M.translation.tolist()}
        if i % 3 == 0:
            entry["quaternion"] = pin.Quaternion(M.rotation).coeffs().tolist()  # x, y, z, w
        elif i % 3 == 1:
            entry["rpy"] = pin.rpy.matrixToRpy(M.rotation).tolist()
        else:
            entry["rotation"] = M.rotation.tolist()
        entries.append(entry)
    return entries


@pytest.mark.parametrize("kind", ["json", "npy", "npz"])
def test_track_a_pose_path_file(capsys, tmp_path, kind):
    robot, poses = _ur5_pose_path()
    if kind == "json":
        file = tmp_path / "path.json"
        file.write_text(json.dumps(_json_pose_entries(poses)))
    elif kind == "npy":
        file = tmp_path / "path.npy"
        np.save(file, np.array([M.homogeneous for M in poses]))
    else:
        file = tmp_path / "path.npz"
        np.savez(file, poses=np.array([M.homogeneous for M in poses]))
    code, out, err = run(capsys, "track", "ur5", "--tip", "tool0", "--poses", str(file), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert all(data["reached"]) and len(data["q"]) == len(poses)
    for q, angles, goal in zip(data["q"], data["angles"], poses):
        placement = _fk(robot, q)
        assert np.linalg.norm(placement.translation - goal.translation) < 1e-4
        assert _rotation_angle(placement.rotation, goal.rotation) < 1e-3
        assert len(angles) == robot.dof
    steps = np.abs(np.diff(np.array(data["q"]), axis=0)).max()
    assert steps == pytest.approx(data["max_joint_step"], abs=1e-9)


@pytest.mark.parametrize(
    "entries, message",
    [
        (
            [{"position": [0.4, 0, 0.3], "rpy": [0, 0, 0]}, {"position": [0.4, 0, 0.3]}],
            'pose 1 needs a "position" [m] and one orientation',
        ),
        ([{"position": [0.4, 0, 0.3], "quaternion": [0, 0, 0, 0]}], "pose 0: the quaternion"),
        (
            [{"position": [0.4, 0, 0.3], "rpy": [0, 0, 0], "quaternion": [0, 0, 0, 1]}],
            'pose 0 needs a "position"',
        ),
        (
            [{"position": [0.4, 0, 0.3], "rpy": [0, 0, 0]}, {"position": [1, 2], "rpy": [0, 0, 0]}],
            "pose 1:",
        ),
        ([{"position": [0.4, 0, 0.3], "rotation": [[2, 0, 0], [0, 1, 0], [0, 0, 1]]}], "pose 0:"),
        ([{"position": [0.4, 0, 0.3], "rpy": [0, 0, 0], "speed": 1}], "pose 0 has unknown keys"),
        ([], "non-empty JSON list"),
    ],
)
def test_a_bad_pose_path_is_refused_before_any_work(
    capsys, tmp_path, monkeypatch, entries, message
):
    def no_work(*args, **kwargs):
        raise AssertionError("the robot was loaded before the poses were checked")

    monkeypatch.setattr(pinik, "load_robot", no_work)
    file = tmp_path / "path.json"
    file.write_text(json.dumps(entries))
    code, _, err = run(capsys, "track", "ur5", "--poses", str(file))
    assert code == 2 and message in err, err
    assert err.startswith(f"pinik: error: --poses {file}") and err.count("\n") == 1


def test_a_bad_pose_array_and_options(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(pinik, "load_robot", None)  # never reached
    columns = np.tile(np.eye(4), (3, 1, 1))
    columns[1, 3, :3] = 0.2  # a translation written into the last row
    cases = [
        (np.zeros((4, 3, 3)), "must hold (n, 4, 4) poses"),
        (columns, "pose 1 is not a homogeneous transform"),
        (np.zeros((0, 4, 4)), "holds no poses"),
    ]
    for array, message in cases:
        np.save(tmp_path / "p.npy", array)
        code, _, err = run(capsys, "track", "ur5", "--poses", str(tmp_path / "p.npy"))
        assert code == 2 and message in err, err
    np.save(tmp_path / "p.npy", np.tile(np.eye(4), (2, 1, 1)))
    code, _, err = run(
        capsys, "track", "ur5", "--poses", str(tmp_path / "p.npy"), "--target", "position"
    )
    assert code == 2 and "--target and --axis are for --points" in err


def _continuous_angles(model, q):
    """One angle per joint of ``q``, read from Pinocchio's joint models (atan2 for cos/sin)."""
    out = []
    for joint in list(model.joints)[1:]:
        i = joint.idx_q
        out.append(np.arctan2(q[i + 1], q[i]) if joint.nq == 2 else q[i])
    return np.array(out)


def test_json_gives_one_angle_per_joint_for_continuous_joints(capsys):
    robot = pinik.load_robot("kinova")
    assert robot.nq == robot.dof + int(robot.continuous.sum())  # cos, sin per continuous joint
    goal = robot.fk(robot.random_configuration(np.random.default_rng(2))).translation
    code, out, err = run(
        capsys, "solve", "kinova", "--position", *map(str, goal), "--max-solutions", "3", "--json"
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["reached"] and len(data["joints"]) == robot.dof
    for s in [data["best"], *data["solutions"]]:
        q = np.array(s["q"])
        assert len(q) == robot.nq and len(s["angles"]) == robot.dof
        assert np.allclose(s["angles"], _continuous_angles(robot.model, q), atol=1e-12)
    # the table shows the same angles, one column per joint
    code, out, _ = run(
        capsys, "solve", "kinova", "--position", *map(str, goal), "--max-solutions", "3"
    )
    row = next(line for line in out.splitlines() if line.strip().startswith("1 "))
    numbers = [float(v) for v in row.split()[1 : 1 + robot.dof]]
    assert np.allclose(numbers, data["best"]["angles"], atol=6e-5)


def test_check_json_gives_angles(capsys):
    robot = pinik.load_robot("kinova")
    q = robot.random_configuration(np.random.default_rng(4))
    code, out, err = run(capsys, "check", "kinova", "--q", *map(str, q), "--json")
    assert code in (0, 1), err
    data = json.loads(out)
    assert np.allclose(data["angles"], _continuous_angles(robot.model, q), atol=1e-12)


def test_missing_files_say_file_not_found_with_a_close_name(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "arm4.urdf").write_text(
        (Path(pinik.__file__).parent.parent / "models" / "paper_arm.urdf").read_text()
    )
    (tmp_path / "scene.json").write_text('{"obstacles": []}')
    (tmp_path / "targets.json").write_text("[]")
    np.save(tmp_path / "poses.npy", np.tile(np.eye(4), (2, 1, 1)))
    at = ["--position", "0.3", "0", "0.3"]
    cases = [
        (["solve", "arm4.urfd", *at], "file not found: arm4.urfd (did you mean arm4.urdf?)"),
        (
            ["solve", "arm4.urdf", *at, "--world", "scene.jsn"],
            "--world: file not found: scene.jsn (did you mean scene.json?)",
        ),
        (
            ["solve", "baxter", "--targets", "target.json"],
            "--targets: file not found: target.json (did you mean targets.json?)",
        ),
        (
            ["track", "arm4.urdf", "--poses", "pose.npy"],
            "--poses: file not found: pose.npy (did you mean poses.npy?)",
        ),
        (["track", "arm4.urdf", "--points", "poses.csv"], "--points: file not found: poses.csv"),
        (["batch", "arm4.urdf", "--poses", "poses.np"], "(did you mean poses.npy?)"),
        (["check", "arm4.urdf", "--q", "0", "--world", "scen.json"], "did you mean scene.json?"),
        (["demo", "--world", "Scene.json", "--no-export"], "did you mean scene.json?"),
        (["design", "arm4.urdf", "--dataset", "sets/I.json"], "--dataset: file not found"),
        (["grasp", "hand.urdf"], "file not found: hand.urdf"),
    ]
    for argv, message in cases:
        code, _, err = run(capsys, *argv)
        assert code == 2 and message in err, (argv, err)
        assert err.startswith("pinik: error: ") and err.count("\n") == 1


def test_an_unknown_robot_names_the_close_ones_and_where_to_see_all(capsys):
    with pytest.raises(pinik.UnknownRobotError) as err:
        pinik.load_robot("pnda")
    message = str(err.value)
    assert "did you mean panda" in message and "pinik info" in message
    assert len(message) < 250 and "talos_legs" not in message  # not the whole list
    code, out, _ = run(capsys, "info", "--json")
    names = json.loads(out)
    assert code == 0 and "ur5" in names["example_robot_data"] and "paper_arm" in names["shipped"]
    assert set(names["shipped"]) | set(names["example_robot_data"]) == set(err.value.known)
    code, _, err = run(capsys, "info", "--tip", "tool0")
    assert code == 2 and "--tip and --base need a robot" in err


# one user error per subcommand: a bad option (argparse) and one found while running
_USER_ERRORS = {
    "solve": ["solve", "nope.urdf", "--position", "0", "0", "0"],
    "track": ["track", "nope.urdf", "--dataset", "I"],
    "batch": ["batch", "ur5", "--poses", "missing.npy"],
    "grasp": ["grasp", "human_hand", "--object", "cone:1"],
    "reach": ["reach", "nope.urdf"],
    "design": ["design", "nope.urdf", "--dataset", "I"],
    "place": ["place", "nope.urdf", "--dataset", "I", "--region", "0", "0", "1", "1"],
    "check": ["check", "ur5", "--q", "0"],
    "bench": ["bench", "fastest"],
    "info": ["info", "ur5", "--tip", "nope"],
    "demo": ["demo", "--arm", "nope.urdf", "--no-export"],
    "warmup": ["warmup", "now"],
}


def _subcommands():
    import argparse

    from pinik.cli.main import build_parser

    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sorted(action.choices)


def test_every_subcommand_is_covered_by_the_prefix_test():
    assert sorted(_USER_ERRORS) == _subcommands()


@pytest.mark.parametrize("command", sorted(_USER_ERRORS))
def test_every_subcommand_uses_one_error_prefix(capsys, tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    cases = [_USER_ERRORS[command], [command, "--no-such-option"]]
    if command == "bench":  # the options of the benchmark script itself
        cases.append(["bench", "ik", "--no-such-option"])
    for argv in cases:
        code, out, err = run(capsys, *argv)
        assert code == 2, (argv, err)
        assert err.startswith("pinik: error: ") and err.count("\n") == 1, (argv, err)
        assert "Traceback" not in err and out == ""
