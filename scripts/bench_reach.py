"""Benchmark a large reachability map: the UR5's whole reach sphere, on a Pool and on Dask.

A grid of n × n × n cells (100³ = 1 000 000 by default) over the cube around
the UR5's reach sphere (centre: its first joint, radius: the sum of its link
lengths, :func:`pinik.analysis.reach.reach_sphere`), position targets only
(``orientations=None``); only the cells whose centre lies in the sphere are
searched (about π/6 of them). Each map runs in a child process of its own:

* ``sphere``: the reach-sphere map, ``pinik.reachability(robot, cells=n³)``,
  with its defaults (reached or not: one solution per cell), on a started
  :class:`pinik.Pool` of ``--workers`` processes;
* ``pool``: the same cube given as a region, ``pinik.reachability(robot,
  region, (n, n, n))``, counting up to ``--max-solutions`` solutions (16 by
  default, as a region's map does), on a started :class:`pinik.Pool`;
* ``dask``: that map on a ``dask.distributed.LocalCluster`` of ``--workers``
  worker processes (one thread each), through ``client=``.

While a map runs, the peak memory of the child's whole process tree (the sum
of PSS, and of RSS, over the child and all its descendants: the Dask
scheduler, nannies and workers, or the pool's processes) is sampled from
``/proc/<pid>/smaps_rollup`` every 50 ms, with ``_tree_memory`` of
``scripts/bench_batch.py``; "at start" is the tree once the cluster or pool
runs and the robot is loaded, before the map. Reported per map: its time
(cluster or pool start-up not counted), the cells searched (those in the
sphere), the fraction reached, the time per searched cell, the peak memory and
what the map added to it; and whether the maps reach the same cells.

Usage:
    python scripts/bench_reach.py                         # the reach sphere, 100³ cells
    python scripts/bench_reach.py --cells 10000           # 22³ cells: a quick check
    python scripts/bench_reach.py --runs sphere,pool,dask --cells 8000
    python scripts/bench_reach.py --runs pool --max-solutions 1
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np
import pinocchio as pin
from bench_batch import PeakMemory, _tree_memory

import pinik

CHILD = textwrap.dedent(
    """
    import json, sys, time
    import numpy as np
    import pinik

    if __name__ == "__main__":
        runner, side, workers, max_solutions, seed, out, half = sys.argv[1:8]
        side, workers, seed = int(side), int(workers), int(seed)
        max_solutions = None if max_solutions == "default" else int(max_solutions)
        robot = pinik.load_robot("ur5", tip="tool0")
        centre = robot.chain.links[0, 9:]
        half = robot.reach if half == "reach" else float(half)
        region = (centre - half, centre + half)
        if runner == "dask":
            from dask.distributed import Client, LocalCluster

            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            where = {"client": Client(cluster)}
        else:
            where = {"pool": pinik.Pool(workers).start()}
        # the compiled kernels load in every worker before the clock starts
        pinik.reachability(robot, region, (2, 2, 2), max_solutions=2, seed=seed,
                           progress=False, **where)
        print("ready", flush=True)
        input()  # the parent has measured the tree at start
        began = time.perf_counter()
        if runner == "sphere":
            rmap = pinik.reachability(robot, cells=side**3, max_solutions=max_solutions,
                                      seed=seed, progress=False, **where)
        else:
            rmap = pinik.reachability(robot, region, (side, side, side),
                                      max_solutions=max_solutions, seed=seed, progress=False,
                                      **where)
        took = time.perf_counter() - began
        rmap.save(out)
        print(json.dumps({"time": took}), flush=True)
        if runner == "dask":
            where["client"].close()
            cluster.close()
        else:
            where["pool"].close()
    """
)


def run_child(
    runner: str,
    side: int,
    workers: int,
    max_solutions: int | None,
    seed: int,
    out: Path,
    half: str = "reach",
):
    """One map in a child process; its time and the peak memory of its process tree."""
    env = {**os.environ, "PYTHONPATH": str(Path(pinik.__file__).resolve().parents[1])}
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            CHILD,
            runner,
            str(side),
            str(workers),
            "default" if max_solutions is None else str(max_solutions),
            str(seed),
            str(out),
            half,
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    assert proc.stdout is not None and proc.stdin is not None
    if proc.stdout.readline().strip() != "ready":
        proc.wait()
        raise RuntimeError(f"the {runner} child failed before the map (status {proc.returncode})")
    start = _tree_memory(proc.pid)
    memory = PeakMemory(proc.pid, start)
    proc.stdin.write("\n")
    proc.stdin.flush()
    line = proc.stdout.readline()
    peak = memory.stop()
    proc.communicate(timeout=120)
    if proc.returncode != 0 or not line.strip():
        raise RuntimeError(f"the {runner} map failed (status {proc.returncode})")
    result = json.loads(line)
    result.update(start_pss=start[0], start_rss=start[1], peak_pss=peak[0], peak_rss=peak[1])
    return result


def _arguments(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=1_000_000, help="cells (the nearest cube)")
    parser.add_argument("--workers", type=int, default=2, help="Dask workers and pool processes")
    parser.add_argument(
        "--max-solutions",
        type=int,
        default=None,
        help="solutions counted per cell (default: the map's own, 1 for the reach sphere, "
        "16 for a region)",
    )
    parser.add_argument("--runs", default="sphere", help="sphere, pool, dask, comma-separated")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--half",
        default="reach",
        help="half-width of the cube the pool and dask runs map around the first joint [m] "
        "(default: the reach; a target out of reach costs the whole search budget, one in "
        "reach about 25 µs)",
    )
    parser.add_argument("--md", type=Path, default=None, help="write the report (Markdown) here")
    parser.add_argument("--out", type=Path, default=None, help="write the numbers (JSON) here")
    args = parser.parse_args(argv)
    args.runs = args.runs.split(",")
    unknown = sorted(set(args.runs) - {"sphere", "pool", "dask"})
    if unknown:
        parser.error(f"unknown runs {unknown}: choose among sphere, pool, dask")
    if "sphere" in args.runs and args.half != "reach":
        parser.error("the sphere run maps the reach sphere: leave --half out")
    return args


def _counted(runner: str, max_solutions: int | None) -> int:
    """The solutions a run's map counts per cell."""
    if max_solutions is not None:
        return max_solutions
    return 1 if runner == "sphere" else pinik.analysis.reach.REGION_SOLUTIONS


def _figures(rmap: pinik.ReachabilityMap, took: float) -> dict:
    """Cells, cells searched, reached, and the time per searched cell of one map."""
    searched = int(rmap.searched.sum()) if rmap.searched is not None else rmap.fraction.size
    reached = int((rmap.fraction > 0).sum())
    return {
        "cells": int(rmap.fraction.size),
        "searched": searched,
        "reached": reached,
        "reached_of_searched": reached / max(searched, 1),
        "per_searched_cell_us": took / max(searched, 1) * 1e6,
    }


def main(argv: list[str] | None = None) -> int:
    """Run the maps and print (and write) the report."""
    args = _arguments(argv)
    side = max(1, round(args.cells ** (1 / 3)))
    robot = pinik.load_robot("ur5", tip="tool0")
    results: dict = {}
    maps = {}
    with tempfile.TemporaryDirectory(prefix="pinik-reach-") as tmp:
        for runner in args.runs:
            out = Path(tmp) / f"{runner}.npz"
            results[runner] = run_child(
                runner, side, args.workers, args.max_solutions, args.seed, out, args.half
            )
            maps[runner] = pinik.ReachabilityMap.load(out)
            results[runner].update(_figures(maps[runner], results[runner]["time"]))
            results[runner]["max_solutions"] = _counted(runner, args.max_solutions)
    text = _report(args, argv, robot, side, results, maps)
    print(text)
    if args.md is not None:
        args.md.parent.mkdir(parents=True, exist_ok=True)
        args.md.write_text(text + "\n", encoding="utf-8")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        first = maps[args.runs[0]]
        report = {
            "side": side,
            "cells": side**3,
            "same_reached": _same_reached(maps),
            "reach_radius": robot.reach,
            "reached": int((first.fraction > 0).sum()),
            "runs": results,
        }
        args.out.write_text(json.dumps(report, indent=1, default=float), encoding="utf-8")
    return 0


def _same_reached(maps: dict) -> bool:
    first = next(iter(maps.values()))
    return all(np.array_equal(m.fraction > 0, first.fraction > 0) for m in maps.values())


def _report(args, argv, robot, side: int, results: dict, maps: dict) -> str:
    """The Markdown report of the maps."""
    mib = 1024**2
    cells = side**3
    half = robot.reach if args.half == "reach" else float(args.half)
    lines = [
        "# Reachability map benchmark",
        "",
        f"Command: `python scripts/bench_reach.py {' '.join(argv or sys.argv[1:])}`".rstrip(),
        "",
        f"UR5 (tool0), {side}×{side}×{side} = {cells:,} cells over the cube around "
        + ("its reach sphere" if args.half == "reach" else "its first joint")
        + f" ({2 * half:.3f} m a side; sphere radius {robot.reach:.3f} m, the sum of its link "
        f"lengths), position targets, seed {args.seed}; {platform.machine()}, "
        f"{os.cpu_count()} cores, Python {platform.python_version()}, Pinocchio {pin.__version__}.",
        "",
        "| run | solutions counted | time [s] | cells searched | reached (of searched) | "
        "time per searched cell [µs] | tree PSS at start [MiB] | peak PSS [MiB] | "
        "added by the map [MiB] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    names = {
        "sphere": f"reach sphere, pinik.Pool({args.workers})",
        "dask": f"region, Dask LocalCluster ({args.workers} worker processes)",
        "pool": f"region, pinik.Pool({args.workers})",
    }
    for runner, r in results.items():
        lines.append(
            f"| {names[runner]} | {r['max_solutions']} | {r['time']:.1f} | {r['searched']:,} | "
            f"{r['reached']:,} ({r['reached_of_searched']:.1%}) | "
            f"{r['per_searched_cell_us']:,.0f} | {r['start_pss'] / mib:.0f} | "
            f"{r['peak_pss'] / mib:.0f} | {(r['peak_pss'] - r['start_pss']) / mib:.0f} |"
        )
    lines += [
        "",
        "Cells outside the sphere are unreachable and not searched. "
        f"The maps reach the same cells: {'yes' if _same_reached(maps) else 'NO'}.",
    ]
    for runner, m in maps.items():
        counted = results[runner]["max_solutions"]
        reached = m.fraction > 0
        if counted > 1:
            saturated = int((m.solutions[reached] >= counted).sum())
            lines.append(
                f"{runner}: of the reached cells, {saturated:,} count {counted} solutions "
                "(the cap: a position leaves a 6-joint arm a continuum of them)."
            )
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
