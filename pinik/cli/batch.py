"""``pinik batch``: a file of targets solved on every core (resumable) and written as arrays."""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

from pinik.cli.args import (
    add_robot_arguments,
    add_solution_count_arguments,
    add_solver_arguments,
    add_xyz,
    count,
    solve_keywords,
)
from pinik.cli.inputs import checked_poses, load_array
from pinik.cli.report import EXIT_INTERRUPTED, print_json

SOURCES = ("poses", "positions", "upright")
"""The options that name the file of targets, one per kind of target."""


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik batch``."""
    p = sub.add_parser(
        "batch", help="solve a file of targets (every core, resumable) and write arrays"
    )
    add_robot_arguments(p)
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
    add_xyz(p, "--axis", "world direction of the tip's z axis for --upright (default 0 0 1)")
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
    p.add_argument("--workers", type=count(1), help="processes (default: decided from the batch)")
    p.add_argument("--chunk-size", type=count(1), help="targets per chunk (default: automatic)")
    add_solution_count_arguments(p)
    add_solver_arguments(p, time_limit=False, json_help="print a JSON summary")
    p.add_argument("--quiet", action="store_true", help="no progress bar on standard error")
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik batch``: a file of targets solved by :func:`pinik.solve_many`, written as arrays.

    Returns:
        0 when every target was solved (reached or not), 130 when Ctrl-C stopped
        the batch (the targets done so far are written, marked in ``done``).
    """
    from pinik import load_robot, solve_many
    from pinik.core.output import writable_path

    out = writable_path(args.out, "batch file")
    robot = load_robot(args.robot, tip=args.tip, base=args.base)
    targets, kind, source = _targets(args)
    several = args.all or args.max_solutions is not None
    began = time.perf_counter()
    result = solve_many(
        robot,
        targets,
        **solve_keywords(args),
        workers=args.workers,
        chunk_size=args.chunk_size,
        progress=not args.quiet,
        checkpoint=args.checkpoint,
    )
    elapsed = time.perf_counter() - began
    _write_npz(out, _arrays(result, robot, several))
    solved = int(result.done.sum()) - result.resumed  # answers read back would inflate the rate
    rate = solved / elapsed if elapsed > 0 and solved > 0 else None
    if args.json:
        payload = _payload(args, robot, result, kind, source, elapsed, rate, out)
        if several:
            payload["solutions"] = int(result.solution_counts.sum())
        print_json(payload)
    else:
        print(_summary_line(result, elapsed, rate, result.resumed, args.checkpoint, out))
    return EXIT_INTERRUPTED if result.interrupted else 0


def _targets(args: argparse.Namespace):
    """The targets of ``--poses``, ``--positions`` or ``--upright`` as a :class:`~pinik.Targets`.

    Returns:
        The targets, the kind (the option's name) and the file.

    Raises:
        InvalidArgumentError: the file cannot be read or has the wrong shape.
        InvalidTargetError: a row is no target (NaN, not a rotation, a zero axis).
    """
    from pinik.core.errors import InvalidArgumentError, InvalidTargetError
    from pinik.ik.targets import Targets

    kind = next(k for k in SOURCES if getattr(args, k) is not None)
    path = getattr(args, kind)
    flag = f"--{kind} {path}"
    if args.axis is not None and kind != "upright":
        raise InvalidArgumentError("--axis is for --upright targets only")
    data = load_array(path, "targets")
    if kind == "poses":
        data = checked_poses(data, flag)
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


def _arrays(result, robot, several: bool) -> dict[str, Any]:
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


def _payload(args, robot, result, kind, source, elapsed, rate, out) -> dict[str, object]:
    """What ``pinik batch --json`` prints: the counts of the batch, its time and its files."""
    done = int(result.done.sum())
    return {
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
        "resumed": result.resumed,
        "time": elapsed,
        "targets_per_second": rate,
        "out": str(out),
        "summary": result.summary(),
    }


def _summary_line(result, elapsed: float, rate, resumed: int, checkpoint, out) -> str:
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
