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

Every stage's result is kept; ``failed`` names the first stage that failed and
``reason`` says why in one sentence. If the arm cannot reach a grasp, or the
carry from it needs large joint steps (a joint running into a limit) or
collides, the grasp is tried again from other sides of the object and the best
carry is kept.

**Collisions.** With a ``world`` (obstacles in the arm's base frame, e.g.
:func:`pinik.apps.datasets.world_of`), the arm is solved and tracked as
:func:`held_robot`: the arm with the hand frozen in its grasp and the object
attached to the arm's tip, one rigid body with the hand. :func:`pinik.solve` and
:func:`pinik.track` then keep the arm, the hand and the object free of the world
and the arm free of itself, the hand and the object (the object may touch the
fingers that hold it: they are on the same body). The object resting on or
sliding over the table touches it by design; the search sees its shape
:data:`RESTING` higher so that this contact does not count. Every carried
configuration and the motion between them are then walked independently by
:func:`collision_report`, which measures every pair kind on the true shapes; a
carry that overlaps anything by more than :data:`OVERLAP` fails with the pair
named.

**Which side first.** With a world, most sides' grasps are reachable only in
collision, and a grasp (its fingers and their collision-aware polish) costs far
more than the arm's check of it. The sides are therefore tried cheapest-first,
none dropped: those where the arm and the carpus (:func:`bare_carrier`) reach
the grasp's starting wrist (:func:`pinik.hands.grasp.virtual_wrists`) free of the
world first (:func:`likely_first`); each side first with a quick grasp (no
restarts, no whole-hand fallback) and a carry within :data:`CARRY_BUDGET`, the
full grasp search and the unbounded carry afterwards for the sides that ran
short of them. Only the order
of the tries changes: every answer passes the same full checks.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from pinik.apps.rig import ArmHand
from pinik.apps.treegrasp import grasp_with_arm
from pinik.collision.shapes import Shape
from pinik.collision.world import World
from pinik.core.errors import InvalidArgumentError
from pinik.hands.goals import grasp_goals
from pinik.hands.grasp import GraspResult, grasp, virtual_wrists
from pinik.ik.result import ONLY_IN_COLLISION, IKResult
from pinik.ik.solve import solve
from pinik.ik.targets import Target
from pinik.model.robot import Robot
from pinik.path.tunnel import PathResult, track

OVERLAP = 1e-3
"""Largest overlap of two shapes [m] a transport accepts (the benchmark's bound)."""

RESTING = 5e-4
"""How much higher than it is the search sees the held object [m]: an object resting on
the table (or pushed over it) touches it by design; its true overlap stays below
:data:`OVERLAP`."""

MAX_STEP = 0.25
"""Largest joint step between consecutive carried configurations a transport accepts [rad]."""

SIDES = 12
"""Directions around the object the thumb is put on, tried in turn until a carry succeeds."""

CARRY_BUDGET = 1.0
"""Time a carry gets [s] while other sides are still untried; a carry cut short by it is
tried again without the limit once every side has had its turn."""

WALK_STEP = 0.05
"""Largest joint step between the configurations :func:`collision_report` walks [rad]."""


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
        carry_tool: the object's placement in the arm's tip frame while it is held.
        reason: why the stage failed, in one sentence (None when every stage succeeded).
        obj: the object at its start placement.
        world: the obstacles the transport was checked against (arm base frame), or None.
        report: the independent walk of the carry (:func:`collision_report`), with a world.
        with_arm: the grasp was solved with the arm, as one tree
            (:func:`pinik.apps.treegrasp.grasp_with_arm`): the two-stage grasp (hand
            first, then the arm) had no arm solution on any side.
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
    reason: str | None = None
    obj: Shape | None = None
    world: World | None = None
    report: CollisionReport | None = None
    with_arm: bool = False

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


def _tip_joint(rig: ArmHand, model: pin.Model) -> tuple[int, pin.SE3]:
    """The joint that carries the arm's tip frame in ``model``, and the frame's placement on it."""
    frame = model.frames[model.getFrameId(rig.arm.tip)]
    return int(frame.parentJoint), frame.placement


def held_robot(
    rig: ArmHand, hand_q: np.ndarray, obj: Shape | None = None, carry_tool: pin.SE3 | None = None
) -> Robot:
    """The arm with the hand frozen at ``hand_q`` and, optionally, an object held in it.

    One chain with the arm's joints and tip: the hand's (and the object's)
    collision geometry sits on the arm's last joint, so :func:`pinik.solve` and
    :func:`pinik.track` with a ``world`` check the hand and the object too, and
    never the object against the fingers holding it. The object's shape is
    placed :data:`RESTING` higher along its own z axis than it is.

    Args:
        rig: the arm with its hand.
        hand_q: the hand configuration (e.g. a grasp's ``q``).
        obj: the held object (its shape; the placement is ``carry_tool``).
        carry_tool: the object's placement in the arm's tip frame.
    """
    hand_q = np.asarray(hand_q, dtype=float)
    if hand_q.shape != (rig.hand.nq,):
        raise InvalidArgumentError(f"hand_q must have {rig.hand.nq} entries, got {hand_q.shape}")
    locked = list(range(rig.arm.model.njoints, rig.model.njoints))
    reference = rig.configuration(rig.arm.neutral(), hand_q)
    model, (collision, visual) = pin.buildReducedModel(
        rig.model, [rig.collision_model, rig.visual_model], locked, reference
    )
    if obj is not None:
        if carry_tool is None:
            raise InvalidArgumentError("a held object needs its carry_tool placement")
        joint, tip = _tip_joint(rig, model)
        lifted = carry_tool * pin.SE3(np.eye(3), np.array([0.0, 0.0, RESTING]))
        collision.addGeometryObject(
            pin.GeometryObject("held_object", joint, tip * lifted, obj.geometry())
        )
    return Robot(
        model,
        rig.arm.tip,
        base=rig.arm.base,
        name=f"{rig.arm.name}+{rig.hand.name}",
        geometry={"collision": collision, "visual": visual},
    )


# ------------------------------------------------------------ the independent walk
PAIR_KINDS = ("arm-world", "hand-world", "object-world", "object-arm", "hand-arm", "arm-arm")
"""The kinds of pairs :func:`collision_report` measures."""


@dataclass(frozen=True)
class CollisionReport:
    """An independent walk of a transport's configurations against its world and itself.

    Attributes:
        configurations: configurations walked (the grasp, every carried point and
            the interpolated ones between, at most :data:`WALK_STEP` apart).
        distances: per pair kind (:data:`PAIR_KINDS`), the smallest signed
            distance met [m] (negative: overlap); ``inf`` for a kind with no pair.
        pairs: per pair kind, the two shapes of that smallest distance.
        where: per pair kind, the index of the carried point at or after which it was met.
        max_joint_step: largest joint step between consecutive carried points [rad].
    """

    configurations: int
    distances: dict[str, float]
    pairs: dict[str, tuple[str, str]]
    where: dict[str, int]
    max_joint_step: float

    @property
    def overlaps(self) -> dict[str, float]:
        """Per pair kind, the worst overlap [m] (0 when its shapes never touch)."""
        return {k: max(0.0, -d) for k, d in self.distances.items()}

    @property
    def worst_overlap(self) -> float:
        """The worst overlap over every pair kind [m]."""
        return max(self.overlaps.values(), default=0.0)

    def free(self, overlap: float = OVERLAP) -> bool:
        """No pair overlaps by more than ``overlap`` [m]."""
        return self.worst_overlap <= overlap

    def worst(self) -> str:
        """The deepest overlap in words: ``"link3_0 with world/table 4.1 mm deep at point 7"``."""
        kind = min(self.distances, key=lambda k: self.distances[k])
        a, b = self.pairs.get(kind, ("-", "-"))
        depth = -self.distances[kind] * 1e3
        return f"{a} with {b} {depth:.1f} mm deep at point {self.where.get(kind, 0)}"

    def to_dict(self) -> dict:
        """The report as a JSON-ready dictionary (overlaps in metres)."""
        return {
            "configurations": self.configurations,
            "overlaps": self.overlaps,
            "distances": self.distances,
            "pairs": {k: list(v) for k, v in self.pairs.items()},
            "max_joint_step": self.max_joint_step,
        }


class _Walk:
    """The joined arm+hand model, the held object on the tip joint and the world, by pair kind."""

    def __init__(
        self, rig: ArmHand, carry_tool: pin.SE3 | None, obj: Shape | None, world: World | None
    ) -> None:
        geometry = pin.GeometryModel()
        for o in rig.collision_model.geometryObjects:
            geometry.addGeometryObject(pin.GeometryObject(o))
        n_arm = rig.arm.geometry("collision").ngeoms
        arm = list(range(n_arm))
        hand = list(range(n_arm, geometry.ngeoms))
        joints = [int(o.parentJoint) for o in geometry.geometryObjects]
        tip_joint, tip = _tip_joint(rig, rig.model)
        held: list[int] = []
        if obj is not None and carry_tool is not None:
            shape = pin.GeometryObject("held_object", tip_joint, tip * carry_tool, obj.geometry())
            held = [geometry.addGeometryObject(shape)]
        obstacles = []
        if world is not None:
            for o in world.geometry_objects(rig.arm.base_placement):
                obstacles.append(geometry.addGeometryObject(o))
        moving_arm = [a for a in arm if joints[a] != 0]
        kinds: list[tuple[str, int, int]] = []
        kinds += [("arm-world", a, w) for a in moving_arm for w in obstacles]
        kinds += [("hand-world", h, w) for h in hand for w in obstacles]
        kinds += [("object-world", o, w) for o in held for w in obstacles]
        kinds += [("object-arm", a, o) for o in held for a in arm]
        kinds += [("hand-arm", a, h) for h in hand for a in arm if joints[a] != tip_joint]
        kinds += [("arm-arm", a, b) for a, b in rig.arm.self_collision_pairs()]
        for _, a, b in kinds:
            geometry.addCollisionPair(pin.CollisionPair(a, b))
        self.kinds = [k for k, _, _ in kinds]
        self.names = [
            (geometry.geometryObjects[a].name, geometry.geometryObjects[b].name)
            for _, a, b in kinds
        ]
        self.rig, self.geometry = rig, geometry
        self.data, self.geometry_data = rig.model.createData(), geometry.createData()
        with warnings.catch_warnings():  # coal marks the switch deprecated, yet still reads it
            warnings.simplefilter("ignore", DeprecationWarning)
            for request in self.geometry_data.distanceRequests:
                request.enable_signed_distance = True

    def distances(self, q: np.ndarray) -> np.ndarray:
        """Signed distance of every pair at the joined configuration ``q`` [m]."""
        pin.computeDistances(self.rig.model, self.data, self.geometry, self.geometry_data, q)
        return np.array([r.min_distance for r in self.geometry_data.distanceResults])


def walk(arm: Robot, q: np.ndarray, step: float = WALK_STEP) -> list[tuple[int, np.ndarray]]:
    """Configurations along ``q`` (n × nq) and between, at most ``step`` [rad] apart.

    Returns pairs (index of the point at or before the configuration, configuration).
    """
    out = [(0, np.asarray(q[0], dtype=float))]
    for i in range(1, len(q)):
        delta = pin.difference(arm.model, q[i - 1], q[i])
        n = max(1, math.ceil(float(np.abs(delta).max(initial=0.0)) / step))
        for k in range(1, n + 1):
            t = k / n
            out.append((i - 1 if k < n else i, pin.interpolate(arm.model, q[i - 1], q[i], t)))
    return out


def collision_report(
    rig: ArmHand, result: TransportResult, world: World | None = None, *, step: float = WALK_STEP
) -> CollisionReport:
    """Walk a finished transport and measure every kind of pair on the true shapes.

    The configurations are the carry's (the first is the grasp) and those
    interpolated between them, at most ``step`` [rad] apart; without a carry,
    the arm's best grasp solution. At each, the hand holds its grasp and the
    object sits in it at ``result.carry_tool``. Pairs (:data:`PAIR_KINDS`): the
    arm's moving links, the hand and the object against every obstacle; the
    object against every arm link; the hand against the arm links that move
    against it; the arm's self-collision pairs. The object against the hand
    that holds it is not a pair.

    Args:
        rig: the arm with its hand.
        result: a transport (:func:`transport`).
        world: the obstacles (arm base frame); default the transport's own.
        step: largest joint step between walked configurations [rad].

    Returns:
        A :class:`CollisionReport`; ``scripts/bench_collision.py`` reads its
        ``configurations``, ``overlaps`` and ``max_joint_step``.
    """
    if not isinstance(result, TransportResult):
        raise InvalidArgumentError("result must be a TransportResult (from pinik.transport)")
    if not (isinstance(step, (int, float)) and step > 0 and math.isfinite(step)):
        raise InvalidArgumentError(f"step must be a positive joint step [rad], got {step!r}")
    world = result.world if world is None else world
    if result.grasp is None:
        return CollisionReport(0, {}, {}, {}, 0.0)
    if result.path is not None:
        q = np.asarray(result.path.q)
    elif result.arm is not None:
        q = np.asarray(result.arm.best.q)[None]
    else:
        return CollisionReport(0, {}, {}, {}, 0.0)
    checker = _Walk(rig, result.carry_tool, result.obj, world)
    best = {k: math.inf for k in PAIR_KINDS}
    pairs: dict[str, tuple[str, str]] = {}
    where: dict[str, int] = {}
    configurations = walk(rig.arm, q, step)
    for index, qa in configurations:
        d = checker.distances(rig.configuration(qa, result.grasp.q))
        for k, kind in enumerate(checker.kinds):
            if d[k] < best[kind]:
                best[kind], pairs[kind], where[kind] = float(d[k]), checker.names[k], index
    steps = [np.abs(pin.difference(rig.arm.model, a, b)).max() for a, b in zip(q[:-1], q[1:])]
    return CollisionReport(len(configurations), best, pairs, where, float(max(steps, default=0.0)))


# ---------------------------------------------------------------------- transport
def thumb_sides(points: np.ndarray, count: int = SIDES) -> list[np.ndarray]:
    """Thumb sides to try: across the reaching direction first, then ``count`` around it.

    After the two across the reaching direction and the two behind them (at
    45°), the others go every ``360° / count`` around the vertical, nearest the
    across direction first. This is the order :func:`transport` tries by default.

    Args:
        points: the trajectory (n × 3) [m], arm base frame; its first point gives
            the reaching direction (from the base, in the horizontal plane).
        count: directions around the vertical.

    Returns:
        Horizontal unit vectors (object frame directions), without repeats.
    """
    reach = np.asarray(points[0], float).copy()
    reach[2] = 0.0
    if np.linalg.norm(reach) < 1e-9:
        reach = np.array([1.0, 0.0, 0.0])
    reach /= np.linalg.norm(reach)
    across = np.array([-reach[1], reach[0], 0.0])
    sides = [across, -across, (across - reach) / np.sqrt(2), (-across - reach) / np.sqrt(2)]
    turns = sorted(2 * np.pi * np.arange(count) / count, key=lambda a: min(a, 2 * np.pi - a))
    for a in turns:
        side = np.cos(a) * across + np.sin(a) * reach
        if all(np.linalg.norm(side - s) > 1e-6 for s in sides):
            sides.append(side)
    return sides


def transport(
    rig: ArmHand,
    obj: Shape,
    points: np.ndarray,
    *,
    world: World | None = None,
    sides: list | None = None,
    k_best: int = 4,
    seed: int | None = 0,
    time_limit: float | None = None,
    smooth: float = MAX_STEP,
    with_arm: bool = True,
) -> TransportResult:
    """Grasp ``obj`` at ``points[0]`` and carry it upright along ``points`` (arm base frame).

    Args:
        rig: the arm with its hand (:func:`attach_hand`).
        obj: the object; its placement's rotation gives its orientation at the
            start (its z axis is kept vertical), the translation is replaced by
            the start point.
        points: the object's centre along the trajectory (n × 3) [m], in the arm's base frame.
        world: obstacles in the arm's base frame (e.g. the data set's table,
            :func:`pinik.apps.datasets.world_of` with ``base_frame=True``): the arm,
            the hand and the held object are then kept free of them and of each
            other at the grasp, at every carried point and between (see the module).
        sides: thumb sides to try (object frame directions); default: across the
            reaching direction, then :data:`SIDES` around the object (:func:`thumb_sides`).
        k_best: arm solutions to start the carry from.
        seed: seed of every search.
        time_limit: budget [s] for each carry.
        smooth: largest joint step a carry may take [rad]; a carry with a larger
            one (or, with a world, one that collides) makes the other sides be
            tried, and fails the task when no side does better.
        with_arm: when the arm reaches no side's two-stage grasp, solve the arm
            and the hand as one tree against the fingertip goals
            (:func:`pinik.apps.treegrasp.grasp_with_arm`) and carry from that.
    """
    points = _checked_points(points)
    if not isinstance(rig, ArmHand):
        raise InvalidArgumentError("rig must come from pinik.apps.rig.attach_hand(arm, hand)")
    if world is not None and not isinstance(world, World):
        raise InvalidArgumentError(
            "world must be a pinik.World (obstacles in the arm's base frame)"
        )
    held = replace(obj, placement=pin.SE3(obj.placement.rotation, points[0]))
    run = _Tries(rig, held, points, world, k_best, seed, time_limit, smooth)
    order = [np.asarray(s, dtype=float) for s in (sides or thumb_sides(points))]
    if world is not None:
        order = _timed(run.times, "order", likely_first, rig, held, order, world, seed)
    best = run.two_stage(order)
    last = run.last
    if best is None and with_arm and last is not None and last.failed == "arm":
        best = run.with_arm(order)
    if best is not None:
        return replace(best, times=dict(run.times))
    if last is None:
        raise InvalidArgumentError("the object is too small for the hand's fingers on every side")
    return last


def _holding(rig: ArmHand, g: GraspResult, held: Shape, world: World | None):
    """For a grasp of ``held``: the arm tip's goal, the object in the tip frame, the carrier.

    The carrier is the arm, or with a world the arm holding the hand and the object
    (:func:`held_robot`).
    """
    tip_goal = g.wrist * rig.mount.inverse()
    carry_tool = tip_goal.inverse() * held.placement  # the object in the arm's tip frame
    carrier = rig.arm if world is None else held_robot(rig, g.q, held, carry_tool)
    return tip_goal, carry_tool, carrier


class _Tries:
    """The tries of one transport, side after side, and what each stage cost (``times``).

    :meth:`two_stage` grasps with the hand first and then solves the arm;
    :meth:`with_arm` grasps with the arm and the hand as one tree. Each keeps
    the best carry (:func:`_rank`) and stops at the first that succeeds;
    ``last`` is the furthest a failed two-stage try got.
    """

    def __init__(
        self,
        rig: ArmHand,
        held: Shape,
        points: np.ndarray,
        world: World | None,
        k_best: int,
        seed: int | None,
        time_limit: float | None,
        smooth: float,
    ) -> None:
        self.rig, self.held, self.points, self.world = rig, held, points, world
        self.k_best, self.seed, self.time_limit, self.smooth = k_best, seed, time_limit, smooth
        self.times: dict[str, float] = {"order": 0.0, "grasp": 0.0, "arm": 0.0, "path": 0.0}
        self.last: TransportResult | None = None

    def two_stage(self, order: list[np.ndarray]) -> TransportResult | None:
        """The best carry of the two-stage grasps of the sides in ``order`` (None: no carry).

        Cheap first, thorough later, nothing dropped: quick grasps (no restarts, no
        whole-hand fallback) and carries within :data:`CARRY_BUDGET` first; the full
        grasp search and the unbounded carry afterwards, only for the sides that ran
        short of them.
        """
        queue = [_Try(side) for side in order]
        best: TransportResult | None = None
        for item in _growing(queue):
            result = self._attempt(item, queue)
            if result is None:
                continue
            if best is None or _rank(result) < _rank(best):
                best = result
            if result.ok:
                break
        return best

    def _attempt(self, item: _Try, queue: list[_Try]) -> TransportResult | None:
        """One try of a side: its grasp, the arm's solutions, the carry (None: no carry).

        A try that ran short of the quick grasp or of the carry's budget queues the
        thorough one; a try that fails before the carry is remembered in ``last``.
        """
        g = item.grasp
        if g is None:
            g = _grasp_stage(self.rig, self.held, item.side, self.seed, self.times, item.quick)
            if item.quick and g is not None and not g.reached:
                queue.append(_Try(item.side, quick=False))
        if g is None:
            return None
        base = TransportResult(
            grasp=g,
            arm=None,
            path=None,
            object_start=self.held.placement,
            points=self.points,
            failed="grasp",
            side=item.side,
            obj=self.held,
            world=self.world,
        )
        if not (g.reached and g.collision_free):
            why = "the fingers miss their goals" if not g.reached else "the fingers collide"
            reason = f"no grasp on any side ({why})"
            self.last = self.last or replace(base, reason=reason, times=dict(self.times))
            return None
        tip_goal, carry_tool, carrier = _holding(self.rig, g, self.held, self.world)
        target = Target.pose(tip_goal)
        arm = self._arm_stage(carrier, target) if item.arm is None else item.arm
        if not arm.reached:
            if self.last is None or self.last.failed == "grasp":
                reason = _unreached_reason(carrier, target, arm, self.world, "the grasp")
                self.last = replace(
                    base, arm=arm, failed="arm", reason=reason, times=dict(self.times)
                )
            return None
        budget = self.time_limit
        if item.bounded and (self.time_limit is None or self.time_limit > CARRY_BUDGET):
            budget = CARRY_BUDGET
        path = self._carry(carrier, carry_tool, arm, budget)
        if budget != self.time_limit and path.stop_reason == "time_limit":
            queue.append(_Try(item.side, grasp=g, arm=arm, bounded=False))
        result = replace(base, arm=arm, path=path, failed=None, carry_tool=carry_tool)
        return _verdict(self.rig, carrier, carry_tool, result, self.smooth)

    def _arm_stage(self, carrier: Robot, target: Target) -> IKResult:
        """Every arm solution for the grasp's wrist placement (with the world, if any)."""
        return _timed(
            self.times,
            "arm",
            solve,
            carrier,
            target,
            all_solutions=True,
            seed=self.seed,
            world=self.world,
        )

    def _carry(
        self, carrier: Robot, carry_tool: pin.SE3, arm: IKResult, time_limit: float | None
    ) -> PathResult:
        """The carry from the best ``k_best`` arm solutions, within ``time_limit`` [s]."""
        return _carry_stage(
            carrier,
            carry_tool,
            arm,
            self.points,
            self.k_best,
            self.seed,
            time_limit,
            self.world,
            self.times,
        )

    def with_arm(self, order: list[np.ndarray]) -> TransportResult | None:
        """Every side's grasp solved with the arm as one tree, and the carry from it; the best."""
        best = None
        for side in order:
            result = self._tree_attempt(side)
            if result is None:
                continue
            if best is None or _rank(result) < _rank(best):
                best = result
            if result.ok:
                break
        return best

    def _tree_attempt(self, side: np.ndarray) -> TransportResult | None:
        """The tree grasp of one side, the arm's solutions near it and the carry (None: none)."""
        rig, held, world, times = self.rig, self.held, self.world, self.times
        found = _timed(times, "grasp", grasp_with_arm, rig, held, side, seed=self.seed, world=world)
        if found is None or not (found.grasp.reached and found.grasp.collision_free):
            return None
        g = found.grasp
        tip_goal, carry_tool, carrier = _holding(rig, g, held, world)
        arm = _timed(
            times,
            "arm",
            solve,
            carrier,
            Target.pose(tip_goal),
            max_solutions=self.k_best,
            seed=self.seed,
            world=world,
            start=found.q_arm,
        )
        if not arm.reached:
            return None
        path = self._carry(carrier, carry_tool, arm, self.time_limit)
        result = TransportResult(
            g,
            arm,
            path,
            held.placement,
            self.points,
            None,
            side,
            {},
            carry_tool=carry_tool,
            obj=held,
            world=world,
            with_arm=True,
        )
        return _verdict(rig, carrier, carry_tool, result, self.smooth)


def _verdict(
    rig: ArmHand, carrier: Robot, carry_tool: pin.SE3, result: TransportResult, smooth: float
) -> TransportResult:
    """The carry's outcome: every point reached, small joint steps and (with a world) no overlap."""
    path = result.path
    assert path is not None
    if not path.all_reached:
        k = int(np.flatnonzero(~path.reached)[0])
        tracker = carrier.with_tool(carry_tool, name="held_object")
        target = Target.upright(result.points[k])
        cause = _blocking(tracker, target, result.world, path.q[max(k - 1, 0)])
        reason = (
            f"{int((~path.reached).sum())} of {len(path.reached)} carried points not "
            f"reached (first: point {k}{cause})"
        )
        return replace(result, failed="path", reason=reason)
    if path.max_joint_step > smooth:
        reason = f"largest joint step {path.max_joint_step:.3f} rad is over {smooth:.3f} rad"
        return replace(result, failed="path", reason=reason)
    if result.world is None:
        return result
    report = collision_report(rig, result)
    result = replace(result, report=report)
    if not report.free():
        return replace(result, failed="path", reason=f"the carry collides: {report.worst()}")
    return result


def _blocking(robot: Robot, target: Target, world: World | None, near: np.ndarray) -> str:
    """Why ``target`` cannot be reached near ``near`` (the pair in contact), or ``""``."""
    if world is None:
        return ""
    free = solve(robot, target, start=near, seed=0)
    if not free.reached:
        return ": out of reach"
    contacts = robot.collisions(free.best.q, world)
    if not contacts:
        return ": the motion to it collides"
    c = contacts[0]
    return (
        f": only in collision; nearest solution: {c.first} in {c.second} "
        f"{-c.distance * 1e3:.1f} mm deep"
    )


def _unreached_reason(robot: Robot, target: Target, res: IKResult, world, what: str) -> str:
    if res.status == ONLY_IN_COLLISION:
        cause = _blocking(robot, target, world, res.best.q)
        cause = cause.replace(": only in collision", "")
        return f"on every side tried, the arm reaches {what} only in collision{cause}"
    return f"on every side tried, {what}'s wrist placement is out of the arm's reach"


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


def bare_carrier(rig: ArmHand) -> Robot:
    """The arm with the part of the hand that no hand joint moves (the carpus), as one chain.

    Its collision geometry is the arm's and the hand's root body's: a part of
    what :func:`held_robot` carries whatever the fingers do. Its tip is the arm's.
    """
    held = held_robot(rig, rig.hand.neutral())
    fixed = {o.name for o in rig.hand.collision_model.geometryObjects if o.parentJoint == 0}
    n_arm = rig.arm.geometry("collision").ngeoms
    collision = pin.GeometryModel()
    for k, o in enumerate(held.geometry("collision").geometryObjects):
        if k < n_arm or o.name in fixed:
            collision.addGeometryObject(pin.GeometryObject(o))
    return Robot(
        held.model,
        rig.arm.tip,
        base=rig.arm.base,
        name=f"{rig.arm.name}+carpus",
        geometry={"collision": collision, "visual": held.geometry("visual")},
    )


def likely_first(
    rig: ArmHand, held: Shape, sides: list[np.ndarray], world: World, seed: int | None
) -> list[np.ndarray]:
    """``sides`` reordered: first those where the arm likely reaches the grasp free of the world.

    For each side, the wrist placement the grasp starts its fingers from
    (:func:`pinik.hands.grasp.virtual_wrists`, the first) is solved for with the arm
    and the carpus (:func:`bare_carrier`) against the world, first solution
    only. Sides where that succeeds come first, in their order; the others follow.
    No side is dropped: the fingers and the polish move the wrist, so this only
    guesses which grasps the arm will reach. :func:`transport` orders its sides
    so when it has a world.

    Args:
        rig: the arm with its hand.
        held: the object at its start placement.
        sides: the sides to order (e.g. :func:`thumb_sides`).
        world: obstacles in the arm's base frame.
        seed: seed of the searches.
    """
    robot = bare_carrier(rig)
    likely: list[np.ndarray] = []
    unlikely: list[np.ndarray] = []
    for side in sides:
        try:
            thumb, fingers = grasp_goals(held, rig.hand, side=held.placement.rotation.T @ side)
        except InvalidArgumentError:
            unlikely.append(side)
            continue
        wrist = virtual_wrists(rig.hand, thumb, fingers, seed=seed)[0]
        res = solve(robot, Target.pose(wrist * rig.mount.inverse()), world=world, seed=seed)
        (likely if res.reached else unlikely).append(side)
    return likely + unlikely


@dataclass(frozen=True)
class _Try:
    """One try of a side: a quick or a full grasp search (or a grasp and arm already found)."""

    side: np.ndarray
    quick: bool = True
    grasp: GraspResult | None = None
    arm: IKResult | None = None
    bounded: bool = True


def _growing(items: list):
    """The items of a list that may grow while it is walked."""
    k = 0
    while k < len(items):
        yield items[k]
        k += 1


def _grasp_stage(
    rig: ArmHand,
    held: Shape,
    side: np.ndarray,
    seed: int | None,
    times: dict[str, float],
    quick: bool = False,
) -> GraspResult | None:
    """Grasp the object with the thumb on ``side`` (None: the fingers do not fit on it).

    ``quick``: from the virtual shut chain's candidates only, without the
    restarts and the whole-hand fallback of :func:`pinik.hands.grasp.grasp`.
    """
    began = time.perf_counter()
    try:
        thumb, fingers = grasp_goals(held, rig.hand, side=held.placement.rotation.T @ side)
    except InvalidArgumentError:
        return None
    if quick:
        g = grasp(rig.hand, thumb, fingers, obj=held, seed=seed, restarts=0, fallback_time=0.0)
    else:
        g = grasp(rig.hand, thumb, fingers, obj=held, seed=seed)
    times["grasp"] += time.perf_counter() - began
    return g


def _carry_stage(
    carrier: Robot,
    carry_tool: pin.SE3,
    arm: IKResult,
    points: np.ndarray,
    k_best: int,
    seed: int | None,
    time_limit: float | None,
    world: World | None,
    times: dict[str, float],
) -> PathResult:
    """Carry the held object upright along ``points`` from the best ``k_best`` arm solutions."""
    tracker = carrier.with_tool(carry_tool, name="held_object")
    targets = [Target.upright(p) for p in points]
    starts = np.array([s.q for s in arm.solutions[: max(1, int(k_best))]])
    return _timed(
        times,
        "path",
        track,
        tracker,
        targets,
        start=starts,
        seed=seed,
        time_limit=time_limit,
        world=world,
    )


def _rank(result: TransportResult) -> tuple:
    """Ranking of carries: done first, then fewest missed points, then the smallest joint step."""
    path = result.path
    if path is None:
        return (True, np.inf, np.inf)
    return (not result.ok, int((~path.reached).sum()), path.max_joint_step)
