"""Benchmark pinik's inverse kinematics against its peers, side by side in one run.

Five parts, each printed as a Markdown table (and saved to out/bench_ik.json):

1. Single solution, TRAC-IK's protocol: random joint configurations within the
   limits → forward kinematics → IK with no start configuration, 6D tolerance
   1e-5 (m and rad), on the UR5 (tool0), Panda (panda_hand), xArm7, Kinova
   (continuous joints) and TALOS arm. Same targets for pinik, roboticstoolbox's
   C++ ``ik_LM`` (``tol=1e-10``, its default restarts) and IKPy. A peer's answer
   counts only if Pinocchio's FK puts it within 1e-5 of the target and inside the
   joint limits. Times are per call, the target given as a 4x4 matrix (pinik's
   time includes building its Target from it).
2. All solutions on the UR5 against the analytic solution set of
   ``ur-analytic-ik`` (compared modulo 2π; its base is URDF ``base_link`` turned
   by Rz(π)).
3. The paper's arm with upright targets at 20 places in its workspace: distinct
   verified solutions (u = 0.2 rad) and time per place (the paper: 20–80
   solutions in 15–60 s).
4. All solutions of Panda 6D and position targets (FK of random configurations)
   against time: for each ``time_limit`` (and none), the solutions found, the
   elapsed time of every call against its limit, and the recall of the union of
   20 runs without a limit (other seeds): a solution of the union counts as
   recalled when one of the run's solutions lies within ``distinct`` of it. A 6D
   target of the 7-joint Panda has a 1-D set of solutions and a position target
   a 4-D one: the distinct solutions are a covering of that set at spacing
   ``distinct``, and the union of 20 runs is a denser covering than any one run.

5. All solutions of decomposable 6-joint arms against the analytic peers, on the same
   N targets per arm (FK of random configurations within the limits, fixed seed): UR5
   and UR10 (example-robot-data, tool0) and the four industrial arms of models/arms
   (ABB IRB 120, KUKA KR 6 R900 sixx, FANUC LR Mate 200iD, Stäubli TX2-60). Peers:
   EAIK (built from the Pinocchio model's joint axes and origins at q = 0, checked by
   FK; its kinematic family is reported) and ur-analytic-ik on the URs. pinik's ways:
   ``solve(all_solutions=True, method="global search")``, the default
   ``solve(all_solutions=True)`` and one solution ``solve()``. The set is the union of
   the peers' exact solutions, every turn inside the limits (joints of a full turn or
   more compared modulo 2π), clustered at ``distinct``; reported per arm and way: recall
   of that set (and one to one: each solution found counts for one member at most),
   solutions outside it, the largest pose error by Pinocchio's FK, median
   and p95 time per target and the median's ratio to EAIK's in the same run, and the
   first call in a fresh process.

Usage:
    python scripts/bench_ik.py                      # the full benchmark (a few minutes)
    python scripts/bench_ik.py --targets 200 --ikpy-targets 50 --all-targets 50
    python scripts/bench_ik.py --parts all panda    # only parts 2 and 4
    python scripts/bench_ik.py --parts analytic --analytic-targets 50 --no-cold
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.optimize import linear_sum_assignment

import pinik

TOL = 1e-5
PARTS = ("single", "all", "paper", "panda", "analytic")
ROBOTS = [
    ("ur5", "tool0"),
    ("panda", "panda_hand"),
    ("xarm7", None),
    ("kinova", "j2s6s200_end_effector"),
    ("talos_arm", "arm_left_7_link"),
]


# --------------------------------------------------------------- peers
def rtb_solver(robot: pinik.Robot):
    """roboticstoolbox ETS built from the same Pinocchio chain, or None if not installed."""
    try:
        from roboticstoolbox import ET, ETS
    except ImportError:
        return None
    chain = robot.chain
    ets = ETS()
    for k in range(robot.dof):
        T = np.eye(4)
        T[:3, :3] = chain.links[k, :9].reshape(3, 3)
        T[:3, 3] = chain.links[k, 9:]
        ets = ets * ET.SE3(T)
        axis, prismatic = chain.axes[k, :3], chain.axes[k, 3] > 0.5
        qlim = [robot.lower[k], robot.upper[k]]
        i = int(np.argmax(np.abs(axis)))
        if abs(abs(axis[i]) - 1) < 1e-12 and axis[i] > 0:
            make = (ET.tx, ET.ty, ET.tz)[i] if prismatic else (ET.Rx, ET.Ry, ET.Rz)[i]
            ets = ets * make(qlim=qlim)
        else:  # align z with the axis, move about z, align back
            A = np.eye(4)
            A[:3, :3] = pin.Quaternion.FromTwoVectors(np.array([0, 0, 1.0]), axis).matrix()
            ets = (
                ets
                * ET.SE3(A)
                * (ET.tz(qlim=qlim) if prismatic else ET.Rz(qlim=qlim))
                * ET.SE3(A.T)
            )
    T = np.eye(4)
    T[:3, :3] = chain.links[-1, :9].reshape(3, 3)
    T[:3, 3] = chain.links[-1, 9:]
    ets = ets * ET.SE3(T)
    theta = robot.lower + 0.3 * (robot.upper - robot.lower)
    assert np.allclose(
        ets.fkine(theta).A, robot.fk(robot.q_from_theta(theta)).homogeneous, atol=1e-10
    )

    def solve(H: np.ndarray) -> np.ndarray | None:
        sol = ets.ik_LM(H, tol=1e-10)
        return np.asarray(sol.q, dtype=float) if sol.success else None

    return solve


def ikpy_solver(robot: pinik.Robot):
    """IKPy chain built from the same Pinocchio chain, or None if not installed."""
    try:
        from ikpy.chain import Chain
        from ikpy.link import OriginLink, URDFLink
    except ImportError:
        return None
    chain = robot.chain
    links = [OriginLink()]
    for k in range(robot.dof):
        R = chain.links[k, :9].reshape(3, 3)
        prismatic = chain.axes[k, 3] > 0.5
        links.append(
            URDFLink(
                name=f"joint{k}",
                origin_translation=chain.links[k, 9:].copy(),
                origin_orientation=pin.rpy.matrixToRpy(R),
                rotation=None if prismatic else chain.axes[k, :3].copy(),
                translation=chain.axes[k, :3].copy() if prismatic else None,
                bounds=(robot.lower[k], robot.upper[k]),
                joint_type="prismatic" if prismatic else "revolute",
            )
        )
    links.append(
        URDFLink(
            name="tip",
            origin_translation=chain.links[-1, 9:].copy(),
            origin_orientation=pin.rpy.matrixToRpy(chain.links[-1, :9].reshape(3, 3)),
            joint_type="fixed",
        )
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ik_chain = Chain(links, active_links_mask=[False] + [True] * robot.dof + [False])
    start = np.concatenate([[0.0], 0.5 * (robot.lower + robot.upper), [0.0]])
    theta = robot.lower + 0.3 * (robot.upper - robot.lower)
    full = np.concatenate([[0.0], theta, [0.0]])
    assert np.allclose(
        ik_chain.forward_kinematics(full),
        robot.fk(robot.q_from_theta(theta)).homogeneous,
        atol=1e-9,
    )

    def solve(H: np.ndarray) -> np.ndarray | None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            q = ik_chain.inverse_kinematics(
                target_position=H[:3, 3],
                target_orientation=H[:3, :3],
                orientation_mode="all",
                initial_position=start,
            )
        return np.asarray(q[1:-1], dtype=float)

    return solve


def check(robot: pinik.Robot, theta: np.ndarray | None, M: pin.SE3) -> bool:
    """Within 1e-5 (m and rad) of the target by Pinocchio's FK, and inside the joint limits."""
    if theta is None or not np.all(np.isfinite(theta)):
        return False
    if np.any(theta < robot.lower - 1e-9) or np.any(theta > robot.upper + 1e-9):
        return False
    F = robot.fk(robot.q_from_theta(theta))
    return bool(
        np.linalg.norm(F.translation - M.translation) <= TOL
        and np.linalg.norm(pin.log3(F.rotation.T @ M.rotation)) <= TOL
    )


def stats(times: list[float], ok: list[bool]) -> dict:
    t = np.array(times) * 1e3
    return {
        "n": len(ok),
        "success": float(np.mean(ok)) if ok else float("nan"),
        "median_ms": float(np.median(t)) if len(t) else float("nan"),
        "mean_ms": float(np.mean(t)) if len(t) else float("nan"),
    }


# --------------------------------------------------------------- parts
def part_single(n_targets: int, n_ikpy: int, seed: int) -> list[dict]:
    rows = []
    for name, tip in ROBOTS:
        robot = pinik.load_robot(name, tip=tip)
        rng = np.random.default_rng(seed)
        thetas = rng.uniform(robot.lower, robot.upper, size=(n_targets, robot.dof))
        poses = [robot.fk(robot.q_from_theta(t)) for t in thetas]
        mats = [M.homogeneous for M in poses]
        # warm up: load compiled kernels
        pinik.solve(robot, pinik.Target.pose(mats[0][:3, 3], mats[0][:3, :3]), seed=0)
        row = {"robot": name, "tip": robot.tip, "dof": robot.dof}
        times, ok = [], []
        for i, H in enumerate(mats):
            start = time.perf_counter()
            res = pinik.solve(
                robot,
                pinik.Target.pose(H[:3, 3], H[:3, :3]),
                seed=i,
                tolerance=TOL,
                orientation_tolerance=TOL,
            )
            times.append(time.perf_counter() - start)
            ok.append(res.reached and check(robot, robot.theta_from_q(res.best.q), poses[i]))
        row["pinik"] = stats(times, ok)
        for peer, make, count in (
            ("rtb ik_LM", rtb_solver, n_targets),
            ("IKPy", ikpy_solver, n_ikpy),
        ):
            solver = make(robot) if count else None
            if solver is None:
                continue
            solver(mats[0])
            times, ok = [], []
            for i, H in enumerate(mats[:count]):
                start = time.perf_counter()
                theta = solver(H)
                times.append(time.perf_counter() - start)
                ok.append(check(robot, theta, poses[i]))
            row[peer] = stats(times, ok)
        rows.append(row)
        print(
            f"  {name}: pinik {row['pinik']['success']:.2%} {row['pinik']['median_ms']:.3f} ms"
            + "".join(
                f"; {p} {row[p]['success']:.2%} {row[p]['median_ms']:.3f} ms"
                for p in ("rtb ik_LM", "IKPy")
                if p in row
            ),
            file=sys.stderr,
        )
    return rows


def _wrap(d: np.ndarray) -> np.ndarray:
    return np.mod(d + np.pi, 2 * np.pi) - np.pi


def _dedupe(sols: list[np.ndarray], u: float) -> list[np.ndarray]:
    kept: list[np.ndarray] = []
    for s in sols:
        if all(np.linalg.norm(_wrap(s - k)) >= u for k in kept):
            kept.append(s)
    return kept


def _matched(truth: list[np.ndarray], found: list[np.ndarray], u: float) -> int:
    """One-to-one matches between analytic and found solutions closer than u (mod 2π)."""
    if not truth or not found:
        return 0
    D = np.array([[np.linalg.norm(_wrap(t - f)) for f in found] for t in truth])
    rows, cols = linear_sum_assignment(D)
    return int(np.sum(D[rows, cols] < u))


def part_all(n_targets: int, seed: int) -> dict | None:
    try:
        import ur_analytic_ik
    except ImportError:
        return None
    robot = pinik.load_robot("ur5", tip="tool0")
    turn = pin.SE3(pin.utils.rotate("z", np.pi), np.zeros(3))
    rng = np.random.default_rng(seed + 1)
    pinik.solve(robot, pinik.Target.pose(robot.fk(robot.neutral())), all_solutions=True, seed=0)
    total = hit = total_strict = hit_strict = 0
    times, counts = [], []
    u = pinik.PRESETS["precise"].distinct
    for i in range(n_targets):
        M = robot.fk(robot.random_configuration(rng))
        truth = [
            np.asarray(s) for s in ur_analytic_ik.ur5.inverse_kinematics((turn * M).homogeneous)
        ]
        truth = [s for s in truth if check(robot, robot.theta_from_q(robot.q_from_theta(s)), M)]
        start = time.perf_counter()
        res = pinik.solve(robot, pinik.Target.pose(M), all_solutions=True, seed=i)
        times.append(time.perf_counter() - start)
        found = [robot.theta_from_q(s.q) for s in res.solutions]
        counts.append(len(found))
        distinct = _dedupe(truth, u)
        total += len(distinct)
        hit += _matched(distinct, found, u)
        strict = _dedupe(truth, 1e-3)
        total_strict += len(strict)
        hit_strict += _matched(strict, found, 1e-3)
    return {
        "targets": n_targets,
        "recall": hit / max(total, 1),
        "recall_strict": hit_strict / max(total_strict, 1),
        "analytic_solutions": total,
        "median_ms": float(np.median(times) * 1e3),
        "mean_ms": float(np.mean(times) * 1e3),
        "max_ms": float(np.max(times) * 1e3),
        "mean_found": float(np.mean(counts)),
    }


def paper_places() -> np.ndarray:
    """20 places in the paper arm's workspace (fixed, spread around its base)."""
    angles = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    ring = [(r * np.cos(a), r * np.sin(a), z) for a in angles for r, z in ((0.6, 0.2), (1.0, -0.3))]
    return np.array(ring)


def part_paper(seed: int) -> dict:
    robot = pinik.load_robot("paper_arm")
    pinik.solve(robot, pinik.Target.upright([0.6, 0, 0.2]), all_solutions=True, seed=0)
    out = {}
    for preset in ("precise", "paper"):
        counts, times = [], []
        for i, p in enumerate(paper_places()):
            target = pinik.Target.upright(p)
            start = time.perf_counter()
            res = pinik.solve(robot, target, all_solutions=True, preset=preset, seed=seed + i)
            times.append(time.perf_counter() - start)
            thetas = [robot.theta_from_q(s.q) for s in res.solutions]
            verified = [
                s
                for s in res.solutions
                if target.errors(robot, s.q)[0] <= 1e-5 and target.errors(robot, s.q)[1] <= 1e-5
            ]
            apart = all(
                robot.distance(a, b) >= 0.2 for k, a in enumerate(thetas) for b in thetas[:k]
            )
            counts.append(len(verified) if apart else 0)
        out[preset] = {
            "places": len(counts),
            "min_solutions": int(min(counts)),
            "median_solutions": float(np.median(counts)),
            "max_solutions": int(max(counts)),
            "median_s": float(np.median(times)),
            "max_s": float(np.max(times)),
        }
    return out


PANDA_LIMITS = (0.02, 0.05, 0.1, 0.2, 0.5, None)
UNION_RUNS = 20


def _solutions(robot: pinik.Robot, res: pinik.IKResult) -> np.ndarray:
    thetas = [robot.theta_from_q(s.q) for s in res.solutions]
    return np.array(thetas) if thetas else np.empty((0, robot.dof))


def _recall(robot: pinik.Robot, union: np.ndarray, found: np.ndarray, u: float) -> float:
    """Share of the union's solutions with one of ``found`` within u (periodic joints mod 2π)."""
    if not len(union):
        return float("nan")
    if not len(found):
        return 0.0
    near = [np.min(robot.distance(found, x)) < u for x in union]
    return float(np.mean(near))


def part_panda(n_targets: int, seed: int) -> dict:
    """Panda 6D and position targets: solutions and recall of the union of 20 runs, per limit."""
    robot = pinik.load_robot("panda", tip="panda_hand")
    u = pinik.PRESETS["precise"].distinct
    rng = np.random.default_rng(seed + 4)
    pinik.solve(robot, pinik.Target.pose(robot.fk(robot.neutral())), all_solutions=True, seed=0)
    pinik.solve(
        robot,
        pinik.Target.pose(robot.fk(robot.neutral())),
        all_solutions=True,
        time_limit=1.0,
        seed=0,
    )
    out = {}
    for kind in ("pose", "position"):
        rows: dict[str, dict[str, list[float]]] = {
            str(t): {"found": [], "recall": [], "elapsed": [], "over": []}
            for t in (*PANDA_LIMITS, "auto")
        }
        unions = []
        for i in range(n_targets):
            M = robot.fk(robot.random_configuration(rng))
            target = (
                pinik.Target.pose(M) if kind == "pose" else pinik.Target.position(M.translation)
            )
            runs = [
                _solutions(
                    robot,
                    pinik.solve(
                        robot, target, all_solutions=True, seed=1000 + k, method="global search"
                    ),
                )
                for k in range(UNION_RUNS)
            ]
            stacked = np.vstack(runs)
            keep = pinik.search.minimize.distinct_rows(stacked, robot.periodic, u, len(stacked))
            union = stacked[keep]
            unions.append(len(union))
            for limit in (*PANDA_LIMITS, "auto"):
                start = time.perf_counter()
                if (
                    limit == "auto"
                ):  # the closed form where it applies (6D targets), else the search
                    res = pinik.solve(robot, target, all_solutions=True, seed=i)
                else:
                    res = pinik.solve(
                        robot,
                        target,
                        all_solutions=True,
                        time_limit=limit,
                        seed=i,
                        method="global search",
                    )
                elapsed = time.perf_counter() - start
                row = rows[str(limit)]
                row["found"].append(len(res.solutions))
                row["recall"].append(_recall(robot, union, _solutions(robot, res), u))
                row["elapsed"].append(elapsed)
                row["over"].append(elapsed - limit if isinstance(limit, float) else 0.0)
        out[kind] = {
            "targets": n_targets,
            "union_median": float(np.median(unions)),
            "limits": {
                key: {
                    "found_median": float(np.median(r["found"])),
                    "recall_median": float(np.median(r["recall"])),
                    "recall_min": float(np.min(r["recall"])),
                    "elapsed_median_s": float(np.median(r["elapsed"])),
                    "elapsed_max_s": float(np.max(r["elapsed"])),
                    "worst_overrun_s": float(np.max(r["over"])),
                }
                for key, r in rows.items()
            },
        }
        print(f"  panda {kind}: union {np.median(unions):.0f} solutions (median)", file=sys.stderr)
    return out


# --------------------------------------------------------------- part 5: analytic peers
ANALYTIC_ARMS = (
    "ur5",
    "ur10",
    "abb_irb120",
    "kuka_kr6_r900_sixx",
    "fanuc_lrmate200id",
    "staubli_tx2_60",
)
ARMS_DIR = Path(__file__).resolve().parent.parent / "models" / "arms"
ALL_WAYS = {  # pinik's ways: the keywords of solve
    "pinik global search": {"all_solutions": True, "method": "global search"},
    "pinik default": {"all_solutions": True},
    "pinik single": {},
}
EXACT = 1e-6  # a peer's solution counts when Pinocchio's FK puts it this close [m, rad]


def load_arm(name: str) -> pinik.Robot:
    """An arm by name with tip tool0; the checkout's models/arms file if this pinik lacks it."""
    try:
        return pinik.load_robot(name, tip="tool0")
    except pinik.UnknownRobotError:
        return pinik.load_robot(str(ARMS_DIR / f"{name}.urdf"), tip="tool0")


def eaik_solver(robot: pinik.Robot):
    """EAIK's Robot from the Pinocchio model at q = 0, checked against Pinocchio's FK.

    H: the joint axes in the base frame (the angular part of the joint Jacobian); P: base
    to joint 1, joint to joint, last joint to the tip; R6T: the tip's orientation.
    Returns ``((solve, exact), family, known)`` or None without eaik: ``solve`` is the
    timed call, ``exact`` its solutions that are not least-squares ones.
    """
    try:
        from eaik.pybindings import EAIK
    except ImportError:
        return None
    m, d = robot.model, robot.data
    q0 = robot.q_from_theta(np.zeros(robot.dof))
    pin.computeJointJacobians(m, d, q0)
    pin.framesForwardKinematics(m, d, q0)
    H = np.array([d.J[3:, m.joints[j].idx_v] for j in range(1, m.njoints)])
    origins = np.array([d.oMi[j].translation for j in range(1, m.njoints)])
    tip = d.oMf[m.getFrameId(robot.tip)]
    P = np.vstack([origins[0], np.diff(origins, axis=0), tip.translation - origins[-1]])
    peer = EAIK.Robot(H.T, P.T, tip.rotation, [], False)
    for theta in np.random.default_rng(0).uniform(robot.lower, robot.upper, (5, robot.dof)):
        F = robot.fk(robot.q_from_theta(theta)).homogeneous
        assert np.allclose(np.asarray(peer.fwdkin(theta)), F, atol=1e-10), "EAIK's FK differs"

    def exact(sol) -> np.ndarray:
        Q, ls = np.asarray(sol.Q).reshape(-1, robot.dof), np.asarray(sol.is_LS, dtype=bool)
        return Q[~ls] if len(ls) else Q

    family = str(peer.get_kinematic_family())
    return (peer.calculate_IK, exact), family, bool(peer.has_known_decomposition())


def ur_solver(robot: pinik.Robot, name: str):
    """ur-analytic-ik on a UR as ``(solve, exact)``, or None (its base: base_link, Rz(π))."""
    try:
        import ur_analytic_ik
    except ImportError:
        return None
    module = getattr(ur_analytic_ik, name, None) if name.startswith("ur") else None
    if module is None:
        return None
    turn = pin.utils.rotate("z", np.pi)
    base = np.eye(4)
    base[:3, :3] = turn

    def solve(H: np.ndarray) -> list:
        return module.inverse_kinematics(base @ H)

    def exact(sols: list) -> np.ndarray:
        return np.array(sols, dtype=float).reshape(-1, robot.dof)

    return solve, exact


def joint_distance(periodic: np.ndarray, A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Joint distance of each row of A to b; joints of a full turn or more modulo 2π."""
    D = np.atleast_2d(A) - b
    D[:, periodic] = np.mod(D[:, periodic] + np.pi, 2 * np.pi) - np.pi
    return np.linalg.norm(D, axis=1)


def in_limits(robot: pinik.Robot, theta: np.ndarray) -> np.ndarray:
    """Every turn of ``theta`` (±2π k per bounded joint) inside the joint limits, as rows."""
    lo, hi = robot.lower - 1e-9, robot.upper + 1e-9
    choices = []
    for j, x in enumerate(theta):
        if robot.periodic[j]:
            choices.append([x])
            continue
        turns = [x + 2 * np.pi * k for k in range(-2, 3)]
        choices.append([t for t in turns if lo[j] <= t <= hi[j]])
    grids = np.meshgrid(*choices, indexing="ij")
    return (
        np.stack([g.ravel() for g in grids], axis=1) if all(choices) else np.empty((0, len(theta)))
    )


def cluster(periodic: np.ndarray, rows: np.ndarray, u: float) -> np.ndarray:
    """Greedy clustering at ``u``: the rows kept are at least ``u`` apart."""
    kept: list[np.ndarray] = []
    for row in rows:
        if not kept or np.min(joint_distance(periodic, np.array(kept), row)) >= u:
            kept.append(row)
    return np.array(kept).reshape(-1, len(periodic))


def pose_error(robot: pinik.Robot, theta: np.ndarray, M: pin.SE3) -> tuple[float, float]:
    """Position [m] and orientation [rad] error of ``theta`` by plain Pinocchio FK."""
    m, d = robot.model, robot.data
    pin.framesForwardKinematics(m, d, robot.q_from_theta(theta))
    F = d.oMf[m.getFrameId(robot.tip)]
    return (
        float(np.linalg.norm(F.translation - M.translation)),
        float(np.linalg.norm(pin.log3(F.rotation.T @ M.rotation))),
    )


def run_peer(robot: pinik.Robot, peer, poses: list[pin.SE3]) -> dict:
    """A peer on every target: time per call; its exact solutions, every turn inside the limits.

    ``peer`` is ``(solve, exact)``: only ``solve(H)`` is timed, ``exact`` reads its answer.
    """
    solve, exact = peer
    mats = [M.homogeneous for M in poses]
    solve(mats[0])
    times, found, worst, rejected = [], [], [0.0, 0.0], 0
    for H, M in zip(mats, poses):
        start = time.perf_counter()
        answer = solve(H)
        times.append(time.perf_counter() - start)
        kept = []
        for theta in exact(answer):
            errors = pose_error(robot, theta, M)
            if max(errors) > EXACT:
                rejected += 1
                continue
            worst = [max(w, e) for w, e in zip(worst, errors)]
            kept.extend(in_limits(robot, theta))
        found.append(np.array(kept).reshape(-1, robot.dof))
    return {"times": times, "solutions": found, "worst": worst, "rejected": rejected}


def run_pinik(robot: pinik.Robot, poses: list[pin.SE3], kw: dict) -> dict:
    """One of pinik's ways on every target: time per call (Target included), its solutions."""
    pinik.solve(robot, pinik.Target.pose(poses[0]), seed=0, **kw)
    times, found, worst, methods, missed = [], [], [0.0, 0.0], set(), 0
    for i, M in enumerate(poses):
        start = time.perf_counter()
        res = pinik.solve(robot, pinik.Target.pose(M), seed=i, **kw)
        times.append(time.perf_counter() - start)
        methods.add(res.method)
        thetas = [robot.theta_from_q(s.q) for s in res.solutions] if res.reached else []
        missed += not res.reached
        for theta in thetas:
            worst = [max(w, e) for w, e in zip(worst, pose_error(robot, theta, M))]
        found.append(np.array(thetas).reshape(-1, robot.dof))
    return {
        "times": times,
        "solutions": found,
        "worst": worst,
        "methods": sorted(methods),
        "missed": missed,
    }


def summarise(way: str, run: dict, reference: list, periodic: np.ndarray, u: float, base) -> dict:
    """Recall against the reference set, solutions outside it, exactness, times, × EAIK."""
    hits = paired = total = outside = 0
    for ref, found in zip(reference, run["solutions"]):
        total += len(ref)
        if len(found) and len(ref):
            D = np.array([joint_distance(periodic, found, r) for r in ref])
            hits += int(np.sum(D.min(axis=1) < u))
            rows, cols = linear_sum_assignment(D)
            paired += int(np.sum(D[rows, cols] < u))
        outside += sum(
            not len(ref) or bool(np.min(joint_distance(periodic, ref, f)) >= u) for f in found
        )
    t = np.array(run["times"]) * 1e3
    median = float(np.median(t))
    return {
        "way": way,
        "recall": hits / total if total else float("nan"),
        "recall_one_to_one": paired / total if total else float("nan"),
        "reference": total,
        "found_mean": float(np.mean([len(f) for f in run["solutions"]])),
        "outside": int(outside),
        "max_position_error": run["worst"][0],
        "max_orientation_error": run["worst"][1],
        "median_ms": median,
        "p95_ms": float(np.percentile(t, 95)),
        "ratio": median / base if base else float("nan"),
        "methods": run.get("methods", []),
        "missed": run.get("missed", 0),
        "rejected": run.get("rejected", 0),
    }


COLD = """
import json, sys, time
start = time.perf_counter()
import numpy as np, pinik
name, path, thetas = json.loads(sys.argv[1])
try:
    robot = pinik.load_robot(name, tip="tool0")
except pinik.UnknownRobotError:
    robot = pinik.load_robot(path, tip="tool0")
loaded = time.perf_counter()
times = []
for k, theta in enumerate(thetas):
    target = pinik.Target.pose(robot.fk(robot.q_from_theta(np.array(theta))))
    t = time.perf_counter()
    pinik.solve(robot, target, all_solutions=True, seed=k)
    times.append(time.perf_counter() - t)
out = dict(load_s=loaded - start, first_ms=times[0] * 1e3, second_ms=times[1] * 1e3)
try:
    import bench_ik
except ImportError:
    bench_ik = None
if bench_ik is not None:
    t = time.perf_counter()
    made = bench_ik.eaik_solver(robot)
    if made is not None:
        made[0][0](robot.fk(robot.q_from_theta(np.array(thetas[0]))).homogeneous)
        out["eaik_first_ms"] = (time.perf_counter() - t) * 1e3
print(json.dumps(out))
"""


def cold_start(name: str, thetas: np.ndarray) -> dict:
    """First and second all-solutions call in a fresh process (and EAIK's first, built there)."""
    job = json.dumps([name, str(ARMS_DIR / f"{name}.urdf"), thetas[:2].tolist()])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(Path(__file__).resolve().parent), env.get("PYTHONPATH")) if p
    )
    proc = subprocess.run(
        [sys.executable, "-c", COLD, job], capture_output=True, text=True, env=env, timeout=600
    )
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1:]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def analytic_arm(name: str, n_targets: int, seed: int, u: float, cold: bool) -> dict:
    """One arm: the peers and pinik's ways on the same N targets (FK of random configurations)."""
    robot = load_arm(name)
    rng = np.random.default_rng(seed + 5)
    thetas = rng.uniform(robot.lower, robot.upper, size=(n_targets, robot.dof))
    poses = [robot.fk(robot.q_from_theta(t)) for t in thetas]
    runs, family, known = {}, None, None
    made = eaik_solver(robot)
    if made is not None:
        solve, family, known = made
        runs["EAIK"] = run_peer(robot, solve, poses)
    ur = ur_solver(robot, name)
    if ur is not None:
        runs["ur-analytic-ik"] = run_peer(robot, ur, poses)
    reference = [
        cluster(robot.periodic, np.vstack([r["solutions"][k] for r in runs.values()]), u)
        for k in range(n_targets)
    ]
    print(f"  {name}: {', '.join(runs)} done; EAIK family {family}", file=sys.stderr)
    for way, kw in ALL_WAYS.items():
        runs[way] = run_pinik(robot, poses, kw)
        print(f"  {name}: {way} done", file=sys.stderr)
    base = float(np.median(runs["EAIK"]["times"]) * 1e3) if "EAIK" in runs else None
    arm = {
        "arm": name,
        "eaik_family": family,
        "eaik_known": known,
        "pinik_family": str(robot.kinematic_family),
        "reference_mean": float(np.mean([len(r) for r in reference])),
        "ways": [summarise(w, r, reference, robot.periodic, u, base) for w, r in runs.items()],
    }
    if cold:
        print(f"  {name}: first call in a fresh process ...", file=sys.stderr)
        arm["cold"] = cold_start(name, thetas)
    return arm


def part_analytic(n_targets: int, seed: int, cold: bool = True) -> dict:
    """Part 5: all solutions of six decomposable 6R arms against EAIK and ur-analytic-ik."""
    u = pinik.PRESETS["precise"].distinct
    arms = [analytic_arm(name, n_targets, seed, u, cold) for name in ANALYTIC_ARMS]
    return {"targets": n_targets, "distinct": u, "arms": arms}


def markdown_analytic(part: dict) -> list[str]:
    """Part 5 as Markdown."""
    lines = [
        "",
        f"### All solutions of decomposable arms against the analytic peers "
        f"({part['targets']} targets per arm, distinct = {part['distinct']} rad)",
        "",
        "| arm (kinematic family) | way | recall / one to one | solutions per target | "
        "not in the set | max error [m / rad] | median / p95 [ms] | median × EAIK | method |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for arm in part["arms"]:
        eaik = f"EAIK: {arm['eaik_family']}{'' if arm['eaik_known'] else ', unknown'}"
        label = (
            f"{arm['arm']} ({eaik}; pinik: {arm['pinik_family']}; "
            f"set: {arm['reference_mean']:.2f} per target)"
        )
        for w in arm["ways"]:
            recall = (
                "–"
                if w["way"] == "pinik single"
                else f"{w['recall']:.2%} / {w['recall_one_to_one']:.2%}"
            )
            way = w["way"] + (f" ({w['missed']} missed)" if w["missed"] else "")
            way += f" ({w['rejected']} not exact)" if w["rejected"] else ""
            lines.append(
                f"| {label} | {way} | {recall} | {w['found_mean']:.2f} | {w['outside']} | "
                f"{w['max_position_error']:.1e} / {w['max_orientation_error']:.1e} | "
                f"{w['median_ms']:.4f} / {w['p95_ms']:.4f} | {w['ratio']:.1f}× | "
                f"{', '.join(w['methods']) or '–'} |"
            )
            label = ""
    lines += [
        "",
        "The set: the union of the peers' exact solutions (not least squares, Pinocchio's FK "
        f"within {EXACT:g}), every turn inside the limits (joints of a full turn or more modulo "
        "2π), clustered at distinct; recall: its members with a solution of the way within "
        "distinct (one to one: each solution of the way counts for one member at most); "
        "not in the set: solutions of the way with none of the set within distinct "
        "(for pinik single, its one solution); solutions per target: as returned (a peer's "
        "before clustering). Max error: of the way's solutions, by Pinocchio's "
        "FK; missed: targets not reached; not exact: a peer's answers that are not least-squares "
        f"ones but miss by more than {EXACT:g} (left out of the set). Times per target "
        "(pinik's include building the Target).",
    ]
    cold = [a for a in part["arms"] if "cold" in a]
    if cold:
        lines += [
            "",
            "| arm | fresh process: import + load [s] | first all-solutions solve [ms] | "
            "second [ms] | EAIK built + first IK [ms] |",
            "|---|---|---|---|---|",
        ]
        for a in cold:
            c = a["cold"]
            if "error" in c:
                lines.append(f"| {a['arm']} | failed: {c['error']} | | | |")
                continue
            eaik = f"{c['eaik_first_ms']:.2f}" if "eaik_first_ms" in c else "–"
            lines.append(
                f"| {a['arm']} | {c['load_s']:.2f} | {c['first_ms']:.1f} | "
                f"{c['second_ms']:.2f} | {eaik} |"
            )
    return lines


# --------------------------------------------------------------- report
def markdown_panda(panda: dict) -> list[str]:
    """Part 4 as Markdown."""
    lines = [
        "",
        f"### Panda, all solutions against time (recall of the union of {UNION_RUNS} runs)",
        "",
        "| target | time_limit [s] | solutions (median) | recall median / min | "
        "elapsed median / max [s] | worst overrun [s] |",
        "|---|---|---|---|---|---|",
    ]
    for kind, part in panda.items():
        for key, r in part["limits"].items():
            limit = {"None": "none", "auto": "none, method auto"}.get(key, key)
            lines.append(
                f"| {kind} (union {part['union_median']:.0f}) | {limit} | "
                f"{r['found_median']:.0f} | {r['recall_median']:.1%} / {r['recall_min']:.1%} | "
                f"{r['elapsed_median_s']:.3f} / {r['elapsed_max_s']:.3f} | "
                f"{r['worst_overrun_s']:+.4f} |"
            )
    lines.append("")
    lines.append(
        "worst overrun: the largest elapsed time minus its time_limit (negative: within). "
        'The rows with a time limit and `none` run the global search (`method="global '
        "search\"`); `none, method auto` is `solve`'s default, which answers 6D targets of "
        "the Panda in closed form (joint 7 swept) and position targets by the search."
    )
    return lines


def markdown(
    single: list[dict],
    all_sol: dict | None,
    paper: dict | None,
    panda: dict | None = None,
    analytic: dict | None = None,
) -> str:
    lines = ["### Single solution (6D, tolerance 1e-5, no start configuration)", ""]
    if not single:
        lines = []
    peers = [p for p in ("rtb ik_LM", "IKPy") if any(p in r for r in single)]
    head = "| robot | DoF | pinik success | pinik median / mean [ms] |"
    sep = "|---|---|---|---|"
    for p in peers:
        head += f" {p} success | {p} median / mean [ms] | median ratio |"
        sep += "---|---|---|"
    if single:
        lines += [head, sep]
    for r in single:
        pk = r["pinik"]
        line = (
            f"| {r['robot']} ({r['tip']}) | {r['dof']} | {pk['success']:.1%} | "
            f"{pk['median_ms']:.3f} / {pk['mean_ms']:.3f} |"
        )
        for p in peers:
            s = r.get(p)
            if s is None:
                line += " – | – | – |"
                continue
            line += (
                f" {s['success']:.1%} (n={s['n']}) | {s['median_ms']:.3f} / {s['mean_ms']:.3f} |"
                f" {s['median_ms'] / pk['median_ms']:.1f}× |"
            )
        lines.append(line)
    if single:
        lines.append("")
        lines.append(
            "median ratio: the peer's median time over pinik's (above 1: pinik is faster)."
        )
    if all_sol:
        lines += [
            "",
            "### All solutions, UR5, against the analytic set (ur-analytic-ik)",
            "",
            "| targets | recall (solutions ≥ 0.2 rad apart) | strict recall (1e-3 rad) | "
            "median / mean / max [ms] | mean found |",
            "|---|---|---|---|---|",
            f"| {all_sol['targets']} | {all_sol['recall']:.2%} | {all_sol['recall_strict']:.2%} | "
            f"{all_sol['median_ms']:.2f} / {all_sol['mean_ms']:.2f} / {all_sol['max_ms']:.1f} | "
            f"{all_sol['mean_found']:.2f} |",
        ]
    if paper:
        lines += [
            "",
            "### Paper arm, upright targets at 20 places (distinct: u = 0.2 rad)",
            "",
            "| preset | solutions min / median / max | time median / max [s] |",
            "|---|---|---|",
        ]
        for preset, s in paper.items():
            lines.append(
                f"| {preset} | {s['min_solutions']} / {s['median_solutions']:.0f} / "
                f"{s['max_solutions']} | {s['median_s']:.3f} / {s['max_s']:.3f} |"
            )
        lines.append("| paper (C/C++, Core2 Duo) | 20–80 | 15–60 |")
    if panda:
        lines += markdown_panda(panda)
    if analytic:
        lines += markdown_analytic(analytic)
    return "\n".join(lines).strip("\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--targets", type=int, default=1000, help="targets per robot (single solution)"
    )
    parser.add_argument(
        "--ikpy-targets", type=int, default=1000, help="of those, how many IKPy gets"
    )
    parser.add_argument(
        "--all-targets", type=int, default=300, help="UR5 targets for all solutions"
    )
    parser.add_argument(
        "--panda-targets", type=int, default=5, help="Panda targets of each kind (part 4)"
    )
    parser.add_argument(
        "--analytic-targets", type=int, default=500, help="targets per arm (part 5, analytic)"
    )
    parser.add_argument(
        "--no-cold",
        action="store_true",
        help="part 5 without the first calls in fresh processes",
    )
    parser.add_argument(
        "--parts",
        nargs="+",
        choices=PARTS,
        default=list(PARTS),
        help="parts to run: single (1), all (2, UR5), paper (3), panda (4), analytic (5); "
        "default all five",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("out/bench_ik.json"))
    parser.add_argument(
        "--md",
        type=Path,
        default=None,
        help="Markdown report (default: docs/bench_ik.md when all parts run, none otherwise)",
    )
    args = parser.parse_args(argv)
    single, all_sol, paper, panda, analytic = [], None, None, None, None
    if "single" in args.parts:
        print("single solution ...", file=sys.stderr)
        single = part_single(args.targets, args.ikpy_targets, args.seed)
    if "all" in args.parts:
        print("all solutions ...", file=sys.stderr)
        all_sol = part_all(args.all_targets, args.seed)
    if "paper" in args.parts:
        print("paper arm ...", file=sys.stderr)
        paper = part_paper(args.seed)
    if "panda" in args.parts:
        print("panda, all solutions against time ...", file=sys.stderr)
        panda = part_panda(args.panda_targets, args.seed)
    if "analytic" in args.parts:
        print("decomposable arms against the analytic peers ...", file=sys.stderr)
        analytic = part_analytic(args.analytic_targets, args.seed, cold=not args.no_cold)
    command = "python scripts/bench_ik.py " + " ".join(argv if argv is not None else sys.argv[1:])
    sizes = [f"{args.targets} targets per robot, IKPy on {args.ikpy_targets}"] if single else []
    sizes += [f"{args.analytic_targets} targets per arm in part 5"] if analytic else []
    text = (
        f"Command: `{command.strip()}` ({platform.machine()}, Python {platform.python_version()}, "
        f"Pinocchio {pin.__version__}{''.join('; ' + x for x in sizes)}).\n\n"
        + markdown(single, all_sol, paper, panda, analytic)
    )
    print(text)
    md = args.md
    if md is None and set(args.parts) == set(PARTS):
        md = Path("docs/bench_ik.md")
    if md is not None:
        md.parent.mkdir(parents=True, exist_ok=True)
        md.write_text(text + "\n")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    meta = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "pinocchio": pin.__version__,
        "command": "python scripts/bench_ik.py " + " ".join(argv or sys.argv[1:]),
    }
    args.out.write_text(
        json.dumps(
            {
                "meta": meta,
                "single": single,
                "all": all_sol,
                "paper": paper,
                "panda": panda,
                "analytic": analytic,
            },
            indent=2,
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
