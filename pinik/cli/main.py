"""The ``pinik`` command: the parser assembled from the subcommands, and :func:`main`.

Each subcommand is one module of ``pinik.cli`` with ``add_parser(sub)`` (its
options) and ``run(args)`` (its work, returning the exit status); a new
subcommand is one module and one line in :data:`COMMANDS`.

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
import os
import sys
from collections.abc import Sequence

from pinik._version import __version__
from pinik.cli import (
    batch,
    bench,
    check,
    demo,
    design,
    grasp,
    info,
    place,
    reach,
    solve,
    track,
    warmup,
)
from pinik.cli.inputs import check_input_files
from pinik.cli.report import ERROR_PREFIX, EXIT_INTERRUPTED, EXIT_USAGE, Parser

COMMANDS = (solve, track, batch, grasp, reach, design, place, check, bench, info, demo, warmup)
"""The subcommands, in the order ``pinik --help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``pinik`` command, one sub-parser per subcommand."""
    parser = Parser(
        prog="pinik",
        description="Global inverse kinematics for any serial chain from a URDF (on Pinocchio).",
    )
    parser.add_argument("--version", action="version", version=f"pinik {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    for command in COMMANDS:
        command.add_parser(sub).set_defaults(func=command.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``pinik`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from pinik.core.errors import PinikError

    try:
        check_input_files(args)
        return int(args.func(args) or 0)
    except PinikError as exc:
        print(f"{ERROR_PREFIX}{exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("pinik: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader went away (e.g. `| head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
