"""Benchmark the closest free answer to targets reached only in collision, against a witness.

The scene is issue 21's: the Panda (``panda_hand``), a thin table top and a shelf
beside it (boxes, size and centre in metres, in the robot's base frame: table
0.8 × 1.2 × 0.05 at (0.6, 0, 0.175); shelf back 0.6 × 0.02 × 0.8 at
(0.3, 0.75, 0.6); boards 0.6 × 0.3 × 0.02 at (0.3, 0.6, 0.5) and (0.3, 0.6, 0.8)).

Targets: the issue's pose (the hand pointing down at (0.55, 0.1, 0.25)) and
``--poses`` random poses (``--seed``), drawn in one of two regions, each half the time:

- on the table: the hand pointing down, turned about the vertical by a yaw
  uniform in [−π/2, π/2], at a position uniform in x ∈ [0.3, 0.9],
  y ∈ [−0.5, 0.5], z ∈ [0.19, 0.27] (the fingers inside the top, or just above it);
  the way out is up (+z);
- in the lower compartment of the shelf: the hand pointing into it (+y), rolled
  about that axis by an angle uniform in [−π/4, π/4], at x ∈ [0.1, 0.5],
  y ∈ [0.66, 0.74], z ∈ [0.58, 0.72] (the fingers in the back, or just before
  it); the way out is towards the open side (−y).

A draw is kept when ``pinik.solve(robot, target, world=world, seed=0)`` says
``"only_in_collision"`` and a witness exists.

Witness: the same target moved out (its region's way out) in steps of ``--step``
(5 mm) up to 0.3 m, each step solved with ``world=`` (seed 0); the first step
reached free is the witness. Its errors are measured against the unmoved target.
The witness *beats* pinik when it is as close on both errors and closer on one,
beyond 1 mm and 0.01 rad: then pinik's answer was not the closest.

Per target the table gives pinik's closest (position [mm] / orientation [rad]),
its clearance by ``robot.clearance`` [mm], the witness's errors and how far it moved, and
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
INTO_SHELF = np.column_stack([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # hand along +y
REGIONS = (  # (lower, upper) corners of the drawn positions [m], the hand, the way out
    ((0.3, -0.5, 0.19), (0.9, 0.5, 0.27), DOWN, "z", np.pi / 2, (0.0, 0.0, 1.0)),
    ((0.1, 0.66, 0.58), (0.5, 0.74, 0.72), INTO_SHELF, "y", np.pi / 4, (0.0, -1.0, 0.0)),
)
RAISE = 0.3  # [m] how far a witness is looked for
BEATS = (1e-3, 1e-2)  # [m], [rad]: tolerances of the comparison with the witness
ERRORS = ("position_error", "orientation_error")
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


def witness(robot, world, target: pinik.Target, out, step: float) -> dict | None:
    """The first free solution of ``target`` moved by ``step``, 2·step, ... along ``out``.

    None if there is none within :data:`RAISE`.
    """
    rotation, out = target.rotation_goal, np.asarray(out, dtype=float)
    for k in range(1, int(round(RAISE / step)) + 1):
        raised = pinik.Target.pose(target.position_goal + k * step * out, rotation)
        res = pinik.solve(robot, raised, world=world, seed=0)
        if res.reached:
            perr, oerr = target.errors(robot, res.best.q)
            return {"moved": k * step, "position_error": perr, "orientation_error": oerr}
    return None


def closest(robot, world, target: pinik.Target) -> dict:
    """pinik's answer: status, errors, clearance (measured again) and time."""
    began = time.perf_counter()
    res = pinik.solve(robot, target, world=world, seed=0)
    elapsed = time.perf_counter() - began
    best = res.best
    return {
        "status": res.status,
        "position_error": best.position_error,
        "orientation_error": best.orientation_error,
        "clearance": best.clearance,
        "measured_clearance": robot.clearance(best.q, world),
        "time": elapsed,
    }


def draw_targets(rng: np.random.Generator, n: int):
    """Random targets on the table or in the shelf, with their way out (a generator)."""
    for _ in range(MAX_DRAWS if n else 0):
        low, high, hand, axis, turn, out = REGIONS[int(rng.integers(len(REGIONS)))]
        position = rng.uniform(low, high)
        angle = float(rng.uniform(-turn, turn))
        yield pinik.Target.pose(position, pin.utils.rotate(axis, angle) @ hand), angle, out


def run(args: argparse.Namespace) -> list[dict]:
    """Every target's row: pinik's answer and the witness."""
    robot = pinik.load_robot("panda", tip="panda_hand")
    world = scene()
    pinik.solve(robot, hand_down(ISSUE_POSITION), world=world, seed=1)  # compile the kernels
    rows: list[dict] = []
    candidates = [(hand_down(ISSUE_POSITION), 0.0, REGIONS[0][5])]
    drawn = draw_targets(np.random.default_rng(args.seed), args.poses)
    while len(rows) < args.poses + 1:
        if candidates:
            target, angle, out = candidates.pop()
        else:
            target, angle, out = next(drawn, (None, 0.0, None))
            if target is None:
                break
        answer = closest(robot, world, target)
        if answer["status"] != "only_in_collision":
            continue
        seen = witness(robot, world, target, out, args.step)
        if seen is None:
            continue
        pairs = [(seen[k], answer[k], tol) for k, tol in zip(ERRORS, BEATS)]
        beaten = all(w <= p + tol for w, p, tol in pairs) and any(
            w < p - tol for w, p, tol in pairs
        )
        row = {
            "position": target.position_goal.tolist(),
            "angle": angle,
            "out": list(out),
            "pinik": answer,
            "witness": seen,
            "beaten": beaten,
        }
        rows.append(row)
        print(_line(len(rows), row), file=sys.stderr)
    return rows


def _line(i: int, row: dict) -> str:
    p, w = row["pinik"], row["witness"]
    x, y, z = row["position"]
    way = "+z" if row["out"][2] > 0 else "−y"
    return (
        f"| {i} | ({x:.3f}, {y:.3f}, {z:.3f}) {np.degrees(row['angle']):+.0f}°, out {way} "
        f"| {1e3 * p['position_error']:.1f} / {p['orientation_error']:.3f} "
        f"| {1e3 * p['measured_clearance']:.2f} "
        f"| {1e3 * w['position_error']:.1f} / {w['orientation_error']:.3f} "
        f"({1e3 * w['moved']:.0f} mm) | {'yes' if row['beaten'] else 'no'} "
        f"| {1e3 * p['time']:.0f} |"
    )


def report(rows: list[dict], command: str) -> str:
    """The Markdown table and its summary."""
    head = (
        "| # | target (turn, way out) | pinik closest [mm / rad] | clearance [mm] "
        "| witness [mm / rad] (moved) | witness beats pinik | pinik time [ms] |\n"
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
