"""``pinik solve``: one target (or a target set), one, several or all solutions."""

from __future__ import annotations

import argparse
import math
import os
import time
from typing import Any

from pinik.cli.args import (
    add_collision_arguments,
    add_robot_arguments,
    add_solver_arguments,
    add_target_set_arguments,
    add_view_arguments,
    add_xyz,
    collision_keywords,
    count,
    finite_float,
    positive_float,
    solve_keywords,
)
from pinik.cli.report import millimetres, print_json, show_view, view_page
from pinik.core.tables import format_table


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik solve``."""
    p = sub.add_parser("solve", help="solve one target: one, several or all solutions")
    add_robot_arguments(p)
    add_xyz(p, "--position", "target position [m] (or --targets FILE)")
    add_target_set_arguments(p)
    group = p.add_mutually_exclusive_group()
    add_xyz(
        group,
        "--rpy",
        "target orientation as roll, pitch, yaw [rad] (full 6D pose)",
        names=("R", "P", "Y"),
    )
    group.add_argument(
        "--quat",
        nargs=4,
        type=finite_float,
        metavar=("X", "Y", "Z", "W"),
        help="target orientation as a quaternion x, y, z, w (normalised; full 6D pose)",
    )
    group.add_argument(
        "--upright",
        action="store_true",
        help="keep the tip's z axis vertical; rotation about it is free",
    )
    p.add_argument("--all", action="store_true", help="find all distinct solutions")
    p.add_argument("--max-solutions", type=count(1), help="stop after this many distinct solutions")
    p.add_argument(
        "--distinct", type=positive_float, help="minimal joint distance between solutions [rad]"
    )
    add_collision_arguments(p)
    add_solver_arguments(p)
    add_view_arguments(p, plots=True)
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik solve``: one target (or a target set), one/several/all solutions."""
    from pinik import load_robot, solve

    several = _check_target_options(args)
    page = view_page(args)
    plot = _search_plot(args)
    target = _target(args, several)
    robot = load_robot(args.robot, tip=args.tip, base=args.base, tips=args.tips)
    collisions = collision_keywords(args)
    start = time.perf_counter()
    result = solve(robot, target, **solve_keywords(args), **collisions)
    elapsed = time.perf_counter() - start
    if args.json:
        print_json(_payload(args, robot, result, elapsed, several))
    elif several:
        _print_set_tables(robot, result, elapsed)
    else:
        print(_result_table(robot, result, elapsed, collisions=result.best.clearance is not None))
    if page is not None or plot is not None or args.open:
        _solve_view(args, robot, target, result, collisions["world"], page, plot)
    return 0


def _check_target_options(args: argparse.Namespace) -> bool:
    """The target options checked to fit together; True for a target set (``--targets``).

    Raises:
        InvalidArgumentError: ``--tips`` without ``--targets``, ``--targets`` with a
            single target's options, or no target at all.
    """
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
    return several


def _search_plot(args: argparse.Namespace):
    """The search plot ``--plots DIR`` asks for, checked writable before any work (or None)."""
    if args.plots is None:
        return None
    from pinik.core.output import writable_path

    return writable_path(os.path.join(args.plots, "search.png"), "plot")


def _target(args: argparse.Namespace, several: bool) -> Any:
    """The target of ``--targets``, or of ``--position`` with ``--rpy``/``--quat``/``--upright``."""
    from pinik import Target

    if several:
        from pinik.ik.targetset import read_target_set

        return read_target_set(args.targets)
    if _oriented(args):
        return Target.pose(args.position, _rotation(args))
    if args.upright:
        return Target.upright(args.position)
    return Target.position(args.position)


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


def _payload(args: argparse.Namespace, robot, result, elapsed: float, several: bool) -> dict:
    """What ``pinik solve --json`` prints: the robot, its tip(s), joints, world and the answer."""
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
    return payload


def _compiling(result) -> str:
    """What part of a solve's time went into compiling kernels, for its line ("" when none)."""
    seconds = result.stats.compile_time
    return f" ({seconds:.1f} s of it compiling kernels, once)" if seconds > 0.0 else ""


def _result_table(robot, result, elapsed: float, collisions: bool = False) -> str:
    """The lines of a solve's answer: the robot, reached or not, and a table of solutions."""
    joints = list(robot.joint_names)
    lines = [
        f"robot {robot.name}: tip {robot.tip!r}, {robot.dof} joints "
        f"({', '.join(f'q{i}={n}' for i, n in enumerate(joints))})",
        _outcome_line(result, elapsed, collisions),
    ]
    shown = result.solutions if result.reached else (result.best,)
    if collisions:
        lines.append(f"status: {result.status}")
    lines.append(_solutions_table(robot, shown, collisions))
    return "\n".join(lines)


def _outcome_line(result, elapsed: float, collisions: bool) -> str:
    """The line that says how many solutions were found, or how close the best one came."""
    free = "collision-free " if collisions else ""
    if result.reached:
        return (
            f"reached: {len(result.solutions)} distinct {free}solution(s) in {elapsed * 1e3:.1f} ms"
            + _compiling(result)
        )
    why = (
        "the target is reached only in collision; the best configuration kept is"
        if result.status == "only_in_collision"
        else f"no {free}configuration within tolerance; closest is"
    )
    return (
        f"NOT reached: {why} {result.best.position_error * 1e3:.3f} mm / "
        f"{result.best.orientation_error:.4f} rad away ({elapsed * 1e3:.1f} ms)"
        + _compiling(result)
    )


def _solutions_table(robot, shown, collisions: bool) -> str:
    """The table of the configurations ``shown``: joint values, errors (and clearance)."""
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
            + ([millimetres(s.clearance)] if collisions else [])
        )
    return format_table(headers, rows)


def _print_set_tables(robot, result, elapsed: float) -> None:
    """The tables of a target set's answer: the joints, then every term's errors."""
    print(_result_table(robot, result, elapsed))
    rows = [
        [
            e.name,
            millimetres(e.position_error),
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

    keywords = solve_keywords(args)
    del keywords["time_limit"]  # the trace records the whole search, without a budget
    trace = search_trace(robot, target, world=world, **keywords)
    if plot is not None:
        plot_search(trace, plot)
        if not args.json:
            print(f"wrote {plot}")
    if page is not None or args.open:
        scene = Scene(f"pinik solve: {robot.name}", live=args.open)
        show_solutions(robot, result, world=world, scene=scene, trace=trace)
        show_view(args, scene, page)
