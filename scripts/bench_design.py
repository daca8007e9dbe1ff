"""Benchmark the design analysis: five arms on data sets I and II; base placement against a grid.

Parts:

* ``compare``: the UR5 (tip tool0), Panda (panda_hand), xArm7, Kinova
  (j2s6s200_end_effector) and the paper arm on the places (upright targets, tip
  z axis down, as ``pinik track`` uses) and trajectories of data sets I and II,
  each robot's base at the data set's base: :func:`pinik.compare_designs`'s
  ranking table and the time each evaluation took. With ``--best-bases`` each
  robot is also placed by :func:`pinik.place_base` first and compared again
  at its best base.
* ``place``: :func:`pinik.place_base` for the UR5 on data set II over a region
  around the data set's base (±10 cm, ±20° by default), against a brute-force
  grid of :func:`pinik.analysis.placement.placement_scores` over the same region (5 mm and
  2° by default: about 35 000 placements, a few minutes; ``--grid-step`` and
  ``--grid-yaw-step`` make it coarser). The search's time includes the full
  evaluation of the placement it returns; the grid's does not. Reported: the
  best score of each, their ratio, the time of each and their ratio. Both
  score placements the same way (the search's score at the placement it
  returns is the function's value there), so the ratio compares where each one
  looks, not how it measures.

Usage:
    python scripts/bench_design.py                          # both parts
    python scripts/bench_design.py --parts place --grid-step 0.005 --grid-yaw-step 2
    python scripts/bench_design.py --quick                  # a tiny run (two arms, set I)
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pinik
from pinik.analysis.placement import placement_scores

ARMS = {
    "ur5": "tool0",
    "panda": "panda_hand",
    "xarm7": None,
    "kinova": "j2s6s200_end_effector",
    "paper_arm": None,
}
DOWN = (0.0, 0.0, -1.0)


def task(name: str, paths: bool = True):
    """(targets, paths, base) of a data set, in its world frame."""
    data = pinik.load_dataset(name)
    places = np.array([p.position for p in data.places])
    targets = pinik.Targets.upright(places, axis=DOWN)
    trajectories = [list(pinik.Targets.upright(t.points, axis=DOWN)) for t in data.trajectories]
    return targets, (trajectories if paths else None), data.base


def _yaw(M: pin.SE3) -> float:
    return float(pin.rpy.matrixToRpy(M.rotation)[2])


def part_compare(arms, sets, seed, best_bases, half, yaw_half, workers) -> tuple[list[str], dict]:
    robots = {name: pinik.load_robot(name, tip=tip) for name, tip in arms.items()}
    lines, out = [], {}
    for name in sets:
        targets, paths, base = task(name)
        began = time.perf_counter()
        comparison = pinik.compare_designs(
            robots, targets, paths=paths, bases=base, seed=seed, workers=workers
        )
        elapsed = time.perf_counter() - began
        lines += [f"## Data set {name}, base at the data set's base ({elapsed:.1f} s)", ""]
        lines += [comparison.to_markdown().split("\n\n")[1], ""]
        out[name] = {"time": elapsed, **comparison.to_dict()}
        if not best_bases:
            continue
        t, y = base.translation, _yaw(base)
        region = pinik.BaseRegion(
            lower=(t[0] - half, t[1] - half, y - yaw_half),
            upper=(t[0] + half, t[1] + half, y + yaw_half),
            z=float(t[2]),
        )
        began = time.perf_counter()
        placed = {
            arm: pinik.place_base(
                robot,
                targets,
                region=region,
                paths=paths,
                seed=seed,
                candidates=1,
                workers=workers,
            )[0].placement
            for arm, robot in robots.items()
        }
        again = pinik.compare_designs(
            robots, targets, paths=paths, bases=placed, seed=seed, workers=workers
        )
        elapsed = time.perf_counter() - began
        lines += [f"## Data set {name}, each robot at its best base ({elapsed:.1f} s)", ""]
        lines += [again.to_markdown().split("\n\n")[1], ""]
        where = {arm: [*M.translation[:2].tolist(), _yaw(M)] for arm, M in placed.items()}
        shown = [f"{arm} ({x:+.3f}, {y:+.3f}, {a:+.3f})" for arm, (x, y, a) in where.items()]
        lines += ["best bases (x, y, yaw): " + ", ".join(shown), ""]
        out[f"{name}_best_bases"] = {"time": elapsed, "bases": where, **again.to_dict()}
    return lines, out


def part_place(seed, half, yaw_half, step, yaw_step, workers) -> tuple[list[str], dict]:
    robot = pinik.load_robot("ur5", tip="tool0")
    targets, paths, base = task("II")
    t, y = base.translation, _yaw(base)
    region = pinik.BaseRegion(
        lower=(t[0] - half, t[1] - half, y - yaw_half),
        upper=(t[0] + half, t[1] + half, y + yaw_half),
        z=float(t[2]),
    )
    placement_scores(robot, targets, [base], paths=paths, seed=seed)  # compile outside the clocks
    began = time.perf_counter()
    found = pinik.place_base(
        robot, targets, region=region, paths=paths, seed=seed, candidates=1, workers=workers
    )
    search_time = time.perf_counter() - began
    best = found[0]
    xs = np.arange(region.lower[0], region.upper[0] + 1e-9, step)
    ys = np.arange(region.lower[1], region.upper[1] + 1e-9, step)
    yaws = np.arange(region.lower[2], region.upper[2] + 1e-9, yaw_step)
    grid = [region.placement(a, b, c) for a in xs for b in ys for c in yaws]
    began = time.perf_counter()
    scores = np.concatenate(
        [
            placement_scores(
                robot, targets, grid[i : i + 256], paths=paths, seed=seed, workers=workers
            )
            for i in range(0, len(grid), 256)
        ]
    )
    grid_time = time.perf_counter() - began
    k = int(np.argmin(scores))
    grid_best = grid[k]
    ratio = best.score / scores[k] if scores[k] > 0 else (1.0 if best.score == 0 else np.inf)
    lines = [
        "## place_base, UR5 on data set II, against a grid",
        "",
        f"region: x {region.lower[0]:+.3f}..{region.upper[0]:+.3f} m, y {region.lower[1]:+.3f}.."
        f"{region.upper[1]:+.3f} m, yaw {region.lower[2]:+.3f}..{region.upper[2]:+.3f} rad; "
        f"{len(targets)} places and {sum(len(p) for p in paths)} path points",
        "",
        "| method | placements scored | best score [m] | x, y, yaw | time [s] |",
        "|---|---|---|---|---|",
        f"| place_base (search, then {len(found)} full evaluation) | - | {best.score:.4e} | "
        f"{', '.join(f'{v:+.3f}' for v in best.xy_yaw)} | {search_time:.2f} |",
        f"| grid {step * 1e3:g} mm, {np.degrees(yaw_step):g}° | {len(grid)} | {scores[k]:.4e} | "
        f"{grid_best.translation[0]:+.3f}, {grid_best.translation[1]:+.3f}, {_yaw(grid_best):+.3f}"
        f" | {grid_time:.2f} |",
        "",
        f"score ratio (search / grid): {ratio:.4f}; time ratio (search / grid): "
        f"{search_time / grid_time:.4f}; the search's best reaches everything: "
        f"{best.report.all_reached}",
        "",
    ]
    out = {
        "search": {
            "score": best.score,
            "x_y_yaw": list(best.xy_yaw),
            "time": search_time,
            "all_reached": best.report.all_reached,
        },
        "grid": {
            "score": float(scores[k]),
            "placements": len(grid),
            "step": step,
            "yaw_step": yaw_step,
            "time": grid_time,
            "x_y_yaw": [*grid_best.translation[:2].tolist(), _yaw(grid_best)],
        },
        "score_ratio": ratio,
        "time_ratio": search_time / grid_time,
    }
    return lines, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", default="compare,place", help="compare, place or both")
    parser.add_argument("--sets", default="I,II", help="data sets to compare on")
    parser.add_argument("--arms", default=",".join(ARMS), help="arms to compare")
    parser.add_argument("--best-bases", action="store_true", help="also compare at best bases")
    parser.add_argument("--half", type=float, default=0.1, help="half-width of the region [m]")
    parser.add_argument(
        "--yaw-half", type=float, default=np.radians(20), help="yaw half-range [rad]"
    )
    parser.add_argument("--grid-step", type=float, default=0.005, help="grid step [m]")
    parser.add_argument("--grid-yaw-step", type=float, default=2.0, help="grid yaw step [deg]")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: decide)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="two arms, set I, a coarse grid")
    parser.add_argument("--md", type=Path, default=None, help="write the report (Markdown) here")
    parser.add_argument("--out", type=Path, default=None, help="write the numbers (JSON) here")
    args = parser.parse_args()
    parts = args.parts.split(",")
    arms = {a: ARMS.get(a) for a in args.arms.split(",")}
    sets = args.sets.split(",")
    step, yaw_step = args.grid_step, np.radians(args.grid_yaw_step)
    if args.quick:
        arms, sets = {"ur5": "tool0", "paper_arm": None}, ["I"]
        step, yaw_step, args.half, args.yaw_half = 0.05, np.radians(15), 0.1, np.radians(15)
    lines = [
        "# Design analysis benchmark",
        "",
        f"{platform.processor() or platform.machine()}, {platform.python_version()}, "
        f"pinik {pinik.__version__}, seed {args.seed}",
        "",
    ]
    result: dict = {}
    if "compare" in parts:
        more, result["compare"] = part_compare(
            arms, sets, args.seed, args.best_bases, args.half, args.yaw_half, args.workers
        )
        lines += more
    if "place" in parts:
        more, result["place"] = part_place(
            args.seed, args.half, args.yaw_half, step, yaw_step, args.workers
        )
        lines += more
    text = "\n".join(lines)
    print(text)
    if args.md is not None:
        args.md.parent.mkdir(parents=True, exist_ok=True)
        args.md.write_text(text + "\n", encoding="utf-8")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=1, default=float), encoding="utf-8")


if __name__ == "__main__":
    main()
