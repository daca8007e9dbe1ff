"""Benchmark pinik's inverse kinematics against its peers, side by side in one run.

Three parts, each printed as a Markdown table (and saved to out/bench_ik.json):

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

Usage:
    python scripts/bench_ik.py                      # the full benchmark (a few minutes)
    python scripts/bench_ik.py --targets 200 --ikpy-targets 50 --all-targets 50
    python scripts/bench_ik.py --parts all panda    # only parts 2 and 4
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.optimize import linear_sum_assignment

import pinik

TOL = 1e-5
PARTS = ("single", "all", "paper", "panda")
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
            str(t): {"found": [], "recall": [], "elapsed": [], "over": []} for t in PANDA_LIMITS
        }
        unions = []
        for i in range(n_targets):
            M = robot.fk(robot.random_configuration(rng))
            target = (
                pinik.Target.pose(M) if kind == "pose" else pinik.Target.position(M.translation)
            )
            runs = [
                _solutions(robot, pinik.solve(robot, target, all_solutions=True, seed=1000 + k))
                for k in range(UNION_RUNS)
            ]
            stacked = np.vstack(runs)
            keep = pinik.search.minimize.distinct_rows(stacked, robot.periodic, u, len(stacked))
            union = stacked[keep]
            unions.append(len(union))
            for limit in PANDA_LIMITS:
                start = time.perf_counter()
                res = pinik.solve(robot, target, all_solutions=True, time_limit=limit, seed=i)
                elapsed = time.perf_counter() - start
                row = rows[str(limit)]
                row["found"].append(len(res.solutions))
                row["recall"].append(_recall(robot, union, _solutions(robot, res), u))
                row["elapsed"].append(elapsed)
                row["over"].append(elapsed - limit if limit is not None else 0.0)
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
            limit = "none" if key == "None" else key
            lines.append(
                f"| {kind} (union {part['union_median']:.0f}) | {limit} | "
                f"{r['found_median']:.0f} | {r['recall_median']:.1%} / {r['recall_min']:.1%} | "
                f"{r['elapsed_median_s']:.3f} / {r['elapsed_max_s']:.3f} | "
                f"{r['worst_overrun_s']:+.4f} |"
            )
    lines.append("")
    lines.append("worst overrun: the largest elapsed time minus its time_limit (negative: within).")
    return lines


def markdown(
    single: list[dict], all_sol: dict | None, paper: dict | None, panda: dict | None = None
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
        "--parts",
        nargs="+",
        choices=PARTS,
        default=list(PARTS),
        help="parts to run: single (1), all (2, UR5), paper (3), panda (4); default all four",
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
    single, all_sol, paper, panda = [], None, None, None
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
    command = "python scripts/bench_ik.py " + " ".join(argv if argv is not None else sys.argv[1:])
    text = (
        f"Command: `{command.strip()}` ({platform.machine()}, Python {platform.python_version()}, "
        f"Pinocchio {pin.__version__}; {args.targets} targets per robot, IKPy on "
        f"{args.ikpy_targets}).\n\n" + markdown(single, all_sol, paper, panda)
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
            {"meta": meta, "single": single, "all": all_sol, "paper": paper, "panda": panda},
            indent=2,
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
