"""``pinik warmup``: the kernels of the common calls compiled now and kept in the cache."""

from __future__ import annotations

import argparse
import sys
import time

from pinik.cli.args import add_json_argument
from pinik.cli.report import print_json


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik warmup``."""
    p = sub.add_parser(
        "warmup",
        help="compile the kernels of the common calls now (an editable install, a container image)",
    )
    add_json_argument(p)
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik warmup``: each common kind of call once, so its kernels are compiled and kept."""
    from pinik.apps.warmup import warm_up
    from pinik.kernels import jit

    began = time.perf_counter()
    spent = warm_up(None if args.json else lambda line: print(line, file=sys.stderr))
    elapsed = time.perf_counter() - began
    if args.json:
        print_json({"compile_time": spent, "time": elapsed, "cache": str(jit.cache_dir())})
    else:
        print(
            f"kernels ready in {jit.cache_dir()}: {spent:.1f} s compiling, {elapsed:.1f} s in all"
        )
    return 0
