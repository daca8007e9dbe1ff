"""Signed distances of a robot to itself and to a world, over Pinocchio and coal.

:class:`CollisionModel` puts a robot's collision geometry (from its URDF, through
Pinocchio) and a :class:`pinik.World`'s obstacles into one
``pinocchio.GeometryModel`` with the pairs to check:

* robot against robot: the pairs of :meth:`pinik.Robot.self_collision_pairs`
  (the SRDF's, or computed as MoveIt's setup assistant does);
* robot against world: every robot shape that a joint of the chain moves,
  against every obstacle. Shapes fixed to the base cannot be moved away from an
  obstacle by any configuration and are not checked (a base that stands on a
  table touches it).

coal measures on convex shapes: meshes are replaced by their convex hulls
(qhull through coal), which contain the meshes, so a configuration free on the
hulls by a clearance is free on the meshes by at least as much. Distances are
signed (negative: penetration depth) and come with witness points, whose
motion gives the distance's gradient: ``∂d/∂θ = nᵀ (J₂ − J₁)`` for the points
``p₁``, ``p₂`` of the two shapes and the normal ``n`` from the first to the
second (:meth:`CollisionModel.gradient`).

A robot is known here only through :class:`RobotGeometry`, the few things of a
:class:`pinik.Robot` that its collision model reads.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import coal
import numpy as np
import pinocchio as pin

from pinik.collision.hand import bounding_spheres, cold_start
from pinik.core.errors import InvalidArgumentError, NoCollisionGeometryError
from pinik.kernels.bounds import sphere_bounds

if TYPE_CHECKING:
    from pinik.collision.world import World


class RobotGeometry(Protocol):
    """What a collision model reads of a robot (a :class:`pinik.Robot` has all of it)."""

    name: str
    model: pin.Model
    tip_id: int
    base_placement: pin.SE3

    def geometry(self, kind: str) -> pin.GeometryModel:
        """The robot's ``"collision"`` (or ``"visual"``) geometry of its reduced model."""
        ...

    def self_collision_pairs(self) -> list[tuple[int, int]]:
        """Pairs of collision shapes (indices into its geometry) checked against each other."""
        ...


class OutOfTime(Exception):
    """A distance query's deadline passed (caught inside pinik; never raised to users)."""


@dataclass(frozen=True)
class Proximity:
    """A checked pair closer than a margin (index into the model's pairs), with its witnesses.

    Attributes:
        pair: index of the pair in :attr:`CollisionModel.geometry`'s collision pairs.
        distance: signed distance [m] (negative: penetration depth).
        point1, point2: nearest points on the pair's first and second shape (world frame) [m].
        normal: unit normal from the first shape towards the second.
    """

    pair: int
    distance: float
    point1: np.ndarray
    point2: np.ndarray
    normal: np.ndarray


@dataclass(frozen=True)
class Contact:
    """Two shapes closer than a margin.

    Attributes:
        first, second: names of the two shapes (obstacles are ``"world/<name>"``).
        distance: signed distance [m] (negative: penetration depth).
        point1, point2: nearest points on the first and the second shape (world frame) [m].
        normal: unit normal from the first shape towards the second.
    """

    first: str
    second: str
    distance: float
    point1: np.ndarray
    point2: np.ndarray
    normal: np.ndarray


def convex_shape(shape: coal.CollisionGeometry) -> coal.CollisionGeometry:
    """The shape distances are measured on: a mesh's convex hull; a primitive as it is."""
    if not isinstance(shape, coal.BVHModelBase):
        return shape
    copy = type(shape)(shape)
    try:
        copy.buildConvexHull(False, "Qt")
    except Exception:  # coal without qhull: the mesh's own points, taken as convex
        copy.buildConvexRepresentation(False)
    return copy.convex


class _Kept:
    """At most ``size`` values by key, the least recently used dropped first.

    A key holds ``id``s of objects; each value is kept with those objects (so that
    no new object can take a kept id) and with a ``stamp`` of the inputs that can
    change (a value is used again only while its stamp is equal).
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self._items: OrderedDict[tuple, tuple[tuple, tuple, Any]] = OrderedDict()

    def get(self, key: tuple, stamp: tuple = ()) -> Any:
        """The value kept for ``key`` and ``stamp``, or None."""
        kept = self._items.get(key)
        if kept is None or kept[1] != stamp:
            return None
        self._items.move_to_end(key)
        return kept[2]

    def put(self, key: tuple, owners: tuple, stamp: tuple, value: Any) -> None:
        """Keep ``value`` for ``key`` (whose ids are those of ``owners``) and ``stamp``."""
        self._items[key] = (owners, stamp, value)
        self._items.move_to_end(key)
        while len(self._items) > self.size:
            self._items.popitem(last=False)

    def clear(self) -> None:
        """Forget every kept value."""
        self._items.clear()


KEPT_HULLS = 64
"""How many geometry models' convex hulls :func:`convex_shapes` keeps."""

KEPT_MODELS = 16
"""How many collision models :func:`collision_model` keeps."""

_HULLS = _Kept(KEPT_HULLS)
"""Convex hulls by geometry model (key: its id; the model is kept with them).

A module-level cache because its owner, the robot whose geometry this is, lives
in a layer above this one (:mod:`pinik.model`): the collision layer knows a
robot only through :class:`RobotGeometry` and keeps nothing in it. A robot's
geometry model is made once and not changed after, so its identity names every
input of its hulls.
"""


def convex_shapes(geometry: pin.GeometryModel) -> list[coal.CollisionGeometry]:
    """:func:`convex_shape` of every shape of ``geometry``, made once per geometry model.

    The models of one robot with many worlds share its hulls (the last
    :data:`KEPT_HULLS` geometry models' hulls are kept).
    """
    kept = _HULLS.get((id(geometry),))
    if kept is not None:
        return kept
    made = [convex_shape(o.geometry) for o in geometry.geometryObjects]
    _HULLS.put((id(geometry),), (geometry,), (), made)
    return made


def link_capsules(robot: RobotGeometry, radius: float) -> pin.GeometryModel:
    """Capsules along a chain's links: collision geometry for a robot whose URDF has none.

    Each joint of the chain gets a capsule of ``radius`` [m] from its origin to the
    next joint's origin (the last one to the tip frame), and the base one from the
    model's origin to the first joint; segments shorter than 1 mm are left out.
    """
    model = robot.model
    radius = float(radius)
    if not (math.isfinite(radius) and radius > 0):
        raise InvalidArgumentError(f"capsule radius must be a positive length [m], got {radius!r}")
    children: dict[int, list[np.ndarray]] = {}
    for j in range(1, model.njoints):
        children.setdefault(int(model.parents[j]), []).append(model.jointPlacements[j].translation)
    tip = model.frames[robot.tip_id]
    children.setdefault(int(tip.parentJoint), []).append(tip.placement.translation)
    geometry = pin.GeometryModel()
    z = np.array([0.0, 0.0, 1.0])
    for joint, ends in sorted(children.items()):
        for k, end in enumerate(ends):
            length = float(np.linalg.norm(end))
            if length < 1e-3:
                continue
            rotation = pin.Quaternion.FromTwoVectors(z, end / length).matrix()
            placement = pin.SE3(rotation, 0.5 * np.asarray(end))
            name = f"{model.names[joint]}_capsule_{k}"
            geometry.addGeometryObject(
                pin.GeometryObject(name, joint, placement, coal.Capsule(radius, length))
            )
    return geometry


class CollisionModel:
    """A robot's collision geometry and a world's obstacles, with the pairs to check.

    Args:
        robot: the chain (its collision geometry comes from its URDF).
        world: static obstacles, in the frame targets are given in (``robot.base``).
        self_collision: check the robot against itself.

    Raises:
        NoCollisionGeometryError: the robot has no collision geometry on the chain.
    """

    def __init__(
        self, robot: RobotGeometry, world: World | None = None, self_collision: bool = True
    ):
        source = robot.geometry("collision")
        if not any(o.parentJoint != 0 for o in source.geometryObjects):
            raise NoCollisionGeometryError(
                f"{robot.name} has no collision geometry on its chain (no <collision> in its "
                "URDF): give its links collision geometry, or approximate them with "
                "robot.with_capsules(radius)"
            )
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        geometry = self._hulls_and_obstacles(robot, source, world, self_collision)
        self.geometry = geometry
        self.geometry_data = geometry.createData()
        cold_start(self.geometry_data)
        for request in self.geometry_data.distanceRequests:
            request.enable_signed_distance = True
        self.first = np.array([p.first for p in geometry.collisionPairs], dtype=int)
        self.second = np.array([p.second for p in geometry.collisionPairs], dtype=int)
        self.joints = np.array([o.parentJoint for o in geometry.geometryObjects], dtype=int)
        self.names = [o.name for o in geometry.geometryObjects]
        self._centres, self._radii = bounding_spheres(geometry)
        self._margin: float | None = None
        self._broad: Any = None  # the broad phase, made on the first check
        self._world_centres = np.array(
            [o.placement.act(c) for o, c in zip(geometry.geometryObjects, self._centres)]
        ).reshape(-1, 3)
        (self._bound_joints, self._bound_shapes, self._bound_joint_of, self._bound_local) = (
            self._moving_spheres()
        )
        self._boxes = self._obstacle_boxes()

    def _hulls_and_obstacles(
        self,
        robot: RobotGeometry,
        source: pin.GeometryModel,
        world: World | None,
        self_collision: bool,
    ) -> pin.GeometryModel:
        """The robot's convex hulls, then the world's obstacles, with the pairs to check."""
        geometry = pin.GeometryModel()
        for obj, hull in zip(source.geometryObjects, convex_shapes(source)):
            copy = pin.GeometryObject(obj)
            copy.geometry = hull
            geometry.addGeometryObject(copy)
        self.robot_shapes = geometry.ngeoms
        # obstacles are fixed to the universe: robot shapes fixed to it too are on the
        # same body as every obstacle and, as in selfpairs.moving_pairs, not checked
        moving = [k for k, o in enumerate(geometry.geometryObjects) if o.parentJoint != 0]
        pairs: list[tuple[int, int]] = []
        if self_collision:
            pairs += [(a, b) for a, b in robot.self_collision_pairs()]
        if world is not None:
            for obj in world.geometry_objects(robot.base_placement):
                k = geometry.addGeometryObject(obj)
                pairs += [(m, k) for m in moving]
        for a, b in pairs:
            geometry.addCollisionPair(pin.CollisionPair(a, b))
        return geometry

    def _moving_spheres(self) -> tuple[list[int], np.ndarray, np.ndarray, np.ndarray]:
        """The robot's shapes that joints move, for their bounding spheres.

        Returns:
            The joints that carry them; each shape's index, its joint (a position
            in that list) and its sphere's centre in the joint's frame.
        """
        objects = self.geometry.geometryObjects
        on = self.joints[: self.robot_shapes]
        shapes = np.flatnonzero(on != 0)
        joints = sorted(set(on[shapes].tolist()))
        joint_of = np.searchsorted(joints, on[shapes]).astype(np.int64)
        local = np.array([objects[int(k)].placement.act(self._centres[k]) for k in shapes])
        return joints, shapes.astype(np.int64), joint_of, local.reshape(-1, 3)

    def _obstacle_boxes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The pairs with a box obstacle, for the bound on their distance.

        Per pair: its index, the box's rotation, centre and half sides.

        The distance of a shape's bounding sphere to the box bounds its distance far
        better than the box's own sphere (a table's is a metre wide).
        """
        parts: tuple[list, list, list, list] = ([], [], [], [])
        for b in range(self.robot_shapes, self.geometry.ngeoms):
            obstacle = self.geometry.geometryObjects[b]
            if isinstance(obstacle.geometry, coal.Box):
                M = obstacle.placement
                pairs = np.flatnonzero(self.second == b)
                each = (M.rotation, M.translation, obstacle.geometry.halfSide)
                parts[0].append(pairs)
                for values, v in zip(parts[1:], each):
                    values.append(np.repeat(np.asarray(v, dtype=float)[None], len(pairs), axis=0))
        if not parts[0]:
            return (
                np.zeros(0, dtype=np.int64),
                np.zeros((0, 3, 3)),
                np.zeros((0, 3)),
                np.zeros((0, 3)),
            )
        pairs, R, t, half = (np.concatenate(v) for v in parts)
        return pairs.astype(np.int64), R, t, half

    @property
    def pairs(self) -> int:
        """Number of checked pairs."""
        return int(self.first.size)

    def update(self, q: np.ndarray) -> None:
        """Place every shape at configuration ``q``."""
        pin.updateGeometryPlacements(
            self.model, self.data, self.geometry, self.geometry_data, np.asarray(q, dtype=float)
        )

    def free(self, q: np.ndarray, clearance: float = 0.0) -> bool:
        """No checked pair is closer than ``clearance`` [m] at ``q``.

        Pinocchio's broad phase (``BroadPhaseManager_NaiveCollisionManager``)
        first compares the shapes' bounding boxes, grown by the clearance, and
        coal checks only the pairs whose boxes meet, stopping at the first
        collision: most pairs of a robot are far apart at most configurations
        (2-17× quicker than checking every pair; ``scripts/bench_checks.py``).
        Pinocchio's DynamicAABBTreeArray manager is not used: it misses pairs
        on robots with many shapes fixed to the base (Tiago).
        """
        if not self.first.size:
            return True
        if self._margin != clearance:
            for request in self.geometry_data.collisionRequests:
                request.security_margin = clearance
            self._margin = clearance
        if self._broad is None:
            self._broad = pin.BroadPhaseManager_NaiveCollisionManager(
                self.model, self.geometry, self.geometry_data
            )
        return not pin.computeCollisions(
            self.model, self.data, self._broad, np.asarray(q, dtype=float), True
        )

    def _candidates(self, margin: float) -> np.ndarray:
        """Pairs whose distance bound is below ``margin`` (placements up to date)."""
        return np.flatnonzero(self._lower_bounds() < margin)

    def near(self, q: np.ndarray, margin: float, deadline: float | None = None) -> list[Proximity]:
        """Pairs closer than ``margin`` [m] at ``q``, with their witness points.

        Raises:
            OutOfTime: ``deadline`` (a ``time.perf_counter()`` time) passed during the query.
        """
        if not self.first.size:
            return []
        self.update(q)
        out = []
        for k in self._candidates(margin).tolist():
            if deadline is not None and time.perf_counter() > deadline:
                raise OutOfTime
            result = pin.computeDistance(self.geometry, self.geometry_data, k)
            if result.min_distance < margin:
                out.append(
                    Proximity(
                        k,
                        float(result.min_distance),
                        np.array(result.getNearestPoint1()),
                        np.array(result.getNearestPoint2()),
                        np.array(result.normal),
                    )
                )
        return out

    def _lower_bounds(self) -> np.ndarray:
        """A lower bound of each pair's distance, from bounding spheres (placements up to date)."""
        oMi = self.data.oMi
        placements = [oMi[joint] for joint in self._bound_joints]
        R = np.array([M.rotation for M in placements]).reshape(-1, 3, 3)
        t = np.array([M.translation for M in placements]).reshape(-1, 3)
        gap = np.empty(self.first.size)
        boxes = self._boxes
        sphere_bounds(
            R,
            t,
            self._bound_joint_of,
            self._bound_shapes,
            self._bound_local,
            self._world_centres.copy(),  # obstacles stay where they are
            self.first,
            self.second,
            self._radii,
            *boxes,
            gap,
        )
        return gap

    def clearance(self, q: np.ndarray) -> float:
        """Smallest signed distance over the checked pairs at ``q`` [m] (inf without pairs).

        Pairs are measured in the order of a lower bound of their distance (from
        bounding spheres) until the bound passes the smallest distance so far.
        """
        if not self.first.size:
            return math.inf
        self.update(q)
        bound = self._lower_bounds()
        best = math.inf
        for k in np.argsort(bound).tolist():
            if bound[k] >= best:
                break
            best = min(best, pin.computeDistance(self.geometry, self.geometry_data, k).min_distance)
        return float(best)

    def contacts(self, q: np.ndarray, margin: float = 0.0) -> list[Contact]:
        """The pairs closer than ``margin`` [m] at ``q``, closest first."""
        found = [
            Contact(
                self.names[self.first[p.pair]],
                self.names[self.second[p.pair]],
                p.distance,
                p.point1,
                p.point2,
                p.normal,
            )
            for p in self.near(q, margin)
        ]
        return sorted(found, key=lambda c: c.distance)

    def gradient(self, near: Proximity) -> np.ndarray:
        """Gradient of a pair's signed distance over the joint velocities (nv,).

        Reads the joint Jacobians of the last ``pinocchio.computeJointJacobians``.
        """
        k, n = near.pair, near.normal
        grad = np.zeros(self.model.nv)
        for joint, point, sign in (
            (self.joints[self.first[k]], near.point1, -1.0),
            (self.joints[self.second[k]], near.point2, 1.0),
        ):
            if joint == 0:
                continue
            J = pin.getJointJacobian(
                self.model, self.data, int(joint), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
            lever = np.asarray(point) - self.data.oMi[int(joint)].translation
            grad += sign * (n @ (J[:3] - pin.skew(lever) @ J[3:]))
        return grad


_MODELS = _Kept(KEPT_MODELS)
"""Collision models by (robot, world, self_collision), while the world holds the same obstacles.

Module-level for the reason of :data:`_HULLS` (a robot, their owner, is above this
layer). The key holds the ids of the robot and the world (both kept with the
model) and the self-collision switch; the stamp is the world's obstacles
(obstacles are immutable, so equal obstacles are the same geometry). The rest a
model reads of a robot (its geometry, base placement and self-collision pairs)
is fixed when the robot is made.
"""


def collision_model(
    robot: RobotGeometry, world: World | None = None, self_collision: bool = True
) -> CollisionModel:
    """The :class:`CollisionModel` of ``robot`` and ``world`` (the last :data:`KEPT_MODELS` kept).

    A kept model is used again while the world holds the same obstacles.
    """
    key = (id(robot), id(world), bool(self_collision))
    obstacles = () if world is None else world.obstacles
    kept = _MODELS.get(key, obstacles)
    if kept is not None:
        return kept
    made = CollisionModel(robot, world, self_collision)
    _MODELS.put(key, (robot, world), obstacles, made)
    return made
