"""``pinik info``: a robot's chain (joints, limits, tip, frames); without a robot, the names."""

from __future__ import annotations

import argparse

from pinik.cli.args import add_json_argument, add_robot_arguments
from pinik.cli.report import print_json
from pinik.core.tables import format_table


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik info``."""
    p = sub.add_parser(
        "info", help="show a robot's chain: joints, limits, tip, frames (no robot: list the names)"
    )
    add_robot_arguments(p, optional=True)
    add_json_argument(p)
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik info``: the chain's joints, limits and frames; without a robot, the names."""
    from pinik import load_robot

    if args.robot is None:
        return _robot_names(args)
    robot = load_robot(args.robot, tip=args.tip, base=args.base)
    joints = [
        {
            "name": n,
            "lower": float(lo),
            "upper": float(hi),
            "periodic": bool(p),
            "continuous": bool(c),
        }
        for n, lo, hi, p, c in zip(
            robot.joint_names, robot.lower, robot.upper, robot.periodic, robot.continuous
        )
    ]
    frames = [f.name for f in robot.model.frames][1:]
    if args.json:
        print_json(
            {
                "robot": robot.name,
                "tip": robot.tip,
                "base": robot.base,
                "dof": robot.dof,
                "nq": robot.nq,
                "joints": joints,
                "frames": frames,
            }
        )
        return 0
    _print_chain(robot, joints, frames)
    return 0


def _print_chain(robot, joints: list[dict], frames: list[str]) -> None:
    """The robot's line, the table of its joints and its frames."""
    print(
        f"robot {robot.name}: tip {robot.tip!r}, base {robot.base or 'world'!r}, "
        f"{robot.dof} DoF, nq={robot.nq}"
    )
    rows = [
        [
            str(j["name"]),
            f"{j['lower']:+.4f}",
            f"{j['upper']:+.4f}",
            "continuous" if j["continuous"] else ("periodic" if j["periodic"] else ""),
        ]
        for j in joints
    ]
    print(format_table(["joint", "lower", "upper", ""], rows))
    print(f"frames: {', '.join(frames)}")


def _robot_names(args: argparse.Namespace) -> int:
    """``pinik info`` without a robot: the shipped and the example-robot-data names."""
    from pinik.core.resources import shipped_names
    from pinik.model.loading import example_robot_names

    if args.tip is not None or args.base is not None:
        from pinik.core.errors import InvalidArgumentError

        raise InvalidArgumentError("--tip and --base need a robot: pinik info ROBOT --tip FRAME")
    shipped, others = shipped_names(), example_robot_names()
    if args.json:
        print_json({"shipped": shipped, "example_robot_data": others})
        return 0
    print(f"shipped: {', '.join(shipped)}")
    print(f"example-robot-data: {', '.join(others)}")
    print("or a path to a .urdf, MJCF or .xacro file")
    return 0
