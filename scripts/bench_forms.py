"""Benchmark what each way of giving a pose costs a single ``pinik.solve``.

A pose target can be given as a :class:`pinik.Target`, a ``pinocchio.SE3``, a
4x4 homogeneous matrix, (position, quaternion x y z w) or (position, 3x3
rotation). Every form must cost the same. The targets are fresh and reachable:
the UR5's ``tool0`` placement in forward kinematics of random configurations
within the limits. For each target, every form is made before the clock starts
and one ``solve(robot, form, seed=i)`` is timed per form, the forms in turn (so
the machine's drift hits them alike). The last row times ``Target.pose(p, R)``
made inside the timed call. Each row gives the median over the targets, its
ratio to the ``Target`` row, and how many answers plain Pinocchio FK does not
put on the pose (within 1e-6 m and rad).

Usage:
    PYTHONPATH=. python scripts/bench_forms.py               # 2000 targets
    PYTHONPATH=. python scripts/bench_forms.py --targets 500 --seed 1
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

import pinik


def forms(M: pin.SE3) -> dict[str, object]:
    """The pose ``M`` in every form ``solve`` takes."""
    p, R = M.translation.copy(), M.rotation.copy()
    quat = pin.Quaternion(R).coeffs().copy()  # x, y, z, w
    return {
        "Target": pinik.Target.pose(p, R),
        "pinocchio.SE3": M,
        "4x4 array": M.homogeneous.copy(),
        "(position, quaternion xyzw)": (p, quat),
        "(position, 3x3 rotation)": (p, R),
    }


def run(n: int, seed: int) -> dict[str, np.ndarray]:
    """Seconds of one ``solve`` per target and form (and whether each answer matched)."""
    robot = pinik.load_robot("ur5", tip="tool0")
    rng = np.random.default_rng(seed)
    placements = [robot.fk(robot.random_configuration(rng)) for _ in range(n)]
    names = [*forms(placements[0]), "Target.pose(p, R) in the call"]
    refused: set[str] = set()
    for i in range(20):  # warm up every path (compiled kernels, caches)
        for name, x in forms(placements[i % n]).items():
            try:
                pinik.solve(robot, x, seed=i)
            except pinik.PinikError:  # a form this version of pinik does not take
                refused.add(name)
    times = {name: np.full(n, np.nan) for name in names}
    missed = dict.fromkeys(names, 0)
    for i, M in enumerate(placements):
        made = forms(M)
        for name, x in made.items():
            if name in refused:
                continue
            began = time.perf_counter()
            res = pinik.solve(robot, x, seed=i)
            times[name][i] = time.perf_counter() - began
            missed[name] += not reaches(robot, res.best.q, M)
        p, R = M.translation, M.rotation
        began = time.perf_counter()
        res = pinik.solve(robot, pinik.Target.pose(p, R), seed=i)
        times[names[-1]][i] = time.perf_counter() - began
        missed[names[-1]] += not reaches(robot, res.best.q, M)
    print(f"UR5 tool0, {n} fresh reachable pose targets (FK of random q), seed {seed}")
    base = float(np.median(times["Target"]))
    print("| form | median [µs] | ratio to Target | answers off the pose |")
    print("|---|---:|---:|---:|")
    for name in names:
        if name in refused:
            print(f"| {name} | refused | - | - |")
            continue
        med = float(np.median(times[name]))
        print(f"| {name} | {med * 1e6:.1f} | {med / base:.2f} | {missed[name]} |")
    return times


def reaches(robot: pinik.Robot, q: np.ndarray, M: pin.SE3, tolerance: float = 1e-6) -> bool:
    """Plain Pinocchio FK of ``q`` puts the tip on ``M`` (position [m] and angle [rad])."""
    pin.framesForwardKinematics(robot.model, robot.data, q)
    tip = robot.data.oMf[robot.model.getFrameId(robot.tip)]
    position = np.linalg.norm(tip.translation - M.translation)
    angle = np.linalg.norm(pin.log3(tip.rotation @ M.rotation.T))
    return bool(position <= tolerance and angle <= tolerance)


def main() -> None:
    """Parse the arguments and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=2000, help="targets (default 2000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random configurations")
    args = parser.parse_args()
    run(args.targets, args.seed)


if __name__ == "__main__":
    main()
