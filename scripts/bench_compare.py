"""Run the benchmarks on two checkouts back to back, for a before/after comparison.

Each benchmark runs once per checkout, alternating (A, B, A, B, ...), with
``PYTHONPATH`` set to the checkout so that its own ``pinik`` is imported, and writes
its JSON and Markdown report to ``OUT/<bench>-<label>.{json,md}`` (the checkouts'
``docs/`` are not touched). The sizes are the quick ones below, chosen so the whole
comparison takes minutes; every run of a benchmark uses the same arguments and the
same peers. Put the reports side by side to compare.

Usage:
    git worktree add --detach /tmp/base <commit>
    python scripts/bench_compare.py --checkouts /tmp/base . --labels before after
    python scripts/bench_compare.py --only bench_ik bench_paths ...
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

BENCHES = {
    "bench_ik": ["--parts", "single", "--targets", "300", "--ikpy-targets", "10"],
    "bench_ik_analytic": ["--parts", "analytic", "--analytic-targets", "50", "--no-cold"],
    "bench_paths": ["--arms", "ur5", "--sets", "I", "--seeds", "2", "--no-plots"],
    "bench_hands": ["--quick"],
    "bench_batch": ["--parts", "cold", "--sizes", "100,600,5000"],
    "bench_collision": [
        "--parts", "clutter,self", "--clutter-targets", "100", "--targets", "200",
        "--all-targets", "10", "--pyroboplan-targets", "0",
    ],
    "bench_multi": ["--parts", "trees", "--targets", "50", "--pink-targets", "10",
                    "--pybullet-targets", "10"],
    "bench_design": ["--quick"],
    "bench_unreachable": ["--reachable", "100", "--unreachable", "20"],
    "bench_reach": ["--runs", "pool", "--cells", "8000", "--max-solutions", "1"],
}  # fmt: skip
"""Each benchmark's arguments (the same for every checkout)."""

SCRIPTS = {"bench_ik_analytic": "bench_ik"}
"""The script of an entry whose name is not its script's (a part of a benchmark on its own)."""


def run(bench: str, checkout: Path, label: str, out: Path) -> float:
    """One benchmark on one checkout; its wall time [s]."""
    script = checkout / "scripts" / f"{SCRIPTS.get(bench, bench)}.py"
    args = [sys.executable, str(script), *BENCHES[bench]]
    args += ["--out", str(out / f"{bench}-{label}.json"), "--md", str(out / f"{bench}-{label}.md")]
    env = dict(os.environ, PYTHONPATH=str(checkout))
    start = time.perf_counter()
    with open(out / f"{bench}-{label}.log", "w") as log:
        proc = subprocess.run(args, cwd=checkout, env=env, stdout=log, stderr=subprocess.STDOUT)
    elapsed = time.perf_counter() - start
    status = "ok" if proc.returncode == 0 else f"FAILED ({proc.returncode})"
    print(f"{bench:16s} {label:8s} {elapsed:7.1f} s  {status}", flush=True)
    return elapsed


def main() -> int:
    """Parse the arguments and run every benchmark on every checkout, alternating."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkouts", nargs="+", type=Path, required=True)
    parser.add_argument("--labels", nargs="+", help="one per checkout (default: their names)")
    parser.add_argument("--only", nargs="+", choices=sorted(BENCHES), help="these benchmarks")
    parser.add_argument("--out", type=Path, default=Path("out/compare"))
    args = parser.parse_args()
    labels = args.labels or [c.resolve().name for c in args.checkouts]
    if len(labels) != len(args.checkouts):
        parser.error("give one label per checkout")
    args.out.mkdir(parents=True, exist_ok=True)
    for bench in args.only or list(BENCHES):
        for checkout, label in zip(args.checkouts, labels):
            run(bench, checkout.resolve(), label, args.out.resolve())
    print(f"reports in {args.out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
