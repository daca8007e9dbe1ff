"""Benchmark the first hour of a new user: the first calls of a fresh wheel install.

Each checkout given is built into a wheel (``python -m build --wheel``, as a user's
``pip install .`` or a published wheel is built) and installed with ``--no-deps``
into a new virtual environment that reuses this environment's dependencies. Every
measurement then runs in a new process, from an empty folder, with empty caches:
HOME, XDG_CACHE_HOME and NUMBA_CACHE_DIR point at new folders. Measured, in order,
in one process:

* ``import``: ``import pinik``;
* ``load``: ``load_robot("ur5", tip="tool0")``;
* ``first 6D solve``: one pose target (FK of a random configuration);
* ``first all solutions``: ``all_solutions=True`` on another pose;
* ``first target set``: the UR5's tool pose with its forearm's position;
* ``first collision case``: the Panda beside a table and a shelf, its hand
  pointing down into the table top (reachable only in collision);
* ``first solve_many``: 100 poses, against a loop of ``solve`` over the same ones
  (after it, the same again: the second call);

and, in a second new process, ``pinik demo`` (the whole command). The lines a
process prints on stderr about compiling are counted.

Usage:
    python scripts/bench_startup.py                         # this checkout
    python scripts/bench_startup.py --checkouts /tmp/base . # before and after, one run
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import sysconfig
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

FIRST_CALLS = textwrap.dedent(
    """
    import json, time
    t0 = time.perf_counter()
    import numpy as np
    import pinik
    times = {"import": time.perf_counter() - t0}

    def timed(name, call):
        began = time.perf_counter()
        out = call()
        times[name] = time.perf_counter() - began
        return out

    ur5 = timed("load", lambda: pinik.load_robot("ur5", tip="tool0"))
    rng = np.random.default_rng(1)
    poses = [ur5.fk(ur5.random_configuration(rng)) for _ in range(102)]
    first = timed("first 6D solve", lambda: pinik.solve(ur5, poses[0], seed=0))
    every = timed("first all solutions",
                  lambda: pinik.solve(ur5, poses[1], all_solutions=True, seed=0))
    q = ur5.random_configuration(rng)
    elbow = ur5.frame_placement(q, "forearm_link").translation
    both = {"tool0": ur5.fk(q), "forearm_link": pinik.Target.position(elbow)}
    tree = pinik.load_robot("ur5", tips=["tool0", "forearm_link"])
    pair = timed("first target set", lambda: pinik.solve(tree, both, seed=0))
    panda = pinik.load_robot("panda")
    world = pinik.World()
    for name, size, centre in [
        ("table", (0.8, 1.2, 0.05), (0.6, 0.0, 0.175)),
        ("back", (0.6, 0.02, 0.8), (0.3, 0.75, 0.6)),
        ("low", (0.6, 0.3, 0.02), (0.3, 0.6, 0.5)),
        ("high", (0.6, 0.3, 0.02), (0.3, 0.6, 0.8)),
    ]:
        placement = np.eye(4)
        placement[:3, 3] = centre
        world.add_box(name, size=size, placement=placement)
    down = np.diag([1.0, -1.0, -1.0])
    hit = timed("first collision case",
                lambda: pinik.solve(panda, pinik.Target.pose((0.55, 0.1, 0.25), down),
                                    world=world, seed=0))
    batch = pinik.Targets.poses(np.stack([p.homogeneous for p in poses[2:]]))
    timed("first solve_many", lambda: pinik.solve_many(ur5, batch, progress=False))
    timed("loop of solve", lambda: [pinik.solve(ur5, p, seed=0) for p in poses[2:]])
    timed("second solve_many", lambda: pinik.solve_many(ur5, batch, progress=False))
    compile_time = getattr(first.stats, "compile_time", None)
    print(json.dumps({"times": times, "reached": [first.reached, every.reached, pair.reached],
                      "collision_status": hit.status, "solutions": len(every.solutions),
                      "first_solve_compile_time": compile_time}))
    """
)


def run(cmd, cwd, env=None, timeout=1800):
    """Run ``cmd``; its completed process (raises with its output on failure)."""
    proc = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc


def build_wheel(checkout: Path, out: Path) -> tuple[Path, float]:
    """A wheel of ``checkout`` in ``out`` and the seconds the build took."""
    began = time.perf_counter()
    run([sys.executable, "-m", "build", "--wheel", "--outdir", out, checkout], cwd=out)
    (wheel,) = out.glob("pinik-*.whl")
    return wheel, time.perf_counter() - began


def fresh_venv(wheel: Path, folder: Path) -> Path:
    """A new virtual environment with ``wheel`` and this environment's dependencies."""
    env_dir = folder / "env"
    run([sys.executable, "-m", "venv", "--without-pip", env_dir], cwd=folder)
    python = env_dir / "bin" / "python"
    site = run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=folder
    ).stdout.strip()
    outer = sysconfig.get_paths()["purelib"]
    Path(site, "_deps.pth").write_text(f"import site; site.addsitedir({outer!r})\n")
    pip = [sys.executable, "-m", "pip", "--python", python, "install", "--quiet", "--no-deps"]
    run([*pip, "--no-index", wheel], cwd=folder)
    return env_dir


def empty_caches(folder: Path) -> dict[str, str]:
    """An environment whose HOME and caches are new, empty folders."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.pop("PINIK_KERNEL_CACHE", None)
    for name in ("HOME", "XDG_CACHE_HOME", "NUMBA_CACHE_DIR"):
        path = folder / name.lower()
        path.mkdir(parents=True)
        env[name] = str(path)
    return env


def measure(checkout: Path, work: Path) -> dict:
    """The first calls and the demo of a fresh install of ``checkout``."""
    work.mkdir(parents=True)
    dist = work / "dist"
    dist.mkdir()
    wheel, build_time = build_wheel(checkout, dist)
    env_dir = fresh_venv(wheel, work)
    elsewhere = work / "elsewhere"
    elsewhere.mkdir()
    env = empty_caches(work / "calls")
    began = time.perf_counter()
    calls = run([env_dir / "bin" / "python", "-c", FIRST_CALLS], cwd=elsewhere, env=env)
    whole = time.perf_counter() - began
    answer = json.loads(calls.stdout.strip().splitlines()[-1])
    answer["process"] = whole
    answer["compile_lines"] = calls.stderr.count("compiling")
    env = empty_caches(work / "demo")
    began = time.perf_counter()
    demo = run([env_dir / "bin" / "pinik", "demo", "--export", "demo.html"], cwd=elsewhere, env=env)
    answer["demo"] = time.perf_counter() - began
    answer["demo_compile_lines"] = demo.stderr.count("compiling")
    answer["wheel_build"] = build_time
    answer["wheel_mb"] = wheel.stat().st_size / 1e6
    return answer


def report(results: dict[str, dict]) -> str:
    """A Markdown table of the measurements, one column per checkout."""
    names = list(results)
    first = results[names[0]]
    rows = list(first["times"])
    lines = [
        "| first call in a new process [s] | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for row in rows:
        cells = [f"{results[n]['times'].get(row, float('nan')):.2f}" for n in names]
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    one = [
        r["times"]["import"] + r["times"]["load"] + r["times"]["first 6D solve"]
        for r in results.values()
    ]
    lines.append(
        "| import + load + first 6D solve | " + " | ".join(f"**{t:.2f}**" for t in one) + " |"
    )
    for key, label in (
        ("process", "the whole process"),
        ("demo", "`pinik demo` (new process)"),
        ("wheel_build", "building the wheel"),
        ("wheel_mb", "wheel size [MB]"),
        ("compile_lines", "compile messages (calls, demo)"),
    ):
        if key == "compile_lines":
            cells = [f"{r['compile_lines']}, {r['demo_compile_lines']}" for r in results.values()]
        else:
            cells = [f"{r[key]:.2f}" for r in results.values()]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkouts", nargs="+", type=Path, default=[ROOT])
    parser.add_argument("--json", type=Path, help="write the measurements here too")
    args = parser.parse_args()
    results = {}
    with tempfile.TemporaryDirectory(prefix="pinik-startup-") as tmp:
        for i, checkout in enumerate(args.checkouts):
            name = f"{checkout.resolve().name or checkout}"
            if name in results:
                name = f"{name}-{i}"
            print(f"measuring {checkout} ...", file=sys.stderr, flush=True)
            results[name] = measure(checkout.resolve(), Path(tmp) / f"c{i}")
    print(report(results))
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
