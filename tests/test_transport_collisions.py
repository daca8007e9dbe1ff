"""Grasp and transport against the data sets' tables, walked again with plain Pinocchio + coal.

The demo's tasks (a fast subset) are run as the demo runs them; every carried
configuration and the configurations interpolated between them are then
checked here with coal directly: the arm's and the hand's collision geometry
(the URDFs' <collision>, placed by Pinocchio), the held object as a coal
cylinder at its grasp in the arm's tip frame, and the table and floor as coal
boxes built from the data set's numbers. A task is either collision-free
(overlap <= 1 mm) with joint steps <= 0.25 rad, or says why it is impossible.
"""

import functools

import coal
import numpy as np
import pinocchio as pin
import pytest

import pinik
from pinik.apps.datasets import load_dataset, world_of
from pinik.apps.rig import attach_hand, base_bottom
from pinik.apps.transport import (
    bare_carrier,
    collision_report,
    likely_first,
    thumb_sides,
    transport,
)

OVERLAP = 1e-3
MAX_STEP = 0.25
SUB_STEP = 0.05  # [rad] between walked configurations


@functools.cache
def rig():
    return attach_hand(pinik.load_robot("paper_arm"), pinik.load_hand("human_hand"))


def _box(size, centre):
    return coal.Box(*size), coal.Transform3s(np.eye(3), np.asarray(centre, float))


def obstacles(data, floor):
    """Table (drawn top, 0.1 m wider than the area each side, down to the floor) and floor, in
    the arm's base frame, from the data set's numbers."""
    t = data.table
    top, thickness = t.height, t.height - floor
    into = data.base.inverse()
    out = []
    for size, centre in (
        ((t.size[0] + 0.2, t.size[1] + 0.2, thickness), (*t.center, top - thickness / 2)),
        ((4.0, 4.0, 0.05), (*data.base.translation[:2], floor - 0.025)),
    ):
        shape, M = _box(size, centre)
        placed = into * pin.SE3(M.getRotation(), M.getTranslation())
        out.append((shape, coal.Transform3s(placed.rotation, placed.translation)))
    return out


def signed_distance(a, Ma, b, Mb):
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    request.enable_signed_distance = True
    coal.distance(a, Ma, b, Mb, request, result)
    return result.min_distance


def walked(model, q):
    out = [q[0]]
    for a, b in zip(q[:-1], q[1:]):
        n = max(1, int(np.ceil(np.abs(pin.difference(model, a, b)).max() / SUB_STEP)))
        out += [pin.interpolate(model, a, b, k / n) for k in range(1, n + 1)]
    return out


def independent_walk(res, data, floor):
    """Worst overlaps [m] by pair kind over every walked configuration, and the largest step."""
    r = rig()
    model, geom = r.model, r.collision_model
    mdata, gdata = model.createData(), geom.createData()
    n_arm = r.arm.geometry("collision").ngeoms
    world = obstacles(data, floor)
    cyl = coal.Cylinder(res.obj.radius, res.obj.length)
    tip = model.getFrameId(r.arm.tip)
    worst = {"arm/table": 0.0, "object/table": 0.0, "object/arm": 0.0}
    configurations = walked(r.arm.model, np.asarray(res.path.q))
    for q_arm in configurations:
        q = np.concatenate([q_arm, res.grasp.q])
        pin.framesForwardKinematics(model, mdata, q)
        pin.updateGeometryPlacements(model, mdata, geom, gdata, q)
        M = mdata.oMf[tip] * res.carry_tool
        Mo = coal.Transform3s(M.rotation, M.translation)
        for k, o in enumerate(geom.geometryObjects):
            Mk = coal.Transform3s(gdata.oMg[k].rotation, gdata.oMg[k].translation)
            if o.parentJoint != 0:  # the base stands on the floor
                for shape, Mw in world:
                    d = signed_distance(o.geometry, Mk, shape, Mw)
                    worst["arm/table"] = max(worst["arm/table"], -d)
            if k < n_arm:  # the object against the arm's links (not the fingers holding it)
                d = signed_distance(cyl, Mo, o.geometry, Mk)
                worst["object/arm"] = max(worst["object/arm"], -d)
        for shape, Mw in world:
            worst["object/table"] = max(worst["object/table"], -signed_distance(cyl, Mo, shape, Mw))
    steps = [
        np.abs(pin.difference(r.arm.model, a, b)).max()
        for a, b in zip(res.path.q[:-1], res.path.q[1:])
    ]
    return worst, max(steps), len(configurations)


def run_task(name, index):
    data = load_dataset(name)
    floor = data.base.translation[2] + base_bottom(rig().arm)
    world = world_of(data, floor=floor, base_frame=True)
    obj = pinik.Cylinder(radius=0.03, length=data.object_height)
    points = data.in_base_frame(data.trajectory(index).points)
    return data, floor, transport(rig(), obj, points, world=world, seed=index)


@pytest.mark.parametrize("name, index", [("I", 3), ("I", 4), ("II", 4), ("II", 0)])
def test_tasks_are_collision_free_or_say_why(name, index):
    data, floor, res = run_task(name, index)
    if not res.ok:
        assert res.failed in ("grasp", "arm", "path")
        assert res.reason and len(res.reason) > 10
        return
    assert res.path.all_reached
    worst, step, count = independent_walk(res, data, floor)
    assert worst["arm/table"] <= OVERLAP, worst
    assert worst["object/table"] <= OVERLAP, worst
    assert worst["object/arm"] <= OVERLAP, worst
    assert step <= MAX_STEP
    # pinik's own report walks the same configurations and agrees on the overlaps
    report = collision_report(rig(), res)
    assert report.configurations == count
    assert report.max_joint_step == pytest.approx(step)
    assert report.free()
    assert report.overlaps["object-world"] == pytest.approx(worst["object/table"], abs=1e-6)
    # the object is carried along the trajectory, upright
    for p, M in zip(res.points, res.object_placements(rig())):
        assert np.linalg.norm(M.translation - p) < 1e-5
        assert M.rotation[:, 2] @ [0, 0, 1] > np.cos(1e-5)


def test_world_of_matches_the_drawn_table_and_the_floor():
    data = load_dataset("II")
    world = world_of(data, floor=-0.1)
    assert world.names == ("table", "floor")
    table = world["table"].shape()
    assert np.allclose(2 * np.array(table.halfSide), [0.6, 0.6, 0.1])
    # a point just above the table top is outside it, just below inside
    objs = world.geometry_objects()
    top = objs[0].placement.translation[2] + table.halfSide[2]
    assert top == pytest.approx(data.table.height)
    based = world_of(data, floor=-0.1, base_frame=True).geometry_objects()
    M = data.base * based[0].placement
    assert np.allclose(M.homogeneous, objs[0].placement.homogeneous)
    with pytest.raises(pinik.PinikError, match="floor"):
        world_of(data, floor=0.5)


def test_a_grasp_reachable_only_in_collision_is_reported():
    # a trajectory that starts inside the table: every grasp puts the hand in it
    data = load_dataset("I")
    floor = base_bottom(rig().arm)
    world = world_of(data, floor=floor, base_frame=True)
    points = np.array([[0.45, 0.0, -0.02], [0.45, 0.05, -0.02]])
    obj = pinik.Cylinder(radius=0.03, length=0.1)
    res = transport(rig(), obj, points, world=world, seed=0, sides=[(0.0, 1.0, 0.0)])
    assert not res.ok and res.failed in ("arm", "path")
    assert "collision" in res.reason or "collides" in res.reason


def test_bare_carrier_is_the_arm_and_the_carpus():
    r = rig()
    bare = bare_carrier(r)
    carpus = [o.name for o in r.hand.collision_model.geometryObjects if o.parentJoint == 0]
    arm = [o.name for o in r.arm.geometry("collision").geometryObjects]
    assert [o.name for o in bare.geometry("collision").geometryObjects] == arm + carpus
    # at any arm configuration its shapes are where the joined arm+hand model puts them
    q_arm = r.arm.random_configuration(np.random.default_rng(3))
    q = r.configuration(q_arm, r.hand.neutral())
    mdata, gdata = r.model.createData(), r.collision_model.createData()
    pin.updateGeometryPlacements(r.model, mdata, r.collision_model, gdata, q)
    geom = bare.geometry("collision")
    bdata, bgeom = bare.model.createData(), geom.createData()
    pin.updateGeometryPlacements(bare.model, bdata, geom, bgeom, q_arm)
    for k, o in enumerate(geom.geometryObjects):
        j = r.collision_model.getGeometryId(o.name)
        assert np.allclose(bgeom.oMg[k].homogeneous, gdata.oMg[j].homogeneous, atol=1e-12)
    assert bare.tip == r.arm.tip


def test_sides_are_reordered_never_dropped():
    data = load_dataset("I")
    floor = data.base.translation[2] + base_bottom(rig().arm)
    world = world_of(data, floor=floor, base_frame=True)
    points = data.in_base_frame(data.trajectory(0).points)
    held = pinik.Cylinder(pin.SE3(np.eye(3), points[0]), 0.03, data.object_height)
    sides = thumb_sides(points)
    order = likely_first(rig(), held, sides, world, 0)
    assert len(order) == len(sides)
    assert sorted(map(tuple, order)) == sorted(map(tuple, sides))
