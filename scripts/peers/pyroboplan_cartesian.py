"""pyroboplan's Cartesian planner with collision checking, as a peer for scripts/bench_collision.py.

Runs in pyroboplan's own environment and imports nothing from pinik. It reads
one JSON job (a file given as the first argument, or stdin) and writes JSON
results to stdout.

Job: the keys of scripts/peers/pyroboplan_ik.py's job (robot, urdf,
package_dirs, srdf, tip, locked, obstacles, options) with, instead of
``targets``::

    "paths": [{"name": "circle vertical", "poses": [[[4x4]], ...], "start": [q...]}, ...]

Result::

    {"pyroboplan": "1.3.1", "pinocchio": "4.0.0", "joints": [...], "collision_pairs": n,
     "paths": [{"name": ..., "success": bool, "q": [[...], ...], "poses": [[[4x4]], ...],
                "time": s, "error": null or "..."}, ...]}

Each path is one ``CartesianPlanner`` (linear time scaling, every segment
between consecutive poses made to last 1 s) whose ``generate(start, dt=1.0)``
samples the poses' polyline once a second (at the poses themselves) and solves
each sample with ``DifferentialIk`` (the same model, collision model and options
as the IK peer: it checks every converged answer for collisions and restarts
from random configurations when it collides). ``poses`` are the samples the
planner generated, ``q`` its answers (only as many as it solved). The planner
passes the same ``start`` array to every sample's IK, which ``DifferentialIk``
updates in place: each sample starts from the last iterate of the previous
sample's first try. ``warm`` is the same ``DifferentialIk`` run at every pose
from the previous answer instead (``{"success", "q", "time", "error"}``, its
poses are the path's).
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
import time
from importlib.metadata import version

import numpy as np
import pinocchio as pin
from pyroboplan.planning.cartesian_planner import CartesianPlanner, CartesianPlannerOptions
from pyroboplan_ik import build, differential_ik


def cartesian(model, ik, tip: str, poses: list[pin.SE3], start_q: np.ndarray) -> dict:
    """One path through ``CartesianPlanner.generate``, its samples at the path's points."""
    # linear time scaling, and every segment made to last 1 s (the planner times segments
    # by their length): sampled once a second, the samples are the path's points
    options = CartesianPlannerOptions(use_trapezoidal_scaling=False)
    error = None
    with contextlib.redirect_stdout(io.StringIO()) as printed:  # its failures go to stdout
        start = time.perf_counter()
        try:
            planner = CartesianPlanner(model, tip, poses, ik, options)
            planner.segments = [(None, float(k + 1)) for k in range(len(poses) - 1)]
            success, _, q = planner.generate(start_q, dt=1.0)
        except Exception as exc:  # report, do not fail the other paths
            success, q, planner = False, np.zeros((model.nq, 0)), None
            error = f"{type(exc).__name__}: {exc}"
        elapsed = time.perf_counter() - start
    generated = [] if planner is None else planner.generated_tforms
    solved = len(generated) if success else max(len(generated) - 1, 0)
    if error is None and not success:
        lines = printed.getvalue().strip().splitlines()
        error = lines[-1] if lines else "failed"
    return {
        "success": bool(success),
        "q": [[float(x) for x in q[:, k]] for k in range(solved)],
        "poses": [M.homogeneous.tolist() for M in generated[:solved]],
        "time": elapsed,
        "error": error,
    }


def warm_started(ik, tip: str, poses: list[pin.SE3], start_q: np.ndarray) -> dict:
    """``DifferentialIk`` at every point from the previous answer, until one fails."""
    answers, error, q = [], None, start_q
    with contextlib.redirect_stdout(io.StringIO()):
        start = time.perf_counter()
        for k, M in enumerate(poses):
            q = ik.solve(tip, M, init_state=np.array(q, dtype=float))
            if q is None:
                error = f"Failed to solve on point {k + 1} out of {len(poses)}"
                break
            answers.append([float(x) for x in q])
        elapsed = time.perf_counter() - start
    return {"success": error is None, "q": answers, "time": elapsed, "error": error}


def run(job: dict) -> dict:
    """Plan every path of the job; answers are joint vectors of the reduced model."""
    model, collision = build(job)
    ik, _ = differential_ik(model, collision, job.get("options", {}))
    out = []
    for path in job["paths"]:
        poses = [pin.SE3(np.asarray(H, dtype=float)) for H in path["poses"]]
        start_q = np.asarray(path["start"], dtype=float)
        # copies: DifferentialIk.solve updates its init_state in place
        out.append(cartesian(model, ik, job["tip"], poses, start_q.copy()) | {"name": path["name"]})
        out[-1]["warm"] = warm_started(ik, job["tip"], poses, start_q.copy())
        print(
            f"      pyroboplan: {path['name']}: {out[-1]['error'] or 'done'}; warm-started "
            f"DifferentialIk: {out[-1]['warm']['error'] or 'done'}",
            file=sys.stderr,
        )
    return {
        "pyroboplan": version("pyroboplan"),
        "pinocchio": pin.__version__,
        "joints": [model.names[j] for j in range(1, model.njoints)],
        "collision_pairs": len(collision.collisionPairs),
        "paths": out,
    }


def main(argv: list[str]) -> int:
    text = open(argv[0]).read() if argv else sys.stdin.read()
    json.dump(run(json.loads(text)), sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
