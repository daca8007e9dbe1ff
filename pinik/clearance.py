"""Signed distances of a robot to itself and to a world: collision checks and search residuals.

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
second. :func:`repair` uses it: Levenberg-Marquardt on the target's residual
plus one row per pair that is closer than it should be, so that a pose
solution in collision slides to a free one nearby (the null space of a
redundant arm, a wrist that turns out of a shelf board). A target that no
repair frees is reached only in collision; :mod:`pinik.closest` then finds the
free configuration nearest it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin

from .collision import bounding_spheres, cold_start
from .errors import InvalidArgumentError, NoCollisionGeometryError
from .local import ChainProblem
from .search import Box, LocalRuns, bayes_estimate

if TYPE_CHECKING:
    from .robot import Robot
    from .settings import Settings
    from .targets import Target
    from .world import World

BUFFER = 1e-3
"""How much farther than the clearance a repaired configuration is pushed [m] (so it stays free)."""

PENETRATION = 1.0
"""Weight of a missing clearance [m] against the target's residual rows in a repair."""

COLLIDED = 1.0
"""Objective added to a local end point that is in collision, so free ones always rank first."""

MAX_REPAIRS = 12
"""Repairs per search: past them, end points in collision are only counted (an unreachable
target's search then costs little more than without collisions)."""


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


def convex_shapes(geometry: pin.GeometryModel) -> list[coal.CollisionGeometry]:
    """:func:`convex_shape` of every shape of ``geometry``, made once per geometry model.

    The models of one robot with many worlds share its hulls.
    """
    kept = _HULLS.get(id(geometry))
    if kept is not None and kept[0] is geometry:
        return kept[1]
    made = [convex_shape(o.geometry) for o in geometry.geometryObjects]
    if len(_HULLS) > 64:
        _HULLS.clear()
    _HULLS[id(geometry)] = (geometry, made)
    return made


_HULLS: dict[int, tuple[pin.GeometryModel, list[coal.CollisionGeometry]]] = {}


def link_capsules(robot: Robot, radius: float) -> pin.GeometryModel:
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

    def __init__(self, robot: Robot, world: World | None = None, self_collision: bool = True):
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
        geometry = pin.GeometryModel()
        for obj, hull in zip(source.geometryObjects, convex_shapes(source)):
            copy = pin.GeometryObject(obj)
            copy.geometry = hull
            geometry.addGeometryObject(copy)
        self.robot_shapes = geometry.ngeoms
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
        self._world_centres = np.array(
            [o.placement.act(c) for o, c in zip(geometry.geometryObjects, self._centres)]
        ).reshape(-1, 3)
        # bounding-sphere centres of the robot's shapes in their joint's frame, by joint
        self._by_joint = []
        for joint in sorted(set(self.joints[: self.robot_shapes].tolist()) - {0}):
            shapes = np.flatnonzero(self.joints[: self.robot_shapes] == joint)
            local = np.array([geometry.geometryObjects[int(k)].placement.act(self._centres[k])
                              for k in shapes])  # fmt: skip
            self._by_joint.append((int(joint), shapes, local))
        # obstacle boxes: the distance of a shape's bounding sphere to the box bounds its
        # distance far better than the box's own sphere (a table's is a metre wide)
        self._boxes = []
        for b in range(self.robot_shapes, geometry.ngeoms):
            shape = geometry.geometryObjects[b].geometry
            if isinstance(shape, coal.Box):
                M = geometry.geometryObjects[b].placement
                ks = np.flatnonzero(self.second == b)
                self._boxes.append((ks, self.first[ks], M.rotation.copy(), M.translation.copy(),
                                    np.array(shape.halfSide)))  # fmt: skip

    @property
    def pairs(self) -> int:
        """Number of checked pairs."""
        return int(self.first.size)

    def update(self, q: np.ndarray) -> None:
        """Place every shape at configuration ``q``."""
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data,
                                     np.asarray(q, dtype=float))  # fmt: skip

    def free(self, q: np.ndarray, clearance: float = 0.0) -> bool:
        """No checked pair is closer than ``clearance`` [m] at ``q``."""
        if not self.first.size:
            return True
        if self._margin != clearance:
            for request in self.geometry_data.collisionRequests:
                request.security_margin = clearance
            self._margin = clearance
        q = np.asarray(q, dtype=float)
        return not pin.computeCollisions(self.model, self.data, self.geometry,
                                         self.geometry_data, q, True)  # fmt: skip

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
                out.append(Proximity(k, float(result.min_distance),
                                     np.array(result.getNearestPoint1()),
                                     np.array(result.getNearestPoint2()),
                                     np.array(result.normal)))  # fmt: skip
        return out

    def _lower_bounds(self) -> np.ndarray:
        """A lower bound of each pair's distance, from bounding spheres (placements up to date)."""
        oMi = self.data.oMi
        world = self._world_centres.copy()  # obstacles stay where they are
        for joint, shapes, local in self._by_joint:  # shapes ride on their joints
            M = oMi[joint]
            world[shapes] = local @ M.rotation.T + M.translation
        gap = np.linalg.norm(world[self.first] - world[self.second], axis=1)
        gap -= self._radii[self.first] + self._radii[self.second]
        for ks, shapes, R, t, half in self._boxes:
            local = (world[shapes] - t) @ R
            outside = np.linalg.norm(np.maximum(np.abs(local) - half, 0.0), axis=1)
            gap[ks] = np.maximum(gap[ks], outside - self._radii[shapes])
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
            )  # fmt: skip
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
            J = pin.getJointJacobian(self.model, self.data, int(joint),
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)  # fmt: skip
            lever = np.asarray(point) - self.data.oMi[int(joint)].translation
            grad += sign * (n @ (J[:3] - pin.skew(lever) @ J[3:]))
        return grad


class _Repair:
    """A target's residual plus the missing clearance of pairs too close (see :func:`repair`)."""

    def __init__(
        self,
        problem: ChainProblem,
        collisions: CollisionModel,
        clearance: float,
        deadline: float | None,
    ) -> None:
        self.problem, self.collisions = problem, collisions
        self.deadline = deadline
        self.best: np.ndarray | None = None  # the last point a step was accepted at
        self.want = clearance + BUFFER
        self.weight = problem.settings.weight
        self.missing = 0  # rows of pairs too close at the last residual

    def residual(self, theta: np.ndarray, jacobian: bool) -> tuple[np.ndarray, np.ndarray | None]:
        e, Je = self.problem.residual_and_jacobian(theta, self.weight)
        m = e.shape[0]
        q = self.problem.robot.q_from_theta(theta)
        close = self.collisions.near(q, self.want, self.deadline)
        rows = [p for p in close if p.distance < self.want]
        missing = [PENETRATION * (self.want - p.distance) for p in rows]
        self.missing = len(missing)
        r = np.concatenate([e, missing])
        if not jacobian:
            return r, None
        J = np.empty((m + len(rows), theta.shape[0]))
        J[:m] = Je
        if rows:
            pin.computeJointJacobians(self.collisions.model, self.collisions.data, q)
            for i, p in enumerate(rows):
                J[m + i] = -PENETRATION * self.collisions.gradient(p)
        return r, J


def repair(
    problem: ChainProblem,
    collisions: CollisionModel,
    theta: np.ndarray,
    clearance: float = 0.0,
    iterations: int = 30,
    deadline: float | None = None,
) -> np.ndarray:
    """Slide ``theta`` to a configuration that reaches the target and keeps ``clearance``.

    Levenberg-Marquardt on the target's residual and, for every pair closer
    than ``clearance`` plus a small buffer, the missing distance (its gradient
    from the witness points); joints stay in the problem's box. Returns the end
    point; whether it reaches the target and is free is for the caller to check.
    """
    x = np.array(theta, dtype=float)
    if deadline is not None and time.perf_counter() > deadline:
        return x
    fit = _Repair(problem, collisions, clearance, deadline)
    try:
        return _repair_steps(fit, problem.box, x, iterations, deadline)
    except OutOfTime:  # the best point so far is where the caller's time ended
        return fit.best if fit.best is not None else x


def _repair_steps(
    fit: _Repair, box, x: np.ndarray, iterations: int, deadline: float | None
) -> np.ndarray:
    """The iterations of :func:`repair` (``fit.best`` follows the accepted points)."""
    fit.best = x
    r, J = fit.residual(x, True)
    cost = float(r @ r)
    lam = 1e-3
    for _ in range(iterations):
        if deadline is not None and time.perf_counter() > deadline:
            break
        assert J is not None
        g = J.T @ r
        at_low, at_high = x <= box.lower + 1e-12, x >= box.upper - 1e-12
        free = ~(((at_low & (g > 0)) | (at_high & (g < 0))) & ~box.periodic)
        A = J[:, free].T @ J[:, free]
        while True:  # raise the damping until a step lowers the cost
            step = np.zeros_like(x)
            damped = A + lam * np.diag(np.diag(A) + 1e-9)
            step[free] = -np.linalg.solve(damped, g[free])
            x_new = inside_box(box, x + step)
            r_new, _ = fit.residual(x_new, False)
            cost_new = float(r_new @ r_new)
            if cost_new < cost:
                break
            lam *= 10.0
            if lam > 1e6 or (deadline is not None and time.perf_counter() > deadline):
                return x
        x, cost = x_new, cost_new
        fit.best = x
        lam = max(lam * 0.3, 1e-9)
        r, J = fit.residual(x, True)
        if not fit.missing and cost < 1e-24:
            break
    return x


def inside_box(box: Box, x: np.ndarray) -> np.ndarray:
    """``x`` inside ``box``: bounded joints clamped, periodic ones wrapped into their turn."""
    wrapped = box.center + np.mod(x - box.center + np.pi, 2 * np.pi) - np.pi
    return np.where(box.periodic, wrapped, np.clip(x, box.lower, box.upper))


class CollisionProblem(ChainProblem):
    """An IK problem whose solutions must be free of collisions (a :class:`~pinik.search.Problem`).

    The objective the global search samples is the target's (collisions are
    checked where they matter, at the end of local searches): every end point
    of the compiled Levenberg-Marquardt that reaches the target is checked
    against ``collisions``; on a chain with joints to spare for the target, one
    in collision is repaired (:func:`repair`) and counts as a solution only if
    the repaired point still reaches the target and keeps ``clearance``. An end
    point in collision ranks behind every free one (its objective is raised by
    :data:`COLLIDED`), so the closest configuration of an unreachable target is
    a free one when any was met.

    Attributes:
        collided: end points that reached the target but stayed in collision.
        repairs: repairs run.
    """

    def __init__(
        self,
        robot: Robot,
        target: Target,
        settings: Settings,
        collisions: CollisionModel,
        clearance: float = 0.0,
        box=None,
        deadline: float | None = None,
    ) -> None:
        super().__init__(robot, target, settings, box)
        if not (isinstance(clearance, (int, float)) and math.isfinite(clearance)):
            raise InvalidArgumentError(f"clearance must be a finite number [m], got {clearance!r}")
        self.collisions = collisions
        self.clearance = float(clearance)
        self.deadline = deadline
        self.collided = 0
        self.repairs = 0
        self.successes = 0
        # a repair slides along the target's solution set: with no more joints than the
        # target constrains, solutions are isolated and there is nowhere to slide
        self.redundant = robot.dof > self.rank
        self._colliding = np.empty((0, self.box.dim))  # distinct end points left in collision

    @property
    def colliding(self) -> np.ndarray:
        """The distinct configurations found that reach the target in collision, (k, dof)."""
        return self._colliding

    def exhausted(self) -> str | None:
        """``"only_in_collision"`` when every configuration that reaches the target collides.

        That is: none was free so far, and the Bayesian estimate of the number of
        distinct such configurations is no more than those found.
        """
        w = self._colliding.shape[0]
        if self.successes or not w:
            return None
        return "only_in_collision" if bayes_estimate(w, self.collided) < w + 0.5 else None

    def local(self, x0: np.ndarray, first_only: bool) -> LocalRuns:
        """Levenberg-Marquardt from each row of ``x0``, then the collision check and repair."""
        xs, fs, oks, infos = [], [], [], []
        start = 0
        while start < x0.shape[0]:
            runs = super().local(x0[start:], first_only)
            start += runs.x.shape[0]
            assert runs.info is not None  # the chain's local searches carry their errors
            for x, f, ok, info in zip(runs.x, runs.f, runs.success, runs.info):
                x, f, ok, info = self._checked(x, float(f), bool(ok), info)
                xs.append(x)
                fs.append(f)
                oks.append(ok)
                infos.append(info)
            if first_only and oks and oks[-1]:
                break
            if not first_only:
                break
        d = self.box.dim
        return LocalRuns(np.array(xs).reshape(-1, d), np.array(fs), np.array(oks, dtype=bool),
                         np.array(infos).reshape(-1, 3))  # fmt: skip

    def _checked(self, x, f, ok, info) -> tuple[np.ndarray, float, bool, np.ndarray]:
        q = self.robot.q_from_theta(x)
        if self.collisions.free(q, self.clearance):
            self.successes += int(ok)
            gap = self.collisions.clearance(q) if ok else math.nan  # measured where it is reported
            return x, f, ok, np.array([info[0], info[1], gap])
        known = self._colliding.shape[0] and (
            self.box.distance(self._colliding, x).min() < self.settings.distinct
        )
        closest = None
        late = self.deadline is not None and time.perf_counter() > self.deadline
        if ok and not known and self.repairs < MAX_REPAIRS and self.redundant and not late:
            # a new configuration in collision: slide it to a free one
            self.repairs += 1
            y = repair(self, self.collisions, x, self.clearance, deadline=self.deadline)
            for finish in (False, True):  # the repaired point, or LM on the target from it
                if finish:
                    y = super().local(y[None], True).x[0]
                runs = self.measure(y)
                assert runs.info is not None
                qy = self.robot.q_from_theta(y)
                if not self.collisions.free(qy, self.clearance):
                    continue
                if runs.success[0]:
                    self.successes += 1
                    gap = self.collisions.clearance(qy)
                    return y, float(runs.f[0]), True, np.array([*runs.info[0][:2], gap])
                if closest is None:  # free, near the target: what an unreachable one gets
                    closest = (y, float(runs.f[0]), False, np.array([*runs.info[0][:2], math.nan]))
        if ok:
            self._colliding = (
                np.concatenate([self._colliding, x[None]]) if not known else (self._colliding)
            )
            self.collided += 1
        if closest is not None:
            return closest
        return x, f + COLLIDED, False, np.array([info[0], info[1], math.nan])


_MODELS: dict[tuple[int, int, bool], tuple[Robot, World | None, tuple, CollisionModel]] = {}


def collision_model(
    robot: Robot, world: World | None = None, self_collision: bool = True
) -> CollisionModel:
    """The :class:`CollisionModel` of ``robot`` and ``world`` (the last ones made are kept).

    A kept model is used again while the world holds the same obstacles.
    """
    key = (id(robot), id(world), bool(self_collision))
    obstacles = () if world is None else world.obstacles
    kept = _MODELS.get(key)
    if kept is not None and kept[0] is robot and kept[1] is world and kept[2] == obstacles:
        return kept[3]
    made = CollisionModel(robot, world, self_collision)
    if len(_MODELS) > 16:
        _MODELS.clear()
    _MODELS[key] = (robot, world, obstacles, made)
    return made
