"""TrackOptions: track's keywords as one frozen value, checked before any search."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import pinik
from pinik.path.tunnel import TUNNEL_PRESETS

POINTS = np.linspace([0.35, -0.2, 0.1], [0.45, 0.2, 0.1], 8)


def _targets():
    return [pinik.Target.upright(p, axis=(0, 0, -1)) for p in POINTS]


def _tip_points(robot, q):
    """Tip positions of each configuration, by Pinocchio's own forward kinematics."""
    data = robot.model.createData()
    frame = robot.model.getFrameId(robot.tip)
    out = []
    for qi in q:
        pin.framesForwardKinematics(robot.model, data, qi)
        out.append(data.oMf[frame].translation.copy())
    return np.array(out)


def test_options_give_the_keywords_path_and_it_reaches_by_pinocchio(ur5):
    by_keywords = pinik.track(ur5, _targets(), k_best=3, seed=4, l_c=0.02)
    options = pinik.TrackOptions(k_best=3, seed=4, l_c=0.02)
    by_value = pinik.track(ur5, _targets(), options=options)
    assert by_value.all_reached
    np.testing.assert_array_equal(by_value.q, by_keywords.q)
    assert np.abs(_tip_points(ur5, by_value.q) - POINTS).max() <= 1e-6
    assert by_value.q.shape == (len(POINTS), ur5.nq)


def test_the_value_is_frozen_and_resolves_its_presets():
    options = pinik.TrackOptions(preset="paper", m=50.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.k_best = 2  # type: ignore[misc]
    assert options.settings.tolerance == pinik.PRESETS["paper"].tolerance
    assert options.params == dataclasses.replace(TUNNEL_PRESETS["paper"], m=50.0)
    assert options.collisions is None
    assert pinik.TrackOptions(k_best=3) == pinik.TrackOptions(k_best=3)
    assert dataclasses.replace(options, k_best=2).k_best == 2


@pytest.mark.parametrize(
    "keywords",
    [
        {"k_best": 0},
        {"seed": -1},
        {"time_limit": -1.0},
        {"preset": "fastest"},
        {"tunnel": "wide"},
        {"tunnel": 3},
        {"world": "table"},
        {"self_collision": True, "motion_step": 0.0},
    ],
)
def test_a_bad_value_is_refused_as_the_keyword_is(ur5, keywords):
    with pytest.raises(pinik.PinikError) as by_keyword:
        pinik.track(ur5, _targets(), **keywords)
    with pytest.raises(type(by_keyword.value)) as by_value:
        pinik.TrackOptions.of(**keywords)
    assert str(by_value.value) == str(by_keyword.value)


def test_options_and_keywords_together_are_refused(ur5):
    with pytest.raises(pinik.InvalidArgumentError, match="options= or track's keywords"):
        pinik.track(ur5, _targets(), seed=1, options=pinik.TrackOptions())
    with pytest.raises(pinik.InvalidArgumentError, match="TrackOptions"):
        pinik.track(ur5, _targets(), options={"seed": 1})


def test_collision_options_make_the_path_checks():
    world = pinik.World()
    world.add_box("table", size=(1.0, 1.0, 0.02), placement=pin.SE3(np.eye(3), np.zeros(3)))
    options = pinik.TrackOptions.of(world=world, clearance=0.01, motion_step=0.1)
    checks = options.collisions
    assert checks is not None
    assert checks.world is world and checks.self_collision and checks.clearance == 0.01
    assert checks.motion_step == 0.1
    alone = pinik.TrackOptions(collision=pinik.CollisionOptions(self_collision=True))
    assert alone.collisions is not None and alone.collisions.world is None
