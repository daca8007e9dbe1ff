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


# ----------------------------------------------------------------- worlds
def _objects(cmds, prefix):
    return {
        c["path"]: c for c in cmds if c["type"] == "set_object" and c["path"].startswith(prefix)
    }


def _transforms(cmds, prefix):
    return {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in cmds
        if c["type"] == "set_transform" and c["path"].startswith(prefix)
    }


def _tetrahedron(path):
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    return path


def test_every_obstacle_is_in_the_exported_page_where_the_world_puts_it(tmp_path):
    world = pinik.World()
    world.add_box("table", (1.0, 0.6, 0.04), (0.5, 0.0, 0.38))
    world.add_sphere("ball", 0.05, (0.4, 0.2, 0.45))
    world.add_cylinder("post", 0.02, 0.3, ((0.2, -0.2, 0.55), (0.4, 0.0, 0.0)))
    world.add_capsule("rail", 0.01, 0.4, ((0.0, 0.3, 0.5), (0.0, 0.3, 0.2)))
    world.add_mesh("bin", _tetrahedron(tmp_path / "bin.obj"), (0.1, 0.1, 0.1), scale=0.2)
    base = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, 0.5), np.array([0.3, -0.1, 0.7]))
    scene = Scene("world")
    assert scene.add_world(world, base, opacity=0.5) == [f"world/{n}" for n in world.names]
    cmds = _commands(scene.export_html(tmp_path / "world.html").read_text())
    objects, placed = _objects(cmds, "/meshcat/world/"), _transforms(cmds, "/meshcat/world/")
    assert set(objects) == set(placed) == {f"/meshcat/world/{n}" for n in world.names}
    kinds = {p: o["object"]["geometries"][0] for p, o in objects.items()}
    assert kinds["/meshcat/world/table"]["type"] == "BoxGeometry"
    assert [
        kinds["/meshcat/world/table"][k] for k in ("width", "height", "depth")
    ] == pytest.approx([1.0, 0.6, 0.04])
    assert kinds["/meshcat/world/ball"]["type"] == "SphereGeometry"
    assert kinds["/meshcat/world/ball"]["radius"] == pytest.approx(0.05)
    assert kinds["/meshcat/world/post"]["type"] == "CylinderGeometry"
    assert kinds["/meshcat/world/bin"]["format"] == "obj"
    material = objects["/meshcat/world/table"]["object"]["materials"][0]
    assert material["opacity"] == pytest.approx(0.5) and material["transparent"]
    for obstacle in world:
        expected = (base * obstacle.placement).homogeneous
        M = placed[f"/meshcat/world/{obstacle.name}"]
        assert np.allclose(M[:3, 3], expected[:3, 3])
        if obstacle.kind == "cylinder":  # meshcat's cylinder axis (y) lies on the obstacle's z
            assert np.allclose(M[:3, 1], expected[:3, 2])
        elif obstacle.kind == "mesh":
            assert np.allclose(M[:3, :3], expected[:3, :3] * 0.2)
        else:
            assert np.allclose(M[:3, :3], expected[:3, :3])
    # the capsule mesh: half-spheres of the radius at both ends of the length, along z
    data = kinds["/meshcat/world/rail"]["data"]["attributes"]["position"]
    vertices = np.frombuffer(data["array"].data, dtype=np.float32).reshape(-1, 3)
    assert np.ptp(vertices[:, 2]) == pytest.approx(0.4 + 2 * 0.01, abs=1e-6)
    assert np.linalg.norm(vertices[:, :2], axis=1).max() == pytest.approx(0.01, abs=1e-6)


def test_add_world_needs_a_world():
    with pytest.raises(pinik.PinikError, match="pinik.World"):
        Scene().add_world([("table", (1, 1, 1))])


# ------------------------------------------------------------- collisions
@pytest.fixture(scope="module")
def panda_in_a_box():
    robot = pinik.load_robot("panda")
    q_hit = robot.neutral()
    world = pinik.World()
    world.add_box("block", (0.1, 0.1, 0.1), robot.fk(q_hit).translation)
    q_free = np.array([1.5, -0.5, 0.0, -1.5, 0.0, 1.5, 0.0, 0.0])
    assert robot.collisions(q_hit, world) and not robot.collisions(q_free, world)
    return robot, world, q_hit, q_free


def _links_hit(robot, world, q):
    """Visual nodes of the links whose collision shapes robot.collisions reports."""
    frames = robot.model.frames
    shapes = {
        o.name: frames[o.parentFrame].name for o in robot.geometry("collision").geometryObjects
    }
    links = {
        shapes[n] for c in robot.collisions(q, world) for n in (c.first, c.second) if n in shapes
    }
    return {
        f"/meshcat/robot/visuals/{o.name}"
        for o in robot.geometry("visual").geometryObjects
        if frames[o.parentFrame].name in links
    }


def _without_uuids(value):
    if isinstance(value, dict):
        return {  # uuids, and the references to them
            k: _without_uuids(v)
            for k, v in value.items()
            if k != "uuid" and not (k in ("geometry", "material") and isinstance(v, str))
        }
    if isinstance(value, list):
        return [_without_uuids(v) for v in value]
    return value


def _colors(cmds):
    """The last colour property of every node."""
    out = {}
    for c in cmds:
        if c["type"] == "set_property" and c["property"] == "color":
            out[c["path"]] = c["value"]
    return out


def _visible(cmds):
    """The last visibility property of every node."""
    out = {}
    for c in cmds:
        if c["type"] == "set_property" and c["property"] == "visible":
            out[c["path"]] = c["value"]
    return out


def test_links_in_contact_turn_red_and_back():
    arm = pinik.load_robot("paper_arm")
    q_hit, q_free = arm.neutral(), arm.neutral()
    q_free[1] += 0.8
    world = pinik.World()
    world.add_sphere("ball", 0.05, arm.fk(q_hit).translation)
    scene = Scene()
    view = scene.add_robot(
        "robot",
        arm.model,
        arm.geometry("visual"),
        q_hit,
        robot=arm,
        world=world,
        show_collisions=True,
    )
    before = _objects(_commands(scene.html()), "/meshcat/robot/visuals/")
    colors = _colors(_commands(scene.html()))
    red = _links_hit(arm, world, q_hit)
    assert red and set(colors) == red
    assert all(v == pytest.approx(list(pinik.viz.CONTACT_COLOR)) for v in colors.values())
    view.show(q_free)
    cmds = _commands(scene.html())
    assert _colors(cmds) == {} and view.red == frozenset() and not arm.collisions(q_free, world)
    after = _objects(cmds, "/meshcat/robot/visuals/")
    for path in red:  # drawn again as it was, with its own material
        assert _without_uuids(after[path]) == _without_uuids(before[path])
    view.show(q_hit, show_collisions=False)
    assert _colors(_commands(scene.html())) == {}


def test_dae_links_in_contact_are_swapped_for_red_copies(panda_in_a_box):
    robot, world, q_hit, q_free = panda_in_a_box
    scene = Scene()
    view = scene.add_robot(
        "robot",
        robot.model,
        robot.geometry("visual"),
        q_hit,
        robot=robot,
        world=world,
        show_collisions=True,
        cell=None,
    )
    cmds = _commands(scene.html())  # drawn from the DAE files (cell=None)
    red = _links_hit(robot, world, q_hit)
    assert {"/meshcat/robot/visuals/panda_hand_0"} <= red
    visible, placed = _visible(cmds), _transforms(cmds, "/meshcat/robot/")
    copies = _objects(cmds, "/meshcat/robot/contact_visuals/")
    for obj in robot.geometry("visual").geometryObjects:
        own = f"/meshcat/robot/visuals/{obj.name}"
        copy = f"/meshcat/robot/contact_visuals/{obj.name}"
        assert visible.get(own, True) is (own not in red)
        assert visible[copy] is (own in red)
        if own in red:  # the copy is drawn where the link is, from coal's triangles, in red
            assert np.allclose(placed[copy], placed[own])
            assert copies[copy]["object"]["geometries"][0]["type"] == "BufferGeometry"
    view.show(q_free)
    visible = _visible(_commands(scene.html()))
    assert view.red == frozenset()
    assert not any(v for p, v in visible.items() if "/contact_visuals/" in p)
    assert all(v for p, v in visible.items() if "/robot/visuals/" in p)


def test_animation_colours_every_frame():
    arm = pinik.load_robot("paper_arm")
    q_hit, q_free = arm.neutral(), arm.neutral()
    q_free[1] += 0.8
    world = pinik.World()
    world.add_sphere("ball", 0.05, arm.fk(q_hit).translation)
    assert arm.collisions(q_hit, world) and not arm.collisions(q_free, world)
    scene = Scene()
    scene.add_robot("robot", arm.model, arm.geometry("visual"), robot=arm, world=world)
    scene.animate([("robot", [q_hit, q_free, q_hit])], frames_per_step=4, show_collisions=True)
    cmds = _commands(scene.html())
    anim = next(c for c in cmds if c["type"] == "set_animation")
    tracks = {
        e["path"]: {t["name"]: [k["value"] for k in t["keys"]] for t in e["clip"]["tracks"]}
        for e in anim["animations"]
    }
    red = _links_hit(arm, world, q_hit)
    visuals = [o.name for o in arm.geometry("visual").geometryObjects]
    assert red and red < {f"/meshcat/robot/visuals/{n}" for n in visuals}
    copies = _objects(cmds, "/meshcat/robot/contact_visuals/")
    r, g, b = (int(c * 255) for c in pinik.viz.CONTACT_COLOR[:3])  # as Pinocchio writes it
    red_hex = (r << 16) | (g << 8) | b
    for name in visuals:
        own, copy = f"/meshcat/robot/visuals/{name}", f"/meshcat/robot/contact_visuals/{name}"
        hit = own in red
        assert tracks[own][".visible"] == [not hit, True, not hit]
        assert tracks[copy][".visible"] == [hit, False, hit]
        # the copy follows the link
        for key in (".position", ".quaternion"):
            assert np.allclose(tracks[copy][key], tracks[own][key])
        assert copies[copy]["object"]["materials"][0]["color"] == red_hex


def test_show_collisions_needs_the_robot():
    arm = pinik.load_robot("paper_arm")
    with pytest.raises(pinik.PinikError, match="robot="):
        Scene().add_robot("robot", arm.model, arm.geometry("visual"), show_collisions=True)
