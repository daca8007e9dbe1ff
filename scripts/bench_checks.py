"""Benchmark one collision check: pinik's ``CollisionModel.free`` against checking every pair.

For each robot (Panda, UR5, Tiago with its torso, Talos), with a world of two
boxes and a ball near it, random configurations are checked at clearances 0 and
2 cm by

* **every pair**: ``pinocchio.computeCollisions`` over the geometry model's pairs,
  stopping at the first collision (what ``free`` did before it used a broad phase);
* **pinik**: ``CollisionModel.free``, Pinocchio's broad phase (the shapes'
  bounding boxes grown by the clearance, then coal on the pairs whose boxes meet);
* **clearance**: ``CollisionModel.clearance``, the smallest signed distance
  (pairs measured in the order of their bounding-sphere bound).

The verdicts of the first two are compared configuration by configuration. Times
are the median per configuration over ``--repeats`` passes.

Usage:
    python scripts/bench_checks.py                      # ~1 min
    python scripts/bench_checks.py --configurations 300 --robots panda ur5
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pinik
from pinik.collision.model import CollisionModel

ROBOTS = {"panda": "panda_hand", "ur5": None, "tiago": "arm_tool_link", "talos": None}


def world() -> pinik.World:
    """Two boxes and a ball around the robots' reach."""
    w = pinik.World()
    w.add_box("left", [0.25, 0.4, 0.5], ([0.325, 0.32, 0.8], [0, 0, 0]))
    w.add_box("right", [0.25, 0.4, 0.5], ([0.675, -0.32, 0.8], [0, 0, 0]))
    w.add_sphere("ball", 0.1, ([0.4, 0.0, 0.4], [0, 0, 0]))
    return w


def per_configuration(check, qs: list[np.ndarray], repeats: int) -> tuple[float, list]:
    """Median time of one check [µs] over ``repeats`` passes, and the last pass's answers."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        answers = [check(q) for q in qs]
        times.append((time.perf_counter() - start) / len(qs))
    return 1e6 * float(np.median(times)), answers


def run(name: str, tip: str | None, n: int, repeats: int, seed: int) -> list[dict]:
    robot = pinik.load_robot(name, tip=tip)
    model = CollisionModel(robot, world(), self_collision=True)
    rng = np.random.default_rng(seed)
    qs = [robot.random_configuration(rng) for _ in range(n)]
    rows = []
    for clearance in (0.0, 0.02):
        model.free(qs[0], clearance)  # the margins are set, the broad phase made

        def every_pair(q):
            return not pin.computeCollisions(
                model.model, model.data, model.geometry, model.geometry_data, q, True
            )

        plain_us, plain = per_configuration(every_pair, qs, repeats)
        pinik_us, ours = per_configuration(lambda q, c=clearance: model.free(q, c), qs, repeats)
        rows.append(
            {
                "robot": name,
                "pairs": model.pairs,
                "clearance": clearance,
                "every_pair_us": plain_us,
                "pinik_us": pinik_us,
                "agree": float(np.mean(np.array(plain) == np.array(ours))),
                "free": float(np.mean(ours)),
            }
        )
    clearance_us, _ = per_configuration(model.clearance, qs, repeats)
    for row in rows:
        row["clearance_us"] = clearance_us
    return rows


def markdown(rows: list[dict], argv: list[str]) -> str:
    lines = [
        "# One collision check",
        "",
        f"`python scripts/bench_checks.py {' '.join(argv)}`".replace(" `", "`"),
        "",
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"Pinocchio {pin.__version__}. Median time per configuration; random configurations, "
        "a world of two boxes and a ball.",
        "",
        "| robot | pairs | clearance [m] | free | every pair [µs] | pinik `free` [µs] | ratio "
        "| verdicts agree | `clearance` [µs] |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['robot']} | {r['pairs']} | {r['clearance']:.2f} | {100 * r['free']:.0f}% "
            f"| {r['every_pair_us']:.1f} | {r['pinik_us']:.1f} "
            f"| {r['every_pair_us'] / r['pinik_us']:.1f}× | {100 * r['agree']:.1f}% "
            f"| {r['clearance_us']:.0f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=list(ROBOTS), choices=list(ROBOTS))
    parser.add_argument("--configurations", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--md", type=Path, default=Path("docs/bench_checks.md"))
    args = parser.parse_args(argv)
    rows = []
    for name in args.robots:
        print(f"  {name} ...", file=sys.stderr)
        rows += run(name, ROBOTS[name], args.configurations, args.repeats, args.seed)
    text = markdown(rows, sys.argv[1:] if argv is None else argv)
    print(text)
    args.md.parent.mkdir(parents=True, exist_ok=True)
    args.md.write_text(text)
    bad = [r for r in rows if r["agree"] < 1.0]
    if bad:
        print(f"verdicts differ on {len(bad)} rows", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
