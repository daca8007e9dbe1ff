"""The exported demo page, rendered by a real headless browser (Debian's Chromium)."""

import os
import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image

from pinik.demo import run_demo

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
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

needs_browser = pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("PINIK_REQUIRE_BROWSER"),
    reason="Chromium is not installed (.ci/run installs it; set PINIK_REQUIRE_BROWSER=1 to require it)",
)


def screenshot(page, out, tmp_path, size=(1000, 700)):
    assert CHROMIUM is not None, "PINIK_REQUIRE_BROWSER is set but Chromium is missing"
    cmd = [
        CHROMIUM,
        *FLAGS,
        f"--user-data-dir={tmp_path / 'profile'}",
        f"--window-size={size[0]},{size[1]}",
        "--virtual-time-budget=6000",
        f"--screenshot={out}",
        page.resolve().as_uri(),
    ]
    subprocess.run(cmd, check=True, capture_output=True, timeout=180)
    return np.asarray(Image.open(out).convert("RGB"))


@needs_browser
def test_demo_page_shows_the_robot(tmp_path, capsys):
    page = tmp_path / "demo.html"
    assert run_demo(export=page, tasks=1) == 0
    capsys.readouterr()
    assert page.stat().st_size < 5e6
    img = screenshot(page, tmp_path / "shot.png", tmp_path)
    pixels = img.reshape(-1, 3).astype(int)
    # a drawn scene, not a blank canvas
    assert len(np.unique(pixels // 8, axis=0)) > 200
    # the arm's orange links, the hand's magenta fingers and the table are on screen
    orange = (pixels[:, 0] > 200) & (pixels[:, 1] > 70) & (pixels[:, 1] < 150) & (pixels[:, 2] < 80)
    magenta = (pixels[:, 0] > 150) & (pixels[:, 1] < 90) & (pixels[:, 2] > 120)
    table = (
        (np.abs(pixels[:, 0] - 200) < 30)
        & (np.abs(pixels[:, 1] - 180) < 30)
        & (np.abs(pixels[:, 2] - 154) < 35)
    )
    assert orange.sum() > 1500, orange.sum()
    assert magenta.sum() > 100, magenta.sum()
    assert table.sum() > 20000, table.sum()
