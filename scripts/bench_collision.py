"""Benchmark pinik's collision-free inverse kinematics against its baselines, side by side.

Two parts, each printed as a Markdown table (and saved to out/bench_collision.json):

1. Panda in clutter: the Panda (``panda_hand``) on a table with a shelf in front
   of it and a few things on the table (models/scenes/panda_clutter.json).
   Targets are FK poses of random configurations within the limits that the
   independent check below finds collision-free; half of them put the hand
   inside a shelf compartment.
2. Self-collision only: UR5 (``tool0``) and Panda, targets from random
   configurations free of self-collision.

Success: 6D pose within 1e-5 (m and rad) by Pinocchio's FK, inside the joint
limits, and collision-free by an independent check written here with plain
Pinocchio and coal: the FULL example-robot-data model (fingers held where pinik
holds them) with its collision meshes, all pairs minus the robot's SRDF, plus
every obstacle on the world joint paired with every robot geometry not fixed
to the world.

Methods on the same targets:

- ``pinik world=``: ``pinik.solve(robot, target, world=world)`` (``self_collision=True``
  in part 2), seed i.
- rejection: what users do without ``world=``: ``pinik.solve`` with seeds i,
  i + 1000, ... until the answer passes the collision check above, at most 50
  tries; its time includes the checks.
- pyroboplan: ``DifferentialIk`` with its collision model (same URDF, SRDF and
  obstacles), run by scripts/peers/pyroboplan_ik.py in pyroboplan's own
  environment; its answers are verified here like everyone else's.

Part 1 also counts all distinct collision-free solutions per target
(``all_solutions=True, world=world``) against the unconstrained count.

Usage:
    python scripts/bench_collision.py                 # the full benchmark
    python scripts/bench_collision.py --quick         # a smoke run (a minute or so)
    python scripts/bench_collision.py --targets 200 --clutter-targets 50 --all-targets 5
"""

from __future__ import annotations

import argparse
import contextlib
import json
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

import pinik

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "models" / "scenes" / "panda_clutter.json"
PEER = ROOT / "scripts" / "peers" / "pyroboplan_ik.py"
PYROBOPLAN_PYTHON = ROOT.parent / "venvs" / "pyroboplan" / "bin" / "python"
TOL = 1e-5
MAX_TRIES = 50
PINIK_WORLD, PINIK_SELF = "pinik world=", "pinik self_collision=True"
ROBOTS = {"ur5": "tool0", "panda": "panda_hand"}
SRDF = {"ur5": "ur5.srdf", "panda": "panda.srdf"}
# The shelf's two compartments in models/scenes/panda_clutter.json (robot base frame) [m].
COMPARTMENTS = (
    (np.array([0.40, -0.33, 0.00]), np.array([0.68, 0.33, 0.29])),
    (np.array([0.40, -0.33, 0.31]), np.array([0.68, 0.33, 0.60])),
)
PYROBOPLAN_OPTIONS = {
    "max_iters": 200,
    "max_retries": MAX_TRIES,
    "tolerance": TOL,
    "orientation_tolerance": TOL,
    "damping": 1e-3,
    "min_step_size": 0.1,
    "max_step_size": 0.5,
}


# --------------------------------------------------------------- independent check
def _placement(spec: dict) -> pin.SE3:
    """Obstacle centre from ``position`` and ``rpy`` (or ``quaternion`` [x, y, z, w])."""
    position = np.asarray(spec.get("position", [0.0, 0.0, 0.0]), dtype=float)
    if "quaternion" in spec:
        x, y, z, w = spec["quaternion"]
        rotation = pin.Quaternion(w, x, y, z).normalized().matrix()
    else:
        rotation = pin.rpy.rpyToMatrix(*np.asarray(spec.get("rpy", [0.0, 0.0, 0.0]), float))
    return pin.SE3(rotation, position)


def _shape(spec: dict) -> coal.CollisionGeometry:
    kind = spec["type"]
    if kind == "box":
        return coal.Box(*[float(s) for s in spec["size"]])
    if kind == "sphere":
        return coal.Sphere(float(spec["radius"]))
    if kind == "cylinder":
        return coal.Cylinder(float(spec["radius"]), float(spec["length"]))
    if kind == "capsule":
        return coal.Capsule(float(spec["radius"]), float(spec["length"]))
    raise ValueError(f"obstacle type {kind!r} is not supported by the benchmark's check")


def srdf_path(robot: pinik.Robot, name: str) -> Path:
    """The SRDF example-robot-data ships next to the robot's URDF (``../srdf/``)."""
    return Path(robot._source.path).resolve().parent.parent / "srdf" / SRDF[name]


@dataclass
class Checker:
    """Pose and collision check of pinik's reduced configurations on the full URDF model.

    Attributes:
        robot: the pinik robot whose configurations are checked.
        name: its example-robot-data name (selects the SRDF).
        obstacles: obstacle dictionaries in the World JSON format (robot base frame).
    """

    robot: pinik.Robot
    name: str
    obstacles: list[dict] = field(default_factory=list)

    def __post_init__(self) -> None:
        src = self.robot._source
        if self.robot.base is not None:
            raise ValueError("the check expects targets in the model's world frame")
        model, geom, _ = pin.buildModelsFromUrdf(src.path, package_dirs=list(src.package_dirs))
        full = self.robot.full_model
        if list(model.names) != list(full.names):
            raise ValueError("the URDF's joints differ from pinik's full model")
        geom.addAllCollisionPairs()
        pin.removeCollisionPairs(model, geom, str(srdf_path(self.robot, self.name)))
        self.self_pairs = len(geom.collisionPairs)
        movable = [k for k, g in enumerate(geom.geometryObjects) if g.parentJoint != 0]
        for spec in self.obstacles:
            obj = pin.GeometryObject(spec["name"], 0, 0, _placement(spec), _shape(spec))
            oid = geom.addGeometryObject(obj)
            for k in movable:
                geom.addCollisionPair(pin.CollisionPair(k, oid))
        self.model, self.geom = model, geom
        self.data, self.gdata = model.createData(), pin.GeometryData(geom)
        self.tip = model.getFrameId(self.robot.tip)
        self.reference = np.asarray(self.robot._reference, dtype=float).copy()
        reduced = self.robot.model
        rows = []
        for j in range(1, reduced.njoints):
            jf = model.getJointId(reduced.names[j])
            rows += [(model.idx_qs[jf] + k, reduced.idx_qs[j] + k) for k in range(reduced.nqs[j])]
        self.full_idx = np.array([a for a, _ in rows], dtype=int)
        self.reduced_idx = np.array([b for _, b in rows], dtype=int)
        self.lower = model.lowerPositionLimit[self.full_idx]
        self.upper = model.upperPositionLimit[self.full_idx]

    def full_q(self, q: np.ndarray) -> np.ndarray:
        """The full model's configuration: the chain from ``q``, the rest at pinik's reference."""
        out = self.reference.copy()
        out[self.full_idx] = np.asarray(q, dtype=float)[self.reduced_idx]
        return out

    def free(self, q_full: np.ndarray) -> bool:
        """No checked pair is in collision at ``q_full``."""
        return not pin.computeCollisions(self.model, self.data, self.geom, self.gdata, q_full, True)

    def pose_ok(self, q_full: np.ndarray, M: pin.SE3) -> bool:
        """The tip is within 1e-5 (m and rad) of ``M`` and the chain inside its limits."""
        if not np.all(np.isfinite(q_full)):
            return False
        chain = q_full[self.full_idx]
        if np.any(chain < self.lower - 1e-9) or np.any(chain > self.upper + 1e-9):
            return False
        pin.framesForwardKinematics(self.model, self.data, q_full)
        F = self.data.oMf[self.tip]
        return bool(
            np.linalg.norm(F.translation - M.translation) <= TOL
            and np.linalg.norm(pin.log3(F.rotation.T @ M.rotation)) <= TOL
        )

    def accepts(self, q: np.ndarray | None, M: pin.SE3) -> bool:
        """A reduced configuration reaches ``M`` and is collision-free."""
        if q is None:
            return False
        q_full = self.full_q(q)
        return self.pose_ok(q_full, M) and self.free(q_full)


def in_shelf(p: np.ndarray) -> bool:
    """The point lies inside one of the shelf's compartments."""
    return any(bool(np.all(p >= lo) and np.all(p <= hi)) for lo, hi in COMPARTMENTS)


def sample_targets(
    robot: pinik.Robot, checker: Checker, n: int, rng: np.random.Generator, shelf: bool
) -> tuple[list[pin.SE3], list[bool]]:
    """FK poses of random collision-free configurations; with ``shelf``, every other in it."""
    poses, inside = [], []
    draws = 0
    while len(poses) < n:
        want = shelf and len(poses) % 2 == 0
        q = robot.q_from_theta(rng.uniform(robot.lower, robot.upper))
        draws += 1
        M = robot.fk(q)
        if shelf and in_shelf(M.translation) != want:
            continue
        if checker.free(checker.full_q(q)):
            poses.append(M)
            inside.append(want)
    print(f"    {n} targets from {draws} random configurations", file=sys.stderr)
    return poses, inside


# --------------------------------------------------------------- methods
def _target(M: pin.SE3) -> pinik.Target:
    H = M.homogeneous
    return pinik.Target.pose(H[:3, 3], H[:3, :3])


def stats(times: list[float], ok: list[bool]) -> dict:
    """Success rate and median / mean / max time per target [ms]."""
    t = np.array(times) * 1e3
    return {
        "n": len(ok),
        "success": float(np.mean(ok)) if ok else float("nan"),
        "median_ms": float(np.median(t)) if len(t) else float("nan"),
        "mean_ms": float(np.mean(t)) if len(t) else float("nan"),
        "max_ms": float(np.max(t)) if len(t) else float("nan"),
    }


def run_pinik(robot: pinik.Robot, poses: list[pin.SE3], checker: Checker, **kw) -> dict | str:
    """``pinik.solve`` with collision keywords; a one-line note when they are not there yet."""
    try:
        pinik.solve(robot, _target(poses[0]), tolerance=TOL, orientation_tolerance=TOL, **kw)
    except TypeError as exc:
        return f"pinik.solve does not take {', '.join(kw)} yet ({exc})"
    except pinik.PinikError as exc:
        return f"pinik.solve({', '.join(kw)}=...) refused: {type(exc).__name__}: {exc}"
    times, ok, statuses, clearances = [], [], {}, []
    for i, M in enumerate(poses):
        start = time.perf_counter()
        res = pinik.solve(robot, _target(M), tolerance=TOL, orientation_tolerance=TOL, seed=i, **kw)
        times.append(time.perf_counter() - start)
        ok.append(bool(res.reached) and checker.accepts(res.best.q, M))
        status = getattr(res, "status", "?")
        status = str(getattr(status, "value", status))
        statuses[status] = statuses.get(status, 0) + 1
        clearance = getattr(res.best, "clearance", None)
        if res.reached and clearance is not None:
            clearances.append(float(clearance))
    out = stats(times, ok) | {"ok": ok, "status": statuses}
    if clearances:
        out["min_clearance_mm"] = float(np.min(clearances) * 1e3)
    return out


def run_rejection(robot: pinik.Robot, poses: list[pin.SE3], checker: Checker) -> dict:
    """``pinik.solve`` without collisions, new seeds until the check passes (≤ 50 tries)."""
    pinik.solve(robot, _target(poses[0]), tolerance=TOL, orientation_tolerance=TOL, seed=0)
    times, ok, tries = [], [], []
    for i, M in enumerate(poses):
        start = time.perf_counter()
        target, passed = _target(M), False
        for k in range(MAX_TRIES):
            res = pinik.solve(
                robot, target, tolerance=TOL, orientation_tolerance=TOL, seed=i + 1000 * k
            )
            if res.reached and checker.free(checker.full_q(res.best.q)):
                passed = True
                break
        times.append(time.perf_counter() - start)
        tries.append(k + 1)
        ok.append(passed and checker.accepts(res.best.q, M))
    return stats(times, ok) | {"ok": ok, "mean_tries": float(np.mean(tries))}


def run_pyroboplan(python: Path, checker: Checker, poses: list[pin.SE3], seed: int) -> dict | str:
    """pyroboplan's DifferentialIk through the peer runner; a one-line note if it cannot run."""
    if not poses:
        return "pyroboplan: not run (--pyroboplan-targets 0)"
    if not Path(python).exists():
        return f"pyroboplan: not installed ({python} does not exist)"
    robot = checker.robot
    src = robot._source
    full = robot.full_model
    locked = {
        full.names[j]: [
            float(x) for x in checker.reference[full.idx_qs[j] : full.idx_qs[j] + full.nqs[j]]
        ]
        for j in robot._locked
    }
    job = {
        "robot": checker.name,
        "urdf": src.path,
        "package_dirs": list(src.package_dirs),
        "srdf": str(srdf_path(robot, checker.name)),
        "tip": robot.tip,
        "locked": locked,
        "obstacles": checker.obstacles,
        "targets": [M.homogeneous.tolist() for M in poses],
        "options": PYROBOPLAN_OPTIONS | {"seed": seed},
    }
    try:  # its progress lines go to our stderr
        proc = subprocess.run(
            [str(python), str(PEER)], input=json.dumps(job), stdout=subprocess.PIPE, text=True
        )
    except OSError as exc:
        return f"pyroboplan: cannot start {python} ({exc})"
    if proc.returncode != 0:
        return f"pyroboplan: the runner failed (exit code {proc.returncode}; see its stderr)"
    try:
        result = json.loads(proc.stdout)
    except json.JSONDecodeError:
        return "pyroboplan: the runner's output is not JSON"
    names = [robot.model.names[j] for j in range(1, robot.model.njoints)]
    if result["joints"] != names:
        return f"pyroboplan: its model's joints {result['joints']} are not the chain {names}"
    ok = [
        q is not None and checker.accepts(np.array(q), M)
        for q, M in zip(result["q"], poses, strict=True)
    ]
    return stats(result["time"], ok) | {
        "ok": ok,
        "exceptions": result["exceptions"],
        "version": result["pyroboplan"],
        "pinocchio": result["pinocchio"],
        "collision_pairs": result["collision_pairs"],
    }


# --------------------------------------------------------------- parts
def load_world() -> tuple[list[dict], object | str]:
    """The clutter obstacles as dictionaries, and as a ``pinik.World`` (or why not)."""
    obstacles = json.loads(SCENE.read_text())["obstacles"]
    World = getattr(pinik, "World", None)
    if World is None:
        return obstacles, "pinik has no World yet"
    try:
        return obstacles, World.from_file(SCENE)
    except Exception as exc:  # report, do not fail: the baselines still run
        return obstacles, f"pinik.World.from_file failed ({type(exc).__name__}: {exc})"


def _split(ok: list[bool], inside: list[bool]) -> dict:
    shelf = [o for o, s in zip(ok, inside, strict=True) if s]
    rest = [o for o, s in zip(ok, inside, strict=True) if not s]
    return {
        "success_shelf": float(np.mean(shelf)) if shelf else float("nan"),
        "success_elsewhere": float(np.mean(rest)) if rest else float("nan"),
    }


def part_clutter(args: argparse.Namespace) -> dict:
    """Panda in clutter: every method on the same targets, half with the hand in the shelf."""
    robot = pinik.load_robot("panda", tip="panda_hand")
    obstacles, world = load_world()
    checker = Checker(robot, "panda", obstacles)
    rng = np.random.default_rng(args.seed)
    poses, inside = sample_targets(robot, checker, args.clutter_targets, rng, shelf=True)
    out: dict = {"targets": len(poses), "in_shelf": int(sum(inside)), "notes": [],
                 "self_pairs": checker.self_pairs, "obstacles": len(obstacles)}  # fmt: skip
    methods: dict = {}
    if isinstance(world, str):
        out["notes"].append(world)
    else:
        print("    pinik world= ...", file=sys.stderr)
        res = run_pinik(robot, poses, checker, world=world)
        if isinstance(res, str):
            out["notes"].append(res)
        else:
            methods[PINIK_WORLD] = res
    print("    rejection ...", file=sys.stderr)
    methods["rejection"] = run_rejection(robot, poses, checker)
    print("    pyroboplan ...", file=sys.stderr)
    res = run_pyroboplan(
        args.pyroboplan_python, checker, poses[: args.pyroboplan_targets], args.seed
    )
    if isinstance(res, str):
        out["notes"].append(res)
    else:
        methods["pyroboplan"] = res
    for method, m in methods.items():
        m |= _split(m["ok"], inside[: m["n"]])
        print(f"    {method}: {m['success']:.2%} {m['median_ms']:.3f} ms", file=sys.stderr)
    out["methods"] = methods
    print("    all solutions ...", file=sys.stderr)
    out["all"] = part_all(robot, poses[: args.all_targets], checker, world)
    return out


def part_all(robot: pinik.Robot, poses: list[pin.SE3], checker: Checker, world) -> dict:
    """Distinct solutions per target with and without the world (verified by the check)."""
    rows: dict[str, list] = {"unconstrained": [], "unconstrained_free": [], "free": [],
                             "free_verified": []}  # fmt: skip
    times: dict[str, list] = {"free": [], "unconstrained": []}
    use_world = not isinstance(world, str)
    if poses:  # warm up: load the compiled kernels of the all-solutions searches
        pinik.solve(robot, _target(poses[0]), all_solutions=True, seed=0)
        try:
            pinik.solve(robot, _target(poses[0]), all_solutions=True, world=world, seed=0)
        except (TypeError, pinik.PinikError):
            use_world = False
    for i, M in enumerate(poses):
        start = time.perf_counter()
        res = pinik.solve(robot, _target(M), all_solutions=True, tolerance=TOL,
                          orientation_tolerance=TOL, seed=i)  # fmt: skip
        times["unconstrained"].append(time.perf_counter() - start)
        rows["unconstrained"].append(len(res.solutions))
        rows["unconstrained_free"].append(sum(checker.accepts(s.q, M) for s in res.solutions))
        if not use_world:
            continue
        start = time.perf_counter()
        res = pinik.solve(robot, _target(M), all_solutions=True, world=world,
                          tolerance=TOL, orientation_tolerance=TOL, seed=i)  # fmt: skip
        times["free"].append(time.perf_counter() - start)
        rows["free"].append(len(res.solutions))
        rows["free_verified"].append(sum(checker.accepts(s.q, M) for s in res.solutions))
    summary = {"targets": len(poses)}
    for key, values in rows.items():
        if values:
            summary[key] = {"mean": float(np.mean(values)), "min": int(np.min(values)),
                            "max": int(np.max(values))}  # fmt: skip
    for key, values in times.items():
        if values:
            summary[f"{key}_median_ms"] = float(np.median(values) * 1e3)
    return summary


def part_self(args: argparse.Namespace) -> list[dict]:
    """Self-collision only: UR5 and Panda, every method on the same targets."""
    rows = []
    for name, tip in ROBOTS.items():
        print(f"  {name} ...", file=sys.stderr)
        robot = pinik.load_robot(name, tip=tip)
        checker = Checker(robot, name)
        rng = np.random.default_rng(args.seed + 1)
        poses, _ = sample_targets(robot, checker, args.targets, rng, shelf=False)
        row: dict = {"robot": name, "tip": tip, "targets": len(poses), "notes": [],
                     "self_pairs": checker.self_pairs, "methods": {}}  # fmt: skip
        print("    pinik self_collision=True ...", file=sys.stderr)
        res = run_pinik(robot, poses, checker, self_collision=True)
        if isinstance(res, str):
            row["notes"].append(res)
        else:
            row["methods"][PINIK_SELF] = res
        print("    rejection ...", file=sys.stderr)
        row["methods"]["rejection"] = run_rejection(robot, poses, checker)
        print("    pyroboplan ...", file=sys.stderr)
        res = run_pyroboplan(
            args.pyroboplan_python, checker, poses[: args.pyroboplan_targets], args.seed
        )
        if isinstance(res, str):
            row["notes"].append(res)
        else:
            row["methods"]["pyroboplan"] = res
        rows.append(row)
        for method, s in row["methods"].items():
            print(f"    {method}: {s['success']:.2%} {s['median_ms']:.3f} ms", file=sys.stderr)
    return rows


# --------------------------------------------------------------- report
LABELS = {
    PINIK_WORLD: "pinik `world=`",
    PINIK_SELF: "pinik `self_collision=True`",
    "rejection": f"rejection: pinik `solve` + check, ≤ {MAX_TRIES} seeds",
    "pyroboplan": "pyroboplan `DifferentialIk` (collisions)",
}


def _method_line(method: str, s: dict, pinik_median: float | None, extra: str) -> str:
    ratio = (
        f"{pinik_median / s['median_ms']:.2f}"
        if pinik_median is not None and not method.startswith("pinik")
        else "–"
    )
    return (
        f"| {LABELS[method]} | {s['success']:.1%} (n={s['n']}) |{extra} "
        f"{s['median_ms']:.3f} / {s['mean_ms']:.3f} / {s['max_ms']:.1f} | {ratio} |"
    )


def _notes(notes: list[str]) -> list[str]:
    return [f"- {n}" for n in notes]


LEGEND = (
    "Success: pose within 1e-5 (m and rad) by Pinocchio's FK, inside the limits, and no "
    "collision by an independent Pinocchio + coal check (full URDF collision meshes, SRDF "
    "pairs removed, obstacles against every moving geometry). pinik median / this median "
    "below 1: pinik is faster."
)


def _mmm(d: dict | None) -> str:
    return "–" if d is None else f"{d['mean']:.1f} / {d['min']} / {d['max']}"


def md_clutter(c: dict) -> str:
    """The Panda-in-clutter section."""
    lines = [
        f"### Panda in clutter ({c['targets']} targets, {c['in_shelf']} with the hand "
        f"inside the shelf; {c['obstacles']} obstacles)",
        "",
        "| method | success | in shelf / elsewhere | median / mean / max [ms] | "
        "pinik median / this median |",
        "|---|---|---|---|---|",
    ]
    methods = c["methods"]
    pk = methods.get(PINIK_WORLD, {}).get("median_ms")
    for method, s in methods.items():
        extra = f" {s['success_shelf']:.1%} / {s['success_elsewhere']:.1%} |"
        lines.append(_method_line(method, s, pk, extra))
    lines += [
        "",
        f"- rejection: {methods['rejection']['mean_tries']:.2f} tries per target on average.",
    ]
    if PINIK_WORLD in methods:
        s = methods[PINIK_WORLD]
        status = ", ".join(f"{k} {v}" for k, v in sorted(s["status"].items()))
        lines.append(f"- pinik statuses: {status}.")
        if "min_clearance_mm" in s:
            lines.append(f"- pinik's smallest reported clearance: {s['min_clearance_mm']:.2f} mm.")
    lines += _notes(c["notes"])
    a = c["all"]
    if a["targets"]:
        lines += [
            "",
            f"All distinct solutions on the first {a['targets']} clutter targets "
            "(mean / min / max per target; verified: within 1e-5 and free by the check):",
            "",
            "| search | solutions | of which collision-free (verified) | median [ms] |",
            "|---|---|---|---|",
            f"| pinik `all_solutions=True` | {_mmm(a.get('unconstrained'))} | "
            f"{_mmm(a.get('unconstrained_free'))} | {a['unconstrained_median_ms']:.1f} |",
        ]
        if "free" in a:
            lines.append(
                f"| pinik `all_solutions=True, world=` | {_mmm(a.get('free'))} | "
                f"{_mmm(a.get('free_verified'))} | {a['free_median_ms']:.1f} |"
            )
    lines += [
        "",
        LEGEND + " The issue's goal: ≥ 99.5 % success and median ≤ 2 ms, at least the best "
        "baseline's success, within 2× the rejection median.",
    ]
    return "\n".join(lines)


def md_self(rows: list[dict]) -> str:
    """The self-collision-only section."""
    lines = [
        "### Self-collision only",
        "",
        "| robot | method | success | median / mean / max [ms] | pinik median / this median |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        pk = r["methods"].get(PINIK_SELF, {}).get("median_ms")
        for method, s in r["methods"].items():
            line = _method_line(method, s, pk, "")
            lines.append(f"| {r['robot']} ({r['tip']}, {r['targets']} targets) " + line)
    lines.append("")
    for r in rows:
        lines += _notes([f"{r['robot']}: {n}" for n in r["notes"]])
        lines.append(
            f"- {r['robot']}: rejection {r['methods']['rejection']['mean_tries']:.2f} "
            "tries per target on average."
        )
    lines += ["", LEGEND]
    return "\n".join(lines)


def _strip(obj):
    """The results without per-target lists (for the JSON file's summary)."""
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items() if k != "ok"}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--targets", type=int, default=1000, help="self-collision targets per robot"
    )
    parser.add_argument("--clutter-targets", type=int, default=200, help="Panda clutter targets")
    parser.add_argument(
        "--all-targets", type=int, default=20, help="clutter targets for all solutions"
    )
    parser.add_argument(
        "--pyroboplan-targets",
        type=int,
        default=None,
        help="of the targets, how many pyroboplan gets (default all; 0: skip it)",
    )
    parser.add_argument("--pyroboplan-python", type=Path, default=PYROBOPLAN_PYTHON,
                        help="python of the environment with pyroboplan installed")  # fmt: skip
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="a smoke run with a few targets")
    parser.add_argument("--out", type=Path, default=Path("out/bench_collision.json"))
    parser.add_argument("--md", type=Path, default=Path("docs/bench_collision.md"))
    args = parser.parse_args(argv)
    if args.quick:
        args.targets, args.clutter_targets, args.all_targets = 10, 10, 2
    started = time.perf_counter()
    results: dict = {}
    sections: list[str] = []
    print("Panda in clutter ...", file=sys.stderr)
    results["clutter"] = part_clutter(args)
    sections.append(md_clutter(results["clutter"]))
    print("self-collision only ...", file=sys.stderr)
    results["self"] = part_self(args)
    sections.append(md_self(results["self"]))
    command = "python scripts/bench_collision.py " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    peer = next((m for r in [results["clutter"], *results["self"]]
                 for k, m in r["methods"].items() if k == "pyroboplan"), None)  # fmt: skip
    peer_text = f", pyroboplan {peer['version']} (Pinocchio {peer['pinocchio']})" if peer else ""
    text = (
        f"Command: `{command.strip()}` ({platform.machine()}, Python {platform.python_version()}, "
        f"Pinocchio {pin.__version__}, pinik {pinik.__version__}{peer_text}; "
        f"{time.perf_counter() - started:.0f} s).\n\n" + "\n\n".join(sections)
    )
    print(text)
    args.md.parent.mkdir(parents=True, exist_ok=True)
    args.md.write_text(text + "\n")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    meta = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "pinocchio": pin.__version__,
        "command": command.strip(),
        "pyroboplan_options": PYROBOPLAN_OPTIONS,
    }
    with contextlib.suppress(Exception):
        meta["pinik"] = pinik.__version__
    args.out.write_text(
        json.dumps({"meta": meta} | {k: _strip(v) for k, v in results.items()}, indent=2)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
