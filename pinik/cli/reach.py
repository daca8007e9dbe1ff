"""``pinik reach``: a map of where a robot reaches (fraction of orientations, solutions)."""

from __future__ import annotations

import argparse
import sys

from pinik.cli.args import (
    add_json_argument,
    add_robot_arguments,
    add_seed_argument,
    add_where_arguments,
    count,
    finite_float,
    positive_float,
    scheduler,
)
from pinik.cli.report import print_json


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik reach``."""
    p = sub.add_parser(
        "reach", help="map where a robot reaches (fraction of orientations, solutions)"
    )
    add_robot_arguments(p)
    p.add_argument(
        "--region",
        nargs=6,
        type=finite_float,
        metavar=("X0", "Y0", "Z0", "X1", "Y1", "Z1"),
        help="box to map [m] (default: a cube of the robot's reach around its first joint)",
    )
    p.add_argument(
        "--resolution", type=positive_float, help="cell size [m] (default: 12 cells per axis)"
    )
    p.add_argument(
        "--orientations",
        type=count(0),
        default=8,
        help="orientations sampled per cell; 0 for positions only (default 8)",
    )
    add_where_arguments(p, "run the searches on the Dask cluster whose scheduler is at ADDRESS")
    p.add_argument(
        "--checkpoint",
        metavar="FOLDER",
        help="keep finished chunks here; a second run of the same map resumes from them",
    )
    p.add_argument(
        "--npz", default="out/reach.npz", help="map file to write (default out/reach.npz)"
    )
    p.add_argument(
        "--png", default="out/reach.png", help="slice plot to write (default out/reach.png)"
    )
    p.add_argument("--html", help="also write a meshcat page with the map as a point cloud")
    add_seed_argument(p)
    add_json_argument(p, "print a JSON summary")
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik reach``: a reachability map as .npz, PNG slice and optional page."""
    from pinik import load_robot
    from pinik.analysis.reach import reachability
    from pinik.core.output import writable_path

    npz = writable_path(args.npz, "map file")
    png = writable_path(args.png, "plot")
    html = None if args.html is None else writable_path(args.html, "page")
    robot = load_robot(args.robot, tip=args.tip, base=args.base)
    lower, upper, resolution = _grid(args, robot)
    with scheduler(args) as client:
        rmap = reachability(
            robot,
            (lower, upper),
            resolution,
            args.orientations or None,
            seed=args.seed,
            workers=args.workers,
            client=client,
            progress=not args.json,
            checkpoint=args.checkpoint,
        )
    written = _write_map(robot, rmap, resolution, npz, png, html)
    summary = _summary(robot, rmap, written)
    if args.json:
        print_json(summary)
    else:
        print(
            f"{robot.name}: {summary['reachable_cells']} of {summary['cells']} cells reachable "
            f"(mean fraction {summary['mean_fraction']:.3f}); wrote {', '.join(written.values())}"
        )
    return 0


def _grid(args: argparse.Namespace, robot):
    """The box to map (``--region``, or a cube of the reach) and its cell size [m]."""
    import numpy as np

    if args.region is None:
        centre = robot.chain.links[0, 9:]
        lower, upper = centre - robot.reach, centre + robot.reach
    else:
        lower, upper = np.array(args.region[:3]), np.array(args.region[3:])
    resolution = (
        args.resolution if args.resolution is not None else float(np.max(upper - lower)) / 12
    )
    return lower, upper, resolution


def _write_map(robot, rmap, resolution: float, npz, png, html) -> dict[str, str]:
    """Write the map (.npz), its slice plot and the page (if asked); returns what was written."""
    from pinik.core.errors import InvalidArgumentError

    written = {"npz": str(rmap.save(npz))}
    try:
        written["png"] = str(rmap.plot_slice(png))
    except InvalidArgumentError as exc:  # no matplotlib: the map itself is still written
        print(f"pinik: note: {exc}", file=sys.stderr)
    if html is not None:
        from pinik.viz import Scene

        scene = Scene(f"pinik reach: {robot.name}")
        scene.add_robot("robot", robot.model, robot.geometry("visual"), robot.neutral())
        rmap.add_to_scene(scene, point_size=float(resolution) * 0.6)
        written["html"] = str(scene.export_html(html))
    return written


def _summary(robot, rmap, written: dict[str, str]) -> dict:
    """What ``pinik reach --json`` prints: counts of the map's cells and the files written."""
    return {
        "robot": robot.name,
        "tip": robot.tip,
        "cells": int(rmap.fraction.size),
        "reachable_cells": int((rmap.fraction > 0).sum()),
        "mean_fraction": float(rmap.fraction.mean()),
        "max_solutions": float(rmap.solutions.max()),
        "files": written,
    }
