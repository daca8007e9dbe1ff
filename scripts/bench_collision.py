"""Benchmark pinik's collision-free inverse kinematics against its baselines, side by side.

Four parts (``--parts``), each printed as Markdown tables (the report goes to
docs/bench_collision.md, the figures to out/bench_collision.json):

1. ``clutter``, Panda in clutter: the Panda (``panda_hand``) on a table with a
   shelf in front of it and a few things on the table
   (models/scenes/panda_clutter.json). Targets are FK poses of random
   configurations within the limits that the independent check below finds
   collision-free; half of them put the hand inside a shelf compartment.
2. ``self``, self-collision only: UR5 (``tool0``) and Panda, targets from random
   configurations free of self-collision.
3. ``paths``, paths past obstacles: the Panda's hand, pointing down, along a
   square, a circle and a figure eight in a vertical and in a horizontal plane
   (200, 201 and 300 points), past a cube centred on the elbow of the
   unconstrained tunnel's path (``pinik.track`` without a world collides with
   it). ``pinik.track(world=)`` at tolerance 1e-5 against the plain tunnel,
   pyroboplan's ``CartesianPlanner`` and its ``DifferentialIk`` warm-started
   from the previous answer (scripts/peers/pyroboplan_cartesian.py). Every path
   is checked here: each point within 0.1 mm / 0.1° by FK, collisions at every
   configuration and at configurations ≤ 0.01 rad apart between them, the
   largest joint step.
4. ``transport``: every task of data sets I and II as ``pinik demo`` runs it
   (paper arm + human hand, the data set's table and floor as the world):
   done or impossible with the reason, the configurations walked and the worst
   overlap per pair kind from ``pinik.apps.transport.collision_report``, checked again
   by an independent walk written here (Pinocchio + coal, the table and floor
   built from the data set's numbers), the largest joint step, the time.

Success in parts 1 and 2: 6D pose within 1e-5 (m and rad) by Pinocchio's FK,
inside the joint limits, and collision-free by an independent check written
here with plain Pinocchio and coal: the FULL example-robot-data model (fingers
held where pinik holds them) with its collision meshes, all pairs minus the
robot's SRDF, plus every obstacle on the world joint paired with every robot
geometry not fixed to the world (part 3 uses the same check).

Methods on the same targets:

- ``pinik world=``: ``pinik.solve(robot, target, world=world)`` (``self_collision=True``
  in part 2), seed i.
- rejection: what users do without ``world=``: ``pinik.solve`` with seeds i,
  i + 1000, ... until the answer passes the collision check above, at most 50
  tries; its time includes the checks. It runs the global search
  (``method="global search"``): a closed form gives the same answer for every
  seed, so new seeds would not draw new answers.
- pyroboplan: ``DifferentialIk`` with its collision model (same URDF, SRDF and
  obstacles), run by scripts/peers/pyroboplan_ik.py in pyroboplan's own
  environment; its answers are verified here like everyone else's.

Part 1 also counts all distinct collision-free solutions per target
(``all_solutions=True, world=world``) against the unconstrained count.

Usage:
    python scripts/bench_collision.py                  # the full benchmark (a few minutes)
    python scripts/bench_collision.py --quick          # a smoke run of every part
    python scripts/bench_collision.py --parts paths,transport
    python scripts/bench_collision.py --targets 200 --clutter-targets 50 --all-targets 5

With ``--parts``, the report and the JSON file hold those parts only (give
``--md``/``--out`` to keep the full report).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import platform
import subprocess
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from peers import obstacles  # scripts/peers/obstacles.py, shared with the pyroboplan runners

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
        if self.name in SRDF:
            pin.removeCollisionPairs(model, geom, str(srdf_path(self.robot, self.name)))
        else:
            drop_touching_pairs(model, geom, np.asarray(self.robot._reference, dtype=float))
        self.self_pairs = len(geom.collisionPairs)
        movable = [k for k, g in enumerate(geom.geometryObjects) if g.parentJoint != 0]
        for spec in self.obstacles:
            obj = obstacles.geometry_object(spec)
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


def drop_touching_pairs(model: pin.Model, geom: pin.GeometryModel, q: np.ndarray) -> None:
    """Without an SRDF, the pairs a setup assistant disables: shapes on one joint or on a
    joint and its parent ("adjacent"), and pairs in contact at the reference configuration
    ``q`` ("default")."""
    data, gdata = model.createData(), pin.GeometryData(geom)
    pin.updateGeometryPlacements(model, data, geom, gdata, q)
    drop = []
    for k, pair in enumerate(geom.collisionPairs):
        a = geom.geometryObjects[pair.first].parentJoint
        b = geom.geometryObjects[pair.second].parentJoint
        if a == b or model.parents[a] == b or model.parents[b] == a:
            drop.append((pair.first, pair.second))
        elif pin.computeCollision(geom, gdata, k):
            drop.append((pair.first, pair.second))
    for first, second in drop:  # by value: the vector's elements move as pairs go
        geom.removeCollisionPair(pin.CollisionPair(first, second))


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
                robot,
                target,
                tolerance=TOL,
                orientation_tolerance=TOL,
                seed=i + 1000 * k,
                method="global search",
            )
            if res.reached and checker.free(checker.full_q(res.best.q)):
                passed = True
                break
        times.append(time.perf_counter() - start)
        tries.append(k + 1)
        ok.append(passed and checker.accepts(res.best.q, M))
    return stats(times, ok) | {"ok": ok, "mean_tries": float(np.mean(tries))}


def _peer_job(checker: Checker) -> dict:
    """The model part of a pyroboplan peer job: URDF, SRDF, tip, locked joints, obstacles."""
    robot = checker.robot
    src = robot._source
    full = robot.full_model
    locked = {
        full.names[j]: [
            float(x) for x in checker.reference[full.idx_qs[j] : full.idx_qs[j] + full.nqs[j]]
        ]
        for j in robot._locked
    }
    return {
        "robot": checker.name,
        "urdf": src.path,
        "package_dirs": list(src.package_dirs),
        "srdf": str(srdf_path(robot, checker.name)),
        "tip": robot.tip,
        "locked": locked,
        "obstacles": checker.obstacles,
    }


def run_peer(python: Path, script: Path, job: dict, robot: pinik.Robot) -> dict | str:
    """Run a peer runner on ``job`` in pyroboplan's environment: its JSON, or why not."""
    if not Path(python).exists():
        return f"pyroboplan: not installed ({python} does not exist)"
    try:  # its progress lines go to our stderr
        proc = subprocess.run(
            [str(python), str(script)], input=json.dumps(job), stdout=subprocess.PIPE, text=True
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
    return result


def run_pyroboplan(python: Path, checker: Checker, poses: list[pin.SE3], seed: int) -> dict | str:
    """pyroboplan's DifferentialIk through the peer runner; a one-line note if it cannot run."""
    if not poses:
        return "pyroboplan: not run (--pyroboplan-targets 0)"
    job = _peer_job(checker) | {
        "targets": [M.homogeneous.tolist() for M in poses],
        "options": PYROBOPLAN_OPTIONS | {"seed": seed},
    }
    result = run_peer(python, PEER, job, checker.robot)
    if isinstance(result, str):
        return result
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
    out: dict = {
        "targets": len(poses),
        "in_shelf": int(sum(inside)),
        "notes": [],
        "self_pairs": checker.self_pairs,
        "obstacles": len(obstacles),
    }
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
    rows: dict[str, list] = {
        "unconstrained": [],
        "unconstrained_free": [],
        "free": [],
        "free_verified": [],
    }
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
        res = pinik.solve(
            robot, _target(M), all_solutions=True, tolerance=TOL, orientation_tolerance=TOL, seed=i
        )
        times["unconstrained"].append(time.perf_counter() - start)
        rows["unconstrained"].append(len(res.solutions))
        rows["unconstrained_free"].append(sum(checker.accepts(s.q, M) for s in res.solutions))
        if not use_world:
            continue
        start = time.perf_counter()
        res = pinik.solve(
            robot,
            _target(M),
            all_solutions=True,
            world=world,
            tolerance=TOL,
            orientation_tolerance=TOL,
            seed=i,
        )
        times["free"].append(time.perf_counter() - start)
        rows["free"].append(len(res.solutions))
        rows["free_verified"].append(sum(checker.accepts(s.q, M) for s in res.solutions))
    summary = {"targets": len(poses)}
    for key, values in rows.items():
        if values:
            summary[key] = {
                "mean": float(np.mean(values)),
                "min": int(np.min(values)),
                "max": int(np.max(values)),
            }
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
        row: dict = {
            "robot": name,
            "tip": tip,
            "targets": len(poses),
            "notes": [],
            "self_pairs": checker.self_pairs,
            "methods": {},
        }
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


# --------------------------------------------------------------- paths past obstacles
PATH_TOL, PATH_TOL_DEG = 1e-4, 0.1  # [m], [deg]: every point of a path
PATH_STEP = 0.12  # [rad] goal for the largest joint step of a path
MOTION_CHECK = 0.01  # [rad] largest joint step between the configurations checked in a motion
PATH_POINTS = {"square": 201, "circle": 200, "eight": 300}
DOWN = pin.rpy.rpyToMatrix(np.pi, 0.0, 0.0)  # the hand pointing down
BLOCK = 0.12  # [m] edge of the cube put where the unconstrained tunnel's elbow passes
BLOCK_AT = 0.5  # ... at this fraction of the path
ELBOW = "panda_joint4"  # its origin is the Panda's elbow
PEER_CARTESIAN = ROOT / "scripts" / "peers" / "pyroboplan_cartesian.py"
PEER_PLANNER = "pyroboplan CartesianPlanner"
PEER_WARM = "pyroboplan DifferentialIk warm-started"


def _curve(kind: str, n: int) -> np.ndarray:
    """``n`` points (n × 2) [m] equally spaced by arc length along a closed plane curve."""
    s = np.linspace(0.0, 1.0, 20001)
    a = 2 * np.pi * s
    if kind == "circle":  # radius 0.15 m
        uv = 0.15 * np.c_[np.cos(a), np.sin(a)]
    elif kind == "eight":  # 0.4 m × 0.2 m (a lemniscate of Gerono)
        uv = np.c_[0.2 * np.sin(a), 0.1 * np.sin(2 * a)]
    elif kind == "square":  # 0.3 m sides, from a corner
        corners = 0.15 * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 1]], dtype=float)
        t = 4 * s
        k = np.minimum(t.astype(int), 3)
        f = (t - k)[:, None]
        uv = corners[k] * (1 - f) + corners[k + 1] * f
    else:
        raise ValueError(kind)
    length = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(uv, axis=0), axis=1))]
    at = np.linspace(0.0, length[-1], n)
    return np.c_[np.interp(at, length, uv[:, 0]), np.interp(at, length, uv[:, 1])]


def path_points(kind: str, plane: str, n: int) -> np.ndarray:
    """Hand positions (n × 3) [m]: a vertical plane x = 0.5 m around (0.5, 0, 0.45) or a
    horizontal plane z = 0.3 m around (0.45, 0, 0.3)."""
    uv = _curve(kind, n)
    if plane == "vertical":
        return np.c_[np.full(n, 0.5), uv[:, 0], 0.45 + uv[:, 1]]
    return np.c_[0.45 + uv[:, 1], uv[:, 0], np.full(n, 0.3)]


def _box_distance(p: np.ndarray, centre: np.ndarray, half: float) -> float:
    """Distance of the point ``p`` to an axis-aligned cube [m]."""
    return float(np.linalg.norm(np.maximum(np.abs(p - centre) - half, 0.0)))


def check_path(checker: Checker, q: np.ndarray, poses: list[pin.SE3]) -> dict:
    """Pose errors, collisions at and between configurations, and joint steps of a path."""
    model = checker.robot.model
    pos, rot, hits, inside = [], [], 0, True
    for qi, M in zip(q, poses, strict=True):
        q_full = checker.full_q(qi)
        chain = q_full[checker.full_idx]
        inside &= bool(
            np.all(chain >= checker.lower - 1e-9) and np.all(chain <= checker.upper + 1e-9)
        )
        pin.framesForwardKinematics(checker.model, checker.data, q_full)
        F = checker.data.oMf[checker.tip]
        pos.append(np.linalg.norm(F.translation - M.translation))
        rot.append(np.linalg.norm(pin.log3(F.rotation.T @ M.rotation)))
        hits += not checker.free(q_full)
    motions, steps, checked = 0, [], 0
    for a, b in zip(q[:-1], q[1:]):
        delta = pin.difference(model, a, b)
        steps.append(float(np.abs(delta).max()))
        n = max(1, int(np.ceil(steps[-1] / MOTION_CHECK)))
        along = [pin.interpolate(model, a, b, k / n) for k in range(n + 1)]
        checked += n - 1
        motions += any(not checker.free(checker.full_q(x)) for x in along)
    pos_mm, rot_deg = float(np.max(pos) * 1e3), float(np.degrees(np.max(rot)))
    return {
        "points": len(q),
        "within": bool(pos_mm <= PATH_TOL * 1e3 and rot_deg <= PATH_TOL_DEG and inside),
        "max_position_mm": pos_mm,
        "max_orientation_deg": rot_deg,
        "inside_limits": inside,
        "colliding_configurations": int(hits),
        "colliding_motions": int(motions),
        "motion_checks": checked,
        "max_step": float(max(steps, default=0.0)),
    }


def _tracked(robot, targets, poses, checker, **kw) -> tuple[dict, np.ndarray]:
    start = time.perf_counter()
    res = pinik.track(robot, targets, seed=0, **kw)
    elapsed = time.perf_counter() - start
    row = check_path(checker, np.asarray(res.q), poses)
    return row | {"reached": bool(res.all_reached), "time_s": elapsed}, np.asarray(res.q)


def part_paths(args: argparse.Namespace) -> dict:
    """Paths past obstacles: the Panda's hand along 6D paths, a cube where the plain
    tunnel's elbow passes; pinik with and without the world, pyroboplan's Cartesian planner."""
    robot = pinik.load_robot("panda", tip="panda_hand")
    elbow = robot.model.getJointId(ELBOW)
    data = robot.model.createData()
    rows, jobs, notes = [], [], []
    warm = [pinik.Target.pose(p, DOWN) for p in path_points("circle", "vertical", 20)]
    pinik.track(robot, warm, seed=0)  # load the compiled kernels before timing
    for kind, n in PATH_POINTS.items():
        n = args.path_points or n
        for plane in ("vertical", "horizontal"):
            name = f"{kind} {plane}"
            print(f"  {name} ({n} points) ...", file=sys.stderr)
            points = path_points(kind, plane, n)
            targets = [pinik.Target.pose(p, DOWN) for p in points]
            poses = [pin.SE3(DOWN, p) for p in points]
            free_checker = Checker(robot, "panda")
            start = time.perf_counter()
            plain = pinik.track(robot, targets, seed=0)
            plain_time = time.perf_counter() - start
            pin.forwardKinematics(robot.model, data, plain.q[int(BLOCK_AT * (n - 1))])
            centre = data.oMi[elbow].translation.copy()
            block = {
                "name": "block",
                "type": "box",
                "size": [BLOCK] * 3,
                "position": [float(x) for x in centre],
                "rpy": [0.0, 0.0, 0.0],
            }
            world = pinik.World()
            world.add_box("block", [BLOCK] * 3, (centre, [0.0, 0.0, 0.0]))
            checker = Checker(robot, "panda", [block])
            row: dict = {
                "path": name,
                "points": n,
                "block_centre": block["position"],
                "block_to_hand_path_mm": 1e3
                * min(_box_distance(p, centre, BLOCK / 2) for p in points),
                "methods": {},
            }
            plain_row = check_path(checker, np.asarray(plain.q), poses)
            row["plain_free_without_block"] = (
                check_path(free_checker, np.asarray(plain.q), poses)["colliding_configurations"]
                == 0
            )
            row["methods"]["pinik track, no world"] = plain_row | {
                "reached": bool(plain.all_reached),
                "time_s": plain_time,
            }
            with_world, q = _tracked(
                robot,
                targets,
                poses,
                checker,
                world=world,
                tolerance=TOL,
                orientation_tolerance=TOL,
            )
            row["methods"]["pinik track world="] = with_world
            for method, m in row["methods"].items():
                print(
                    f"    {method}: within {m['within']}, {m['colliding_configurations']} / "
                    f"{m['colliding_motions']} collisions, step {m['max_step']:.3f}, "
                    f"{m['time_s']:.2f} s",
                    file=sys.stderr,
                )
            rows.append(row)
            jobs.append(
                {
                    "name": name,
                    "poses": [M.homogeneous.tolist() for M in poses],
                    "start": [float(x) for x in q[0]],
                    "q": q,
                    "obstacles": [block],
                    "checker": checker,
                }
            )
    if args.pyroboplan_paths:
        print("  pyroboplan CartesianPlanner ...", file=sys.stderr)
        notes += run_pyroboplan_paths(args, robot, rows, jobs)
    else:
        notes.append("pyroboplan: not run (--no-pyroboplan-paths)")
    return {"paths": rows, "notes": notes}


def _peer_path(checker: Checker, p: dict, poses: list[pin.SE3], points: int) -> dict:
    """A peer's (possibly partial) path, checked like pinik's."""
    nq = checker.robot.model.nq
    q = np.array(p["q"], dtype=float).reshape(-1, nq)
    m = check_path(checker, q, poses[: len(q)]) if len(q) else {"points": 0, "within": False}
    m["length_rad"] = _length(checker.robot, q) if len(q) else float("nan")
    return m | {
        "reached": bool(p["success"]) and len(q) == points,
        "time_s": float(p["time"]),
        "error": p["error"],
        "of": points,
    }


def run_pyroboplan_paths(args, robot: pinik.Robot, rows: list[dict], jobs: list[dict]) -> list[str]:
    """pyroboplan's CartesianPlanner, and its DifferentialIk warm-started from the previous
    answer, on every path (one peer run per path: each path has its own cube)."""
    for row, job in zip(rows, jobs, strict=True):
        checker = job["checker"]
        peer = _peer_job(checker) | {
            "paths": [{k: job[k] for k in ("name", "poses", "start")}],
            "options": PYROBOPLAN_OPTIONS | {"seed": args.seed},
        }
        result = run_peer(args.pyroboplan_python, PEER_CARTESIAN, peer, robot)
        if isinstance(result, str):
            return [result]
        p = result["paths"][0]
        poses = [pin.SE3(np.asarray(H, dtype=float)) for H in job["poses"]]
        generated = [pin.SE3(np.asarray(H, dtype=float)) for H in p["poses"]]
        m = _peer_path(checker, p, generated, len(poses))
        m["samples_off_the_points_mm"] = 1e3 * max(
            (np.linalg.norm(a.translation - b.translation) for a, b in zip(generated, poses)),
            default=0.0,
        )
        row["methods"][PEER_PLANNER] = m
        row["methods"][PEER_WARM] = _peer_path(checker, p["warm"], poses, len(poses))
        for method in (PEER_PLANNER, PEER_WARM):
            k = row["methods"][method]["points"]
            if k < len(poses):  # where it stopped: how close pinik's path is to a limit there
                margin = np.minimum(job["q"][k] - robot.lower, robot.upper - job["q"][k])
                row["methods"][method]["pinik_limit_margin_at_stop"] = float(margin.min())
        row["pyroboplan"] = result["pyroboplan"]
        for method in (PEER_PLANNER, PEER_WARM):
            m = row["methods"][method]
            print(
                f"    {method}: {row['path']}: {m['points']} of {m['of']} points, within "
                f"{m['within']}, {m.get('colliding_configurations')} / "
                f"{m.get('colliding_motions')} collisions, "
                f"step {m.get('max_step', float('nan')):.3f}, "
                f"{m['time_s']:.2f} s",
                file=sys.stderr,
            )
    return []


# --------------------------------------------------------------- narrow paths
NARROW_POINTS = 200
NARROW_TIME_LIMIT = 60.0  # [s] of every pinik run
NARROW_METHODS = ("pinik track(world=)", "pinik ladder", "pinik tunnel")
NARROW_STEP = float(np.radians(7.0))  # CppFlow's criterion: at most 7° per joint per step


def _box(name: str, size, centre) -> dict:
    return {
        "name": name,
        "type": "box",
        "size": [float(x) for x in size],
        "position": [float(x) for x in centre],
        "rpy": [0.0, 0.0, 0.0],
    }


def narrow_scenes(n: int) -> list[dict]:
    """The narrow paths: where the greedy tunnel is likely to paint itself into a corner."""
    x = np.linspace(0.3, 0.7, n)
    pillars = np.column_stack([x, 0.05 * np.sin(np.pi * (x - 0.3) / 0.1), np.full(n, 0.3)])
    line = np.column_stack([x, np.zeros(n), np.full(n, 0.3)])
    turn = np.radians(np.linspace(-175.0, 175.0, n))
    tiago_tip = pin.SE3(
        np.array(
            [
                [0.98885, 0.12246, 0.0847319],
                [0.056622, 0.217066, -0.974513],
                [-0.137731, 0.968445, 0.207712],
            ]
        ),
        np.array([0.8545, 0.0, 0.7137]),
    )
    tiago_tip.rotation = pin.Quaternion(tiago_tip.rotation).normalized().matrix()
    shelf_y = np.linspace(-0.2, 0.2, n)
    return [
        {
            "name": "slalom between pillars",
            "robot": ("panda", "panda_hand"),
            "poses": [pin.SE3(DOWN, p) for p in pillars],
            "obstacles": [
                _box(f"pillar{k}", (0.05, 0.05, 0.5), (xc, 0.17 * (-1) ** (k + 1), 0.25))
                for k, xc in enumerate((0.35, 0.45, 0.55, 0.65))
            ],
            "about": "the hand weaves a sine (±5 cm, period 0.2 m) at z = 0.3 m between four "
            "0.05 × 0.05 × 0.5 m pillars alternating at y = ±0.17 m",
        },
        {
            "name": "under two blocks",
            "robot": ("panda", "panda_hand"),
            "poses": [pin.SE3(DOWN, p) for p in line],
            "obstacles": [
                _box("left", (0.25, 0.4, 0.5), (0.325, 0.32, 0.8)),
                _box("right", (0.25, 0.4, 0.5), (0.675, -0.32, 0.8)),
            ],
            "about": "a 0.4 m line at z = 0.3 m under two 0.25 × 0.4 × 0.5 m blocks from "
            "z = 0.55 m, one on each side of it and at each end",
        },
        {
            "name": "hand turning 350°",
            "robot": ("panda", "panda_hand"),
            "poses": [
                pin.SE3(pin.rpy.rpyToMatrix(0, 0, a) @ DOWN, np.array([0.45, y, 0.35]))
                for a, y in zip(turn, np.linspace(-0.05, 0.05, n))
            ],
            "obstacles": [_box("table", (1.2, 1.2, 0.05), (0.4, 0.0, -0.03))],
            "about": "the hand (pointing down) turns from −175° to +175° about the vertical "
            "over 0.1 m: more than joint 7's 332° range, close to the limits throughout",
        },
        {
            "name": "Tiago along a shelf",
            "robot": ("tiago", "arm_tool_link"),
            "poses": [
                pin.SE3(tiago_tip.rotation, tiago_tip.translation + np.array([0.0, y, 0.0]))
                for y in shelf_y
            ],
            "obstacles": [
                _box("board above", (0.4, 1.0, 0.02), (0.955, 0.0, 0.8337)),
                _box("board below", (0.4, 1.0, 0.02), (0.955, 0.0, 0.5937)),
            ],
            "about": "Tiago's arm with its torso lift (8 joints, a Fetch-like arm) along a "
            "0.4 m line between two shelf boards 0.24 m apart, the tool's pose fixed",
        },
    ]


def _length(robot: pinik.Robot, q: np.ndarray) -> float:
    """The path's length in joint space: the sum of its steps' norms [rad]."""
    return float(
        sum(np.linalg.norm(pin.difference(robot.model, a, b)) for a, b in zip(q[:-1], q[1:]))
    )


def part_narrow(args: argparse.Namespace) -> dict:
    """Narrow paths: pinik's ladder, its tunnel and track's default, pyroboplan's planner."""
    rows, notes = [], []
    n = args.narrow_points or NARROW_POINTS
    robots: dict = {}
    for scene in narrow_scenes(n):
        name, tip = scene["robot"]
        if (name, tip) not in robots:
            robots[name, tip] = pinik.load_robot(name, tip=tip)
            warm = scene["poses"][:3]
            pinik.track(robots[name, tip], [pinik.Target.pose(M) for M in warm], seed=0)
        robot = robots[name, tip]
        print(f"  {scene['name']} ({n} points) ...", file=sys.stderr)
        world = pinik.World()
        for o in scene["obstacles"]:
            world.add_box(o["name"], o["size"], (o["position"], o["rpy"]))
        # the world's collision model is built (and kept) before any method is timed
        pinik.track(robot, [pinik.Target.pose(M) for M in scene["poses"][:3]], world=world)
        checker = Checker(robot, name, scene["obstacles"])
        poses = scene["poses"]
        targets = [pinik.Target.pose(M) for M in poses]
        row: dict = {"path": scene["name"], "robot": name, "about": scene["about"], "methods": {}}
        kept = None
        for method, ladder in zip(NARROW_METHODS, ("auto", "always", "never")):
            start = time.perf_counter()
            res = pinik.track(
                robot,
                targets,
                seed=args.seed,
                world=world,
                ladder=ladder,
                tolerance=TOL,
                orientation_tolerance=TOL,
                time_limit=NARROW_TIME_LIMIT,
            )
            elapsed = time.perf_counter() - start
            q = np.asarray(res.q)
            m = check_path(checker, q, poses) | {
                "reached": bool(res.all_reached),
                "of": len(poses),
                "time_s": elapsed,
                "length_rad": _length(robot, q),
                "status": res.status,
                "search": res.method,
                "breaks": [b.to_dict() for b in res.breaks],
            }
            row["methods"][method] = m
            kept = q if kept is None else kept
            print(
                f"    {method}: {res.status} ({res.method}), within {m['within']}, "
                f"{m['colliding_configurations']} / {m['colliding_motions']} collisions, step "
                f"{m['max_step']:.3f}, length {m['length_rad']:.2f}, {elapsed:.2f} s",
                file=sys.stderr,
            )
        if args.pyroboplan_paths and name in SRDF:
            job = {
                "name": scene["name"],
                "poses": [M.homogeneous.tolist() for M in poses],
                "start": [float(x) for x in kept[0]],
                "q": kept,
                "obstacles": scene["obstacles"],
                "checker": checker,
            }
            notes += run_pyroboplan_paths(args, robot, [row], [job])
        elif name not in SRDF:
            row["peer_note"] = "pyroboplan needs an SRDF; example-robot-data ships none for it"
        rows.append(row)
    return {"paths": rows, "notes": sorted(set(notes))}


def md_narrow(p: dict) -> str:
    """The narrow-paths section."""
    methods = [*NARROW_METHODS, PEER_PLANNER, PEER_WARM]
    label = {
        "pinik track(world=)": 'pinik `track(world=)` (its default, `ladder="auto"`)',
        "pinik ladder": 'pinik `track(world=, ladder="always")`',
        "pinik tunnel": 'pinik `track(world=, ladder="never")` (the tunnel alone)',
        PEER_PLANNER: "pyroboplan `CartesianPlanner`",
        PEER_WARM: "pyroboplan `DifferentialIk` from the previous answer",
    }
    lines = [
        "### Narrow paths (CppFlow's criteria)",
        "",
        "| method | paths meeting every criterion | median time per path [s] "
        "| median on the Panda's paths [s] |",
        "|---|---|---|---|",
    ]
    for method in methods:
        ms = [r["methods"][method] for r in p["paths"] if method in r["methods"]]
        if not ms:
            continue
        good = sum(meets_path_goals(m, NARROW_STEP) for m in ms)
        median = float(np.median([m["time_s"] for m in ms]))
        panda = [
            r["methods"][method]["time_s"]
            for r in p["paths"]
            if method in r["methods"] and r["robot"] == "panda"
        ]
        on_panda = f"{float(np.median(panda)):.2f}" if panda else "–"
        lines.append(f"| {label[method]} | {good} / {len(ms)} | {median:.2f} | {on_panda} |")
    lines += [
        "",
        "| path | method | status (search) | points | within 0.1 mm / 0.1° | colliding "
        "configurations / motions | largest joint step [rad] | length [rad] | time [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in p["paths"]:
        for method in methods:
            m = r["methods"].get(method)
            if m is None:
                continue
            points = f"{m.get('points', 0)}" + (
                f" of {m['of']}" if m.get("of", m.get("points")) != m.get("points") else ""
            )
            if not m.get("points"):
                lines.append(
                    f"| {r['path']} | {label[method]} | – | {points} | – | – | – | – | "
                    f"{m['time_s']:.2f} |"
                )
                continue
            status = f"{m['status']} ({m['search']})" if "status" in m else "–"
            hits = f"{m['colliding_configurations']} / {m['colliding_motions']}"
            step = f"{m['max_step']:.3f}"
            length = m.get("length_rad", float("nan"))
            lines.append(
                f"| {r['path']} | {label[method]} | {status} | {points} | "
                f"{'yes' if m['within'] else '**no**'} | "
                f"{f'**{hits}**' if hits != '0 / 0' else hits} | "
                f"{step if m['max_step'] <= NARROW_STEP else f'**{step}**'} | "
                f"{length:.2f} | {m['time_s']:.2f} |"
            )
    lines.append("")
    for r in p["paths"]:
        lines.append(f"- {r['path']} ({r['robot']}): {r['about']}.")
        if r.get("peer_note"):
            lines.append(f"  pyroboplan: not run ({r['peer_note']}).")
        for method in NARROW_METHODS:
            breaks = r["methods"][method]["breaks"]
            if breaks:
                first = breaks[0]
                lines.append(
                    f"  {label[method]}: {len(breaks)} break(s), the first at point "
                    f"{first['index']}: {first['reason']} ({first['detail']})."
                )
    lines += _notes(p["notes"])
    lines += [
        "",
        f"Criteria (CppFlow's): every point within 0.1 mm and 0.1° by Pinocchio's FK on the full "
        f"URDF model, inside the joint limits, at most 7° ({NARROW_STEP:.4f} rad) per joint per "
        "step, and no self or environment collision at any point or at configurations "
        f"interpolated between consecutive points at most {MOTION_CHECK} rad apart, checked "
        "with plain Pinocchio + coal (full collision meshes; the Panda's SRDF pairs removed; "
        "Tiago has no SRDF: pairs on one link or on a joint and its parent, and pairs in "
        "contact at its reference configuration, are left out). pinik runs with "
        f"`tolerance=1e-5, orientation_tolerance=1e-5, seed={0}`, time limit "
        f"{NARROW_TIME_LIMIT:.0f} s. A length is the sum of the steps' norms in joint space. "
        "pyroboplan starts from pinik's default path's first configuration.",
    ]
    return "\n".join(lines)


# --------------------------------------------------------------- transport
OVERLAP_GOAL = 1e-3  # [m] largest overlap of any pair of a transport
TRANSPORT_STEP = 0.25  # [rad] goal for the largest joint step of a carry
WALK = 0.05  # [rad] largest joint step between the configurations the independent walk checks


class TransportChecker:
    """Independent walk of a transport: the arm's and the hand's collision geometry placed
    by Pinocchio, the held object as a coal cylinder at its grasp on the arm's tip frame,
    and the table and floor as coal boxes built here from the data set's numbers.

    Pair kinds: arm (moving links) / hand / object against table and floor, the object
    against the arm's links, the hand against the arm's links that move against it.
    """

    KINDS = ("arm-world", "hand-world", "object-world", "object-arm", "hand-arm")

    def __init__(self, rig, data, floor: float | None) -> None:
        self.rig, self.model = rig, rig.model
        self.n_arm = rig.arm.geometry("collision").ngeoms
        self.tip = self.model.getFrameId(rig.arm.tip)
        self.boxes = self._obstacles(data, floor)

    @staticmethod
    def _obstacles(data, floor: float | None) -> list[tuple[str, coal.Box, pin.SE3]]:
        """Table (0.1 m wider than the area on each side, from its top down to the floor, or
        0.05 m thick) and floor (4 m square, 0.05 m thick), in the arm's base frame."""
        t = data.table
        top = float(t.height)
        thickness = top - floor if floor is not None else 0.05
        into = data.base.inverse()
        out = [
            (
                "table",
                coal.Box(t.size[0] + 0.2, t.size[1] + 0.2, thickness),
                into * pin.SE3(np.eye(3), np.array([*t.center, top - thickness / 2])),
            )
        ]
        if floor is not None:
            under = data.base.translation
            out.append(
                (
                    "floor",
                    coal.Box(4.0, 4.0, 0.05),
                    into * pin.SE3(np.eye(3), np.array([under[0], under[1], floor - 0.025])),
                )
            )
        return out

    def walk(self, res) -> dict:
        """Worst overlap [m] per pair kind over the grasp, every carried point and the
        configurations between them (≤ 0.05 rad apart), and the largest joint step [rad]."""
        rig, model = self.rig, self.model
        geom = pin.GeometryModel()
        for o in rig.collision_model.geometryObjects:
            geom.addGeometryObject(pin.GeometryObject(o))
        frame = model.frames[self.tip]
        cylinder = coal.Cylinder(float(res.obj.radius), float(res.obj.length))
        held = geom.addGeometryObject(
            pin.GeometryObject(
                "held", frame.parentJoint, frame.placement * res.carry_tool, cylinder
            )
        )
        world = [
            geom.addGeometryObject(pin.GeometryObject(f"world/{n}", 0, M, shape))
            for n, shape, M in self.boxes
        ]
        joints = [int(o.parentJoint) for o in geom.geometryObjects]
        arm, hand = range(self.n_arm), range(self.n_arm, held)
        pairs = [("arm-world", a, w) for a in arm if joints[a] != 0 for w in world]
        pairs += [("hand-world", h, w) for h in hand for w in world]
        pairs += [("object-world", held, w) for w in world]
        pairs += [("object-arm", a, held) for a in arm]
        pairs += [("hand-arm", a, h) for h in hand for a in arm if joints[a] != frame.parentJoint]
        for _, a, b in pairs:
            geom.addCollisionPair(pin.CollisionPair(a, b))
        mdata, gdata = model.createData(), geom.createData()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            for request in gdata.distanceRequests:
                request.enable_signed_distance = True
        arm_model = rig.arm.model
        q = np.asarray(res.path.q)
        walked = [q[0]]
        for a, b in zip(q[:-1], q[1:]):
            n = max(1, int(np.ceil(np.abs(pin.difference(arm_model, a, b)).max() / WALK)))
            walked += [pin.interpolate(arm_model, a, b, k / n) for k in range(1, n + 1)]
        worst = dict.fromkeys(self.KINDS, 0.0)
        for qa in walked:
            pin.computeDistances(model, mdata, geom, gdata, np.concatenate([qa, res.grasp.q]))
            for (kind, _, _), r in zip(pairs, gdata.distanceResults, strict=True):
                worst[kind] = max(worst[kind], -r.min_distance)
        steps = [np.abs(pin.difference(arm_model, a, b)).max() for a, b in zip(q[:-1], q[1:])]
        return {
            "overlaps_mm": {k: v * 1e3 for k, v in worst.items()},
            "configurations": len(walked),
            "max_step": float(max(steps, default=0.0)),
        }


def part_transport(args: argparse.Namespace) -> list[dict]:
    """Transport: every task of data sets I and II as ``pinik demo`` runs it, walked twice."""
    from pinik.apps.datasets import load_dataset, world_of
    from pinik.apps.rig import attach_hand, base_bottom
    from pinik.apps.transport import collision_report, transport

    rig = attach_hand(pinik.load_robot("paper_arm"), pinik.load_hand("human_hand"))
    rows = []
    for name in ("I", "II"):
        data = load_dataset(name)
        obj = pinik.Cylinder(radius=0.03, length=data.object_height)
        floor = data.base.translation[2] + base_bottom(rig.arm)
        floor = floor if floor < data.table.height else None
        world = world_of(data, floor=floor, base_frame=True)
        checker = TransportChecker(rig, data, floor)
        for i, trajectory in enumerate(list(data.trajectories)[: args.transport_tasks]):
            points = data.in_base_frame(trajectory.points)
            start = time.perf_counter()
            res = transport(rig, obj, points, world=world, seed=args.seed + i)
            elapsed = time.perf_counter() - start
            report = res.report if res.report is not None else collision_report(rig, res)
            row: dict = {
                "dataset": name,
                "task": trajectory.name,
                "kind": trajectory.kind,
                "points": len(points),
                "done": res.ok,
                "failed": res.failed,
                "reason": res.reason,
                "time_s": elapsed,
                "configurations": report.configurations,
                "overlaps_mm": {k: v * 1e3 for k, v in report.overlaps.items()},
                "max_step": None if res.path is None else float(res.path.max_joint_step),
            }
            if res.path is not None and res.carry_tool is not None and res.grasp is not None:
                row["independent"] = checker.walk(res)
            rows.append(row)
            worst = max(row["overlaps_mm"].values(), default=0.0)
            print(
                f"  {name} {trajectory.name}: {'done' if res.ok else res.failed}, "
                f"{row['configurations']} configurations, worst {worst:.2f} mm, "
                f"{elapsed:.1f} s",
                file=sys.stderr,
            )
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


PATH_LABELS = {
    "pinik track world=": "pinik `track(world=)`",
    "pinik track, no world": "pinik `track`, no world",
    PEER_PLANNER: "pyroboplan `CartesianPlanner`",
    PEER_WARM: "pyroboplan `DifferentialIk` from the previous answer",
}


def meets_path_goals(m: dict, step: float = PATH_STEP) -> bool:
    """Every point reached within 0.1 mm / 0.1°, no collision, joint steps ≤ ``step`` [rad]
    (0.12 rad; the narrow paths take CppFlow's 7° per joint, :data:`NARROW_STEP`)."""
    return bool(
        m.get("points")
        and m["points"] == m.get("of", m["points"])
        and m["within"]
        and not m["colliding_configurations"]
        and not m["colliding_motions"]
        and m["max_step"] <= step
    )


def path_summary(p: dict) -> list[dict]:
    """Per method over every path: paths meeting the goals, collisions, steps, times."""
    out = []
    for method in PATH_LABELS:
        ms = [r["methods"][method] for r in p["paths"] if method in r["methods"]]
        if not ms:
            continue
        done = [m for m in ms if m.get("points")]
        out.append(
            {
                "method": method,
                "paths": len(ms),
                "meet_goals": sum(meets_path_goals(m) for m in ms),
                "points": sum(m.get("points", 0) for m in ms),
                "of": sum(m.get("of", m.get("points", 0)) for m in ms),
                "within": sum(bool(m.get("within")) for m in ms),
                "colliding_configurations": sum(m["colliding_configurations"] for m in done),
                "colliding_motions": sum(m["colliding_motions"] for m in done),
                "max_step": max((m["max_step"] for m in done), default=float("nan")),
                "max_position_mm": max((m["max_position_mm"] for m in done), default=float("nan")),
                "max_orientation_deg": max(
                    (m["max_orientation_deg"] for m in done), default=float("nan")
                ),
                "median_time_s": float(np.median([m["time_s"] for m in ms])),
            }
        )
    return out


def md_path_summary(p: dict) -> list[str]:
    """The per-method summary table of the paths (also the README's)."""
    rows = path_summary(p)
    base = next((r["median_time_s"] for r in rows if r["method"] == "pinik track world="), None)
    lines = [
        "| method | paths meeting every goal | points solved | max error [mm] / [°] | "
        "colliding configurations / motions | largest joint step [rad] | median time per "
        "path [s] | its time / pinik `world=` |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ratio = (
            "–"
            if base is None or r["method"] == "pinik track world="
            else (f"{r['median_time_s'] / base:.2f}")
        )
        lines.append(
            f"| {PATH_LABELS[r['method']]} | {r['meet_goals']} / {r['paths']} | "
            f"{r['points']} / {r['of']} | {r['max_position_mm']:.4f} / "
            f"{r['max_orientation_deg']:.4f} | {r['colliding_configurations']} / "
            f"{r['colliding_motions']} | {r['max_step']:.3f} | {r['median_time_s']:.2f} | {ratio} |"
        )
    return lines


def md_paths(p: dict) -> str:
    """The paths-past-obstacles section."""
    lines = [
        "### Paths past obstacles (Panda `panda_hand` pointing down, a 0.12 m cube where the "
        "unconstrained tunnel's elbow passes)",
        "",
        *md_path_summary(p),
        "",
        "| path | method | points | every point within 0.1 mm / 0.1° (max [mm] / [°]) | "
        "colliding configurations / motions | largest joint step [rad] | time [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in p["paths"]:
        for method, m in r["methods"].items():
            points = f"{m['points']}" + (
                f" of {m['of']}" if m.get("of", m["points"]) != m["points"] else ""
            )
            if not m.get("points"):
                lines.append(
                    f"| {r['path']} | {PATH_LABELS[method]} | {points} | – | – | – | "
                    f"{m['time_s']:.2f} |"
                )
                continue
            within = "yes" if m["within"] else "**no**"
            bad = m["colliding_configurations"] or m["colliding_motions"]
            hits = f"{m['colliding_configurations']} / {m['colliding_motions']}"
            step = f"{m['max_step']:.3f}"
            lines.append(
                f"| {r['path']} | {PATH_LABELS[method]} | {points} | {within} "
                f"({m['max_position_mm']:.4f} / {m['max_orientation_deg']:.4f}) | "
                f"{f'**{hits}**' if bad else hits} | "
                f"{step if m['max_step'] <= PATH_STEP else f'**{step}**'} | {m['time_s']:.2f} |"
            )
    near = [r["block_to_hand_path_mm"] for r in p["paths"]]
    lines += [
        "",
        "- Paths: a square (0.3 m sides), a circle (r = 0.15 m) and a figure eight "
        "(0.4 m × 0.2 m), points equally spaced along them, in the vertical plane x = 0.5 m "
        "around (0.5, 0, 0.45) and the horizontal plane z = 0.3 m around (0.45, 0, 0.3); the "
        "hand's orientation rpy (π, 0, 0) throughout.",
        "- The cube: centred on the elbow (`panda_joint4`'s origin) of the unconstrained "
        f"path at its middle point, {min(near):.0f}–{max(near):.0f} mm from the hand's path. "
        "Without the cube the unconstrained paths are free of collisions: "
        f"{'yes' if all(r['plain_free_without_block'] for r in p['paths']) else 'no'}.",
    ]
    peer = [r["methods"].get(PEER_PLANNER) for r in p["paths"]]
    if any(peer):
        off = max(m.get("samples_off_the_points_mm", 0.0) for m in peer if m)
        margins = [
            m["pinik_limit_margin_at_stop"]
            for r in p["paths"]
            for k, m in r["methods"].items()
            if "pinik_limit_margin_at_stop" in m
        ]
        stops = (
            f" Where it stops, pinik's collision-free path has a joint within {max(margins):.3f} "
            "rad of its limit (`DifferentialIk` checks the limits only once it has converged)."
            if margins
            else ""
        )
        lines.append(
            f"- pyroboplan {p['paths'][0].get('pyroboplan', '')}: `CartesianPlanner` with "
            "`DifferentialIk` on the same collision model (SRDF pairs, the cube; the IK "
            "options of the clutter part). Its segments are timed 1 s each and sampled once a "
            f"second, so its samples are the path's points (within {off:.1e} mm). It starts "
            "from the path's first configuration in pinik's collision-free path, each sample's "
            "IK from the last iterate of the previous sample's first try (`DifferentialIk` "
            "updates its start in place), rejects answers in collision (random restarts) and "
            "checks nothing between answers. The second pyroboplan row runs the same "
            "`DifferentialIk` from the previous answer. A path stops at the first point it "
            "cannot solve." + stops
        )
    lines += _notes(p["notes"])
    lines += [
        "",
        "Checked here on the full URDF model with plain Pinocchio + coal: each configuration's "
        "hand pose by FK; collisions (full collision meshes, SRDF pairs removed, the cube against "
        "every moving link) at every configuration and at configurations interpolated between "
        f"consecutive ones at most {MOTION_CHECK} rad apart (a colliding motion: one with any "
        "configuration along it, its ends included, in collision). pinik `track(world=)` "
        "runs with `tolerance=1e-5, orientation_tolerance=1e-5`, the plain tunnel with its "
        "defaults; `seed=0`. Goals: "
        f"every point within 0.1 mm / 0.1°, no collision, largest joint step ≤ {PATH_STEP} rad; "
        "the unconstrained tunnel is expected to collide.",
    ]
    return "\n".join(lines)


KIND_ORDER = ("arm-world", "hand-world", "object-world", "object-arm", "hand-arm", "arm-arm")


def md_transport(rows: list[dict]) -> str:
    """The transport section."""
    lines = [
        "### Transport (data sets I and II, paper arm + human hand, `pinik demo`'s tasks)",
        "",
        "| data set | task | kind | result | configurations walked | worst overlap [mm] "
        "arm-world / hand-world / object-world / object-arm / hand-arm / arm-arm | "
        "independent walk [mm] (same kinds, no arm-arm) | largest joint step [rad] | time [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        o = r["overlaps_mm"]
        pinik_kinds = " / ".join(f"{o[k]:.2f}" if k in o else "–" for k in KIND_ORDER)
        ind = r.get("independent")
        ind_text = (
            "–"
            if ind is None
            else " / ".join(f"{ind['overlaps_mm'][k]:.2f}" for k in TransportChecker.KINDS)
        )
        result = "done" if r["done"] else f"impossible ({r['failed']})"
        step = "–" if r["max_step"] is None else f"{r['max_step']:.3f}"
        lines.append(
            f"| {r['dataset']} | {r['task']} | {r['kind']} | {result} | {r['configurations']} | "
            f"{pinik_kinds} | {ind_text} | {step} | {r['time_s']:.1f} |"
        )
    done = [r for r in rows if r["done"]]
    worst = max((max(r["overlaps_mm"].values(), default=0.0) for r in done), default=0.0)
    ind_worst = max(
        (max(r["independent"]["overlaps_mm"].values()) for r in done if "independent" in r),
        default=0.0,
    )
    agree = max(
        (
            abs(r["independent"]["overlaps_mm"][k] - r["overlaps_mm"].get(k, 0.0))
            for r in rows
            if "independent" in r
            for k in TransportChecker.KINDS
        ),
        default=0.0,
    )
    same_count = all(
        r["independent"]["configurations"] == r["configurations"]
        for r in rows
        if "independent" in r
    )
    lines += [
        "",
        f"- {len(done)} of {len(rows)} tasks done, {len(rows) - len(done)} reported impossible; "
        f"over the done tasks: worst overlap {worst:.2f} mm (independent walk {ind_worst:.2f} mm), "
        f"largest joint step {max((r['max_step'] for r in done), default=0.0):.3f} rad, "
        f"{sum(r['configurations'] for r in done)} configurations walked; "
        f"{sum(r['time_s'] for r in rows):.0f} s in all.",
        f"- The two walks agree within {agree:.3f} mm on every pair kind of every walked task"
        f"{'' if same_count else ' (their configuration counts differ)'}.",
    ]
    for r in rows:
        if not r["done"]:
            lines.append(f"- {r['dataset']} {r['task']}: {r['failed']} stage: {r['reason']}")
    lines += [
        "",
        "Worst overlap: from `pinik.apps.transport.collision_report` (the grasp, every carried "
        "point "
        "and configurations between them at most 0.05 rad apart; 0: the shapes never overlap). "
        "The independent walk, written here with plain Pinocchio + coal, checks the same "
        "configurations: the arm's and the hand's URDF collision geometry placed by Pinocchio, "
        "the object as a coal cylinder at its grasp on the arm's tip frame, the table and the "
        "floor as coal boxes built from the data set's numbers. Goals: every done task "
        f"≤ {OVERLAP_GOAL * 1e3:.0f} mm of overlap, largest joint step ≤ {TRANSPORT_STEP} rad; "
        "every other task reported impossible with its reason.",
    ]
    return "\n".join(lines)


def _strip(obj):
    """The results without per-target lists (for the JSON file's summary)."""
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items() if k != "ok"}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


PARTS = ("clutter", "self", "paths", "narrow", "transport")


def _parts(text: str) -> list[str]:
    parts = [p.strip() for p in text.split(",") if p.strip()]
    unknown = [p for p in parts if p not in PARTS]
    if unknown or not parts:
        raise argparse.ArgumentTypeError(
            f"parts are a comma-separated subset of {','.join(PARTS)}, got {text!r}"
        )
    return [p for p in PARTS if p in parts]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--parts",
        type=_parts,
        default=list(PARTS),
        help=f"which parts to run, comma-separated (default {','.join(PARTS)})",
    )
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
    parser.add_argument(
        "--path-points",
        type=int,
        default=None,
        help="points of every path (default: square 201, circle 200, eight 300)",
    )
    parser.add_argument(
        "--narrow-points",
        type=int,
        default=None,
        help=f"points of every narrow path (default {NARROW_POINTS})",
    )
    parser.add_argument(
        "--no-pyroboplan-paths",
        dest="pyroboplan_paths",
        action="store_false",
        help="do not run pyroboplan's Cartesian planner on the paths",
    )
    parser.add_argument(
        "--transport-tasks",
        type=int,
        default=None,
        help="tasks of each data set to run (default all)",
    )
    parser.add_argument(
        "--pyroboplan-python",
        type=Path,
        default=PYROBOPLAN_PYTHON,
        help="python of the environment with pyroboplan installed",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="a smoke run of every part")
    parser.add_argument("--out", type=Path, default=Path("out/bench_collision.json"))
    parser.add_argument("--md", type=Path, default=Path("docs/bench_collision.md"))
    args = parser.parse_args(argv)
    if args.quick:
        args.targets, args.clutter_targets, args.all_targets = 10, 10, 2
        args.path_points, args.transport_tasks = 100, 2
        args.narrow_points = 60
    if args.path_points is not None and not 2 <= args.path_points:
        parser.error("--path-points must be at least 2")
    started = time.perf_counter()
    results: dict = {}
    sections: list[str] = []
    seconds: dict[str, float] = {}
    runs = {
        "clutter": ("Panda in clutter", part_clutter, md_clutter),
        "self": ("self-collision only", part_self, md_self),
        "paths": ("paths past obstacles", part_paths, md_paths),
        "narrow": ("narrow paths", part_narrow, md_narrow),
        "transport": ("transport", part_transport, md_transport),
    }
    for part in args.parts:
        title, run, md = runs[part]
        print(f"{title} ...", file=sys.stderr)
        began = time.perf_counter()
        results[part] = run(args)
        seconds[part] = time.perf_counter() - began
        sections.append(md(results[part]))
    command = "python scripts/bench_collision.py " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    rows = [results.get("clutter"), *results.get("self", [])]
    peer = next((m for r in rows if r for k, m in r["methods"].items() if k == "pyroboplan"), None)
    peer_text = f", pyroboplan {peer['version']} (Pinocchio {peer['pinocchio']})" if peer else ""
    took = ", ".join(f"{p} {t:.0f} s" for p, t in seconds.items())
    text = (
        f"Command: `{command.strip()}` ({platform.machine()}, Python {platform.python_version()}, "
        f"Pinocchio {pin.__version__}, pinik {pinik.__version__}{peer_text}; "
        f"{time.perf_counter() - started:.0f} s: {took}).\n\n" + "\n\n".join(sections)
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
        "parts": args.parts,
        "seconds": seconds,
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
