"""Benchmark a large reachability map: the UR5's positions on a Dask LocalCluster and on a Pool.

A grid of n × n × n cells (100³ = 1 000 000 by default) over the UR5's reach
box (a cube of its reach around its first joint, as ``pinik reach`` maps by
default), position targets only (``orientations=None``), mapped by
:func:`pinik.reachability` twice, each in a child process of its own:

* ``dask``: on a ``dask.distributed.LocalCluster`` of ``--workers`` worker
  processes (one thread each), through ``client=``;
* ``pool``: on a started :class:`pinik.Pool` of as many processes.

While a map runs, the peak memory of the child's whole process tree (the sum
of PSS, and of RSS, over the child and all its descendants: the Dask
scheduler, nannies and workers, or the pool's processes) is sampled from
``/proc/<pid>/smaps_rollup`` every 50 ms, with ``_tree_memory`` of
``scripts/bench_batch.py``; "at start" is the tree once the cluster or pool
runs and the robot is loaded, before the map. Reported: the time of each map
(cluster or pool start-up not counted), the peak memory, what the map added
to it, and whether the two maps are equal cell by cell.

Usage:
    python scripts/bench_reach.py                       # 100³ cells, 2 workers
    python scripts/bench_reach.py --cells 10000         # 22³ cells: a quick check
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
        side, workers, max_solutions, seed = int(side), int(workers), int(max_solutions), int(seed)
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
        rmap = pinik.reachability(robot, region, (side, side, side), max_solutions=max_solutions,
                                  seed=seed, progress=False, **where)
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
    max_solutions: int,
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
            str(max_solutions),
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


def main(argv: list[str] | None = None) -> int:
    """Run the maps and print (and write) the report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=1_000_000, help="cells (the nearest cube)")
    parser.add_argument("--workers", type=int, default=2, help="Dask workers and pool processes")
    parser.add_argument("--max-solutions", type=int, default=16, help="solutions counted per cell")
    parser.add_argument("--runs", default="dask,pool", help="dask, pool or both")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--half",
        default="reach",
        help="half-width of the mapped cube around the first joint [m] (default: the reach; "
        "a target out of reach costs the whole search budget, one in reach about 25 µs)",
    )
    parser.add_argument("--md", type=Path, default=None, help="write the report (Markdown) here")
    parser.add_argument("--out", type=Path, default=None, help="write the numbers (JSON) here")
    args = parser.parse_args(argv)
    side = max(1, round(args.cells ** (1 / 3)))
    runs = args.runs.split(",")
    robot = pinik.load_robot("ur5", tip="tool0")
    results: dict = {}
    maps = {}
    with tempfile.TemporaryDirectory(prefix="pinik-reach-") as tmp:
        for runner in runs:
            out = Path(tmp) / f"{runner}.npz"
            results[runner] = run_child(
                runner, side, args.workers, args.max_solutions, args.seed, out, args.half
            )
            maps[runner] = pinik.ReachabilityMap.load(out)
    first = maps[runs[0]]
    same = all(
        np.array_equal(m.fraction, first.fraction) and np.array_equal(m.solutions, first.solutions)
        for m in maps.values()
    )
    reached = first.fraction > 0
    saturated = int((first.solutions[reached] >= args.max_solutions).sum())
    mib = 1024**2
    cells = side**3
    lines = [
        "# Reachability map benchmark",
        "",
        f"Command: `python scripts/bench_reach.py {' '.join(argv or sys.argv[1:])}`".rstrip(),
        "",
        f"UR5 (tool0), {side}×{side}×{side} = {cells:,} cells over "
        + ("its reach box" if args.half == "reach" else "a cube")
        + f" ({2 * (robot.reach if args.half == 'reach' else float(args.half)):.3f} m a side, "
        "around its first joint), position targets, "
        f"max_solutions={args.max_solutions}, seed {args.seed}; {platform.machine()}, "
        f"{os.cpu_count()} cores, Python {platform.python_version()}, Pinocchio {pin.__version__}.",
        "",
        "| run | time [s] | cells/s | tree PSS at start [MiB] | peak PSS [MiB] | "
        "added by the map [MiB] | peak RSS [MiB] |",
        "|---|---|---|---|---|---|---|",
    ]
    names = {
        "dask": f"Dask LocalCluster ({args.workers} worker processes)",
        "pool": f"pinik.Pool({args.workers})",
    }
    for runner, r in results.items():
        lines.append(
            f"| {names.get(runner, runner)} | {r['time']:.1f} | {cells / r['time']:,.0f} | "
            f"{r['start_pss'] / mib:.0f} | {r['peak_pss'] / mib:.0f} | "
            f"{(r['peak_pss'] - r['start_pss']) / mib:.0f} | {r['peak_rss'] / mib:.0f} |"
        )
    lines += [
        "",
        f"Cells reached: {int(reached.sum()):,} ({reached.mean():.1%}); of those, "
        f"{saturated:,} count {args.max_solutions} solutions (the cap: a position leaves a "
        f"6-joint arm a continuum of them). The maps are equal cell by cell: "
        f"{'yes' if same else 'NO'}.",
    ]
    text = "\n".join(lines)
    print(text)
    if args.md is not None:
        args.md.parent.mkdir(parents=True, exist_ok=True)
        args.md.write_text(text + "\n", encoding="utf-8")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        report = {
            "side": side,
            "cells": cells,
            "same": same,
            "reached": int(reached.sum()),
            "saturated": saturated,
            "runs": results,
        }
        args.out.write_text(json.dumps(report, indent=1, default=float), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
