"""Grasps: every answer re-checked independently (plain Pinocchio FK, coal distances)."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from grasp_check import assert_valid_grasp, hand, independent, reachable_goals

import pinik
from pinik.collision.shapes import Box, Cylinder, Sphere
from pinik.core.stream import Stream
from pinik.hands.goals import grasp_goals
from pinik.hands.grasp import Grasper, grasp, virtual_wrists


@pytest.mark.parametrize("name", ["human_hand", "paper_hand", "allegro"])
def test_grasp_reachable_goals(name):
    h = hand(name)
    for seed in range(4):
        tips = reachable_goals(h, seed)
        g = grasp(h, tips[0], tips[1:], seed=seed)
        assert g.reached and g.collision_free, (seed, g.fingertip_errors, g.collisions)
        assert np.allclose(g.goals, tips)
        assert_valid_grasp(h, g)


def test_grasp_is_deterministic():
    h = hand("human_hand")
    tips = reachable_goals(h, 7)
    a, b = grasp(h, tips[0], tips[1:], seed=3), grasp(h, tips[0], tips[1:], seed=3)
    assert np.array_equal(a.q, b.q) and np.allclose(a.wrist.homogeneous, b.wrist.homogeneous)
    assert a.stats == b.stats
    assert_valid_grasp(h, a)


def test_impossible_grasp_returns_the_closest_posture():
    h = hand("human_hand")
    thumb = np.array([0.0, 0.0, 0.0])
    fingers = np.array([[0.6, 0.03 - 0.02 * k, 0.0] for k in range(4)])  # 60 cm from the thumb
    g = grasp(h, thumb, fingers, seed=0, restarts=2)
    assert not g.reached and g.collision_free
    assert g.stats.restarts == 2 and g.stats.fallback_searches >= 1
    assert_valid_grasp(h, g)
    # the closest posture stretches the hand: fingertips as far from the thumb as the hand allows,
    # and the errors (thumb included) share what is missing: 60 cm less the hand's span
    tips = h.fingertips(g.q, g.wrist)
    spread = np.linalg.norm(tips[1:] - tips[0], axis=1)
    assert spread.min() > 0.12
    gap = np.linalg.norm(fingers.mean(axis=0) - thumb) - spread.mean()
    assert g.fingertip_errors[0] + g.fingertip_errors[1:].mean() == pytest.approx(gap, rel=0.05)


PLACEMENT = pin.SE3(pin.rpy.rpyToMatrix(0.2, 0, 0.4), np.array([0.3, 0.1, 0.2]))


@pytest.mark.parametrize(
    "obj",
    [
        Cylinder(radius=0.03, length=0.15),
        Cylinder(radius=0.02, length=0.12),
        Box(size=(0.05, 0.05, 0.12)),
    ],
)
@pytest.mark.parametrize("name", ["human_hand", "allegro"])
def test_object_grasps_touch_without_penetrating(name, obj):
    h = hand(name)
    placed = replace(obj, placement=PLACEMENT)
    thumb, fingers = grasp_goals(placed, h)
    g = grasp(h, thumb, fingers, obj=placed, seed=0)
    assert g.reached and g.collision_free
    check = assert_valid_grasp(h, g, placed)
    assert check.min_distance < 1e-3  # the pads touch the object


def test_unreachable_surface_goals_give_a_collision_free_closest_posture():
    h = hand("human_hand")
    ball = Sphere(radius=0.045)
    thumb, fingers = grasp_goals(ball, h)
    g = grasp(h, thumb, fingers, obj=ball, seed=0, restarts=3)
    assert g.collision_free
    assert g.max_error < 5e-3
    assert_valid_grasp(h, g, ball)


def _wall_ahead(h, q, depth):
    """A big box 5 mm beyond the pads of the posture ``q``, and goals ``depth`` [m] inside it."""
    tips = h.fingertips(q)
    near_face = tips[:, 2].max() + 0.015  # the pads' spheres are about 9 mm
    wall = Box(pin.SE3(np.eye(3), np.array([0.0, 0.0, near_face + 0.4])), (0.8, 0.8, 0.8))
    return wall, tips + [0.0, 0.0, depth]


def test_polish_into_an_object_is_cut_back_to_its_collision_free_part():
    """Goals 15 cm inside a wall: both fits press the pads in; the step is cut back."""
    h = hand("human_hand")
    q, wrist = h.neutral(), pin.SE3.Identity()
    wall, goals = _wall_ahead(h, q, 0.15)
    grasper = Grasper(h, goals, wall, 1e-4, Stream(0), None)
    assert independent(h.name).check(h, q, wrist, goals, wall).collision_free
    q2, w2, report = grasper.safe_polish(q, wrist)
    assert grasper.cut_backs == 1 and report.free
    check = independent(h.name).check(h, q2, w2, goals, wall)
    assert check.collision_free and check.in_limits
    # the part kept moves towards the goals, up to the wall
    assert check.errors.sum() < 5 * 0.15 - 0.05 and check.min_distance < 1e-3


def test_two_tips_on_one_goal_are_pushed_apart_by_the_clearance_residuals():
    """The fast fit puts the index pad into the middle one; with clearance they slide apart."""
    h = hand("human_hand")
    q, wrist = (
        np.clip(h.neutral() + 0.15 * (h.upper - h.lower), h.lower, h.upper),
        pin.SE3.Identity(),
    )
    tips = h.fingertips(q, wrist)
    goals = np.vstack([tips[0], tips[2], tips[2:]])  # index onto the middle finger's tip
    grasper = Grasper(h, goals, None, 1e-4, Stream(0), None)
    fast = grasper.polish(q, wrist, clearance=False)
    assert not independent(h.name).check(h, *fast, goals).collision_free
    q2, w2, report = grasper.safe_polish(q, wrist)
    assert report.free and grasper.cut_backs == 0
    check = independent(h.name).check(h, q2, w2, goals)
    assert check.collision_free and check.min_distance < 1e-3  # touching
    # the pads share the goal: each about a pad radius off it, the other tips on theirs
    assert check.errors[1] + check.errors[2] < 0.025
    assert check.errors[[0, 3, 4]].max() < 5e-3


def test_grasp_argument_errors():
    h = hand("human_hand")
    with pytest.raises(pinik.InvalidTargetError, match="shape"):
        grasp(h, [0, 0, 0], np.zeros((3, 3)))
    with pytest.raises(pinik.InvalidTargetError, match="NaN"):
        grasp(h, [0, np.nan, 0], np.zeros((4, 3)))
    with pytest.raises(pinik.InvalidArgumentError, match="pinik.Hand"):
        grasp("human_hand", [0, 0, 0], np.zeros((4, 3)))
    with pytest.raises(pinik.InvalidArgumentError, match="Box, Cylinder or Sphere"):
        grasp(h, [0, 0, 0], np.zeros((4, 3)), obj="cylinder")


def test_virtual_wrists_are_where_the_grasp_starts():
    h = hand("human_hand")
    tips = reachable_goals(h, 2)
    wrists = virtual_wrists(h, tips[0], tips[1:], seed=5)
    g = grasp(h, tips[0], tips[1:], seed=5)
    # the grasp's chain solution is one of the listed wrists (the first, if it was the first tried)
    start = g.virtual.chain.wrist(g.virtual.theta, tips[0])
    gaps = [np.linalg.norm(pin.log6(W.inverse() * start).vector) for W in wrists]
    assert min(gaps) < 1e-9
    if g.stats.candidates == 1:
        assert gaps[0] < 1e-9
    # and the wrist is where the thumb tip's chain puts it: the hand root of that posture
    q0 = g.virtual.chain.hand_configuration(h, g.virtual.theta)
    assert np.linalg.norm(h.fingertips(q0, start)[0] - tips[0]) < 1e-3


def test_wrist_ok_skips_the_wrists_it_rejects():
    h = hand("human_hand")
    tips = reachable_goals(h, 1)
    wrists = virtual_wrists(h, tips[0], tips[1:], seed=0)
    seen = []

    def not_the_first(W):
        seen.append(W)
        return len(seen) > 1

    g = grasp(h, tips[0], tips[1:], seed=0, wrist_ok=not_the_first)
    # the first candidate was asked about first, turned down, and its fingers never solved
    assert np.allclose(seen[0].homogeneous, wrists[0].homogeneous)
    assert g.stats.rejected >= 1 and not g.wrists_rejected
    start = g.virtual.chain.wrist(g.virtual.theta, tips[0])
    assert np.linalg.norm(pin.log6(wrists[0].inverse() * start).vector) > 1e-6
    if g.reached:
        assert_valid_grasp(h, g)
    # nothing accepted: no fingers are solved, and the answer says so
    none = grasp(h, tips[0], tips[1:], seed=0, wrist_ok=lambda W: False)
    assert none.wrists_rejected and not none.reached
    assert none.stats.rejected == len(wrists) and none.stats.polishes == 0
    assert none.to_dict()["wrists_rejected"] is True
    with pytest.raises(pinik.PinikError, match="wrist_ok"):
        grasp(h, tips[0], tips[1:], wrist_ok="yes")
