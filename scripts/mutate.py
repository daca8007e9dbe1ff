"""Mutation testing by hand-picked source edits: do the tests catch these bugs?

Each mutation is one exact text replacement in one source file, plus the tests
that should catch it. For each, the repository is copied to a temporary folder
(source and tests only, so the copy has no ``__pycache__``; its numba cache
folder is its own, seeded with this checkout's compiled kernels unless the
mutation is in a kernel file), the edit is applied (the old text must occur
exactly once, otherwise the mutation is STALE: the code changed and the snippet
needs refreshing), and the selected tests run with ``pytest -x -q``. A failing
run KILLS the mutation; a passing one means it SURVIVED: no test noticed the bug.

Usage:
    python scripts/mutate.py                 # every mutation (several minutes)
    python scripts/mutate.py --list          # names, files and test selections
    python scripts/mutate.py --only tunnel-growth-shrinks --only bayes-stop
    python scripts/mutate.py --baseline      # first check the selections pass unmutated
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Mutation:
    """One bug to plant: replace ``old`` (found exactly once) by ``new`` in ``file``."""

    name: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]
    why: str = ""


MUTATIONS = [
    # A mutation whose text is gone is reported STALE: refresh its snippet with the code.
    Mutation(
        "grasp-cutback-skipped",
        "pinik/hands/grasp.py",
        "        if after.free or not before.free:\n            return q2, W2, after",
        "        if True:\n            return q2, W2, after",
        ("tests/test_grasp.py",),
        "the polish keeps a step that creates a collision instead of cutting it back",
    ),
    Mutation(
        "grasp-clearance-residual-dropped",
        "pinik/hands/grasp.py",
        "            if prox.distance < wanted:\n                rows.append(",
        "            if False:\n                rows.append(",
        ("tests/test_grasp.py",),
        "the polish ignores pairs that come too close",
    ),
    Mutation(
        "descent-keeps-first-end-point",
        "pinik/kernels/mlsl.py",
        "    if ok or f < best_f:\n        best_f = f",
        "    if ok or best_f == np.inf:\n        best_f = f",
        ("tests/test_local.py", "tests/test_solve.py", "tests/test_tunnel.py"),
        "the compiled first-solution search returns its first end point, not the closest",
    ),
    Mutation(
        "bayes-stop",
        "pinik/search/minimize.py",
        "    return w * (n - 1) / (n - w - 2)",
        "    return w * (n - 1) / (n + w - 2)",
        ("tests/test_oracles.py", "tests/test_search.py"),
        "the Bayesian estimate of the number of minima is too low: the search stops early",
    ),
    Mutation(
        "distinct-merge-threshold",
        "pinik/kernels/mlsl.py",
        "        if best < distinct:\n            hits[j] += 1",
        "        if best < 0.01 * distinct:\n            hits[j] += 1",
        (
            "tests/test_oracles.py",
            "tests/test_search.py",
            "tests/test_solve.py",
            "tests/test_validation.py",
        ),
        "local minima 0.002–0.2 rad apart count as different solutions",
    ),
    Mutation(
        "distinct-rows-threshold",
        "pinik/kernels/mlsl.py",
        "    r2 = distinct * distinct",
        "    r2 = 1e-4 * distinct * distinct",
        (
            "tests/test_oracles.py",
            "tests/test_search.py",
            "tests/test_solve.py",
            "tests/test_validation.py",
        ),
        "the compiled filter keeps rows 0.002–0.2 apart as distinct solutions",
    ),
    Mutation(
        "critical-distance-exponent",
        "pinik/kernels/mlsl.py",
        "    return value ** (1.0 / dim) / math.sqrt(math.pi)",
        "    return value ** (0.5 / dim) / math.sqrt(math.pi)",
        ("tests/test_oracles.py",),
        "MLSL's critical distance is not the radius of a ball of the intended volume",
    ),
    # ------------------------------------------------------------------------------ stable
    Mutation(
        "tunnel-growth-shrinks",
        "pinik/path/tunnel.py",
        "            half = half + np.maximum(delta, params.min_growth * half)",
        "            half = half - np.maximum(delta, params.min_growth * half)",
        ("tests/test_tunnel.py",),
        "Eq. 5: a missed target shrinks the box instead of growing it",
    ),
    Mutation(
        "tunnel-growth-ignores-eq6",
        "pinik/path/tunnel.py",
        "            delta = params.m * abs(e - settings.tolerance) / robot.dof",
        "            delta = 0.0 * abs(e - settings.tolerance) / robot.dof",
        ("tests/test_tunnel.py",),
        "Eq. 6: the box grows by the minimum growth only, whatever the miss",
    ),
    Mutation(
        "tunnel-box-not-cut-at-limits",
        "pinik/path/tunnel.py",
        "        np.where(cont, lo, np.maximum(robot.lower, lo)),\n",
        "        lo,\n",
        ("tests/test_tunnel.py",),
        "Eq. 4's box reaches past the joint limits",
    ),
    Mutation(
        "tunnel-starts-not-diverse",
        "pinik/path/tunnel.py",
        "        pick = int(np.argmax(nearest))",
        "        pick = int(np.argmin(nearest))",
        ("tests/test_tunnel.py",),
        "the k starts are the same solution again instead of the farthest ones",
    ),
    Mutation(
        "repulsion-cutoff-u-not-u2",
        "pinik/kernels/mlsl.py",
        "                if d2 >= u2:\n                    near = False",
        "                if d2 >= u:\n                    near = False",
        ("tests/test_targets.py", "tests/test_local.py", "tests/test_oracles.py"),
        "Eq. 2: the search's repulsion compares a squared distance against u, not u²",
    ),
    Mutation(
        "orientation-error-sign",
        "pinik/ik/targets.py",
        "weight * pin.log3(M.rotation @ self.rotation_goal.T)])",
        "weight * pin.log3(self.rotation_goal @ M.rotation.T)])",
        ("tests/test_targets.py",),
        "the pose residual's rotation part has the wrong sign for its Jacobian",
    ),
    Mutation(
        "mimic-multiplier-ignored",
        "pinik/model/mimic.py",
        "        direct[index[m.follower]] = (index[m.leader], m.multiplier, m.offset)",
        "        direct[index[m.follower]] = (index[m.leader], 1.0, m.offset)",
        ("tests/test_loading.py",),
        "a mimic follower moves like its leader whatever the URDF's multiplier",
    ),
    Mutation(
        "reach-cloud-draws-unreached-cells",
        "pinik/analysis/reach.py",
        "        mask = self.fraction > 0",
        "        mask = self.fraction >= 0",
        ("tests/test_pages.py",),
        "the reachability point cloud also shows cells that were never reached",
    ),
    Mutation(
        "reach-counts-one-solution",
        "pinik/analysis/reach.py",
        "    counts[cell, o] = np.maximum(1, counted)",
        "    counts[cell, o] = 1",
        ("tests/test_reach.py",),
        "reachability maps count one solution per reached sample",
    ),
    # ------------------------------------------------------------------- collision-free IK
    Mutation(
        "collision-end-point-not-checked",
        "pinik/ik/collisionproblem.py",
        "        if self.collisions.free(q, self.clearance):\n"
        "            self.successes += int(ok)",
        "        if True:\n            self.successes += int(ok)",
        ("tests/test_clearance.py", "tests/test_track_collisions.py"),
        "the collision-aware search takes every end point that reaches the target as free",
    ),
    Mutation(
        "collision-gradient-sign",
        "pinik/collision/model.py",
        "            (self.joints[self.first[k]], near.point1, -1.0),",
        "            (self.joints[self.first[k]], near.point1, 1.0),",
        ("tests/test_clearance.py",),
        "the signed distance's gradient adds the first shape's motion instead of subtracting it",
    ),
    Mutation(
        "collision-warm-start",
        "pinik/collision/hand.py",
        "            request.enable_cached_gjk_guess = False",
        "            request.enable_cached_gjk_guess = True",
        ("tests/test_clearance.py", "tests/test_grasp.py"),
        "GJK starts from the previous query's guess (a stale one lets a penetrating pair pass)",
    ),
    Mutation(
        "collision-world-pairs-dropped",
        "pinik/collision/model.py",
        "                pairs += [(m, k) for m in moving]",
        "                pairs += [(m, k) for m in moving[:1]]",
        ("tests/test_clearance.py", "tests/test_track_collisions.py"),
        "only one robot shape is checked against each obstacle",
    ),
    Mutation(
        "motion-not-checked",
        "pinik/path/tunnel.py",
        "        return all(model.free(pin.interpolate(robot.model, q0, q1, k / n))"
        " for k in range(1, n))",
        "        return all(model.free(pin.interpolate(robot.model, q0, q1, k / n))"
        " for k in range(1))",
        ("tests/test_track_collisions.py",),
        "track checks the path's configurations but not the motion between them",
    ),
    Mutation(
        "srdf-pairs-not-removed",
        "pinik/collision/selfpairs.py",
        "        pin.removeCollisionPairsFromXML(model, geom, text, False)",
        "        pass",
        ("tests/test_selfpairs.py",),
        "the SRDF's disabled pairs stay checked",
    ),
    Mutation(
        "slot-seeds-shifted",
        "pinik/batch/solve.py",
        "        seeds = b.seed + i if contiguous else",
        "        seeds = b.seed + i + 1 if contiguous else",
        ("tests/test_pool.py",),
        "chunks on a pool search target i with the seed of target i + 1",
    ),
    Mutation(
        "batch-best-not-first",
        "pinik/batch/result.py",
        "            best, first = rows[counts > 0], starts[counts > 0]",
        "            best, first = rows[counts > 0], starts[counts > 0] + (counts[counts > 0] > 1)",
        ("tests/test_pool.py",),
        "a BatchResult's best configuration is a target's second solution, not its best",
    ),
    Mutation(
        "array-rotations-not-orthonormalised",
        "pinik/ik/targets.py",
        "    noisy = np.flatnonzero(ortho > 1e-12)",
        "    noisy = np.flatnonzero(ortho > 1e-6)",
        ("tests/test_pool.py",),
        "Targets.poses keeps a slightly-off rotation that Target.pose would re-orthonormalise",
    ),
    Mutation(
        "relative-jacobian-misses-the-lever",
        "pinik/kernels/sets.py",
        "            vx = Jb[0, q] - Ja[0, q] + (dy * oz - dz * oy)",
        "            vx = Jb[0, q] - Ja[0, q]",
        ("tests/test_targetset.py",),
        "a relative target's Jacobian forgets that frame a's turning moves b relative to it",
    ),
    Mutation(
        "set-success-reads-the-last-term",
        "pinik/kernels/sets.py",
        "        pmax = max(pmax, pe)",
        "        pmax = pe",
        ("tests/test_targetset.py",),
        "a set's local search stops once its last term is met, whatever the others",
    ),
    Mutation(
        "set-parts-never-joined",
        "pinik/ik/targetset.py",
        "            joined = [p for p in parts if p[1] & cols]",
        "            joined = []",
        ("tests/test_targetset.py",),
        "terms that share joints (a torso) are searched as parts of their own",
    ),
    Mutation(
        "planar-y-turns",
        "pinik/model/chain.py",
        "                    row[AXIS_PRISMATIC] = 1.0 if axis < 2 else 0.0",
        "                    row[AXIS_PRISMATIC] = 1.0 if axis < 1 else 0.0",
        ("tests/test_targetset.py",),
        "a planar base's y is read as a turn, not a slide",
    ),
    Mutation(
        "upright-rank-in-the-table",
        "pinik/kernels/layout.py",
        '    KindRow("upright", 6, 5, 2,',
        '    KindRow("upright", 6, 6, 2,',
        ("tests/test_kinds.py",),
        "the kinds' table says an upright target fixes all six tip motions, not five",
    ),
    Mutation(
        "closed-form-wrist-turn-dropped",
        "pinik/kernels/analytic.py",
        "        q5, q4 = pairs[j, 0], -pairs[j, 1]",
        "        q5, q4 = pairs[j, 0], pairs[j, 1]",
        ("tests/test_closed_form.py",),
        "a spherical wrist's joint 4 turns the wrong way",
    ),
    Mutation(
        "closed-form-sweep-not-refined",
        "pinik/ik/analytic.py",
        "            if between.size == 0 or len(angles) > MAX_ANGLES:",
        "            if True:",
        ("tests/test_closed_form.py",),
        "a seven-joint sweep keeps its first grid and misses the curves between",
    ),
]


def _sources(root: Path) -> list[str]:
    """The repository's files (tracked and new, not ignored), or a plain walk without git."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        return [f for f in out.splitlines() if (root / f).is_file()]
    except (OSError, subprocess.CalledProcessError):
        skip = {".git", "__pycache__", ".venv", "out", ".pytest_cache", ".mypy_cache"}
        return [
            str(p.relative_to(root))
            for p in root.rglob("*")
            if p.is_file() and not skip & set(p.relative_to(root).parts)
        ]


def _copy(root: Path, dest: Path) -> None:
    for rel in _sources(root):
        if "__pycache__" in Path(rel).parts:
            continue
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / rel, target)


def _seed_kernels(copy: Path, root: Path) -> None:
    """Give the copy this checkout's compiled kernels when its kernel files are unchanged.

    The kernels are kept under a key that hashes the text of every kernel file
    (pinik/kernels/jit.py), so a mutation in a kernel file gets a key of its own
    and compiles afresh; any other mutation runs on the kernels already compiled.
    """
    from pinik.kernels import jit

    key = jit.package_key(copy / "pinik")
    compiled = jit.cache_root() / f"kernels-{key}"
    if key == jit.package_key(ROOT / "pinik") and compiled.is_dir():
        shutil.copytree(compiled, root / f"kernels-{key}", dirs_exist_ok=True)


def _pytest(copy: Path, tests: tuple[str, ...], timeout: float) -> tuple[int | None, str]:
    """Run the selection in ``copy``; (exit code or None on timeout, last output lines)."""
    env = dict(os.environ, PYTHONPATH=str(copy), NUMBA_CACHE_DIR=str(copy / ".numba-cache"))
    env.pop("PINIK_KERNEL_CACHE", None)
    _seed_kernels(copy, Path(env["NUMBA_CACHE_DIR"]) / "pinik")
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    try:
        done = subprocess.run(
            cmd, cwd=copy, env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return None, "timed out"
    tail = (done.stdout + done.stderr).strip().splitlines()[-3:]
    return done.returncode, " | ".join(tail)


def run(mutation: Mutation | None, tests: tuple[str, ...], timeout: float) -> tuple[str, str]:
    """Plant ``mutation`` (None: none) in a fresh copy and run ``tests``; (verdict, detail)."""
    with tempfile.TemporaryDirectory(prefix="pinik-mutant-") as tmp:
        copy = Path(tmp)
        _copy(ROOT, copy)
        if mutation is not None:
            path = copy / mutation.file
            if not path.exists():
                return "STALE", f"{mutation.file} does not exist"
            text = path.read_text()
            found = text.count(mutation.old)
            if found != 1:
                return "STALE", f"old text found {found} times in {mutation.file}"
            path.write_text(text.replace(mutation.old, mutation.new))
        code, detail = _pytest(copy, tests, timeout)
    if code is None:
        return "KILLED", "timeout"  # an endless loop is caught too
    if code == 0:
        return "SURVIVED", detail
    if code == 5:
        return "ERROR", "no tests collected: " + detail
    if code in (2, 3, 4):
        return "KILLED", f"pytest exit {code} (collection/usage error): {detail}"
    return "KILLED", detail


def main(argv: list[str] | None = None) -> int:
    """Run the mutations; exit 1 if any survived or went stale."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true", help="list the mutations and exit")
    parser.add_argument(
        "--only", action="append", metavar="NAME", help="run only this mutation (repeatable)"
    )
    parser.add_argument(
        "--baseline",
        action="store_true",
        help="first run each selection on the unmutated copy (it must pass)",
    )
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per test run")
    args = parser.parse_args(argv)
    names = {m.name for m in MUTATIONS}
    if len(names) != len(MUTATIONS):
        parser.error("two mutations share a name")
    chosen = MUTATIONS
    if args.only:
        unknown = sorted(set(args.only) - names)
        if unknown:
            parser.error(f"unknown mutation(s) {unknown}; see --list")
        chosen = [m for m in MUTATIONS if m.name in args.only]
    if args.list:
        for m in chosen:
            print(f"{m.name:36s} {m.file:18s} {' '.join(m.tests)}\n    {m.why}")
        return 0
    if args.baseline:
        for tests in sorted({m.tests for m in chosen}):
            verdict, detail = run(None, tests, args.timeout)
            if verdict != "SURVIVED":
                print(f"baseline fails for {' '.join(tests)}: {detail}")
                return 2
        print("baseline: every selection passes unmutated")
    results = []
    for m in chosen:
        began = time.perf_counter()
        verdict, detail = run(m, m.tests, args.timeout)
        results.append((m, verdict))
        print(
            f"{verdict:8s} {m.name:36s} {time.perf_counter() - began:6.1f} s  {detail}", flush=True
        )
    killed = sum(v == "KILLED" for _, v in results)
    print(f"\nscore: {killed} / {len(results)} killed")
    for label in ("SURVIVED", "STALE", "ERROR"):
        names_ = [m.name for m, v in results if v == label]
        if names_:
            print(f"{label.lower()}: {', '.join(names_)}")
    return 0 if killed == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
