"""The hand's collision checker: its pair filter, verdicts and proximities."""

import coal
import numpy as np
import pinocchio as pin
import pytest
from grasp_check import hand, independent

from pinik.collision.hand import HandCollisions
from pinik.collision.selfpairs import moving_pairs
from pinik.collision.shapes import Sphere


def _joint(h, name):
    return h.model.joints[h.model.getJointId(name)].idx_q


@pytest.mark.parametrize("name", ["human_hand", "paper_hand", "allegro"])
def test_pair_filter_matches_the_urdf_link_tree(name):
    """The library's pairs are those chosen from the URDF's links (rigid bodies, neighbours)."""
    h = hand(name)
    ref = independent(h.name)
    objs = h.collision_model.geometryObjects

    def link(k):
        return h.model.frames[objs[k].parentFrame].name

    ours = {tuple(sorted((link(a), link(b)))) for a, b in moving_pairs(h.model, h.collision_model)}
    theirs = {tuple(sorted((ref.link_of(a), ref.link_of(b)))) for a, b in ref.pairs}
    assert ours == theirs
    assert h.collisions.pairs == len(moving_pairs(h.model, h.collision_model))


def test_looping_finger_is_a_collision():
    h = hand("human_hand")
    checker = HandCollisions(h.model, h.collision_model)
    q = h.neutral()
    assert checker.check(q).free and checker.free(q)
    for n in ("index_mcp", "index_pip", "index_dip"):
        q[_joint(h, n)] = h.upper[_joint(h, n)]  # curled through the palm
    report = checker.check(q)
    assert not report.free and any("index" in a or "index" in b for a, b, _ in report.collisions)
    assert not checker.free(q)
    assert not independent(h.name).check(h, q, pin.SE3.Identity(), np.zeros((5, 3))).collision_free


def test_proximities_name_joints_and_the_object():
    h = hand("human_hand")
    q = h.neutral()
    tip = h.fingertips(q)[1]
    ball = Sphere(radius=0.01)
    placement = pin.SE3(np.eye(3), tip + np.array([0.0, 0.0, 0.0185]))  # 0.5 mm off the pad
    close = h.collisions.near(q, 3e-3, ball.geometry(), placement)
    on_object = [p for p in close if p.on_object]
    assert on_object and all(p.joint2 == 0 for p in on_object)
    index_tip_joint = int(h.model.frames[h.tip_ids[1]].parentJoint)
    nearest = min(on_object, key=lambda p: p.distance)
    assert nearest.joint1 == index_tip_joint
    assert 0.0 < nearest.distance < 3e-3
    assert np.linalg.norm(nearest.point2 - nearest.point1) == pytest.approx(
        nearest.distance, abs=1e-9
    )


def _three_link_arm():
    """A planar 3R arm (links 0.2 m) with spheres: two on one link, some on adjacent links.

    Geometries: 0 the base (joint 0), 1 on link 1 at 0.15 m, 2 and 3 on link 2 at its
    joint and 2 cm out (they overlap each other and link 1's), 4 on link 3 at 0.15 m.
    """
    model = pin.Model()
    step = pin.SE3(np.eye(3), np.array([0.2, 0.0, 0.0]))
    parent = 0
    for k in range(3):
        parent = model.addJoint(
            parent, pin.JointModelRZ(), step if k else pin.SE3.Identity(), f"j{k + 1}"
        )
        model.appendBodyToJoint(parent, pin.Inertia.FromSphere(1.0, 0.05), pin.SE3.Identity())
    geometry = pin.GeometryModel()
    for name, joint, x in (
        ("base", 0, 0.0),
        ("l1", 1, 0.15),
        ("l2a", 2, 0.0),
        ("l2b", 2, 0.02),
        ("l3", 3, 0.15),
    ):
        at = pin.SE3(np.eye(3), np.array([x, 0.0, 0.0]))
        geometry.addGeometryObject(pin.GeometryObject(name, joint, at, coal.Sphere(0.05)))
    return model, geometry


def _coal_distances(model, geometry, q):
    """Signed distance of every pair of geometries at ``q``, from plain coal (no pair filter)."""
    data, gdata = model.createData(), geometry.createData()
    pin.updateGeometryPlacements(model, data, geometry, gdata, q)
    objs, out = geometry.geometryObjects, {}
    for a in range(len(objs)):
        for b in range(a + 1, len(objs)):
            Ma, Mb = gdata.oMg[a], gdata.oMg[b]
            out[(a, b)] = coal.distance(
                objs[a].geometry,
                coal.Transform3s(Ma.rotation, Ma.translation),
                objs[b].geometry,
                coal.Transform3s(Mb.rotation, Mb.translation),
                coal.DistanceRequest(),
                coal.DistanceResult(),
            )
    return out


def test_skip_rule_drops_one_link_and_adjacent_pairs_and_checks_the_rest():
    """Pairs on one link and on adjacent links are not checked; other overlaps are collisions."""
    model, geometry = _three_link_arm()
    joints = [int(o.parentJoint) for o in geometry.geometryObjects]

    def adjacent(a, b):
        return model.parents[joints[a]] == joints[b] or model.parents[joints[b]] == joints[a]

    expected = {
        (a, b)
        for a in range(5)
        for b in range(a + 1, 5)
        if joints[a] != joints[b] and not adjacent(a, b)
    }
    assert set(moving_pairs(model, geometry)) == expected == {(0, 2), (0, 3), (0, 4), (1, 4)}
    checker = HandCollisions(model, geometry)
    q = np.zeros(3)
    coal_free = _coal_distances(model, geometry, q)
    assert coal_free[(2, 3)] < 0 and coal_free[(1, 2)] < 0  # one link, adjacent: overlapping
    assert min(coal_free[p] for p in expected) > 0
    assert checker.free(q) and checker.check(q).free  # ... and not checked
    folded = np.array([0.0, np.pi, np.pi])  # link 3 folded back onto link 1
    coal_folded = _coal_distances(model, geometry, folded)
    overlapping = {p for p in expected if coal_folded[p] < -checker.tolerance}
    assert overlapping == {(1, 4)}
    report = checker.check(folded)
    assert not checker.free(folded) and not report.free
    assert {(a, b) for a, b, _ in report.collisions} == {("l1", "l3")}
    (distance,) = [d for *_, d in report.collisions]
    assert distance == pytest.approx(coal_folded[(1, 4)], abs=1e-9)
