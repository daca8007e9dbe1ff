"""The virtual shut chain's first stage places the hand well on easy goals, with no restarts.

Easy goals are the fingertips of an open hand at a random wrist: every finger
bent by the same fraction of its joints' ranges (the real fingers then look
like their mean, the virtual finger), the thumb and palm joints anywhere in
the middle of their ranges. On these the virtual chain alone must put the
hand where the real fingers, solved from its wrist placement before any
polish, already nearly reach their goals: no restart and no whole-hand
search. The first stage's answer is re-checked with Pinocchio's forward
kinematics of the chain model, the fingers' with plain Pinocchio on the hand.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from grasp_check import assert_valid_grasp, hand, independent

from pinik.hands.grasp import grasp
from pinik.hands.virtual import virtual_chain

FINGERS_NEAR = 0.012
"""How far the real fingers solved from the chain's wrist may be from their goals [m]."""


def _open_hand_goals(h, seed: int) -> np.ndarray:
    """Thumb and fingertip goals of an open, collision-free posture at a random wrist."""
    chain = virtual_chain(h)
    own = [h.model.joints[j].idx_q for j in (*chain.hand_thumb, *chain.hand_palm)]
    rng = np.random.default_rng(seed)
    frac = np.full(h.nq, rng.uniform(0.1, 0.4))  # every finger joint bent alike
    frac[own] = rng.uniform(0.3, 0.7, len(own))
    q = h.lower + frac * (h.upper - h.lower)
    check = independent(h.name).check(h, q, pin.SE3.Identity(), np.zeros((len(h.tips), 3)))
    assert check.collision_free and check.min_distance > 0
    wrist = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.2, size=3))
    return h.fingertips(q, wrist)


def _plain_tips(h, q: np.ndarray, wrist: pin.SE3) -> np.ndarray:
    data = h.model.createData()
    pin.framesForwardKinematics(h.model, data, q)
    return np.array([wrist.act(data.oMf[h.model.getFrameId(t)].translation) for t in h.tips])


@pytest.mark.parametrize("name", ["human_hand", "paper_hand"])
@pytest.mark.parametrize("seed", range(4))
def test_the_first_stage_places_the_hand_on_easy_goals(name, seed):
    h = hand(name)
    goals = _open_hand_goals(h, seed)
    thumb, fingers = goals[0], goals[1:]
    g = grasp(h, thumb, fingers, seed=seed)

    # stage 1: the virtual fingertip on the mean finger goal (seen from the thumb tip, where
    # the chain's world frame is), the orientation stick along the aim stick
    v = g.virtual
    assert v.result.reached
    model = v.chain.robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, v.result.best.q)
    tip = data.oMf[model.getFrameId(v.chain.robot.tip)]
    assert np.linalg.norm(tip.translation - (fingers.mean(axis=0) - thumb)) <= 1e-5
    stick = tip.rotation @ v.chain.stick
    assert np.dot(stick, v.aim) / np.linalg.norm(stick) / np.linalg.norm(v.aim) >= 1 - 1e-6
    # the hand placed by the chain puts the thumb tip on its goal
    q0 = v.chain.hand_configuration(h, v.theta)
    w0 = v.chain.wrist(v.theta, thumb)
    assert np.linalg.norm(_plain_tips(h, q0, w0)[0] - thumb) <= 1e-5

    # no restart, no whole-hand search: the chain's candidates were enough
    assert g.stats.restarts == 0 and g.stats.fallback_searches == 0, g.stats
    assert g.stats.candidates <= 3, g.stats
    # the real fingers solved from that wrist, before the polish, nearly reach already
    assert g.fingers_q is not None and g.fingers_wrist is not None
    before_polish = np.linalg.norm(_plain_tips(h, g.fingers_q, g.fingers_wrist) - goals, axis=1)
    assert before_polish.max() <= FINGERS_NEAR, before_polish
    # and the grasp itself is right (independent FK and coal distances)
    assert g.reached and g.collision_free
    assert_valid_grasp(h, g)
