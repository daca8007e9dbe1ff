"""Collision checks of a hand (finger–finger, finger–palm) and of a hand against a grasped object.

The hand's collision geometry comes from its URDF through Pinocchio's
GeometryModel; coal does the geometry. The pairs checked are those of
:func:`pinik.collision.selfpairs.moving_pairs`, the rule a robot's computed
self-collision pairs start from too: two geometries on one joint never move
against each other, and geometries on adjacent links (one hangs from the other,
links without geometry skipped) always touch; neither is checked. A pair is a
collision when the two shapes overlap by more than ``tolerance``: fingertips are
meant to touch the object, and neighbouring fingers may brush each other.
Collision queries use coal's security margin (negative: allowed overlap), so a
yes/no check does not compute distances.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from pinik.collision.selfpairs import moving_pairs

CONTACT_TOLERANCE = 1e-3
"""Allowed overlap of two shapes before it counts as a collision [m]."""


@dataclass(frozen=True)
class CollisionReport:
    """The outcome of a collision check.

    Attributes:
        free: no pair overlaps by more than the tolerance.
        min_distance: smallest signed distance among the pairs closer than the
            report margin [m] (negative: overlap; inf when none is that close).
        collisions: the offending pairs, (name, name, signed distance).
    """

    free: bool
    min_distance: float
    collisions: tuple[tuple[str, str, float], ...]


@dataclass(frozen=True)
class Proximity:
    """A pair of shapes closer than a margin: witness points and normal in the model frame.

    Attributes:
        pair: index of the pair in the checked scene.
        first, second: geometry indices of the two shapes (``second`` may be the object).
        distance: signed distance [m] (negative: overlap).
        point1, point2: witness points on the first and the second shape (model frame) [m].
        normal: unit normal from the first shape towards the second (model frame).
        joint1, joint2: the joints (of the model) the shapes are fixed to; 0 for the
            model's root and for the object.
        on_object: the second shape is the held object (fixed in the world, not to the model).
    """

    pair: int
    first: int
    second: int
    distance: float
    point1: np.ndarray
    point2: np.ndarray
    normal: np.ndarray
    joint1: int = 0
    joint2: int = 0
    on_object: bool = False


def cold_start(data: pin.GeometryData) -> None:
    """Make every query of ``data`` start GJK from coal's default guess.

    Without a warm start from the previous query, the same configuration always
    gives the same answer (searches that use distances are reproducible), and a
    stale guess cannot let a penetrating pair pass as free.
    """
    with warnings.catch_warnings():  # coal marks the switch deprecated, yet still reads it
        warnings.simplefilter("ignore", DeprecationWarning)
        for request in [*data.distanceRequests, *data.collisionRequests]:
            request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
            request.enable_cached_gjk_guess = False


def bounding_spheres(geometry: pin.GeometryModel) -> tuple[np.ndarray, np.ndarray]:
    """Centre (in the shape's own frame) and radius of each shape's bounding sphere.

    The sphere is coal's AABB radius around the AABB centre.
    """
    centres, radii = [], []
    for obj in geometry.geometryObjects:
        obj.geometry.computeLocalAABB()
        centres.append(np.array(obj.geometry.aabb_center))
        radii.append(float(obj.geometry.aabb_radius))
    return np.array(centres).reshape(-1, 3), np.array(radii)


class _Scene:
    """A geometry model with its pairs and data, and the margin its requests are set to.

    Every shape also has a bounding sphere (coal's AABB radius around its AABB
    centre), so a proximity query only asks coal about pairs whose spheres are
    within the margin.
    """

    def __init__(self, geometry: pin.GeometryModel) -> None:
        self.geometry = geometry
        self.data = geometry.createData()
        self.margin: float | None = None
        cold_start(self.data)
        self.centres, self.radii = bounding_spheres(geometry)
        pairs = geometry.collisionPairs
        self.first = np.array([p.first for p in pairs], dtype=int)
        self.second = np.array([p.second for p in pairs], dtype=int)

    def candidates(self, margin: float) -> np.ndarray:
        """Pairs whose bounding spheres are closer than ``margin`` (placements up to date)."""
        if self.first.size == 0:
            return self.first
        oMg = self.data.oMg
        world = np.array([oMg[i].act(c) for i, c in enumerate(self.centres)])
        gap = np.linalg.norm(world[self.first] - world[self.second], axis=1)
        gap -= self.radii[self.first] + self.radii[self.second]
        return np.flatnonzero(gap < margin)

    def set_margin(self, margin: float) -> None:
        if self.margin != margin:
            for request in self.data.collisionRequests:
                request.security_margin = margin
            self.margin = margin


class HandCollisions:
    """Collision checker of a hand, optionally with one object held in the world.

    Args:
        model: the hand's (or the arm and hand's) Pinocchio model.
        geometry: its collision geometry.
        tolerance: allowed overlap [m].
    """

    def __init__(
        self, model: pin.Model, geometry: pin.GeometryModel, tolerance: float = CONTACT_TOLERANCE
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.tolerance = tolerance
        geom = pin.GeometryModel(geometry)
        for a, b in moving_pairs(model, geom):
            geom.addCollisionPair(pin.CollisionPair(a, b))
        self.hand_geoms = len(geom.geometryObjects)
        self._hand = _Scene(geom)
        self._object_key: int | None = None
        self._object: _Scene | None = None
        self._object_shape = None  # the object's coal geometry, kept alive while its scene is used

    @property
    def geometry(self) -> pin.GeometryModel:
        """The hand's geometry model with the checked pairs."""
        return self._hand.geometry

    @property
    def pairs(self) -> int:
        """Number of checked pairs (without an object)."""
        return len(self._hand.geometry.collisionPairs)

    def _scene(self, shape, placement: pin.SE3 | None) -> _Scene:
        if shape is None:
            return self._hand
        if self._object_key != id(shape) or self._object is None:
            geom = pin.GeometryModel(self._hand.geometry)
            oid = geom.addGeometryObject(pin.GeometryObject("object", 0, pin.SE3.Identity(), shape))
            for k in range(self.hand_geoms):
                geom.addCollisionPair(pin.CollisionPair(k, oid))
            self._object, self._object_key = _Scene(geom), id(shape)
            self._object_shape = shape
        scene = self._object
        scene.geometry.geometryObjects[scene.geometry.ngeoms - 1].placement = (
            placement if placement is not None else pin.SE3.Identity()
        )
        return scene

    def free(self, q: np.ndarray, shape=None, placement: pin.SE3 | None = None) -> bool:
        """True when no pair overlaps by more than the tolerance."""
        scene = self._scene(shape, placement)
        scene.set_margin(-self.tolerance)
        return not pin.computeCollisions(
            self.model, self.data, scene.geometry, scene.data, np.asarray(q, dtype=float), True
        )

    def near(
        self, q: np.ndarray, margin: float, shape=None, placement: pin.SE3 | None = None
    ) -> list[Proximity]:
        """Pairs closer than ``margin`` [m], with their witness points (model frame)."""
        q = np.asarray(q, dtype=float)
        scene = self._scene(shape, placement)
        pin.updateGeometryPlacements(self.model, self.data, scene.geometry, scene.data, q)
        geoms = scene.geometry.geometryObjects
        out = []
        for k in scene.candidates(margin).tolist():
            result = pin.computeDistance(scene.geometry, scene.data, k)
            if result.min_distance >= margin:
                continue
            pair = scene.geometry.collisionPairs[k]
            on_object = pair.second >= self.hand_geoms
            out.append(
                Proximity(
                    k,
                    pair.first,
                    pair.second,
                    float(result.min_distance),
                    np.array(result.getNearestPoint1()),
                    np.array(result.getNearestPoint2()),
                    np.array(result.normal),
                    joint1=int(geoms[pair.first].parentJoint),
                    joint2=0 if on_object else int(geoms[pair.second].parentJoint),
                    on_object=on_object,
                )
            )
        return out

    def check(
        self,
        q: np.ndarray,
        shape=None,
        placement: pin.SE3 | None = None,
        report_margin: float = 2e-3,
    ) -> CollisionReport:
        """Full report for configuration ``q``, with ``shape`` (coal geometry) at ``placement``."""
        scene = self._scene(shape, placement)
        close = self.near(q, report_margin, shape, placement)
        names = scene.geometry.geometryObjects
        bad = tuple(
            (names[p.first].name, names[p.second].name, p.distance)
            for p in close
            if p.distance < -self.tolerance
        )
        lowest = min((p.distance for p in close), default=float("inf"))
        return CollisionReport(not bad, lowest, bad)
