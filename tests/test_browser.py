"""The exported demo page, rendered by a real headless browser (Debian's Chromium)."""

import numpy as np
from page_check import needs_browser
from PIL import Image

from pinik.apps.demo import run_demo
from pinik.viz import chromium, render_png


@needs_browser
def test_demo_page_shows_the_robot(tmp_path, capsys):
    assert chromium() is not None, "PINIK_REQUIRE_BROWSER is set but Chromium is missing"
    page = tmp_path / "demo.html"
    assert run_demo(export=page, tasks=1) == 0
    capsys.readouterr()
    assert page.stat().st_size < 5e6
    shot = render_png(page, tmp_path / "shot.png", size=(1000, 700))
    pixels = np.asarray(Image.open(shot).convert("RGB")).reshape(-1, 3).astype(int)
    # a drawn scene, not a blank canvas
    assert len(np.unique(pixels // 8, axis=0)) > 200
    # the arm's orange links, the table, and the data set's trajectories: red lifted, green
    # pushed (the hand sits behind the arm's last link in this view; ghosts of other arm
    # solutions are drawn only where the task has several collision-free ones)
    orange = (pixels[:, 0] > 200) & (pixels[:, 1] > 70) & (pixels[:, 1] < 150) & (pixels[:, 2] < 80)
    table = (
        (np.abs(pixels[:, 0] - 200) < 30)
        & (np.abs(pixels[:, 1] - 180) < 30)
        & (np.abs(pixels[:, 2] - 154) < 35)
    )
    red = (pixels[:, 0] > 180) & (pixels[:, 1] < 80) & (pixels[:, 2] < 80)
    green = (pixels[:, 1] > 120) & (pixels[:, 0] < 100) & (pixels[:, 2] < 100)
    assert orange.sum() > 1500, orange.sum()
    assert table.sum() > 20000, table.sum()
    assert red.sum() > 100, red.sum()
    assert green.sum() > 100, green.sum()
    text = page.read_text()
    assert "1 of 1 transport tasks done" in text
