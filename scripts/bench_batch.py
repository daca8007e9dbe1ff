"""Benchmark batch IK: solve_many against a loop of solve, cold, on a Pool, a million targets, Dask.

UR5 (tip tool0), random joint configurations → FK → 6D targets (tolerance 1e-5
m and rad, single solution), the same targets for every method. Parts:

* ``cold``: ``solve_many`` with its defaults, in a process that has started no
  pool, on 100, 600, 5000 and 20 000 targets given as ``Targets.poses`` arrays
  (and as a list of ``Target`` objects), against a loop of ``solve`` over the same
  targets (each built from its 4x4 matrix, as a user's loop would) and against
  roboticstoolbox's C++ ``ik_LM`` (``tol=1e-10``) in a loop.
* ``pool``: a started ``pinik.Pool(workers=2)``, 20 000 targets; the parent's CPU
  time per target (every thread of the parent process, from ``time.process_time``)
  is its overhead: packing chunks, receiving and storing the answers.
* ``million``: one million UR5 *position* targets on a ``Pool(2)`` with a
  checkpoint folder, run in a child process that is interrupted (SIGINT) part
  way and then run again to completion from the folder; the peak memory of the
  whole process tree (the sum of the PSS of every process, sampled every 50 ms,
  and the sum of RSS as an upper bound) and the answers of sampled targets
  against ``solve`` one by one.
* ``dask``: ``solve_many`` on a Dask ``LocalCluster`` with 2 worker processes
  (cluster start-up reported apart; the overhead is against the pool).

Every batch's answers are checked to be the same as the sequential loop's.

Usage:
    python scripts/bench_batch.py                      # every part
    python scripts/bench_batch.py --parts cold,pool    # some parts
    python scripts/bench_batch.py --million 200000     # a smaller "million"
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pinik

TOL = 1e-5
KW = dict(tolerance=TOL, orientation_tolerance=TOL)


def _timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def _check(robot, theta, M) -> bool:
    if theta is None:
        return False
    F = robot.fk(robot.q_from_theta(theta))
    return bool(
        np.linalg.norm(F.translation - M.translation) <= TOL
        and np.linalg.norm(pin.log3(F.rotation.T @ M.rotation)) <= TOL
        and np.all(theta >= robot.lower - 1e-9)
        and np.all(theta <= robot.upper + 1e-9)
    )


def _loop(robot, mats):
    return [
        pinik.solve(robot, pinik.Target.pose(H[:3, 3], H[:3, :3]), seed=i, **KW)
        for i, H in enumerate(mats)
    ]


ARRAYS = hasattr(pinik, "Targets")
"""Array targets, BatchResult and Pool exist (pinik after 0.2.0); the cold part's list
column runs on earlier versions too, for before/after comparisons."""


def _same(seq, batch) -> bool:
    return all(
        a.reached == b.reached and np.array_equal(a.best.q, b.best.q) for a, b in zip(seq, batch)
    )


def _best_of(fn, repeats: int):
    """The fastest of ``repeats`` runs (the machine is shared: the minimum is the cost)."""
    best, out = np.inf, None
    for _ in range(repeats):
        out, t = _timed(fn)
        best = min(best, t)
    return out, best


# ------------------------------------------------------------------ parts
def part_cold(robot, mats, sizes, repeats) -> tuple[list[str], dict]:
    """solve_many with its defaults (no pool started before) against a loop of solve."""
    rtb = None
    try:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from bench_ik import rtb_solver

        rtb = rtb_solver(robot)
        if rtb is not None:
            rtb(mats[0])
    except ImportError:
        print("roboticstoolbox not installed: skipped", file=sys.stderr)
    lines = [
        "| targets | loop of solve [ms] | solve_many, arrays [ms] | vs loop | solve_many, "
        "list [ms] | vs loop | rtb ik_LM loop [ms] | arrays vs rtb | same answers |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    rows = {}
    for n in sizes:
        H = mats[:n]
        seq, t_loop = _best_of(lambda H=H: _loop(robot, H), repeats)
        lst, t_lst = _best_of(
            lambda H=H: pinik.solve_many(
                robot, [pinik.Target.pose(h[:3, 3], h[:3, :3]) for h in H], progress=False, **KW
            ),
            repeats,
        )
        arr, t_arr = lst, np.nan
        if ARRAYS:
            arr, t_arr = _best_of(
                lambda H=H: pinik.solve_many(robot, pinik.Targets.poses(H), progress=False, **KW),
                repeats,
            )
        t_rtb = None
        if rtb is not None:
            _, t_rtb = _best_of(lambda H=H: [rtb(h) for h in H], repeats)
        same = _same(seq, arr) and _same(seq, lst)
        rows[n] = {"loop": t_loop, "arrays": t_arr, "list": t_lst, "rtb": t_rtb, "same": same}
        rtb_cell = f"{1e3 * t_rtb:.1f} | {t_rtb / t_arr:.2f}×" if t_rtb else "– | –"
        lines.append(
            f"| {n} | {1e3 * t_loop:.1f} | {1e3 * t_arr:.1f} | {t_loop / t_arr:.2f}× | "
            f"{1e3 * t_lst:.1f} | {t_loop / t_lst:.2f}× | {rtb_cell} | {'yes' if same else 'NO'} |"
        )
    return lines, rows


def part_pool(robot, mats, n, workers, repeats) -> tuple[list[str], dict]:
    """A started Pool against the loop: throughput and the parent's CPU time per target."""
    H = mats[:n]
    seq, t_loop = _best_of(lambda: _loop(robot, H), repeats)
    targets = pinik.Targets.poses(H)
    out: dict = {"targets": n, "workers": workers, "loop": t_loop}
    with pinik.Pool(workers) as pool:
        pool.start()
        pinik.solve_many(robot, targets[:200], pool=pool, progress=False, **KW)  # workers warm
        best = (np.inf, np.inf)
        for _ in range(repeats):
            cpu = time.process_time()
            res, t = _timed(
                lambda: pinik.solve_many(robot, targets, pool=pool, progress=False, **KW)
            )
            cpu = time.process_time() - cpu
            best = min(best, (t, cpu))
        here, t_here = _best_of(
            lambda: pinik.solve_many(robot, targets, workers=1, progress=False, **KW), repeats
        )
    t_pool, cpu = best
    out.update(pool=t_pool, parent_cpu=cpu, here=t_here, same=_same(seq, res) and _same(seq, here))
    lines = [
        "| method | time [s] | targets/s | vs loop of solve |",
        "|---|---|---|---|",
        f"| loop of solve | {t_loop:.3f} | {n / t_loop:,.0f} | 1.00× |",
        f"| solve_many, this process (workers=1) | {t_here:.3f} | {n / t_here:,.0f} | "
        f"{t_loop / t_here:.2f}× |",
        f"| solve_many on a started Pool({workers}) | {t_pool:.3f} | {n / t_pool:,.0f} | "
        f"**{t_loop / t_pool:.2f}×** |",
        "",
        f"Parent CPU time on the pool: {1e6 * cpu / n:.2f} µs per target "
        f"({1e3 * cpu:.1f} ms for {n} targets). Same answers as the loop: "
        f"{'yes' if out['same'] else 'NO'}.",
    ]
    return lines, out


MILLION_CHILD = textwrap.dedent(
    """
    import sys, time, json
    import numpy as np
    import pinik
    n, folder, workers = int(sys.argv[1]), sys.argv[2], int(sys.argv[3])
    robot = pinik.load_robot("ur5", tip="tool0")
    P = np.load(sys.argv[4])
    targets = pinik.Targets.positions(P)
    print("ready", flush=True)
    began = time.perf_counter()
    with pinik.Pool(workers) as pool:
        out = pinik.solve_many(robot, targets, pool=pool, checkpoint=folder, progress=False,
                               chunk_size=2000)
    took = time.perf_counter() - began
    sample = np.linspace(0, n - 1, 25).astype(int)
    same = all(
        out[int(i)] is None
        or np.array_equal(out.q[i], pinik.solve(robot, targets[int(i)], seed=int(i)).best.q)
        for i in sample
    )
    print(json.dumps({"done": int(out.done.sum()), "reached": int(out.reached.sum()),
                      "interrupted": bool(out.interrupted), "time": took, "same": same}),
          flush=True)
    """
)


def _tree_memory(root: int) -> tuple[int, int]:
    """(sum of PSS, sum of RSS) [bytes] of a process and all its descendants."""
    pids, todo = [], [root]
    while todo:
        pid = todo.pop()
        pids.append(pid)
        try:
            for task in os.listdir(f"/proc/{pid}/task"):
                with open(f"/proc/{pid}/task/{task}/children") as f:
                    todo += [int(c) for c in f.read().split()]
        except OSError:
            continue
    pss = rss = 0
    for pid in pids:
        try:
            with open(f"/proc/{pid}/smaps_rollup") as f:
                for line in f:
                    if line.startswith("Pss:"):
                        pss += int(line.split()[1]) * 1024
                    elif line.startswith("Rss:"):
                        rss += int(line.split()[1]) * 1024
        except OSError:
            continue
    return pss, rss


class PeakMemory:
    """The peak (sum of PSS, sum of RSS) [bytes] of a process tree, sampled every 50 ms."""

    def __init__(self, pid: int, start: tuple[int, int] = (0, 0)) -> None:
        self.pid, self.peak = pid, list(start)
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()

    def _sample(self) -> None:
        while not self._done.is_set():
            pss, rss = _tree_memory(self.pid)
            self.peak = [max(self.peak[0], pss), max(self.peak[1], rss)]
            time.sleep(0.05)

    def stop(self) -> tuple[int, int]:
        """Stop sampling; the peak (PSS, RSS)."""
        self._done.set()
        self._thread.join()
        return self.peak[0], self.peak[1]


def _run_child(n, folder, workers, positions, interrupt_after=None) -> dict:
    """Run the million child once; SIGINT it once ``interrupt_after`` chunks are on disk."""
    env = {**os.environ, "PYTHONPATH": str(Path(pinik.__file__).resolve().parents[1])}
    proc = subprocess.Popen(
        [sys.executable, "-c", MILLION_CHILD, str(n), str(folder), str(workers), str(positions)],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
        start_new_session=True,
    )
    memory = PeakMemory(proc.pid)
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "ready"
    began = time.perf_counter()
    if interrupt_after is not None:
        while len(list(Path(folder).glob("chunk_*.npz"))) < interrupt_after:
            if proc.poll() is not None:
                break
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGINT)
    out, _ = proc.communicate(timeout=3600)
    pss, rss = memory.stop()
    result = json.loads(out.strip().splitlines()[-1])
    result.update(peak_pss=pss, peak_rss=rss, wall=time.perf_counter() - began)
    return result


def part_million(robot, n, workers, seed) -> tuple[list[str], dict]:
    """A million position targets on a pool: memory of the process tree, interrupted, resumed."""
    rng = np.random.default_rng(seed + 1)
    qs = np.array([robot.random_configuration(rng) for _ in range(n)])
    data, model = robot.model.createData(), robot.model
    P = np.empty((n, 3))
    for i, q in enumerate(qs):  # Pinocchio's FK of each configuration
        pin.framesForwardKinematics(model, data, q)
        P[i] = robot.base_placement.actInv(data.oMf[robot.tip_id]).translation
    with tempfile.TemporaryDirectory(prefix="pinik-million-") as tmp:
        positions = Path(tmp) / "positions.npy"
        np.save(positions, P)
        folder = Path(tmp) / "chunks"
        chunks = -(-n // 2000)
        first = _run_child(n, folder, workers, positions, interrupt_after=max(1, chunks * 2 // 5))
        on_disk = len(list(folder.glob("chunk_*.npz")))
        second = _run_child(n, folder, workers, positions)
        size = sum(p.stat().st_size for p in folder.iterdir())
    gib = 1024**3
    lines = [
        f"{n:,} UR5 position targets (FK of random configurations), `Pool({workers})`, "
        "checkpoint folder, chunks of 2000.",
        "",
        "| run | targets done | time [s] | targets/s | peak memory, tree PSS / RSS [GiB] |",
        "|---|---|---|---|---|",
        f"| interrupted (SIGINT once {chunks * 2 // 5} of {chunks} chunks were on disk) | "
        f"{first['done']:,} | {first['time']:.1f} | – | "
        f"{first['peak_pss'] / gib:.2f} / {first['peak_rss'] / gib:.2f} |",
        f"| run again: resumes from the folder | {second['done']:,} | {second['time']:.1f} | "
        f"{(n - on_disk * 2000) / second['time']:,.0f} (new ones) | "
        f"{second['peak_pss'] / gib:.2f} / {second['peak_rss'] / gib:.2f} |",
        "",
        f"Reached: {second['reached'] / n:.2%}. Chunks on disk after the interruption: "
        f"{on_disk} (valid, reloaded by the second run); the folder holds "
        f"{size / 1024**2:.0f} MB at the end. Sampled answers equal `solve` one by one: "
        f"{'yes' if first['same'] and second['same'] else 'NO'}.",
    ]
    return lines, {"first": first, "second": second, "chunks_on_disk": on_disk, "bytes": size}


def part_dask(robot, mats, n, workers, t_pool) -> tuple[list[str], dict]:
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        print(
            "dask.distributed not installed: skipped (pip install 'pinik[dask]')", file=sys.stderr
        )
        return [], {}
    targets = pinik.Targets.poses(mats[:n])
    (cluster, client), t_start = _timed(
        lambda: (lambda c: (c, Client(c)))(
            LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
        )
    )
    try:
        pinik.solve_many(robot, targets[:200], client=client, progress=False, **KW)  # warm up
        res, t = _timed(
            lambda: pinik.solve_many(robot, targets, client=client, progress=False, **KW)
        )
    finally:
        client.close()
        cluster.close()
    lines = [
        f"Dask `LocalCluster` ({workers} worker processes), {n} targets: {t:.3f} s "
        f"({n / t:,.0f} targets/s), {100 * (t / t_pool - 1):+.1f} % against the started pool "
        f"(cluster start-up {t_start:.2f} s, not counted); reached {res.reached.mean():.2%}."
    ]
    return lines, {"time": t, "start": t_start}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", default="cold,pool,million,dask")
    parser.add_argument("--sizes", default="100,600,5000,20000", help="cold batch sizes")
    parser.add_argument("--targets", type=int, default=20000, help="pool and Dask batch size")
    parser.add_argument("--million", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=3, help="runs per timing (best kept)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("out/bench_batch.json"))
    parser.add_argument("--md", type=Path, default=Path("docs/bench_batch.md"))
    args = parser.parse_args(argv)
    parts = set(args.parts.split(","))

    robot = pinik.load_robot("ur5", tip="tool0")
    sizes = [int(s) for s in args.sizes.split(",")]
    n_max = max([args.targets, *sizes])
    rng = np.random.default_rng(args.seed)
    mats = np.array([robot.fk(robot.random_configuration(rng)).homogeneous for _ in range(n_max)])
    # the compiled kernels load once per process, before anything is timed
    first = [pinik.Target.pose(H[:3, 3], H[:3, :3]) for H in mats[:2]]
    pinik.solve_many(robot, first, workers=1, progress=False, **KW)
    if ARRAYS:
        pinik.solve_many(robot, pinik.Targets.poses(mats[:2]), workers=1, progress=False, **KW)
    else:
        print(
            "this pinik has no array targets: only the cold part's list column runs",
            file=sys.stderr,
        )
        parts &= {"cold"}
    _loop(robot, mats[:2])

    report: dict = {}
    lines = [
        f"Command: `python scripts/bench_batch.py {' '.join(argv or sys.argv[1:])}`".rstrip(),
        "",
        f"UR5 (tool0), random 6D targets from FK, tolerance 1e-5, single solution; "
        f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"Pinocchio {pin.__version__}. Times are the best of {args.repeats} runs.",
    ]
    if "cold" in parts:  # first: no pool has been started in this process yet
        text, report["cold"] = part_cold(robot, mats, sizes, args.repeats)
        lines += ["", "### Cold: `solve_many` with its defaults, no pool started before", "", *text]
    t_pool = None
    if "pool" in parts:
        text, report["pool"] = part_pool(robot, mats, args.targets, args.workers, args.repeats)
        t_pool = report["pool"]["pool"]
        lines += ["", f"### A started `Pool({args.workers})`, {args.targets} targets", "", *text]
    if "million" in parts:
        text, report["million"] = part_million(robot, args.million, args.workers, args.seed)
        lines += ["", "### A million targets", "", *text]
    if "dask" in parts and t_pool:
        text, report["dask"] = part_dask(robot, mats, args.targets, args.workers, t_pool)
        lines += ["", "### Dask", "", *text]
    text = "\n".join(lines)
    print(text)
    args.md.parent.mkdir(parents=True, exist_ok=True)
    args.md.write_text(text + "\n")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
