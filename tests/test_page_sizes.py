"""Pages that open: small, each mesh sent once, poses per key frame, a grasp shown finished.

The three heavy cases of a new user (a 50-point Panda path with a world, a UR5
with all its solutions, the demo) are written and decoded: their size, how many
mesh geometries they hold against how many links the robot has, and what the
ghosts and key frames refer to.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from page_check import commands, ghosts, needs_browser, objects
from PIL import Image

import pinik
from pinik.viz import render_png, show_grasp, show_path, show_solutions
from pinik.viz.scene import dae_color, thin_visuals

PAGE_BUDGET = 3_000_000
"""Largest page [bytes] of each heavy case."""
DOWN = np.diag([1.0, -1.0, -1.0])


def geometries(cmds: list[dict]) -> list[dict]:
    """Every geometry the page's set_object commands hold (each command's own list)."""
    return [geo for c in cmds if c["type"] == "set_object" for geo in c["object"]["geometries"]]


def meshes(cmds: list[dict]) -> list[dict]:
    """The triangle buffers among them (robot meshes; primitives are three.js's own, lines
    and points have no triangles)."""
    return [
        geo
        for geo in geometries(cmds)
        if geo["type"] == "BufferGeometry" and "index" in geo.get("data", {})
    ]


def matrix(values) -> np.ndarray:
    """A three.js matrix (column-major list) as 4 × 4."""
    return np.asarray(values, dtype=float).reshape(4, 4).T


def placements(model, visual_model, q, base=None) -> list[np.ndarray]:
    """Scene placements of every visual at ``q``, by plain Pinocchio."""
    data, gdata = model.createData(), visual_model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, visual_model, gdata)
    base = pin.SE3.Identity() if base is None else base
    return [(base * M).homogeneous for M in gdata.oMg]


@pytest.fixture(scope="module")
def panda_page(tmp_path_factory):
    panda = pinik.load_robot("panda")
    world = pinik.World()
    world.add_box("table", size=(0.8, 1.2, 0.05), placement=(0.6, 0.0, 0.175))
    world.add_box("box", size=(0.1, 0.1, 0.15), placement=(0.7, 0.0, 0.275))
    targets = [pinik.Target.pose((0.45, y, 0.45), DOWN) for y in np.linspace(-0.3, 0.3, 50)]
    path = pinik.track(panda, targets, world=world, seed=0)
    page = tmp_path_factory.mktemp("panda") / "path.html"
    show_path(panda, path, targets=targets, world=world).export_html(page)
    return panda, path, page


@pytest.fixture(scope="module")
def ur5_page(tmp_path_factory):
    ur5 = pinik.load_robot("ur5")
    result = pinik.solve(ur5, pinik.Target.pose((0.4, 0.2, 0.3), DOWN), all_solutions=True, seed=0)
    page = tmp_path_factory.mktemp("ur5") / "solutions.html"
    show_solutions(ur5, result).export_html(page)
    return ur5, result, page


def test_a_50_point_panda_path_with_a_world_is_small_and_sends_each_mesh_once(panda_page):
    panda, path, page = panda_page
    assert len(path.q) == 50
    assert page.stat().st_size <= PAGE_BUDGET
    cmds = commands(page.read_text())
    visuals = panda.geometry("visual")
    # one triangle buffer per link visual, drawn under the robot's node and nowhere else
    assert len(meshes(cmds)) == visuals.ngeoms
    drawn = objects(cmds, "/meshcat/robot/visuals/")
    assert {p.rsplit("/", 1)[1] for p in drawn} == {o.name for o in visuals.geometryObjects}
    # the key frames carry poses only: one per point for every link, no geometry
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    assert anim["options"]["play"] is False  # opens on the first point: drawn once, not each frame
    robot_clips = [a for a in anim["animations"] if a["path"].startswith("/meshcat/robot/visuals")]
    assert len(robot_clips) == visuals.ngeoms
    for clip in robot_clips:
        tracks = {t["name"]: t for t in clip["clip"]["tracks"]}
        assert {".position", ".quaternion"} <= set(tracks)
        assert all(len(t["keys"]) == len(path.q) for t in tracks.values())
    # the last key frame of the hand's visual is where Pinocchio puts it at the path's end
    hand = [o.name for o in visuals.geometryObjects].index("panda_hand_0")
    clip = next(a for a in robot_clips if a["path"].endswith("panda_hand_0"))
    last = next(t for t in clip["clip"]["tracks"] if t["name"] == ".position")["keys"][-1]
    expected = placements(panda.model, visuals, path.q[-1])[hand][:3, 3]
    assert np.allclose(last["value"], expected, atol=1e-6)


def test_a_ur5_with_all_its_solutions_is_small_and_its_ghosts_share_the_meshes(ur5_page):
    ur5, result, page = ur5_page
    assert len(result.solutions) >= 4
    assert page.stat().st_size <= PAGE_BUDGET
    cmds = commands(page.read_text())
    visuals = ur5.geometry("visual")
    n = visuals.ngeoms
    # the solid robot's meshes and one set the ghosts share: twice the links, however many ghosts
    assert len(meshes(cmds)) == 2 * n
    (ghosts,) = objects(cmds, "/meshcat/solutions").values()
    tree = ghosts["object"]
    shared = {geo["uuid"] for geo in tree["geometries"]}
    assert len(shared) == n
    children = tree["object"]["children"]
    assert [c["name"] for c in children] == [str(k) for k in range(1, len(result.solutions))]
    materials = {m["uuid"]: m for m in tree["materials"]}
    thin = thin_visuals(visuals, 0.004)
    for k, ghost in enumerate(children, start=1):
        meshes_k = ghost["children"]
        assert [m["name"] for m in meshes_k] == [o.name for o in visuals.geometryObjects]
        assert {m["geometry"] for m in meshes_k} == shared  # each link's mesh, shared
        for m in meshes_k:
            material = materials[m["material"]]
            assert material["transparent"] and material["opacity"] < 1
        # each ghost stands where Pinocchio puts solution k
        expected = placements(ur5.model, thin, result.solutions[k].q)
        for m, M in zip(meshes_k, expected):
            assert np.allclose(matrix(m["matrix"]), M, atol=1e-5), (k, m["name"])
    # the shared meshes carry unit normals (a group's children get none from the viewer)
    for geo in tree["geometries"]:
        if geo["type"] == "BufferGeometry":
            normal = geo["data"]["attributes"]["normal"]
            N = np.frombuffer(normal["array"].data, dtype=np.int8).reshape(-1, 3) / 127
            assert normal["normalized"] and np.allclose(np.linalg.norm(N, axis=1), 1, atol=0.02)


def test_page_meshes_hold_16_bit_indices_that_stay_inside_their_vertices(ur5_page):
    _, _, page = ur5_page
    for geo in meshes(commands(page.read_text())):
        index, position = geo["data"]["index"], geo["data"]["attributes"]["position"]
        vertices = len(position["array"].data) // 12
        assert index["type"] == "Uint16Array" and vertices < 2**16
        faces = np.frombuffer(index["array"].data, dtype=np.uint16)
        assert len(faces) % 3 == 0 and faces.max() < vertices


def test_the_demo_page_is_small_and_its_ghosts_share_the_rigs_geometry(tmp_path, capsys):
    from pinik.apps.demo import run_demo
    from pinik.apps.rig import attach_hand

    page = tmp_path / "demo.html"
    assert run_demo(export=page) == 0
    capsys.readouterr()
    assert page.stat().st_size <= PAGE_BUDGET
    cmds = commands(page.read_text())
    rig = attach_hand(pinik.load_robot("paper_arm"), pinik.load_hand("human_hand"))
    n = rig.visual_model.ngeoms
    assert len(objects(cmds, "/meshcat/robot/visuals/")) == n
    # every ghost refers to one geometry per visual of the rig, sent once for all of them
    others = ghosts(cmds)
    assert len(others) >= 1 and all(len(meshes_k) == n for meshes_k in others.values())
    tree = objects(cmds, "/meshcat/solutions")["/meshcat/solutions"]["object"]
    assert len(tree["geometries"]) == n
    assert {m["geometry"] for meshes_k in others.values() for m in meshes_k} == {
        geo["uuid"] for geo in tree["geometries"]
    }


def test_thinned_meshes_stay_on_the_original_surface():
    ur5 = pinik.load_robot("ur5")
    cell = 0.004
    for obj, thin in zip(
        ur5.geometry("visual").geometryObjects,
        thin_visuals(ur5.geometry("visual"), cell).geometryObjects,
    ):
        V = np.asarray(obj.geometry.vertices())
        W = np.asarray(thin.geometry.vertices())
        assert 0 < len(W) < len(V)
        # every kept vertex is a grid point next to an original one (within half a cell's diagonal)
        nearest = np.array([np.min(np.linalg.norm(V - w, axis=1)) for w in W[::25]])
        assert nearest.max() <= 0.5 * np.sqrt(3) * cell + 1e-9
        assert thin.meshPath == "" and np.allclose(thin.meshScale, 1)


def test_a_dae_visual_takes_the_colour_that_covers_most_of_it(tmp_path):
    # a big red triangle and a small blue one
    dae = tmp_path / "two.dae"
    dae.write_text("""<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<library_effects>
 <effect id="red-fx"><profile_COMMON><technique sid="c"><phong>
  <diffuse><color>0.8 0.1 0.1 1</color></diffuse></phong></technique></profile_COMMON></effect>
 <effect id="blue-fx"><profile_COMMON><technique sid="c"><phong>
  <diffuse><color>0.1 0.1 0.8 1</color></diffuse></phong></technique></profile_COMMON></effect>
</library_effects>
<library_materials>
 <material id="red"><instance_effect url="#red-fx"/></material>
 <material id="blue"><instance_effect url="#blue-fx"/></material>
</library_materials>
<library_geometries><geometry id="g"><mesh>
 <source id="g-pos"><float_array id="g-pos-a" count="18">0 0 0 1 0 0 0 1 0 0 0 0 0.1 0 0 0 0.1 0</float_array></source>
 <vertices id="g-v"><input semantic="POSITION" source="#g-pos"/></vertices>
 <triangles material="m-blue" count="3"><input semantic="VERTEX" source="#g-v" offset="0"/>
  <p>3 4 5 3 4 5 3 4 5</p></triangles>
 <triangles material="m-red" count="1"><input semantic="VERTEX" source="#g-v" offset="0"/>
  <p>0 1 2</p></triangles>
</mesh></geometry></library_geometries>
<library_visual_scenes><visual_scene id="s"><node id="n">
 <instance_geometry url="#g"><bind_material><technique_common>
  <instance_material symbol="m-red" target="#red"/><instance_material symbol="m-blue" target="#blue"/>
 </technique_common></bind_material></instance_geometry></node></visual_scene></library_visual_scenes>
</COLLADA>""")  # noqa: E501
    # three blue triangles of 0.005 m² against one red of 0.5 m²: red, though blue has more
    assert dae_color(dae) == pytest.approx((0.8, 0.1, 0.1, 1.0))
    assert dae_color(tmp_path / "missing.dae") is None


@pytest.fixture(scope="module")
def grasped():
    from pinik.collision.shapes import parse_object
    from pinik.hands.goals import grasp_goals

    hand = pinik.load_hand("human_hand")
    obj = parse_object("cylinder:0.03,0.15", pin.SE3(np.eye(3), np.array([0.1, 0.0, 0.05])))
    thumb, fingers = grasp_goals(obj, hand, side=(0, 1, 0))
    return hand, obj, pinik.grasp(hand, thumb, fingers, obj=obj, seed=0)


def test_a_grasp_page_opens_on_the_finished_grasp(grasped):
    hand, obj, result = grasped
    base = pin.SE3(pin.utils.rotate("z", 0.3), np.array([0.2, -0.1, 0.4]))
    cmds = commands(show_grasp(hand, result, obj=obj, base=base).html())
    transforms = {c["path"]: matrix(c["matrix"]) for c in cmds if c["type"] == "set_transform"}
    # the hand's root at the answer's wrist, every visual where Pinocchio puts it at result.q
    assert np.allclose(transforms["/meshcat/hand"], (base * result.wrist).homogeneous, atol=1e-9)
    at_answer = placements(hand.model, hand.visual_model, result.q)
    first = result.virtual.chain.hand_configuration(hand, result.virtual.theta)
    at_first = placements(hand.model, hand.visual_model, first)
    moved = 0
    for obj_, M, F in zip(hand.visual_model.geometryObjects, at_answer, at_first):
        drawn = transforms[f"/meshcat/hand/visuals/{obj_.name}"]
        assert np.allclose(drawn[:3, 3], M[:3, 3], atol=1e-9), obj_.name
        moved += not np.allclose(M[:3, 3], F[:3, 3], atol=1e-4)
    assert moved > 0  # the first stage looks different: the page does not open on it
    # the animation waits to be played, and starts from the answer too
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    assert anim["options"]["play"] is False
    root = next(a for a in anim["animations"] if a["path"] == "/meshcat/hand")
    keys = next(t for t in root["clip"]["tracks"] if t["name"] == ".position")["keys"]
    assert np.allclose(keys[0]["value"], (base * result.wrist).translation, atol=1e-6)
    assert np.allclose(keys[-1]["value"], (base * result.wrist).translation, atol=1e-6)


@needs_browser
def test_the_ur5_ghosts_are_drawn_in_their_colours(ur5_page, tmp_path):
    _, _, page = ur5_page
    shot = render_png(page, tmp_path / "ur5.png", size=(900, 600))
    pixels = np.asarray(Image.open(shot).convert("RGB")).astype(int)[150:]  # below the legend
    # the costliest ghost is viridis yellow; lit, not black
    yellow = (pixels[..., 0] > 150) & (pixels[..., 1] > 150) & (pixels[..., 2] < 110)
    assert yellow.sum() > 500, yellow.sum()
