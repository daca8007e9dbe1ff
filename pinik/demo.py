"""``pinik demo``: solve a few targets on a shipped arm and print the answers as tables."""

from __future__ import annotations

import json
import sys
import time

import numpy as np
import pinocchio as pin


def _targets(robot):
    """Four targets that show what the solver answers: pose, position, upright, unreachable."""
    from .targets import Target

    pose = robot.fk(robot.q_from_theta(robot.lower + 0.37 * (robot.upper - robot.lower)))
    reach_point = pose.translation
    far = reach_point / np.linalg.norm(reach_point) * 10.0
    return [
        ("6D pose (one solution)", Target.pose(pose), dict()),
        ("6D pose (all solutions)", Target.pose(pose), dict(all_solutions=True)),
        ("upright, first 20 solutions", Target.upright(reach_point), dict(max_solutions=20)),
        ("position 10 m away (unreachable)", Target.position(far), dict()),
    ]


def run_demo(robot_name: str = "paper_arm", seed: int = 0, as_json: bool = False) -> int:
    """Solve the demo targets on ``robot_name`` and print the results."""
    from .cli import _result_table
    from .robot import load_robot
    from .solve import solve

    robot = load_robot(robot_name)
    report = []
    for title, target, kwargs in _targets(robot):
        start = time.perf_counter()
        result = solve(robot, target, seed=seed, **kwargs)
        elapsed = time.perf_counter() - start
        if as_json:
            entry = {"title": title, "time": elapsed}
            entry.update(result.to_dict())
            report.append(entry)
            continue
        print(f"\n== {title}: target at {np.round(target.position_goal, 4).tolist()} m")
        if target.rotation_goal is not None:
            print(f"   rpy {np.round(pin.rpy.matrixToRpy(target.rotation_goal), 4).tolist()} rad")
        print(_result_table(robot, result, elapsed))
    if as_json:
        json.dump(report, sys.stdout, indent=2, default=float)
        sys.stdout.write("\n")
    return 0
