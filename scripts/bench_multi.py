"""Benchmark pinik on several targets at once (tree robots), side by side with its peers.

Four parts, each printed as Markdown (and saved to out/bench_multi.json):

1. ``trees``: Baxter (both arms, 14 joints), TIAGo dual (torso and two arms, 15) and
   the TALOS upper body (torso and two arms, 16) from example-robot-data. Targets:
   the poses of both tips in forward kinematics of random configurations within the
   limits; 6D, tolerance 1e-5 (m and rad) per target, no start configuration.
   Methods: pinik on the whole set; the baseline of solving each arm's chain on its
   own (``load_robot(name, tip=...)``, time = both solves) where the chains share no
   joint (Baxter only: TIAGo's and TALOS's arms share the torso, so the per-arm
   answers would disagree on it); pink with one ``FrameTask`` per tip from the neutral
   configuration (scripts/peers/pink_multi.py). Then Baxter's two gripper *positions*
   (3D per tip) for pinik and pybullet's ``calculateInverseKinematics2``
   (scripts/peers/pybullet_multi.py), which takes positions only.
2. ``relative``: a Baxter hand-over, ``Target.relative("left_gripper",
   "right_gripper", M)`` with M from random configurations; all distinct solutions
   for each ``time_limit``.
3. ``elbow``: Baxter's left arm, gripper pose plus elbow position
   (``left_lower_elbow``), one solution; and the UR5, tool0 pose plus
   ``forearm_link`` position, all solutions, against the tool-only solutions and
   the analytic set of ``ur-analytic-ik``.
4. ``mobile``: the UR5 on a planar base (``pinik.model.urdfgen.on_planar_base``), tool
   poses beyond the arm's reach from the base's start: pinik from the start and
   without one, pink from the start.

Every answer counts only if plain Pinocchio (``pin.framesForwardKinematics`` on
``robot.model``) puts every frame within the tolerance of its target and the
configuration is inside the model's position limits: no answer is judged by pinik's
or a peer's own numbers.

Usage:
    python scripts/bench_multi.py                     # the full benchmark (a few minutes)
    python scripts/bench_multi.py --targets 200 --pink-targets 50
    python scripts/bench_multi.py --parts relative elbow
    PYTHONPATH=. python scripts/bench_multi.py        # this checkout's pinik, not the installed one

The report's header names the pinik checkout and commit that ran.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pinik

TOL = 1e-5
PARTS = ("trees", "relative", "elbow", "mobile")
TREES = [
    ("baxter", ("left_gripper", "right_gripper")),
    ("tiago_dual", ("arm_left_tool_link", "arm_right_tool_link")),
    ("talos", ("gripper_left_base_link", "gripper_right_base_link")),
]
# Peers' budgets per target (pink: steps of dt = 1 s; pybullet: calls of 100 iterations).
PINK_ITERS, PINK_BUDGET, PINK_DEFAULT_DT = 2000, 0.5, 0.01
PYBULLET_CALLS, PYBULLET_BUDGET = 100, 0.5
RELATIVE_LIMITS = (0.05, 0.2, 1.0, None)


def pinik_source() -> str:
    """Which pinik ran: its checkout and commit (with ``+changes`` if pinik/ is modified)."""
    root = Path(pinik.__file__).resolve().parents[1]

    def git(*args: str) -> str:
        return subprocess.run(
            ["git", "-C", str(root), *args], capture_output=True, text=True, check=False
        ).stdout.strip()

    commit = git("rev-parse", "--short", "HEAD")
    if not commit:
        return f"pinik from {root}"
    dirty = "+changes" if git("status", "--porcelain", "--", "pinik") else ""
    return f"pinik {commit}{dirty} from {root}"


# --------------------------------------------------------------- verification
class Checker:
    """Plain-Pinocchio FK errors and joint limits of ``model`` (independent of pinik)."""

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self.data = model.createData()
        self.lower = model.lowerPositionLimit
        self.upper = model.upperPositionLimit

    def placement(self, frame: str) -> pin.SE3:
        return self.data.oMf[self.model.getFrameId(frame)].copy()

    def fk(self, q: np.ndarray) -> None:
        pin.framesForwardKinematics(self.model, self.data, q)

    def inside(self, q: np.ndarray | None) -> bool:
        if q is None or len(q) != self.model.nq or not np.all(np.isfinite(q)):
            return False
        return bool(np.all(q >= self.lower - 1e-9) and np.all(q <= self.upper + 1e-9))

    def poses(self, q: np.ndarray, frames: tuple[str, ...]) -> dict[str, pin.SE3]:
        self.fk(q)
        return {f: self.placement(f) for f in frames}

    def pose_ok(self, q: np.ndarray | None, targets: dict[str, pin.SE3]) -> bool:
        """Every frame within TOL of its pose (position [m], rotation angle [rad]), in limits."""
        if not self.inside(q):
            return False
        self.fk(q)
        for f, M in targets.items():
            F = self.placement(f)
            if np.linalg.norm(F.translation - M.translation) > TOL:
                return False
            if np.linalg.norm(pin.log3(F.rotation.T @ M.rotation)) > TOL:
                return False
        return True

    def position_ok(self, q: np.ndarray | None, targets: dict[str, np.ndarray]) -> bool:
        if not self.inside(q):
            return False
        self.fk(q)
        return all(
            np.linalg.norm(self.placement(f).translation - p) <= TOL for f, p in targets.items()
        )

    def relative_ok(self, q: np.ndarray | None, a: str, b: str, M: pin.SE3) -> bool:
        """Frame b's placement in frame a's within TOL of M, in limits."""
        if not self.inside(q):
            return False
        self.fk(q)
        R = self.placement(a).inverse() * self.placement(b)
        return bool(
            np.linalg.norm(R.translation - M.translation) <= TOL
            and np.linalg.norm(pin.log3(R.rotation.T @ M.rotation)) <= TOL
        )


def stats(times: list[float], ok: list[bool]) -> dict:
    """Success share and median / 95th-percentile / mean time [ms] over every attempt."""
    t = np.array(times) * 1e3
    if not len(t):
        return {"n": 0}
    return {
        "n": len(ok),
        "success": float(np.mean(ok)),
        "median_ms": float(np.median(t)),
        "p95_ms": float(np.percentile(t, 95)),
        "mean_ms": float(np.mean(t)),
    }


# --------------------------------------------------------------- part 1: trees
def _pinik_set(robot, checker, sets, seed, kind="pose") -> tuple[dict, list[int]]:
    """pinik on every target set; the failing indices (= seeds)."""
    times, ok, failed = [], [], []
    for i, targets in enumerate(sets):
        if kind == "pose":
            goal = targets
        else:
            goal = [pinik.Target.position(p, frame=f) for f, p in targets.items()]
        start = time.perf_counter()
        res = pinik.solve(robot, goal, seed=seed + i, tolerance=TOL, orientation_tolerance=TOL)
        times.append(time.perf_counter() - start)
        q = res.best.q if res.reached else None
        good = checker.pose_ok(q, targets) if kind == "pose" else checker.position_ok(q, targets)
        ok.append(good)
        if not good:
            failed.append(seed + i)
    return stats(times, ok), failed


def _per_arm(name, tips, tree, checker, sets, seed) -> dict:
    """Each arm's chain solved on its own; time = the sum of both solves."""
    chains = [pinik.load_robot(name, tip=t) for t in tips]
    columns = [[tree.joint_names.index(j) for j in c.joint_names] for c in chains]
    assert sorted(sum(columns, [])) == list(range(tree.dof)), "the chains must cover the tree"
    for c, t in zip(chains, tips):
        pinik.solve(c, sets[0][t], seed=0)
    times, ok = [], []
    for i, targets in enumerate(sets):
        q = np.zeros(tree.dof)
        reached = True
        start = time.perf_counter()
        for c, cols, t in zip(chains, columns, tips):
            res = pinik.solve(
                c, targets[t], seed=seed + i, tolerance=TOL, orientation_tolerance=TOL
            )
            reached &= res.reached
            q[cols] = c.theta_from_q(res.best.q)
        times.append(time.perf_counter() - start)
        ok.append(reached and checker.pose_ok(q, targets))
    return stats(times, ok)


def _pink(robot, tips, sets, default_limits=False) -> dict | None:
    try:
        from peers.pink_multi import PinkMulti
    except ImportError:
        return None
    solver = PinkMulti(
        robot.model,
        list(tips),
        robot.neutral(),
        dt=PINK_DEFAULT_DT if default_limits else 1.0,
        max_iters=PINK_ITERS,
        budget=PINK_BUDGET,
        default_limits=default_limits,
    )
    checker = Checker(robot.model)
    solver.solve(sets[0])
    solver.qp_failures = 0
    times, ok, steps = [], [], []
    for targets in sets:
        start = time.perf_counter()
        q, k = solver.solve(targets)
        times.append(time.perf_counter() - start)
        good = checker.pose_ok(q, targets)
        ok.append(good)
        if good:
            steps.append(k)
    out = stats(times, ok)
    out["max_steps_of_successes"] = int(max(steps)) if steps else None
    good_times = [t for t, g in zip(times, ok) if g]
    out["success_median_ms"] = float(np.median(good_times) * 1e3) if good_times else None
    out["qp_failures"] = solver.qp_failures / len(sets)
    return out


def _urdf(name: str) -> str | None:
    try:
        from example_robot_data.robots_loader import ROBOTS
    except ImportError:
        return None
    return str(ROBOTS[name]().df_path)


def _pybullet(robot, tips, sets, mode) -> dict | None:
    try:
        from peers.pybullet_multi import PybulletMulti
    except ImportError:
        return None
    urdf = _urdf("baxter")
    solver = PybulletMulti(
        urdf,
        robot.model,
        list(robot.joint_names),
        list(tips),
        robot.neutral(),
        mode=mode,
        max_calls=PYBULLET_CALLS,
        budget=PYBULLET_BUDGET,
    )
    checker = Checker(robot.model)
    times, ok, ignoring, unmoved = [], [], [], []
    for targets in sets:
        start = time.perf_counter()
        q, last = solver.solve(targets)
        times.append(time.perf_counter() - start)
        unmoved.append(bool(np.all(last == 0.0)))
        ok.append(checker.position_ok(q, targets))
        # the same answer without the limit check: does it meet the positions at all?
        checker.fk(last)
        ignoring.append(
            all(
                np.linalg.norm(checker.placement(f).translation - p) <= TOL
                for f, p in targets.items()
            )
        )
    solver.close()
    out = stats(times, ok)
    out["reached_ignoring_limits"] = float(np.mean(ignoring))
    out["all_zero_answers"] = float(np.mean(unmoved))
    return out


def part_trees(n_targets: int, n_pink: int, n_pybullet: int, seed: int) -> dict:
    rows, positions = [], None
    for name, tips in TREES:
        robot = pinik.load_robot(name, tips=list(tips))
        checker = Checker(robot.model)
        rng = np.random.default_rng(seed)
        sets = [checker.poses(robot.random_configuration(rng), tips) for _ in range(n_targets)]
        pinik.solve(robot, sets[0], seed=0)  # warm up: load the compiled kernels
        row = {"robot": name, "tips": list(tips), "dof": robot.dof}
        row["pinik"], row["pinik_failed_seeds"] = _pinik_set(robot, checker, sets, seed)
        if name == "baxter":
            row["per-arm"] = _per_arm(name, tips, robot, checker, sets, seed)
        else:
            row["per-arm"] = None
            row["per-arm_skipped"] = "the arms share the torso"
        pink = _pink(robot, tips, sets[:n_pink]) if n_pink else None
        if pink is not None:
            row["pink"] = pink
            row["pink default limits"] = _pink(robot, tips, sets[:n_pink], default_limits=True)
        rows.append(row)
        print(
            f"  {name}: pinik {row['pinik']['success']:.2%} {row['pinik']['median_ms']:.3f} ms"
            + (f"; pink {pink['success']:.2%} {pink['median_ms']:.3f} ms" if pink else ""),
            file=sys.stderr,
        )
        if name == "baxter" and n_pybullet:
            pos_sets = [{f: M.translation.copy() for f, M in s.items()} for s in sets[:n_pybullet]]
            positions = {"robot": name, "tips": list(tips), "dof": robot.dof}
            pinik.solve(robot, [pinik.Target.position(p, frame=f) for f, p in pos_sets[0].items()])
            positions["pinik"], positions["pinik_failed_seeds"] = _pinik_set(
                robot, checker, pos_sets, seed, kind="position"
            )
            for mode in ("dls", "nullspace"):
                peer = _pybullet(robot, tips, pos_sets, mode)
                if peer is None:
                    positions["pybullet_missing"] = "pybullet is not installed"
                    break
                positions[f"pybullet {mode}"] = peer
    return {"rows": rows, "positions": positions}


# --------------------------------------------------------------- part 2: relative
def part_relative(n_targets: int, seed: int) -> dict:
    a, b = "left_gripper", "right_gripper"
    robot = pinik.load_robot("baxter", tips=[a, b])
    checker = Checker(robot.model)
    rng = np.random.default_rng(seed + 2)
    u = pinik.PRESETS["precise"].distinct
    poses = []
    for _ in range(n_targets):
        P = checker.poses(robot.random_configuration(rng), (a, b))
        poses.append(P[a].inverse() * P[b])
    warm = [pinik.Target.relative(a, b, poses[0])]
    for limit in (0.05, None):  # both searches compiled before any is timed
        pinik.solve(robot, warm, all_solutions=True, time_limit=limit, seed=0)
    rows = {
        str(t): {"found": [], "verified": [], "elapsed": [], "stop": []} for t in RELATIVE_LIMITS
    }
    for i, M in enumerate(poses):
        target = [pinik.Target.relative(a, b, M)]
        for limit in RELATIVE_LIMITS:
            start = time.perf_counter()
            res = pinik.solve(
                robot,
                target,
                all_solutions=True,
                time_limit=limit,
                seed=seed + i,
                tolerance=TOL,
                orientation_tolerance=TOL,
            )
            elapsed = time.perf_counter() - start
            qs = [s.q for s in res.solutions]
            verified = sum(checker.relative_ok(q, a, b, M) for q in qs)
            if len(qs) > 1:  # every pair at least `distinct` apart
                X = np.array(qs)
                keep = pinik.search.minimize.distinct_rows(
                    X, robot.periodic, u * (1 - 1e-9), len(X)
                )
                verified = min(verified, len(keep))
            r = rows[str(limit)]
            r["found"].append(len(qs))
            r["verified"].append(int(verified))
            r["elapsed"].append(elapsed)
            r["stop"].append(res.stats.stop_reason)
        print(f"  relative target {i}: {rows['None']['found'][-1]} solutions", file=sys.stderr)
    return {
        "targets": n_targets,
        "distinct": u,
        "limits": {
            key: {
                "found_median": float(np.median(r["found"])),
                "found_min": int(np.min(r["found"])),
                "found_max": int(np.max(r["found"])),
                "verified_share": float(np.sum(r["verified"]) / max(np.sum(r["found"]), 1)),
                "elapsed_median_s": float(np.median(r["elapsed"])),
                "elapsed_max_s": float(np.max(r["elapsed"])),
                "elapsed_s": [float(t) for t in r["elapsed"]],
                "worst_overrun_s": float(
                    np.max(np.array(r["elapsed"]) - (float(key) if key != "None" else np.inf))
                )
                if key != "None"
                else None,
                "stop_reasons": sorted(set(r["stop"])),
            }
            for key, r in rows.items()
        },
    }


# --------------------------------------------------------------- part 3: elbow
def _wrap(d: np.ndarray) -> np.ndarray:
    return np.mod(d + np.pi, 2 * np.pi) - np.pi


def part_elbow(n_baxter: int, n_ur5: int, seed: int) -> dict:
    out: dict = {}
    # Baxter's left arm: gripper pose + elbow position, one solution
    arm = pinik.load_robot("baxter", tip="left_gripper")
    checker = Checker(arm.model)
    tip, elbow = "left_gripper", "left_lower_elbow"
    rng = np.random.default_rng(seed + 3)
    cases = []
    for _ in range(n_baxter):
        P = checker.poses(arm.random_configuration(rng), (tip, elbow))
        cases.append((P[tip], P[elbow].translation.copy()))

    def goal(M, p):
        return [pinik.Target.pose(M, frame=tip), pinik.Target.position(p, frame=elbow)]

    pinik.solve(arm, goal(*cases[0]), seed=0)
    times, ok, failed = [], [], []
    for i, (M, p) in enumerate(cases):
        start = time.perf_counter()
        res = pinik.solve(arm, goal(M, p), seed=seed + i, tolerance=TOL, orientation_tolerance=TOL)
        times.append(time.perf_counter() - start)
        q = res.best.q if res.reached else None
        good = checker.pose_ok(q, {tip: M}) and checker.position_ok(q, {elbow: p})
        ok.append(good)
        if not good:
            failed.append(seed + i)
    out["baxter"] = stats(times, ok) | {"failed_seeds": failed}
    print(f"  baxter arm + elbow: {np.mean(ok):.2%}", file=sys.stderr)

    # UR5: tool0 pose + forearm_link position, all solutions
    ur5 = pinik.load_robot("ur5")
    checker = Checker(ur5.model)
    tool, fore = "tool0", "forearm_link"
    try:
        import ur_analytic_ik
    except ImportError:
        ur_analytic_ik = None
    turn = pin.SE3(pin.utils.rotate("z", np.pi), np.zeros(3))  # its base: base_link turned
    rng = np.random.default_rng(seed + 4)
    cases = []
    for _ in range(n_ur5):
        P = checker.poses(ur5.random_configuration(rng), (tool, fore))
        cases.append((P[tool], P[fore].translation.copy()))
    pinik.solve(ur5, cases[0][0], all_solutions=True, seed=0)
    pinik.solve(
        ur5,
        [
            pinik.Target.pose(cases[0][0], frame=tool),
            pinik.Target.position(cases[0][1], frame=fore),
        ],
        all_solutions=True,
        seed=0,
    )
    counts = {"tool": [], "both": [], "subset": [], "verified": [], "analytic": [], "survive": []}
    counts["match"], counts["analytic_subset"], counts["subset_missing_seeds"] = [], [], []
    times = []
    for i, (M, p) in enumerate(cases):
        tool_only = pinik.solve(
            ur5, M, all_solutions=True, seed=seed + i, tolerance=TOL, orientation_tolerance=TOL
        )
        start = time.perf_counter()
        both = pinik.solve(
            ur5,
            [pinik.Target.pose(M, frame=tool), pinik.Target.position(p, frame=fore)],
            all_solutions=True,
            seed=seed + i,
            tolerance=TOL,
            orientation_tolerance=TOL,
        )
        times.append(time.perf_counter() - start)
        A = [ur5.theta_from_q(s.q) for s in tool_only.solutions]
        B = [ur5.theta_from_q(s.q) for s in both.solutions]
        counts["tool"].append(len(A))
        counts["both"].append(len(B))
        counts["subset"].append(all(any(np.linalg.norm(_wrap(b - x)) < 1e-3 for x in A) for b in B))
        if not counts["subset"][-1]:
            counts["subset_missing_seeds"].append(seed + i)
        counts["verified"].append(
            all(
                checker.pose_ok(s.q, {tool: M}) and checker.position_ok(s.q, {fore: p})
                for s in both.solutions
            )
        )
        if ur_analytic_ik is not None:
            truth = [
                np.asarray(s) for s in ur_analytic_ik.ur5.inverse_kinematics((turn * M).homogeneous)
            ]
            truth = [s for s in truth if checker.pose_ok(ur5.q_from_theta(s), {tool: M})]
            kept: list[np.ndarray] = []
            for s in truth:  # distinct modulo 2π
                if all(np.linalg.norm(_wrap(s - k)) >= 1e-3 for k in kept):
                    kept.append(s)
            survive = [s for s in kept if checker.position_ok(ur5.q_from_theta(s), {fore: p})]
            counts["analytic_subset"].append(
                all(any(np.linalg.norm(_wrap(b - s)) < 1e-3 for s in kept) for b in B)
            )
            counts["analytic"].append(len(kept))
            counts["survive"].append(len(survive))
            counts["match"].append(
                len(survive) == len(B)
                and all(any(np.linalg.norm(_wrap(b - s)) < 1e-3 for b in B) for s in survive)
            )
    out["ur5"] = {
        "targets": n_ur5,
        "tool_mean": float(np.mean(counts["tool"])),
        "both_mean": float(np.mean(counts["both"])),
        "subset_share": float(np.mean(counts["subset"])),
        "subset_missing_seeds": counts["subset_missing_seeds"],
        "verified_share": float(np.mean(counts["verified"])),
        "median_ms": float(np.median(times) * 1e3),
        "max_ms": float(np.max(times) * 1e3),
    }
    if counts["analytic"]:
        out["ur5"] |= {
            "analytic_mean": float(np.mean(counts["analytic"])),
            "survive_hist": {
                str(k): int(np.sum(np.array(counts["survive"]) == k))
                for k in sorted(set(counts["survive"]))
            },
            "survive_mean": float(np.mean(counts["survive"])),
            "analytic_subset_share": float(np.mean(counts["analytic_subset"])),
            "match_share": float(np.mean(counts["match"])),
        }
    print(f"  ur5 tool + forearm: {out['ur5']}", file=sys.stderr)
    return out


# --------------------------------------------------------------- part 4: mobile
MOBILE_BOX = ((-1.5, -1.0), (1.5, 1.0))
MOBILE_HEIGHT = 0.3


def part_mobile(n_targets: int, n_pink: int, seed: int) -> dict:
    """The UR5 on a planar base: tool poses beyond the arm's reach from the base's start.

    The robot is ``pinik.model.urdfgen.on_planar_base`` of example-robot-data's UR5 URDF,
    the base 0.3 m above the floor and free in x, y (:data:`MOBILE_BOX`) and yaw.
    Targets: tool0 poses of random configurations (the base anywhere in its box)
    farther from the base's start than the arm alone reaches. pinik from the start
    configuration (base at the origin) and without one; pink from the start.
    """
    from pinik.model.urdfgen import on_planar_base

    ur5 = pinik.load_robot("ur5")
    text = on_planar_base(ur5.urdf_path.read_text(), height=MOBILE_HEIGHT)
    robot = pinik.load_robot(text, tip="tool0", base_box=MOBILE_BOX)
    checker = Checker(robot.model)
    rng = np.random.default_rng(seed)
    sets: list[dict[str, pin.SE3]] = []
    start_point = np.array([0.0, 0.0, MOBILE_HEIGHT])
    while len(sets) < n_targets:
        M = robot.fk(robot.random_configuration(rng))
        if np.linalg.norm(M.translation - start_point) > ur5.reach:
            sets.append({"tool0": M})
    out: dict = {"dof": robot.dof, "arm_reach_m": ur5.reach, "box": MOBILE_BOX}
    pinik.solve(robot, sets[0]["tool0"], seed=0)
    for mode in ("from_start", "global"):
        times, ok = [], []
        for i, targets in enumerate(sets):
            start = robot.neutral() if mode == "from_start" else None
            began = time.perf_counter()
            res = pinik.solve(
                robot,
                targets["tool0"],
                seed=seed + i,
                start=start,
                tolerance=TOL,
                orientation_tolerance=TOL,
            )
            times.append(time.perf_counter() - began)
            ok.append(checker.pose_ok(res.best.q if res.reached else None, targets))
        out[mode] = stats(times, ok)
        print(f"  mobile pinik {mode}: {out[mode]}", file=sys.stderr)
    try:
        out["pink"] = _pink(robot, ("tool0",), sets[:n_pink])
    except Exception as exc:  # a peer that cannot take a planar joint is reported, not fatal
        out["pink"] = None
        out["pink_error"] = f"{type(exc).__name__}: {exc}"[:200]
    print(f"  mobile pink: {out.get('pink')}", file=sys.stderr)
    return out


def markdown_mobile(mobile: dict) -> list[str]:
    lines = [
        "### A mobile manipulator: the UR5 on a planar base",
        "",
        f"{mobile['dof']} degrees of freedom (base x, y, yaw and the arm's 6); the base box "
        f"x, y in {mobile['box'][0]}–{mobile['box'][1]} m. Every target is farther from the "
        f"base's start than the arm alone reaches ({mobile['arm_reach_m']:.2f} m), so the base "
        "must move; an answer counts only inside the box and within 1e-5 of the pose.",
        "",
        "| method | success | median / p95 [ms] |",
        "|---|---|---|",
    ]
    for key, label in (
        ("from_start", "pinik, from the start configuration"),
        ("global", "pinik, no start (global)"),
        ("pink", "pink, from the start configuration"),
    ):
        s = mobile.get(key)
        if s:
            lines.append(
                f"| {label} | {s['success']:.1%} (n={s['n']}) | "
                f"{s['median_ms']:.3f} / {s['p95_ms']:.3f} |"
            )
        else:
            why = mobile.get("pink_error", "not installed") if key == "pink" else "–"
            lines.append(f"| {label} | – ({why}) | – |")
    return lines + [""]


# --------------------------------------------------------------- report
def _cell(s: dict | None, base: dict | None = None) -> str:
    if not s:
        return " – | – | – |"
    ratio = f" {s['median_ms'] / base['median_ms']:.1f}× |" if base else ""
    return f" {s['success']:.1%} (n={s['n']}) | {s['median_ms']:.3f} / {s['p95_ms']:.3f} |" + ratio


def markdown_trees(trees: dict) -> list[str]:
    rows = trees["rows"]
    lines = [
        "### Both tips at once (6D, tolerance 1e-5 per target, no start configuration)",
        "",
        "| robot (tips) | DoF | pinik success | pinik median / p95 [ms] | "
        "per-arm success | per-arm median / p95 [ms] | ratio | "
        "pink success | pink median / p95 [ms] | ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        pk = r["pinik"]
        line = (
            f"| {r['robot']} ({', '.join(r['tips'])}) | {r['dof']} | {pk['success']:.2%} | "
            f"{pk['median_ms']:.3f} / {pk['p95_ms']:.3f} |"
        )
        if r["per-arm"]:
            line += _cell(r["per-arm"], pk)
        else:
            line += f" – ({r['per-arm_skipped']}) | – | – |"
        line += _cell(r.get("pink"), pk) if r.get("pink") else " – | – | – |"
        lines.append(line)
    lines += [
        "",
        "ratio: the method's median time over pinik's on the same run (above 1: pinik is "
        "faster, below 1: the method is). Times cover every attempt, failures included. "
        "per-arm: each arm's chain (`load_robot(name, tip=...)`) solved on its own, "
        "time = both solves; only where the chains share no joint (TIAGo dual and "
        "TALOS share the torso: two per-arm answers would each set it). pink: one "
        "`FrameTask` per tip (costs 1), `solve_ik(..., dt=1, solver='daqp')` + integrate "
        f"from the neutral configuration, up to {PINK_ITERS} steps or {PINK_BUDGET} s per "
        "target, configuration limits only (scripts/peers/pink_multi.py).",
    ]
    pinks = {r["robot"]: r["pink"] for r in rows if r.get("pink")}
    if pinks:
        lines.append(
            "pink's successes took at most "
            + ", ".join(
                f"{p['max_steps_of_successes']} steps, median "
                + (f"{p['success_median_ms']:.1f} ms" if p["success_median_ms"] else "–")
                + f" ({n})"
                for n, p in pinks.items()
            )
            + ": its failures are local minima or joint limits, not the step budget, "
            "and its median time is mostly the budget its failures use up."
        )
    dl = {r["robot"]: r["pink default limits"] for r in rows if r.get("pink default limits")}
    if dl:
        lines.append(
            "With pink's default limits (configuration and velocity) and dt = "
            f"{PINK_DEFAULT_DT} s instead, success / infeasible QP (`NoSolutionFound`): "
            + ", ".join(f"{n} {s['success']:.1%} / {s['qp_failures']:.1%}" for n, s in dl.items())
            + "."
        )
    failed = {r["robot"]: r["pinik_failed_seeds"] for r in rows if r["pinik_failed_seeds"]}
    if failed:
        lines.append(
            "pinik's failing targets (index = seed): "
            + "; ".join(f"{n}: {v[:20]}" for n, v in failed.items())
        )
    pos = trees.get("positions")
    if pos:
        pk = pos["pinik"]
        lines += [
            "",
            "### Baxter, both gripper positions (3D per tip, tolerance 1e-5 m)",
            "",
            "| method | success | median / p95 [ms] | ratio | reached ignoring limits |",
            "|---|---|---|---|---|",
            f"| pinik | {pk['success']:.2%} (n={pk['n']}) | "
            f"{pk['median_ms']:.3f} / {pk['p95_ms']:.3f} | 1.0× | – |",
        ]
        for mode in ("dls", "nullspace"):
            s = pos.get(f"pybullet {mode}")
            if s:
                lines.append(
                    f"| pybullet calculateInverseKinematics2 ({mode}) |{_cell(s, pk)} "
                    f"{s['reached_ignoring_limits']:.1%} |"
                )
        if pos.get("pybullet_missing"):
            lines.append(
                f"| pybullet calculateInverseKinematics2 | – ({pos['pybullet_missing']}) |"
            )
        lines += [
            "",
            "pybullet's `calculateInverseKinematics2` has no orientation argument, hence "
            "position targets. From the neutral configuration, repeated calls (100 "
            f"iterations each, residual 1e-7) up to {PYBULLET_CALLS} calls or "
            f"{PYBULLET_BUDGET} s. dls: no limit arguments (its default damped least "
            "squares; an answer outside the joint limits is a failure, the last column "
            "counts answers meeting the positions anyway); nullspace: limits, ranges and "
            "rest poses (the neutral configuration) passed, pybullet's null-space IK.",
        ]
        ns = pos.get("pybullet nullspace")
        if ns and ns["all_zero_answers"] > 0:
            lines.append(
                f"In nullspace mode {ns['all_zero_answers']:.1%} of the attempts ended on an "
                "all-zero answer: `calculateInverseKinematics2` returns a zero vector when "
                "given the null-space arguments (also with one end effector), while "
                "`calculateInverseKinematics` moves the arm with the same arguments; so "
                "`calculateInverseKinematics2` has no limit-respecting mode here, and its "
                "dls answers mostly leave the joint limits."
            )
        if pos["pinik_failed_seeds"]:
            lines.append(f"pinik's failing targets (seeds): {pos['pinik_failed_seeds'][:20]}")
    return lines


def markdown_relative(rel: dict) -> list[str]:
    lines = [
        "",
        f"### Baxter hand-over, all distinct solutions against time ({rel['targets']} targets)",
        "",
        "| time_limit [s] | solutions median (min–max) | verified | "
        "elapsed median / max [s] | worst overrun [s] | stop |",
        "|---|---|---|---|---|---|",
    ]
    for key, r in rel["limits"].items():
        lines.append(
            f"| {'none' if key == 'None' else key} | {r['found_median']:.0f} "
            f"({r['found_min']}–{r['found_max']}) | {r['verified_share']:.1%} | "
            f"{r['elapsed_median_s']:.3f} / {r['elapsed_max_s']:.3f} | "
            + (f"{r['worst_overrun_s']:+.3f}" if r["worst_overrun_s"] is not None else "–")
            + f" | {', '.join(r['stop_reasons'])} |"
        )
    lines += [
        "",
        '`Target.relative("left_gripper", "right_gripper", M)`, M = the right gripper\'s '
        "placement in the left gripper's in random configurations; tolerance 1e-5. The "
        "solutions of a 6D relative target on 14 joints form an 8-dimensional set, so "
        f'"all" is a covering of it at spacing `distinct` ({rel["distinct"]} rad), not a '
        "finite count: the number grows with the budget until the search's own budget of "
        "local searches ends it (stop `max_local`). verified: the share of returned "
        "solutions that plain Pinocchio FK puts within 1e-5 of M, inside the limits, "
        "pairwise at least `distinct` apart. worst overrun: the largest elapsed time "
        "minus its time_limit; every call's time is in out/bench_multi.json.",
    ]
    return lines


def markdown_elbow(elbow: dict) -> list[str]:
    b, u = elbow["baxter"], elbow["ur5"]
    lines = [
        "",
        "### Elbow targets",
        "",
        "| robot | targets | success | median / p95 [ms] |",
        "|---|---|---|---|",
        f"| Baxter left arm: left_gripper pose + left_lower_elbow position, one solution | "
        f"{b['n']} | {b['success']:.2%} | {b['median_ms']:.3f} / {b['p95_ms']:.3f} |",
        "",
        "| UR5: tool0 pose + forearm_link position, all solutions | value |",
        "|---|---|",
        f"| targets | {u['targets']} |",
        f"| solutions, tool0 only (mean) | {u['tool_mean']:.2f} |",
        f"| solutions, tool0 + forearm_link (mean) | {u['both_mean']:.2f} |",
        f"| targets whose tool + forearm solutions are all among pinik's tool-only ones | "
        f"{u['subset_share']:.1%} |",
        f"| targets whose solutions all pass FK (both terms) and limits | "
        f"{u['verified_share']:.1%} |",
        f"| time median / max [ms] | {u['median_ms']:.2f} / {u['max_ms']:.2f} |",
    ]
    if "analytic_mean" in u:
        hist = ", ".join(f"{k}: {n}" for k, n in u["survive_hist"].items())
        lines += [
            f"| analytic solutions in limits (ur-analytic-ik, mean) | {u['analytic_mean']:.2f} |",
            f"| targets whose tool + forearm solutions are all among the analytic ones | "
            f"{u['analytic_subset_share']:.1%} |",
            f"| analytic solutions meeting the forearm target: mean; survivors: targets | "
            f"{u['survive_mean']:.2f}; {hist} |",
            f"| targets where pinik's set equals the surviving analytic set | "
            f"{u['match_share']:.1%} |",
        ]
    lines += [
        "",
        "Solutions are compared modulo 2π at 1e-3 rad. forearm_link's origin is the "
        "elbow joint, which only the shoulder pan and lift move; the analytic branches "
        "(shoulder left / right, elbow up / down, wrist flip) each change the shoulder "
        "lift, so generically only the sampled configuration's own branch keeps the "
        "elbow there (the survivors column). A tool + forearm solution missing from "
        "pinik's tool-only set is a tool-only solution pinik's all-solutions search "
        "missed on that target (the tool-only recall is measured in docs/bench_ik.md).",
    ]
    if u["subset_missing_seeds"]:
        lines.append(
            "UR5 targets (seeds) where pinik's tool-only set missed the tool + forearm "
            f"solution: {u['subset_missing_seeds'][:20]}"
        )
    if b["failed_seeds"]:
        lines.append(f"Baxter arm + elbow failing targets (seeds): {b['failed_seeds'][:20]}")
    return lines


def markdown(trees, rel, elbow, mobile=None) -> str:
    lines: list[str] = []
    if trees:
        lines += markdown_trees(trees)
    if rel:
        lines += markdown_relative(rel)
    if elbow:
        lines += markdown_elbow(elbow)
    if mobile:
        lines += markdown_mobile(mobile)
    return "\n".join(lines).strip("\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=1000, help="target sets per tree robot")
    parser.add_argument(
        "--pink-targets", type=int, default=100, help="of those, how many pink gets"
    )
    parser.add_argument(
        "--pybullet-targets", type=int, default=1000, help="Baxter position sets for pybullet"
    )
    parser.add_argument("--relative-targets", type=int, default=10, help="hand-over targets")
    parser.add_argument("--elbow-targets", type=int, default=300, help="Baxter arm + elbow")
    parser.add_argument("--ur5-targets", type=int, default=100, help="UR5 tool + forearm")
    parser.add_argument("--mobile-targets", type=int, default=300, help="mobile UR5 poses")
    parser.add_argument(
        "--parts",
        nargs="+",
        choices=PARTS,
        default=list(PARTS),
        help="parts to run: trees (1), relative (2), elbow (3), mobile (4); default all",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("out/bench_multi.json"))
    parser.add_argument(
        "--md",
        type=Path,
        default=None,
        help="Markdown report (default: docs/bench_multi.md when all parts run, none otherwise)",
    )
    args = parser.parse_args(argv)
    trees = rel = elbow = None
    wall = time.perf_counter()
    if "trees" in args.parts:
        print("tree robots ...", file=sys.stderr)
        trees = part_trees(args.targets, args.pink_targets, args.pybullet_targets, args.seed)
    if "relative" in args.parts:
        print("relative targets ...", file=sys.stderr)
        rel = part_relative(args.relative_targets, args.seed)
    if "elbow" in args.parts:
        print("elbow targets ...", file=sys.stderr)
        elbow = part_elbow(args.elbow_targets, args.ur5_targets, args.seed)
    mobile = None
    if "mobile" in args.parts:
        print("mobile base ...", file=sys.stderr)
        mobile = part_mobile(args.mobile_targets, args.pink_targets, args.seed)
    wall = time.perf_counter() - wall
    env = f"PYTHONPATH={os.environ['PYTHONPATH']} " if os.environ.get("PYTHONPATH") else ""
    command = (
        env
        + "python scripts/bench_multi.py "
        + " ".join(argv if argv is not None else sys.argv[1:])
    )
    text = (
        f"Command: `{command.strip()}` ({platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, Pinocchio {pin.__version__}, {pinik_source()}; "
        f"{args.targets} "
        f"target sets per tree robot, pink on {args.pink_targets}, pybullet on "
        f"{args.pybullet_targets}; the whole run {wall:.0f} s; timings are wall-clock "
        "on a shared machine, compare the ratios).\n\n" + markdown(trees, rel, elbow, mobile)
    )
    print(text)
    md = args.md
    if md is None and set(args.parts) == set(PARTS):
        md = Path("docs/bench_multi.md")
    if md is not None:
        md.parent.mkdir(parents=True, exist_ok=True)
        md.write_text(text + "\n")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    meta = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "pinocchio": pin.__version__,
        "command": command.strip(),
        "pinik": pinik_source(),
        "wall_s": wall,
    }
    args.out.write_text(
        json.dumps(
            {"meta": meta, "trees": trees, "relative": rel, "elbow": elbow, "mobile": mobile},
            indent=2,
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
