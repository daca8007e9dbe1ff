"""An arm with a hand on its tip, joined into one Pinocchio model.

:func:`attach_hand` joins a hand (from :func:`pinik.load_hand`) to an arm's tip
with :func:`pinocchio.appendModel`, geometry included, so the whole robot is
displayed and checked as one model; the hand's carpus is the arm's end effector.
:func:`base_bottom` says how far below its base frame an arm's base reaches, so
a scene can stand it on a table.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pinik.core.errors import InvalidArgumentError
from pinik.hands.hand import Hand
from pinik.model.loading import load_robot
from pinik.model.robot import Robot


@dataclass(frozen=True)
class ArmHand:
    """An arm with a hand on its tip, as one Pinocchio model.

    Attributes:
        arm: the arm (its reduced chain).
        hand: the hand.
        mount: placement of the hand's root in the arm's tip frame.
        model: the joined model (arm joints first, then the hand's).
        visual_model, collision_model: the joined geometry.
    """

    arm: Robot
    hand: Hand
    mount: pin.SE3
    model: pin.Model
    visual_model: pin.GeometryModel
    collision_model: pin.GeometryModel

    @functools.cached_property
    def tree(self) -> Robot:
        """The arm with its hand as one tree robot whose tips are the thumb and the fingertips.

        Made on first use and kept by the rig.
        """
        hand = self.hand
        return load_robot(
            self.model,
            base=self.arm.base,
            tips=[hand.thumb, *hand.fingers],
            visual_model=self.visual_model,
            collision_model=self.collision_model,
        )

    def configuration(self, q_arm: np.ndarray, q_hand: np.ndarray) -> np.ndarray:
        """The joined model's configuration from the arm's and the hand's."""
        return np.concatenate([np.asarray(q_arm, float), np.asarray(q_hand, float)])

    def wrist(self, q_arm: np.ndarray) -> pin.SE3:
        """Placement of the hand's root (in the arm's base frame) for an arm configuration."""
        return self.arm.fk(q_arm) * self.mount


def attach_hand(arm: Robot, hand: Hand, mount: pin.SE3 | None = None) -> ArmHand:
    """Join ``hand`` to the tip of ``arm`` (with ``mount``: the hand root in the tip frame)."""
    mount = pin.SE3.Identity() if mount is None else mount
    if not isinstance(mount, pin.SE3):
        raise InvalidArgumentError("mount must be a pinocchio.SE3")
    model, visual = pin.appendModel(
        arm.model, hand.model, arm.geometry("visual"), hand.visual_model, arm.tip_id, mount
    )
    _, collision = pin.appendModel(
        arm.model, hand.model, arm.geometry("collision"), hand.collision_model, arm.tip_id, mount
    )
    return ArmHand(arm, hand, mount, model, visual, collision)


# ------------------------------------------------------------------ the held body
def base_bottom(arm: Robot) -> float:
    """Lowest z of the collision geometry fixed to the arm's base, in its base frame [m].

    Where the base stands: the floor of :func:`pinik.apps.datasets.world_of` (0 when
    the base has no collision geometry).
    """
    into = arm.base_placement.inverse()
    lowest = math.inf
    for obj in arm.geometry("collision").geometryObjects:
        if obj.parentJoint != 0:
            continue
        obj.geometry.computeLocalAABB()
        box = obj.geometry.aabb_local
        lo, hi = np.array(box.min_), np.array(box.max_)
        corners = np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        M = into * obj.placement
        lowest = min(lowest, float((corners @ M.rotation.T + M.translation)[:, 2].min()))
    return 0.0 if math.isinf(lowest) else lowest
