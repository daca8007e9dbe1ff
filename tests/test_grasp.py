"""Hands, the virtual shut chain, collisions and grasps."""

import functools

import numpy as np
import pinocchio as pin
import pytest

import pinik
from pinik.collision import HandCollisions
from pinik.grasp import grasp
from pinik.hand import load_hand
from pinik.objects import Box, Cylinder, Sphere, grasp_goals, parse_object
from pinik.virtual import aim_direction, virtual_chain


@functools.lru_cache(maxsize=None)
def hand(name):
    if name == "allegro":
        return load_hand("allegro_right_hand", thumb="link_15.0_tip")
    return load_hand(name)


def _joint(h, name):
    return h.model.joints[h.model.getJointId(name)].idx_q


def _reachable_goals(h, seed):
    """Fingertips of a random collision-free posture at a random wrist placement."""
    rng = np.random.default_rng(seed)
    checker = HandCollisions(h.model, h.collision_model)
    while True:
        q = h.lower + rng.uniform(0.05, 0.7, size=h.nq) * (h.upper - h.lower)
        if checker.check(q).min_distance >= 0:
            break
    wrist = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.2, size=3))
    return h.fingertips(q, wrist)


def test_human_hand_structure():
    h = hand("human_hand")
    assert h.nq == 20 and h.thumb == "thumb_tip"
    assert h.fingers == ("index_tip", "middle_tip", "ring_tip", "little_tip")
    assert [h.model.names[j] for j in h.palm_joints] == ["palm_arch"]
    assert len(h.digits["thumb_tip"].own) == 3
    assert all(len(h.digits[f].own) == 4 for f in h.fingers)
    assert hand("paper_hand").nq == 16


def test_load_hand_errors_name_the_frames():
    with pytest.raises(pinik.PinikError, match="link_15.0_tip"):
        load_hand("allegro_right_hand")  # no tip is called thumb: the message lists the tips
    with pytest.raises(pinik.FrameNotFoundError, match="thumb_tip"):
        load_hand("human_hand", thumb="thumbtip")
    with pytest.raises(pinik.UnknownRobotError):
        load_hand("no_such_hand")


@pytest.mark.parametrize("name", ["human_hand", "paper_hand", "allegro"])
def test_virtual_chain_matches_the_real_thumb(name):
    """Placing the hand at the chain's wrist with its thumb joints puts the real thumb tip on the chain's root."""
    h = hand(name)
    chain = virtual_chain(h)
    rng = np.random.default_rng(0)
    goal = np.array([0.1, -0.2, 0.3])
    for _ in range(10):
        theta = rng.uniform(chain.robot.lower, chain.robot.upper)
        q = chain.hand_configuration(h, theta)
        wrist = chain.wrist(theta, goal)
        assert np.allclose(h.fingertips(q, wrist)[0], goal, atol=1e-12)


def test_virtual_finger_is_the_mean_finger():
    """With every finger at the same joint values, the virtual fingertip is the mean of the real ones."""
    h = hand("human_hand")
    chain = virtual_chain(h)
    rng = np.random.default_rng(1)
    for _ in range(10):
        theta = rng.uniform(chain.robot.lower, chain.robot.upper)
        q = chain.hand_configuration(h, theta)
        flex = theta[-3:]
        for f in h.fingers:
            own = h.digits[f].own
            q[h.model.joints[own[0]].idx_q] = 0.0  # abduction: folded at zero in the virtual finger
            for j, v in zip(own[1:], flex):
                q[h.model.joints[j].idx_q] = v
        wrist = chain.wrist(theta, np.zeros(3))
        virtual_tip = chain.robot.fk(chain.robot.q_from_theta(theta)).translation
        assert np.allclose(h.fingertips(q, wrist)[1:].mean(axis=0), virtual_tip, atol=1e-12)


def test_aim_stick_points_to_the_last_finger_side():
    goals = np.array([[0.0, 0.03, 0.0], [0.0, 0.01, 0.01], [0.0, -0.01, 0.0], [0.0, -0.03, 0.02]])
    aim = aim_direction(goals, offsets=np.array([-0.03, -0.01, 0.01, 0.03]))
    assert aim @ [0, -1, 0] > 0.95


@pytest.mark.parametrize("name", ["human_hand", "paper_hand", "allegro"])
def test_grasp_reachable_goals(name):
    h = hand(name)
    for seed in range(4):
        tips = _reachable_goals(h, seed)
        g = grasp(h, tips[0], tips[1:], seed=seed)
        assert g.reached, (seed, g.fingertip_errors)
        # fingertip = wrist * FK(q), checked with Pinocchio
        assert np.allclose(h.fingertips(g.q, g.wrist), tips, atol=1e-4)
        assert np.all(g.q >= h.lower - 1e-12) and np.all(g.q <= h.upper + 1e-12)
        if name != "allegro":  # mesh geometry: coal gives no penetration depth to push out of
            assert g.collision_free


def test_grasp_is_deterministic():
    h = hand("human_hand")
    tips = _reachable_goals(h, 7)
    a, b = grasp(h, tips[0], tips[1:], seed=3), grasp(h, tips[0], tips[1:], seed=3)
    assert np.array_equal(a.q, b.q) and np.allclose(a.wrist.homogeneous, b.wrist.homogeneous)


def test_impossible_grasp_returns_the_closest_posture():
    h = hand("human_hand")
    thumb = np.array([0.0, 0.0, 0.0])
    fingers = np.array([[0.6, 0.03 - 0.02 * k, 0.0] for k in range(4)])  # 60 cm from the thumb
    g = grasp(h, thumb, fingers, seed=0, restarts=2)
    assert not g.reached and g.collision_free
    # the closest posture stretches the hand: fingertips as far from the thumb as the hand allows,
    # and the errors (thumb included) share what is missing: 60 cm less the hand's span
    tips = h.fingertips(g.q, g.wrist)
    spread = np.linalg.norm(tips[1:] - tips[0], axis=1)
    assert spread.min() > 0.12
    gap = np.linalg.norm(fingers.mean(axis=0) - thumb) - spread.mean()
    assert g.fingertip_errors[0] + g.fingertip_errors[1:].mean() == pytest.approx(gap, rel=0.05)


def test_looping_finger_is_a_collision():
    h = hand("human_hand")
    checker = HandCollisions(h.model, h.collision_model)
    q = h.neutral()
    assert checker.check(q).free
    for n in ("index_mcp", "index_pip", "index_dip"):
        q[_joint(h, n)] = h.upper[_joint(h, n)]  # curled through the palm
    report = checker.check(q)
    assert not report.free and any("index" in a or "index" in b for a, b, _ in report.collisions)
    assert not checker.free(q)


@pytest.mark.parametrize(
    "obj",
    [
        Cylinder(radius=0.03, length=0.15),
        Cylinder(radius=0.02, length=0.12),
        Box(size=(0.05, 0.05, 0.12)),
    ],
)
def test_object_grasps_touch_without_penetrating(obj):
    h = hand("human_hand")
    placed = type(obj)(
        **{
            **obj.__dict__,
            "placement": pin.SE3(pin.rpy.rpyToMatrix(0.2, 0, 0.4), np.array([0.3, 0.1, 0.2])),
        }
    )
    thumb, fingers = grasp_goals(placed, h)
    g = grasp(h, thumb, fingers, obj=placed, seed=0)
    assert g.reached and g.collision_free
    # the pads touch: each tip sits its fingertip radius off the surface
    checker = HandCollisions(h.model, h.collision_model)
    report = checker.check(g.q, placed.geometry(), g.wrist.actInv(placed.placement))
    assert report.free and report.min_distance < 1e-3  # in contact


def test_unreachable_surface_goals_give_a_collision_free_closest_posture():
    h = hand("human_hand")
    ball = Sphere(radius=0.045)
    thumb, fingers = grasp_goals(ball, h)
    g = grasp(h, thumb, fingers, obj=ball, seed=0, restarts=3)
    assert g.collision_free
    assert g.max_error < 5e-3


def test_grasp_goal_helpers_and_errors():
    h = hand("human_hand")
    thumb, fingers = grasp_goals(Cylinder(radius=0.03, length=0.15), h)
    assert fingers.shape == (4, 3)
    assert np.linalg.norm(thumb[:2]) == pytest.approx(0.03 + 0.009, abs=1e-9)
    assert fingers[0, 2] > fingers[-1, 2]  # index highest, little lowest
    assert isinstance(parse_object("cylinder:0.03,0.12"), Cylinder)
    with pytest.raises(pinik.PinikError, match="cylinder:RADIUS"):
        parse_object("cone:1,2")
    with pytest.raises(pinik.PinikError, match="more than the object"):
        grasp_goals(Cylinder(radius=0.03, length=0.03), h)
    with pytest.raises(pinik.InvalidTargetError, match="shape"):
        grasp(h, [0, 0, 0], np.zeros((3, 3)))
    with pytest.raises(pinik.InvalidTargetError, match="NaN"):
        grasp(h, [0, np.nan, 0], np.zeros((4, 3)))
