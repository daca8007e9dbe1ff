"""The family of shapes: coal geometry against each shape's size, the dict form, the drawing."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import ClassVar

import coal
import numpy as np
import pinocchio as pin
import pytest

import pinik
from pinik.collision.shapes import (
    SHAPES,
    Box,
    Capsule,
    Cylinder,
    Mesh,
    Shape,
    Solid,
    Sphere,
    solid_from_dict,
)
from pinik.collision.world import Obstacle, World
from pinik.viz import Scene


def write_cube_obj(path) -> str:
    """A unit cube (-0.5 .. 0.5 on each axis) as an OBJ file; returns its path."""
    corners = [(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]
    faces = [
        (1, 3, 4, 2),  # x = -0.5
        (5, 6, 8, 7),  # x = +0.5
        (1, 2, 6, 5),  # y = -0.5
        (3, 7, 8, 4),  # y = +0.5
        (1, 5, 7, 3),  # z = -0.5
        (2, 4, 8, 6),  # z = +0.5
    ]
    lines = [f"v {x} {y} {z}" for x, y, z in corners]
    for a, b, c, d in faces:
        lines += [f"f {a} {b} {c}", f"f {a} {c} {d}"]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def random_placement(rng: np.random.Generator) -> pin.SE3:
    rotation = pin.Quaternion(*rng.normal(size=4)).normalized().matrix()
    return pin.SE3(rotation, rng.uniform(-0.5, 0.5, 3))


def coal_distance(a, Ma: pin.SE3, b, Mb: pin.SE3) -> float:
    return coal.distance(
        a,
        coal.Transform3s(Ma.rotation, Ma.translation),
        b,
        coal.Transform3s(Mb.rotation, Mb.translation),
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )


def point_distance(kind: str, size: tuple[float, ...], local: np.ndarray) -> float:
    """Distance [m] from a point outside a shape (in the shape's frame) to its surface."""
    if kind in ("box", "mesh"):  # the mesh is a unit cube scaled by its size
        half = np.broadcast_to(np.asarray(size, dtype=float), (3,)) / 2
        return float(np.linalg.norm(np.maximum(np.abs(local) - half, 0.0)))
    if kind == "sphere":
        return float(np.linalg.norm(local)) - size[0]
    radius, length = size
    if kind == "cylinder":
        radial = max(np.hypot(local[0], local[1]) - radius, 0.0)
        axial = max(abs(local[2]) - length / 2, 0.0)
        return float(np.hypot(radial, axial))
    on_axis = np.array([0.0, 0.0, np.clip(local[2], -length / 2, length / 2)])
    return float(np.linalg.norm(local - on_axis)) - radius  # capsule


def shapes(tmp_path) -> list[Solid]:
    rng = np.random.default_rng(7)
    cube = write_cube_obj(tmp_path / "cube.obj")
    return [
        Box(random_placement(rng), (0.3, 0.2, 0.1)),
        Sphere(random_placement(rng), 0.12),
        Cylinder(random_placement(rng), 0.08, 0.3),
        Capsule(random_placement(rng), 0.05, 0.25),
        Mesh(random_placement(rng), cube, (0.2, 0.3, 0.4)),
    ]


def test_every_kind_is_in_the_registry():
    assert SHAPES == {
        "box": Box,
        "sphere": Sphere,
        "cylinder": Cylinder,
        "capsule": Capsule,
        "mesh": Mesh,
    }
    assert pinik.Box is Box and pinik.Cylinder is Cylinder and pinik.Sphere is Sphere
    assert all(issubclass(c, Shape) for c in (Box, Cylinder, Sphere))  # what a hand grasps
    assert not issubclass(Capsule, Shape) and not issubclass(Mesh, Shape)


def test_coal_geometry_agrees_with_the_size(tmp_path):
    """coal's distance from a probe sphere to each placed shape is the analytic one."""
    rng = np.random.default_rng(11)
    probe_radius = 0.02
    probe = coal.Sphere(probe_radius)
    for solid in shapes(tmp_path):
        geometry = solid.geometry()
        checked = 0
        while checked < 25:
            point = solid.placement.act(rng.uniform(-0.6, 0.6, 3))
            local = solid.placement.actInv(point)
            expected = point_distance(solid.kind, solid.size, local) - probe_radius
            if expected < 0.01:  # touching or inside: the probe must be outside
                continue
            got = coal_distance(geometry, solid.placement, probe, pin.SE3(np.eye(3), point))
            assert got == pytest.approx(expected, abs=1e-6), (solid.kind, local)
            checked += 1


def test_two_placed_shapes_of_a_kind_are_as_far_apart_as_their_sizes_say():
    """Side by side, on parallel axes: the gap between centres less the two half widths."""
    frame = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 1.1), np.array([0.1, -0.4, 0.7]))
    side = np.array([0.5, 0.0, 0.0])  # in the common frame
    pairs = [
        (Box(frame, (0.2, 0.3, 0.4)), Box(frame, (0.1, 0.5, 0.2)), 0.5 - 0.1 - 0.05),
        (Sphere(frame, 0.1), Sphere(frame, 0.15), 0.5 - 0.25),
        (Cylinder(frame, 0.1, 0.3), Cylinder(frame, 0.05, 0.2), 0.5 - 0.15),
        (Capsule(frame, 0.1, 0.3), Capsule(frame, 0.12, 0.1), 0.5 - 0.22),
    ]
    for a, b, expected in pairs:
        moved = frame * pin.SE3(np.eye(3), side)
        got = coal_distance(a.geometry(), frame, b.geometry(), moved)
        assert got == pytest.approx(expected, abs=1e-6), a.kind


@pytest.mark.parametrize("index", range(5))
def test_dict_form_round_trips(tmp_path, index):
    """to_dict, through JSON text and back: the same shape; the fields are the file format's."""
    solid = shapes(tmp_path)[index]
    entry = solid.to_dict()
    fields = {
        "box": {"size"},
        "sphere": {"radius"},
        "cylinder": {"radius", "length"},
        "capsule": {"radius", "length"},
        "mesh": {"path", "scale"},
    }[solid.kind]
    assert entry["type"] == solid.kind
    assert set(entry) - {"type", "position"} - fields in ({"rpy"}, {"quaternion"})
    np.testing.assert_allclose(entry["position"], solid.placement.translation)
    back = solid_from_dict(json.loads(json.dumps(entry)), tmp_path)
    assert type(back) is type(solid)
    assert back.size == pytest.approx(solid.size) and back.path == solid.path
    np.testing.assert_allclose(back.placement.homogeneous, solid.placement.homogeneous, atol=1e-12)
    if "rpy" in entry:
        rotation = pin.rpy.rpyToMatrix(np.array(entry["rpy"]))
        np.testing.assert_allclose(rotation, solid.placement.rotation, atol=1e-12)


def test_dict_form_of_a_rotation_rpy_cannot_hold_is_a_quaternion():
    turned = pin.SE3(pin.rpy.rpyToMatrix(0.4, np.pi / 2, -0.3), np.zeros(3))
    entry = Cylinder(turned, 0.02, 0.1).to_dict()
    if "quaternion" in entry:  # at pitch pi/2 roll and yaw are one angle
        x, y, z, w = entry["quaternion"]
        np.testing.assert_allclose(pin.Quaternion(w, x, y, z).matrix(), turned.rotation)
    back = solid_from_dict(entry)
    np.testing.assert_allclose(back.placement.rotation, turned.rotation, atol=1e-12)


def test_dict_form_is_refused_with_reasons():
    with pytest.raises(pinik.InvalidWorldError, match="unknown or missing 'type'"):
        solid_from_dict({"type": "cone", "radius": 1.0})
    with pytest.raises(pinik.InvalidWorldError, match="unknown field.*radus"):
        solid_from_dict({"type": "sphere", "radus": 1.0})
    with pytest.raises(pinik.InvalidWorldError, match="needs the field 'length'"):
        solid_from_dict({"type": "capsule", "radius": 1.0})
    with pytest.raises(pinik.InvalidWorldError, match="all positive"):
        solid_from_dict({"type": "box", "size": [1.0, -1.0, 1.0]})


def test_a_grasp_object_is_an_obstacle_too(tmp_path):
    """An obstacle made of a grasp object is that object, in coal and in a world file."""
    cup = Cylinder(
        pin.SE3(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3), np.array([0.4, 0.0, 0.1])), 0.03, 0.1
    )
    world = World([Obstacle.of("cup", cup)])
    assert (world["cup"].kind, world["cup"].size) == ("cylinder", (0.03, 0.1))
    assert world["cup"].solid == cup
    world.to_file(tmp_path / "world.json")
    again = World.from_file(tmp_path / "world.json")["cup"].solid
    assert isinstance(again, Cylinder) and again.size == cup.size
    probe, at = coal.Sphere(0.01), pin.SE3(np.eye(3), np.array([0.5, 0.1, 0.2]))
    expected = point_distance("cylinder", cup.size, cup.placement.actInv(at.translation)) - 0.01
    got = coal_distance(
        World.from_file(tmp_path / "world.json")["cup"].shape(), again.placement, probe, at
    )
    assert got == pytest.approx(expected, abs=1e-6)


def test_drawings_have_the_shapes_sizes(tmp_path):
    """What a scene draws: meshcat's primitive of the same size, turned onto the shape's z."""
    box, sphere, cylinder, capsule, mesh = shapes(tmp_path)
    drawn, local = box.drawing()
    assert tuple(drawn.lengths) == pytest.approx(box.size)
    assert np.array_equal(local, np.eye(4))
    drawn, _ = sphere.drawing()
    assert drawn.radius == sphere.radius
    drawn, local = cylinder.drawing()
    assert (drawn.radiusTop, drawn.radiusBottom, drawn.height) == pytest.approx((0.08, 0.08, 0.3))
    np.testing.assert_allclose(local[:3, :3] @ [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], atol=1e-12)
    drawn, local = capsule.drawing()
    vertices = np.asarray(drawn.vertices, dtype=float)
    assert np.array_equal(local, np.eye(4))
    on_surface = [point_distance("capsule", capsule.size, v) for v in vertices]
    np.testing.assert_allclose(on_surface, 0.0, atol=1e-7)  # every vertex on it (float32)
    drawn, local = mesh.drawing()
    np.testing.assert_allclose(np.diag(local), [0.2, 0.3, 0.4, 1.0])


def test_a_new_kind_is_one_class(tmp_path, monkeypatch):
    """A kind written only here (an ellipsoid) works in worlds, files, Pinocchio and scenes."""

    @dataclass(frozen=True)
    class Ellipsoid(Solid):
        radii: tuple[float, float, float] = (0.1, 0.1, 0.1)

        kind: ClassVar[str] = "ellipsoid"
        size_form: ClassVar[str] = "(a, b, c) semi-axes [m]"
        size_counts: ClassVar[tuple[int, ...]] = (3,)
        file_fields: ClassVar[tuple[str, ...]] = ("radii",)

        @property
        def size(self):
            return self.radii

        @classmethod
        def from_size(cls, size, placement, path=None):
            return cls(placement, tuple(size))

        @classmethod
        def size_from_entry(cls, entry, folder):
            return tuple(entry["radii"]), None

        def size_entry(self):
            return {"radii": list(self.radii)}

        def geometry(self):
            return coal.Ellipsoid(*self.radii)

        def drawing(self):
            import meshcat.geometry as g

            return g.Ellipsoid(list(self.radii)), np.eye(4)

    monkeypatch.setitem(SHAPES, "ellipsoid", Ellipsoid)
    world = World([Obstacle("egg", "ellipsoid", (0.1, 0.2, 0.3), (0.5, 0.0, 0.0))])
    world.to_file(tmp_path / "egg.json")
    egg = World.from_file(tmp_path / "egg.json")["egg"]
    assert isinstance(egg.solid, Ellipsoid) and egg.size == (0.1, 0.2, 0.3)
    (obj,) = World([egg]).geometry_objects()
    assert isinstance(obj.geometry, coal.Ellipsoid)
    # on the ellipsoid's x axis the surface is 0.1 from the centre
    probe = pin.SE3(np.eye(3), np.array([0.8, 0.0, 0.0]))
    assert coal_distance(obj.geometry, obj.placement, coal.Sphere(0.05), probe) == pytest.approx(
        0.8 - 0.5 - 0.1 - 0.05, abs=1e-6
    )
    assert Scene().add_world(World([egg])) == ["world/egg"]


def test_the_grasp_box_and_the_search_box_are_two_names():
    """``pinik.Box`` is a grasp object; ``solve(box=)`` takes ``pinik.SearchBox``."""
    from pinik.core.box import Box as SearchBox

    assert pinik.SearchBox is SearchBox and pinik.SearchBox is not pinik.Box
    assert "SearchBox" in pinik.__all__
