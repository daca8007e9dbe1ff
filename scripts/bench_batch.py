"""Benchmark batch IK: solve_many on this machine's cores and on a Dask cluster, side by side.

UR5 (tip tool0), random joint configurations → FK → 6D targets (tolerance 1e-5
m and rad, single solution), the same targets for every method:

* pinik, one ``pinik.solve`` per target in a Python loop (the sequential baseline);
* ``pinik.solve_many`` in this process only (``workers=1``: the compiled batch search);
* ``pinik.solve_many`` on a process pool (``workers=2``, both cores);
* roboticstoolbox's C++ ``ik_LM`` (``tol=1e-10``) called in a loop;
* ``pinik.solve_many`` on a Dask ``LocalCluster`` with 2 worker processes
  (cluster start-up is reported apart; the overhead is against the process pool).

Throughput is targets per second over the whole batch; the answers of the
batch runs are checked to be the same as the sequential loop's.

Usage:
    python scripts/bench_batch.py                 # 10 000 targets
    python scripts/bench_batch.py --targets 2000
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pinik

TOL = 1e-5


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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=10000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-dask", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("out/bench_batch.json"))
    parser.add_argument("--md", type=Path, default=Path("docs/bench_batch.md"))
    args = parser.parse_args(argv)

    robot = pinik.load_robot("ur5", tip="tool0")
    rng = np.random.default_rng(args.seed)
    poses = [robot.fk(robot.random_configuration(rng)) for _ in range(args.targets)]
    mats = [M.homogeneous for M in poses]
    kw = dict(tolerance=TOL, orientation_tolerance=TOL)
    # warm up the compiled kernels
    pinik.solve_many(
        robot, [pinik.Target.pose(mats[0][:3, 3], mats[0][:3, :3])], workers=1, progress=False, **kw
    )

    rows = {}
    targets, t_build = _timed(lambda: [pinik.Target.pose(H[:3, 3], H[:3, :3]) for H in mats])
    seq, t = _timed(
        lambda: [
            pinik.solve(robot, pinik.Target.pose(H[:3, 3], H[:3, :3]), seed=i, **kw)
            for i, H in enumerate(mats)
        ]
    )
    rows["pinik sequential (solve in a loop)"] = (t, np.mean([r.reached for r in seq]))

    def batch(**extra):
        return pinik.solve_many(
            robot,
            [pinik.Target.pose(H[:3, 3], H[:3, :3]) for H in mats],
            progress=False,
            **kw,
            **extra,
        )

    one, t = _timed(lambda: batch(workers=1))
    rows["solve_many, 1 process"] = (t, np.mean([r.reached for r in one]))
    pool, t_pool = _timed(lambda: batch(workers=args.workers))
    rows[f"solve_many, {args.workers} processes"] = (t_pool, np.mean([r.reached for r in pool]))
    same = all(
        np.array_equal(a.best.q, b.best.q) and np.array_equal(a.best.q, c.best.q)
        for a, b, c in zip(seq, one, pool)
    )

    try:
        from roboticstoolbox import ET  # noqa: F401

        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from bench_ik import rtb_solver

        rtb = rtb_solver(robot)
        rtb(mats[0])
        sols, t = _timed(lambda: [rtb(H) for H in mats])
        rows["roboticstoolbox ik_LM (C++) in a loop"] = (
            t,
            np.mean([_check(robot, s, M) for s, M in zip(sols, poses)]),
        )
    except ImportError:
        print("roboticstoolbox not installed: skipped", file=sys.stderr)

    dask_note = ""
    if not args.no_dask:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            print(
                "dask.distributed not installed: skipped (pip install 'pinik[dask]')",
                file=sys.stderr,
            )
        else:
            (cluster, client), t_start = _timed(
                lambda: (lambda c: (c, Client(c)))(
                    LocalCluster(
                        n_workers=args.workers,
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=None,
                    )
                )
            )
            try:
                batch(
                    client=client, chunk_size=max(16, args.targets // (8 * args.workers))
                )  # workers warm up
                res, t = _timed(lambda: batch(client=client))
                rows[f"solve_many, Dask LocalCluster ({args.workers} workers)"] = (
                    t,
                    np.mean([r.reached for r in res]),
                )
                same = same and all(np.array_equal(a.best.q, b.best.q) for a, b in zip(seq, res))
                dask_note = (
                    f"Dask overhead against the process pool: {100 * (t / t_pool - 1):+.1f} % "
                    f"(cluster start-up {t_start:.2f} s, not counted)."
                )
            finally:
                client.close()
                cluster.close()

    t_seq = rows["pinik sequential (solve in a loop)"][0]
    t_rtb = rows.get("roboticstoolbox ik_LM (C++) in a loop", (None,))[0]
    n = args.targets
    lines = [
        f"Command: `python scripts/bench_batch.py {' '.join(argv or sys.argv[1:])}`".rstrip(),
        "",
        f"UR5 (tool0), {n} random 6D targets, tolerance 1e-5, single solution; "
        f"{platform.machine()}, Python {platform.python_version()}, Pinocchio {pin.__version__}.",
        "",
        "| method | time [s] | targets/s | reached | vs pinik sequential | vs rtb sequential |",
        "|---|---|---|---|---|---|",
    ]
    for name, (t, ok) in rows.items():
        vs_rtb = f"{t_rtb / t:.2f}×" if t_rtb else "–"
        lines.append(
            f"| {name} | {t:.2f} | {n / t:,.0f} | {ok:.2%} | {t_seq / t:.2f}× | {vs_rtb} |"
        )
    lines += [
        "",
        f"Building the {n} Target objects takes {t_build:.2f} s of each pinik run above.",
        f"The batch answers equal the sequential loop's: {'yes' if same else 'NO'}.",
    ]
    if dask_note:
        lines.append(dask_note)
    text = "\n".join(lines)
    print(text)
    args.md.parent.mkdir(parents=True, exist_ok=True)
    args.md.write_text(text + "\n")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(
        json.dumps({k: {"time": v[0], "reached": v[1]} for k, v in rows.items()}, indent=2)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
