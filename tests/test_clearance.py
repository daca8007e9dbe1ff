"""Collision-free IK: signed distances and their gradients, solve(world=), robot.collisions.

Every collision verdict on an answer is re-checked here with plain Pinocchio and
coal on the robot's own collision meshes (not the convex hulls pinik measures),
with the SRDF's pairs removed by ``pinocchio.removeCollisionPairs`` and the
obstacles built as coal shapes from their sizes.
"""

import coal
import numpy as np
import pinocchio as pin
import pytest
from collision_check import IndependentCheck

import pinik
from pinik.collision.model import CollisionModel, collision_model
from pinik.core.resources import scenes_dir


def _reaches(robot, q, M, tol=1e-5) -> bool:
    err = pin.log6(robot.fk(q).actInv(M)).vector
    return bool(np.linalg.norm(err[:3]) <= tol and np.linalg.norm(err[3:]) <= tol)


# a table, a block on it, a board above it, a wall behind the robot, two balls
BOXES = [
    ((2.0, 2.0, 0.1), (0.0, 0.0, -0.05)),
    ((0.3, 0.6, 0.3), (0.55, 0.0, 0.15)),
    ((0.5, 1.0, 0.04), (0.5, 0.0, 0.55)),
    ((0.04, 1.0, 0.6), (-0.35, 0.0, 0.3)),
]
SPHERES = [(0.08, (0.3, 0.35, 0.45)), (0.1, (0.2, -0.4, 0.6))]


def _world() -> pinik.World:
    world = pinik.World()
    for k, (size, position) in enumerate(BOXES):
        world.add_box(f"box{k}", size, position)
    for k, (radius, position) in enumerate(SPHERES):
        world.add_sphere(f"ball{k}", radius, position)
    return world


def _free_targets(robot, check, n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(200 * n):  # a third of the configurations are free in these scenes
        q = robot.random_configuration(rng)
        if check.free(q):
            out.append((q, robot.fk(q)))
            if len(out) == n:
                return out
    raise AssertionError(f"only {len(out)} of {n} free configurations found")


def test_distance_gradient_matches_finite_differences(panda):
    world = pinik.World()
    world.add_sphere("ball", 0.05, (0.45, 0.1, 0.5))
    model = CollisionModel(panda, world, self_collision=False)
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(2000):  # random configurations until 5 have a pair near the ball
        if checked == 5:
            break
        q = panda.random_configuration(rng)
        close = [p for p in model.near(q, 0.15) if model.second[p.pair] >= model.robot_shapes]
        if not close:
            continue
        p = close[0]
        pin.computeJointJacobians(model.model, model.data, q)
        grad = model.gradient(p)
        h = 1e-6
        fd = np.zeros(panda.model.nv)
        for i in range(panda.model.nv):
            dq = np.zeros(panda.model.nv)
            dq[i] = h
            d = []
            for sign in (1, -1):
                qi = pin.integrate(panda.model, q, sign * dq)
                model.update(qi)
                result = pin.computeDistance(model.geometry, model.geometry_data, p.pair)
                d.append(result.min_distance)
            fd[i] = (d[0] - d[1]) / (2 * h)
        assert np.allclose(grad, fd, atol=2e-4 * max(1.0, np.abs(fd).max())), (grad, fd)
        checked += 1
    assert checked == 5


def test_clearance_and_contacts_against_coal(panda):
    world = pinik.World()
    world.add_sphere("ball", 0.05, (0.4, 0.0, 0.4))
    model = collision_model(panda, world, self_collision=False)
    rng = np.random.default_rng(5)
    ball = coal.Sphere(0.05)
    ball_at = coal.Transform3s(np.eye(3), np.array([0.4, 0.0, 0.4]))
    data = panda.model.createData()
    for _ in range(10):
        q = panda.random_configuration(rng)
        pin.framesForwardKinematics(panda.model, data, q)
        # coal directly: each moving shape's convex hull against the ball
        direct = []
        for g in model.geometry.geometryObjects[: model.robot_shapes]:
            if g.parentJoint == 0:
                continue
            M = data.oMi[g.parentJoint] * g.placement
            request, result = coal.DistanceRequest(), coal.DistanceResult()
            request.enable_signed_distance = True
            coal.distance(
                g.geometry,
                coal.Transform3s(M.rotation, M.translation),
                ball,
                ball_at,
                request,
                result,
            )
            direct.append(result.min_distance)
        measured = panda.clearance(q, world, self_collision=False)
        assert measured == pytest.approx(min(direct), abs=1e-6)
        contacts = panda.collisions(q, world, margin=0.05, self_collision=False)
        assert sorted(c.distance for c in contacts) == pytest.approx(
            sorted(d for d in direct if d < 0.05), abs=1e-6
        )


def test_solve_with_a_world_gives_free_answers(panda):
    world = _world()
    check = IndependentCheck(panda, BOXES, SPHERES)
    unconstrained_hits = 0
    for i, (_q, M) in enumerate(_free_targets(panda, check, 25, seed=11)):
        target = pinik.Target.pose(M)
        res = pinik.solve(
            panda, target, world=world, seed=i, tolerance=1e-5, orientation_tolerance=1e-5
        )
        assert res.reached and res.status == "reached", i
        assert _reaches(panda, res.best.q, M)
        assert check.free(res.best.q), i
        assert res.best.clearance is not None and res.best.clearance >= 0.0
        plain = pinik.solve(panda, target, seed=i, tolerance=1e-5, orientation_tolerance=1e-5)
        unconstrained_hits += not check.free(plain.best.q)
    # the scene is cluttered enough that answers without the world do collide
    assert unconstrained_hits >= 2


def test_clearance_is_kept(panda):
    world = _world()
    check = IndependentCheck(panda, BOXES, SPHERES)
    reached = 0
    for i, (_q, M) in enumerate(_free_targets(panda, check, 8, seed=4)):
        res = pinik.solve(
            panda, pinik.Target.position(M.translation), world=world, clearance=0.01, seed=i
        )
        if not res.reached:
            continue
        reached += 1
        assert res.best.clearance >= 0.01 - 1e-9
        assert panda.clearance(res.best.q, world) >= 0.01 - 1e-9
        assert check.free(res.best.q)
    assert reached >= 6  # position targets from free configurations: nearly all keep 1 cm


def test_all_solutions_are_free(panda):
    world = _world()
    check = IndependentCheck(panda, BOXES, SPHERES)
    ((q, M),) = _free_targets(panda, check, 1, seed=21)
    target = pinik.Target.pose(M)
    res = pinik.solve(panda, target, world=world, all_solutions=True, seed=0, time_limit=2.0)
    assert res.reached and len(res.solutions) >= 1
    for s in res.solutions:
        assert check.free(s.q) and _reaches(panda, s.q, M, 1e-6)


def test_a_target_reachable_only_in_collision(panda):
    """The hand's pose lies inside an obstacle: no free configuration reaches it."""
    rng = np.random.default_rng(7)
    q = panda.random_configuration(rng)
    M = panda.fk(q)
    world = pinik.World()
    world.add_sphere("block", 0.03, M.translation)  # around the hand's origin
    check = IndependentCheck(panda, (), [(0.03, M.translation)], self_collision=True)
    assert not check.free(q)
    res = pinik.solve(panda, pinik.Target.pose(M), world=world, seed=1, time_limit=5.0)
    assert not res.reached
    assert res.status == "only_in_collision"
    assert res.solutions == ()
    # the closest configuration offered is free
    assert check.free(res.best.q)
    assert res.best.clearance >= 0.0


def test_self_collision_only(panda):
    check = IndependentCheck(panda)
    for i, (_q, M) in enumerate(_free_targets(panda, check, 15, seed=31)):
        res = pinik.solve(
            panda,
            pinik.Target.pose(M),
            self_collision=True,
            seed=i,
            tolerance=1e-5,
            orientation_tolerance=1e-5,
        )
        assert res.reached and check.free(res.best.q) and _reaches(panda, res.best.q, M)


def test_bad_collision_arguments(panda):
    M = panda.fk(panda.neutral())
    t = pinik.Target.pose(M)
    with pytest.raises(pinik.InvalidArgumentError):
        pinik.solve(panda, t, world="table.json")
    with pytest.raises(pinik.InvalidArgumentError):
        pinik.solve(panda, t, world=pinik.World(), clearance=-0.01)
    with pytest.raises(pinik.InvalidArgumentError):
        pinik.solve(panda, t, world=pinik.World(), clearance=float("nan"))
    with pytest.raises(pinik.InvalidArgumentError):
        pinik.solve(panda, t, self_collision="yes")
    with pytest.raises(pinik.InvalidArgumentError):
        pinik.solve(panda, t, clearance=0.01)  # nothing to keep a clearance from
    with pytest.raises(pinik.InvalidArgumentError):
        panda.collisions(np.zeros(3), pinik.World())


def test_a_robot_without_collision_geometry_says_so(rprr):
    with pytest.raises(pinik.NoCollisionGeometryError, match="no collision geometry"):
        pinik.solve(rprr, pinik.Target.position([0.3, 0.2, 0.3]), world=pinik.World())


def test_without_any_free_end_point_the_best_is_still_free(panda, monkeypatch):
    """No repair, a block around the hand's pose: every end point collides; the best is free."""
    import pinik.ik.collisionproblem

    monkeypatch.setattr(pinik.ik.collisionproblem, "MAX_REPAIRS", 0)
    q = panda.random_configuration(np.random.default_rng(3))
    M = panda.fk(q)
    size = (0.7, 0.7, 0.7)
    world = pinik.World()
    world.add_box("block", size, M.translation)
    check = IndependentCheck(panda, [(size, tuple(M.translation))])
    res = pinik.solve(panda, pinik.Target.pose(M), world=world, seed=2, time_limit=3.0)
    assert not res.reached and res.status == "only_in_collision"
    assert check.free(res.best.q) and res.best.clearance >= 0.0
    assert not res.best.reached


def test_capsules_stand_in_for_missing_collision_geometry(rprr):
    assert not rprr.has_collision_geometry
    capsules = rprr.with_capsules(0.03)
    assert capsules.has_collision_geometry and not rprr.has_collision_geometry
    geometry = capsules.geometry("collision")
    data = rprr.model.createData()
    rng = np.random.default_rng(4)
    for _ in range(5):  # each capsule joins its joint's origin to where the next one sits
        q = rprr.random_configuration(rng)
        pin.framesForwardKinematics(rprr.model, data, q)
        for g in geometry.geometryObjects:
            M = data.oMi[g.parentJoint] * g.placement
            half = 0.5 * g.geometry.halfLength * 2 * M.rotation[:, 2]
            ends = [M.translation - half, M.translation + half]
            assert np.allclose(ends[0], data.oMi[g.parentJoint].translation, atol=1e-9)
            model = rprr.model  # where each joint sits on its parent (before its own motion)
            origins = [
                (data.oMi[model.parents[j]] * model.jointPlacements[j]).translation
                for j in range(1, model.njoints)
            ]
            origins.append(data.oMf[rprr.tip_id].translation)
            assert min(np.linalg.norm(ends[1] - o) for o in origins) < 1e-9
    world = pinik.World()
    world.add_box("wall", (0.05, 2.0, 2.0), (0.35, 0.0, 0.0))
    target = pinik.Target.position([0.0, 0.3, 0.35])
    res = pinik.solve(capsules, target, world=world, seed=0)
    assert res.reached and res.best.clearance >= 0.0
    # the same answer measured directly with coal: every capsule against the wall
    pin.framesForwardKinematics(rprr.model, data, res.best.q)
    wall = coal.Box(0.05, 2.0, 2.0)
    wall_at = coal.Transform3s(np.eye(3), np.array([0.35, 0.0, 0.0]))
    for g in geometry.geometryObjects:
        if g.parentJoint == 0:
            continue
        M = data.oMi[g.parentJoint] * g.placement
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        coal.distance(
            g.geometry, coal.Transform3s(M.rotation, M.translation), wall, wall_at, request, result
        )
        assert result.min_distance >= 0.0
    with pytest.raises(pinik.InvalidArgumentError):
        rprr.with_capsules(-0.01)


def test_queries_do_not_depend_on_the_queries_before(panda):
    """The same configuration gives the same distances and verdicts whatever was asked
    before it (GJK starts cold: a warm start from a stale guess once let a penetrating
    pair pass as free), so searches that use them are reproducible."""
    world = pinik.World.from_file(scenes_dir() / "panda_clutter.json")
    model = CollisionModel(panda, world, self_collision=True)
    rng = np.random.default_rng(0)
    qs = [panda.random_configuration(rng) for _ in range(40)]

    def answers(order):
        out = {}
        for k in order:
            pin.computeDistances(
                model.model, model.data, model.geometry, model.geometry_data, qs[k]
            )
            distances = [r.min_distance for r in model.geometry_data.distanceResults]
            out[k] = (distances, model.free(qs[k]))
        return out

    first = answers(range(len(qs)))
    again = answers(rng.permutation(len(qs)))
    for k in range(len(qs)):
        assert first[k][0] == again[k][0] and first[k][1] == again[k][1]
        assert first[k][1] == (min(first[k][0]) > 0)


@pytest.mark.parametrize(
    "name, tip", [("panda", "panda_hand"), ("tiago", "arm_tool_link"), ("ur5", None)]
)
def test_the_broad_phase_check_agrees_with_coal_on_every_pair(name, tip):
    """``free`` (bounding boxes first, then coal on the pairs whose boxes meet) gives the
    verdict of coal's signed distance on every checked pair, at every clearance: on a
    Panda, a UR5 and Tiago (many shapes fixed to its base, where one of Pinocchio's
    broad phases misses pairs)."""
    robot = pinik.load_robot(name, tip=tip) if tip else pinik.load_robot(name)
    world = _world()
    model = CollisionModel(robot, world, self_collision=True)
    rng = np.random.default_rng(1)
    verdicts = set()
    for clearance in (0.0, 0.02):
        for _ in range(150):
            q = robot.random_configuration(rng)
            pin.computeDistances(model.model, model.data, model.geometry, model.geometry_data, q)
            closest = min(r.min_distance for r in model.geometry_data.distanceResults)
            if abs(closest - clearance) < 1e-6:
                continue  # a pair at the clearance: either verdict is rounding
            free = model.free(q, clearance)
            assert free == (closest > clearance), (name, clearance, closest)
            verdicts.add(free)
    assert verdicts == {True, False}  # both verdicts were tested


def test_the_distance_bounds_never_exceed_coals_distances(panda):
    """The bounding-sphere (and box) bound of each pair's distance, which decides which
    pairs ``clearance`` and ``near`` measure, is at most coal's distance of the pair where
    it is positive (a pair it rules out at a margin ≥ 0 is that far apart), and close
    enough to rule most far pairs out. (A penetration can be deeper than a bound below 0.)"""
    model = CollisionModel(panda, _world(), self_collision=True)
    rng = np.random.default_rng(4)
    ruled_out = 0
    for _ in range(60):
        q = panda.random_configuration(rng)
        pin.computeDistances(model.model, model.data, model.geometry, model.geometry_data, q)
        distance = np.array([r.min_distance for r in model.geometry_data.distanceResults])
        bound = model._lower_bounds()
        assert (bound[bound > 0] <= distance[bound > 0] + 1e-9).all()
        ruled_out += int((bound > 0.05).sum())
    assert ruled_out > 0.3 * 60 * model.pairs
