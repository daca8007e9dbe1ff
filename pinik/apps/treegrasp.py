"""Grasping with the arm: the arm and the hand solved as one tree against the fingertip goals.

The paper's grasp is two-stage: the hand first (the virtual shut grasp fixes
the wrist), then the arm for that wrist. When the arm cannot reach that wrist
on any side, a whole-tree answer may still exist: another wrist placement with
the fingers bent otherwise. :func:`grasp_with_arm` loads the arm with its hand
(:func:`pinik.apps.rig.attach_hand`) as one tree robot whose tips are the
fingertips, and solves the fingertip goals as one target set
(:func:`pinik.solve`): the arm joints and the finger joints together, globally.
Its answer is a :class:`pinik.hands.grasp.GraspResult` (the hand's configuration and
the wrist the arm puts it at) plus the arm's configuration, so a transport
carries on from it as from a two-stage grasp.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pinik.collision.shapes import Box, Cylinder, Shape, Sphere
from pinik.collision.world import World
from pinik.core.checks import check_count, check_time_limit
from pinik.core.errors import InvalidArgumentError
from pinik.hands.goals import grasp_goals
from pinik.hands.grasp import GraspResult
from pinik.ik.result import IKResult
from pinik.ik.settings import resolve_settings
from pinik.ik.solve import solve
from pinik.ik.targets import Target
from pinik.model.robot import Robot

if TYPE_CHECKING:
    from pinik.apps.rig import ArmHand

FIRST_LOCAL_SEARCHES = 60
"""Local searches of :func:`grasp_with_arm`'s first search, without collisions: a reachable
set of fingertip goals is met by the first one or two, a set out of reach uses them all
(compiled: a fraction of a second)."""

SEARCH_LOCAL_SEARCHES = 24
"""Default budget of the collision-checked search of :func:`grasp_with_arm`, in local searches.

The search stops at the first collision-free answer; the paper arm with the human hand
needs 5 to 20 of these on a cylinder it reaches (each a few tenths of a second, about
what the two seconds this budget once was in time allowed on an idle machine). A count,
not a time: the same seed gives the same grasp on a busy machine as on an idle one."""

PAD_SLACK = 5e-4
"""How much smaller than the object the obstacle the search keeps the hand from is [m].

The fingertip pads rest on the object's surface; the obstacle's surface lies this far
inside it, so that a touching pad is free and a finger sinking into the object is not."""


@dataclass(frozen=True)
class ArmGrasp:
    """A grasp solved with the arm.

    Attributes:
        grasp: the hand's part (``q`` in ``hand.model``, ``wrist`` where the arm puts
            the hand's root), as :func:`pinik.hands.grasp.grasp` gives it.
        q_arm: the arm's configuration.
        result: the tree's :func:`pinik.solve` result (every fingertip's errors).
    """

    grasp: GraspResult
    q_arm: np.ndarray
    result: IKResult


def arm_hand_tree(rig: ArmHand) -> Robot:
    """The arm with its hand as one tree robot whose tips are the thumb and the fingertips.

    The rig keeps it (:attr:`pinik.apps.rig.ArmHand.tree`): it is made once per rig.
    """
    return rig.tree


def grasp_with_arm(
    rig: ArmHand,
    obj: Shape,
    side=(0.0, 1.0, 0.0),
    *,
    seed: int | None = 0,
    world: World | None = None,
    time_limit: float | None = None,
    tolerance: float = 1e-3,
    max_local: int = SEARCH_LOCAL_SEARCHES,
) -> ArmGrasp | None:
    """Solve the arm and the hand together so every fingertip is on its goal on ``obj``.

    Args:
        rig: the arm with its hand (:func:`pinik.apps.rig.attach_hand`).
        obj: the object, placed in the arm's base frame.
        side: where the thumb goes (a horizontal direction in the object's frame,
            as for :func:`pinik.hands.goals.grasp_goals`).
        seed: seed of the search.
        world: obstacles in the arm's base frame; the arm and the hand keep free of
            them and of themselves.
        time_limit: wall-clock budget of the whole call [s]; default none: the
            searches end after their local searches (:data:`FIRST_LOCAL_SEARCHES`
            without collisions, then ``max_local`` with them), so the answer does
            not depend on the machine's speed.
        tolerance: a fingertip is on its goal within this distance [m] (as :func:`pinik.grasp`).
        max_local: local searches of the collision-checked search before it gives up
            (default :data:`SEARCH_LOCAL_SEARCHES`).

    Returns:
        The grasp, or None when the hand's fingers do not fit on that side of the
        object or a fingertip goal lies beyond the reach of the arm and its finger.
        ``grasp.reached`` says whether every fingertip is on its goal;
        ``grasp.collision_free`` whether the hand keeps clear of itself and the object.
    """
    began = time.perf_counter()
    max_local = check_count(max_local, "max_local")
    time_limit = check_time_limit(time_limit)
    hand = rig.hand
    try:
        thumb, fingers = grasp_goals(obj, hand, side=obj.placement.rotation.T @ np.asarray(side))
    except InvalidArgumentError:
        return None
    goals = np.vstack([thumb, fingers])
    tips = (hand.thumb, *hand.fingers)
    tree = arm_hand_tree(rig)
    targets = {tip: Target.position(goal) for tip, goal in zip(tips, goals)}
    for tip, goal in zip(tips, goals):
        chain = tree.frame_chain(tip)
        reach = chain.link_lengths.sum() + chain.strokes(tree.lower, tree.upper).sum()
        if np.linalg.norm(goal - chain.base_position) > reach:
            return None  # beyond the reach of the arm and that finger together
    # first without collisions (one compiled search): out of reach is known at once
    first = resolve_settings(None, tolerance=tolerance, max_local=FIRST_LOCAL_SEARCHES)
    res = solve(tree, targets, seed=seed, preset=first, time_limit=time_limit)
    if res.reached:
        # the object is an obstacle a little smaller than itself: the pads touch its surface
        around = World() if world is None else world.copy()
        _add_object(around, obj, PAD_SLACK)
        left = None if time_limit is None else max(time_limit - (time.perf_counter() - began), 1e-3)
        res = solve(
            tree,
            targets,
            seed=seed,
            world=around,
            start=res.best.q,
            time_limit=left,
            preset=resolve_settings(None, tolerance=tolerance, max_local=max_local),
        )
    q = res.best.q
    nq_arm = rig.arm.nq
    q_arm, q_hand = q[:nq_arm].copy(), q[nq_arm:].copy()
    wrist = rig.wrist(q_arm)
    tips_at = hand.fingertips(q_hand, wrist)
    errors = np.linalg.norm(tips_at - goals, axis=1)
    shape = obj.geometry()
    report = hand.collisions.check(q_hand, shape, wrist.actInv(obj.placement))
    grasp = GraspResult(
        q=q_hand,
        wrist=wrist,
        fingertip_errors=errors,
        reached=bool(np.all(errors <= tolerance)),
        collision_free=report.free,
        collisions=report.collisions,
        goals=goals,
        tips=tips,
        elapsed=time.perf_counter() - began,
    )
    return ArmGrasp(grasp, q_arm, res)


def _add_object(world: World, obj: Shape, slack: float) -> None:
    """``obj`` as an obstacle named ``"held object"``, ``slack`` [m] inside its surface."""
    name = "held object"
    if isinstance(obj, Cylinder):
        world.add_cylinder(name, obj.radius - slack, obj.length - 2 * slack, obj.placement)
    elif isinstance(obj, Sphere):
        world.add_sphere(name, obj.radius - slack, obj.placement)
    elif isinstance(obj, Box):
        world.add_box(name, tuple(v - 2 * slack for v in obj.size), obj.placement)
    else:
        raise TypeError(f"no obstacle for a {type(obj).__name__}")
