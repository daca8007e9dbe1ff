"""Exported meshcat pages hold what was drawn: their embedded commands decoded and compared."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from page_check import commands, ghosts

import pinik

pytest.importorskip("meshcat")
from pinik.viz import Scene  # noqa: E402


def point_clouds(page: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per scene path, the (positions, colours) of every point cloud drawn on the page."""
    clouds = {}
    for cmd in commands(page):
        if cmd.get("type") != "set_object":
            continue
        for geometry in cmd["object"].get("geometries", []):
            attributes = geometry.get("data", {}).get("attributes", {})
            if "position" in attributes and cmd["object"]["object"]["type"] == "Points":
                arrays = [
                    np.frombuffer(attributes[k]["array"].data, dtype=np.float32).reshape(-1, 3)
                    for k in ("position", "color")
                ]
                clouds[cmd["path"]] = (arrays[0], arrays[1])
    return clouds


def _map() -> pinik.ReachabilityMap:
    axis = np.array([0.1, 0.3])
    centers = np.stack(np.meshgrid(axis, axis, [0.2], indexing="ij"), axis=-1)
    fraction = np.array([[[1.0], [0.0]], [[0.5], [0.0]]])
    return pinik.ReachabilityMap(centers, fraction, 2 * (fraction > 0), None, "hand-made")


def test_reachability_page_holds_exactly_the_reached_cells():
    rmap = _map()
    scene = Scene()
    rmap.add_to_scene(scene)
    clouds = point_clouds(scene.html())
    assert list(clouds) == ["/meshcat/reachability"]
    positions, colors = clouds["/meshcat/reachability"]
    expected = np.array([[0.1, 0.1, 0.2], [0.3, 0.1, 0.2]])  # fraction 1 and 0.5; 0 not drawn
    assert np.allclose(positions, expected, atol=1e-7)
    # the fully reached cell is greener and less red than the half-reached one
    assert colors[0, 1] > colors[1, 1] and colors[0, 0] < colors[1, 0]
    # without the map, the page has no point cloud at all
    assert point_clouds(Scene().html()) == {}


def test_reachability_page_places_the_cloud_at_the_base():
    base = pin.SE3(pin.utils.rotate("z", np.pi / 2), np.array([1.0, 0.0, 0.0]))
    scene = Scene()
    _map().add_to_scene(scene, name="map", base=base)
    positions, _ = point_clouds(scene.html())["/meshcat/map"]
    # Rz(π/2) takes (x, y) to (−y, x), then the base is 1 m along x
    assert np.allclose(positions, [[0.9, 0.1, 0.2], [0.9, 0.3, 0.2]], atol=1e-7)


def test_demo_page_ghosts_are_translucent_and_it_shows_the_virtual_grasp(tmp_path, capsys):
    from pinik.apps.demo import run_demo
    from pinik.viz import chain_geometry

    page = tmp_path / "demo.html"
    # the first six tasks of data set I: sink_to_counter has two collision-free arm solutions
    assert run_demo(export=page, tasks=6) == 0
    capsys.readouterr()
    text = page.read_text()
    drawn = [c for c in commands(text) if c["type"] == "set_object"]
    others = ghosts(commands(text))
    assert others, "the demo page draws no other arm solution"
    for name, meshes in others.items():
        assert meshes, name
        for m in meshes:
            assert m["material"]["opacity"] < 1.0 and m["material"]["transparent"], (name, m)
    # the chosen task's virtual shut chain, goals and sticks
    chain = [c for c in drawn if c["path"].startswith("/meshcat/virtual/chain/visuals/")]
    hand = pinik.load_hand("human_hand")
    from pinik.hands.virtual import virtual_chain

    assert len(chain) == chain_geometry(virtual_chain(hand).robot.model).ngeoms
    paths = {c["path"] for c in drawn}
    assert {"/meshcat/virtual/sticks/orientation", "/meshcat/virtual/sticks/aim"} <= paths
    assert sum(p.startswith("/meshcat/virtual/goals/") for p in paths) == len(hand.tips)
    assert "virtual shut chain" in text
