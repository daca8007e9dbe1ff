"""Benchmark the pages pinik writes: their size, what the bytes are, how long Chromium takes.

Three pages are written (into ``--out``, default ``out/bench_pages``):

* ``panda_path``: a 50-point Panda path (hand pointing down, along a line above a
  table, past a box obstacle) tracked with the world
  (``pinik.track(panda, targets, world=world)``), drawn by ``pinik.viz.show_path``;
* ``ur5_solutions``: a UR5 pose target solved with ``all_solutions=True``, drawn by
  ``pinik.viz.show_solutions`` (every solution a ghost);
* ``demo``: ``pinik demo --export PAGE`` (every task of data set I).

For each page the size [MB] is split into meshcat's viewer (the inline
JavaScript), geometry (``set_object`` commands), animation (``set_animation``),
the other commands (transforms, properties) and images (the plots beside the
scene), and the geometry objects drawn are counted (a mesh shared by many
objects counts once).

The draw time is the wall-clock time of one headless Chromium (Debian's, software
WebGL, the flags of :data:`pinik.viz.CHROMIUM_FLAGS`) that loads the page and
takes a screenshot once ``--virtual-time-budget`` (default 6000 ms of page time:
the viewer drawing and playing the animation) has run out; the process's start
and the empty viewer take some seconds of it (the empty page's time is reported
as ``empty``). Each page is drawn ``--repeat`` times, one Chromium at a time,
and the median and the range are reported: on a shared machine the times
spread by several times (and two headless Chromiums at once slow each other
down far more). A page whose screenshot has not come after ``--timeout`` is
reported as ``inf``. The screenshots are written beside the pages.

Usage:
    python scripts/bench_pages.py                     # all three pages
    python scripts/bench_pages.py --pages panda_path ur5_solutions --no-browser
    python scripts/bench_pages.py --out out/before --existing   # pages written before
"""

from __future__ import annotations

import argparse
import base64
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import umsgpack

BLOB = re.compile(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"')
IMAGE = re.compile(r"data:image/png;base64,[A-Za-z0-9+/=]+")
SCRIPT = re.compile(r"<script>\n(.*?)</script>", re.S)


def panda_path(page: Path) -> Path:
    """A 50-point Panda path above a table, past a box, tracked and drawn with its world."""
    import pinik
    from pinik.viz import show_path

    panda = pinik.load_robot("panda")
    world = pinik.World()
    world.add_box("table", size=(0.8, 1.2, 0.05), placement=(0.6, 0.0, 0.175))
    world.add_box("box", size=(0.1, 0.1, 0.15), placement=(0.7, 0.0, 0.275))
    down = np.diag([1.0, -1.0, -1.0])
    ys = np.linspace(-0.3, 0.3, 50)
    targets = [pinik.Target.pose((0.45, y, 0.45), down) for y in ys]
    path = pinik.track(panda, targets, world=world, seed=0)
    show_path(panda, path, targets=targets, world=world).export_html(page)
    return page


def ur5_solutions(page: Path) -> Path:
    """Every solution of a UR5 pose target, the others as ghosts."""
    import pinik
    from pinik.viz import show_solutions

    ur5 = pinik.load_robot("ur5")
    down = np.diag([1.0, -1.0, -1.0])
    result = pinik.solve(ur5, pinik.Target.pose((0.4, 0.2, 0.3), down), all_solutions=True, seed=0)
    show_solutions(ur5, result).export_html(page)
    return page


def demo(page: Path) -> Path:
    """``pinik demo --export PAGE``."""
    command = "import sys; from pinik.cli.main import main; sys.exit(main(sys.argv[1:]))"
    subprocess.run(
        [sys.executable, "-c", command, "demo", "--export", str(page)],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return page


PAGES = {"panda_path": panda_path, "ur5_solutions": ur5_solutions, "demo": demo}


def _geometries(cmd: dict) -> list[str]:
    return [geo["uuid"] for geo in cmd["object"].get("geometries", [])]


def breakdown(text: str) -> dict[str, float]:
    """Bytes [MB] of the page's parts, and the geometry objects it holds."""
    viewer = sum(len(s) for s in SCRIPT.findall(text)[:1])
    images = sum(len(m) for m in IMAGE.findall(text))
    parts = {"geometry": 0, "animation": 0, "other": 0}
    uuids: set[str] = set()
    objects = 0
    for blob in BLOB.findall(text):
        cmd = umsgpack.unpackb(base64.b64decode(blob))
        kind = {"set_object": "geometry", "set_animation": "animation"}.get(cmd["type"], "other")
        parts[kind] += len(blob)
        if cmd["type"] == "set_object":
            objects += 1
            uuids.update(_geometries(cmd))
    out = {"size": len(text) / 1e6, "viewer": viewer / 1e6, "images": images / 1e6}
    out.update({k: v / 1e6 for k, v in parts.items()})
    out["set_object"] = objects
    out["geometries"] = len(uuids)
    return out


def draw_time(page: Path, budget_ms: int, timeout: float, size=(1200, 800)) -> float:
    """Wall-clock seconds headless Chromium takes to load ``page`` and screenshot it.

    ``inf`` when it has not written the screenshot after ``timeout`` [s].
    """
    from pinik.viz import CHROMIUM_FLAGS, chromium

    browser = chromium()
    if browser is None:
        return float("nan")
    shot = page.with_suffix(".png")
    with tempfile.TemporaryDirectory() as profile:
        began = time.perf_counter()
        try:
            subprocess.run(
                [
                    browser,
                    *CHROMIUM_FLAGS,
                    f"--user-data-dir={profile}",
                    f"--window-size={size[0]},{size[1]}",
                    f"--virtual-time-budget={budget_ms}",
                    f"--screenshot={shot.resolve()}",
                    page.resolve().as_uri(),
                ],
                check=True,
                capture_output=True,
                timeout=timeout,
            )
        except subprocess.TimeoutExpired:
            return float("inf")
        return time.perf_counter() - began


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pages", nargs="+", choices=list(PAGES), default=list(PAGES))
    parser.add_argument("--out", type=Path, default=Path("out/bench_pages"))
    parser.add_argument("--budget", type=int, default=6000, help="virtual time budget [ms]")
    parser.add_argument("--timeout", type=float, default=600, help="give up drawing after [s]")
    parser.add_argument("--repeat", type=int, default=3, help="draws of each page")
    parser.add_argument("--no-browser", action="store_true", help="sizes only")
    parser.add_argument(
        "--existing", action="store_true", help="measure the pages in --out instead of writing them"
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    from pinik.viz import Scene

    rows = []

    def draw(page: Path) -> list[float]:
        if args.no_browser:
            return [float("nan")]
        return [draw_time(page, args.budget, args.timeout) for _ in range(args.repeat)]

    if not args.no_browser:
        empty = Scene().export_html(args.out / "empty.html")
        rows.append(("empty", breakdown(empty.read_text()), draw(empty)))
    for name in args.pages:
        page = args.out / f"{name}.html"
        if not args.existing:
            PAGES[name](page)
        rows.append((name, breakdown(page.read_text()), draw(page)))
    keys = ["size", "viewer", "geometry", "animation", "other", "images"]
    head = " | ".join(f"{k} [MB]" for k in keys)
    print(f"| page | {head} | set_object | geometries | draw [s], median (min–max) |")
    print("|" + " --- |" * (len(keys) + 4))
    for name, parts, seconds in rows:
        cells = " | ".join(f"{parts[k]:.2f}" for k in keys)
        drawn = f"{np.median(seconds):.1f} ({min(seconds):.1f}–{max(seconds):.1f})"
        print(f"| {name} | {cells} | {parts['set_object']} | {parts['geometries']} | {drawn} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
