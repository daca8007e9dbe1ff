"""Scenes and their offline HTML export."""

import base64
import re

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

import pinik
from pinik.viz import Scene


def _commands(html):
    return [
        umsgpack.unpackb(base64.b64decode(b))
        for b in re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"\)', html)
    ]


def test_export_holds_the_scene_and_needs_no_network(tmp_path):
    arm = pinik.load_robot("paper_arm")
    scene = Scene("test scene")
    scene.add_robot("robot", arm.model, arm.geometry("visual"), arm.neutral())
    scene.add_box("table", [0.5, 0.5, 0.02], np.array([0.4, 0, -0.01]))
    scene.add_line("path", np.linspace([0.3, -0.2, 0.1], [0.5, 0.2, 0.1], 5))
    qs = [
        arm.q_from_theta(arm.lower + t * (arm.upper - arm.lower)) for t in np.linspace(0.3, 0.4, 4)
    ]
    scene.animate([("robot", qs)])
    page = scene.export_html(tmp_path / "scene.html")
    html = page.read_text()
    cmds = _commands(html)
    kinds = {c["type"] for c in cmds}
    assert {"set_object", "set_transform", "set_animation"} <= kinds
    paths = {c["path"] for c in cmds}
    assert any(p.startswith("/meshcat/robot/visuals/") for p in paths)
    assert "/meshcat/table" in paths and "/meshcat/path" in paths
    # every geometry of the robot is drawn, and the animation moves them all
    n_visuals = arm.geometry("visual").ngeoms
    assert sum(p.startswith("/meshcat/robot/visuals/") for p in paths) >= n_visuals
    anim = next(c for c in cmds if c["type"] == "set_animation")
    assert len(anim["animations"]) >= n_visuals
    # self-contained: the viewer inline, nothing fetched from the network
    assert "MeshCat.Viewer" in html and "<title>test scene</title>" in html
    assert not re.search(r'(src|href)\s*=\s*["\']?(https?:)?//', html)
    assert not re.search(r'fetch\(\s*["\']https?:', html)


def test_transform_of_a_placed_robot(tmp_path):
    arm = pinik.load_robot("paper_arm")
    scene = Scene()
    base = pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.3), np.array([0.1, 0.2, 0.0]))
    scene.add_robot("robot", arm.model, arm.geometry("visual"), base=base)
    cmd = next(
        c
        for c in _commands(scene.html())
        if c["path"] == "/meshcat/robot" and c["type"] == "set_transform"
    )
    assert np.allclose(np.array(cmd["matrix"]).reshape(4, 4).T, base.homogeneous)


def test_live_only_calls_say_so():
    with pytest.raises(pinik.PinikError, match="live"):
        Scene().open()
