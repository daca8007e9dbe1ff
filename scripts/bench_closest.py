"""Benchmark the closest free answer to targets reached only in collision, against a witness.

The scene is issue 21's: the Panda (``panda_hand``), a thin table top and a shelf
beside it (boxes, size and centre in metres, in the robot's base frame: table
0.8 × 1.2 × 0.05 at (0.6, 0, 0.175); shelf back 0.6 × 0.02 × 0.8 at
(0.3, 0.75, 0.6); boards 0.6 × 0.3 × 0.02 at (0.3, 0.6, 0.5) and (0.3, 0.6, 0.8)).

Targets: the issue's pose (the hand pointing down at (0.55, 0.1, 0.25)) and
``--poses`` random hand-down poses (``--seed``): a yaw about the vertical uniform
in [−π/2, π/2], the position uniform either over the table top (x in [0.3, 0.9],
y in [−0.5, 0.5], z in [0.19, 0.27]: the fingers inside the top, or just above
it) or over the upper board (x in [0.1, 0.5], y in [0.5, 0.7], z in
[0.79, 0.87]), each half the time. A draw is kept when ``pinik.solve(robot,
target, world=world, seed=0)`` says ``"only_in_collision"`` and a witness exists.

Witness: the same target raised in steps of ``--step`` (5 mm) up to 0.3 m, each
step solved with ``world=`` (seed 0); the first step reached free is the witness.
Its errors are measured against the unraised target. The witness *beats* pinik
when it is better on both errors by more than 1 mm and 0.01 rad: then pinik's
answer was not the closest.

Per target the table gives pinik's closest (position [mm] / orientation [rad]),
its clearance by ``robot.clearance`` [mm], the witness's errors and raise, and
pinik's time (the kernels are compiled before timing).

Usage:
    python scripts/bench_closest.py                 # the issue's pose and 20 random ones
    python scripts/bench_closest.py --poses 5       # fewer
    python scripts/bench_closest.py --out out/bench_closest.json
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

DOWN = np.diag([1.0, -1.0, -1.0])  # the hand pointing down
ISSUE_POSITION = (0.55, 0.1, 0.25)
BOXES = {  # name: (size, centre) [m]
    "table": ((0.8, 1.2, 0.05), (0.6, 0.0, 0.175)),
    "shelf_back": ((0.6, 0.02, 0.8), (0.3, 0.75, 0.6)),
    "board_low": ((0.6, 0.3, 0.02), (0.3, 0.6, 0.5)),
    "board_high": ((0.6, 0.3, 0.02), (0.3, 0.6, 0.8)),
}
REGIONS = (  # (lower, upper) corners of the drawn positions [m]
    ((0.3, -0.5, 0.19), (0.9, 0.5, 0.27)),  # on the table top
    ((0.1, 0.5, 0.79), (0.5, 0.7, 0.87)),  # on the upper board
)
RAISE = 0.3  # [m] how far a witness is looked for
BEATS = (1e-3, 1e-2)  # [m], [rad]: the witness beats pinik when better by more on both
MAX_DRAWS = 400


def scene() -> pinik.World:
    """The table and the shelf."""
    world = pinik.World()
    for name, (size, centre) in BOXES.items():
        world.add_box(name, size, centre)
    return world


def hand_down(position, yaw: float = 0.0) -> pinik.Target:
    """The hand pointing down at ``position`` [m], turned by ``yaw`` [rad] about the vertical."""
    return pinik.Target.pose(np.asarray(position, float), pin.utils.rotate("z", yaw) @ DOWN)


def witness(robot, world, target: pinik.Target, step: float) -> dict | None:
    """The first free solution of ``target`` raised by ``step``, 2·step, ... (None up to RAISE)."""
    rotation = target.rotation_goal
    for k in range(1, int(round(RAISE / step)) + 1):
        raised = pinik.Target.pose(target.position_goal + (0.0, 0.0, k * step), rotation)
        res = pinik.solve(robot, raised, world=world, seed=0)
        if res.reached:
            perr, oerr = target.errors(robot, res.best.q)
            return {"raise": k * step, "position_error": perr, "orientation_error": oerr}
    return None


def closest(robot, world, target: pinik.Target) -> dict:
    """pinik's answer: status, errors, clearance (measured again) and time."""
    began = time.perf_counter()
    res = pinik.solve(robot, target, world=world, seed=0)
    elapsed = time.perf_counter() - began
    best = res.best
    return {"status": res.status, "position_error": best.position_error,
            "orientation_error": best.orientation_error, "clearance": best.clearance,
            "measured_clearance": robot.clearance(best.q, world), "time": elapsed}  # fmt: skip


def draw_targets(rng: np.random.Generator, n: int):
    """Random hand-down targets over the table top or the upper board (a generator)."""
    for _ in range(MAX_DRAWS if n else 0):
        low, high = REGIONS[int(rng.integers(len(REGIONS)))]
        position = rng.uniform(low, high)
        yaw = float(rng.uniform(-np.pi / 2, np.pi / 2))
        yield position, yaw


def run(args: argparse.Namespace) -> list[dict]:
    """Every target's row: pinik's answer and the witness."""
    robot = pinik.load_robot("panda", tip="panda_hand")
    world = scene()
    pinik.solve(robot, hand_down(ISSUE_POSITION), world=world, seed=1)  # compile the kernels
    rows: list[dict] = []
    candidates = [(np.array(ISSUE_POSITION), 0.0)]
    drawn = draw_targets(np.random.default_rng(args.seed), args.poses)
    while len(rows) < args.poses + 1:
        if candidates:
            position, yaw = candidates.pop()
        else:
            position, yaw = next(drawn, (None, 0.0))
            if position is None:
                break
        target = hand_down(position, yaw)
        answer = closest(robot, world, target)
        if answer["status"] != "only_in_collision":
            continue
        seen = witness(robot, world, target, args.step)
        if seen is None:
            continue
        beaten = (
            seen["position_error"] < answer["position_error"] - BEATS[0]
            and seen["orientation_error"] < answer["orientation_error"] - BEATS[1]
        )
        row = {"position": [float(v) for v in position], "yaw": yaw, "pinik": answer,
               "witness": seen, "beaten": beaten}  # fmt: skip
        rows.append(row)
        print(_line(len(rows), row), file=sys.stderr)
    return rows


def _line(i: int, row: dict) -> str:
    p, w = row["pinik"], row["witness"]
    x, y, z = row["position"]
    return (
        f"| {i} | ({x:.3f}, {y:.3f}, {z:.3f}) {np.degrees(row['yaw']):+.0f}° "
        f"| {1e3 * p['position_error']:.1f} / {p['orientation_error']:.3f} "
        f"| {1e3 * p['measured_clearance']:.2f} "
        f"| {1e3 * w['position_error']:.1f} / {w['orientation_error']:.3f} "
        f"({1e3 * w['raise']:.0f} mm) | {'yes' if row['beaten'] else 'no'} "
        f"| {1e3 * p['time']:.0f} |"
    )


def report(rows: list[dict], command: str) -> str:
    """The Markdown table and its summary."""
    head = (
        "| # | target (yaw) | pinik closest [mm / rad] | clearance [mm] "
        "| witness [mm / rad] (raise) | witness beats pinik | pinik time [ms] |\n"
        "|---|---|---|---|---|---|---|"
    )
    lines = [head, *(_line(i + 1, r) for i, r in enumerate(rows))]
    times = np.array([r["pinik"]["time"] for r in rows]) * 1e3
    beaten = sum(r["beaten"] for r in rows)
    free = sum(r["pinik"]["measured_clearance"] >= 0.0 for r in rows)
    lines.append("")
    lines.append(
        f"{len(rows)} targets: witness beats pinik on {beaten}; pinik's answer free on {free}; "
        f"pinik time median {np.median(times):.0f} ms, max {times.max():.0f} ms."
    )
    lines.append(f"Command: `{command}` ({platform.machine()}, pinik {pinik.__version__}).")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=20, help="random targets besides the issue's")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random targets")
    parser.add_argument("--step", type=float, default=0.005, help="witness raise step [m]")
    parser.add_argument("--out", type=Path, default=None, help="write the rows as JSON here")
    args = parser.parse_args(argv)
    if args.poses < 0 or not 0.0 < args.step <= RAISE:
        parser.error("--poses must be ≥ 0 and --step in (0, 0.3] m")
    rows = run(args)
    command = "python scripts/bench_closest.py " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    print(report(rows, command))
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
