"""The hand's collision checker: its pair filter, verdicts and proximities."""

import numpy as np
import pinocchio as pin
import pytest
from grasp_check import hand, independent

from pinik.collision.hand import HandCollisions, self_collision_pairs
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

    ours = {
        tuple(sorted((link(a), link(b))))
        for a, b in self_collision_pairs(h.model, h.collision_model)
    }
    theirs = {tuple(sorted((ref.link_of(a), ref.link_of(b)))) for a, b in ref.pairs}
    assert ours == theirs
    assert h.collisions.pairs == len(self_collision_pairs(h.model, h.collision_model))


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
