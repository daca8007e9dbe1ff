"""``pinik design``: robots compared on a task (reach, solution counts, manipulability, margins)."""

from __future__ import annotations

import argparse
import time

from pinik.cli.args import scheduler
from pinik.cli.report import print_json
from pinik.cli.task import add_task_arguments, design_robot, read_task, task_keywords


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik design``."""
    p = sub.add_parser(
        "design", help="compare robots on a task: reach, solution counts, manipulability, margins"
    )
    p.add_argument(
        "robots", nargs="+", metavar="ROBOT", help="robot names or .urdf paths, each NAME[:TIP]"
    )
    add_task_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik design``: evaluate and rank robots on a data set's places and trajectories."""
    from pinik.analysis.design import compare_designs
    from pinik.core.output import writable_path

    html = None if args.html is None else writable_path(args.html, "page")
    robots = {spec: design_robot(spec) for spec in args.robots}
    task = read_task(args)
    began = time.perf_counter()
    with scheduler(args) as client:
        comparison = compare_designs(
            robots,
            task.targets,
            paths=task.paths or None,
            bases=task.base,
            world=task.world,
            client=client,
            **task_keywords(args),
        )
    elapsed = time.perf_counter() - began
    if html is not None:
        comparison.to_html(html)
    if args.json:
        payload = {"task": task.label, "time": elapsed, **comparison.to_dict()}
        if html is not None:
            payload["html"] = str(html)
        print_json(payload)
        return 0
    print(f"{task.label}: {len(task.targets)} targets, {len(task.paths)} paths, {elapsed:.2f} s")
    print(comparison.to_markdown())
    if html is not None:
        print(f"wrote {html}")
    return 0
