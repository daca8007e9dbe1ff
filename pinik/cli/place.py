"""``pinik place``: where to put a robot's base for a task, searched over a region."""

from __future__ import annotations

import argparse
import time

from pinik.cli.args import count, finite_float, scheduler
from pinik.cli.report import print_json
from pinik.cli.task import add_task_arguments, design_robot, read_task, task_keywords
from pinik.core.tables import format_table


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik place``."""
    p = sub.add_parser("place", help="search where to put a robot's base for a task")
    p.add_argument("robot", metavar="ROBOT", help="robot name or .urdf path, NAME[:TIP]")
    add_task_arguments(p)
    p.add_argument(
        "--region",
        nargs=4,
        type=finite_float,
        required=True,
        metavar=("X0", "Y0", "X1", "Y1"),
        help="where the base may stand in the world [m]",
    )
    p.add_argument(
        "--yaw",
        nargs=2,
        type=finite_float,
        metavar=("A0", "A1"),
        help="yaw range [rad] (default: fixed at the data set base's yaw, or 0)",
    )
    p.add_argument("--z", type=finite_float, help="base height [m] (default: the data set's)")
    p.add_argument(
        "--candidates", type=count(1), default=3, help="placements to evaluate in full (default 3)"
    )
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik place``: search a region for a robot's base placement."""
    from pinik.analysis.placement import place_base
    from pinik.core.output import writable_path

    html = None if args.html is None else writable_path(args.html, "page")
    robot = design_robot(args.robot)
    task = read_task(args)
    region = _region(args, task.base)
    began = time.perf_counter()
    with scheduler(args) as client:
        found = place_base(
            robot,
            task.targets,
            region=region,
            paths=task.paths or None,
            world=task.world,
            candidates=args.candidates,
            client=client,
            **task_keywords(args),
        )
    elapsed = time.perf_counter() - began
    if html is not None:
        found[0].report.to_html(html, robot=robot)
    if args.json:
        payload = _payload(robot, task.label, region, elapsed, found)
        if html is not None:
            payload["html"] = str(html)
        print_json(payload)
        return 0
    _print_placements(robot, task.label, elapsed, found)
    if html is not None:
        print(f"wrote {html} (the best placement)")
    return 0


def _region(args: argparse.Namespace, base):
    """The :class:`~pinik.BaseRegion` of ``--region``, ``--yaw`` and ``--z`` (default: ``base``)."""
    import pinocchio as pin

    from pinik.analysis.placement import BaseRegion

    x0, y0, x1, y1 = args.region
    if args.yaw is None:
        yaw = float(pin.rpy.matrixToRpy(base.rotation)[2])
        yaws = (yaw, yaw)
    else:
        yaws = tuple(args.yaw)
    z = float(base.translation[2]) if args.z is None else args.z
    return BaseRegion(lower=(x0, y0, yaws[0]), upper=(x1, y1, yaws[1]), z=z)


def _payload(robot, label: str, region, elapsed: float, found) -> dict:
    """What ``pinik place --json`` prints: the region and every placement with its report."""
    return {
        "robot": robot.name,
        "task": label,
        "region": {"lower": list(region.lower), "upper": list(region.upper), "z": region.z},
        "time": elapsed,
        "placements": [
            {"xy_yaw": list(c.xy_yaw), "score": c.score, "report": c.report.to_dict()}
            for c in found
        ],
    }


def _print_placements(robot, label: str, elapsed: float, found) -> None:
    """The line, the table of the placements (best first) and the best one's summary."""
    print(f"{robot.name} on {label}: {len(found)} placements in {elapsed:.2f} s, best first")
    headers = ["#", "x [m]", "y [m]", "yaw [rad]", "score [m]", "all reached", "worst solutions"]
    rows = [
        [
            str(k),
            *(f"{v:+.4f}" for v in c.xy_yaw),
            f"{c.score:.3e}",
            "yes" if c.report.all_reached else "NO",
            str(c.report.worst_solutions),
        ]
        for k, c in enumerate(found, start=1)
    ]
    print(format_table(headers, rows))
    print(found[0].report.summary())
