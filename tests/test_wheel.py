"""pinik as users install it: a built wheel in a fresh virtual environment, run from elsewhere.

The sdist and the wheel are built from the checkout (the wheel from the sdist, as
``python -m build`` does), the wheel is installed with ``--no-deps`` into a new
virtual environment that reuses the test environment's packages, and everything
shipped is loaded from a folder that has no ``models/``: every model, every hand,
every data set, then ``pinik demo --export``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import tarfile
import textwrap
import zipfile
from pathlib import Path

import pytest

import pinik

ROOT = Path(__file__).resolve().parent.parent
URDFS = sorted(
    str(p.relative_to(ROOT / "models"))
    for p in (*(ROOT / "models").glob("*.urdf"), *(ROOT / "models").glob("arms/*.urdf"))
)
SHIPPED = sorted(Path(p).stem for p in URDFS)
SCENES = sorted(p.name for p in (ROOT / "models" / "scenes").glob("*.json"))


def _run(cmd, cwd, timeout=600, check=True):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    proc = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"{cmd} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    if not (ROOT / "pyproject.toml").is_file():
        pytest.skip("not a source checkout")
    pytest.importorskip("build")
    dist = tmp_path_factory.mktemp("dist")
    _run([sys.executable, "-m", "build", "--sdist", "--wheel", "--outdir", dist, ROOT], cwd=dist)
    (wheel,) = dist.glob("pinik-*.whl")
    (sdist,) = dist.glob("pinik-*.tar.gz")
    return wheel, sdist


@pytest.fixture(scope="module")
def venv(built, tmp_path_factory):
    """A fresh virtual environment with the wheel; dependencies come from this environment."""
    wheel, _ = built
    env_dir = tmp_path_factory.mktemp("venv") / "env"
    _run([sys.executable, "-m", "venv", "--without-pip", env_dir], cwd=env_dir.parent)
    python = env_dir / "bin" / "python"
    site = _run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=env_dir
    ).stdout.strip()
    # this environment's packages (and the .pth files they rely on) after the new one's own
    outer = sysconfig.get_paths()["purelib"]
    Path(site, "_pinik_test_deps.pth").write_text(f"import site; site.addsitedir({outer!r})\n")
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            python,
            "install",
            "--quiet",
            "--no-deps",
            "--no-index",
            wheel,
        ],
        cwd=env_dir,
    )
    return env_dir


def test_wheel_and_sdist_hold_the_shipped_files(built):
    wheel, sdist = built
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "pinik/py.typed" in names
    for urdf in URDFS:
        assert f"pinik/models/{urdf}" in names
    for scene in SCENES:
        assert f"pinik/models/scenes/{scene}" in names
    with tarfile.open(sdist) as tar:
        members = {m.split("/", 1)[1] for m in tar.getnames() if "/" in m}
    for urdf in URDFS:
        assert f"models/{urdf}" in members
    for scene in SCENES:
        assert f"models/scenes/{scene}" in members


def test_installed_wheel_loads_everything_from_another_folder(venv, tmp_path):
    assert SHIPPED and SCENES
    work = tmp_path / "elsewhere"
    work.mkdir()
    script = textwrap.dedent(
        f"""
        import json, pinik
        from pinik.core.resources import shipped_names
        robots = {{}}
        for name in shipped_names():
            robot = pinik.load_robot(name)
            q = robot.random_configuration(0)
            res = pinik.solve(robot, pinik.Target.position(robot.fk(q).translation), seed=0)
            robots[name] = [robot.dof, bool(res.reached)]
        hand_names = {[s for s in SHIPPED if "hand" in s]!r}
        hands = {{n: len(pinik.load_hand(n).fingers) for n in hand_names}}
        sets = {{n: len(pinik.load_dataset(n).trajectories) for n in ("I", "II")}}
        print(json.dumps(dict(file=pinik.__file__, version=pinik.__version__,
                              shipped=shipped_names(), robots=robots, hands=hands, sets=sets)))
        """
    )
    out = json.loads(_run([venv / "bin" / "python", "-c", script], cwd=work).stdout)
    assert Path(out["file"]).resolve().is_relative_to(venv.resolve())
    assert out["version"] == pinik.__version__
    assert out["shipped"] == SHIPPED
    assert all(reached for _, reached in out["robots"].values()), out["robots"]
    assert out["robots"]["paper_arm"][0] == 6
    assert all(n >= 2 for n in out["hands"].values()) and len(out["hands"]) >= 2
    assert out["sets"]["I"] > 0 and out["sets"]["II"] > 0
    assert not (work / "models").exists()


def test_installed_command_runs_the_demo_and_says_where_benchmarks_are(venv, tmp_path):
    pinik_cmd = venv / "bin" / "pinik"
    version = _run([pinik_cmd, "--version"], cwd=tmp_path).stdout.strip()
    assert version == f"pinik {pinik.__version__}"
    demo = _run([pinik_cmd, "demo", "--export", "page.html"], cwd=tmp_path)
    assert "tasks done" in demo.stdout
    page = tmp_path / "page.html"
    assert page.stat().st_size > 500_000
    assert "http://" not in page.read_text()[:2000]
    bench = _run([pinik_cmd, "bench", "ik", "--targets", "5"], cwd=tmp_path, check=False)
    assert bench.returncode == 2
    lines = bench.stderr.strip().splitlines()
    assert len(lines) == 1 and "python scripts/bench_ik.py --targets 5" in lines[0], bench.stderr


def test_the_wheel_ships_compiled_kernels_and_a_fresh_install_does_not_compile(
    built, venv, tmp_path
):
    wheel, _ = built
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "pinik/kernels/compiled/KEY" in names
    assert any(n.startswith("pinik/kernels/compiled/kernels/mlsl.") for n in names)
    shipped = zipfile.ZipFile(wheel).read("pinik/kernels/compiled/KEY").decode().strip()
    installed_key = _run(
        [venv / "bin" / "python", "-c", "from pinik.kernels import jit; print(jit.kernel_key())"],
        cwd=tmp_path,
    ).stdout.strip()
    if shipped != installed_key:
        pytest.skip("the wheel was built with other numba/numpy versions than this environment's")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.pop("PINIK_KERNEL_CACHE", None)
    for name in ("HOME", "XDG_CACHE_HOME", "NUMBA_CACHE_DIR"):
        (tmp_path / name).mkdir()
        env[name] = str(tmp_path / name)
    script = textwrap.dedent(
        """
        import numpy as np, pinik
        from pinik.kernels import jit
        arm = pinik.load_robot("paper_arm")
        pose = arm.fk(np.array([0.3, 1.2, -0.8, 0.5, 0.9, -0.4]) + 0.1)
        one = pinik.solve(arm, pinik.Target.pose(pose.translation, pose.rotation), seed=3)
        every = pinik.solve(arm, pinik.Target.position(pose.translation), all_solutions=True)
        # paths along curves of solutions: the tunnel's slide, the ladder's walk, a world
        panda = pinik.load_robot("panda", tip="panda_hand")
        world = pinik.World()
        world.add_box("block", (0.1, 0.1, 0.1), ((0.6, 0.4, 0.5), (0.0, 0.0, 0.0)))
        M = panda.fk(panda.neutral())
        poses = [pinik.Target.pose(M.translation + [0, 0.01 * i, 0], M.rotation) for i in range(4)]
        ladder = pinik.track(panda, poses, world=world, seed=0)
        tunnel = pinik.track(panda, poses, ladder="never", seed=0)
        assert ladder.method == "ladder" and ladder.all_reached and tunnel.all_reached
        print(one.reached, every.reached, one.stats.compile_time, jit.compile_seconds())
        """
    )
    command = [venv / "bin" / "python", "-c", script]
    proc = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["True", "True", "0.0", "0.0"], proc.stdout + proc.stderr
    assert "compiling" not in proc.stderr
    assert (tmp_path / "NUMBA_CACHE_DIR" / "pinik" / f"kernels-{installed_key}" / "KEY").is_file()
