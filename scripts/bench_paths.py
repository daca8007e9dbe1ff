"""Benchmark adaptive tunneling (``pinik.track``) on the paper's two data sets against baselines.

Every trajectory of data sets I and II (20 points each, an object carried upright:
``Target.upright(p, axis=(0, 0, -1))``, the tool's z axis pointing down, rotation
about the vertical free) is tracked on three arms -- the paper's arm, the UR5
(tool0) and the Panda (panda_hand) -- by

* **tunnel**: ``pinik.track(robot, targets, seed=s)``, adaptive tunneling (paper §III-B);
* **A, per-point global, nearest**: every point solved globally (``pinik.solve``,
  all solutions, at most 24); the first point takes ``res.best``, every next one
  the solution nearest (L∞ joint distance) to the previous configuration; an
  unreached point keeps ``res.best`` (the closest) and counts as missed;
* **B, warm-started local (pinik LM)**: from the tunnel's first configuration, one
  Levenberg-Marquardt search per next point from the previous configuration, no
  restarts (``pinik.ik.local.ChainProblem`` with the robot's default joint box);
* **B′, the same with a clamped box** (an addition): the default box of B wraps
  joints whose range spans a full turn into one turn (the UR5's ±2π joints into
  [−π, π], the paper arm's [0, 2π] joints into that window), so B can jump by 2π
  where the joint would simply go on; B′ clamps every non-continuous joint at its
  limits instead, which is how the tunnel treats them;
* **C, warm-started local (pink + daqp)** (if ``pink`` and ``daqp`` import): from
  the same first configuration, pink's differential IK iterated to convergence on
  a FrameTask at the point whose orientation is the current tool orientation
  turned by the smallest rotation that points its z axis down (re-aligned at every
  iteration, so the rotation about the vertical stays free), configuration limits
  only, dt = 1, at most 100 iterations or until 1e-6 m and 1e-6 rad tilt.

Each path is run with seeds 0..N-1 (the tunnel and A take the seed; B, B′ and C
are deterministic and run once per distinct start). A point counts as reached
within 0.1 mm and 1e-3 rad tilt, measured with Pinocchio for every method. A
joint step is ``pin.difference`` between consecutive configurations; a path's
step size is max_j |Δθ_j| per step. Times: the tunnel and A include the first
point's global solve; B, B′ and C start from the tunnel's first configuration
and their time covers the 19 further points only.

Writes Markdown (stdout and docs/bench_paths.md, with the command line at the
top), JSON of every run (out/bench_paths.json) and PNG plots like the paper's
Fig. 7 and Fig. 8 (docs/paths/<arm>_<set>_speed.png and _stats.png; skipped with
a message if matplotlib is missing).

Usage:
    python scripts/bench_paths.py                 # the full benchmark (a few minutes)
    python scripts/bench_paths.py --quick         # 1 seed, 2 trajectories per set (out/..._quick)
    python scripts/bench_paths.py --arms ur5 --sets II --seeds 3 --no-plots
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pinik
from pinik.apps.datasets import load_dataset
from pinik.ik.local import ChainProblem
from pinik.ik.settings import resolve_settings
from pinik.path.tunnel import track

ARMS = {"paper_arm": None, "ur5": "tool0", "panda": "panda_hand"}
SETS = ("I", "II")
DOWN = np.array([0.0, 0.0, -1.0])
REACH_POSITION = 1e-4  # m: 0.1 mm
REACH_TILT = 1e-3  # rad
MAX_STEP_ANY = 0.25  # rad, every path
MAX_STEP_MEDIAN = 0.12  # rad, the median path
MAX_TIME_MEDIAN = 0.3  # s per 20-point path
WORSE_SLACK = 1e-6  # rad: a tunnel step larger than a baseline's by more than this is "worse"
PINK_ITERATIONS = 100
PINK_TOL = 1e-6

METHODS = {
    "tunnel": "tunnel (pinik.track)",
    "global_nearest": "A: per-point global, nearest",
    "local_lm": "B: warm-started local (pinik LM)",
    "local_lm_clamped": "B′: warm-started local (pinik LM, clamped box)",
    "pink": "C: warm-started local (pink + daqp)",
}
BASELINES = ("global_nearest", "local_lm", "local_lm_clamped", "pink")
VERDICT_BASELINES = (
    "global_nearest",
    "local_lm",
    "pink",
)  # B′ is an extra, reported but not judged
MATERIAL = 0.01  # rad: also count the paths where the tunnel is worse by more than this
COLORS = {
    "tunnel": "#1f4e9c",
    "global_nearest": "#f2a65a",
    "local_lm": "#7fcf7f",
    "local_lm_clamped": "#b0b0b0",
    "pink": "#c9a0dc",
}


# --------------------------------------------------------------- helpers
def upright_targets(dataset, trajectory) -> list[pinik.Target]:
    return [
        pinik.Target.upright(p, axis=tuple(DOWN)) for p in dataset.in_base_frame(trajectory.points)
    ]


def evaluate(robot: pinik.Robot, targets, qs, elapsed: float, extra: dict | None = None) -> dict:
    """Statistics of a path of configurations, errors measured with Pinocchio."""
    qs = np.asarray(qs, dtype=float)
    errors = np.array([t.errors(robot, q) for t, q in zip(targets, qs, strict=True)])
    perr, tilt = errors[:, 0], errors[:, 1]
    reached = (perr <= REACH_POSITION) & (tilt <= REACH_TILT)
    steps = np.array([pin.difference(robot.model, qs[i], qs[i + 1]) for i in range(len(qs) - 1)])
    sizes = np.abs(steps).max(axis=1) if len(steps) else np.zeros(0)
    out = {
        "q": qs.tolist(),
        "reached": reached.tolist(),
        "position_errors": perr.tolist(),
        "tilts": tilt.tolist(),
        "step_sizes": sizes.tolist(),
        "points_reached": int(reached.sum()),
        "points": len(targets),
        "all_reached": bool(reached.all()),
        "max_step": float(sizes.max()) if sizes.size else 0.0,
        "mean_step": float(sizes.mean()) if sizes.size else 0.0,
        "max_tilt": float(tilt.max()),
        "max_position": float(perr.max()),
        "elapsed": float(elapsed),
    }
    if extra:
        out.update(extra)
    return out


def run_tunnel(robot, targets, seed):
    start = time.perf_counter()
    path = track(robot, targets, seed=seed)
    elapsed = time.perf_counter() - start
    rec = evaluate(
        robot,
        targets,
        path.q,
        elapsed,
        {
            "own_reached": path.reached.tolist(),
            "attempts": path.attempts.tolist(),
            "start_index": int(path.start_index),
            "stop_reason": path.stop_reason,
            "track_elapsed": float(path.elapsed),
        },
    )
    # the PathResult's own statistics should agree with the ones measured here
    rec["own_max_joint_step"] = float(path.max_joint_step)
    rec["own_error_gap"] = float(
        max(
            np.abs(path.position_errors - rec["position_errors"]).max(),
            np.abs(path.orientation_errors - rec["tilts"]).max(),
        )
    )
    if abs(rec["own_max_joint_step"] - rec["max_step"]) > 1e-9 or rec["own_error_gap"] > 1e-7:
        rec["inconsistent"] = True
    return rec, path.q[0].copy()


def run_global_nearest(robot, targets, seed):
    start = time.perf_counter()
    qs, own = [], []
    for i, target in enumerate(targets):
        res = pinik.solve(robot, target, all_solutions=True, max_solutions=24, seed=seed * 1000 + i)
        own.append(bool(res.reached))
        if i == 0 or not res.reached or not res.solutions:
            q = res.best.q
        else:
            q = min(
                (s.q for s in res.solutions),
                key=lambda c: float(np.abs(pin.difference(robot.model, qs[-1], c)).max()),
            )
        qs.append(np.asarray(q, dtype=float))
    return evaluate(robot, targets, qs, time.perf_counter() - start, {"own_reached": own})


def clamped_box(robot) -> np.ndarray:
    """The robot's joint box with wrapping only for continuous joints (bounded ones clamp)."""
    box = np.array(robot.chain.box, dtype=float)
    box[:, 2] = robot.continuous.astype(float)
    return np.ascontiguousarray(box)


def run_local_lm(robot, targets, q0, box=None):
    settings = resolve_settings(None)
    start = time.perf_counter()
    qs, own = [np.asarray(q0, dtype=float)], [None]
    for target in targets[1:]:
        prob = ChainProblem(robot, target, settings, box)
        runs = prob.local(robot.theta_from_q(qs[-1])[None], True)
        own.append(bool(runs.success[0]))
        qs.append(robot.q_from_theta(runs.x[0]))
    return evaluate(robot, targets, qs, time.perf_counter() - start, {"own_reached": own})


def pink_available():
    try:
        import daqp  # noqa: F401
        import pink
        from pink.tasks import FrameTask  # noqa: F401
    except ImportError as exc:
        return None, f"pink or daqp not importable ({exc})"
    return pink, None


def run_pink(robot, targets, q0):
    import pink
    from pink.exceptions import NoSolutionFound
    from pink.tasks import FrameTask

    model = robot.model
    limits = [pink.limits.ConfigurationLimit(model)]
    start = time.perf_counter()
    qs, iterations, qp_failures = [np.asarray(q0, dtype=float)], [], 0
    for target in targets[1:]:
        configuration = pink.Configuration(model, robot.data, qs[-1])
        task = FrameTask(robot.tip, position_cost=1.0, orientation_cost=1.0)
        it = 0
        for it in range(PINK_ITERATIONS + 1):
            M = robot.placement(configuration.q)
            perr, tilt = target.placement_errors(M)
            if (perr < PINK_TOL and tilt < PINK_TOL) or it == PINK_ITERATIONS:
                break
            R = M.rotation
            level = pin.Quaternion.FromTwoVectors(R[:, 2], DOWN).matrix()
            task.set_target(robot.base_placement * pin.SE3(level @ R, target.position_goal))
            try:
                v = pink.solve_ik(
                    configuration, [task], 1.0, solver="daqp", limits=limits, safety_break=False
                )
            except NoSolutionFound:
                qp_failures += 1
                break
            configuration.integrate_inplace(v, 1.0)
        iterations.append(it)
        qs.append(np.array(configuration.q, dtype=float))
    return evaluate(
        robot,
        targets,
        qs,
        time.perf_counter() - start,
        {"iterations": iterations, "qp_failures": qp_failures},
    )


def warm_up(robot, targets, with_pink: bool) -> None:
    """Load the compiled kernels (and pink's QP path) before anything is timed."""
    track(robot, targets[:3], seed=123)
    pinik.solve(robot, targets[0], all_solutions=True, max_solutions=24, seed=123)
    q0 = pinik.solve(robot, targets[0], seed=123).best.q
    run_local_lm(robot, targets[:3], q0)
    run_local_lm(robot, targets[:3], q0, clamped_box(robot))
    if with_pink:
        try:
            run_pink(robot, targets[:3], q0)
        except Exception:  # reported by the real run
            pass


# --------------------------------------------------------------- benchmark
def bench_arm(arm: str, sets: list[str], n_seeds: int, n_traj: int | None, use_pink: bool) -> dict:
    robot = pinik.load_robot(arm, tip=ARMS[arm])
    data = {s: load_dataset(s) for s in sets}
    first = data[sets[0]]
    warm_up(robot, upright_targets(first, first.trajectories[0]), use_pink)
    runs: list[dict] = []
    notes: list[str] = []
    pink_ok = use_pink
    for set_name in sets:
        ds = data[set_name]
        trajectories = ds.trajectories if n_traj is None else ds.trajectories[:n_traj]
        for traj in trajectories:
            targets = upright_targets(ds, traj)
            cache: dict[tuple, dict[str, dict]] = {}
            for seed in range(n_seeds):
                key = {
                    "arm": arm,
                    "set": set_name,
                    "trajectory": traj.name,
                    "kind": traj.kind,
                    "seed": seed,
                }
                rec, q0 = run_tunnel(robot, targets, seed)
                runs.append({**key, "method": "tunnel", **rec})
                runs.append(
                    {**key, "method": "global_nearest", **run_global_nearest(robot, targets, seed)}
                )
                start_key = tuple(np.round(q0, 12))
                if start_key not in cache:
                    local = {
                        "local_lm": run_local_lm(robot, targets, q0),
                        "local_lm_clamped": run_local_lm(robot, targets, q0, clamped_box(robot)),
                    }
                    if pink_ok:
                        try:
                            local["pink"] = run_pink(robot, targets, q0)
                        except Exception as exc:  # record it and carry on without pink on this arm
                            pink_ok = False
                            notes.append(
                                f"pink failed on {arm} ({set_name}/{traj.name}): "
                                f"{type(exc).__name__}: {exc}"
                            )
                    cache[start_key] = {m: {**r, "first_seed": seed} for m, r in local.items()}
                for method, rec in cache[start_key].items():
                    runs.append({**key, "method": method, **rec})
            done = [
                r
                for r in runs
                if r["trajectory"] == traj.name and r["set"] == set_name and r["method"] == "tunnel"
            ]
            print(
                f"  {arm} {set_name}/{traj.name}: tunnel max step "
                f"{max(r['max_step'] for r in done):.3f} rad, median "
                f"{np.median([r['elapsed'] for r in done]):.3f} s",
                file=sys.stderr,
            )
    odd = [r for r in runs if r.get("inconsistent")]
    if odd:
        notes.append(
            f"{len(odd)} tunnel runs whose PathResult statistics differ from Pinocchio's "
            f"measurement (largest error gap {max(r['own_error_gap'] for r in odd):.2e})"
        )
    claimed = [
        r
        for r in runs
        if r["method"] == "tunnel" and all(r["own_reached"]) and not r["all_reached"]
    ]
    if claimed:
        notes.append(
            f"{len(claimed)} tunnel runs report every point reached but miss 0.1 mm / 1e-3 rad"
        )
    if not pink_ok:
        # a method must have the same runs as the others to be compared: drop partial pink runs
        runs = [r for r in runs if r["method"] != "pink"]
    return {"arm": arm, "tip": robot.tip, "dof": robot.dof, "runs": runs, "notes": notes}


def summarize(runs: list[dict]) -> dict:
    if not runs:
        return {}
    return {
        "runs": len(runs),
        "paths_reached": sum(r["all_reached"] for r in runs),
        "points_reached": sum(r["points_reached"] for r in runs),
        "points": sum(r["points"] for r in runs),
        "max_step": max(r["max_step"] for r in runs),
        "median_max_step": float(np.median([r["max_step"] for r in runs])),
        "mean_step": float(np.mean([r["mean_step"] for r in runs])),
        "max_tilt": max(r["max_tilt"] for r in runs),
        "max_position": max(r["max_position"] for r in runs),
        "median_time": float(np.median([r["elapsed"] for r in runs])),
        "max_time": max(r["elapsed"] for r in runs),
    }


def compare(runs: list[dict], baseline: str) -> dict:
    """Runs (trajectory, seed) on which the tunnel's largest step exceeds the baseline's."""
    tunnel = {(r["set"], r["trajectory"], r["seed"]): r for r in runs if r["method"] == "tunnel"}
    other = {(r["set"], r["trajectory"], r["seed"]): r for r in runs if r["method"] == baseline}
    worse, worse_valid, material, valid, excess, cases = 0, 0, 0, 0, 0.0, []
    for k, t in tunnel.items():
        b = other.get(k)
        if b is None:
            continue
        valid += b["all_reached"]
        if t["max_step"] > b["max_step"] + WORSE_SLACK:
            worse += 1
            if b["all_reached"]:
                worse_valid += 1
                excess = max(excess, t["max_step"] - b["max_step"])
                material += t["max_step"] - b["max_step"] > MATERIAL
                cases.append(
                    {
                        "set": k[0],
                        "trajectory": k[1],
                        "seed": k[2],
                        "tunnel": t["max_step"],
                        "baseline": b["max_step"],
                    }
                )
    return {
        "paths": len(other),
        "baseline_reached": valid,
        "worse": worse,
        "worse_where_baseline_reached": worse_valid,
        "worse_by_more_than_material": material,
        "largest_excess": excess,
        "cases": cases,
    }


def checks(arm: dict) -> dict:
    runs = arm["runs"]
    t = [r for r in runs if r["method"] == "tunnel"]
    s = summarize(t)
    out = {
        "reached": {
            "ok": s["points_reached"] == s["points"],
            "points": s["points"],
            "points_reached": s["points_reached"],
            "paths": s["runs"],
            "paths_reached": s["paths_reached"],
            "max_position": s["max_position"],
            "max_tilt": s["max_tilt"],
        },
        "step_any": {"ok": s["max_step"] <= MAX_STEP_ANY, "value": s["max_step"]},
        "step_median": {
            "ok": s["median_max_step"] <= MAX_STEP_MEDIAN,
            "value": s["median_max_step"],
        },
        "time": {
            "ok": s["median_time"] <= MAX_TIME_MEDIAN,
            "value": s["median_time"],
            "max": s["max_time"],
        },
        "versus": {},
    }
    for b in BASELINES:
        if any(r["method"] == b for r in runs):
            out["versus"][b] = compare(runs, b)
    out["versus_ok"] = all(
        v["worse_where_baseline_reached"] == 0
        for b, v in out["versus"].items()
        if b in VERDICT_BASELINES
    )
    # the table's statistic: largest and median-path max step of each method over all its runs
    out["aggregate"] = {}
    for b in BASELINES:
        rb = [r for r in runs if r["method"] == b]
        if rb:
            sb = summarize(rb)
            out["aggregate"][b] = {
                "max_step": sb["max_step"],
                "median_max_step": sb["median_max_step"],
                "ok": s["max_step"] <= sb["max_step"] + WORSE_SLACK
                and s["median_max_step"] <= sb["median_max_step"] + WORSE_SLACK,
            }
    out["aggregate_ok"] = all(
        v["ok"] for b, v in out["aggregate"].items() if b in VERDICT_BASELINES
    )
    return out


# --------------------------------------------------------------- report
def _f(x: float, digits: int = 3) -> str:
    if x == 0:
        return "0"
    if abs(x) < 10 ** (-digits) or abs(x) >= 1e4:
        return f"{x:.2e}"
    return f"{x:.{digits}f}"


def arm_table(arm: dict) -> list[str]:
    lines = [
        "| method | paths fully reached | points reached | max joint step [rad] "
        "| median-path max step [rad] | mean joint step [rad] | max tilt [rad] "
        "| max position residual [mm] | median time per path [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for method, label in METHODS.items():
        s = summarize([r for r in arm["runs"] if r["method"] == method])
        if not s:
            continue
        lines.append(
            f"| {label} | {s['paths_reached']} / {s['runs']} | "
            f"{100 * s['points_reached'] / s['points']:.1f} % "
            f"| {_f(s['max_step'])} | {_f(s['median_max_step'])} | {_f(s['mean_step'])} "
            f"| {_f(s['max_tilt'], 4)} | {_f(1e3 * s['max_position'], 4)} | "
            f"{_f(s['median_time'], 4)} |"
        )
    return lines


def trajectory_table(arm: dict) -> list[str]:
    runs = arm["runs"]
    present = [b for b in BASELINES if any(r["method"] == b for r in runs)]
    short = {"global_nearest": "A", "local_lm": "B", "local_lm_clamped": "B′", "pink": "C"}
    head = (
        "| set | trajectory | kind | runs fully reached | max step over seeds [rad] "
        "| median max step [rad] | mean step [rad] | max tilt [rad] | max position [mm] "
        "| boxes per point | median time [s] |"
    )
    sep = "|---|---|---|---|---|---|---|---|---|---|---|"
    for b in present:
        head += f" {short[b]} max step [rad] |"
        sep += "---|"
    lines = [head, sep]
    keys = []
    for r in runs:
        if r["method"] == "tunnel" and (r["set"], r["trajectory"]) not in keys:
            keys.append((r["set"], r["trajectory"]))
    for set_name, name in keys:
        mine = [r for r in runs if r["set"] == set_name and r["trajectory"] == name]
        t = [r for r in mine if r["method"] == "tunnel"]
        s = summarize(t)
        boxes = float(np.mean([np.mean(r["attempts"][1:]) for r in t]))
        line = (
            f"| {set_name} | {name} | {t[0]['kind']} | {s['paths_reached']} / {s['runs']} | "
            f"{_f(s['max_step'])} "
            f"| {_f(s['median_max_step'])} | {_f(s['mean_step'])} | {_f(s['max_tilt'], 4)} "
            f"| {_f(1e3 * s['max_position'], 4)} | {boxes:.2f} | {_f(s['median_time'], 4)} |"
        )
        for b in present:
            rb = [r for r in mine if r["method"] == b]
            miss = sum(not r["all_reached"] for r in rb)
            line += (
                f" {_f(max(r['max_step'] for r in rb))}"
                + (f" ({miss} missed)" if miss else "")
                + " |"
            )
        lines.append(line)
    return lines


def verdict(ok: bool) -> str:
    return "**PASS**" if ok else "**FAIL**"


def check_lines(arm: dict, c: dict) -> list[str]:
    r = c["reached"]
    lines = [
        f"- every point reached within 0.1 mm / 1e-3 rad tilt: {verdict(r['ok'])} "
        f"({r['points_reached']} / {r['points']} points, {r['paths_reached']} / {r['paths']} "
        f"paths; max position residual {1e3 * r['max_position']:.2e} mm, "
        f"max tilt {r['max_tilt']:.2e} rad)",
        f"- max joint step ≤ {MAX_STEP_ANY} rad on every path: {verdict(c['step_any']['ok'])} "
        f"(largest {c['step_any']['value']:.3f} rad)",
        f"- max joint step ≤ {MAX_STEP_MEDIAN} rad on the median path: "
        f"{verdict(c['step_median']['ok'])} (median over runs {c['step_median']['value']:.3f} rad)",
    ]
    parts = []
    for b, v in c["versus"].items():
        part = (
            f"{METHODS[b].split(':')[0]}: worse on {v['worse_where_baseline_reached']} of "
            f"{v['baseline_reached']} paths the baseline fully reached"
        )
        if v["worse_where_baseline_reached"]:
            part += (
                f" (by up to {v['largest_excess']:.4f} rad; by more than {MATERIAL} rad on "
                f"{v['worse_by_more_than_material']})"
            )
        part += f"; {v['worse']} of {v['paths']} counting its incomplete paths"
        if b not in VERDICT_BASELINES:
            part += " [extra, not in the verdict]"
        parts.append(part)
    agg = "; ".join(
        f"{METHODS[b].split(':')[0]} {v['max_step']:.3f} / {v['median_max_step']:.3f}"
        for b, v in c["aggregate"].items()
    )
    lines.append(
        f"- tunnel no worse than A, B and C on max joint step over all runs and on the median "
        f"path: {verdict(c['aggregate_ok'])} (tunnel {c['step_any']['value']:.3f} / "
        f"{c['step_median']['value']:.3f}; {agg})"
    )
    lines.append(
        "- stricter, path by path: tunnel max joint step no worse than A's, B's or C's "
        "on the same path "
        f"(slack {WORSE_SLACK:g} rad; a baseline path that misses points does not count): "
        f"{verdict(c['versus_ok'])} — " + "; ".join(parts)
    )
    lines.append(
        f"- median time ≤ {MAX_TIME_MEDIAN} s per 20-point path: {verdict(c['time']['ok'])} "
        f"(median {c['time']['value']:.3f} s, slowest {c['time']['max']:.3f} s)"
    )
    return lines


def worse_cases(arm: dict, c: dict) -> list[str]:
    lines = []
    for b, v in c["versus"].items():
        if not v["cases"]:
            continue
        cases = sorted(v["cases"], key=lambda k: k["baseline"] - k["tunnel"])[:8]
        lines.append(
            f"  - {METHODS[b]}: "
            + ", ".join(
                f"{k['set']}/{k['trajectory']} seed {k['seed']} ({k['tunnel']:.4f} vs "
                f"{k['baseline']:.4f})"
                for k in cases
            )
            + (" …" if len(v["cases"]) > 8 else "")
        )
    return lines


def markdown(result: dict, md_dir: Path = Path("docs")) -> str:
    meta = result["meta"]
    per_set = meta["trajectories_per_set"]
    which = "all trajectories" if per_set is None else f"the first {per_set} trajectories"
    lines = [
        "# Adaptive tunneling benchmark",
        "",
        f"Produced by `{meta['command']}` ({meta['date']}; Python {meta['python']}, Pinocchio "
        f"{meta['pinocchio']}, pink {meta['pink']}; {meta['cpu']}, {meta['cpus']} CPUs; whole run "
        f"{meta['total_seconds']:.0f} s).",
        "",
        f"Data sets {', '.join(meta['sets'])} ({which}, 20 points each, upright object: tool z "
        f"axis down, rotation about the vertical free), seeds 0..{meta['seeds'] - 1}. A point is "
        "reached within 0.1 mm and 1e-3 rad tilt (measured with Pinocchio for every method). "
        "Joint step of a path: max over steps of max_j |Δθ_j| (`pin.difference`). Times: tunnel "
        "and A include the first point's global solve; B, B′ and C start from the tunnel's first "
        "configuration and are timed over the 19 further points. B, B′ and C are deterministic "
        "and run once per distinct start.",
        "",
        'Methods: **tunnel** = `pinik.track(robot, targets, seed=s)` (default "precise" preset); '
        "**A** = every point solved globally (`pinik.solve`, all solutions, ≤ 24), the solution "
        "nearest (L∞) to the previous one; **B** = one Levenberg-Marquardt search per point from "
        "the previous configuration (`ChainProblem(...).local`, default box: joints spanning a "
        "full turn wrap into one turn); **B′** = B with bounded joints clamped at their limits "
        "instead of wrapped (added to show how much of B's steps are 2π wraps); **C** = pink 4 + "
        "daqp, FrameTask re-aligned at every iteration so only the tilt is constrained, "
        "configuration limits, dt = 1, ≤ 100 iterations.",
        "iterations.",
        "",
    ]
    for arm in result["arms"]:
        lines += [f"## {arm['arm']} ({arm['tip']}, {arm['dof']} DoF)", ""]
        lines += arm_table(arm)
        lines += [
            "",
            "Tunnel per trajectory (and the largest step of each baseline over its runs):",
            "",
        ]
        lines += trajectory_table(arm)
        if arm["notes"]:
            lines += [""] + [f"- note: {n}" for n in arm["notes"]]
        lines.append("")
    lines += ["## Checks", ""]
    for arm in result["arms"]:
        c = arm["checks"]
        lines += [f"### {arm['arm']}", ""]
        lines += check_lines(arm, c)
        cases = worse_cases(arm, c)
        if cases:
            lines += [
                "- paths where the tunnel's largest step exceeds a baseline that reached every "
                "point (tunnel vs baseline, rad; largest gaps first):"
            ] + cases
        lines.append("")
    t_all = [r for arm in result["arms"] for r in arm["runs"] if r["method"] == "tunnel"]
    if t_all:
        peak = max(r["max_step"] for r in t_all)
        med = float(np.median([r["elapsed"] for r in t_all]))
        worst = max(r["elapsed"] for r in t_all)
        lines += [
            "### Against the paper",
            "",
            "- peak joint speed: paper about 0.5 rad per step (single outliers 1.5–3 rad) at a "
            f"20 mm tolerance; here at most {peak:.3f} rad per step over all {len(t_all)} tunnel "
            "runs, with every point within 0.1 mm / 1e-3 rad (the solver's own tolerance is "
            "1e-6 m / 1e-6 rad).",
            f"- time: paper 45–90 s per 20-point path (C/C++, Core2 Duo); here median {med:.3f} s, "
            f"slowest {worst:.3f} s per path (pure Python on Pinocchio + numba), "
            f"{45 / med:.0f}–{90 / med:.0f}× faster at the median.",
            "",
        ]
    if result.get("plots"):
        lines += [
            "## Plots",
            "",
            "Per arm and data set: `*_speed.png` (like Fig. 8: the step size max_j |Δθ_j| along "
            "each trajectory, tunnel seed 0 dark, other seeds thin, baselines lighter; log scale) "
            "and `*_stats.png` (like Fig. 7: mean and max joint step, max tilt in degrees and max "
            "position residual per trajectory, over all seeds).",
            "",
        ]
        lines += [
            f"- [{Path(p).name}]({Path(os.path.relpath(p, md_dir)).as_posix()})"
            for p in result["plots"]
        ]
        lines.append("")
    elif result.get("plots_note"):
        lines += ["## Plots", "", result["plots_note"], ""]
    return "\n".join(lines)


# --------------------------------------------------------------- plots
def plot_all(result: dict, folder: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for arm in result["arms"]:
        runs = arm["runs"]
        for set_name in result["meta"]["sets"]:
            mine = [r for r in runs if r["set"] == set_name]
            if not mine:
                continue
            names = []
            for r in mine:
                if r["trajectory"] not in names:
                    names.append(r["trajectory"])
            methods = [m for m in METHODS if any(r["method"] == m for r in mine)]
            # Fig. 8: step sizes along each path
            ncols = 3
            nrows = math.ceil(len(names) / ncols)
            fig, axes = plt.subplots(
                nrows,
                ncols,
                figsize=(10, 2.3 * nrows + 0.6),
                sharex=True,
                sharey=True,
                squeeze=False,
            )
            for ax, name in zip(axes.flat, names, strict=False):
                for method in reversed(methods):
                    rs = sorted(
                        (r for r in mine if r["trajectory"] == name and r["method"] == method),
                        key=lambda r: r["seed"],
                    )
                    x = np.arange(1, len(rs[0]["step_sizes"]) + 1)
                    if method == "tunnel":
                        for r in rs[1:]:
                            ax.plot(
                                x,
                                np.maximum(r["step_sizes"], 1e-4),
                                color=COLORS[method],
                                lw=0.6,
                                alpha=0.35,
                            )
                        ax.plot(
                            x,
                            np.maximum(rs[0]["step_sizes"], 1e-4),
                            color=COLORS[method],
                            lw=1.8,
                            label=METHODS[method].split(" (")[0],
                        )
                    else:
                        ax.plot(
                            x,
                            np.maximum(rs[0]["step_sizes"], 1e-4),
                            color=COLORS[method],
                            lw=1.1,
                            label=METHODS[method].split(":")[0],
                        )
                ax.axhline(MAX_STEP_ANY, color="#cc3333", lw=0.7, ls="--")
                ax.set_yscale("log")
                ax.set_title(name, fontsize=9)
                ax.tick_params(labelsize=7)
                ax.grid(alpha=0.3, lw=0.5)
            for ax in axes.flat[len(names) :]:
                ax.axis("off")
            for k, ax in enumerate(axes.flat[: len(names)]):
                if k + ncols >= len(names):  # nothing below it: label its x axis
                    ax.xaxis.set_tick_params(labelbottom=True)
                    ax.set_xlabel("step (point i−1 → i)", fontsize=8)
            for ax in axes[:, 0]:
                ax.set_ylabel("max |Δθ_j| [rad]", fontsize=8)
            handles, labels = axes.flat[0].get_legend_handles_labels()
            order = np.argsort(
                [
                    list(METHODS).index(next(m for m in METHODS if METHODS[m].startswith(lab)))
                    for lab in labels
                ]
            )
            top = 1 - 0.55 / fig.get_figheight()
            fig.legend(
                [handles[i] for i in order],
                [labels[i] for i in order],
                loc="upper center",
                bbox_to_anchor=(0.5, 1 - 0.25 / fig.get_figheight()),
                ncol=len(labels),
                fontsize=8,
                frameon=False,
            )
            fig.suptitle(
                f"{arm['arm']}, data set {set_name}: joint step along the paths "
                f"(dashed: {MAX_STEP_ANY} rad)",
                fontsize=10,
                y=0.995,
            )
            fig.tight_layout(rect=(0, 0, 1, top))
            path = folder / f"{arm['arm']}_{set_name}_speed.png"
            fig.savefig(path, dpi=90)
            plt.close(fig)
            written.append(str(path))

            # Fig. 7: statistics per trajectory (tunnel over all seeds)
            t = {
                n: [r for r in mine if r["trajectory"] == n and r["method"] == "tunnel"]
                for n in names
            }
            x = np.arange(len(names))
            fig, axes = plt.subplots(3, 1, figsize=(9, 6.4), sharex=True)
            mean_step = [np.mean([r["mean_step"] for r in t[n]]) for n in names]
            max_step = [max(r["max_step"] for r in t[n]) for n in names]
            axes[0].bar(x - 0.2, mean_step, 0.4, color="#1f77b4", label="mean")
            axes[0].bar(x + 0.2, max_step, 0.4, color="#ff7f0e", label="max")
            for method in methods:
                if method == "tunnel":
                    continue
                ys = [
                    max(
                        r["max_step"]
                        for r in mine
                        if r["trajectory"] == n and r["method"] == method
                    )
                    for n in names
                ]
                axes[0].scatter(
                    x + 0.2,
                    ys,
                    s=14,
                    color=COLORS[method],
                    edgecolor="#555555",
                    lw=0.4,
                    zorder=3,
                    label=f"max, {METHODS[method].split(':')[0]}",
                )
            axes[0].set_yscale("log")
            axes[0].set_ylabel("joint step [rad]", fontsize=8)
            axes[0].axhline(MAX_STEP_ANY, color="#cc3333", lw=0.7, ls="--")
            axes[0].legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.0, 1.0))
            tilt_mean = [np.degrees(np.mean([np.mean(r["tilts"]) for r in t[n]])) for n in names]
            tilt_max = [np.degrees(max(r["max_tilt"] for r in t[n])) for n in names]
            axes[1].bar(x - 0.2, np.maximum(tilt_mean, 1e-12), 0.4, color="#1f77b4", label="mean")
            axes[1].bar(x + 0.2, np.maximum(tilt_max, 1e-12), 0.4, color="#ff7f0e", label="max")
            axes[1].axhline(np.degrees(REACH_TILT), color="#cc3333", lw=0.7, ls="--")
            axes[1].set_yscale("log")
            axes[1].set_ylabel("tilt [deg]", fontsize=8)
            axes[1].legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.0, 1.0))
            pos_mean = [1e3 * np.mean([np.mean(r["position_errors"]) for r in t[n]]) for n in names]
            pos_max = [1e3 * max(r["max_position"] for r in t[n]) for n in names]
            axes[2].bar(x - 0.2, np.maximum(pos_mean, 1e-12), 0.4, color="#1f77b4", label="mean")
            axes[2].bar(x + 0.2, np.maximum(pos_max, 1e-12), 0.4, color="#ff7f0e", label="max")
            axes[2].axhline(1e3 * REACH_POSITION, color="#cc3333", lw=0.7, ls="--")
            axes[2].set_yscale("log")
            axes[2].set_ylabel("position residual [mm]", fontsize=8)
            axes[2].legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.0, 1.0))
            axes[2].set_xticks(x)
            axes[2].set_xticklabels(names, rotation=25, ha="right", fontsize=7)
            for ax in axes:
                ax.tick_params(axis="y", labelsize=7)
                ax.grid(alpha=0.3, lw=0.5, axis="y")
            fig.suptitle(
                f"{arm['arm']}, data set {set_name}: tunnel over {result['meta']['seeds']} seeds "
                "(dashed: targets 0.25 rad, 1e-3 rad, 0.1 mm)",
                fontsize=10,
            )
            fig.tight_layout()
            path = folder / f"{arm['arm']}_{set_name}_stats.png"
            fig.savefig(path, dpi=90)
            plt.close(fig)
            written.append(str(path))
    return written


# --------------------------------------------------------------- main
def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", nargs="+", choices=list(ARMS), default=list(ARMS))
    parser.add_argument("--sets", nargs="+", choices=list(SETS), default=list(SETS))
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 per path (default 5)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument(
        "--no-pink", action="store_true", help="skip baseline C even if pink is installed"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="smoke run: 1 seed, 2 trajectories per set; writes to out/*_quick*",
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="JSON (default out/bench_paths.json)"
    )
    parser.add_argument(
        "--md", type=Path, default=None, help="Markdown (default docs/bench_paths.md)"
    )
    parser.add_argument(
        "--plots-dir", type=Path, default=None, help="PNG folder (default docs/paths)"
    )
    args = parser.parse_args(argv)
    command = "python scripts/bench_paths.py " + " ".join(sys.argv[1:] if argv is None else argv)
    n_seeds = 1 if args.quick else args.seeds
    n_traj = 2 if args.quick else None
    if n_seeds < 1:
        parser.error("--seeds must be at least 1")
    suffix = "_quick" if args.quick else ""
    out = args.out or Path(f"out/bench_paths{suffix}.json")
    md = args.md or (
        Path("out/bench_paths_quick.md") if args.quick else Path("docs/bench_paths.md")
    )
    plots_dir = args.plots_dir or (Path("out/paths_quick") if args.quick else Path("docs/paths"))

    pink, why = (None, "disabled by --no-pink") if args.no_pink else pink_available()
    if pink is None:
        print(f"baseline C skipped: {why}", file=sys.stderr)
    began = time.perf_counter()
    arms = []
    for arm in args.arms:
        print(f"{arm} ...", file=sys.stderr)
        result = bench_arm(arm, args.sets, n_seeds, n_traj, pink is not None)
        result["checks"] = checks(result)
        result["summary"] = {
            m: summarize([r for r in result["runs"] if r["method"] == m]) for m in METHODS
        }
        arms.append(result)
    total = time.perf_counter() - began
    result = {
        "meta": {
            "command": command.strip(),
            "date": time.strftime("%Y-%m-%d"),
            "python": platform.python_version(),
            "machine": platform.machine(),
            "cpu": _cpu(),
            "cpus": os.cpu_count(),
            "pinocchio": pin.__version__,
            "pink": getattr(pink, "__version__", "not used")
            if pink is not None
            else f"not used ({why})",
            "sets": args.sets,
            "seeds": n_seeds,
            "trajectories_per_set": n_traj,
            "reach": {"position": REACH_POSITION, "tilt": REACH_TILT},
            "targets": {
                "max_step_any": MAX_STEP_ANY,
                "max_step_median": MAX_STEP_MEDIAN,
                "median_time": MAX_TIME_MEDIAN,
            },
            "total_seconds": total,
        },
        "arms": arms,
    }
    if not args.no_plots:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            result["plots_note"] = "Plots skipped: matplotlib is not installed."
            print(result["plots_note"], file=sys.stderr)
        else:
            result["plots"] = plot_all(result, plots_dir)
    result["meta"]["total_seconds"] = time.perf_counter() - began
    text = markdown(result, md.parent)
    print(text)
    md.parent.mkdir(parents=True, exist_ok=True)
    md.write_text(text + "\n", encoding="utf-8")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1), encoding="utf-8")
    print(
        f"wrote {md}, {out}"
        + (
            f" and {len(result.get('plots', []))} plots in {plots_dir}"
            if result.get("plots")
            else ""
        ),
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
