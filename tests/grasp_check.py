"""An independent re-check of a grasp answer: plain Pinocchio FK and coal distances.

Nothing of pinik's collision checker or fingertip code is used: the URDF is read
again with ``pin.buildModelFromUrdf`` / ``pin.buildGeomFromUrdf``, the pairs to
check are chosen here from the URDF's link tree, coal computes the signed
distances, and the fingertips come from ``pin.framesForwardKinematics``.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import coal
import example_robot_data
import numpy as np
import pinocchio as pin

MODELS = Path(__file__).resolve().parent.parent / "models"
ALLOWED_OVERLAP = 1e-3
"""Overlap two shapes may have before they collide [m] (pads touch the object, fingers brush)."""
NUMERIC = 1e-7
"""Slack for verdicts on the boundary [m]."""


def urdf_path(hand_name: str) -> Path:
    """The URDF file of a shipped hand or of an example-robot-data hand."""
    shipped = MODELS / f"{hand_name}.urdf"
    if shipped.exists():
        return shipped
    if hand_name == "allegro_right_hand":
        robots = Path(example_robot_data.getModelPath("allegro_hand_description/urdf"))
        return robots / "allegro_hand_description" / "urdf" / "allegro_right_hand.urdf"
    raise KeyError(hand_name)


@dataclass(frozen=True)
class Checked:
    """What the independent check measured for one posture."""

    tips: np.ndarray
    errors: np.ndarray
    min_distance: float
    overlaps: list[tuple[str, str, float]]
    in_limits: bool

    @property
    def collision_free(self) -> bool:
        return not self.overlaps


class IndependentHand:
    """A hand read straight from its URDF, with its own pair list and coal objects."""

    def __init__(self, hand_name: str) -> None:
        path = urdf_path(hand_name)
        self.model = pin.buildModelFromUrdf(str(path))
        self.data = self.model.createData()
        self.geom = pin.buildGeomFromUrdf(
            self.model, str(path), pin.GeometryType.COLLISION, package_dirs=[str(path.parent)]
        )
        self.gdata = self.geom.createData()
        self.pairs = self._pairs(path)

    def link_of(self, geometry_index: int) -> str:
        """The URDF link a collision geometry belongs to."""
        return self.model.frames[self.geom.geometryObjects[geometry_index].parentFrame].name

    def _pairs(self, path: Path) -> list[tuple[int, int]]:
        """Pairs of geometries on links that are neither rigidly joined nor neighbours.

        Links joined by fixed joints form one rigid body. Two bodies are
        neighbours when one is the other's nearest ancestor body that has
        collision geometry (they touch at their joint).
        """
        root = ET.parse(path).getroot()
        parent = {}
        for joint in root.findall("joint"):
            child = joint.find("child").get("link")
            parent[child] = (joint.find("parent").get("link"), joint.get("type"))

        def body(link: str) -> str:
            while link in parent and parent[link][1] == "fixed":
                link = parent[link][0]
            return link

        links = [self.link_of(i) for i in range(self.geom.ngeoms)]
        with_geometry = {body(link) for link in links}

        def geometric_parent(b: str) -> str | None:
            while b in parent:
                b = body(parent[b][0])
                if b in with_geometry:
                    return b
            return None

        out = []
        for i in range(self.geom.ngeoms):
            for j in range(i + 1, self.geom.ngeoms):
                bi, bj = body(links[i]), body(links[j])
                if bi == bj or geometric_parent(bi) == bj or geometric_parent(bj) == bi:
                    continue
                out.append((i, j))
        return out

    def configuration(self, hand, q: np.ndarray) -> np.ndarray:
        """The pinik hand's configuration in this model (matched by joint name)."""
        out = pin.neutral(self.model)
        for j in range(1, hand.model.njoints):
            name = hand.model.names[j]
            out[self.model.idx_qs[self.model.getJointId(name)]] = q[hand.model.idx_qs[j]]
        return out

    def check(self, hand, q, wrist: pin.SE3, goals: np.ndarray, obj=None) -> Checked:
        """Fingertips, joint limits and signed distances of a posture (the object included)."""
        x = self.configuration(hand, np.asarray(q, dtype=float))
        pin.framesForwardKinematics(self.model, self.data, x)
        tips = np.array(
            [wrist.act(self.data.oMf[self.model.getFrameId(t)].translation) for t in hand.tips]
        )
        in_limits = bool(
            np.all(x >= self.model.lowerPositionLimit - 1e-12)
            and np.all(x <= self.model.upperPositionLimit + 1e-12)
        )
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata, x)
        placed = [
            (self.link_of(i), o.geometry, wrist * self.gdata.oMg[i])
            for i, o in enumerate(self.geom.geometryObjects)
        ]
        pairs = [(placed[i], placed[j]) for i, j in self.pairs]
        if obj is not None:
            shape = ("object", _coal_shape(obj), obj.placement)
            pairs += [(p, shape) for p in placed]
        lowest, overlaps = np.inf, []
        for (name1, g1, M1), (name2, g2, M2) in pairs:
            d = _signed_distance(g1, M1, g2, M2)
            lowest = min(lowest, d)
            if d < -ALLOWED_OVERLAP - NUMERIC:
                overlaps.append((name1, name2, d))
        return Checked(
            tips, np.linalg.norm(tips - goals, axis=1), float(lowest), overlaps, in_limits
        )


def _coal_shape(obj):
    """The object as a coal shape, from its own dimensions."""
    kind = type(obj).__name__
    if kind == "Cylinder":
        return coal.Cylinder(obj.radius, obj.length)
    if kind == "Box":
        return coal.Box(*obj.size)
    if kind == "Sphere":
        return coal.Sphere(obj.radius)
    raise TypeError(kind)


def _signed_distance(g1, M1: pin.SE3, g2, M2: pin.SE3) -> float:
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    result = coal.DistanceResult()
    T1 = coal.Transform3s(M1.rotation, M1.translation)
    T2 = coal.Transform3s(M2.rotation, M2.translation)
    return float(coal.distance(g1, T1, g2, T2, request, result))


@functools.cache
def independent(hand_name: str) -> IndependentHand:
    return IndependentHand(hand_name)


def assert_valid_grasp(hand, g, obj=None, *, tolerance: float = 1e-4) -> Checked:
    """Re-check a :class:`pinik.GraspResult` independently; assert it says what it is.

    The tips are where the result says (errors match), ``reached`` agrees with
    the errors, the posture is within the joint limits, and a result that calls
    itself collision-free has no pair overlapping by more than the allowance.
    A result that says it collides must collide here too.
    """
    check = independent(hand.name).check(hand, g.q, g.wrist, g.goals, obj)
    assert check.in_limits, "joints out of their limits"
    assert np.allclose(check.errors, g.fingertip_errors, atol=1e-9), (
        check.errors,
        g.fingertip_errors,
    )
    assert g.reached == bool(check.errors.max() <= tolerance), (g.reached, check.errors)
    if g.collision_free:
        assert check.collision_free, f"claims collision-free, overlaps: {check.overlaps}"
    else:
        assert check.min_distance < -ALLOWED_OVERLAP + 1e-6, (
            f"claims a collision ({g.collisions}), none found (lowest {check.min_distance})"
        )
    return check


@functools.cache
def hand(name: str):
    """A pinik hand, loaded once: ``"allegro"`` names example-robot-data's right Allegro hand."""
    import pinik

    if name == "allegro":
        return pinik.load_hand("allegro_right_hand", thumb="link_15.0_tip")
    return pinik.load_hand(name)


def reachable_goals(h, seed: int) -> np.ndarray:
    """Fingertips of a random collision-free posture at a random wrist placement."""
    rng = np.random.default_rng(seed)
    model = independent(h.name)
    while True:
        q = h.lower + rng.uniform(0.05, 0.7, size=h.nq) * (h.upper - h.lower)
        if model.check(h, q, pin.SE3.Identity(), np.zeros((len(h.tips), 3))).min_distance >= 0:
            break
    wrist = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.2, size=3))
    return h.fingertips(q, wrist)
