"""pinik.World: obstacle shapes against coal, geometry objects, JSON files, environment URDFs."""

import json

import coal
import numpy as np
import pinocchio as pin
import pytest

import pinik
from pinik.collision.placement import as_placement
from pinik.collision.world import OBSTACLE_COLOR, Obstacle, World

PROBE_RADIUS = 0.02


def random_placement(rng: np.random.Generator, spread: float = 0.5) -> pin.SE3:
    rotation = pin.Quaternion(*rng.normal(size=4)).normalized().matrix()
    return pin.SE3(rotation, rng.uniform(-spread, spread, 3))


def write_cube_stl(path, half: float = 0.5) -> None:
    """An ASCII STL of the cube [-half, half]^3: 12 outward-facing triangles."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    triangles = []
    for axis in range(3):
        for sign in (-1, 1):
            face = corners[corners[:, axis] * sign > 0]  # the 4 corners of one face
            centre = face.mean(axis=0)
            u = face[1] - face[0]
            v = np.cross(np.eye(3)[axis] * sign, u)
            ring = sorted(face, key=lambda p: np.arctan2((p - centre) @ v, (p - centre) @ u))
            triangles += [(ring[0], ring[1], ring[2]), (ring[0], ring[2], ring[3])]
    lines = ["solid cube"]
    for a, b, c in triangles:
        normal = np.cross(b - a, c - a)
        normal /= np.linalg.norm(normal)
        lines += ["facet normal {} {} {}".format(*normal), "outer loop"]
        lines += ["vertex {} {} {}".format(*p) for p in (a, b, c)]
        lines += ["endloop", "endfacet"]
    lines.append("endsolid cube")
    path.write_text("\n".join(lines) + "\n")


def coal_distance(shape, placement: pin.SE3, other, other_placement: pin.SE3) -> float:
    result = coal.DistanceResult()
    return coal.distance(
        shape,
        coal.Transform3s(placement.rotation, placement.translation),
        other,
        coal.Transform3s(other_placement.rotation, other_placement.translation),
        coal.DistanceRequest(),
        result,
    )


def analytic_distance(obstacle: Obstacle, point: np.ndarray) -> float:
    """Distance from a point outside the obstacle to its surface [m]."""
    local = obstacle.placement.actInv(point)
    if obstacle.kind == "box":
        return float(np.linalg.norm(np.maximum(np.abs(local) - np.array(obstacle.size) / 2, 0)))
    if obstacle.kind == "sphere":
        return float(np.linalg.norm(local)) - obstacle.size[0]
    radius, length = obstacle.size
    if obstacle.kind == "cylinder":
        radial = max(np.hypot(local[0], local[1]) - radius, 0.0)
        axial = max(abs(local[2]) - length / 2, 0.0)
        return float(np.hypot(radial, axial))
    on_axis = np.array([0.0, 0.0, np.clip(local[2], -length / 2, length / 2)])
    return float(np.linalg.norm(local - on_axis)) - radius


@pytest.fixture
def world() -> World:
    rng = np.random.default_rng(3)
    w = World()
    w.add_box("table", (0.8, 0.5, 0.04), random_placement(rng))
    w.add_sphere("ball", 0.07, random_placement(rng))
    w.add_cylinder("post", 0.05, 0.3, random_placement(rng))
    w.add_capsule("rail", 0.03, 0.4, random_placement(rng))
    return w


def test_each_shape_is_the_coal_primitive_of_its_size(world):
    table, ball, post, rail = world.obstacles
    assert isinstance(table.shape(), coal.Box)
    np.testing.assert_allclose(table.shape().halfSide, [0.4, 0.25, 0.02])
    assert isinstance(ball.shape(), coal.Sphere) and ball.shape().radius == 0.07
    assert isinstance(post.shape(), coal.Cylinder)
    assert (post.shape().radius, post.shape().halfLength) == (0.05, 0.15)
    assert isinstance(rail.shape(), coal.Capsule)
    assert (rail.shape().radius, rail.shape().halfLength) == (0.03, 0.2)
    assert table.shape() is not table.shape()  # a new geometry each time


def test_coal_distance_to_each_shape_is_the_analytic_distance(world):
    rng = np.random.default_rng(7)
    probe = coal.Sphere(PROBE_RADIUS)
    checked = 0
    for obstacle in world:
        shape = obstacle.shape()
        for point in rng.uniform(-1.0, 1.0, (40, 3)):
            expected = analytic_distance(obstacle, point) - PROBE_RADIUS
            if expected < 1e-3:  # the formulas hold outside; keep clear of contact
                continue
            got = coal_distance(shape, obstacle.placement, probe, pin.SE3(np.eye(3), point))
            assert got == pytest.approx(expected, abs=1e-6), (obstacle.name, point)
            checked += 1
    assert checked > 100


def test_geometry_objects_follow_the_base_placement(world, tmp_path):
    write_cube_stl(tmp_path / "cube.stl")
    world.add_mesh("crate", tmp_path / "cube.stl", (0.2, 0.1, 0.0), scale=(0.5, 1.0, 2.0))
    base = random_placement(np.random.default_rng(11))
    objects = world.geometry_objects(base)
    assert [o.name for o in objects] == [f"world/{n}" for n in world.names]
    for obj, obstacle in zip(objects, world):
        assert (obj.parentJoint, obj.parentFrame) == (0, 0)
        expected = (base * obstacle.placement).homogeneous
        np.testing.assert_allclose(obj.placement.homogeneous, expected, atol=1e-12)
        np.testing.assert_allclose(obj.meshColor, OBSTACLE_COLOR)
        assert type(obj.geometry) is type(obstacle.shape())
    crate = objects[-1]
    assert crate.meshPath == str(tmp_path / "cube.stl")
    np.testing.assert_allclose(crate.meshScale, [0.5, 1.0, 2.0])

    # Pinocchio's distance to a probe in the base's frame equals coal's distance to the
    # unmoved obstacle from the probe carried back into the world's frame
    rng = np.random.default_rng(12)
    geometry = pin.GeometryModel()
    for obj in objects:
        geometry.addGeometryObject(obj)
    probe_at = pin.SE3(np.eye(3), rng.uniform(-1.5, 1.5, 3))
    probe = geometry.addGeometryObject(
        pin.GeometryObject("probe", 0, 0, probe_at, coal.Sphere(PROBE_RADIUS))
    )
    for index in range(len(objects)):
        geometry.addCollisionPair(pin.CollisionPair(index, probe))
    model = pin.Model()
    data, gdata = model.createData(), geometry.createData()
    pin.computeDistances(model, data, geometry, gdata, np.zeros(0))
    for index, obstacle in enumerate(world):
        in_world = base.inverse() * probe_at
        expected = coal_distance(
            obstacle.shape(), obstacle.placement, coal.Sphere(PROBE_RADIUS), in_world
        )
        assert gdata.distanceResults[index].min_distance == pytest.approx(expected, abs=1e-9)


def test_placement_arguments():
    rpy = np.array([0.3, -0.4, 1.2])
    position = np.array([0.1, -0.2, 0.3])
    expected = pin.SE3(pin.rpy.rpyToMatrix(rpy), position)
    for value in (
        expected,
        expected.homogeneous,
        (position, rpy),
        [position.tolist(), rpy.tolist()],
        (position, expected.rotation),
    ):
        np.testing.assert_allclose(as_placement(value).homogeneous, expected.homogeneous)
    np.testing.assert_array_equal(as_placement(position).rotation, np.eye(3))
    np.testing.assert_array_equal(as_placement(position).translation, position)
    assert as_placement(None) == pin.SE3.Identity()
    # the argument is copied, and a nearly orthonormal rotation is made exact
    matrix = expected.homogeneous
    matrix[:3, :3] *= 1 + 1e-8
    placed = as_placement(matrix)
    matrix[:3, 3] = 9.0
    np.testing.assert_allclose(placed.translation, position)
    np.testing.assert_allclose(placed.rotation.T @ placed.rotation, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(placed.rotation, expected.rotation, atol=1e-7)


def test_names_order_lookup_removal_and_copy(world):
    assert world.names == ("table", "ball", "post", "rail")
    assert len(world) == 4 and [o.name for o in world] == list(world.names)
    assert "post" in world and "door" not in world
    assert world["ball"].kind == "sphere" and world["ball"].size == (0.07,)
    copy = world.copy()
    copy.remove("ball")
    assert copy.names == ("table", "post", "rail") and "ball" in world
    copy.add_sphere("ball", 0.1)
    assert copy.names[-1] == "ball" and world["ball"].size == (0.07,)
    assert World(world.obstacles).names == world.names
    assert isinstance(pinik.World(), pinik.World) and pinik.Obstacle is Obstacle


def assert_same_obstacles(a: World, b: World) -> None:
    assert a.names == b.names
    for x, y in zip(a, b):
        assert (x.kind, x.size, x.path) == (y.kind, y.size, y.path)
        np.testing.assert_allclose(x.placement.homogeneous, y.placement.homogeneous, atol=1e-12)


def test_json_round_trip_with_a_mesh(world, tmp_path):
    (tmp_path / "meshes").mkdir()
    mesh = tmp_path / "meshes" / "cube.stl"
    write_cube_stl(mesh, half=0.5)
    world.add_mesh("crate", mesh, random_placement(np.random.default_rng(5)), scale=(0.1, 0.2, 0.3))
    world.add_mesh("tile", mesh, scale=0.05)
    # roll-pitch-yaw is singular at a pitch of 90 degrees
    world.add_box("wall", (1.0, 0.1, 1.0), ((0, 0, 0), (0.3, np.pi / 2, -0.2)))
    path = tmp_path / "scene.json"
    world.to_file(path)
    entries = json.loads(path.read_text())["obstacles"]
    assert [e["name"] for e in entries] == list(world.names)
    assert entries[4]["path"] == "meshes/cube.stl" and entries[5]["scale"] == 0.05
    assert entries[0]["type"] == "box" and "rpy" in entries[0]

    back = World.from_file(path)
    assert_same_obstacles(world, back)
    # coal's bounding box of the loaded mesh is the cube times the scale
    crate = back["crate"].shape()
    assert isinstance(crate, coal.BVHModelBase) and crate.num_tris == 12
    crate.computeLocalAABB()
    np.testing.assert_allclose(crate.aabb_local.min_, [-0.05, -0.1, -0.15], atol=1e-12)
    np.testing.assert_allclose(crate.aabb_local.max_, [0.05, 0.1, 0.15], atol=1e-12)
    # a second trip writes the same file
    back.to_file(tmp_path / "again.json")
    assert_same_obstacles(World.from_file(tmp_path / "again.json"), world)


def test_a_hand_written_file(tmp_path):
    write_cube_stl(tmp_path / "cube.stl", half=1.0)
    (tmp_path / "scenes").mkdir()
    path = tmp_path / "scenes" / "shelf.json"
    half_turn_z = [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]  # 90 degrees about z
    path.write_text(
        json.dumps(
            {
                "obstacles": [
                    {"name": "board", "type": "box", "size": [0.6, 0.3, 0.02]},
                    {
                        "name": "pole",
                        "type": "cylinder",
                        "radius": 0.01,
                        "length": 0.5,
                        "position": [1, 2, 3],
                        "quaternion": half_turn_z,
                    },
                    {"name": "bin", "type": "mesh", "path": "../cube.stl", "rpy": [0, 0, 0.5]},
                ]
            }
        )
    )
    world = World.from_file(path)
    assert world.names == ("board", "pole", "bin")
    assert world["board"].placement == pin.SE3.Identity()
    pole = world["pole"].placement
    np.testing.assert_allclose(pole.translation, [1, 2, 3])
    np.testing.assert_allclose(pole.rotation, pin.rpy.rpyToMatrix(0, 0, np.pi / 2), atol=1e-15)
    assert world["bin"].path == str(tmp_path / "cube.stl") and world["bin"].size == (1.0,)
    np.testing.assert_allclose(world["bin"].placement.rotation, pin.rpy.rpyToMatrix(0, 0, 0.5))


TABLE_URDF = """<?xml version="1.0"?>
<robot name="table">
  <link name="floor"/>
  <link name="top">
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0.3"/>
      <geometry><box size="1.0 0.6 0.04"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.3 0.1 0.06"/>
      <geometry><mesh filename="cube.stl" scale="0.1 0.1 0.2"/></geometry>
    </collision>
  </link>
  <link name="leg">
    <collision>
      <origin xyz="0 0 -0.35"/>
      <geometry><cylinder radius="0.03" length="0.7"/></geometry>
    </collision>
  </link>
  <joint name="floor_top" type="fixed">
    <parent link="floor"/><child link="top"/>
    <origin xyz="0.5 0 0.7" rpy="0 0 0.2"/>
  </joint>
  <joint name="top_leg" type="fixed">
    <parent link="top"/><child link="leg"/>
    <origin xyz="0.4 0.25 0" rpy="0.1 0 0"/>
  </joint>
</robot>
"""


def test_from_urdf_places_every_collision_geometry(tmp_path):
    write_cube_stl(tmp_path / "cube.stl")
    (tmp_path / "table.urdf").write_text(TABLE_URDF)
    base = pin.SE3(pin.rpy.rpyToMatrix(0, 0, -0.5), np.array([1.0, 2.0, 0.0]))
    world = World.from_urdf(tmp_path / "table.urdf", placement=base)
    assert world.names == ("top/0", "top/1", "leg/0")

    def se3(xyz, rpy=(0, 0, 0)):
        return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz, dtype=float))

    top = base * se3([0.5, 0, 0.7], [0, 0, 0.2])
    leg = top * se3([0.4, 0.25, 0], [0.1, 0, 0])
    expected = {
        "top/0": ("box", (1.0, 0.6, 0.04), top * se3([0, 0, 0.02], [0, 0, 0.3])),
        "top/1": ("mesh", (0.1, 0.1, 0.2), top * se3([0.3, 0.1, 0.06])),
        "leg/0": ("cylinder", (0.03, 0.7), leg * se3([0, 0, -0.35])),
    }
    for obstacle in world:
        kind, size, placement = expected[obstacle.name]
        assert (obstacle.kind, obstacle.size) == (kind, pytest.approx(size))
        np.testing.assert_allclose(
            obstacle.placement.homogeneous, placement.homogeneous, atol=1e-12
        )
    assert world["top/1"].path == str(tmp_path / "cube.stl")
    # the foot of the leg (tilted by 0.1 rad about x, 0.7 long, hanging from the top at
    # height 0.7) is at the height 0.7 (1 - cos 0.1) above the base's floor
    foot = world["leg/0"].placement.act(np.array([0.0, 0.0, -0.35]))
    assert abs(base.actInv(foot)[2] - 0.7 + 0.7 * np.cos(0.1)) < 1e-12


def test_reading_a_file_or_urdf_that_is_missing():
    with pytest.raises(pinik.InvalidWorldError, match="nowhere.json"):
        World.from_file("/nowhere.json")
    with pytest.raises(pinik.InvalidWorldError, match="nowhere.urdf"):
        World.from_urdf("/nowhere.urdf")


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda w: w.add_box("b", (1.0, -0.1, 1.0)), "'b'.*positive"),
        (lambda w: w.add_box("b", (1.0, 1.0)), "'b'.*box size"),
        (lambda w: w.add_sphere("s", 0.0), "'s'.*positive"),
        (lambda w: w.add_sphere("s", float("nan")), "'s'.*finite"),
        (lambda w: w.add_cylinder("c", 0.1, float("inf")), "'c'.*finite"),
        (lambda w: w.add_capsule("c", -0.1, 0.2), "'c'.*positive"),
        (lambda w: w.add_sphere("s", "big"), "'s'.*numbers"),
        (lambda w: w.add_sphere("s", 0.1, np.diag([2.0, 1.0, 1.0, 1.0])), "'s'.*not a rotation"),
        (lambda w: w.add_sphere("s", 0.1, np.diag([1.0, 1.0, -1.0, 1.0])), "'s'.*not a rotation"),
        (lambda w: w.add_sphere("s", 0.1, ((0, 0, 0), np.ones((3, 3)))), "'s'.*not a rotation"),
        (lambda w: w.add_sphere("s", 0.1, (0.0, float("nan"), 0.0)), "'s'.*finite"),
        (lambda w: w.add_sphere("s", 0.1, np.eye(3)), "'s'.*not a placement"),
        (lambda w: w.add_sphere("s", 0.1, np.ones((4, 4))), "'s'.*last row"),
        (lambda w: w.add_mesh("m", "/no/such/mesh.stl"), "'m'.*does not exist"),
        (lambda w: w.add_box("table", (1, 1, 1)), "'table' is already in the world"),
        (lambda w: w.add_box("", (1, 1, 1)), "non-empty name"),
        (lambda w: w.remove("door"), "no obstacle called 'door'.*table"),
        (lambda w: w["door"], "no obstacle called 'door'"),
        (lambda w: Obstacle("o", "cone", (1.0,), None), "unknown kind 'cone'"),
        (lambda w: Obstacle("o", "box", (1.0, 1.0, 1.0), None, "/a.stl"), "no mesh path"),
        (lambda w: w.add(("box", 1.0)), "Obstacle objects"),
    ],
)
def test_bad_input_raises(make, match):
    world = World()
    world.add_box("table", (1.0, 0.6, 0.04))
    with pytest.raises(pinik.InvalidWorldError, match=match):
        make(world)
    assert world.names == ("table",)


def test_a_mesh_coal_cannot_load(tmp_path):
    bad = tmp_path / "bad.stl"
    bad.write_text("not a mesh at all, not even close to one; " * 4)
    with pytest.raises(pinik.InvalidWorldError, match="coal cannot load"):
        World().add_mesh("m", bad)


@pytest.mark.parametrize(
    "text, match",
    [
        ("{not json", "is not JSON"),
        ('{"things": []}', "must hold"),
        ('{"obstacles": [{"name": "x", "type": "cone"}]}', "obstacle 0 \\('x'\\).*'cone'"),
        ('{"obstacles": [{"name": "x", "type": "sphere"}]}', "obstacle 0.*field 'radius'"),
        ('{"obstacles": [{"type": "sphere", "radius": 1}]}', "obstacle 0.*field 'name'"),
        ('{"obstacles": [{"name": "x", "type": "sphere", "radius": 1, "raduis": 1}]}', "raduis"),
        ('{"obstacles": [{"name": "x", "type": "box", "size": [1, 1, -1]}]}', "positive"),
        ('{"obstacles": [{"name": "x", "type": "mesh", "path": "gone.stl"}]}', "gone.stl"),
        (
            '{"obstacles": [{"name": "x", "type": "sphere", "radius": 1, "rpy": [0, 0, 0],'
            ' "quaternion": [0, 0, 0, 1]}]}',
            "not both",
        ),
        (
            '{"obstacles": [{"name": "x", "type": "sphere", "radius": 1,'
            ' "quaternion": [0, 0, 0, 2]}]}',
            "unit length",
        ),
        (
            '{"obstacles": [{"name": "x", "type": "sphere", "radius": 1},'
            ' {"name": "x", "type": "sphere", "radius": 2}]}',
            "obstacle 1 \\('x'\\).*already",
        ),
        ('{"obstacles": [3]}', "obstacle 0.*JSON object"),
    ],
)
def test_a_bad_world_file_names_the_file_and_the_entry(tmp_path, text, match):
    path = tmp_path / "bad_world.json"
    path.write_text(text)
    with pytest.raises(pinik.InvalidWorldError, match="bad_world.json") as error:
        World.from_file(path)
    assert error.match(match)


def test_writing_to_a_folder_that_does_not_exist(world, tmp_path):
    with pytest.raises(pinik.OutputPathError, match="world file"):
        world.to_file(tmp_path / "missing" / "scene.json")
