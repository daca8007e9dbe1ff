"""Every solution of a target in meshcat, the picture of the search, pinik solve --html."""

import base64
import io
import re

import numpy as np
import pinocchio as pin
import pytest
from page_check import changed_pixels, commands, ghosts, needs_browser, objects, offline
from PIL import Image

import pinik
from pinik.cli.main import main
from pinik.core.stream import Stream
from pinik.ik.local import ChainProblem
from pinik.ik.options import mode_options
from pinik.ik.settings import resolve_settings
from pinik.search.minimize import minimize
from pinik.viz import (
    CONTACT_COLOR,
    Scene,
    chromium,
    plot_search,
    render_png,
    search_trace,
    separating_joints,
    show_solutions,
)

PAGE_LIMIT = 2_000_000  # the paper arm's page with its ghosts and the search picture [bytes]


@pytest.fixture(scope="module")
def arm():
    return pinik.load_robot("paper_arm")


@pytest.fixture(scope="module")
def pose_target(arm):
    q = arm.q_from_theta(arm.lower + 0.37 * (arm.upper - arm.lower))
    M = arm.fk(q)
    return pinik.Target.pose(M.translation, M.rotation)


@pytest.fixture(scope="module")
def solved(arm, pose_target):
    return pinik.solve(arm, pose_target, all_solutions=True, seed=0)


@pytest.fixture(scope="module")
def trace(arm, pose_target):
    return search_trace(arm, pose_target, seed=0)


@pytest.fixture(scope="module")
def page(arm, solved, trace, tmp_path_factory):
    scene = show_solutions(arm, solved, trace=trace)
    return scene.export_html(tmp_path_factory.mktemp("solutions") / "solutions.html")


def test_one_translucent_ghost_per_other_solution(arm, solved, page):
    assert len(solved.solutions) >= 3
    cmds = commands(page.read_text())
    drawn = ghosts(cmds)
    assert set(drawn) == {str(k) for k in range(1, len(solved.solutions))}
    # every visual of every ghost: a translucent material
    for name, meshes in drawn.items():
        assert len(meshes) == arm.geometry("visual").ngeoms
        for m in meshes:
            assert m["material"]["transparent"] is True and m["material"]["opacity"] < 1, name
    # the best, solid
    for c in objects(cmds, "/meshcat/robot/visuals/").values():
        assert all(not m.get("transparent") for m in c["object"]["materials"]), c["path"]
    # the target's point and axes, and the animation stepping through the solutions
    assert {"/meshcat/target/point", "/meshcat/target/x", "/meshcat/target/z"} <= set(
        objects(cmds, "/meshcat/target/")
    )
    anim = next(c for c in cmds if c["type"] == "set_animation")
    assert anim["options"]["play"] is False
    fewer = show_solutions(arm, solved, max_ghosts=1)
    assert set(ghosts(commands(fewer.html()))) == {"1"}


def test_a_coloured_robot_with_dae_meshes_is_translucent():
    ur5 = pinik.load_robot("ur5", tip="tool0")
    scene = Scene()
    scene.add_robot(
        "ghost", ur5.model, ur5.geometry("visual"), color=(0.2, 0.4, 0.8, 0.4), cell=None
    )  # the DAE files, coloured
    scene.add_robot("own", ur5.model, ur5.geometry("visual"), cell=None)
    cmds = commands(scene.html())
    ghost = objects(cmds, "/meshcat/ghost/visuals/")
    assert len(ghost) == ur5.geometry("visual").ngeoms
    for c in ghost.values():
        (m,) = c["object"]["materials"]
        assert m["transparent"] is True and m["opacity"] == pytest.approx(0.4)
        assert m["color"] == (int(0.2 * 255) << 16) + (int(0.4 * 255) << 8) + int(0.8 * 255)
    # without a colour, drawn from the files: the DAE files' own materials
    for c in objects(cmds, "/meshcat/own/visuals/").values():
        assert c["object"]["object"]["type"] == "_meshfile_object"


def test_unreachable_target_shows_the_miss_and_its_length(arm):
    far = pinik.Target.position([3.0, 0.5, 0.4])
    result = pinik.solve(arm, far, seed=0)
    assert not result.reached
    scene = show_solutions(arm, result)
    cmds = commands(scene.html())
    line = objects(cmds, "/meshcat/miss/line")["/meshcat/miss/line"]
    (geometry,) = line["object"]["geometries"]
    ends = np.frombuffer(geometry["data"]["attributes"]["position"]["array"].data, np.float32)
    ends = ends.reshape(2, 3).astype(float)
    assert np.linalg.norm(ends[1] - ends[0]) == pytest.approx(result.best.position_error, rel=1e-6)
    assert np.allclose(ends[1], far.position_goal, atol=1e-6)
    label = objects(cmds, "/meshcat/miss/label")["/meshcat/miss/label"]
    (texture,) = label["object"]["textures"]
    text = f"{result.best.position_error:.3f} m"
    assert texture["type"] == "_text" and texture["text"] == text
    assert text in scene.caption and not ghosts(cmds)


def test_world_obstacles_and_links_in_contact(arm, solved):
    world = pinik.World()
    world.add_sphere("ball", 0.05, arm.fk(solved.best.q).translation)
    scene = show_solutions(arm, solved, world=world)
    cmds = commands(scene.html())
    assert "/meshcat/world/ball" in objects(cmds, "/meshcat/world/")
    reds = {
        c["path"]
        for c in cmds
        if c["type"] == "set_property"
        and c["property"] == "color"
        and c["value"] == list(CONTACT_COLOR)
    }
    links = scene.robots["robot"].links_in_contact(solved.best.q)
    assert links and reds and all(p.startswith("/meshcat/robot/visuals/") for p in reds)


def test_page_is_offline_small_and_carries_the_pictures(page):
    html = page.read_text()
    assert page.stat().st_size < PAGE_LIMIT
    assert offline(html)
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    assert len(images) == 2  # the ghosts' legend and the search
    for data in images:
        assert Image.open(io.BytesIO(base64.b64decode(data))).format == "PNG"


@needs_browser
def test_page_renders_in_chromium(page, tmp_path):
    changed = changed_pixels(page, tmp_path, size=(900, 600))
    assert changed.sum() > 20000, changed.sum()


def _minima_by_fk(robot, target, trace):
    """Tip errors [m, rad] of each traced minimum, by plain Pinocchio forward kinematics."""
    model, data = robot.model, robot.model.createData()
    out = []
    for theta in trace.minima:
        q = robot.q_from_theta(theta)
        pin.forwardKinematics(model, data, q)
        M = robot.base_placement.inverse() * pin.updateFramePlacement(model, data, robot.tip_id)
        rot = np.linalg.norm(pin.log3(M.rotation.T @ target.rotation_goal))
        out.append((np.linalg.norm(M.translation - target.position_goal), rot))
    return np.array(out)


def test_trace_minima_are_the_solutions_of_solve(arm, pose_target, solved, trace):
    assert len(trace.minima) == len(solved.solutions)
    for theta, sol in zip(trace.minima, solved.solutions):
        assert np.allclose(arm.q_from_theta(theta), sol.q, atol=1e-12)
    errors = _minima_by_fk(arm, pose_target, trace)
    assert np.all(errors < 1e-6), errors
    # what the rounds saw: samples, seeds among them, ends, counts
    assert len(trace.samples) == trace.search.samples
    assert len(trace.ends) == trace.search.local_searches
    assert trace.found[-1] == len(trace.search.solutions)
    # stopped by the Bayesian rules: the estimate W had come down to about w
    assert trace.search.stop_reason == "bayes"
    assert trace.found[-1] <= trace.estimate[-1] <= trace.found[-1] + 1
    assert np.all(np.diff(trace.rounds) == 1)


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_a_trace_does_not_change_the_search(arm, pose_target, seed):
    settings = resolve_settings()
    options = mode_options(settings, False)
    problem = ChainProblem(arm, pose_target, settings)
    plain = minimize(problem, problem.box, Stream(seed), options)

    class Counter:
        calls = 0

        def __getattr__(self, name):
            def call(*args):
                Counter.calls += 1

            return call

    traced = minimize(problem, problem.box, Stream(seed), options, trace=Counter())
    assert Counter.calls > 0
    assert (
        plain.rounds,
        plain.samples,
        plain.local_searches,
        plain.successes,
        plain.stop_reason,
    ) == (
        traced.rounds,
        traced.samples,
        traced.local_searches,
        traced.successes,
        traced.stop_reason,
    )
    assert len(plain.minima) == len(traced.minima)
    for a, b in zip(plain.minima, traced.minima):
        assert np.array_equal(a.x, b.x) and a.f == b.f and a.hits == b.hits


def test_plot_projects_on_the_joints_that_separate_the_minima_most(trace):
    x = trace.minima
    spread = []
    for j in range(x.shape[1]):
        if trace.periodic[j]:
            mean = np.angle(np.mean(np.exp(1j * x[:, j])))
            dev = np.angle(np.exp(1j * (x[:, j] - mean)))
        else:
            dev = x[:, j] - x[:, j].mean()
        spread.append(np.mean(dev**2))
    i, j = separating_joints(trace)
    assert {i, j} == set(np.argsort(spread)[-2:].tolist()) and spread[i] >= spread[j]
    fig = plot_search(trace)
    ax, bx = fig.axes[:2]
    assert trace.joint_names[i] in ax.get_xlabel() and trace.joint_names[j] in ax.get_ylabel()
    stars = next(c for c in ax.collections if c.get_label().startswith("minima"))
    assert np.allclose(stars.get_offsets(), trace.wrapped(x)[:, [i, j]])
    assert len(bx.lines[0].get_xdata()) == len(trace.rounds)


def _run(capsys, *argv):
    code = main(list(argv))
    return code, capsys.readouterr().out


def test_cli_writes_the_page_and_the_search_plot(capsys, tmp_path, pose_target):
    x, y, z = (f"{v:.6f}" for v in pose_target.position_goal)
    r, p, w = (f"{v:.9f}" for v in pin.rpy.matrixToRpy(pose_target.rotation_goal))
    page, plots = tmp_path / "s.html", tmp_path / "plots"
    code, out = _run(
        capsys,
        "solve",
        "paper_arm",
        "--position",
        x,
        y,
        z,
        "--rpy",
        r,
        p,
        w,
        "--all",
        "--html",
        str(page),
        "--plots",
        str(plots),
    )
    assert code == 0
    assert f"wrote {plots / 'search.png'}" in out and f"wrote {page}" in out
    assert Image.open(plots / "search.png").format == "PNG"
    assert len(ghosts(commands(page.read_text()))) >= 2
    # a single solution, and an unreachable target
    code, out = _run(capsys, "solve", "paper_arm", "--position", x, y, z, "--html", str(page))
    assert code == 0 and "wrote" in out and page.stat().st_size < PAGE_LIMIT
    code, out = _run(
        capsys, "solve", "paper_arm", "--position", "3", "0.5", "0.4", "--html", str(page)
    )
    assert "/meshcat/miss/line" in objects(commands(page.read_text()), "/meshcat/miss/")


@needs_browser
def test_ghosts_let_what_is_behind_them_show_through(tmp_path):
    assert chromium() is not None, "PINIK_REQUIRE_BROWSER is set but Chromium is missing"
    ur5 = pinik.load_robot("ur5", tip="tool0")
    q = ur5.neutral()

    def shot(alpha):
        scene = Scene()
        scene.add_box("wall", [2.0, 0.05, 1.2], np.array([0.4, 0.6, 0.2]), color=0x22BB22)
        if alpha is not None:
            scene.add_robot(
                "ghost", ur5.model, ur5.geometry("visual"), q, color=(0.1, 0.2, 0.9, alpha)
            )
        scene.set_camera([0.4, -1.2, 0.3], [0.4, 0.0, 0.2])
        page = scene.export_html(tmp_path / f"{alpha}.html")
        png = render_png(page, tmp_path / f"{alpha}.png", size=(600, 400))
        return np.asarray(Image.open(png).convert("RGB")).astype(int)

    wall, opaque, ghost = shot(None), shot(1.0), shot(0.35)
    robot = np.abs(opaque - wall).sum(axis=2) > 60  # where the robot covers the wall
    assert robot.sum() > 2000, robot.sum()
    seen_through = np.abs(ghost - wall).sum(axis=2)[robot].mean()
    hidden = np.abs(opaque - wall).sum(axis=2)[robot].mean()
    assert seen_through < 0.8 * hidden, (seen_through, hidden)


@pytest.mark.parametrize("seed", [1, 3])
def test_single_solution_and_world_traces_are_the_searches_of_solve(arm, seed):
    q = arm.q_from_theta(arm.lower + (0.2 + 0.15 * seed) * (arm.upper - arm.lower))
    M = arm.fk(q)
    target = pinik.Target.pose(M.translation, M.rotation)
    one = pinik.solve(arm, target, seed=seed)
    traced = search_trace(arm, target, seed=seed, all_solutions=False)
    assert np.allclose(one.best.q, traced.result.best.q)
    assert one.stats.local_searches == traced.search.local_searches
    world = pinik.World()
    world.add_box("slab", (0.3, 0.3, 0.02), M.translation + [0.0, 0.0, 0.2])
    free = pinik.solve(arm, target, all_solutions=True, seed=seed, world=world)
    traced = search_trace(arm, target, seed=seed, world=world)
    assert len(free.solutions) == len(traced.result.solutions)
    for a, b in zip(free.solutions, traced.result.solutions):
        assert np.allclose(a.q, b.q)


def test_a_target_set_page_marks_every_term_and_each_miss(tmp_path):
    """A set on the paper arm: a tip pose and an elbow point out of reach (so both miss:
    on one chain, the elbow pulls the tip with it)."""
    arm = pinik.load_robot("paper_arm")
    elbow = "link3"
    q = arm.q_from_theta(arm.lower + 0.3 * (arm.upper - arm.lower))
    tip = arm.frame_placement(q, arm.tip)
    targets = {arm.tip: tip, elbow: pinik.Target.position([5.0, 0.0, 0.0])}
    res = pinik.solve(arm, targets, seed=0)
    assert not res.reached and elbow in res.failed_targets
    trace = search_trace(arm, targets, seed=0, all_solutions=False)
    assert not trace.result.reached  # the trace searched the set too
    page = show_solutions(arm, res, trace=trace).export_html(tmp_path / "set.html")
    cmds = commands(page.read_text())
    assert set(objects(cmds, "/meshcat/target/0/")) and set(objects(cmds, "/meshcat/target/1/"))
    assert len(objects(cmds, "/meshcat/target/0/")) == 4  # a pose: its point and three axes
    lines = objects(cmds, "/meshcat/miss/")
    missed = [
        f"/meshcat/miss/{k}/line"
        for k, name in enumerate(res.best.target_errors)
        if not name.reached
    ]
    assert sorted(p for p in lines if p.endswith("/line")) == missed
    (geometry,) = lines["/meshcat/miss/1/line"]["object"]["geometries"]
    points = np.frombuffer(geometry["data"]["attributes"]["position"]["array"].data, np.float32)
    points = points.reshape(2, 3).astype(float)
    reached_at = arm.frame_placement(res.best.q, elbow).translation
    assert np.allclose(points[0], reached_at, atol=1e-5) and np.allclose(points[1], [5, 0, 0])
    assert page.stat().st_size < PAGE_LIMIT
