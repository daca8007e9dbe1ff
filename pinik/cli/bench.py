"""``pinik bench``: one of the benchmark scripts of a source checkout, run with its arguments."""

from __future__ import annotations

import argparse
import contextlib
import sys
from typing import NoReturn

from pinik.cli.report import ERROR_PREFIX, EXIT_USAGE

BENCHMARKS = ("ik", "paths", "hands", "batch", "collision")
"""The benchmarks ``pinik bench`` runs: ``scripts/bench_<name>.py``."""


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik bench``."""
    p = sub.add_parser("bench", help="run a benchmark script (ik, paths, hands, batch, collision)")
    p.add_argument("which", choices=BENCHMARKS, help="which benchmark")
    p.add_argument(
        "args", nargs=argparse.REMAINDER, help="arguments passed to the script (see its --help)"
    )
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik bench``: run one of the benchmark scripts of a source checkout with its arguments.

    The scripts are not part of the installed package; they are looked for in
    ``scripts/`` of the current folder and of the checkout the package runs from.
    """
    import runpy

    script = _script(f"bench_{args.which}.py", args.args)
    # as `python scripts/bench_x.py` would: the script's folder first on the path, so
    # the script imports its neighbours (scripts/peers/)
    sys.path.insert(0, str(script.parent))
    try:
        namespace = runpy.run_path(str(script), run_name="pinik_bench")
        with _one_line_errors():
            return int(namespace["main"](list(args.args)) or 0)
    finally:
        sys.path.remove(str(script.parent))


def _script(name: str, arguments: list[str]):
    """The benchmark script ``name``: in ``scripts/`` here, or of the checkout of the package.

    Raises:
        MissingDependencyError: no such script (an installed package has none).
    """
    from pathlib import Path

    from pinik.core.errors import MissingDependencyError

    places = [Path.cwd() / "scripts", Path(__file__).resolve().parents[2] / "scripts"]
    script = next((p / name for p in places if (p / name).is_file()), None)
    if script is None:
        raise MissingDependencyError(
            f"the benchmark scripts are not installed with the package; in a pinik source "
            f"checkout run: python scripts/{name} {' '.join(arguments)}".rstrip()
        )
    return script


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
