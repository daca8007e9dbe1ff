"""The arguments several subcommands share, and what the parsed arguments become.

The ``add_*`` functions put options on a sub-parser; :func:`solve_keywords`,
:func:`collision_keywords` and :func:`scheduler` turn the parsed options into the
keywords and the cluster client the library's calls take.
"""

from __future__ import annotations

import argparse
import contextlib
import math
from typing import Any


# ------------------------------------------------------------ value types
def finite_float(text: str) -> float:
    """An argparse type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def positive_float(text: str) -> float:
    """An argparse type: a finite number above 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive: {text!r}")
    return value


def nonnegative_float(text: str) -> float:
    """An argparse type: a finite number of at least 0."""
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be at least 0: {text!r}")
    return value


def count(minimum: int):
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


# ---------------------------------------------------------------- options
def add_xyz(p, flag: str, help: str, *, default=None, required=False, names=("X", "Y", "Z")):
    """An option of three finite numbers (a point, a direction or roll-pitch-yaw)."""
    return p.add_argument(
        flag,
        nargs=3,
        type=finite_float,
        default=default,
        required=required,
        metavar=names,
        help=help,
    )


def add_seed_argument(p: argparse.ArgumentParser) -> None:
    """``--seed N``."""
    p.add_argument(
        "--seed", type=count(0), default=0, help="random seed, a whole number >= 0 (default 0)"
    )


def add_json_argument(p: argparse.ArgumentParser, help: str = "print JSON") -> None:
    """``--json``."""
    p.add_argument("--json", action="store_true", help=help)


def add_robot_arguments(p: argparse.ArgumentParser, optional: bool = False) -> None:
    """The robot (a name or a file), ``--tip`` and ``--base``."""
    p.add_argument(
        "robot",
        nargs="?" if optional else None,
        help="shipped or example-robot-data name, .urdf path"
        + (" (none: list the names)" if optional else ""),
    )
    p.add_argument("--tip", help="end-effector frame (default: deepest frame of the longest chain)")
    p.add_argument("--base", help="frame the target is expressed in (default: world)")


def add_target_set_arguments(p: argparse.ArgumentParser) -> None:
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


def add_target_kind_arguments(p: argparse.ArgumentParser) -> None:
    """--target upright|position and --axis: what the points of a path or a task fix."""
    p.add_argument(
        "--target",
        choices=("upright", "position"),
        help="keep the tip's z axis along --axis (upright, default) or only reach positions",
    )
    add_xyz(p, "--axis", "world direction of the tip's z axis for upright targets (default 0 0 -1)")


def add_tolerance_arguments(p: argparse.ArgumentParser) -> None:
    """--preset, --tolerance and --orientation-tolerance."""
    p.add_argument("--preset", default=None, help="settings preset: precise (default) or paper")
    p.add_argument("--tolerance", type=positive_float, help="position tolerance [m]")
    p.add_argument(
        "--orientation-tolerance", type=positive_float, help="orientation tolerance [rad]"
    )


def add_solver_arguments(
    p: argparse.ArgumentParser,
    time_limit: bool = True,
    json_help: str = "print JSON instead of a table",
) -> None:
    """--preset, --tolerance, --orientation-tolerance, --seed, --time-limit and --json."""
    add_tolerance_arguments(p)
    add_seed_argument(p)
    if time_limit:
        p.add_argument("--time-limit", type=positive_float, help="wall-clock budget [s]")
    add_json_argument(p, json_help)


def add_solution_count_arguments(p: argparse.ArgumentParser) -> None:
    """--all or --max-solutions K (one of them)."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--all", action="store_true", help="find all distinct solutions")
    group.add_argument(
        "--max-solutions", type=count(1), help="stop after this many distinct solutions"
    )


def add_world_argument(p: argparse.ArgumentParser) -> None:
    """``--world SCENE.json``."""
    p.add_argument(
        "--world",
        metavar="SCENE.json",
        help="obstacles to keep clear of: a JSON world file (see pinik.World.from_file), "
        "in the frame targets are given in",
    )


def add_self_collision_argument(p: argparse.ArgumentParser, default: bool | None) -> None:
    """``--self-collision``/``--no-self-collision`` (None: on exactly when there is a world)."""
    when = "on with --world, else off" if default is None else ("on" if default else "off")
    p.add_argument(
        "--self-collision",
        action=argparse.BooleanOptionalAction,
        default=default,
        help=f"check the robot against itself (default: {when})",
    )


def add_collision_arguments(p: argparse.ArgumentParser) -> None:
    """--world, --self-collision/--no-self-collision and --clearance (solve, track)."""
    add_world_argument(p)
    add_self_collision_argument(p, None)
    p.add_argument(
        "--clearance",
        type=nonnegative_float,
        default=0.0,
        metavar="M",
        help="distance every configuration keeps from obstacles and itself [m] (default 0)",
    )


def add_view_arguments(p: argparse.ArgumentParser, plots: bool = False) -> None:
    """``--html PAGE`` and ``--open`` (and ``--plots DIR``): look at the result in meshcat."""
    p.add_argument(
        "--html", metavar="PAGE", help="also write the result as a self-contained meshcat page"
    )
    p.add_argument(
        "--open", action="store_true", help="also show the result in a live meshcat viewer"
    )
    if plots:
        p.add_argument("--plots", metavar="DIR", help="also write the result's plots as PNG files")


def add_where_arguments(p: argparse.ArgumentParser, scheduler_help: str) -> None:
    """``--workers`` or ``--scheduler ADDRESS`` (one of them), and the scheduler's timeout."""
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=count(1), help="processes here (default: decided per batch)"
    )
    where.add_argument(
        "--scheduler", metavar="ADDRESS", help=scheduler_help + ", e.g. tcp://host:8786"
    )
    p.add_argument(
        "--scheduler-timeout",
        type=positive_float,
        default=10.0,
        metavar="SECONDS",
        help="give up connecting to --scheduler after this long (default 10)",
    )


# ------------------------------------------------- what the options become
SOLVE_OPTIONS = (
    ("seed", "seed"),
    ("preset", "preset"),
    ("tolerance", "tolerance"),
    ("orientation_tolerance", "orientation_tolerance"),
    ("all", "all_solutions"),
    ("max_solutions", "max_solutions"),
    ("distinct", "distinct"),
    ("time_limit", "time_limit"),
)
"""(option, keyword): the parsed options that become solver keywords, and their keywords."""


def solve_keywords(args: argparse.Namespace) -> dict[str, Any]:
    """The solver keywords of the options a subcommand has (``pinik.solve`` and its kin).

    The one place where ``--seed``, ``--preset``, ``--tolerance``,
    ``--orientation-tolerance``, ``--all``, ``--max-solutions``, ``--distinct`` and
    ``--time-limit`` become the keywords of :func:`pinik.solve`,
    :func:`pinik.solve_many`, :func:`pinik.track`, :func:`pinik.viz.search_trace`,
    :func:`pinik.compare_designs` and :func:`pinik.place_base`. A subcommand without
    one of the options leaves its keyword out (the callee's default holds).
    """
    return {
        keyword: getattr(args, option) for option, keyword in SOLVE_OPTIONS if hasattr(args, option)
    }


def world(args: argparse.Namespace):
    """The world of ``--world``, or None."""
    if args.world is None:
        return None
    from pinik.collision.world import World

    return World.from_file(args.world)


def collision_keywords(args: argparse.Namespace) -> dict[str, Any]:
    """The keywords of ``solve``/``track`` that --world, --self-collision and --clearance give."""
    return {
        "world": world(args),
        "self_collision": args.self_collision,
        "clearance": args.clearance,
    }


@contextlib.contextmanager
def scheduler(args: argparse.Namespace):
    """A ``dask.distributed.Client`` of ``--scheduler`` (closed at the end), or None without one.

    The address is tried first with a connection of its own, so that a wrong
    address fails within ``--scheduler-timeout`` with one clear error.

    Raises:
        MissingDependencyError: dask.distributed is not installed.
        InvalidArgumentError: no scheduler answers at the address.
    """
    if args.scheduler is None:
        yield None
        return
    from pinik.core.errors import MissingDependencyError

    try:
        from distributed import Client
    except ImportError:
        raise MissingDependencyError(
            "--scheduler needs dask.distributed: pip install 'pinik[dask]'"
        ) from None
    _probe_scheduler(args.scheduler, args.scheduler_timeout)
    with Client(args.scheduler, timeout=args.scheduler_timeout) as client:
        yield client


def _probe_scheduler(address: str, timeout: float) -> None:
    """Connect to the scheduler at ``address`` once, within ``timeout`` [s].

    Raises:
        InvalidArgumentError: refused, timed out, not an address, not a scheduler.
    """
    import asyncio

    from distributed.comm import connect

    from pinik.core.errors import InvalidArgumentError

    async def probe() -> None:
        comm = await connect(address, timeout=timeout)
        await comm.close()

    try:
        asyncio.run(probe())
    except Exception as exc:  # refused, timed out, not an address, not a scheduler
        raise InvalidArgumentError(
            f"cannot connect to the Dask scheduler at {address!r} "
            f"({type(exc).__name__}: {exc}); check --scheduler (e.g. tcp://host:8786) "
            "and that the scheduler runs"
        ) from None
