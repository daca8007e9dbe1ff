"""Benchmark grasps: the virtual shut grasp (``pinik.grasp``) against whole-hand baselines.

Hands: the shipped ``human_hand`` (20 joints) and ``paper_hand`` (16 joints, the
paper's hand) and example-robot-data's ``allegro_right_hand`` (thumb
``link_15.0_tip``, 3 fingers, 16 joints, mesh collision geometry).

Goal sets, the same for every method and deterministic from ``--seed``:

* **reachable**: the fingertips of random hand postures,
  ``q = lower + U(0.05, 0.7)·(upper − lower)`` kept only if clearly collision-free
  (``HandCollisions.check(q).min_distance >= 0``), at random wrist placements
  (rotation ``pin.exp3`` of a standard normal vector, translation N(0, 0.2 m));
* **objects**: cylinders (radius 15, 20, 25, 30, 35 mm, length 150 mm) and boxes
  (square cross-section 30, 40, 50, 60 mm, height 140 mm), each at a few random
  placements (random yaw, random tilt ≤ 0.3 rad, position U(±0.2 m)) and two
  ``side`` directions (+y and −x of the object frame); goals from
  ``pinik.grasp_goals`` (pads just touching). The placements are the same for
  every hand. An object whose goals cannot be made for a hand is skipped and
  listed.

Methods, same run, same goals:

* **virtual shut grasp**: ``pinik.grasp(hand, thumb, fingers, obj=obj_or_None, seed=s)``;
* **G, global over all joints + wrist**: one MLSL search (``pinik.hands.grasp.search_whole_hand``,
  first solution, ``--global-time`` s) over x = [hand q, wrist position, wrist
  rotation vector]: joint limits, wrist position within ±0.25 m of the goals'
  centroid, rotation vector in [−π, π]³ (not periodic); objective = sum of the
  fingertip distances; local search = pinik's own polish
  (``pinik.hands.grasp.Grasper.polish``, Levenberg-Marquardt on all fingertips with
  collision residuals) from each start; a local search succeeds when every tip
  is within 1e-4 m;
* **L, local from a neutral hand, pinik LM**: the same polish from the neutral hand
  (``hand.neutral()``) with the wrist placed so that the neutral fingertips'
  centroid lands on the goals' centroid and the neutral thumb → finger-centroid
  vector points along the goals' one; up to 5 restarts turning the wrist about
  that vector by a random angle, stopping at the first collision-free answer on
  the goals;
* **P, local from a neutral hand, pink + daqp** (if both import): the hand with a
  free-flyer root, one ``FrameTask`` per tip (position cost 1, orientation cost
  0), ``solve_ik(..., solver="daqp")`` with configuration limits, dt = 1, up to
  200 iterations or every tip within 1e-6 m, from L's first start, no restarts.

Every answer is measured here, the same way for every method: fingertip errors
from ``hand.fingertips(q, wrist)``; *reached* = every tip within 1e-4 m;
*collision-free* = no pair (finger–finger, finger–palm, hand–object) overlapping
by more than 1 mm (``pinik.collision.hand.HandCollisions``); *success* = reached,
collision-free and within the joint limits. For object grasps also: *thumb
opposes* (the object's axis point nearest the fingers' centroid projects between
the thumb tip and the fingers' centroid, 0 < t < 1) and *palm near* (the hand's
root origin within 12 cm of the object's centre).

Writes Markdown (stdout and docs/bench_hands.md, with the command line at the
top) and JSON of every answer (out/bench_hands.json).

Usage:
    python scripts/bench_hands.py              # the full benchmark (about 10 minutes)
    python scripts/bench_hands.py --quick      # 10 reachable, 2 sizes per kind (out/*_quick*)
    python scripts/bench_hands.py --hands human_hand --reachable 30 --global-time 1 --no-pink
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import pinocchio as pin

import pinik
from pinik.collision.hand import HandCollisions
from pinik.core.resources import models_dir
from pinik.core.stream import Stream
from pinik.hands.grasp import Grasper, search_whole_hand

HANDS = {
    "human_hand": ("human_hand", {}),
    "paper_hand": ("paper_hand", {}),
    "allegro_right_hand": ("allegro_right_hand", {"thumb": "link_15.0_tip"}),
}
TOL = 1e-4  # m: a tip is on its goal
CYLINDER_RADII = (0.015, 0.020, 0.025, 0.030, 0.035)
CYLINDER_LENGTH = 0.150
BOX_SIDES = (0.030, 0.040, 0.050, 0.060)
BOX_HEIGHT = 0.140
SIDES = ((0.0, 1.0, 0.0), (-1.0, 0.0, 0.0))
MAX_TILT = 0.3  # rad
OBJECT_SPREAD = 0.2  # m: object centres uniform in ±this
WRIST_SPREAD = 0.25  # m: G's box around the goals' centroid
PALM_NEAR = 0.12  # m
L_RESTARTS = 5
PINK_ITERATIONS = 200
PINK_TOL = 1e-6  # m
PINK_DAMPING = 1e-9  # tiny Levenberg regularisation: the 6 + nq DoF outnumber 3·tips
# targets of the issue
T_MEDIAN_ERROR = 1e-4  # m, reachable goals, median over grasps of the largest tip error
T_MAX_ERROR = 1e-3  # m, reachable goals, largest tip error of all grasps
T_MEDIAN_TIME = 0.2  # s per grasp

METHODS = {
    "virtual": "virtual shut grasp (pinik.grasp)",
    "virtual_seeds": "virtual shut grasp, other seeds (robustness)",
    "global": "G: global over all joints + wrist (MLSL + pinik polish)",
    "local_lm": "L: local from neutral hand (pinik polish, ≤ 5 restarts)",
    "pink": "P: local from neutral hand (pink + daqp)",
}
BASELINES = ("global", "local_lm", "pink")
SETS = ("reachable", "objects")


# --------------------------------------------------------------- goals
def hand_seed(seed: int, name: str, part: int) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(name.encode()), part])


def reachable_goals(hand: pinik.Hand, checker: HandCollisions, n: int, rng) -> list[dict]:
    """Fingertips of random clearly collision-free postures at random wrist placements."""
    out = []
    while len(out) < n:
        q = hand.lower + rng.uniform(0.05, 0.7, size=hand.nq) * (hand.upper - hand.lower)
        if checker.check(q).min_distance < 0:
            continue
        wrist = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.2, size=3))
        tips = hand.fingertips(q, wrist)
        out.append(
            {
                "set": "reachable",
                "name": f"posture {len(out)}",
                "goals": tips,
                "obj": None,
                "q_true": q,
                "wrist_true": wrist,
            }
        )
    return out


def object_specs(per_kind: int | None, placements: int, seed: int) -> list[dict]:
    """The objects and their placements (the same for every hand)."""
    rng = np.random.default_rng([seed, 77])
    kinds = [("cylinder", r) for r in CYLINDER_RADII] + [("box", s) for s in BOX_SIDES]
    if per_kind is not None:  # --quick: the first sizes of each kind
        kinds = [k for k in kinds if k[0] == "cylinder"][:per_kind] + [
            k for k in kinds if k[0] == "box"
        ][:per_kind]
    specs = []
    for kind, size in kinds:
        for p in range(placements):
            yaw = rng.uniform(-np.pi, np.pi)
            tilt_dir = rng.uniform(-np.pi, np.pi)
            tilt = rng.uniform(0.0, MAX_TILT)
            axis = np.array([np.cos(tilt_dir), np.sin(tilt_dir), 0.0])
            R = pin.exp3(axis * tilt) @ pin.exp3(np.array([0.0, 0.0, yaw]))
            M = pin.SE3(R, rng.uniform(-OBJECT_SPREAD, OBJECT_SPREAD, size=3))
            if kind == "cylinder":
                obj = pinik.Cylinder(M, size, CYLINDER_LENGTH)
                label = f"cylinder r={size * 1e3:.0f} mm"
            else:
                obj = pinik.Box(M, (size, size, BOX_HEIGHT))
                label = f"box {size * 1e3:.0f} mm"
            specs.append(
                {
                    "kind": kind,
                    "size": size,
                    "label": label,
                    "placement": p,
                    "obj": obj,
                    "tilt": tilt,
                    "yaw": yaw,
                }
            )
    return specs


def object_goals(hand: pinik.Hand, specs: list[dict]) -> tuple[list[dict], list[str]]:
    out, skipped = [], []
    for spec in specs:
        try:
            made = [pinik.grasp_goals(spec["obj"], hand, side=side) for side in SIDES]
        except pinik.PinikError as exc:
            note = f"{spec['label']}: {exc}"
            if note not in skipped:
                skipped.append(note)
            continue
        for side, (thumb, fingers) in zip(SIDES, made, strict=True):
            out.append(
                {
                    "set": "objects",
                    "name": f"{spec['label']} #{spec['placement']} side {side}",
                    "kind": spec["kind"],
                    "size": spec["size"],
                    "obj": spec["obj"],
                    "goals": np.vstack([thumb, fingers]),
                }
            )
    return out, skipped


# --------------------------------------------------------------- methods
def run_virtual(hand, goals, obj, seed, args):
    g = pinik.grasp(hand, goals[0], goals[1:], obj=obj, seed=seed)
    return (
        g.q,
        g.wrist,
        {
            "own_reached": g.reached,
            "own_collision_free": g.collision_free,
            "own_max_error": g.max_error,
            "own_elapsed": g.elapsed,
        },
    )


def run_global(hand, goals, obj, seed, args):
    grasper = Grasper(hand, goals, obj, TOL, Stream(seed), None)
    found = search_whole_hand(
        grasper,
        seed=seed,
        time_limit=args.global_time,
        collision_free=False,
        spread=WRIST_SPREAD,
    )
    return (
        found.q,
        found.wrist,
        {
            "rounds": found.search.rounds,
            "local_searches": found.search.local_searches,
            "polishes": found.polishes,
            "stop_reason": found.search.stop_reason,
        },
    )


def neutral_start(
    hand: pinik.Hand, goals: np.ndarray
) -> tuple[np.ndarray, pin.SE3, np.ndarray, np.ndarray]:
    """Neutral hand; wrist placed so its tips' centroid and thumb → fingers line match the goals."""
    q0 = hand.neutral()
    tips = hand.fingertips(q0)
    v_hand = tips[1:].mean(axis=0) - tips[0]
    v_goal = goals[1:].mean(axis=0) - goals[0]
    R = pin.Quaternion.FromTwoVectors(v_hand, v_goal).matrix()
    c_hand = tips.mean(axis=0)
    c_goal = goals.mean(axis=0)
    return q0, pin.SE3(R, c_goal - R @ c_hand), c_hand, v_goal / max(np.linalg.norm(v_goal), 1e-12)


def run_local_lm(hand, goals, obj, seed, args, checker, shape):
    q0, W0, c_hand, axis = neutral_start(hand, goals)
    grasper = Grasper(hand, goals, obj, TOL, Stream(seed), None)
    rng = np.random.default_rng(seed)
    best, tries = None, 0
    for k in range(1 + L_RESTARTS):
        if k == 0:
            W = W0
        else:
            R = pin.exp3(axis * rng.uniform(-np.pi, np.pi)) @ W0.rotation
            W = pin.SE3(R, goals.mean(axis=0) - R @ c_hand)
        q, wrist = grasper.polish(q0, W)
        tries += 1
        errors = np.linalg.norm(hand.fingertips(q, wrist) - goals, axis=1)
        free = collision_report(checker, q, wrist, obj, shape).free
        key = (not free, bool(errors.max() > TOL), float(errors.sum()))
        if best is None or key < best[0]:
            best = (key, q, wrist)
        if key[:2] == (False, False):
            break
    return best[1], best[2], {"starts": tries}


def pink_available():
    try:
        import daqp  # noqa: F401
        import pink
        from pink.tasks import FrameTask  # noqa: F401
    except ImportError as exc:
        return None, f"pink or daqp not importable ({exc})"
    return pink, None


class PinkHand:
    """The hand with a free-flyer root for pink, and the map between its q and (hand q, wrist)."""

    def __init__(self, hand: pinik.Hand) -> None:
        import pink

        src = hand.source
        path = src.path if src is not None and src.path else str(models_dir() / f"{hand.name}.urdf")
        self.model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        self.idx = np.array(
            [
                self.model.joints[self.model.getJointId(hand.model.names[j])].idx_q
                for j in range(1, hand.model.njoints)
            ]
        )
        if self.model.nq != hand.nq + 7 or len(set(self.idx)) != hand.nq:
            raise RuntimeError(f"free-flyer model of {hand.name} does not match the hand model")
        # the free-flyer's own limits are ±inf or ±1 (quaternion): keep only the hand joints' limits
        self.limits = [pink.limits.ConfigurationLimit(self.model)]
        self.tips = hand.tips
        self.hand = hand

    def to_ff(self, q: np.ndarray, wrist: pin.SE3) -> np.ndarray:
        out = pin.neutral(self.model)
        out[:7] = pin.SE3ToXYZQUAT(wrist)
        out[self.idx] = q
        return out

    def from_ff(self, x: np.ndarray) -> tuple[np.ndarray, pin.SE3]:
        return np.array(x[self.idx], dtype=float), pin.XYZQUATToSE3(np.array(x[:7]))


def run_pink(hand, goals, obj, seed, args, ph: PinkHand):
    import pink
    from pink.tasks import FrameTask

    q0, W0, *_ = neutral_start(hand, goals)
    configuration = pink.Configuration(ph.model, ph.data, ph.to_ff(q0, W0))
    tasks = []
    for tip, goal in zip(ph.tips, goals, strict=True):
        task = FrameTask(tip, position_cost=1.0, orientation_cost=0.0)
        task.set_target(pin.SE3(np.eye(3), goal))
        tasks.append(task)
    it, failure = 0, None
    for it in range(PINK_ITERATIONS + 1):
        tips = np.array(
            [configuration.get_transform_frame_to_world(t).translation for t in ph.tips]
        )
        if np.linalg.norm(tips - goals, axis=1).max() < PINK_TOL or it == PINK_ITERATIONS:
            break
        try:
            v = pink.solve_ik(
                configuration,
                tasks,
                1.0,
                solver="daqp",
                damping=PINK_DAMPING,
                limits=ph.limits,
                safety_break=False,
            )
        except Exception as exc:  # a QP failure ends this attempt; recorded
            failure = f"{type(exc).__name__}: {exc}"
            break
        if not np.all(np.isfinite(v)):
            failure = "non-finite velocity"
            break
        configuration.integrate_inplace(v, 1.0)
    q, wrist = ph.from_ff(configuration.q)
    return q, wrist, {"iterations": it, "failure": failure}


# --------------------------------------------------------------- evaluation
def collision_report(checker: HandCollisions, q, wrist, obj, shape):
    if obj is None:
        return checker.check(q)
    return checker.check(q, shape, wrist.actInv(obj.placement))


def evaluate(hand, checker, case, shape, q, wrist, elapsed) -> dict:
    goals, obj = case["goals"], case["obj"]
    q = np.asarray(q, dtype=float)
    finite = bool(np.all(np.isfinite(q)) and np.all(np.isfinite(wrist.homogeneous)))
    if not finite:
        return {
            "errors": [math.inf] * len(goals),
            "max_error": math.inf,
            "reached": False,
            "collision_free": False,
            "in_limits": False,
            "success": False,
            "elapsed": elapsed,
            "collisions": [],
            "min_distance": -math.inf,
        }
    tips = hand.fingertips(q, wrist)
    errors = np.linalg.norm(tips - goals, axis=1)
    report = collision_report(checker, q, wrist, obj, shape)
    in_limits = bool(np.all(q >= hand.lower - 1e-9) and np.all(q <= hand.upper + 1e-9))
    reached = bool(errors.max() <= TOL)
    rec = {
        "q": q.tolist(),
        "wrist": {"position": wrist.translation.tolist(), "rotation": wrist.rotation.tolist()},
        "errors": errors.tolist(),
        "max_error": float(errors.max()),
        "reached": reached,
        "collision_free": bool(report.free),
        "collisions": [[a, b, float(d)] for a, b, d in report.collisions],
        "min_distance": float(report.min_distance),
        "in_limits": in_limits,
        "success": bool(reached and report.free and in_limits),
        "elapsed": float(elapsed),
    }
    if obj is not None:
        axis = obj.placement.rotation[:, 2]
        centre = obj.placement.translation
        fingers = tips[1:].mean(axis=0)
        nearest = centre + ((fingers - centre) @ axis) * axis
        line = fingers - tips[0]
        t = float((nearest - tips[0]) @ line / max(line @ line, 1e-18))
        palm = float(np.linalg.norm(wrist.translation - centre))
        rec.update(
            {
                "opposition_t": t,
                "thumb_opposes": bool(0.0 < t < 1.0),
                "palm_distance": palm,
                "palm_near": bool(palm <= PALM_NEAR),
            }
        )
    return rec


# --------------------------------------------------------------- benchmark
def warm_up(hand, checker, cases, args, ph) -> None:
    """Compile the kernels and build the caches (virtual chain, digit robots, pink's QP) untimed."""
    for case in cases[:1]:
        shape = case["obj"].geometry() if case["obj"] is not None else None
        run_virtual(hand, case["goals"], case["obj"], 12345, args)
        quick = argparse.Namespace(**{**vars(args), "global_time": min(0.3, args.global_time)})
        run_global(hand, case["goals"], case["obj"], 12345, quick)
        run_local_lm(hand, case["goals"], case["obj"], 12345, args, checker, shape)
        if ph is not None:
            try:
                run_pink(hand, case["goals"], case["obj"], 12345, args, ph)
            except Exception:  # reported by the real run
                pass


def bench_hand(name: str, args, specs: list[dict], use_pink: bool) -> dict:
    source, kw = HANDS[name]
    hand = pinik.load_hand(source, **kw)
    checker = HandCollisions(hand.model, hand.collision_model)
    notes: list[str] = []
    ph = None
    if use_pink:
        try:
            ph = PinkHand(hand)
        except Exception as exc:
            notes.append(f"pink not run on {name}: {type(exc).__name__}: {exc}")
    neutral = checker.check(hand.neutral())
    if not neutral.free:
        a, b, d = neutral.collisions[0]
        notes.append(
            f"the neutral posture (start of L and P) itself collides: {a} / {b} overlap "
            f"{-d * 1e3:.1f} mm, so L and P start in collision"
        )
    tips0 = hand.fingertips(hand.neutral())  # also updates hand.data at the neutral posture
    roots = np.mean(
        [hand.data.oMi[hand.digits[f].own[0]].translation for f in hand.fingers], axis=0
    )
    notes.append(
        "the hand's root origin (the palm point of 'palm ≤ 12 cm') is "
        f"{np.linalg.norm(roots) * 1e3:.0f} mm "
        f"from the finger roots' centroid and {np.linalg.norm(tips0[1:].mean(axis=0)) * 1e3:.0f} "
        "mm from "
        "the neutral fingertips' centroid"
    )
    reach = reachable_goals(hand, checker, args.reachable, hand_seed(args.seed, name, 1))
    objs, skipped = object_goals(hand, specs)
    for s in skipped:
        notes.append(f"object skipped: {s}")
    warm_up(hand, checker, reach + objs, args, ph)
    runs = []
    pink_failures = 0
    for set_name, cases in (("reachable", reach), ("objects", objs)):
        for k, case in enumerate(cases):
            seed = args.seed * 100003 + (0 if set_name == "reachable" else 50000) + k
            obj = case["obj"]
            shape = obj.geometry() if obj is not None else None
            key = {"hand": name, "set": set_name, "case": k, "name": case["name"], "seed": seed}
            if obj is not None:
                key.update({"kind": case["kind"], "size": case["size"]})
            line = []
            for method in METHODS:
                if method == "pink" and ph is None or method == "virtual_seeds":
                    continue
                start = time.perf_counter()
                extra: dict = {}
                try:
                    if method == "virtual":
                        q, wrist, extra = run_virtual(hand, case["goals"], obj, seed, args)
                    elif method == "global":
                        q, wrist, extra = run_global(hand, case["goals"], obj, seed, args)
                    elif method == "local_lm":
                        q, wrist, extra = run_local_lm(
                            hand, case["goals"], obj, seed, args, checker, shape
                        )
                    else:
                        q, wrist, extra = run_pink(hand, case["goals"], obj, seed, args, ph)
                except Exception as exc:  # a method that raises gets no answer; recorded
                    if method == "virtual":
                        raise
                    q, wrist = np.full(hand.nq, np.nan), pin.SE3.Identity()
                    extra = {"failure": f"{type(exc).__name__}: {exc}"}
                elapsed = time.perf_counter() - start
                rec = evaluate(hand, checker, case, shape, q, wrist, elapsed)
                rec.update(extra)
                if method == "pink" and extra.get("failure"):
                    pink_failures += 1
                runs.append({**key, "method": method, **rec})
                line.append(
                    f"{method} {'ok' if rec['success'] else '--'} {rec['max_error'] * 1e3:.3g}mm"
                    f" {elapsed:.2f}s"
                )
            for j in range(
                1, args.extra_seeds + 1
            ):  # the same goals, other seeds: how robust is one answer?
                other = seed + 7919 * j
                start = time.perf_counter()
                q, wrist, extra = run_virtual(hand, case["goals"], obj, other, args)
                rec = evaluate(hand, checker, case, shape, q, wrist, time.perf_counter() - start)
                runs.append({**key, "seed": other, "method": "virtual_seeds", **rec, **extra})
                line.append(
                    f"seed {other} {'ok' if rec['success'] else '--'} "
                    f"{rec['max_error'] * 1e3:.3g}mm"
                )
            if args.verbose:
                print(f"  {name} {set_name} {k}: " + ", ".join(line), file=sys.stderr)
        done = [r for r in runs if r["set"] == set_name and r["method"] == "virtual"]
        print(
            f"  {name} {set_name}: virtual {sum(r['success'] for r in done)}/{len(done)} success, "
            f"median {np.median([r['elapsed'] for r in done]) if done else float('nan'):.3f} s",
            file=sys.stderr,
        )
    if pink_failures:
        notes.append(
            f"pink: {pink_failures} attempts ended by a QP failure (the configuration "
            "reached until then is counted)"
        )
    own = [
        r
        for r in runs
        if r["method"] in ("virtual", "virtual_seeds")
        and (r["own_reached"] != r["reached"] or r["own_collision_free"] != r["collision_free"])
    ]
    if own:
        notes.append(
            f"{len(own)} virtual-shut-grasp answers whose own reached/collision_free flags "
            "differ from the measurement here"
        )
    return {
        "hand": name,
        "nq": hand.nq,
        "tips": list(hand.tips),
        "runs": runs,
        "notes": notes,
        "sets": {"reachable": len(reach), "objects": len(objs)},
        "skipped": skipped,
    }


def summarize(runs: list[dict]) -> dict:
    if not runs:
        return {}
    err = np.array([r["max_error"] for r in runs])
    t = np.array([r["elapsed"] for r in runs])
    out = {
        "n": len(runs),
        "success": float(np.mean([r["success"] for r in runs])),
        "reached": float(np.mean([r["reached"] for r in runs])),
        "collision_free": float(np.mean([r["collision_free"] for r in runs])),
        "colliding": int(sum(not r["collision_free"] for r in runs)),
        "out_of_limits": int(sum(not r["in_limits"] for r in runs)),
        "median_error": float(np.median(err)),
        "max_error": float(np.max(err)),
        "median_time": float(np.median(t)),
        "max_time": float(np.max(t)),
    }
    if "thumb_opposes" in runs[0]:
        out["thumb_opposes"] = float(np.mean([r.get("thumb_opposes", False) for r in runs]))
        out["palm_near"] = float(np.mean([r.get("palm_near", False) for r in runs]))
        out["median_palm_distance"] = float(
            np.median([r.get("palm_distance", math.inf) for r in runs])
        )
        ok = [r for r in runs if r["success"]]
        out["palm_near_of_successes"] = float(np.mean([r["palm_near"] for r in ok])) if ok else None
    return out


def checks(hand: dict) -> list[dict]:
    s = hand["summary"]
    rows = []
    rv = s.get("reachable", {}).get("virtual")
    if rv:
        rows.append(
            {
                "target": "reachable: median of the largest tip error ≤ 0.1 mm",
                "value": f"{rv['median_error'] * 1e3:.4f} mm",
                "ok": rv["median_error"] <= T_MEDIAN_ERROR,
            }
        )
        rows.append(
            {
                "target": "reachable: largest tip error ≤ 1 mm",
                "value": f"{rv['max_error'] * 1e3:.4f} mm",
                "ok": rv["max_error"] <= T_MAX_ERROR,
            }
        )
    rs = s.get("reachable", {}).get("virtual_seeds")
    if rs:
        rows.append(
            {
                "target": "(other seeds) reachable: largest tip error ≤ 1 mm",
                "value": f"{rs['max_error'] * 1e3:.4f} mm (median {rs['median_error'] * 1e3:.4f} "
                "mm, "
                f"{rs['n']} answers)",
                "ok": rs["max_error"] <= T_MAX_ERROR,
            }
        )
    virt = [r for r in hand["runs"] if r["method"] == "virtual"]
    bad = [r for r in virt if not r["collision_free"]]
    per = ", ".join(
        f"{st}: {sum(1 for r in bad if r['set'] == st)}/{sum(1 for r in virt if r['set'] == st)}"
        for st in SETS
    )
    rows.append(
        {
            "target": "every grasp collision-free (finger–finger, finger–palm, hand–object)",
            "value": f"{len(bad)} colliding answers ({per})",
            "ok": not bad,
        }
    )
    other = [r for r in hand["runs"] if r["method"] == "virtual_seeds"]
    if other:
        bad2 = [r for r in other if not r["collision_free"]]
        rows.append(
            {
                "target": "(other seeds) every grasp collision-free",
                "value": f"{len(bad2)} colliding answers of {len(other)}",
                "ok": not bad2,
            }
        )
    for st in SETS:
        v = s.get(st, {}).get("virtual")
        if not v:
            continue
        rows.append(
            {
                "target": f"{st}: median time ≤ 0.2 s per grasp",
                "value": f"{v['median_time']:.3f} s (max {v['max_time']:.2f} s)",
                "ok": v["median_time"] <= T_MEDIAN_TIME,
            }
        )
        base = {m: s[st][m]["success"] for m in BASELINES if m in s[st]}
        if base:
            m_best = max(base, key=base.get)
            o = s[st].get("virtual_seeds")
            rows.append(
                {
                    "target": f"{st}: success ≥ best baseline",
                    "value": f"{v['success']:.1%} vs {METHODS[m_best].split(':')[0]} "
                    f"{base[m_best]:.1%}",
                    "ok": v["success"] >= base[m_best],
                }
            )
            if o:
                rows.append(
                    {
                        "target": f"(other seeds) {st}: success ≥ best baseline",
                        "value": f"{o['success']:.1%} ({o['n']} answers)",
                        "ok": o["success"] >= base[m_best],
                    }
                )
    return rows


# --------------------------------------------------------------- report
def _pct(x) -> str:
    return "–" if x is None else f"{100 * x:.0f} %"


def hand_table(hand: dict, st: str) -> list[str]:
    summary = hand["summary"].get(st, {})
    objects = st == "objects"
    head = (
        "| method | success | reached | collision-free | max tip error median / max [mm] | "
        "time median / max [s] |"
    )
    sep = "|---|---|---|---|---|---|"
    if objects:
        head += " thumb opposes | palm ≤ 12 cm (of successes) | palm–centre median [mm] |"
        sep += "---|---|---|"
    lines = [head, sep]
    for m, label in METHODS.items():
        r = summary.get(m)
        if not r:
            continue
        line = (
            f"| {label} | {_pct(r['success'])} | {_pct(r['reached'])} | "
            f"{_pct(r['collision_free'])} | "
            f"{r['median_error'] * 1e3:.4f} / {r['max_error'] * 1e3:.3g} | "
            f"{r['median_time']:.3f} / {r['max_time']:.2f} |"
        )
        if objects:
            line += (
                f" {_pct(r['thumb_opposes'])} | {_pct(r['palm_near'])} "
                f"({_pct(r['palm_near_of_successes'])}) | {r['median_palm_distance'] * 1e3:.0f} |"
            )
        lines.append(line)
    return lines


def object_breakdown(hand: dict) -> list[str]:
    """Success per object size, every method."""
    runs = [r for r in hand["runs"] if r["set"] == "objects"]
    if not runs:
        return []
    sizes = sorted({(r["kind"], r["size"]) for r in runs})
    methods = [m for m in METHODS if any(r["method"] == m for r in runs)]
    lines = [
        "| object | grasps | "
        + " | ".join(METHODS[m].split(" (")[0].split(":")[0] for m in methods)
        + " |",
        "|---|---|" + "---|" * len(methods),
    ]
    for kind, size in sizes:
        sel = [r for r in runs if r["kind"] == kind and r["size"] == size]
        n = sum(1 for r in sel if r["method"] == "virtual")
        cells = []
        for m in methods:
            mm = [r for r in sel if r["method"] == m]
            cells.append(f"{sum(r['success'] for r in mm)}/{len(mm)}")
        label = (
            f"cylinder r = {size * 1e3:.0f} mm"
            if kind == "cylinder"
            else f"box {size * 1e3:.0f} mm"
        )
        lines.append(f"| {label} | {n} | " + " | ".join(cells) + " |")
    return lines


def failures(hand: dict, limit: int = 12) -> list[str]:
    """The virtual shut grasp's unsuccessful answers, worst first."""
    bad = [
        r for r in hand["runs"] if r["method"] in ("virtual", "virtual_seeds") and not r["success"]
    ]
    bad.sort(key=lambda r: (r["collision_free"], -r["max_error"]))
    out = []
    for r in bad[:limit]:
        why = []
        if not r["reached"]:
            why.append(f"largest tip error {r['max_error'] * 1e3:.3g} mm")
        if not r["collision_free"]:
            c = r["collisions"][0] if r["collisions"] else ["?", "?", float("nan")]
            why.append(
                f"{len(r['collisions'])} colliding pairs (e.g. {c[0]} / {c[1]}, {c[2] * 1e3:.1f} "
                "mm)"
            )
        if not r["in_limits"]:
            why.append("outside the joint limits")
        others = [
            m
            for m in BASELINES
            if any(
                o["method"] == m
                and o["set"] == r["set"]
                and o["case"] == r["case"]
                and o["success"]
                for o in hand["runs"]
            )
        ]
        tag = "" if r["method"] == "virtual" else " [other seed]"
        out.append(
            f"- {r['set']} #{r['case']} ({r['name']}, seed {r['seed']}){tag}: "
            + "; ".join(why)
            + (
                f" — solved by {', '.join(METHODS[m].split(':')[0] for m in others)}"
                if others
                else ""
            )
        )
    return out


def _short(method: str) -> str:
    return METHODS[method].split(":")[0].split(" (")[0]


def verdict(result: dict) -> list[str]:
    """Where the virtual shut grasp wins and where it does not, from the numbers."""
    lines = []
    for hand in result["hands"]:
        s = hand["summary"]
        parts = []
        for st in SETS:
            if st not in s or "virtual" not in s[st]:
                continue
            v = s[st]["virtual"]
            base = {m: s[st][m] for m in BASELINES if m in s[st]}
            text = (
                f"{st}: {v['success']:.0%} success, {v['median_time']:.3f} s median "
                f"(max {v['max_time']:.2f} s)"
            )
            if base:
                best = max(base, key=lambda m: (base[m]["success"], -base[m]["median_time"]))
                b = base[best]
                gap = 100 * (v["success"] - b["success"])
                ratio = b["median_time"] / max(v["median_time"], 1e-9)
                pts = f"{abs(gap):.0f} point{'s' if round(abs(gap)) != 1 else ''}"
                how = f"wins by {pts}" if gap > 0.5 else "ties" if gap > -0.5 else f"loses by {pts}"
                speed = f"{ratio:.1f}× faster" if ratio >= 1 else f"{1 / ratio:.1f}× slower"
                text += (
                    f" — {how} against the best baseline {_short(best)} ({b['success']:.0%}) and "
                    "is "
                    f"{speed} than it"
                )
                modes = []
                for m, r in base.items():
                    if r["reached"] - r["success"] > 0.005:
                        modes.append(
                            f"{_short(m)} reaches {r['reached']:.0%} but only {r['success']:.0%} "
                            "collision-free"
                        )
                    elif r["success"] < v["success"]:
                        modes.append(f"{_short(m)} misses the goals in {1 - r['reached']:.0%}")
                if modes:
                    text += "; " + ", ".join(modes)
                if st == "objects":
                    text += (
                        f"; palm within 12 cm: {_pct(v['palm_near'])} (median "
                        f"{v['median_palm_distance'] * 1e3:.0f} mm)"
                        f" vs {_short(best)} {_pct(b['palm_near'])} "
                        f"({b['median_palm_distance'] * 1e3:.0f} mm)"
                    )
            parts.append(text)
        own = [r for r in hand["runs"] if r["method"] in ("virtual", "virtual_seeds")]
        coll = [r for r in own if not r["collision_free"]]
        miss = [r for r in own if not r["reached"]]
        if coll or miss:
            pairs = sorted({f"{c[0]} / {c[1]}" for r in coll for c in r["collisions"]})
            text = f"where it fails (all {len(own)} answers, every seed): "
            bits = []
            if coll:
                bits.append(f"{len(coll)} collide ({', '.join(pairs[:3])})")
            if miss:
                worst = max(r["max_error"] for r in miss)
                bits.append(f"{len(miss)} miss a goal (worst by {worst * 1e3:.3g} mm)")
            parts.append(text + " and ".join(bits))
        lines.append(f"- **{hand['hand']}**: " + "; ".join(parts) + ".")
    return lines


def slowest(hand: dict, limit: int = 3) -> list[str]:
    runs = sorted(
        (r for r in hand["runs"] if r["method"] == "virtual"), key=lambda r: -r["elapsed"]
    )
    return [
        f"- {r['set']} #{r['case']} ({r['name']}, seed {r['seed']}): {r['elapsed']:.2f} s, "
        f"{'success' if r['success'] else 'no success'}"
        for r in runs[:limit]
    ]


def markdown(result: dict) -> str:
    meta = result["meta"]
    lines = [
        "# Grasp benchmark: the virtual shut grasp against whole-hand baselines",
        "",
        f"Produced by `{meta['command']}` ({meta['date']}; Python {meta['python']}, Pinocchio "
        f"{meta['pinocchio']}, pink {meta['pink']}; {meta['cpu']}, {meta['cpus']} CPUs; whole run "
        f"{meta['total_seconds']:.0f} s).",
        "",
        f"Goal sets (seed {meta['seed']}, the same for every method): **reachable** = fingertips "
        "of "
        f"{meta['reachable']} random clearly collision-free postures per hand (q = lower + "
        "U(0.05, 0.7)·range) "
        "at random wrist placements (rotation exp3(N(0, I)), translation N(0, 0.2 m)); "
        "**objects** = "
        f"{meta['objects_note']}, goals from `pinik.grasp_goals` (pads touching).",
        "",
        "Methods: **virtual shut grasp** = `pinik.grasp(hand, thumb, fingers, obj=…, seed=s)` "
        "(defaults); "
        "**G** = one MLSL search (`pinik.hands.grasp.search_whole_hand`, first solution, "
        f"{meta['global_time']:g} s budget) "
        "over the joints + wrist position (±0.25 m around the goals' centroid) + wrist rotation "
        "vector "
        "([−π, π]³), objective = sum of tip distances, local search = pinik's own polish "
        "(`Grasper.polish`, LM with collision residuals); **L** = the same polish from the "
        "neutral hand, "
        "wrist aligning the neutral thumb → finger-centroid vector with the goals' one and the "
        "tips' "
        f"centroids, ≤ {L_RESTARTS} restarts turning the wrist about that vector; **P** = pink + "
        "daqp "
        "on the hand with a free-flyer root, one FrameTask per tip (position cost 1, orientation "
        "cost 0), "
        f"configuration limits, dt = 1, ≤ {PINK_ITERATIONS} iterations, from L's first start. "
        "**Other seeds** = the virtual shut grasp again on the same goals with "
        f"{meta['extra_seeds']} other "
        "seed(s) per goal set (how much one answer depends on the seed; not a baseline).",
        "",
        "Measured here for every method: *reached* = every tip within 0.1 mm; *collision-free* = "
        "no "
        "finger–finger, finger–palm or hand–object pair overlapping by more than 1 mm; *success* = "
        "reached, collision-free and within the joint limits. Max tip error = the largest of a "
        "grasp's "
        "tip errors (median and max over grasps). Objects: *thumb opposes* = the object axis point "
        "nearest the fingers' centroid projects between the thumb tip and that centroid (0 < t < "
        "1); "
        "*palm ≤ 12 cm* = the hand's root origin within 12 cm of the object's centre (in brackets: "
        "among the method's successful grasps). With every tip on its goal, *thumb opposes* is "
        "fixed by "
        "the goals (thumb and fingers on opposite sides of the axis), so it only separates "
        "answers that "
        "miss the goals; *palm ≤ 12 cm* depends on where the hand's root frame is (see each "
        "hand's note).",
        "",
    ]
    for hand in result["hands"]:
        lines += [f"## {hand['hand']} ({hand['nq']} joints; tips {', '.join(hand['tips'])})", ""]
        for st in SETS:
            if not hand["summary"].get(st):
                continue
            lines += [f"### {st} ({hand['sets'][st]} goal sets)", ""]
            lines += hand_table(hand, st)
            lines.append("")
        br = object_breakdown(hand)
        if br:
            lines += ["Successful object grasps per object size:", ""] + br + [""]
        sl = slowest(hand)
        if sl:
            lines += ["Slowest virtual shut grasps:", ""] + sl + [""]
        fl = failures(hand)
        if fl:
            lines += (
                [
                    "Unsuccessful virtual shut grasps (worst first). To reproduce one: reachable "
                    "#k = `reachable_goals(hand, HandCollisions(hand.model, hand.collision_model), "
                    "k + 1, hand_seed(SEED, HAND, 1))[k]`, objects #k = `object_goals(hand, "
                    "object_specs(None, PLACEMENTS, SEED))[0][k]` (functions of this script), then "
                    "`pinik.grasp(hand, goals[0], goals[1:], obj=obj, seed=<seed shown>)`:",
                    "",
                ]
                + fl
                + [""]
            )
        for n in hand["notes"]:
            lines.append(f"- note: {n}")
        if hand["notes"]:
            lines.append("")
    lines += ["## Checks", "", "| hand | target | value | verdict |", "|---|---|---|---|"]
    for hand in result["hands"]:
        for c in hand["checks"]:
            lines.append(
                f"| {hand['hand']} | {c['target']} | {c['value']} | "
                f"{'PASS' if c['ok'] else 'FAIL'} |"
            )
    lines += ["", "### Where the virtual shut grasp wins and where it does not", ""]
    lines += verdict(result)
    lines += ["", result.get("discussion", "")]
    return "\n".join(lines).rstrip() + "\n"


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def discussion(result: dict) -> str:
    """A paragraph comparing with the paper (figures from its §IV)."""
    virt = [r for h in result["hands"] for r in h["runs"] if r["method"] == "virtual"]
    other = [r for h in result["hands"] for r in h["runs"] if r["method"] == "virtual_seeds"]
    if not virt:
        return ""
    extra = ""
    if other:
        o_reach = [r for r in other if r["set"] == "reachable"]
        big = sum(r["max_error"] > T_MAX_ERROR for r in o_reach)
        extra = (
            f" With other seeds on the same goals, {sum(not r['success'] for r in other)} of "
            f"{len(other)} "
            f"answers are unsuccessful ({sum(not r['collision_free'] for r in other)} colliding, "
            f"{sum(not r['reached'] for r in other)} missing a goal; {big} reachable-goal answers "
            "off by more "
            f"than 1 mm, the worst {max((r['max_error'] for r in o_reach), default=0) * 1e3:.3g} "
            "mm)."
        )
    reached = [r for r in virt if r["set"] == "reachable"]
    err = np.array([r["max_error"] for r in reached]) if reached else np.array([np.nan])
    t = np.array([r["elapsed"] for r in virt])
    col = sum(not r["collision_free"] for r in virt)
    return (
        "Against the paper (§IV-B: fingertip residual about 1.5 mm, one 10 mm outlier, 5–10 s per "
        "hand, "
        "one grasp of all runs with fingers looping through each other): over all hands the "
        "virtual shut "
        f"grasp's largest tip error on reachable goals has median {np.nanmedian(err) * 1e3:.4f} "
        "mm and "
        f"maximum {np.nanmax(err) * 1e3:.3g} mm; a grasp takes {np.median(t):.3f} s median and "
        f"{np.max(t):.2f} s at most; {col} of {len(virt)} answers collide." + extra
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hands", nargs="+", choices=list(HANDS), default=list(HANDS))
    parser.add_argument(
        "--reachable", type=int, default=100, help="reachable goal sets per hand (default 100)"
    )
    parser.add_argument(
        "--placements",
        type=int,
        default=3,
        help="random placements per object size (each with 2 sides; default 3)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--global-time", type=float, default=2.0, help="budget of one G attempt [s] (default 2)"
    )
    parser.add_argument(
        "--no-pink", action="store_true", help="skip baseline P even if pink is installed"
    )
    parser.add_argument(
        "--extra-seeds",
        type=int,
        default=2,
        help="also run the virtual shut grasp with this many other seeds per goal set (default 2)",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="smoke run: 10 reachable, 2 object sizes per kind; writes to out/*_quick*",
    )
    parser.add_argument("--verbose", action="store_true", help="one line per goal set on stderr")
    parser.add_argument(
        "--out", type=Path, default=None, help="JSON (default out/bench_hands.json)"
    )
    parser.add_argument(
        "--md", type=Path, default=None, help="Markdown (default docs/bench_hands.md)"
    )
    args = parser.parse_args(argv)
    command = "python scripts/bench_hands.py " + " ".join(sys.argv[1:] if argv is None else argv)
    if args.quick:
        args.reachable = min(args.reachable, 10)
        args.extra_seeds = min(args.extra_seeds, 1)
    if (
        args.reachable < 0
        or args.placements < 0
        or args.extra_seeds < 0
        or not args.global_time > 0
    ):
        parser.error(
            "--reachable, --placements and --extra-seeds must be ≥ 0 and --global-time > 0"
        )
    per_kind = 2 if args.quick else None
    placements = 1 if args.quick else args.placements
    out = args.out or Path("out/bench_hands_quick.json" if args.quick else "out/bench_hands.json")
    md = args.md or Path("out/bench_hands_quick.md" if args.quick else "docs/bench_hands.md")

    pink, why = (None, "disabled by --no-pink") if args.no_pink else pink_available()
    if pink is None:
        print(f"baseline P skipped: {why}", file=sys.stderr)
    specs = object_specs(per_kind, placements, args.seed)
    n_sizes = len({(s["kind"], s["size"]) for s in specs})
    began = time.perf_counter()
    hands = []
    for name in args.hands:
        print(f"{name} ...", file=sys.stderr)
        t0 = time.perf_counter()
        h = bench_hand(name, args, specs, pink is not None)
        h["summary"] = {
            st: {
                m: summarize([r for r in h["runs"] if r["set"] == st and r["method"] == m])
                for m in METHODS
                if any(r["set"] == st and r["method"] == m for r in h["runs"])
            }
            for st in SETS
        }
        h["checks"] = checks(h)
        h["seconds"] = time.perf_counter() - t0
        hands.append(h)
    kinds = "cylinders (r = " + ", ".join(
        f"{s['size'] * 1e3:.0f}" for s in specs if s["kind"] == "cylinder" and s["placement"] == 0
    )
    kinds += " mm, 150 mm long) and square boxes (" + ", ".join(
        f"{s['size'] * 1e3:.0f}" for s in specs if s["kind"] == "box" and s["placement"] == 0
    )
    kinds += " mm, 140 mm high)"
    result = {
        "meta": {
            "command": command.strip(),
            "date": time.strftime("%Y-%m-%d"),
            "python": platform.python_version(),
            "machine": platform.machine(),
            "cpu": _cpu(),
            "cpus": os.cpu_count(),
            "pinocchio": pin.__version__,
            "pink": getattr(pink, "__version__", "?") if pink is not None else f"not used ({why})",
            "seed": args.seed,
            "reachable": args.reachable,
            "placements": placements,
            "object_sizes": n_sizes,
            "objects_note": f"{kinds}, {placements} random placement(s) each (yaw random, tilt ≤ "
            f"{MAX_TILT} rad, centre U(±{OBJECT_SPREAD} m)) × 2 sides (+y, −x of the object)",
            "global_time": args.global_time,
            "extra_seeds": args.extra_seeds,
            "tolerance": TOL,
            "total_seconds": 0.0,
        },
        "hands": hands,
    }
    result["meta"]["total_seconds"] = time.perf_counter() - began
    result["discussion"] = discussion(result)
    text = markdown(result)
    print(text)
    md.parent.mkdir(parents=True, exist_ok=True)
    md.write_text(text, encoding="utf-8")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1, default=_json_default), encoding="utf-8")
    print(f"wrote {md}, {out} ({result['meta']['total_seconds']:.0f} s)", file=sys.stderr)
    return 0


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


if __name__ == "__main__":
    sys.exit(main())
