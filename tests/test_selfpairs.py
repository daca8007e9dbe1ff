"""Self-collision pairs: SRDF pairs against Pinocchio, computed pairs on a small arm, the cache."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from helpers import prismatic_urdf

import pinik
from pinik.collision import selfpairs
from pinik.core.errors import InvalidArgumentError, InvalidSRDFError
from pinik.model import urdfgen

SAMPLES = 200


# ----------------------------------------------------------------- helpers
def _colliding(model, geometry, pairs, q) -> list[bool]:
    """Pinocchio + coal directly: which of ``pairs`` are in collision at ``q``."""
    geom = geometry.copy()
    geom.removeAllCollisionPairs()
    for a, b in pairs:
        geom.addCollisionPair(pin.CollisionPair(a, b))
    gdata = pin.GeometryData(geom)
    pin.computeCollisions(model, model.createData(), geom, gdata, q, False)
    return [gdata.collisionResults[k].isCollision() for k in range(len(pairs))]


def _pinocchio_srdf_pairs(model, geometry, srdf) -> list[tuple[int, int]]:
    """What pin.removeCollisionPairs leaves, minus pairs of geometries on the same joint."""
    geom = geometry.copy()
    geom.addAllCollisionPairs()
    pin.removeCollisionPairs(model, geom, str(srdf))
    joint = [o.parentJoint for o in geom.geometryObjects]
    pairs = {tuple(sorted((cp.first, cp.second))) for cp in geom.collisionPairs}
    return sorted(p for p in pairs if joint[p[0]] != joint[p[1]])


def _link(name, collision=None):
    collisions = [] if collision is None else [collision[1]]
    return yourdfpy.Link(name=name, inertial=urdfgen.inertial(), collisions=collisions)


def _arm_urdf(
    slide_at: float = 1.031,
    slide: tuple[float, float] = (-0.01, 0.8),
    shaped: tuple[str, ...] = ("l1", "l2", "l3"),
) -> str:
    """A planar arm: a wide base, a long link l1, a small slider l2, a ball l3 on it.

    l1 spans z in [-0.02, 1.0] (into the base at joint j1); the slider joint sits
    ``slide_at`` above j1 and moves l2 and the ball (radius 0.03) down along l1:
    with the defaults the ball is 1 mm above l1 at q = 0 and inside it for any
    slide above 1 mm. The ball and l2 reach the base only when j1 tips l1 below
    the horizontal. Only the base and the links in ``shaped`` have collision geometry.
    """
    shapes = {
        "l1": urdfgen.box_at(urdfgen.placement((0, 0, 0.49)), (0.06, 0.06, 1.02)),
        "l2": urdfgen.box_at(urdfgen.placement(), (0.01, 0.01, 0.1)),
        "l3": urdfgen.sphere_at((0, 0, 0), 0.03),
    }
    links = [_link("base", urdfgen.box_at(urdfgen.placement((0, 0, -0.05)), (2.0, 0.4, 0.1)))]
    links += [_link(name, shapes[name] if name in shaped else None) for name in shapes]
    links.append(_link("tool"))

    def joint(name, kind, parent, child, xyz, axis, lower, upper):
        limit = yourdfpy.Limit(effort=1, velocity=1, lower=lower, upper=upper)
        return yourdfpy.Joint(
            name=name,
            type=kind,
            parent=parent,
            child=child,
            origin=urdfgen.placement(xyz),
            axis=np.array(axis, float),
            limit=limit,
        )

    joints = [
        joint("j1", "revolute", "base", "l1", (0, 0, 0), (0, 1, 0), -2.0, 2.0),
        joint("slide", "prismatic", "l1", "l2", (0, 0, slide_at), (0, 0, -1), *slide),
        joint("j3", "revolute", "l2", "l3", (0, 0, 0), (0, 1, 0), -1.0, 1.0),
        yourdfpy.Joint(
            name="tool_joint",
            type="fixed",
            parent="l3",
            child="tool",
            origin=urdfgen.placement((0, 0, 0.05)),
        ),
    ]
    return urdfgen.to_xml(yourdfpy.Robot(name="slider_arm", links=links, joints=joints))


def _refuse(*args, **kwargs):
    raise AssertionError("sampled although the answer is cached")


def _ids(geometry) -> dict[str, int]:
    return {o.name.rsplit("_", 1)[0]: i for i, o in enumerate(geometry.geometryObjects)}


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("PINIK_CACHE_DIR", str(folder))
    return folder / "selfpairs"


# --------------------------------------------------------------------- SRDF
@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_srdf_pairs_match_pinocchio(robot, request, cache):
    robot = request.getfixturevalue(robot)
    geometry = robot.geometry("collision")
    assert robot.srdf is not None and robot.srdf.suffix == ".srdf"
    pairs = selfpairs.srdf_pairs(robot.model, geometry, robot.srdf)
    assert pairs == _pinocchio_srdf_pairs(robot.model, geometry, robot.srdf)
    assert robot.self_collision_pairs() == pairs
    assert all(a < b for a, b in pairs)
    # the SRDF removed pairs: fewer than all pairs on different joints
    joint = [o.parentJoint for o in geometry.geometryObjects]
    n = len(joint)
    apart = [(a, b) for a in range(n) for b in range(a + 1, n) if joint[a] != joint[b]]
    assert 0 < len(pairs) < len(apart)
    # no remaining pair touches at the neutral configuration
    assert not any(_colliding(robot.model, geometry, pairs, robot.neutral()))


def test_panda_srdf_drops_adjacent_and_hand_pairs(panda, cache):
    geometry = panda.geometry("collision")
    names = [o.name.rsplit("_", 1)[0] for o in geometry.geometryObjects]
    joint = [o.parentJoint for o in geometry.geometryObjects]
    pairs = panda.self_collision_pairs()
    for a, b in pairs:
        ja, jb = joint[a], joint[b]
        assert ja != jb
        assert panda.model.parents[max(ja, jb)] != min(ja, jb), (names[a], names[b])
    named = {(names[a], names[b]) for a, b in pairs}
    assert ("panda_link0", "panda_link1") not in named
    assert ("panda_link0", "panda_hand") in named  # the hand can reach the base
    assert not any(("panda_hand" in p and "finger" in q) for p, q in named)
    # the SRDF's default posture and a stretched one are free
    for theta in ([0, -0.785398, 0, -2.35619, 0, 1.5707, 0.785398], [0, 0, 0, -0.1, 0, 1.6, 0]):
        q = panda.q_from_theta(np.array(theta))
        assert not any(_colliding(panda.model, geometry, pairs, q))


def test_srdf_beside_finds_example_robot_data_srdfs(panda, ur5):
    assert selfpairs.srdf_beside(panda._source.path).name == "panda.srdf"
    assert selfpairs.srdf_beside(ur5._source.path).name == "ur5.srdf"  # ur5_robot.urdf
    assert selfpairs.srdf_beside(urdfgen.__file__) is None


def test_srdf_beside_rules(tmp_path):
    (tmp_path / "urdf").mkdir()
    (tmp_path / "srdf").mkdir()
    urdf = tmp_path / "urdf" / "arm_robot.urdf"
    urdf.write_text("<robot/>")
    assert selfpairs.srdf_beside(urdf) is None  # an empty srdf folder
    (tmp_path / "srdf" / "other.srdf").write_text("<robot/>")
    assert selfpairs.srdf_beside(urdf).name == "other.srdf"  # the only one
    (tmp_path / "srdf" / "more.srdf").write_text("<robot/>")
    assert selfpairs.srdf_beside(urdf) is None  # two, neither named after the URDF
    (tmp_path / "srdf" / "arm.srdf").write_text("<robot/>")
    assert selfpairs.srdf_beside(urdf).name == "arm.srdf"
    (tmp_path / "urdf" / "arm_robot.srdf").write_text("<robot/>")
    assert selfpairs.srdf_beside(urdf) == (tmp_path / "urdf" / "arm_robot.srdf").resolve()


def test_bad_srdf(tmp_path, panda):
    geometry = panda.geometry("collision")
    with pytest.raises(InvalidSRDFError, match="no such file"):
        pinik.load_robot("panda", tip="panda_hand", srdf=tmp_path / "missing.srdf")
    with pytest.raises(InvalidSRDFError, match="no such file"):
        pinik.load_robot("panda", tip="panda_hand", srdf="missing.srdf")
    broken = tmp_path / "broken.srdf"
    broken.write_text("<robot><disable_collisions link1=")
    with pytest.raises(InvalidSRDFError, match="well-formed"):
        selfpairs.srdf_pairs(panda.model, geometry, broken)
    other = tmp_path / "other.srdf"
    other.write_text('<robot><disable_collisions link1="a" link2="b"/></robot>')
    with pytest.raises(InvalidSRDFError, match="another robot"):
        selfpairs.srdf_pairs(panda.model, geometry, other)
    some = tmp_path / "some.srdf"
    some.write_text(
        '<robot><disable_collisions link1="panda_link0" link2="panda_link5"/>'
        '<disable_collisions link1="panda_link0" link2="no_such_link"/></robot>'
    )
    with pytest.warns(pinik.PinikWarning, match="no_such_link"):
        pairs = selfpairs.srdf_pairs(panda.model, geometry, some)
    ids = _ids(geometry)
    assert (ids["panda_link0"], ids["panda_link5"]) not in pairs
    assert (ids["panda_link0"], ids["panda_link6"]) in pairs


def test_explicit_srdf_is_kept_through_pickle_and_tool(tmp_path, panda, cache):
    srdf = tmp_path / "mine.srdf"
    srdf.write_text(panda.srdf.read_text())
    robot = pinik.load_robot("panda", tip="panda_hand", srdf=srdf)
    assert robot.srdf == srdf.resolve() != panda.srdf
    copy = pickle.loads(pickle.dumps(robot))
    assert copy.srdf == robot.srdf
    assert copy.self_collision_pairs() == robot.self_collision_pairs()
    assert robot.with_tool(pin.SE3.Identity()).srdf == robot.srdf
    geometry = robot.geometry("collision")
    assert robot.self_collision_pairs() == _pinocchio_srdf_pairs(robot.model, geometry, srdf)


def test_srdf_pairs_always_in_collision_are_dropped(tmp_path, cache, monkeypatch):
    # an SRDF that disables only base-l1 leaves the adjacent l1-l2 and l2-l3 (always
    # touching) and l1-l3 (touching whenever the slider is out)
    robot = pinik.load_robot(_arm_urdf(), tip="tool")
    model, geometry = robot.model, robot.geometry("collision")
    ids = _ids(geometry)
    base, l1, l2, l3 = (ids[n] for n in ("base", "l1", "l2", "l3"))
    srdf = tmp_path / "arm.srdf"
    srdf.write_text('<robot><disable_collisions link1="base" link2="l1"/></robot>')
    left = selfpairs.srdf_pairs(model, geometry, srdf)
    assert left == _pinocchio_srdf_pairs(model, geometry, srdf)
    assert left == sorted([(base, l2), (base, l3), (l1, l2), (l1, l3), (l2, l3)])
    with pytest.warns(pinik.PinikWarning, match="3 pairs in collision"):
        pairs = selfpairs.self_pairs(model, geometry, srdf, samples=SAMPLES)
    assert pairs == sorted([(base, l2), (base, l3)])
    qs = selfpairs.sample_configurations(model, SAMPLES, 0)
    hits = np.array([_colliding(model, geometry, left, q) for q in qs]).mean(axis=0)
    assert [p for p, h in zip(left, hits, strict=True) if h < 0.95] == pairs
    # the answer is cached, and the warning comes with it
    with monkeypatch.context() as patch:
        patch.setattr(selfpairs, "sample_configurations", _refuse)
        with pytest.warns(pinik.PinikWarning, match="l1_0–l2_0"):
            assert selfpairs.self_pairs(model, geometry, srdf, samples=SAMPLES) == pairs
    # through load_robot
    with pytest.warns(pinik.PinikWarning):
        assert pinik.load_robot(_arm_urdf(), tip="tool", srdf=srdf).self_collision_pairs() == [
            (base, l2),
            (base, l3),
        ]


def test_srdf_without_disabled_pairs_means_computed(kinova, cache):
    # example-robot-data's kinova.srdf has groups and states but no <disable_collisions>
    assert kinova.srdf is not None and "disable_collisions" not in kinova.srdf.read_text()
    geometry = kinova.geometry("collision")
    computed = selfpairs.computed_pairs(kinova.model, geometry)
    assert kinova.self_collision_pairs() == computed
    assert len(computed) < len(selfpairs.srdf_pairs(kinova.model, geometry, kinova.srdf))


def test_pickle_keeps_found_srdf(panda):
    assert pickle.loads(pickle.dumps(panda)).srdf == panda.srdf


# ------------------------------------------------------------ geometry flag
def test_has_collision_geometry(panda):
    assert panda.has_collision_geometry
    assert not pinik.load_robot(prismatic_urdf()).has_collision_geometry
    assert pinik.load_robot(prismatic_urdf()).srdf is None
    # geometry only on the fixed base does not count
    base_only = pinik.load_robot(_arm_urdf(shaped=()), tip="tool")
    assert base_only.geometry("collision").ngeoms == 1
    assert not base_only.has_collision_geometry


# ----------------------------------------------------------------- computed
def test_moving_pairs_drop_same_joint_and_adjacent():
    robot = pinik.load_robot(_arm_urdf(), tip="tool")
    geometry = robot.geometry("collision")
    ids = _ids(geometry)
    base, l1, l2, l3 = (ids[n] for n in ("base", "l1", "l2", "l3"))
    assert selfpairs.moving_pairs(robot.model, geometry) == sorted(
        [(base, l2), (base, l3), (l1, l3)]
    )
    # a link without geometry is skipped: l1 and l3 are adjacent across the bare l2
    robot = pinik.load_robot(_arm_urdf(shaped=("l1", "l3")), tip="tool")
    geometry = robot.geometry("collision")
    ids = _ids(geometry)
    assert selfpairs.moving_pairs(robot.model, geometry) == [(ids["base"], ids["l3"])]


def test_computed_pairs_rules(cache):
    robot = pinik.load_robot(_arm_urdf(), tip="tool")
    model, geometry = robot.model, robot.geometry("collision")
    ids = _ids(geometry)
    base, l1, l2, l3 = (ids[n] for n in ("base", "l1", "l2", "l3"))
    pairs = selfpairs.computed_pairs(model, geometry, samples=SAMPLES)
    assert pairs == sorted([(base, l2), (base, l3)])
    # checked directly: adjacent pairs touch at neutral, (l1, l3) is free there but in
    # collision in at least 95 % of the samples, (base, l3) only sometimes
    q0 = selfpairs.neutral_configuration(model)
    assert _colliding(model, geometry, [(base, l1), (l1, l2), (l2, l3), (l1, l3)], q0) == [
        True,
        True,
        True,
        False,
    ]
    qs = selfpairs.sample_configurations(model, SAMPLES, 0)
    hits = np.array([_colliding(model, geometry, [(l1, l3), (base, l3)], q) for q in qs])
    assert hits[:, 0].mean() >= 0.95
    assert 0.05 < hits[:, 1].mean() < 0.95


def test_computed_pairs_drop_pairs_colliding_at_neutral(cache):
    # the ball overlaps l1 by 1 mm at q = 0 and rises out of it for any negative slide
    robot = pinik.load_robot(_arm_urdf(slide_at=1.029, slide=(-0.8, 0.0)), tip="tool")
    model, geometry = robot.model, robot.geometry("collision")
    ids = _ids(geometry)
    pairs = selfpairs.computed_pairs(model, geometry, samples=SAMPLES)
    assert (ids["l1"], ids["l3"]) not in pairs
    assert (ids["base"], ids["l3"]) in pairs
    qs = selfpairs.sample_configurations(model, SAMPLES, 0)
    rare = [_colliding(model, geometry, [(ids["l1"], ids["l3"])], q)[0] for q in qs]
    assert np.mean(rare) < 0.05
    assert robot.self_collision_pairs() == selfpairs.computed_pairs(model, geometry)


def test_computed_pairs_cache(cache, monkeypatch):
    robot = pinik.load_robot(_arm_urdf(), tip="tool")
    model, geometry = robot.model, robot.geometry("collision")
    first = selfpairs.computed_pairs(model, geometry, samples=SAMPLES)
    files = list(cache.glob("*.json"))
    assert len(files) == 1
    assert files[0] == selfpairs.cache_path(model, geometry, samples=SAMPLES)
    assert json.loads(files[0].read_text())["pairs"] == [list(p) for p in first]
    with monkeypatch.context() as patch:
        patch.setattr(selfpairs, "sample_configurations", _refuse)
        assert selfpairs.computed_pairs(model, geometry, samples=SAMPLES) == first
        with pytest.raises(AssertionError):  # other arguments, another cache file
            selfpairs.computed_pairs(model, geometry, samples=SAMPLES, seed=1)
        with pytest.raises(AssertionError):
            selfpairs.computed_pairs(model, geometry, samples=SAMPLES, cache=False)
    names = [o.name for o in geometry.geometryObjects]
    wrong_order = {"version": 2, "geometry": names, "pairs": [[3, 1]], "unavoidable": []}
    other_names = {"version": 2, "geometry": ["x"], "pairs": [], "unavoidable": []}
    for broken in ("not json", "[]", json.dumps(other_names), json.dumps(wrong_order)):
        files[0].write_text(broken)
        assert selfpairs.computed_pairs(model, geometry, samples=SAMPLES) == first
        assert json.loads(files[0].read_text())["pairs"] == [list(p) for p in first]
    # a changed geometry has another key
    other = geometry.copy()
    other.geometryObjects[0].placement = pin.SE3(np.eye(3), np.array([0, 0, -0.5]))
    assert selfpairs.cache_path(model, other, samples=SAMPLES) != files[0]


def test_sample_configurations(rprr):
    model = rprr.model
    qs = selfpairs.sample_configurations(model, 300, 7)
    assert qs.shape == (300, model.nq)
    assert np.array_equal(qs, selfpairs.sample_configurations(model, 300, 7))
    assert not np.array_equal(qs, selfpairs.sample_configurations(model, 300, 8))
    theta = rprr.theta_from_q(qs)
    assert np.all(theta >= rprr.lower - 1e-12) and np.all(theta <= rprr.upper + 1e-12)
    for q in qs[:20]:
        assert np.allclose(pin.normalize(model, q), q)  # continuous joints as (cos, sin)
    spread = (theta.max(axis=0) - theta.min(axis=0)) / (rprr.upper - rprr.lower)
    assert np.all(spread > 0.9)


def test_computed_pairs_arguments(rprr):
    geometry = pin.GeometryModel()
    with pytest.raises(InvalidArgumentError):
        selfpairs.computed_pairs(rprr.model, geometry, samples=0)
    with pytest.raises(InvalidArgumentError):
        selfpairs.computed_pairs(rprr.model, geometry, always=1.5)
    assert selfpairs.computed_pairs(rprr.model, geometry, cache=False) == []
