"""show_grasp: the virtual shut chain, its sticks and the grasp's stages, in the page."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from page_check import changed_pixels, commands, needs_browser, offline

import pinik
from pinik.cli.main import main
from pinik.collision.shapes import parse_object
from pinik.core.errors import InvalidArgumentError
from pinik.hands.goals import grasp_goals
from pinik.viz import chain_geometry, grasp_stages, show_grasp, stick_ends
from pinik.viz.grasps import PAGE_LIMIT


@pytest.fixture(scope="module")
def grasped():
    hand = pinik.load_hand("human_hand")
    obj = parse_object("cylinder:0.03,0.15", pin.SE3(np.eye(3), np.array([0.1, 0.0, 0.05])))
    thumb, fingers = grasp_goals(obj, hand, side=(0, 1, 0))
    return hand, obj, pinik.grasp(hand, thumb, fingers, obj=obj, seed=0)


@pytest.fixture(scope="module")
def page(grasped, tmp_path_factory):
    hand, obj, result = grasped
    out = tmp_path_factory.mktemp("grasp") / "grasp.html"
    show_grasp(hand, result, obj=obj).export_html(out)
    return out


def test_the_virtual_chain_is_drawn_as_its_own_model(grasped, page):
    _, _, result = grasped
    model = result.virtual.chain.robot.model
    geometry = chain_geometry(model)
    # a sphere per joint and a capsule per link of non-zero length
    assert geometry.ngeoms > model.njoints - 1
    drawn = {
        c["path"]
        for c in commands(page.read_text())
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/virtual/chain/visuals/")
    }
    assert len(drawn) == geometry.ngeoms
    # the hand is drawn too, every visual
    hand_nodes = {
        c["path"]
        for c in commands(page.read_text())
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/hand/visuals/")
    }
    assert len(hand_nodes) == grasped[0].visual_model.ngeoms


def test_the_sticks_are_those_of_the_virtual_finger_code(grasped, page):
    _, _, result = grasped
    virtual = result.virtual
    chain = virtual.chain
    ends = stick_ends(result)
    length = np.linalg.norm(ends["aim"][1] - ends["aim"][0])
    q = chain.robot.q_from_theta(virtual.theta)
    # the orientation stick: the chain's stick in its tip frame, at the virtual finger's root
    direction = chain.robot.fk(q).rotation @ chain.stick
    assert np.allclose(ends["orientation"][1] - ends["orientation"][0], length * direction)
    data = chain.robot.model.createData()
    pin.forwardKinematics(chain.robot.model, data, q)
    root = data.oMi[chain.robot.model.getJointId("virtual_0")].translation + virtual.thumb_goal
    assert np.allclose(ends["orientation"][0], root)
    # the aim stick: from the mean of the finger goals along pinik's aim direction
    goals = result.goals[1:]
    assert np.allclose(ends["aim"][0], goals.mean(axis=0))
    assert np.allclose(ends["aim"][1] - ends["aim"][0], length * virtual.aim)
    # ... and that direction again by plain numpy from the goals (paper §III-C)
    c = chain.root_offsets - chain.root_offsets.mean()
    normal = (c[:, None] * (goals - goals.mean(axis=0))).sum(axis=0)
    normal /= np.linalg.norm(normal)
    d = (goals - goals.mean(axis=0)) @ normal
    side = np.sign(d[-1])
    mirrored = goals - 2 * np.where(np.sign(d) == -side, d, 0.0)[:, None] * normal
    aim = mirrored.mean(axis=0) - goals.mean(axis=0)
    assert np.allclose(virtual.aim, aim / np.linalg.norm(aim))
    # the solved chain holds the orientation stick along the aim stick
    assert direction @ virtual.aim > np.cos(0.05)
    # the page's lines run between those end points
    lines = {
        c["path"]: c["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
        for c in commands(page.read_text())
        if c["type"] == "set_object"
        and c["path"].startswith("/meshcat/virtual/sticks/")
        and c["object"]["object"]["type"] == "Line"
    }
    for name in ("orientation", "aim"):
        drawn = np.frombuffer(lines[f"/meshcat/virtual/sticks/{name}"].data, np.float32)
        assert np.allclose(drawn.reshape(-1, 3), ends[name], atol=1e-6)


def test_the_stages_are_the_virtual_chain_the_fingers_and_the_polish(grasped, page):
    hand, obj, result = grasped
    stages = grasp_stages(hand, result, obj)
    assert [s.name for s in stages] == ["virtual chain", "fingers", "polish"]
    assert np.allclose(stages[-1].errors, result.fingertip_errors)
    assert np.allclose(stages[1].q, result.fingers_q)
    virtual = result.virtual
    assert np.allclose(stages[0].q, virtual.chain.hand_configuration(hand, virtual.theta))
    assert stages[0].errors[0] < 1e-6  # the chain starts at the thumb's goal
    # the distance of each tip from the cylinder's side, by plain numpy
    tips = hand.fingertips(result.q, result.wrist) - obj.placement.translation
    radial = np.linalg.norm(tips[:, :2], axis=1) - obj.radius
    assert np.allclose(stages[-1].contact, radial, atol=1e-6)
    # two key frames per stage (the stage held, then the move to the next), after the answer's
    anim = next(c for c in commands(page.read_text()) if c["type"] == "set_animation")
    hand_tracks = [a for a in anim["animations"] if a["path"].startswith("/meshcat/hand")]
    assert hand_tracks
    assert all(
        len(t["keys"]) == 2 * (len(stages) + 1) for a in hand_tracks for t in a["clip"]["tracks"]
    )
    text = page.read_text()
    assert "virtual chain → fingers → polish" in text


def test_the_page_stays_offline_and_small(page):
    assert page.stat().st_size < PAGE_LIMIT
    assert offline(page.read_text())


def test_bad_input_says_what_to_fix(grasped):
    hand, _, result = grasped
    with pytest.raises(InvalidArgumentError, match="Hand"):
        show_grasp("hand", result)
    with pytest.raises(InvalidArgumentError, match="GraspResult"):
        show_grasp(hand, "result")
    with pytest.raises(InvalidArgumentError, match="goals"):
        show_grasp(hand, result, goals=np.zeros((2, 3)))


@needs_browser
def test_the_page_renders_more_than_an_empty_scene(page, tmp_path):
    differ = changed_pixels(page, tmp_path)
    assert differ[:, 400:].sum() > 5000, differ[:, 400:].sum()  # hand, object and chain


def test_the_cli_writes_the_page_and_the_plot(tmp_path, capsys):
    page, plots = tmp_path / "grasp.html", tmp_path / "plots"
    code = main(["grasp", "human_hand", "--html", str(page), "--plots", str(plots), "--json"])
    capsys.readouterr()
    assert code == 0
    assert page.stat().st_size < PAGE_LIMIT and offline(page.read_text())
    assert [p.name for p in plots.iterdir()] == ["stages.png"]
    assert (plots / "stages.png").read_bytes().startswith(b"\x89PNG")
    drawn = [c["path"] for c in commands(page.read_text()) if c["type"] == "set_object"]
    assert any(p.startswith("/meshcat/virtual/chain/visuals/") for p in drawn)
    assert any(p.startswith("/meshcat/hand/visuals/") for p in drawn)
