"""Benchmark what an unreachable target costs against a reachable one (single solves).

On the UR5 (tool0), the Panda (panda_hand) and the paper's arm, solved by the
global search (``method="global search"`` where :func:`pinik.solve` takes that
keyword: the UR5 and the Panda have a closed form), the same targets for every
checkout:

* ``reachable``: 6D poses, forward kinematics of random configurations;
* ``beyond``: 6D poses (random orientations) whose positions lie 5–50 % beyond the
  largest distance of the tip from the first joint found in 20 000 random
  configurations;
* ``inside``: 6D poses (random orientations) at 85–99 % of that distance that no
  search reaches: each candidate is kept only if eight first-solution searches
  (seeds 0–7) and one several-solutions search, all with their whole budgets,
  miss it.

Every checkout draws the same targets (the checks spend the whole budgets,
without the stop on a converged closest minimum); ``--targets`` (JSON) keeps
them for a later run to read instead of drawing them again. Each target is
solved once, ``solve(robot, target, seed=i)``, timed around the call after a
warm-up (wall clock, and the thread's CPU time, which the preemptions of a busy
machine do not inflate). Reported per arm and set: the median and p95 time, the
ratio of an unreachable set's median to the reachable median (of both times), the
median number of local searches, the success rate (reachable set), the stop
reasons, and the closest configuration's cost and position error (unreachable
sets). With ``--compare OTHER.json`` (the JSON of another run on the same
targets) the closest costs are compared target by target: the median and p95
of ``cost / other cost − 1`` and how many are worse.

Usage:
    python scripts/bench_unreachable.py --targets /tmp/unreach.json --out before.json
    python scripts/bench_unreachable.py --targets /tmp/unreach.json --out after.json \\
        --compare before.json
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

import pinik
from pinik.core.stream import Stream
from pinik.ik.local import ChainProblem
from pinik.ik.options import search_options
from pinik.ik.settings import resolve_settings

ARMS = (("ur5", "tool0"), ("panda", "panda_hand"), ("paper_arm", None))
SETS = ("reachable", "beyond", "inside")


def load(name: str, tip: str | None) -> pinik.Robot:
    """The arm (its default tip when ``tip`` is None)."""
    return pinik.load_robot(name, tip=tip) if tip else pinik.load_robot(name)


def solve_keywords(name: str) -> dict:
    """The global search, where solve() can be told so (not the closed form)."""
    if "method" in inspect.signature(pinik.solve).parameters:
        return {"method": "global search"}
    return {}


def sampled_reach(robot: pinik.Robot, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """The first joint's origin and the largest tip distance from it over random configurations."""
    origin = robot.chain.links[0, 9:].copy()
    thetas = rng.uniform(robot.lower, robot.upper, size=(20000, robot.dof))
    far = max(np.linalg.norm(robot.fk(robot.q_from_theta(t)).translation - origin) for t in thetas)
    return origin, float(far)


def pose(position: np.ndarray, rng: np.random.Generator) -> list:
    """A 6D target as (position, row-major rotation) lists, with a random orientation."""
    rotation = Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()
    return [np.asarray(position).tolist(), rotation.reshape(-1).tolist()]


def whole_budget(options):
    """``options`` without the stop on a converged closest minimum (where the checkout has it)."""
    if any(f.name == "stall_repeats" for f in dataclasses.fields(options)):
        return dataclasses.replace(options, stall_repeats=None)
    return options


def unreachable(robot: pinik.Robot, target: pinik.Target) -> bool:
    """No search reaches ``target``: eight single-solution searches and one for several.

    The searches spend their whole budgets (the same in every checkout), so that
    every checkout draws the same targets.
    """
    settings = resolve_settings(None)
    problem = ChainProblem(robot, target, settings)
    first = whole_budget(search_options(settings, first_only=True))
    if any(problem.first_solution(Stream(s), first).minima for s in range(8)):
        return False
    several = whole_budget(search_options(settings, first_only=False))
    return not problem.all_solutions(Stream(99), several).minima


def draw(name: str, tip: str | None, n: int, m: int, seed: int) -> dict:
    """The arm's reachable, beyond and inside targets (see the module's text)."""
    robot = load(name, tip)
    rng = np.random.default_rng(seed)
    origin, far = sampled_reach(robot, rng)
    reachable = []
    for _ in range(n):
        M = robot.fk(robot.q_from_theta(rng.uniform(robot.lower, robot.upper)))
        reachable.append([M.translation.tolist(), M.rotation.reshape(-1).tolist()])
    beyond, inside = [], []
    while len(beyond) < m:
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        beyond.append(pose(origin + direction * far * rng.uniform(1.05, 1.5), rng))
    tries = 0
    while len(inside) < m and tries < 400 * m:
        tries += 1
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        candidate = pose(origin + direction * far * rng.uniform(0.85, 0.99), rng)
        if unreachable(robot, target_of(candidate)):
            inside.append(candidate)
    return {"reach": far, "reachable": reachable, "beyond": beyond, "inside": inside}


def target_of(row: list) -> pinik.Target:
    """A stored (position, rotation) row as a pose target."""
    return pinik.Target.pose(np.array(row[0]), np.array(row[1]).reshape(3, 3))


def run_set(robot: pinik.Robot, rows: list, keywords: dict) -> dict:
    """Solve each target once (seed = its index), timed; the numbers of the set."""
    times, cpu, reached, costs, position_errors, stops, local = [], [], [], [], [], [], []
    for i, row in enumerate(rows):
        target = target_of(row)
        start, start_cpu = time.perf_counter(), time.thread_time()
        result = pinik.solve(robot, target, seed=i, **keywords)
        times.append(time.perf_counter() - start)
        cpu.append(time.thread_time() - start_cpu)
        reached.append(bool(result.reached))
        costs.append(float(result.best.cost))
        position_errors.append(float(result.best.position_error))
        stops.append(result.stats.stop_reason)
        local.append(result.stats.local_searches)
    t = 1e3 * np.array(times) if times else np.array([np.nan])
    c = 1e3 * np.array(cpu) if cpu else np.array([np.nan])
    return {
        "targets": len(rows),
        "median_ms": float(np.median(t)),
        "p95_ms": float(np.percentile(t, 95)),
        "cpu_median_ms": float(np.median(c)),
        "median_local_searches": float(np.median(local)) if local else float("nan"),
        "cpu_ms": c.tolist(),
        "success": float(np.mean(reached)) if reached else float("nan"),
        "median_cost": float(np.median(costs)) if costs else float("nan"),
        "median_position_error": float(np.median(position_errors)) if costs else float("nan"),
        "stops": {s: stops.count(s) for s in sorted(set(stops))},
        "costs": costs,
        "position_errors": position_errors,
        "times_ms": t.tolist(),
    }


def run_arm(name: str, tip: str | None, targets: dict) -> dict:
    """All three sets of one arm, after a warm-up solve of each kind."""
    robot = load(name, tip)
    keywords = solve_keywords(name)
    for kind in SETS:
        if targets[kind]:
            pinik.solve(robot, target_of(targets[kind][0]), seed=0, **keywords)
    row: dict = {"robot": name, "tip": robot.tip, "keywords": keywords}
    for kind in SETS:
        row[kind] = run_set(robot, targets[kind], keywords)
    base = row["reachable"]["median_ms"]
    for kind in ("beyond", "inside"):
        row[kind]["ratio"] = row[kind]["median_ms"] / base
        row[kind]["cpu_ratio"] = row[kind]["cpu_median_ms"] / row["reachable"]["cpu_median_ms"]
    pooled = row["beyond"]["times_ms"] + row["inside"]["times_ms"]
    row["unreachable_median_ms"] = float(np.median(pooled))
    row["unreachable_p95_ms"] = float(np.percentile(pooled, 95))
    row["unreachable_ratio"] = row["unreachable_median_ms"] / base
    pooled_cpu = row["beyond"]["cpu_ms"] + row["inside"]["cpu_ms"]
    row["unreachable_cpu_ratio"] = float(np.median(pooled_cpu)) / row["reachable"]["cpu_median_ms"]
    return row


def compare(rows: list[dict], other: dict) -> dict:
    """Per target, this run's closest cost against another run's (same targets)."""
    out = {}
    theirs = {r["robot"]: r for r in other["arms"]}
    for row in rows:
        them = theirs.get(row["robot"])
        if them is None:
            continue
        for kind in ("beyond", "inside"):
            a, b = np.array(row[kind]["costs"]), np.array(them[kind]["costs"])
            if not len(a) or len(a) != len(b):
                continue
            change = a / b - 1.0
            out[f"{row['robot']}/{kind}"] = {
                "median_change": float(np.median(change)),
                "p95_change": float(np.percentile(change, 95)),
                "max_change": float(change.max()),
                "worse_by_1e-6": int(np.sum(change > 1e-6)),
                "better_by_1e-6": int(np.sum(change < -1e-6)),
                "targets": len(a),
            }
    return out


def markdown(report: dict) -> str:
    """The report as Markdown tables."""
    lines = [
        f"Command: `python scripts/bench_unreachable.py` ({report['machine']}, Python "
        f"{report['python']}; single solves, `seed=i`, each target once after a warm-up).",
        "",
        "ratio: a set's median time over the reachable set's (wall clock; CPU: the thread's "
        "CPU time). local searches: the median per solve.",
        "",
        "| arm | set | targets | median [ms] | p95 [ms] | ratio | CPU median [ms] | CPU ratio "
        "| local searches | success | median cost | median position error [m] | stops |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in report["arms"]:
        for kind in SETS:
            s = row[kind]
            ratio = "1" if kind == "reachable" else f"{s['ratio']:.1f}"
            cpu_ratio = "1" if kind == "reachable" else f"{s['cpu_ratio']:.1f}"
            stops = ", ".join(f"{k} {v}" for k, v in s["stops"].items())
            lines.append(
                f"| {row['robot']} | {kind} | {s['targets']} | {s['median_ms']:.3f} "
                f"| {s['p95_ms']:.3f} | {ratio} | {s['cpu_median_ms']:.3f} | {cpu_ratio} "
                f"| {s['median_local_searches']:.0f} "
                f"| {s['success']:.3f} | {s['median_cost']:.4g} "
                f"| {s['median_position_error']:.4g} | {stops} |"
            )
    lines += [
        "",
        "| arm | unreachable (both sets) median [ms] | p95 [ms] | ratio to reachable | CPU ratio |",
        "|---|---|---|---|---|",
    ]
    for row in report["arms"]:
        lines.append(
            f"| {row['robot']} | {row['unreachable_median_ms']:.3f} "
            f"| {row['unreachable_p95_ms']:.3f} | {row['unreachable_ratio']:.1f} "
            f"| {row['unreachable_cpu_ratio']:.1f} |"
        )
    if report.get("compare"):
        lines += [
            "",
            "The closest configurations against the other run's (`--compare`), target by "
            "target: `cost / other cost − 1`; worse, better: by more than 1e-6.",
            "",
            "| arm/set | median change | p95 change | max change | worse | better |",
        ]
        lines.append("|---|---|---|---|---|---|")
        for key, c in report["compare"].items():
            lines.append(
                f"| {key} | {c['median_change']:.2e} | {c['p95_change']:.2e} "
                f"| {c['max_change']:.2e} | {c['worse_by_1e-6']} | {c['better_by_1e-6']} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Parse the arguments, draw or read the targets, solve them and report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reachable", type=int, default=300, help="reachable targets per arm")
    parser.add_argument("--unreachable", type=int, default=60, help="beyond and inside, each")
    parser.add_argument("--seed", type=int, default=23)
    parser.add_argument("--targets", type=Path, default=None, help="read or write the targets")
    parser.add_argument("--draw-only", action="store_true", help="write --targets and stop")
    parser.add_argument("--compare", type=Path, default=None, help="another run's JSON")
    parser.add_argument("--md", type=Path, default=None, help="write the report (Markdown) here")
    parser.add_argument("--out", type=Path, default=None, help="write the numbers (JSON) here")
    args = parser.parse_args(argv)
    if args.targets is not None and args.targets.exists():
        targets = json.loads(args.targets.read_text())
    else:
        targets = {
            name: draw(name, tip, args.reachable, args.unreachable, args.seed) for name, tip in ARMS
        }
        if args.targets is not None:
            args.targets.write_text(json.dumps(targets))
    if args.draw_only:
        return 0
    rows = [run_arm(name, tip, targets[name]) for name, tip in ARMS]
    report = {
        "bench": "unreachable",
        "python": platform.python_version(),
        "machine": platform.machine(),
        "pinik": pinik.__file__,
        "arms": rows,
    }
    if args.compare is not None:
        report["compare"] = compare(rows, json.loads(args.compare.read_text()))
    text = markdown(report)
    print(text)
    if args.md is not None:
        args.md.write_text(text)
    if args.out is not None:
        args.out.write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
