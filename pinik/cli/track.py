"""``pinik track``: a path of targets tracked with smooth joint motion (adaptive tunneling)."""

from __future__ import annotations

import argparse
import math
from typing import Any

from pinik.cli.args import (
    add_collision_arguments,
    add_robot_arguments,
    add_solver_arguments,
    add_target_kind_arguments,
    add_view_arguments,
    collision_keywords,
    count,
    positive_float,
    solve_keywords,
)
from pinik.cli.inputs import load_array, point_targets, pose_path
from pinik.cli.report import (
    millimetres,
    plots_folder,
    print_json,
    print_written,
    show_view,
    view_page,
)
from pinik.core.tables import format_table

# pinik.path.tunnel's LADDERS and DEFAULT_MAX_STEP and pinik.path.ladder's OBJECTIVES (not
# imported: the parser is built before anything heavy loads; tests/test_cli.py holds them equal)
LADDERS = ("auto", "always", "never")
OBJECTIVES = ("length", "largest_step")
DEFAULT_MAX_STEP = math.radians(7.0)


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik track``."""
    p = sub.add_parser(
        "track", help="track a path with smooth joint motion (a ladder of solutions or the tunnel)"
    )
    add_robot_arguments(p)
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--dataset", help="shipped data set: I or II")
    src.add_argument(
        "--points", help="a .npy or .csv file of (n, 3) positions [m] in the base frame"
    )
    src.add_argument(
        "--poses",
        metavar="FILE",
        help="a 6D pose path in the base frame: (n, 4, 4) in a .npy or .npz file, or a JSON "
        "list of {position, quaternion (x, y, z, w) | rpy | rotation} [m, rad]",
    )
    p.add_argument(
        "--trajectory", default="0", help="trajectory of the data set: name or index (default 0)"
    )
    add_target_kind_arguments(p)
    p.add_argument(
        "--k-best", type=count(1), default=8, help="solutions of the first point to start from"
    )
    p.add_argument(
        "--max-step",
        type=positive_float,
        default=DEFAULT_MAX_STEP,
        help="largest joint move per step of a continuous path [rad or m] (default 7° = "
        f"{DEFAULT_MAX_STEP:.4f} rad)",
    )
    p.add_argument(
        "--ladder",
        choices=LADDERS,
        default="auto",
        help="auto: the ladder where it is faster, the other search where the first jumps; "
        "always: the ladder; never: the tunnel (default auto)",
    )
    p.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default="length",
        help="what the ladder minimises after its breaks (default length: total joint motion)",
    )
    add_collision_arguments(p)
    add_solver_arguments(p)
    add_view_arguments(p, plots=True)
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik track``: a data-set trajectory or a file of points, by adaptive tunneling.

    ``--html``/``--open`` show the path (:func:`pinik.viz.show_path`); ``--plots DIR``
    writes ``tunnel.png``, ``speeds.png``, ``tilt.png`` (upright targets) or
    ``orientation.png``, and ``residuals.png``.
    """
    from pinik import load_robot
    from pinik.path.tunnel import track

    page = view_page(args)
    plots_folder(args)
    targets, label = _path_targets(args)
    robot = load_robot(args.robot, tip=args.tip, base=args.base)
    collisions = collision_keywords(args)
    path = track(
        robot,
        targets,
        k_best=args.k_best,
        max_step=args.max_step,
        ladder=args.ladder,
        objective=args.objective,
        **solve_keywords(args),
        **collisions,
    )
    if args.json:
        payload = _payload(args, robot, path, label)
        if args.plots is not None:
            payload["plots"] = [str(f) for f in _write_plots(args, robot, path, targets)]
        print_json(payload)
    else:
        _print_path(robot, path, targets, label)
        if args.plots is not None:
            print_written(_write_plots(args, robot, path, targets))
    _track_view(args, robot, path, targets, collisions, page)
    return 0


def _path_targets(args: argparse.Namespace) -> tuple[list, str]:
    """The targets of ``pinik track`` (poses, or points as ``--target`` says) and their label.

    Raises:
        InvalidArgumentError: ``--target``/``--axis`` with ``--poses``, or a file that
            cannot be read or has the wrong shape.
        InvalidTargetError: a pose or point is no target (the message names it).
    """
    from pinik.core.errors import InvalidArgumentError
    from pinik.path.tunnel import as_targets

    if args.poses is not None:
        if args.target is not None or args.axis is not None:
            raise InvalidArgumentError(
                "--target and --axis are for --points and --dataset; the poses of --poses "
                "fix the whole orientation"
            )
        return pose_path(args.poses), args.poses
    points, label = _path_points(args)
    as_targets(points)  # checks the shape
    return list(point_targets(args, points)), label


def _path_points(args: argparse.Namespace):
    """The (n, 3) points of ``--dataset`` (its ``--trajectory``) or ``--points``, and a label."""
    if args.dataset is not None:
        from pinik.apps.datasets import load_dataset

        data = load_dataset(args.dataset)
        key = int(args.trajectory) if args.trajectory.lstrip("-").isdigit() else args.trajectory
        trajectory = data.trajectory(key)
        return data.in_base_frame(
            trajectory.points
        ), f"data set {data.name}, {trajectory.name} ({trajectory.kind})"
    return load_array(args.points, "points"), args.points


def _payload(args: argparse.Namespace, robot, path, label: str) -> dict[str, Any]:
    """What ``pinik track --json`` prints: the robot, the path's label and world, the answer."""
    payload: dict[str, Any] = {
        "robot": robot.name,
        "tip": robot.tip,
        "joints": list(robot.joint_names),
        "path": label,
    }
    if args.world is not None:
        payload["world"] = args.world
    payload.update(path.to_dict())
    return payload


def _print_path(robot, path, targets, label: str) -> None:
    """The summary line, the collision status (with a world) and the table of every point."""
    print(
        f"robot {robot.name} (tip {robot.tip!r}), {label}: {len(targets)} targets, "
        f"{int(path.reached.sum())} reached, max joint step {path.max_joint_step:.4f}, "
        f"mean {path.mean_joint_step:.4f}, {path.elapsed:.3f} s"
    )
    ladder = path.rungs is not None
    headers = ["#", "reached", "pos err [mm]", "rot err [rad]", "step [rad]"]
    headers.append("rungs" if ladder else "boxes")
    steps = [0.0] + list(path.step_sizes)
    counts = path.rungs if ladder else path.attempts
    rows = [
        [str(i), "yes" if r else "NO", f"{pe * 1e3:.2e}", f"{oe:.2e}", f"{st:.4f}", str(a)]
        for i, (r, pe, oe, st, a) in enumerate(
            zip(path.reached, path.position_errors, path.orientation_errors, steps, counts)
        )
    ]
    unreached = len(targets) - int(path.reached.sum())
    words = {
        "reached": f"every target, in steps of at most {path.max_step:.4f}"
        + (", collision-free, by free motions" if path.clearances is not None else ""),
        "discontinuous": f"every target, but {len(path.breaks)} step(s) above {path.max_step:.4f}",
    }.get(path.status, f"{unreached} of {len(targets)} targets missed")
    print(f"status: {path.status} ({words}; by the {path.method})")
    for b in path.breaks[:20]:
        print(f"  break at point {b.index}: {b.reason}" + (f" ({b.detail})" if b.detail else ""))
    if len(path.breaks) > 20:
        print(f"  ... and {len(path.breaks) - 20} more breaks")
    clearances = path.clearances
    if clearances is not None:
        headers.append("clearance [mm]")
        rows = [row + [millimetres(c)] for row, c in zip(rows, clearances)]
    print(format_table(headers, rows))


def _write_plots(args: argparse.Namespace, robot, path, targets) -> list:
    """Write the path's plots into ``--plots DIR``; returns the files."""
    from pinik.viz.pathplot import path_pngs, write_pngs

    return write_pngs(path_pngs(robot, path, targets=targets), args.plots)


def _track_view(args: argparse.Namespace, robot, path, targets, collisions, page) -> None:
    """``--html``/``--open``: the path in meshcat."""
    if page is None and not args.open:
        return
    from pinik.viz import Scene, show_path

    scene = Scene(f"pinik track: {robot.name}", live=args.open)
    show_path(robot, path, targets=targets, world=collisions.get("world"), scene=scene)
    show_view(args, scene, page)
