"""One vocabulary: a pose in every form, the options of batches, joint angles, field names.

Answers are checked with plain Pinocchio (forward kinematics on ``robot.model``)
and, for clearances and collisions, plain Pinocchio + coal distances on shapes
built here, not with pinik's own measures.
"""

import json

import coal
import numpy as np
import pinocchio as pin
import pytest
from helpers import PLANAR_L1, PLANAR_L2, planar_urdf

import pinik
from pinik.ik.targets import as_target
from pinik.ik.targetset import read_target_set
from pinik.search.minimize import SearchStats


def _tip(robot, q, frame=None) -> pin.SE3:
    """The placement of ``frame`` (default: the tip) at ``q``, by plain Pinocchio FK."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.model.getFrameId(frame or robot.tip)]


def _off(robot, q, M: pin.SE3) -> tuple[float, float]:
    """Position [m] and angle [rad] of the tip at ``q`` from ``M`` (plain Pinocchio)."""
    tip = _tip(robot, q)
    return (
        float(np.linalg.norm(tip.translation - M.translation)),
        float(np.linalg.norm(pin.log3(tip.rotation @ M.rotation.T))),
    )


def _forms(M: pin.SE3) -> dict:
    p, R = M.translation.copy(), M.rotation.copy()
    return {
        "SE3": M,
        "4x4": M.homogeneous.copy(),
        "4x4 list": M.homogeneous.tolist(),
        "(p, R)": (p, R),
        "[p, R] lists": [p.tolist(), R.tolist()],
    }


# ---------------------------------------------------------------- pose forms
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_pose_form_solves_as_target_pose(ur5, seed):
    M = ur5.fk(ur5.random_configuration(np.random.default_rng(seed)))
    reference = pinik.solve(ur5, pinik.Target.pose(M.translation, M.rotation), seed=seed)
    assert reference.reached
    for name, pose in _forms(M).items():
        assert pinik.Target.pose(pose).goal.tolist() == reference.target.goal.tolist(), name
        res = pinik.solve(ur5, pose, seed=seed)
        assert np.array_equal(res.best.q, reference.best.q), name  # same seed, same q
        assert max(_off(ur5, res.best.q, M)) <= 1e-6, name


def test_a_quaternion_is_x_y_z_w_and_solves_as_its_target(ur5):
    M = ur5.fk(ur5.random_configuration(np.random.default_rng(4)))
    x, y, z, w = pin.Quaternion(M.rotation).coeffs()  # Eigen's order: x, y, z, w
    quat = np.array([x, y, z, w])
    target = pinik.Target.pose(M.translation, quat)
    assert np.abs(target.rotation_goal - M.rotation).max() <= 1e-12
    assert np.abs(as_target((M.translation, 3.0 * quat)).goal - target.goal).max() <= 1e-15
    by_pair = pinik.solve(ur5, (M.translation, quat), seed=3)
    by_target = pinik.solve(ur5, target, seed=3)
    assert np.array_equal(by_pair.best.q, by_target.best.q)
    assert max(_off(ur5, by_pair.best.q, M)) <= 1e-6


def test_targets_poses_and_target_sets_take_every_form(ur5, tmp_path):
    rng = np.random.default_rng(5)
    Ms = [ur5.fk(ur5.random_configuration(rng)) for _ in range(4)]
    T = np.array([M.homogeneous for M in Ms])
    expected = pinik.Targets.poses(T).goals
    assert np.array_equal(pinik.Targets.poses(Ms).goals, expected)
    assert np.array_equal(
        pinik.Targets.poses([(M.translation, M.rotation) for M in Ms]).goals, expected
    )
    assert np.array_equal(pinik.Targets.of([M.homogeneous for M in Ms]).goals, expected)
    # a target set (here of the one tip) takes the forms as its values
    quat = pin.Quaternion(Ms[0].rotation).coeffs()
    for value in (Ms[0].homogeneous, (Ms[0].translation, quat)):
        res = pinik.solve(ur5, {ur5.tip: value}, seed=0)
        assert res.reached and max(_off(ur5, res.best.q, Ms[0])) <= 1e-6
    # and a target-set file's quaternion entry is the same pose target
    path = tmp_path / "targets.json"
    path.write_text(
        json.dumps(
            [
                {
                    "frame": ur5.tip,
                    "position": Ms[0].translation.tolist(),
                    "quaternion": quat.tolist(),
                }
            ]
        )
    )
    (read,) = read_target_set(path)
    assert np.abs(read.goal - as_target((Ms[0].translation, quat)).goal).max() == 0.0


@pytest.mark.parametrize(
    "pose, match",
    [
        (np.diag([1.0, 1.0, 1.0, 2.0]), "not a rigid motion"),
        (np.eye(4)[[1, 0, 2, 3]], "reflection"),  # rows swapped: det = -1
        ((np.zeros(3), np.zeros(4)), "zero norm"),
        ((np.zeros(3), [np.nan, 0, 0, 1]), "NaN"),
        ((np.zeros(3), 2 * np.eye(3)), "not a rotation"),
        ((np.zeros(3), np.eye(2)), "3x3 matrix or a quaternion"),
        ((np.zeros(2), np.eye(3)), r"position must have shape \(3,\)"),
        (np.zeros(3), "a position alone"),
        (np.zeros(7), "ambiguous"),
        (np.eye(4)[:3], r"shape \(3, 4\)"),
        ("up", "a pose is a pinik.Target, a pinocchio.SE3, a 4x4"),
        (None, "a pose is a pinik.Target"),
    ],
)
def test_bad_pose_forms_raise_one_error_before_any_search(ur5, pose, match):
    with pytest.raises(pinik.InvalidPoseError, match=match):
        pinik.Target.pose(pose)
    with pytest.raises(pinik.InvalidPoseError, match=match):
        pinik.solve(ur5, pose)
    assert issubclass(pinik.InvalidPoseError, pinik.InvalidTargetError)


def test_bad_forms_in_sequences_name_their_entry(ur5):
    good = ur5.fk(ur5.neutral())
    with pytest.raises(pinik.InvalidPoseError, match=r"targets\[1\]: .*zero norm"):
        pinik.track(ur5, [good, (np.zeros(3), np.zeros(4))])
    with pytest.raises(pinik.InvalidPoseError, match="pose 1 is not a rigid motion"):
        pinik.Targets.poses(np.array([good.homogeneous, 2 * good.homogeneous]))
    batch = pinik.solve_many(ur5, [good, "up"], workers=1, progress=False)
    assert batch[0].reached and "a pose is a pinik.Target" in batch[1].message


# ------------------------------------------------------------------ paths
def test_track_takes_se3_lists_and_pose_arrays(ur5):
    q0 = np.array([0.3, -1.2, 1.4, -1.0, 1.1, 0.4])
    Ms = [ur5.fk(q0 + s * np.array([0.05, 0.03, -0.04, 0.02, 0.05, 0.03])) for s in range(4)]
    reference = pinik.track(ur5, [pinik.Target.pose(M) for M in Ms], seed=1, k_best=2)
    for path in (
        pinik.track(ur5, Ms, seed=1, k_best=2),
        pinik.track(ur5, np.array([M.homogeneous for M in Ms]), seed=1, k_best=2),
        pinik.track(ur5, [(M.translation, M.rotation) for M in Ms], seed=1, k_best=2),
    ):
        assert np.array_equal(path.q, reference.q)
        assert path.all_reached
        assert all(max(_off(ur5, q, M)) <= 1e-6 for q, M in zip(path.q, Ms))
    with pytest.raises(pinik.PinikError, match="single Target or pose"):
        pinik.track(ur5, Ms[0])


# ------------------------------------------------------------ batch options
def test_solve_many_takes_every_option_of_solve(ur5):
    rng = np.random.default_rng(8)
    Ms = [ur5.fk(ur5.random_configuration(rng)) for _ in range(3)]
    batch = pinik.solve_many(
        ur5, Ms, seed=4, time_limit=30.0, max_solutions=2, distinct=0.3, workers=1, progress=False
    )
    for i, M in enumerate(Ms):
        one = pinik.solve(ur5, M, seed=4 + i, time_limit=30.0, max_solutions=2, distinct=0.3)
        assert np.array_equal(batch[i].best.q, one.best.q)
        assert batch.solution_counts[i] == len(one.solutions) == 2
        assert max(_off(ur5, batch[i].best.q, M)) <= 1e-6
    single = pinik.solve_many(ur5, Ms, seed=4, time_limit=30.0, workers=1, progress=False)
    for i, M in enumerate(Ms):
        assert np.array_equal(
            single[i].best.q, pinik.solve(ur5, M, seed=4 + i, time_limit=30.0).best.q
        )


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"time_limt": 1.0}, r"unknown option\(s\) \['time_limt'\].*time_limit"),
        ({"time_limit": -1.0}, "time_limit"),
        ({"start": np.zeros(4)}, "start"),
        ({"clearance": 0.1}, "clearance"),
        ({"world": "table"}, "world"),
    ],
)
def test_solve_many_refuses_bad_options_naming_the_allowed(ur5, kwargs, match):
    with pytest.raises(pinik.InvalidArgumentError, match=match):
        pinik.solve_many(ur5, [ur5.fk(ur5.neutral())], progress=False, **kwargs)


def test_track_many_names_the_options_of_track(ur5):
    with pytest.raises(pinik.InvalidArgumentError, match=r"\['k_bset'\].*k_best.*time_limit"):
        pinik.track_many(ur5, [[[0.3, 0.2, 0.4]]], k_bset=2, progress=False)


# ------------------------------------------------------------------ angles
def _atan2_angles(robot, q) -> np.ndarray:
    """One value per joint of the model: atan2(sin, cos) for two-entry joints, else the entry."""
    out = []
    for jm in robot.model.joints[1:]:
        if jm.nq == 2:
            out.append(np.arctan2(q[jm.idx_q + 1], q[jm.idx_q]))
        elif jm.nq == 1:
            out.append(q[jm.idx_q])
    return np.array(out)


def test_angles_of_continuous_joints_are_atan2_and_round_trip(kinova):
    assert kinova.nq == 9 and kinova.dof == 6
    rng = np.random.default_rng(2)
    q = np.array([kinova.random_configuration(rng) for _ in range(5)])
    angles = kinova.angles(q)
    assert angles.shape == (5, 6)
    for k in range(5):
        assert np.allclose(angles[k], _atan2_angles(kinova, q[k]), atol=1e-15)
        assert np.allclose(kinova.angles(q[k]), angles[k], atol=0)
    back = kinova.q_from_angles(angles)
    assert np.allclose(back, q, atol=1e-12)
    assert all(_tip(kinova, b).isApprox(_tip(kinova, a), 1e-12) for a, b in zip(q, back))
    turned = angles + 2 * np.pi * (np.arange(6) % 2)  # a turn more on joints 1, 3, 5
    continuous = kinova.continuous
    assert np.allclose(
        kinova.angles(kinova.q_from_angles(turned))[:, continuous],
        angles[:, continuous],
        atol=1e-12,
    )
    with pytest.raises(pinik.InvalidArgumentError, match="dof=6"):
        kinova.q_from_angles(np.zeros(9))


def test_solutions_give_angles_beside_q(kinova):
    target = pinik.Target.position(_tip(kinova, kinova.random_configuration(3)).translation)
    res = pinik.solve(kinova, target, max_solutions=3, seed=0)
    assert res.reached
    for s in res.solutions:
        assert np.allclose(s.angles, _atan2_angles(kinova, s.q), atol=1e-15)
    data = json.loads(json.dumps(res.to_dict()))
    assert len(data["best"]["q"]) == 9 and len(data["best"]["angles"]) == 6
    batch = pinik.solve_many(kinova, [target, target], workers=1, progress=False)
    assert np.allclose(batch.angles[0], _atan2_angles(kinova, batch.q[0]), atol=1e-15)
    assert np.allclose(batch[1].best.angles, batch.angles[1], atol=0)


# ------------------------------------------------------------ field names
def _names(obj) -> set[str]:
    return {n for n in dir(obj) if not n.startswith("_")}


def test_to_dict_keys_are_the_attribute_names(ur5, kinova):
    M = ur5.fk(ur5.random_configuration(np.random.default_rng(6)))
    res = pinik.solve(ur5, M, seed=0)
    out = res.to_dict()
    assert set(out) <= _names(res)
    assert set(out["best"]) <= _names(res.best)
    assert set(out["stats"]) == set(SearchStats._fields) | {"estimated_minima"}
    assert out["stats"]["successes"] == res.stats.successes
    for key, value in out["stats"].items():
        assert value == getattr(res.stats, key)
    path = pinik.track(ur5, [[0.3, 0.2, 0.4], [0.3, 0.22, 0.4]], seed=0, k_best=1)
    assert set(path.to_dict()) <= _names(path)
    error = pinik.solve_many(ur5, ["up"], workers=1, progress=False)[0]
    assert set(error.to_dict()) <= _names(error)
    both = pinik.load_robot("ur5", tips=["tool0", "forearm_link"])
    at = both.random_configuration(1)
    goals = {
        "tool0": _tip(both, at, "tool0"),
        "forearm_link": pinik.Target.position(_tip(both, at, "forearm_link").translation),
    }
    set_result = pinik.solve(both, goals, seed=0)
    best = set_result.best.to_dict()
    assert set(best) <= _names(set_result.best) and "target_errors" in best
    for entry, term in zip(best["target_errors"], set_result.best.target_errors):
        assert set(entry) <= _names(term) and entry["name"] == term.name


# ---------------------------------------------------------- path status
_OBSTACLE = (0.05, np.array([0.3, 0.5, 0.0]))  # a sphere: radius [m], centre


def _plain_distances(robot, world_spheres, q) -> float:
    """The smallest distance [m] of the robot's collision shapes to the spheres (plain coal)."""
    model, data = robot.model, robot.model.createData()
    geom = pin.GeometryModel(robot.geometry("collision"))
    links = [g for g in range(geom.ngeoms) if geom.geometryObjects[g].parentJoint != 0]
    for k, (radius, centre) in enumerate(world_spheres):
        M = robot.base_placement * pin.SE3(np.eye(3), centre)
        oid = geom.addGeometryObject(pin.GeometryObject(f"sphere{k}", 0, 0, M, coal.Sphere(radius)))
        for g in links:
            geom.addCollisionPair(pin.CollisionPair(g, oid))
    gdata = geom.createData()
    pin.computeDistances(model, data, geom, gdata, q)
    return min(r.min_distance for r in gdata.distanceResults)


@pytest.fixture(scope="module")
def capsule_arm():
    """The planar 2R arm with continuous joints (q holds cos, sin) and capsule links."""
    return pinik.load_robot(planar_urdf("continuous", capsules=True))


def _world():
    world = pinik.World()
    world.add_sphere("ball", _OBSTACLE[0], _OBSTACLE[1])
    return world


def test_path_status_and_clearances_against_plain_coal(capsule_arm):
    arm = capsule_arm
    assert arm.nq == 4 and arm.dof == 2
    a = np.linspace(-0.6, 0.3, 5)
    points = 0.6 * np.column_stack([np.cos(a), np.sin(a), np.zeros(5)])
    coarse = pinik.track(arm, points, seed=0, world=_world(), self_collision=False, k_best=2)
    # five points 0.225 rad apart: every step moves more than the default 7° per joint
    moves = [np.abs(pin.difference(arm.model, a, b)).max() for a, b in zip(coarse.q, coarse.q[1:])]
    assert coarse.status == "discontinuous" and coarse.statuses == ("reached",) * 5
    assert [b.index for b in coarse.breaks] == [i + 1 for i, m in enumerate(moves) if m > 0.1222]
    assert all(b.reason == "step" for b in coarse.breaks) and coarse.breaks
    path = pinik.track(
        arm, points, seed=0, world=_world(), self_collision=False, k_best=2, max_step=0.5
    )
    assert path.status == "reached" and path.statuses == ("reached",) * 5 and not path.breaks
    plain = [_plain_distances(arm, [_OBSTACLE], q) for q in path.q]
    assert np.allclose(path.clearances, plain, atol=1e-9)
    assert min(plain) > 0.0
    for q, p in zip(path.q, points):
        assert np.linalg.norm(_tip(arm, q).translation - p) <= 1e-6
    assert np.allclose(path.angles, [_atan2_angles(arm, q) for q in path.q], atol=1e-15)
    out = json.loads(json.dumps(path.to_dict()))
    assert out["status"] == "reached" and out["clearances"] == pytest.approx(plain, abs=1e-9)
    assert len(out["q"][0]) == 4 and len(out["angles"][0]) == 2
    free = pinik.track(arm, points, seed=0, k_best=2)
    assert free.clearances is None and "clearances" not in free.to_dict()


def test_path_statuses_say_why_a_point_is_missed(capsule_arm):
    arm = capsule_arm
    inside = _OBSTACLE[1]  # the tip in the ball: every configuration reaching it collides
    far = np.array([PLANAR_L1 + PLANAR_L2 + 0.1, 0.0, 0.0])  # beyond the arm's reach
    near = np.array([0.6, 0.0, 0.0])
    reach = pinik.solve(arm, pinik.Target.position(inside), max_solutions=4, seed=0)
    assert reach.reached and all(
        _plain_distances(arm, [_OBSTACLE], s.q) < 0 for s in reach.solutions
    )
    path = pinik.track(
        arm, [near, inside, far], seed=0, world=_world(), self_collision=False, k_best=2
    )
    assert path.status == "unreachable"  # a point beyond reach says most
    said = {(b.index, b.reason) for b in path.breaks}
    assert {(1, "only_in_collision"), (2, "out_of_reach")} <= said
    assert path.statuses == ("reached", "only_in_collision", "out_of_reach")
    assert not path.reached[1] and not path.reached[2]
    assert _plain_distances(arm, [_OBSTACLE], path.q[1]) >= 0.0  # the closest free one is kept
    assert np.linalg.norm(_tip(arm, path.q[2]).translation - far) >= 0.1 - 1e-9


def test_solve_many_with_a_world_keeps_each_status(capsule_arm):
    arm = capsule_arm
    free, inside = np.array([0.6, 0.0, 0.0]), _OBSTACLE[1]
    targets = [pinik.Target.position(free), pinik.Target.position(inside)]
    batch = pinik.solve_many(
        arm, targets, world=_world(), self_collision=False, workers=1, progress=False
    )
    assert batch[0].status == "reached" and batch.reached[0]
    assert _plain_distances(arm, [_OBSTACLE], batch.q[0]) >= 0.0
    assert np.linalg.norm(_tip(arm, batch.q[0]).translation - free) <= 1e-6
    assert batch[1].status == "only_in_collision" and not batch.reached[1]
    assert _plain_distances(arm, [_OBSTACLE], batch.q[1]) >= 0.0  # the closest free one


def test_angles_of_search_coordinates_are_the_angles_of_their_configuration(kinova):
    rng = np.random.default_rng(4)
    theta = rng.uniform(-7.0, 7.0, (50, kinova.dof))  # continuous joints beyond a turn too
    expected = np.array([_atan2_angles(kinova, kinova.q_from_theta(t)) for t in theta])
    for t, want in zip(theta, expected):
        assert np.allclose(kinova.angles_of_theta(t), want, rtol=0, atol=1e-12)
    assert np.allclose(kinova.angles_of_theta(theta), expected, rtol=0, atol=1e-12)
