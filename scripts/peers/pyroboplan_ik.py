"""pyroboplan's differential IK with collision checking, as a peer for scripts/bench_collision.py.

Runs in its own environment (pyroboplan pins its own Pinocchio), so it imports
nothing from pinik. It reads one JSON job (a file given as the first argument,
or stdin) and writes JSON results to stdout.

Job::

    {
      "robot": "panda",
      "urdf": "/path/panda.urdf", "package_dirs": ["..."], "srdf": "/path/panda.srdf",
      "tip": "panda_hand",
      "locked": {"panda_finger_joint1": [0.0], ...},   # joints held at these q values
      "obstacles": [{"name": "table", "type": "box", "size": [x, y, z],
                     "position": [x, y, z], "rpy": [r, p, y]}, ...],
      "targets": [[[4x4]], ...],                         # tip poses in the model's world
      "options": {"max_iters": 200, "max_retries": 50, "tolerance": 1e-5,
                  "orientation_tolerance": 1e-5, "damping": 1e-3,
                  "min_step_size": 0.1, "max_step_size": 0.5, "seed": 0}
    }

Result::

    {"pyroboplan": "1.3.1", "pinocchio": "4.0.0", "joints": [...],
     "q": [[...] or null, ...], "time": [s, ...], "collision_pairs": n}

The model is the job's URDF with the locked joints removed by
``pinocchio.buildReducedModel`` (the same chain the benchmark's other methods
solve for); self-collision pairs are all pairs minus the SRDF's
(``pyroboplan.models.panda.add_self_collisions``, which works for any model);
every obstacle is a ``GeometryObject`` on the world joint, paired with every
robot geometry not fixed to the world. Each target is one
``DifferentialIk.solve`` call (random collision-free restarts, its own
collision check on every converged answer), timed alone.

Usage:
    /work/venvs/pyroboplan/bin/python scripts/peers/pyroboplan_ik.py job.json > out.json
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
import time
from importlib.metadata import version

import numpy as np
import obstacles  # scripts/peers/obstacles.py, shared with scripts/bench_collision.py
import pinocchio as pin
from pyroboplan.ik.differential_ik import DifferentialIk, DifferentialIkOptions
from pyroboplan.models.panda import add_self_collisions


def build(job: dict) -> tuple[pin.Model, pin.GeometryModel]:
    """The reduced model and its collision model with SRDF pairs and obstacles."""
    model, collision, _ = pin.buildModelsFromUrdf(job["urdf"], package_dirs=job["package_dirs"])
    locked = job.get("locked", {})
    reference = pin.neutral(model)
    locked_ids = []
    for name, values in locked.items():
        jid = model.getJointId(name)
        idx = model.joints[jid].idx_q
        reference[idx : idx + len(values)] = values
        locked_ids.append(jid)
    if locked_ids:
        model, (collision,) = pin.buildReducedModel(model, [collision], locked_ids, reference)
    add_self_collisions(model, collision, job["srdf"])
    robot_geoms = [k for k, g in enumerate(collision.geometryObjects) if g.parentJoint != 0]
    for spec in job.get("obstacles", []):
        obj = obstacles.geometry_object(spec)
        oid = collision.addGeometryObject(obj)
        for k in robot_geoms:
            collision.addCollisionPair(pin.CollisionPair(k, oid))
    return model, collision


def differential_ik(model, collision, opts: dict) -> tuple[DifferentialIk, DifferentialIkOptions]:
    """pyroboplan's ``DifferentialIk`` on the model with collision checking, and its options."""
    options = DifferentialIkOptions(
        max_iters=int(opts.get("max_iters", 200)),
        max_retries=int(opts.get("max_retries", 50)),
        max_translation_error=float(opts.get("tolerance", 1e-5)),
        max_rotation_error=float(opts.get("orientation_tolerance", 1e-5)),
        damping=float(opts.get("damping", 1e-3)),
        min_step_size=float(opts.get("min_step_size", 0.1)),
        max_step_size=float(opts.get("max_step_size", 0.5)),
    )
    options.rng_seed = int(opts.get("seed", 0))
    return DifferentialIk(model, collision_model=collision, options=options), options


def run(job: dict) -> dict:
    """Solve every target of the job; answers are joint vectors of the reduced model."""
    model, collision = build(job)
    opts = job.get("options", {})
    seed = int(opts.get("seed", 0))
    ik, options = differential_ik(model, collision, opts)
    answers, times, failures = [], [], 0
    for i, H in enumerate(job["targets"]):
        target = pin.SE3(np.asarray(H, dtype=float))
        options.rng_seed = seed + i
        with contextlib.redirect_stdout(io.StringIO()):  # it prints its retries to stdout
            start = time.perf_counter()
            try:
                q = ik.solve(job["tip"], target)
            except Exception:  # no collision-free restart state: pyroboplan passes None on
                q, failures = None, failures + 1
            times.append(time.perf_counter() - start)
        answers.append(None if q is None else [float(x) for x in q])
        if (i + 1) % 100 == 0:
            print(f"      pyroboplan: {i + 1} / {len(job['targets'])}", file=sys.stderr)
    return {
        "pyroboplan": version("pyroboplan"),
        "pinocchio": pin.__version__,
        "joints": [model.names[j] for j in range(1, model.njoints)],
        "collision_pairs": len(collision.collisionPairs),
        "exceptions": failures,
        "q": answers,
        "time": times,
    }


def main(argv: list[str]) -> int:
    text = open(argv[0]).read() if argv else sys.stdin.read()
    json.dump(run(json.loads(text)), sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
