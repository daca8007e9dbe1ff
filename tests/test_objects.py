"""Graspable shapes, their parsing, and fingertip goals on their surfaces."""

from dataclasses import replace

import coal
import numpy as np
import pinocchio as pin
import pytest
from grasp_check import hand

import pinik
from pinik.collision.shapes import Box, Cylinder, Sphere, parse_object
from pinik.hands.goals import fingertip_radius, grasp_goals


def test_parse_object():
    assert parse_object("cylinder:0.03,0.12") == Cylinder(radius=0.03, length=0.12)
    assert parse_object("box:0.1,0.2,0.3").size == (0.1, 0.2, 0.3)
    assert isinstance(parse_object("sphere:0.04").geometry(), coal.Sphere)
    with pytest.raises(pinik.PinikError, match="cylinder:RADIUS"):
        parse_object("cone:1,2")
    with pytest.raises(pinik.PinikError, match="bad numbers"):
        parse_object("box:a,b,c")
    with pytest.raises(pinik.PinikError, match="positive"):
        Box(size=(0.1, -0.1, 0.1))


@pytest.mark.parametrize(
    "obj", [Cylinder(radius=0.03, length=0.15), Box(size=(0.05, 0.07, 0.12)), Sphere(radius=0.05)]
)
def test_goals_sit_a_pad_radius_off_the_surface(obj):
    """The distance (coal) from each goal to the shape is that digit's fingertip radius."""
    h = hand("human_hand")
    placed = replace(
        obj, placement=pin.SE3(pin.rpy.rpyToMatrix(0.2, 0, 0.4), np.array([0.3, 0.1, 0.2]))
    )
    thumb, fingers = grasp_goals(placed, h, spacing=0.015 if isinstance(obj, Sphere) else None)
    point = coal.Sphere(1e-9)
    M = placed.placement
    for tip, goal in zip(h.tips, np.vstack([thumb, fingers])):
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        d = coal.distance(
            placed.geometry(),
            coal.Transform3s(M.rotation, M.translation),
            point,
            coal.Transform3s(np.eye(3), goal),
            request,
            result,
        )
        # on a sphere the goal is offset horizontally, not along the normal: away from
        # the equator the pad sits closer than its radius (up to 0.75 mm here; under
        # the 1 mm contact tolerance, more than the polish's 0.5 mm press)
        slack = 1e-3 if isinstance(obj, Sphere) else 1e-6
        assert d == pytest.approx(fingertip_radius(h, tip), abs=slack)
        assert d <= fingertip_radius(h, tip) + 1e-6


def test_grasp_goal_layout_and_errors():
    h = hand("human_hand")
    thumb, fingers = grasp_goals(Cylinder(radius=0.03, length=0.15), h)
    assert fingers.shape == (4, 3)
    assert np.linalg.norm(thumb[:2]) == pytest.approx(0.03 + 0.009, abs=1e-9)
    assert thumb[1] > 0 and np.all(fingers[:, 1] < 0)  # thumb on +y, fingers opposite
    assert fingers[0, 2] > fingers[-1, 2]  # index highest, little lowest
    with pytest.raises(pinik.PinikError, match="more than the object"):
        grasp_goals(Cylinder(radius=0.03, length=0.03), h)
    with pytest.raises(pinik.PinikError, match="horizontal"):
        grasp_goals(Cylinder(), h, side=(0, 0, 1))
