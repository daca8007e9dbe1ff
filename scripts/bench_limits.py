"""Benchmark how well pinik keeps its ``time_limit``: wall-clock time of whole calls against it.

Cases (public API only, so the script runs on any version of pinik):

* ``solve(all_solutions=True)`` on a Panda *position* target (hundreds of minima to
  merge), on UR5 6D targets, and on a 60-joint serial chain (6D targets);
* ``solve(world=...)`` on Panda targets reachable only in collision (a block around
  the hand's goal: the search with collision checks and repairs runs to the limit),
  for one and for all solutions;
* ``grasp`` on the human hand with goals out of reach (the search runs to the limit);
* ``track`` on the UR5 along a data-set I trajectory.

For every case and limit the call runs on ``--repeats`` targets (seeds 0..N-1)
after one warm-up call (the numba compile is not counted). Reported: the median
and largest ratio of the call's wall-clock time to the limit, and the largest gap
between the time the result reports (``stats.elapsed`` / ``elapsed``) and the wall
clock. The contract is a ratio of at most 1.5 (plus a few milliseconds of Python
call overhead for the shortest limits).

Usage:
    python scripts/bench_limits.py
    python scripts/bench_limits.py --repeats 5 --md /tmp/limits.md
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pinik

VERSION = getattr(pinik, "__version__", "0.1.0")  # versions before 0.2 had no __version__


def long_chain_urdf(n: int = 60, link: float = 0.05) -> str:
    """URDF text of a serial chain of ``n`` revolute joints (axes alternate z and y)."""
    parts = ['<robot name="long">']
    names = ["base", *(f"l{k}" for k in range(1, n + 1)), "tip"]
    parts += [f'<link name="{x}"/>' for x in names]
    for k in range(n):
        axis = "0 0 1" if k % 2 == 0 else "0 1 0"
        parts.append(
            f'<joint name="j{k + 1}" type="revolute"><parent link="{names[k]}"/>'
            f'<child link="{names[k + 1]}"/><origin xyz="0 0 {link if k else 0.0}"/>'
            f'<axis xyz="{axis}"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>'
        )
    parts.append(
        f'<joint name="tip_joint" type="fixed"><parent link="{names[n]}"/>'
        f'<child link="tip"/><origin xyz="0 0 {link}"/></joint>'
    )
    parts.append("</robot>")
    return "".join(parts)


def _timed(call):
    start = time.perf_counter()
    out = call()
    return out, time.perf_counter() - start


def _reported(out) -> float:
    stats = getattr(out, "stats", None)
    if stats is not None and hasattr(stats, "elapsed"):
        return float(stats.elapsed)
    return float(out.elapsed)


def solve_cases(repeats: int):
    """(name, limit, make_call(seed)) for the solve cases."""
    panda = pinik.load_robot("panda", tip="panda_hand")
    ur5 = pinik.load_robot("ur5", tip="tool0")
    chain = pinik.load_robot(long_chain_urdf(60))

    def pose_target(robot, seed):
        return pinik.Target.pose(robot.fk(robot.random_configuration(seed)))

    def position_target(robot, seed):
        return pinik.Target.position(robot.fk(robot.random_configuration(seed)).translation)

    for name, robot, make in (
        ("solve all, Panda position", panda, position_target),
        ("solve all, UR5 6D", ur5, pose_target),
        ("solve all, 60-joint chain 6D", chain, pose_target),
    ):
        for limit in (0.01, 0.05, 0.2):

            def call(seed, robot=robot, make=make, limit=limit):
                target = make(robot, 1000 + seed)
                return lambda: pinik.solve(
                    robot, target, all_solutions=True, time_limit=limit, seed=seed
                )

            yield name, limit, call


def world_cases(repeats: int):
    """solve(world=) on Panda targets reachable only in collision (a block around the hand)."""
    panda = pinik.load_robot("panda", tip="panda_hand")

    def blocked(seed):
        M = panda.fk(panda.random_configuration(seed))
        world = pinik.World()
        world.add_box("block", (0.5, 0.5, 0.5), M.translation)
        return pinik.Target.pose(M), world

    for all_solutions in (False, True):
        name = "solve world=, only in collision" + (", all" if all_solutions else "")
        for limit in (0.01, 0.05, 0.2):

            def call(seed, limit=limit, all_solutions=all_solutions):
                target, world = blocked(2000 + seed)
                return lambda: pinik.solve(
                    panda,
                    target,
                    world=world,
                    time_limit=limit,
                    all_solutions=all_solutions,
                    seed=seed,
                )

            yield name, limit, call


def grasp_cases(repeats: int):
    hand = pinik.load_hand("human_hand")

    def goals(seed):
        rng = np.random.default_rng(seed)
        q = hand.lower + rng.uniform(0.05, 0.7, size=hand.nq) * (hand.upper - hand.lower)
        wrist = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.2, size=3))
        tips = hand.fingertips(q, wrist)
        return tips + np.array([0.05, 0.0, 0.0]) * np.arange(len(tips))[:, None]

    for limit in (0.01, 0.05, 0.1):

        def call(seed, limit=limit):
            g = goals(seed)
            return lambda: pinik.grasp(hand, g[0], g[1:], seed=seed, time_limit=limit)

        yield "grasp, goals out of reach", limit, call


def track_cases(repeats: int):
    ur5 = pinik.load_robot("ur5", tip="tool0")
    data = pinik.load_dataset("I")
    points = data.in_base_frame(data.trajectories[0].points)
    targets = [pinik.Target.upright(p, axis=(0, 0, -1)) for p in points]
    for limit in (0.02, 0.1):

        def call(seed, limit=limit):
            return lambda: pinik.track(ur5, targets, seed=seed, time_limit=limit)

        yield "track, UR5 data set I", limit, call


def run(repeats: int) -> list[dict]:
    rows = []
    for cases in (solve_cases, world_cases, grasp_cases, track_cases):
        for name, limit, call in cases(repeats):
            call(repeats + 7)()  # warm-up: compile and cache
            ratios, gaps = [], []
            for seed in range(repeats):
                out, wall = _timed(call(seed))
                ratios.append(wall / limit)
                gaps.append(abs(wall - _reported(out)))
            row = {
                "case": name,
                "limit": limit,
                "median_ratio": statistics.median(ratios),
                "max_ratio": max(ratios),
                "max_report_gap": max(gaps),
            }
            print(
                f"  {name}, limit {limit:g} s: wall/limit median {row['median_ratio']:.2f}, "
                f"max {row['max_ratio']:.2f}; reported vs wall up to {row['max_report_gap']:.4f} s",
                file=sys.stderr,
            )
            rows.append(row)
    return rows


def markdown(rows: list[dict], argv: list[str], repeats: int) -> str:
    lines = [
        "Command: `" + " ".join(["python scripts/bench_limits.py", *argv]) + "`",
        "",
        f"pinik {VERSION}, {platform.machine()}, Python {platform.python_version()}, "
        f"Pinocchio {pin.__version__}; {repeats} calls per row after a warm-up call.",
        "",
        "| call | limit [s] | wall / limit, median | wall / limit, max "
        "| reported vs wall, max gap [s] |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['limit']:g} | {r['median_ratio']:.2f} | {r['max_ratio']:.2f} "
            f"| {r['max_report_gap']:.4f} |"
        )
    worst = max(r["max_ratio"] for r in rows)
    lines += ["", f"Largest wall / limit over all calls: {worst:.2f} (contract: at most 1.5)."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog="bench_limits.py", description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=10, help="calls per case and limit")
    parser.add_argument("--out", type=Path, default=Path("out/bench_limits.json"))
    parser.add_argument("--md", type=Path, default=Path("docs/bench_limits.md"))
    args = parser.parse_args(argv)
    rows = run(args.repeats)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=2))
    text = markdown(rows, argv, args.repeats)
    args.md.parent.mkdir(parents=True, exist_ok=True)
    args.md.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
