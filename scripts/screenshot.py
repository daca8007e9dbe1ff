"""Render the demo page in headless Chromium and save a screenshot (docs/demo.png for the README).

Usage:
    python scripts/screenshot.py       # runs the demo, writes out/demo.html and docs/demo.png
    python scripts/screenshot.py --page out/demo.html --out docs/demo.png --size 1200 800
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pinik.viz import render_png


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--page", type=Path, help="an exported page (default: run the demo first)")
    parser.add_argument("--out", type=Path, default=Path("docs/demo.png"))
    parser.add_argument("--size", nargs=2, type=int, default=(1200, 800))
    args = parser.parse_args(argv)
    page = args.page
    if page is None:
        from pinik.apps.demo import run_demo

        page = Path("out/demo.html")
        run_demo(export=page)
    print(f"wrote {render_png(page, args.out, tuple(args.size))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
