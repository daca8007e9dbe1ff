"""The ``pinik`` command.

Subcommands import what they need when they run, so ``pinik --help`` is fast.
Errors a user can fix (unknown robot, frame, bad numbers, a missing or wrong
file) print one line on stderr, ``pinik: error: ...`` in every subcommand, and
exit with status 2; every input file is checked to exist before any work.
``--json`` prints machine-readable results: the fields of the results'
``to_dict()``, with each configuration ``q`` (Pinocchio's, a continuous joint as
cos and sin) followed by its ``angles`` (one per joint). ``pinik check`` exits
with status 1 when the configuration is in collision. Ctrl-C exits with status
130; ``pinik batch`` first writes the targets it has done.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from typing import Any, NoReturn

from pinik._version import __version__
from pinik.core.tables import format_table

EXIT_USAGE = 2
EXIT_COLLISION = 1


ERROR_PREFIX = "pinik: error: "
"""What starts the one line on standard error of every user error, in every subcommand."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (status 2) like the rest of the command."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{ERROR_PREFIX}{message}\n")


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _positive_float(text: str) -> float:
    value = _finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive: {text!r}")
    return value


def _nonnegative_float(text: str) -> float:
    value = _finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be at least 0: {text!r}")
    return value


def _count(minimum: int):
    """An argparse type: a whole number of at least ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}: {text!r}")
        return value

    parse.__name__ = "count"
    return parse


def _add_seed_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--seed", type=_count(0), default=0, help="random seed, a whole number >= 0 (default 0)"
    )


def _add_robot_arguments(p: argparse.ArgumentParser, optional: bool = False) -> None:
    """The robot (a name or a file), ``--tip`` and ``--base``."""
    p.add_argument(
        "robot",
        nargs="?" if optional else None,
        help="shipped or example-robot-data name, .urdf path"
        + (" (none: list the names)" if optional else ""),
    )
    p.add_argument("--tip", help="end-effector frame (default: deepest frame of the longest chain)")
    p.add_argument("--base", help="frame the target is expressed in (default: world)")


def _add_solver_arguments(
    p: argparse.ArgumentParser,
    time_limit: bool = True,
    json_help: str = "print JSON instead of a table",
) -> None:
    """--preset, --tolerance, --orientation-tolerance, --seed, --time-limit and --json."""
    p.add_argument("--preset", default=None, help="settings preset: precise (default) or paper")
    p.add_argument("--tolerance", type=_positive_float, help="position tolerance [m]")
    p.add_argument(
        "--orientation-tolerance", type=_positive_float, help="orientation tolerance [rad]"
    )
    _add_seed_argument(p)
    if time_limit:
        p.add_argument("--time-limit", type=_positive_float, help="wall-clock budget [s]")
    _add_json_argument(p, json_help)


def _add_world_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--world",
        metavar="SCENE.json",
        help="obstacles to keep clear of: a JSON world file (see pinik.World.from_file), "
        "in the frame targets are given in",
    )


def _add_self_collision_argument(p: argparse.ArgumentParser, default: bool | None) -> None:
    when = "on with --world, else off" if default is None else ("on" if default else "off")
    p.add_argument(
        "--self-collision",
        action=argparse.BooleanOptionalAction,
        default=default,
        help=f"check the robot against itself (default: {when})",
    )


def _add_collision_arguments(p: argparse.ArgumentParser) -> None:
    """--world, --self-collision/--no-self-collision and --clearance (solve, track)."""
    _add_world_argument(p)
    _add_self_collision_argument(p, None)
    p.add_argument(
        "--clearance",
        type=_nonnegative_float,
        default=0.0,
        metavar="M",
        help="distance every configuration keeps from obstacles and itself [m] (default 0)",
    )


def _add_xyz(p, flag: str, help: str, *, default=None, required=False, names=("X", "Y", "Z")):
    """An option of three finite numbers (a point, a direction or roll-pitch-yaw)."""
    return p.add_argument(
        flag,
        nargs=3,
        type=_finite_float,
        default=default,
        required=required,
        metavar=names,
        help=help,
    )


def _add_json_argument(p: argparse.ArgumentParser, help: str = "print JSON") -> None:
    p.add_argument("--json", action="store_true", help=help)


def _add_view_arguments(p: argparse.ArgumentParser, plots: bool = False) -> None:
    """``--html PAGE`` and ``--open`` (and ``--plots DIR``): look at the result in meshcat."""
    p.add_argument(
        "--html", metavar="PAGE", help="also write the result as a self-contained meshcat page"
    )
    p.add_argument(
        "--open", action="store_true", help="also show the result in a live meshcat viewer"
    )
    if plots:
        p.add_argument("--plots", metavar="DIR", help="also write the result's plots as PNG files")


def _view_page(args: argparse.Namespace):
    """The page ``--html`` asks for, checked writable before any work (None without it)."""
    from pinik.core.output import writable_path

    return None if getattr(args, "html", None) is None else writable_path(args.html, "page")


def _show_view(args: argparse.Namespace, scene, page) -> None:
    """Write ``scene`` to ``page`` (if any) and serve it live with ``--open``."""
    if page is not None:
        scene.export_html(page)
        if not getattr(args, "json", False):
            print(f"wrote {page}")
    if getattr(args, "open", False):
        scene.serve(out=sys.stderr if getattr(args, "json", False) else None)


def _add_solve_parser(sub) -> None:
    p = sub.add_parser("solve", help="solve one target: one, several or all solutions")
    _add_robot_arguments(p)
    _add_xyz(p, "--position", "target position [m] (or --targets FILE)")
    _add_target_set_arguments(p)
    group = p.add_mutually_exclusive_group()
    _add_xyz(
        group,
        "--rpy",
        "target orientation as roll, pitch, yaw [rad] (full 6D pose)",
        names=("R", "P", "Y"),
    )
    group.add_argument(
        "--quat",
        nargs=4,
        type=_finite_float,
        metavar=("X", "Y", "Z", "W"),
        help="target orientation as a quaternion x, y, z, w (normalised; full 6D pose)",
    )
    group.add_argument(
        "--upright",
        action="store_true",
        help="keep the tip's z axis vertical; rotation about it is free",
    )
    p.add_argument("--all", action="store_true", help="find all distinct solutions")
    p.add_argument(
        "--max-solutions", type=_count(1), help="stop after this many distinct solutions"
    )
    p.add_argument(
        "--distinct", type=_positive_float, help="minimal joint distance between solutions [rad]"
    )
    _add_collision_arguments(p)
    _add_solver_arguments(p)
    _add_view_arguments(p, plots=True)
    p.set_defaults(func=cmd_solve)


def _add_target_set_arguments(p: argparse.ArgumentParser) -> None:
    """--tips and --targets: several frames of a tree robot at once."""
    p.add_argument(
        "--tips",
        nargs="+",
        metavar="FRAME",
        help="load the robot with several tips (a tree: both arms of a dual-arm robot)",
    )
    p.add_argument(
        "--targets",
        metavar="FILE",
        help="JSON file of targets for several frames (see pinik.ik.targetset.read_target_set)",
    )


def _add_target_kind_arguments(p: argparse.ArgumentParser) -> None:
    """--target upright|position and --axis: what the points of a path or a task fix."""
    p.add_argument(
        "--target",
        choices=("upright", "position"),
        help="keep the tip's z axis along --axis (upright, default) or only reach positions",
    )
    _add_xyz(
        p, "--axis", "world direction of the tip's z axis for upright targets (default 0 0 -1)"
    )


def _point_targets(args: argparse.Namespace, points):
    """The :class:`~pinik.Targets` of (n, 3) points, as ``--target`` and ``--axis`` say."""
    from pinik.ik.targets import Targets

    if args.target == "position":
        return Targets.positions(points)
    axis = (0.0, 0.0, -1.0) if args.axis is None else args.axis
    return Targets.upright(points, axis=axis)


def _add_track_parser(sub) -> None:
    p = sub.add_parser("track", help="track a path with smooth joint motion (adaptive tunneling)")
    _add_robot_arguments(p)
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
    _add_target_kind_arguments(p)
    p.add_argument(
        "--k-best", type=_count(1), default=8, help="solutions of the first point to start from"
    )
    _add_collision_arguments(p)
    _add_solver_arguments(p)
    _add_view_arguments(p, plots=True)
    p.set_defaults(func=cmd_track)


def _add_grasp_parser(sub) -> None:
    p = sub.add_parser("grasp", help="solve a grasp of an object with a multi-finger hand")
    p.add_argument(
        "hand", help="human_hand, paper_hand, an example-robot-data hand or a .urdf path"
    )
    p.add_argument("--thumb", help="thumb tip frame (default: the tip whose name says thumb)")
    p.add_argument(
        "--object",
        default="cylinder:0.03,0.15",
        help="cylinder:RADIUS,LENGTH, box:X,Y,Z or sphere:RADIUS [m] (default cylinder:0.03,0.15)",
    )
    _add_xyz(p, "--at", "object centre [m] (default 0 0 0)", default=(0.0, 0.0, 0.0))
    _add_xyz(
        p,
        "--side",
        "direction from the object's axis to the thumb (default 0 1 0)",
        default=(0.0, 1.0, 0.0),
    )
    _add_seed_argument(p)
    p.add_argument("--time-limit", type=_positive_float, help="wall-clock budget [s]")
    _add_json_argument(p)
    _add_view_arguments(p, plots=True)
    p.set_defaults(func=cmd_grasp)


def _add_solution_count_arguments(p: argparse.ArgumentParser) -> None:
    """--all or --max-solutions K (one of them)."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--all", action="store_true", help="find all distinct solutions")
    group.add_argument(
        "--max-solutions", type=_count(1), help="stop after this many distinct solutions"
    )


def _add_batch_parser(sub) -> None:
    p = sub.add_parser(
        "batch", help="solve a file of targets (every core, resumable) and write arrays"
    )
    _add_robot_arguments(p)
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--poses",
        metavar="FILE",
        help="tip poses [m]: (n, 4, 4) in a .npy file, or rows of 16 numbers in a .csv",
    )
    src.add_argument("--positions", metavar="FILE", help="tip positions [m]: (n, 3), .npy or .csv")
    src.add_argument(
        "--upright",
        metavar="FILE",
        help="upright targets: (n, 3) positions [m] where the tip's z axis points along --axis",
    )
    _add_xyz(p, "--axis", "world direction of the tip's z axis for --upright (default 0 0 1)")
    p.add_argument(
        "--out",
        default="out/batch.npz",
        metavar="FILE.npz",
        help="answers to write as arrays (default out/batch.npz)",
    )
    p.add_argument(
        "--checkpoint",
        metavar="FOLDER",
        help="write finished chunks here as they finish; a second run resumes from them",
    )
    p.add_argument("--workers", type=_count(1), help="processes (default: decided from the batch)")
    p.add_argument("--chunk-size", type=_count(1), help="targets per chunk (default: automatic)")
    _add_solution_count_arguments(p)
    _add_solver_arguments(p, time_limit=False, json_help="print a JSON summary")
    p.add_argument("--quiet", action="store_true", help="no progress bar on standard error")
    p.set_defaults(func=cmd_batch)


def _add_reach_parser(sub) -> None:
    p = sub.add_parser(
        "reach", help="map where a robot reaches (fraction of orientations, solutions)"
    )
    _add_robot_arguments(p)
    p.add_argument(
        "--region",
        nargs=6,
        type=_finite_float,
        metavar=("X0", "Y0", "Z0", "X1", "Y1", "Z1"),
        help="box to map [m] (default: a cube of the robot's reach around its first joint)",
    )
    p.add_argument(
        "--resolution", type=_positive_float, help="cell size [m] (default: 12 cells per axis)"
    )
    p.add_argument(
        "--orientations",
        type=_count(0),
        default=8,
        help="orientations sampled per cell; 0 for positions only (default 8)",
    )
    _add_where_arguments(p, "run the searches on the Dask cluster whose scheduler is at ADDRESS")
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
    _add_seed_argument(p)
    _add_json_argument(p, "print a JSON summary")
    p.set_defaults(func=cmd_reach)


def _add_where_arguments(p: argparse.ArgumentParser, scheduler_help: str) -> None:
    """``--workers`` or ``--scheduler ADDRESS`` (one of them), and the scheduler's timeout."""
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=_count(1), help="processes here (default: decided per batch)"
    )
    where.add_argument(
        "--scheduler", metavar="ADDRESS", help=scheduler_help + ", e.g. tcp://host:8786"
    )
    p.add_argument(
        "--scheduler-timeout",
        type=_positive_float,
        default=10.0,
        metavar="SECONDS",
        help="give up connecting to --scheduler after this long (default 10)",
    )


@contextlib.contextmanager
def _scheduler(args: argparse.Namespace):
    """A ``dask.distributed.Client`` of ``--scheduler`` (closed at the end), or None without one.

    The address is tried first with a connection of its own, so that a wrong
    address fails within ``--scheduler-timeout`` with one clear error.
    """
    if args.scheduler is None:
        yield None
        return
    from pinik.core.errors import InvalidArgumentError, MissingDependencyError

    try:
        import asyncio

        from distributed import Client
        from distributed.comm import connect
    except ImportError:
        raise MissingDependencyError(
            "--scheduler needs dask.distributed: pip install 'pinik[dask]'"
        ) from None

    async def probe() -> None:
        comm = await connect(args.scheduler, timeout=args.scheduler_timeout)
        await comm.close()

    try:
        asyncio.run(probe())
    except Exception as exc:  # refused, timed out, not an address, not a scheduler
        raise InvalidArgumentError(
            f"cannot connect to the Dask scheduler at {args.scheduler!r} "
            f"({type(exc).__name__}: {exc}); check --scheduler (e.g. tcp://host:8786) "
            "and that the scheduler runs"
        ) from None
    with Client(args.scheduler, timeout=args.scheduler_timeout) as client:
        yield client


def _add_design_sources(p: argparse.ArgumentParser) -> None:
    """The targets of ``pinik design`` and ``pinik place``: a data set or a file of points."""
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--dataset", help="shipped data set (I or II): its places, trajectories and base"
    )
    src.add_argument("--points", help="a .npy or .csv file of (n, 3) target positions [m]")
    _add_target_kind_arguments(p)
    p.add_argument("--no-paths", action="store_true", help="leave out the data set's trajectories")
    _add_world_argument(p)
    _add_where_arguments(
        p,
        "run the target searches on the Dask cluster whose scheduler is at ADDRESS "
        "(paths and collision checks run here)",
    )
    p.add_argument("--html", metavar="PAGE", help="also write a self-contained page")
    p.add_argument("--preset", default=None, help="settings preset: precise (default) or paper")
    p.add_argument("--tolerance", type=_positive_float, help="position tolerance [m]")
    p.add_argument(
        "--orientation-tolerance", type=_positive_float, help="orientation tolerance [rad]"
    )
    _add_seed_argument(p)
    _add_json_argument(p)


def _add_design_parser(sub) -> None:
    p = sub.add_parser(
        "design", help="compare robots on a task: reach, solution counts, manipulability, margins"
    )
    p.add_argument(
        "robots", nargs="+", metavar="ROBOT", help="robot names or .urdf paths, each NAME[:TIP]"
    )
    _add_design_sources(p)
    p.set_defaults(func=cmd_design)


def _add_place_parser(sub) -> None:
    p = sub.add_parser("place", help="search where to put a robot's base for a task")
    p.add_argument("robot", metavar="ROBOT", help="robot name or .urdf path, NAME[:TIP]")
    _add_design_sources(p)
    p.add_argument(
        "--region",
        nargs=4,
        type=_finite_float,
        required=True,
        metavar=("X0", "Y0", "X1", "Y1"),
        help="where the base may stand in the world [m]",
    )
    p.add_argument(
        "--yaw",
        nargs=2,
        type=_finite_float,
        metavar=("A0", "A1"),
        help="yaw range [rad] (default: fixed at the data set base's yaw, or 0)",
    )
    p.add_argument("--z", type=_finite_float, help="base height [m] (default: the data set's)")
    p.add_argument(
        "--candidates", type=_count(1), default=3, help="placements to evaluate in full (default 3)"
    )
    p.set_defaults(func=cmd_place)


def _add_check_parser(sub) -> None:
    p = sub.add_parser(
        "check", help="list the shapes of a configuration in contact (or closer than a margin)"
    )
    _add_robot_arguments(p)
    p.add_argument(
        "--q",
        nargs="+",
        type=_finite_float,
        required=True,
        metavar="Q",
        help="the configuration: the robot's nq numbers (pinik info shows them) [rad or m]",
    )
    _add_world_argument(p)
    _add_self_collision_argument(p, True)
    p.add_argument(
        "--margin",
        type=_nonnegative_float,
        default=0.0,
        metavar="M",
        help="also list pairs closer than this [m] (default 0: only pairs in contact)",
    )
    _add_json_argument(p)
    p.set_defaults(func=cmd_check)


def _add_bench_parser(sub) -> None:
    p = sub.add_parser("bench", help="run a benchmark script (ik, paths, hands, batch, collision)")
    p.add_argument(
        "which", choices=("ik", "paths", "hands", "batch", "collision"), help="which benchmark"
    )
    p.add_argument(
        "args", nargs=argparse.REMAINDER, help="arguments passed to the script (see its --help)"
    )
    p.set_defaults(func=cmd_bench)


def _add_info_parser(sub) -> None:
    p = sub.add_parser(
        "info", help="show a robot's chain: joints, limits, tip, frames (no robot: list the names)"
    )
    _add_robot_arguments(p, optional=True)
    _add_json_argument(p)
    p.set_defaults(func=cmd_info)


def _add_demo_parser(sub) -> None:
    p = sub.add_parser("demo", help="the main job: grasp and transport every task of a data set")
    p.add_argument("--dataset", default="I", help="data set I (default) or II")
    p.add_argument("--arm", default="paper_arm", help="arm (default paper_arm)")
    p.add_argument("--hand", default="human_hand", help="hand (default human_hand)")
    p.add_argument(
        "--export", default="out/demo.html", help="HTML page to write (default out/demo.html)"
    )
    p.add_argument("--no-export", action="store_true", help="do not write the page")
    p.add_argument("--open", action="store_true", help="also show a live meshcat viewer")
    p.add_argument("--tasks", type=_count(1), help="only the first N tasks")
    p.add_argument(
        "--world",
        metavar="SCENE.json",
        help="extra obstacles besides the table and the floor: a JSON world file "
        "(see pinik.World.from_file), in the data set's world frame, like the table",
    )
    _add_seed_argument(p)
    _add_json_argument(p)
    p.set_defaults(func=cmd_demo)


def _add_warmup_parser(sub) -> None:
    p = sub.add_parser(
        "warmup",
        help="compile the kernels of the common calls now (an editable install, a container image)",
    )
    _add_json_argument(p)
    p.set_defaults(func=cmd_warmup)


_SUBCOMMANDS = (
    _add_solve_parser,
    _add_track_parser,
    _add_batch_parser,
    _add_grasp_parser,
    _add_reach_parser,
    _add_design_parser,
    _add_place_parser,
    _add_check_parser,
    _add_bench_parser,
    _add_info_parser,
    _add_demo_parser,
    _add_warmup_parser,
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``pinik`` command, one sub-parser per subcommand."""
    parser = _Parser(
        prog="pinik",
        description="Global inverse kinematics for any serial chain from a URDF (on Pinocchio).",
    )
    parser.add_argument("--version", action="version", version=f"pinik {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for add in _SUBCOMMANDS:
        add(sub)
    return parser


# ----------------------------------------------------------------- output
def _millimetres(distance: float | None) -> str:
    """A distance [m] as millimetres for a table ("-" when none, "inf" when nothing is near)."""
    if distance is None:
        return "-"
    return "inf" if math.isinf(distance) else f"{distance * 1e3:.3f}"


def _compiling(result) -> str:
    """What part of a solve's time went into compiling kernels, for its line ("" when none)."""
    seconds = result.stats.compile_time
    return f" ({seconds:.1f} s of it compiling kernels, once)" if seconds > 0.0 else ""


def _result_table(robot, result, elapsed: float, collisions: bool = False) -> str:
    joints = list(robot.joint_names)
    lines = [
        f"robot {robot.name}: tip {robot.tip!r}, {robot.dof} joints "
        f"({', '.join(f'q{i}={n}' for i, n in enumerate(joints))})",
    ]
    free = "collision-free " if collisions else ""
    if result.reached:
        lines.append(
            f"reached: {len(result.solutions)} distinct {free}solution(s) in {elapsed * 1e3:.1f} ms"
            + _compiling(result)
        )
        shown = result.solutions
    else:
        why = (
            "the target is reached only in collision; the best configuration kept is"
            if result.status == "only_in_collision"
            else f"no {free}configuration within tolerance; closest is"
        )
        lines.append(
            f"NOT reached: {why} {result.best.position_error * 1e3:.3f} mm / "
            f"{result.best.orientation_error:.4f} rad away ({elapsed * 1e3:.1f} ms)"
            + _compiling(result)
        )
        shown = (result.best,)
    if collisions:
        lines.append(f"status: {result.status}")
    theta = [robot.angles(s.q) for s in shown]
    headers = ["#"] + [
        f"q{i} [rad]" if not robot.prismatic[i] else f"q{i} [m]" for i in range(robot.dof)
    ]
    headers += ["pos err [mm]", "rot err [rad]"] + (["clearance [mm]"] if collisions else [])
    rows = []
    for k, (s, th) in enumerate(zip(shown, theta), start=1):
        rows.append(
            [str(k)]
            + [f"{v:+.4f}" for v in th]
            + [f"{s.position_error * 1e3:.2e}", f"{s.orientation_error:.2e}"]
            + ([_millimetres(s.clearance)] if collisions else [])
        )
    lines.append(format_table(headers, rows))
    return "\n".join(lines)


def _print_json(payload) -> None:
    json.dump(payload, sys.stdout, indent=2, default=float)
    sys.stdout.write("\n")


# --------------------------------------------------------------- commands
def _world(args: argparse.Namespace):
    """The world of ``--world``, or None."""
    if args.world is None:
        return None
    from pinik.collision.world import World

    return World.from_file(args.world)


def _collision_options(args: argparse.Namespace) -> dict[str, Any]:
    """The keywords of ``solve``/``track`` that --world, --self-collision and --clearance give."""
    return {
        "world": _world(args),
        "self_collision": args.self_collision,
        "clearance": args.clearance,
    }


def cmd_solve(args: argparse.Namespace) -> int:
    """``pinik solve``: one target (or a target set), one/several/all solutions."""
    from pinik import Target, load_robot, solve
    from pinik.core.errors import InvalidArgumentError

    several = args.targets is not None or args.tips is not None
    if several:
        if args.targets is None:
            raise InvalidArgumentError("--tips needs --targets FILE (the targets of every frame)")
        if args.position is not None or _oriented(args) or args.upright:
            raise InvalidArgumentError("give --targets FILE or --position, not both")
        if args.tip is not None and args.tips is not None:
            raise InvalidArgumentError("give --tip (one chain) or --tips (several), not both")
    elif args.position is None:
        raise InvalidArgumentError("give the target with --position X Y Z (or --targets FILE)")
    page = _view_page(args)
    plot = None
    if args.plots is not None:
        from pinik.core.output import writable_path

        plot = writable_path(os.path.join(args.plots, "search.png"), "plot")
    if several:
        from pinik.ik.targetset import read_target_set

        target: Any = read_target_set(args.targets)
    elif _oriented(args):
        target = Target.pose(args.position, _rotation(args))
    elif args.upright:
        target = Target.upright(args.position)
    else:
        target = Target.position(args.position)
    robot = load_robot(args.robot, tip=args.tip, base=args.base, tips=args.tips)
    collisions = _collision_options(args)
    start = time.perf_counter()
    result = solve(
        robot,
        target,
        all_solutions=args.all,
        max_solutions=args.max_solutions,
        distinct=args.distinct,
        tolerance=args.tolerance,
        orientation_tolerance=args.orientation_tolerance,
        preset=args.preset,
        seed=args.seed,
        time_limit=args.time_limit,
        **collisions,
    )
    elapsed = time.perf_counter() - start
    if args.json:
        payload: dict[str, Any] = {"robot": robot.name}
        if several:
            payload["tips"] = list(robot.tips)
        else:
            payload["tip"] = robot.tip
        payload["joints"] = list(robot.joint_names)
        if args.world is not None and not several:
            payload["world"] = args.world
        payload.update(result.to_dict())
        payload["time"] = elapsed
        _print_json(payload)
    elif several:
        _set_table(robot, result, elapsed)
    else:
        print(_result_table(robot, result, elapsed, collisions=result.best.clearance is not None))
    if page is not None or plot is not None or args.open:
        _solve_view(args, robot, target, result, collisions["world"], page, plot)
    return 0


def _oriented(args: argparse.Namespace) -> bool:
    """An orientation was given (``--rpy`` or ``--quat``)."""
    return args.rpy is not None or args.quat is not None


def _rotation(args: argparse.Namespace):
    """The 3x3 rotation of ``--rpy`` or ``--quat`` (read as the target-set files read them).

    Raises:
        InvalidTargetError: the quaternion is zero.
    """
    from pinik.core.errors import InvalidTargetError
    from pinik.ik.targetset import entry_rotation

    if args.rpy is not None:
        return entry_rotation({"rpy": args.rpy})
    try:
        return entry_rotation({"quaternion": args.quat})
    except InvalidTargetError as exc:
        raise InvalidTargetError(f"--quat: {exc}") from None


def _set_table(robot, result, elapsed: float) -> None:
    """The tables of a target set's answer: the joints, then every term's errors."""
    print(_result_table(robot, result, elapsed))
    rows = [
        [
            e.name,
            _millimetres(e.position_error),
            f"{math.degrees(e.orientation_error):.4f}",
            "yes" if e.reached else "NO",
        ]
        for e in result.best.target_errors or ()
    ]
    print(format_table(["target", "position error [mm]", "orientation error [deg]", "met"], rows))
    if result.failed_targets:
        print(f"not reached: {', '.join(result.failed_targets)} (closest configuration shown)")


def _solve_view(args: argparse.Namespace, robot, target, result, world, page, plot) -> None:
    """The page, the live view and the search plot of ``pinik solve``."""
    from pinik.viz import Scene, plot_search, search_trace, show_solutions

    trace = search_trace(
        robot,
        target,
        seed=args.seed,
        all_solutions=args.all,
        max_solutions=args.max_solutions,
        preset=args.preset,
        distinct=args.distinct,
        tolerance=args.tolerance,
        orientation_tolerance=args.orientation_tolerance,
        world=world,
    )
    if plot is not None:
        plot_search(trace, plot)
        if not args.json:
            print(f"wrote {plot}")
    if page is not None or args.open:
        scene = Scene(f"pinik solve: {robot.name}", live=args.open)
        show_solutions(robot, result, world=world, scene=scene, trace=trace)
        _show_view(args, scene, page)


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
        return _pose_path(args.poses), args.poses
    points, label = _path_points(args)
    as_targets(points)  # checks the shape
    return list(_point_targets(args, points)), label


def _pose_path(path: str) -> list:
    """The pose targets of ``--poses FILE``, every entry checked (errors name it).

    Raises:
        InvalidArgumentError: the file cannot be read or holds no (n, 4, 4) poses.
        InvalidTargetError: an entry is no pose (the message gives its index).
    """
    from pinik.core.errors import InvalidArgumentError

    flag = f"--poses {path}"
    if path.lower().endswith(".json"):
        entries = _json_entries(path, flag)
        return [_json_pose(e, f"{flag}: pose {i}") for i, e in enumerate(entries)]
    data = _checked_poses(_load_array(path, "poses"), flag)
    if len(data) == 0:
        raise InvalidArgumentError(f"{flag} holds no poses")
    return [_matrix_pose(T, f"{flag}: pose {i}") for i, T in enumerate(data)]


def _json_entries(path: str, flag: str) -> list:
    """The list of a JSON poses file (a list, or ``{"poses": [...]}``)."""
    from pathlib import Path

    from pinik.core.errors import InvalidArgumentError

    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidArgumentError(f"cannot read {flag}: {exc}") from None
    except ValueError as exc:
        raise InvalidArgumentError(f"{flag} is not JSON: {exc}") from None
    if isinstance(data, dict) and "poses" in data:
        data = data["poses"]
    if not isinstance(data, list) or not data:
        raise InvalidArgumentError(
            f"{flag} must hold a non-empty JSON list of poses, each "
            '{"position": [x, y, z], "quaternion": [x, y, z, w]} (or "rpy", or "rotation")'
        )
    return data


_POSE_KEYS = ("position", "quaternion", "rpy", "rotation")


def _json_pose(entry, where: str):
    """A pose :class:`~pinik.Target` of a JSON entry (its orientation read as in target sets)."""
    from pinik import Target
    from pinik.core.errors import InvalidTargetError
    from pinik.ik.targetset import entry_rotation

    if not isinstance(entry, dict):
        raise InvalidTargetError(f"{where} must be an object with a position and an orientation")
    unknown = sorted(set(entry) - set(_POSE_KEYS))
    if unknown:
        raise InvalidTargetError(f"{where} has unknown keys {unknown}; known: {list(_POSE_KEYS)}")
    given = [k for k in _POSE_KEYS[1:] if k in entry]
    if "position" not in entry or len(given) != 1:
        raise InvalidTargetError(
            f'{where} needs a "position" [m] and one orientation: "quaternion" (x, y, z, w), '
            f'"rpy" [rad] or "rotation" (3x3); it has {sorted(entry)}'
        )
    try:
        return Target.pose(entry["position"], entry_rotation(entry))
    except (InvalidTargetError, TypeError, ValueError) as exc:
        raise InvalidTargetError(f"{where}: {exc}") from None


def _matrix_pose(T, where: str):
    """A pose :class:`~pinik.Target` of a 4x4 homogeneous matrix."""
    from pinik import Target
    from pinik.core.errors import InvalidTargetError

    try:
        return Target.pose(T)
    except InvalidTargetError as exc:
        raise InvalidTargetError(f"{where}: {exc}") from None


def _checked_poses(data, flag: str):
    """``data`` checked to be (n, 4, 4) homogeneous transforms (rows of 16 become 4x4).

    Raises:
        InvalidArgumentError: another shape, or a last row that is not 0 0 0 1.
    """
    import numpy as np

    from pinik.core.errors import InvalidArgumentError

    if data.ndim == 2 and data.shape[1] == 16:
        data = data.reshape(-1, 4, 4)  # a csv row is a 4x4 matrix, row by row
    if data.ndim != 3 or data.shape[1:] != (4, 4):
        raise InvalidArgumentError(
            f"{flag} must hold (n, 4, 4) poses (.npy, .npz) or rows of 16 numbers, "
            f"each a 4x4 matrix row by row (.csv); got shape {data.shape}"
        )
    bottom = ~np.all(data[:, 3] == (0.0, 0.0, 0.0, 1.0), axis=1)
    if bottom.any():
        raise InvalidArgumentError(
            f"{flag}: pose {int(np.argmax(bottom))} is not a homogeneous transform "
            "(its last row must be 0 0 0 1; was it written column by column?)"
        )
    return data


def _path_points(args: argparse.Namespace):
    if args.dataset is not None:
        from pinik.apps.datasets import load_dataset

        data = load_dataset(args.dataset)
        key = int(args.trajectory) if args.trajectory.lstrip("-").isdigit() else args.trajectory
        trajectory = data.trajectory(key)
        return data.in_base_frame(
            trajectory.points
        ), f"data set {data.name}, {trajectory.name} ({trajectory.kind})"
    return _load_array(args.points, "points"), args.points


def _load_array(path: str, what: str):
    """The numbers of a ``.npy``, ``.npz`` or comma-separated text file.

    An ``.npz`` file gives its one array, or the one named ``what``; a text file
    gives its rows of numbers.

    Raises:
        InvalidArgumentError: the file is missing or does not hold numbers.
    """
    import numpy as np

    from pinik.core.errors import InvalidArgumentError

    try:
        if path.endswith(".npy"):
            return np.asarray(np.load(path), dtype=float)
        if path.endswith(".npz"):
            with np.load(path) as arrays:
                names = list(arrays.keys())
                if what not in names and len(names) != 1:
                    raise ValueError(f"it holds {names}: name the array {what!r}, or hold one")
                return np.asarray(arrays[what if what in names else names[0]], dtype=float)
        return np.loadtxt(path, delimiter=",", ndmin=2)
    except (OSError, ValueError, TypeError) as exc:
        raise InvalidArgumentError(f"cannot read {what} from {path}: {exc}") from None


def cmd_track(args: argparse.Namespace) -> int:
    """``pinik track``: a data-set trajectory or a file of points, by adaptive tunneling.

    ``--html``/``--open`` show the path (:func:`pinik.viz.show_path`); ``--plots DIR``
    writes ``tunnel.png``, ``speeds.png``, ``tilt.png`` (upright targets) or
    ``orientation.png``, and ``residuals.png``.
    """
    from pinik import load_robot
    from pinik.path.tunnel import track

    page = _view_page(args)
    if args.plots is not None:
        from pinik.viz.pathplot import write_pngs

        write_pngs({}, args.plots)  # the folder, made before any work
    targets, label = _path_targets(args)
    robot = load_robot(args.robot, tip=args.tip, base=args.base)
    collisions = _collision_options(args)
    path = track(
        robot,
        targets,
        k_best=args.k_best,
        seed=args.seed,
        time_limit=args.time_limit,
        preset=args.preset,
        tolerance=args.tolerance,
        orientation_tolerance=args.orientation_tolerance,
        **collisions,
    )
    clearances = path.clearances
    if args.json:
        payload: dict[str, Any] = {
            "robot": robot.name,
            "tip": robot.tip,
            "joints": list(robot.joint_names),
            "path": label,
        }
        if args.world is not None:
            payload["world"] = args.world
        payload.update(path.to_dict())
        if args.plots is not None:
            payload["plots"] = [str(f) for f in _track_plots(args, robot, path, targets)]
        _print_json(payload)
        _track_view(args, robot, path, targets, collisions, page)
        return 0
    print(
        f"robot {robot.name} (tip {robot.tip!r}), {label}: {len(targets)} targets, "
        f"{int(path.reached.sum())} reached, max joint step {path.max_joint_step:.4f}, "
        f"mean {path.mean_joint_step:.4f}, {path.elapsed:.3f} s"
    )
    headers = ["#", "reached", "pos err [mm]", "rot err [rad]", "step [rad]", "boxes"]
    steps = [0.0] + list(path.step_sizes)
    rows = [
        [str(i), "yes" if r else "NO", f"{pe * 1e3:.2e}", f"{oe:.2e}", f"{st:.4f}", str(a)]
        for i, (r, pe, oe, st, a) in enumerate(
            zip(path.reached, path.position_errors, path.orientation_errors, steps, path.attempts)
        )
    ]
    if clearances is not None:
        unreached = len(targets) - int(path.reached.sum())
        print(
            "status: reached (every target, collision-free, by free motions)"
            if path.all_reached
            else f"status: not_reached ({unreached} of {len(targets)} targets)"
        )
        headers.append("clearance [mm]")
        rows = [row + [_millimetres(c)] for row, c in zip(rows, clearances)]
    print(format_table(headers, rows))
    if args.plots is not None:
        for f in _track_plots(args, robot, path, targets):
            print(f"wrote {f}")
    _track_view(args, robot, path, targets, collisions, page)
    return 0


def _track_plots(args: argparse.Namespace, robot, path, targets) -> list:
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
    _show_view(args, scene, page)


_BATCH_SOURCES = ("poses", "positions", "upright")


def _batch_targets(args: argparse.Namespace):
    """The targets of ``--poses``, ``--positions`` or ``--upright`` as a :class:`~pinik.Targets`.

    Returns:
        The targets, the kind (the option's name) and the file.

    Raises:
        InvalidArgumentError: the file cannot be read or has the wrong shape.
        InvalidTargetError: a row is no target (NaN, not a rotation, a zero axis).
    """
    from pinik.core.errors import InvalidArgumentError, InvalidTargetError
    from pinik.ik.targets import Targets

    kind = next(k for k in _BATCH_SOURCES if getattr(args, k) is not None)
    path = getattr(args, kind)
    flag = f"--{kind} {path}"
    if args.axis is not None and kind != "upright":
        raise InvalidArgumentError("--axis is for --upright targets only")
    data = _load_array(path, "targets")
    if kind == "poses":
        data = _checked_poses(data, flag)
    elif data.ndim != 2 or data.shape[1] != 3:
        raise InvalidArgumentError(f"{flag} must hold (n, 3) positions [m]; got shape {data.shape}")
    if len(data) == 0:
        raise InvalidArgumentError(f"{flag} holds no targets")
    try:
        if kind == "poses":
            targets = Targets.poses(data)
        elif kind == "positions":
            targets = Targets.positions(data)
        else:
            axis = (0.0, 0.0, 1.0) if args.axis is None else args.axis
            targets = Targets.upright(data, axis=axis)
    except InvalidTargetError as exc:
        raise InvalidTargetError(f"{flag}: {exc}") from None
    return targets, kind, path


def _batch_arrays(result, robot, several: bool) -> dict[str, Any]:
    """A :class:`~pinik.BatchResult` as the arrays ``pinik batch`` writes.

    With ``several``, target i's distinct solutions are the rows
    ``solutions[solution_offsets[i]:solution_offsets[i + 1]]``, best first.
    """
    import numpy as np

    failed = sorted(result.errors)
    arrays: dict[str, Any] = {
        "reached": result.reached,
        "done": result.done,
        "q": result.q,
        "angles": robot.angles(result.q),
        "position_error": result.position_error,
        "orientation_error": result.orientation_error,
        "cost": result.cost,
        "solution_counts": result.solution_counts,
        "stop_reasons": result.stop_reasons,
        "error_indices": np.array(failed, dtype=np.int64),
        "error_messages": np.array([result.errors[i] for i in failed], dtype=str),
        "joints": np.array(list(robot.joint_names), dtype=str),
    }
    if several:
        arrays["solutions"], arrays["solution_offsets"] = result.all_solutions()
        arrays["solution_angles"] = robot.angles(arrays["solutions"])
    return arrays


def _write_npz(path, arrays: dict[str, Any]) -> None:
    """``arrays`` as an .npz file at exactly ``path``, replaced in one step (never half written)."""
    import numpy as np

    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        np.savez(f, **arrays)
    os.replace(tmp, path)


def cmd_batch(args: argparse.Namespace) -> int:
    """``pinik batch``: a file of targets solved by :func:`pinik.solve_many`, written as arrays.

    Returns:
        0 when every target was solved (reached or not), 130 when Ctrl-C stopped
        the batch (the targets done so far are written, marked in ``done``).
    """
    from pinik import load_robot, solve_many
    from pinik.core.output import writable_path

    out = writable_path(args.out, "batch file")
    robot = load_robot(args.robot, tip=args.tip, base=args.base)
    targets, kind, source = _batch_targets(args)
    several = args.all or args.max_solutions is not None
    began = time.perf_counter()
    result = solve_many(
        robot,
        targets,
        seed=args.seed,
        all_solutions=args.all,
        max_solutions=args.max_solutions,
        tolerance=args.tolerance,
        orientation_tolerance=args.orientation_tolerance,
        preset=args.preset,
        workers=args.workers,
        chunk_size=args.chunk_size,
        progress=not args.quiet,
        checkpoint=args.checkpoint,
    )
    elapsed = time.perf_counter() - began
    _write_npz(out, _batch_arrays(result, robot, several))
    done = int(result.done.sum())
    resumed = result.resumed
    solved = done - resumed  # answers read from the folder would inflate the rate
    rate = solved / elapsed if elapsed > 0 and solved > 0 else None
    if args.json:
        payload: dict[str, object] = {
            "robot": robot.name,
            "tip": robot.tip,
            "kind": kind,
            "file": source,
            "targets": len(result),
            "reached": int(result.reached.sum()),
            "not_reached": done - int(result.reached.sum()) - len(result.errors),
            "errors": len(result.errors),
            "not_done": len(result) - done,
            "interrupted": result.interrupted,
            "checkpoint": args.checkpoint,
            "resumed": resumed,
            "time": elapsed,
            "targets_per_second": rate,
            "out": str(out),
            "summary": result.summary(),
        }
        if several:
            payload["solutions"] = int(result.solution_counts.sum())
        _print_json(payload)
    else:
        print(_batch_line(result, elapsed, rate, resumed, args.checkpoint, out))
    return 130 if result.interrupted else 0


def _batch_line(result, elapsed: float, rate, resumed: int, checkpoint, out) -> str:
    """The one-line summary of ``pinik batch``."""
    line = f"{result.summary()} in {elapsed:.2f} s"
    if rate is not None:
        line += f" ({rate:,.0f} targets/s)"
    if resumed:
        line += f", {resumed} of them resumed from {checkpoint}"
    line += f"; wrote {out}"
    if result.interrupted:
        again = " (run it again with the same --checkpoint to resume)" if checkpoint else ""
        line = f"interrupted: {line}{again}"
    return line


def cmd_grasp(args: argparse.Namespace) -> int:
    """``pinik grasp``: a hand grasping an object (goals on its surface)."""
    import numpy as np
    import pinocchio as pin

    from pinik.collision.shapes import parse_object
    from pinik.hands.goals import grasp_goals
    from pinik.hands.grasp import grasp
    from pinik.hands.hand import load_hand

    page = _view_page(args)
    if args.plots is not None:
        from pinik.viz.pathplot import write_pngs

        write_pngs({}, args.plots)  # the folder, made before any work
    hand = load_hand(args.hand, thumb=args.thumb)
    obj = parse_object(args.object, pin.SE3(np.eye(3), np.array(args.at)))
    thumb, fingers = grasp_goals(obj, hand, side=args.side)
    result = grasp(hand, thumb, fingers, obj=obj, seed=args.seed, time_limit=args.time_limit)
    if args.json:
        payload = {"hand": hand.name, "object": args.object}
        payload.update(result.to_dict())
        if args.plots is not None:
            payload["plots"] = [str(f) for f in _grasp_plots(args, hand, result, obj)]
        _print_json(payload)
        _grasp_view(args, hand, result, obj, page)
        return 0
    state = "reached" if result.reached else "NOT reached (closest posture)"
    contact = "collision-free" if result.collision_free else "COLLIDING"
    print(
        f"hand {hand.name} grasping {args.object} at {list(args.at)}: {state}, "
        f"{contact}, {result.elapsed * 1e3:.1f} ms"
    )
    rows = [[tip, f"{e * 1e3:.4f}"] for tip, e in zip(result.tips, result.fingertip_errors)]
    print(format_table(["tip", "error [mm]"], rows))
    w = result.wrist
    rpy = np.round(pin.rpy.matrixToRpy(w.rotation), 4).tolist()
    print(f"wrist at {np.round(w.translation, 4).tolist()} m, rpy {rpy} rad")
    if args.plots is not None:
        for f in _grasp_plots(args, hand, result, obj):
            print(f"wrote {f}")
    _grasp_view(args, hand, result, obj, page)
    return 0


def _grasp_plots(args: argparse.Namespace, hand, result, obj) -> list:
    """Write the grasp's plot (``stages.png``) into ``--plots DIR``; returns the files."""
    from pinik.viz.grasps import grasp_pngs
    from pinik.viz.pathplot import write_pngs

    return write_pngs(grasp_pngs(hand, result, obj), args.plots)


def _grasp_view(args: argparse.Namespace, hand, result, obj, page) -> None:
    """``--html``/``--open``: the grasp and its virtual shut chain in meshcat."""
    if page is None and not args.open:
        return
    from pinik.viz import Scene, show_grasp

    scene = Scene(f"pinik grasp: {hand.name}", live=args.open)
    show_grasp(hand, result, obj=obj, scene=scene)
    _show_view(args, scene, page)


def cmd_reach(args: argparse.Namespace) -> int:
    """``pinik reach``: a reachability map as .npz, PNG slice and optional page."""
    import numpy as np

    from pinik import load_robot
    from pinik.analysis.reach import reachability
    from pinik.core.errors import InvalidArgumentError
    from pinik.core.output import writable_path

    npz = writable_path(args.npz, "map file")
    png = writable_path(args.png, "plot")
    html = None if args.html is None else writable_path(args.html, "page")
    robot = load_robot(args.robot, tip=args.tip, base=args.base)
    if args.region is None:
        centre = robot.chain.links[0, 9:]
        lower, upper = centre - robot.reach, centre + robot.reach
    else:
        lower, upper = np.array(args.region[:3]), np.array(args.region[3:])
    resolution = (
        args.resolution if args.resolution is not None else float(np.max(upper - lower)) / 12
    )
    with _scheduler(args) as client:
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
    summary = {
        "robot": robot.name,
        "tip": robot.tip,
        "cells": int(rmap.fraction.size),
        "reachable_cells": int((rmap.fraction > 0).sum()),
        "mean_fraction": float(rmap.fraction.mean()),
        "max_solutions": float(rmap.solutions.max()),
        "files": written,
    }
    if args.json:
        _print_json(summary)
    else:
        print(
            f"{robot.name}: {summary['reachable_cells']} of {summary['cells']} cells reachable "
            f"(mean fraction {summary['mean_fraction']:.3f}); wrote {', '.join(written.values())}"
        )
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    """``pinik check``: the pairs of shapes in contact (or closer than ``--margin``) at a ``q``.

    Returns:
        0 when the configuration is free (pairs closer than the margin may still be
        listed), 1 when some pair is in contact.
    """
    import numpy as np

    from pinik import load_robot
    from pinik.core.errors import InvalidArgumentError
    from pinik.ik.solve import json_distance

    robot = load_robot(args.robot, tip=args.tip, base=args.base)
    if len(args.q) != robot.nq:
        raise InvalidArgumentError(
            f"--q needs {robot.nq} values for {robot.name} (its configuration q; "
            f"see pinik info {args.robot}), got {len(args.q)}"
        )
    world = _world(args)
    if world is None and not args.self_collision:
        raise InvalidArgumentError("nothing to check: give --world or leave --self-collision on")
    q = np.array(args.q, dtype=float)
    contacts = robot.collisions(q, world, margin=args.margin, self_collision=args.self_collision)
    clearance = robot.clearance(q, world, self_collision=args.self_collision)
    colliding = [c for c in contacts if c.distance < 0.0]
    if args.json:
        _print_json(
            {
                "robot": robot.name,
                "q": q.tolist(),
                "angles": robot.angles(q).tolist(),
                "world": args.world,
                "self_collision": args.self_collision,
                "margin": args.margin,
                "free": not colliding,
                "clearance": json_distance(clearance),
                "contacts": [
                    {
                        "first": c.first,
                        "second": c.second,
                        "distance": c.distance,
                        "point1": c.point1.tolist(),
                        "point2": c.point2.tolist(),
                        "normal": c.normal.tolist(),
                    }
                    for c in contacts
                ],
            }
        )
        return EXIT_COLLISION if colliding else 0
    if not contacts:
        print(f"no contacts; clearance {_millimetres(clearance)} mm")
        return 0
    rows = [
        [c.first, c.second, _millimetres(c.distance), "contact" if c.distance < 0 else "near"]
        for c in contacts
    ]
    print(format_table(["first", "second", "distance [mm]", "state"], rows))
    if colliding:
        print(
            f"in collision: {len(colliding)} pair(s) in contact, deepest "
            f"{-colliding[0].distance * 1e3:.3f} mm"
        )
        return EXIT_COLLISION
    print(
        f"free: clearance {_millimetres(clearance)} mm; {len(contacts)} pair(s) closer than "
        f"{args.margin * 1e3:g} mm"
    )
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """``pinik bench``: run one of the benchmark scripts of a source checkout with its arguments.

    The scripts are not part of the installed package; they are looked for in
    ``scripts/`` of the current folder and of the checkout the package runs from.
    """
    import runpy
    from pathlib import Path

    from pinik.core.errors import MissingDependencyError

    name = f"bench_{args.which}.py"
    places = [Path.cwd() / "scripts", Path(__file__).resolve().parent.parent / "scripts"]
    script = next((p / name for p in places if (p / name).is_file()), None)
    if script is None:
        raise MissingDependencyError(
            f"the benchmark scripts are not installed with the package; in a pinik source "
            f"checkout run: python scripts/{name} {' '.join(args.args)}".rstrip()
        )
    # as `python scripts/bench_x.py` would: the script's folder first on the path, so
    # the script imports its neighbours (scripts/peers/)
    sys.path.insert(0, str(script.parent))
    try:
        namespace = runpy.run_path(str(script), run_name="pinik_bench")
        with _one_line_errors():
            return int(namespace["main"](list(args.args)) or 0)
    finally:
        sys.path.remove(str(script.parent))


@contextlib.contextmanager
def _one_line_errors():
    """A benchmark script's argparse errors as the command's own: one ``pinik: error:`` line."""
    original = argparse.ArgumentParser.error

    def error(parser: argparse.ArgumentParser, message: str) -> NoReturn:
        parser.exit(EXIT_USAGE, f"{ERROR_PREFIX}{message}\n")

    argparse.ArgumentParser.error = error
    try:
        yield
    finally:
        argparse.ArgumentParser.error = original


def cmd_warmup(args: argparse.Namespace) -> int:
    """``pinik warmup``: each common kind of call once, so its kernels are compiled and kept."""
    from pinik.apps.warmup import warm_up
    from pinik.kernels import jit

    began = time.perf_counter()
    spent = warm_up(None if args.json else lambda line: print(line, file=sys.stderr))
    elapsed = time.perf_counter() - began
    if args.json:
        _print_json({"compile_time": spent, "time": elapsed, "cache": str(jit.cache_dir())})
    else:
        print(
            f"kernels ready in {jit.cache_dir()}: {spent:.1f} s compiling, {elapsed:.1f} s in all"
        )
    return 0


def cmd_info(args: argparse.Namespace) -> int:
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
        _print_json(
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
    return 0


def _robot_names(args: argparse.Namespace) -> int:
    """``pinik info`` without a robot: the shipped and the example-robot-data names."""
    from pinik.core.resources import shipped_names
    from pinik.model.loading import example_robot_names

    if args.tip is not None or args.base is not None:
        from pinik.core.errors import InvalidArgumentError

        raise InvalidArgumentError("--tip and --base need a robot: pinik info ROBOT --tip FRAME")
    shipped, others = shipped_names(), example_robot_names()
    if args.json:
        _print_json({"shipped": shipped, "example_robot_data": others})
        return 0
    print(f"shipped: {', '.join(shipped)}")
    print(f"example-robot-data: {', '.join(others)}")
    print("or a path to a .urdf, MJCF or .xacro file")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """``pinik demo``: grasp and transport every task of a data set."""
    from pinik.apps.demo import run_demo

    return run_demo(
        dataset=args.dataset,
        arm_name=args.arm,
        hand_name=args.hand,
        export=None if args.no_export else args.export,
        open_viewer=args.open,
        seed=args.seed,
        as_json=args.json,
        tasks=args.tasks,
        world=args.world,
    )


def _design_robot(spec: str):
    """A robot from ``NAME[:TIP]`` (a name or .urdf path, and optionally its tip frame)."""
    from pinik import load_robot

    name, _, tip = spec.partition(":")
    return load_robot(name, tip=tip or None)


def _design_task(args: argparse.Namespace):
    """(targets, paths, base, world, label) in the world frame from --dataset or --points."""
    import numpy as np

    if args.dataset is not None:
        from pinik.apps.datasets import load_dataset

        data = load_dataset(args.dataset)
        points = np.array([p.position for p in data.places])
        paths = [] if args.no_paths else [t.points for t in data.trajectories]
        base, label = data.base, f"data set {data.name}"
    else:
        import pinocchio as pin

        points = _load_array(args.points, "points")
        paths, base, label = [], pin.SE3.Identity(), args.points

    from pinik.core.errors import InvalidArgumentError

    if points.ndim != 2 or points.shape[1] != 3:
        raise InvalidArgumentError(f"points must be (n, 3) positions, got shape {points.shape}")
    targets = _point_targets(args, points)
    return targets, [list(_point_targets(args, P)) for P in paths], base, _world(args), label


def _design_options(args: argparse.Namespace) -> dict[str, Any]:
    return {
        "seed": args.seed,
        "workers": args.workers,
        "progress": not args.json,
        "preset": args.preset,
        "tolerance": args.tolerance,
        "orientation_tolerance": args.orientation_tolerance,
    }


def cmd_design(args: argparse.Namespace) -> int:
    """``pinik design``: evaluate and rank robots on a data set's places and trajectories."""
    from pinik.analysis.design import compare_designs
    from pinik.core.output import writable_path

    html = None if args.html is None else writable_path(args.html, "page")
    robots = {spec: _design_robot(spec) for spec in args.robots}
    targets, paths, base, world, label = _design_task(args)
    began = time.perf_counter()
    with _scheduler(args) as client:
        comparison = compare_designs(
            robots,
            targets,
            paths=paths or None,
            bases=base,
            world=world,
            client=client,
            **_design_options(args),
        )
    elapsed = time.perf_counter() - began
    if html is not None:
        comparison.to_html(html)
    if args.json:
        payload = {"task": label, "time": elapsed, **comparison.to_dict()}
        if html is not None:
            payload["html"] = str(html)
        _print_json(payload)
        return 0
    print(f"{label}: {len(targets)} targets, {len(paths)} paths, {elapsed:.2f} s")
    print(comparison.to_markdown())
    if html is not None:
        print(f"wrote {html}")
    return 0


def cmd_place(args: argparse.Namespace) -> int:
    """``pinik place``: search a region for a robot's base placement."""
    import pinocchio as pin

    from pinik.analysis.placement import BaseRegion, place_base
    from pinik.core.output import writable_path

    html = None if args.html is None else writable_path(args.html, "page")
    robot = _design_robot(args.robot)
    targets, paths, base, world, label = _design_task(args)
    x0, y0, x1, y1 = args.region
    if args.yaw is None:
        yaw = float(pin.rpy.matrixToRpy(base.rotation)[2])
        yaws = (yaw, yaw)
    else:
        yaws = tuple(args.yaw)
    z = float(base.translation[2]) if args.z is None else args.z
    region = BaseRegion(lower=(x0, y0, yaws[0]), upper=(x1, y1, yaws[1]), z=z)
    began = time.perf_counter()
    with _scheduler(args) as client:
        found = place_base(
            robot,
            targets,
            region=region,
            paths=paths or None,
            world=world,
            candidates=args.candidates,
            client=client,
            **_design_options(args),
        )
    elapsed = time.perf_counter() - began
    if html is not None:
        found[0].report.to_html(html, robot=robot)
    if args.json:
        payload = {
            "robot": robot.name,
            "task": label,
            "region": {"lower": list(region.lower), "upper": list(region.upper), "z": region.z},
            "time": elapsed,
            "placements": [
                {"xy_yaw": list(c.xy_yaw), "score": c.score, "report": c.report.to_dict()}
                for c in found
            ],
        }
        if html is not None:
            payload["html"] = str(html)
        _print_json(payload)
        return 0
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
    if html is not None:
        print(f"wrote {html} (the best placement)")
    return 0


_INPUT_FILES = ("world", "targets", "points", "poses", "positions", "upright")
"""The options that name a file the command reads (``--upright`` of ``pinik batch``)."""


def _check_input_files(args: argparse.Namespace) -> None:
    """Every file the command reads exists, before any work; ``--dataset`` too if it is a path.

    Raises:
        MissingFileError: a file is missing (the message offers a close name).
    """
    from pinik.model.sources import existing_file, looks_like_path

    for name in _INPUT_FILES:
        value = getattr(args, name, None)
        if isinstance(value, str):  # not the flag --upright of pinik solve
            existing_file(value, f"--{name}")
    dataset = getattr(args, "dataset", None)
    if isinstance(dataset, str) and looks_like_path(dataset):
        existing_file(dataset, "--dataset")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``pinik`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from pinik.core.errors import PinikError

    try:
        _check_input_files(args)
        return int(args.func(args) or 0)
    except PinikError as exc:
        print(f"{ERROR_PREFIX}{exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("pinik: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (e.g. `| head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
