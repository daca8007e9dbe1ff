"""Render the demo page in headless Chromium and save a screenshot (docs/demo.png for the README).

Usage:
    python scripts/screenshot.py                   # runs the demo, writes out/demo.html and docs/demo.png
    python scripts/screenshot.py --page out/demo.html --out docs/demo.png --size 1200 800
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
]


def screenshot(page: Path, out: Path, size=(1200, 800), wait_ms: int = 6000) -> Path:
    """Screenshot of ``page`` by Debian's Chromium (software WebGL), written to ``out``."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        raise SystemExit("Chromium is not installed (apt-get install chromium)")
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                browser,
                *FLAGS,
                f"--user-data-dir={profile}",
                f"--window-size={size[0]},{size[1]}",
                f"--virtual-time-budget={wait_ms}",
                f"--screenshot={out.resolve()}",
                page.resolve().as_uri(),
            ],
            check=True,
            capture_output=True,
            timeout=300,
        )
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--page", type=Path, help="an exported page (default: run the demo first)")
    parser.add_argument("--out", type=Path, default=Path("docs/demo.png"))
    parser.add_argument("--size", nargs=2, type=int, default=(1200, 800))
    args = parser.parse_args(argv)
    page = args.page
    if page is None:
        from pinik.demo import run_demo

        page = Path("out/demo.html")
        run_demo(export=page)
    print(f"wrote {screenshot(page, args.out, tuple(args.size))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
