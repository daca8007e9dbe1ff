"""What every subcommand of ``pinik`` prints: one-line errors, JSON, distances and pages.

Errors a user can fix print one line on stderr, starting with :data:`ERROR_PREFIX`,
and exit with :data:`EXIT_USAGE`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

EXIT_USAGE = 2
"""The exit status of a user error (bad arguments, unknown robot, missing file)."""

EXIT_COLLISION = 1
"""The exit status of ``pinik check`` when the configuration is in collision."""

EXIT_INTERRUPTED = 130
"""The exit status after Ctrl-C."""

ERROR_PREFIX = "pinik: error: "
"""What starts the one line on standard error of every user error, in every subcommand."""


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (status 2) like the rest of the command."""

    def error(self, message: str) -> None:  # type: ignore[override]
        """Print ``pinik: error: message`` on one line and exit with status 2."""
        self.exit(EXIT_USAGE, f"{ERROR_PREFIX}{message}\n")


def print_json(payload) -> None:
    """``payload`` as indented JSON on standard output (numpy numbers as floats)."""
    json.dump(payload, sys.stdout, indent=2, default=float)
    sys.stdout.write("\n")


def millimetres(distance: float | None) -> str:
    """A distance [m] as millimetres for a table ("-" when none, "inf" when nothing is near)."""
    if distance is None:
        return "-"
    return "inf" if math.isinf(distance) else f"{distance * 1e3:.3f}"


def view_page(args: argparse.Namespace):
    """The page ``--html`` asks for, checked writable before any work (None without it)."""
    from pinik.core.output import writable_path

    return None if getattr(args, "html", None) is None else writable_path(args.html, "page")


def show_view(args: argparse.Namespace, scene, page) -> None:
    """Write ``scene`` to ``page`` (if any) and serve it live with ``--open``."""
    if page is not None:
        scene.export_html(page)
        if not getattr(args, "json", False):
            print(f"wrote {page}")
    if getattr(args, "open", False):
        scene.serve(out=sys.stderr if getattr(args, "json", False) else None)


def plots_folder(args: argparse.Namespace) -> None:
    """Make the folder of ``--plots DIR`` (if given) before any work, so a bad one fails first."""
    if args.plots is not None:
        from pinik.viz.pathplot import write_pngs

        write_pngs({}, args.plots)


def print_written(files) -> None:
    """One ``wrote FILE`` line per file written."""
    for f in files:
        print(f"wrote {f}")
