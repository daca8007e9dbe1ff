"""The task of ``pinik design`` and ``pinik place``: a data set or a file of points.

Both subcommands take the same options for their targets (:func:`add_task_arguments`),
read them the same way (:func:`read_task`) and pass the same search keywords
(:func:`task_keywords`).
"""

from __future__ import annotations

import argparse
from typing import Any, NamedTuple

from pinik.cli.args import (
    add_json_argument,
    add_seed_argument,
    add_target_kind_arguments,
    add_tolerance_arguments,
    add_where_arguments,
    add_world_argument,
    solve_keywords,
    world,
)
from pinik.cli.inputs import load_array, point_targets


class Task(NamedTuple):
    """The targets of a design task, in the world frame."""

    targets: Any
    """The places to reach (a :class:`~pinik.Targets`)."""
    paths: list
    """The trajectories to track, each a list of targets (empty: none)."""
    base: Any
    """The base placement of the data set (``pin.SE3``; identity for points)."""
    world: Any
    """The obstacles of ``--world`` (or None)."""
    label: str
    """What the task is, for the output."""


def add_task_arguments(p: argparse.ArgumentParser) -> None:
    """The targets of ``pinik design`` and ``pinik place``: a data set or a file of points."""
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--dataset", help="shipped data set (I or II): its places, trajectories and base"
    )
    src.add_argument("--points", help="a .npy or .csv file of (n, 3) target positions [m]")
    add_target_kind_arguments(p)
    p.add_argument("--no-paths", action="store_true", help="leave out the data set's trajectories")
    add_world_argument(p)
    add_where_arguments(
        p,
        "run the target searches on the Dask cluster whose scheduler is at ADDRESS "
        "(paths and collision checks run here)",
    )
    p.add_argument("--html", metavar="PAGE", help="also write a self-contained page")
    add_tolerance_arguments(p)
    add_seed_argument(p)
    add_json_argument(p)


def design_robot(spec: str):
    """A robot from ``NAME[:TIP]`` (a name or .urdf path, and optionally its tip frame)."""
    from pinik import load_robot

    name, _, tip = spec.partition(":")
    return load_robot(name, tip=tip or None)


def read_task(args: argparse.Namespace) -> Task:
    """The task of ``--dataset`` or ``--points`` (with ``--target``, ``--axis`` and ``--world``).

    Raises:
        InvalidArgumentError: the points are not (n, 3) positions.
    """
    import numpy as np

    if args.dataset is not None:
        from pinik.apps.datasets import load_dataset

        data = load_dataset(args.dataset)
        points = np.array([p.position for p in data.places])
        paths = [] if args.no_paths else [t.points for t in data.trajectories]
        base, label = data.base, f"data set {data.name}"
    else:
        import pinocchio as pin

        points = load_array(args.points, "points")
        paths, base, label = [], pin.SE3.Identity(), args.points

    from pinik.core.errors import InvalidArgumentError

    if points.ndim != 2 or points.shape[1] != 3:
        raise InvalidArgumentError(f"points must be (n, 3) positions, got shape {points.shape}")
    targets = point_targets(args, points)
    return Task(targets, [list(point_targets(args, P)) for P in paths], base, world(args), label)


def task_keywords(args: argparse.Namespace) -> dict[str, Any]:
    """The keywords of :func:`pinik.compare_designs` and :func:`pinik.place_base` (options)."""
    return {**solve_keywords(args), "workers": args.workers, "progress": not args.json}
