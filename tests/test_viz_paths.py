"""show_path: the animated path, its tunnel and the paper's plots, in the page and as PNG files."""

from __future__ import annotations

import numpy as np
import pytest
from page_check import changed_pixels, commands, needs_browser, offline

import pinik
from pinik.apps.datasets import load_dataset
from pinik.cli.main import main
from pinik.core.errors import InvalidArgumentError
from pinik.viz import joint_bands, path_figures, show_path
from pinik.viz.paths import PAGE_LIMIT


@pytest.fixture(scope="module")
def tracked():
    robot = pinik.load_robot("paper_arm")
    data = load_dataset("I")
    points = data.in_base_frame(data.trajectory(0).points)[:7]
    targets = [pinik.Target.upright(p, axis=(0, 0, -1)) for p in points]
    path = pinik.track(robot, targets, seed=0, k_best=2)
    return robot, targets, path


@pytest.fixture(scope="module")
def page(tracked, tmp_path_factory):
    robot, targets, path = tracked
    out = tmp_path_factory.mktemp("path") / "path.html"
    show_path(robot, path, targets=targets).export_html(out)
    return out


def test_the_animation_has_one_key_frame_per_point(tracked, page):
    _, _, path = tracked
    anim = next(c for c in commands(page.read_text()) if c["type"] == "set_animation")
    robot_tracks = [a for a in anim["animations"] if a["path"].startswith("/meshcat/robot/")]
    assert robot_tracks
    for a in robot_tracks:
        for track in a["clip"]["tracks"]:
            assert len(track["keys"]) == len(path.q)


def test_the_joint_bands_are_the_tunnel(tracked):
    robot, targets, path = tracked
    bands = joint_bands(robot, path)
    assert np.allclose(bands.half_widths, path.box_sizes)
    theta = robot.theta_from_q(path.q)
    assert np.allclose(bands.theta, theta)
    # each point's band is the box around the previous configuration (Eq. 4), and holds the point
    assert np.allclose(0.5 * (bands.lower + bands.upper)[1:], theta[:-1])
    assert np.all((bands.lower[1:] <= theta[1:] + 1e-12) & (theta[1:] <= bands.upper[1:] + 1e-12))
    # the plotted data: θ as the line, the band edges in the shaded polygon
    fig = path_figures(robot, path, targets=targets)["tunnel"]
    for j, ax in enumerate(fig.axes[: robot.dof]):
        assert np.allclose(ax.lines[0].get_ydata(), theta[:, j])
        ys = ax.collections[0].get_paths()[0].vertices[:, 1]
        for edge in (*bands.lower[:, j], *bands.upper[:, j]):
            assert np.isclose(ys, edge).any()


def test_the_speed_tilt_and_residual_plots_hold_the_path(tracked):
    robot, targets, path = tracked
    figs = path_figures(robot, path, targets=targets, others=())
    assert set(figs) == {"tunnel", "speeds", "tilt", "residuals"}  # upright targets: the tilt
    speeds = figs["speeds"].axes[0].lines
    for j in range(robot.dof):
        assert np.allclose(speeds[j].get_ydata(), np.abs(path.joint_steps[:, j]))
    assert np.allclose(figs["tilt"].axes[0].lines[-1].get_ydata(), path.orientation_errors)
    assert np.allclose(figs["residuals"].axes[0].lines[-1].get_ydata(), path.position_errors * 1e3)
    # a lighter other path is drawn under the chosen one
    figs = path_figures(robot, path, targets=targets, others=[path])
    assert len(figs["residuals"].axes[0].lines) == 2
    # by default, the other runs the tunnel went the whole way with (the paper's Fig. 7, 8)
    assert path.others and all(len(o.q) == len(path.q) for o in path.others)
    figs = path_figures(robot, path, targets=targets)
    drawn = figs["residuals"].axes[0].lines
    assert len(drawn) == 1 + len(path.others)
    for line, other in zip(drawn, path.others):
        assert np.allclose(line.get_ydata(), other.position_errors * 1e3)
    # position targets: the orientation plot instead of the tilt
    assert "orientation" in path_figures(robot, path)


def test_the_page_draws_the_path_and_stays_offline_and_small(tracked, page):
    _, targets, path = tracked
    text = page.read_text()
    assert page.stat().st_size < PAGE_LIMIT
    assert offline(text)
    paths = [c["path"] for c in commands(text) if c["type"] == "set_object"]
    n = len(path.q)
    assert "/meshcat/trajectory" in paths
    assert sum(p.startswith("/meshcat/trajectory_points/") for p in paths) == n
    assert sum(p.startswith("/meshcat/targets/") for p in paths) == n
    assert sum(p.startswith("/meshcat/tunnel/") for p in paths) == n - 1
    plots = text[text.rindex('<div class="pinik-images"') :]
    assert plots.count('src="data:image/png;base64,') == 4  # the four plots beside the scene


def test_bad_input_says_what_to_fix(tracked):
    robot, targets, path = tracked
    with pytest.raises(InvalidArgumentError, match="PathResult"):
        show_path(robot, "path")
    with pytest.raises(InvalidArgumentError, match="targets"):
        show_path(robot, path, targets=targets[:-1])
    with pytest.raises(InvalidArgumentError, match="tracked with"):
        show_path(pinik.load_robot("panda"), path)


@needs_browser
def test_the_page_renders_more_than_an_empty_scene(page, tmp_path):
    differ = changed_pixels(page, tmp_path)
    assert differ[:, 400:].sum() > 5000, differ[:, 400:].sum()  # the robot and its path
    assert differ[:, :330].sum() > 20000, differ[:, :330].sum()  # the plots' panel


def test_the_cli_writes_the_page_and_the_plots(tmp_path, capsys):
    page, plots = tmp_path / "track.html", tmp_path / "plots"
    code = main(
        [
            "track",
            "paper_arm",
            "--dataset",
            "I",
            "--k-best",
            "2",
            "--html",
            str(page),
            "--plots",
            str(plots),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert page.stat().st_size < PAGE_LIMIT and offline(page.read_text())
    names = {"tunnel.png", "speeds.png", "tilt.png", "residuals.png"}
    assert {p.name for p in plots.iterdir()} == names
    for name in names:
        assert (plots / name).read_bytes().startswith(b"\x89PNG")
        assert f"wrote {plots / name}" in out
    assert f"wrote {page}" in out


@pytest.fixture(scope="module")
def laddered():
    """A UR5 path the ladder makes, with a jump it cannot avoid (two circles far apart)."""
    import pinocchio as pin

    robot = pinik.load_robot("ur5")
    down = pin.rpy.rpyToMatrix(np.pi, 0.0, 0.0)
    a = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    first = [(0.4 + 0.05 * np.cos(t), 0.05 * np.sin(t), 0.3) for t in a]
    second = [(-0.3 + 0.05 * np.cos(t), 0.3 + 0.05 * np.sin(t), 0.4) for t in a]
    targets = [pinik.Target.pose(p, down) for p in first + second]
    path = pinik.track(robot, targets, ladder="always", seed=0)
    return robot, targets, path


def test_a_ladder_paths_plot_shows_every_rung_and_the_break(laddered):
    """Instead of the tunnel's bands (it has none), the ladder plot: every rung of every
    point (each one reaching its point's pose, by plain Pinocchio FK), the path through
    them, and the break where the path must jump."""
    import pinocchio as pin

    robot, targets, path = laddered
    assert path.method == "ladder" and [b.index for b in path.breaks] == [12]
    assert [len(q) for q in path.ladder] == path.rungs.tolist()
    for q_rungs, t in zip(path.ladder, targets):
        for q in q_rungs:
            M = robot.fk(q)
            assert (
                np.linalg.norm(pin.log6(M.actInv(pin.SE3(t.rotation_goal, t.position_goal))).vector)
                < 1e-4
            )
    figs = path_figures(robot, path, targets=targets)
    assert "ladder" in figs and "tunnel" not in figs
    theta = robot.theta_from_q(path.q)
    for j, ax in enumerate(figs["ladder"].axes[: robot.dof]):
        dots = ax.collections[0].get_offsets()
        assert len(dots) == sum(path.rungs)
        assert np.allclose(ax.lines[-1].get_ydata(), theta[:, j])  # the path, drawn last
        assert any(np.allclose(line.get_xdata(), 12) for line in ax.lines[:-1])  # the break
    with pytest.raises(InvalidArgumentError, match="no ladder"):
        from pinik.viz.pathplot import ladder_rungs

        ladder_rungs(robot, pinik.track(robot, targets[:3], ladder="never", seed=0))


def test_a_ladder_paths_page_marks_its_breaks_and_draws_no_tunnel(laddered, tmp_path):
    robot, targets, path = laddered
    out = tmp_path / "ladder.html"
    show_path(robot, path, targets=targets).export_html(out)
    text = out.read_text()
    paths = [c["path"] for c in commands(text) if c["type"] == "set_object"]
    assert not any(p.startswith("/meshcat/tunnel/") for p in paths)
    assert [p for p in paths if p.startswith("/meshcat/breaks/")] == ["/meshcat/breaks/12"]
    assert offline(text) and out.stat().st_size < PAGE_LIMIT
