"""Grasp and transport (paper §III-C end, §IV): an arm carries an object upright with a hand.

:func:`attach_hand` joins a hand (from :func:`pinik.load_hand`) to an arm's tip
with :func:`pinocchio.appendModel`, geometry included, so the whole robot is
displayed and checked as one model; the hand's carpus is the arm's end effector.

:func:`transport` runs the paper's experiment for one object and one trajectory:

1. **grasp** the object at the trajectory's start with the virtual shut grasp;
2. **reach** the wrist placement that realises the grasp with the arm: all
   solutions, globally (:func:`pinik.solve`);
3. **carry** the object along the trajectory, upright, by adaptive tunneling
   (:func:`pinik.track`) from the best few arm solutions; the hand keeps its
   grasp, so the arm's tip is the held object's frame.

Every stage's result is kept; ``failed`` names the first stage that failed. If
the arm cannot reach a grasp, or the carry from it needs large joint steps (a
joint running into a limit), the grasp is tried again from other sides of the
object and the best carry is kept.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from .errors import InvalidArgumentError
from .grasp import GraspResult, grasp
from .hand import Hand
from .objects import Shape, grasp_goals
from .robot import Robot
from .solve import IKResult, solve
from .targets import Target
from .tunnel import PathResult, track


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


@dataclass(frozen=True)
class TransportResult:
    """Every stage of a transport.

    Attributes:
        grasp: the hand's grasp of the object at the start.
        arm: the arm's solutions for the grasp's wrist placement (all, best first).
        path: the carry along the trajectory (None if an earlier stage failed).
        object_start: the object's placement at the start (arm base frame).
        points: the trajectory (arm base frame).
        failed: ``None``, or the first stage that failed: ``"grasp"``, ``"arm"`` or ``"path"``.
        side: the side of the object the thumb was put on.
        times: seconds per stage.
    """

    grasp: GraspResult | None
    arm: IKResult | None
    path: PathResult | None
    object_start: pin.SE3
    points: np.ndarray
    failed: str | None
    side: np.ndarray
    times: dict = field(default_factory=dict)
    carry_tool: pin.SE3 | None = None

    @property
    def ok(self) -> bool:
        """Every stage succeeded."""
        return self.failed is None

    def configurations(self, rig: ArmHand) -> np.ndarray:
        """Joined arm+hand configurations along the path (n × nq), the hand holding its grasp."""
        if self.path is None or self.grasp is None:
            raise InvalidArgumentError("this transport has no path to show")
        return np.array([rig.configuration(q, self.grasp.q) for q in self.path.q])

    def object_placements(self, rig: ArmHand) -> list[pin.SE3]:
        """The held object's placement at every point of the path (arm base frame)."""
        if self.path is None or self.carry_tool is None:
            raise InvalidArgumentError("this transport has no path to show")
        return [rig.arm.fk(q) * self.carry_tool for q in self.path.q]


def _sides(points: np.ndarray) -> list[np.ndarray]:
    """Thumb sides to try: across the reaching direction first, then the others."""
    reach = np.asarray(points[0], float).copy()
    reach[2] = 0.0
    if np.linalg.norm(reach) < 1e-9:
        reach = np.array([1.0, 0.0, 0.0])
    reach /= np.linalg.norm(reach)
    across = np.array([-reach[1], reach[0], 0.0])
    return [across, -across, (across - reach) / np.sqrt(2), (-across - reach) / np.sqrt(2)]


def transport(
    rig: ArmHand,
    obj: Shape,
    points: np.ndarray,
    *,
    sides: list | None = None,
    k_best: int = 4,
    seed: int | None = 0,
    time_limit: float | None = None,
    smooth: float = 0.25,
) -> TransportResult:
    """Grasp ``obj`` at ``points[0]`` and carry it upright along ``points`` (arm base frame).

    Args:
        rig: the arm with its hand (:func:`attach_hand`).
        obj: the object; its placement's rotation gives its orientation at the
            start (its z axis is kept vertical), the translation is replaced by
            the start point.
        points: the object's centre along the trajectory (n × 3) [m], in the arm's base frame.
        sides: thumb sides to try (object frame directions); default: across the
            reaching direction, then others.
        k_best: arm solutions to start the carry from.
        seed: seed of every search.
        time_limit: budget [s] for each carry.
        smooth: a carry whose largest joint step is at most this [rad] is accepted
            at once; otherwise the other sides are tried too and the smoothest
            carry is kept.
    """
    points = _checked_points(points)
    if not isinstance(rig, ArmHand):
        raise InvalidArgumentError("rig must come from pinik.transport.attach_hand(arm, hand)")
    start = pin.SE3(obj.placement.rotation, points[0])
    held = replace(obj, placement=start)
    times: dict[str, float] = {"grasp": 0.0, "arm": 0.0, "path": 0.0}
    best: TransportResult | None = None
    last: TransportResult | None = None  # the furthest a failed side got
    for side in sides or _sides(points):
        side = np.asarray(side, dtype=float)
        g = _grasp_stage(rig, held, side, seed, times)
        if g is None:
            continue
        if not (g.reached and g.collision_free):
            last = last or TransportResult(g, None, None, start, points, "grasp", side, dict(times))
            continue
        tip_goal = g.wrist * rig.mount.inverse()
        arm = _timed(
            times, "arm", solve, rig.arm, Target.pose(tip_goal), all_solutions=True, seed=seed
        )
        if not arm.reached:
            if last is None or last.failed == "grasp":
                last = TransportResult(g, arm, None, start, points, "arm", side, dict(times))
            continue
        carry_tool = tip_goal.inverse() * start  # the object in the arm's tip frame
        path = _carry_stage(rig, carry_tool, arm, points, k_best, seed, time_limit, times)
        failed = None if path.all_reached else "path"
        result = TransportResult(g, arm, path, start, points, failed, side, dict(times), carry_tool)
        if best is None or _rank(result) < _rank(best):
            best = result
        if path.all_reached and path.max_joint_step <= smooth:
            break
    if best is not None:
        return replace(best, times=dict(times))
    if last is None:
        raise InvalidArgumentError("the object is too small for the hand's fingers on every side")
    return last


def _checked_points(points) -> np.ndarray:
    points = np.asarray(points, dtype=float)
    if (
        points.ndim != 2
        or points.shape[1] != 3
        or len(points) < 1
        or not np.all(np.isfinite(points))
    ):
        raise InvalidArgumentError(
            f"points must be a finite (n, 3) array, got shape {points.shape}"
        )
    return points


def _timed(times: dict[str, float], stage: str, fn, *args, **kwargs):
    """``fn(*args, **kwargs)``, its wall-clock time added to ``times[stage]``."""
    began = time.perf_counter()
    try:
        return fn(*args, **kwargs)
    finally:
        times[stage] += time.perf_counter() - began


def _grasp_stage(
    rig: ArmHand, held: Shape, side: np.ndarray, seed: int | None, times: dict[str, float]
) -> GraspResult | None:
    """Grasp the object with the thumb on ``side`` (None: the fingers do not fit on it)."""
    began = time.perf_counter()
    try:
        thumb, fingers = grasp_goals(held, rig.hand, side=held.placement.rotation.T @ side)
    except InvalidArgumentError:
        return None
    g = grasp(rig.hand, thumb, fingers, obj=held, seed=seed)
    times["grasp"] += time.perf_counter() - began
    return g


def _carry_stage(
    rig: ArmHand,
    carry_tool: pin.SE3,
    arm: IKResult,
    points: np.ndarray,
    k_best: int,
    seed: int | None,
    time_limit: float | None,
    times: dict[str, float],
) -> PathResult:
    """Carry the held object upright along ``points`` from the best ``k_best`` arm solutions."""
    carrier = rig.arm.with_tool(carry_tool, name="held_object")
    targets = [Target.upright(p) for p in points]
    starts = np.array([s.q for s in arm.solutions[: max(1, int(k_best))]])
    return _timed(
        times, "path", track, carrier, targets, start=starts, seed=seed, time_limit=time_limit
    )


def _rank(result: TransportResult) -> tuple:
    """Ranking of carries: fewest missed points, then the smallest largest joint step."""
    path = result.path
    if path is None:
        return (np.inf, np.inf)
    return (int((~path.reached).sum()), path.max_joint_step)
