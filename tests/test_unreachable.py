"""Unreachable targets known fast: the reach bound in solve, the stop on a converged closest."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import pinik
from pinik.core.stream import Stream
from pinik.ik.local import ChainProblem, search_arguments
from pinik.ik.options import mode_options, search_options
from pinik.ik.settings import resolve_settings
from pinik.kernels import first_solutions, stack_goals
from pinik.search.minimize import minimize

SETTINGS = resolve_settings(None)
WHOLE = dataclasses.replace(mode_options(SETTINGS, True), stall_repeats=None)
"""Today's whole budget: the first-solution search without the stop on a converged closest."""
GLOBAL = {"method": "global search"}
"""The general chains' search, also on arms with a closed form (the UR5, the Panda)."""


def _far_pose(robot, direction, factor):
    """A pose whose position lies ``factor`` times the reach bound out along ``direction``."""
    bound = robot.chain.reach_bound
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    return pinik.Target.pose(bound.center + d * factor * bound.max_distance, np.eye(3))


def _tip(robot, q):
    """The tip position by plain Pinocchio forward kinematics."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.tip_id].translation.copy()


def _unreachable_inside(robot, count, seed):
    """Poses inside the reach bound that a whole-budget search from four seeds does not reach."""
    rng = np.random.default_rng(seed)
    bound = robot.chain.reach_bound
    found = []
    while len(found) < count:
        d = rng.normal(size=3)
        p = bound.center + d / np.linalg.norm(d) * 0.9 * bound.max_distance
        if bound.beyond(p) > 0:
            continue
        M = pin.SE3(pin.exp3(rng.normal(size=3)), p)
        target = pinik.Target.pose(M)
        problem = ChainProblem(robot, target, SETTINGS)
        if not any(problem.first_solution(Stream(s), WHOLE).minima for s in range(4)):
            found.append(target)
    return found


@pytest.mark.parametrize("name", ["ur5", "panda", "paper_arm"])
def test_a_target_beyond_the_bound_is_answered_without_the_search(name, request):
    robot = request.getfixturevalue(name)
    bound = robot.chain.reach_bound
    for i, direction in enumerate([(1, 0.2, 0.3), (-0.3, 1, -0.5), (0.1, -0.4, -1)]):
        target = _far_pose(robot, direction, 1.3)
        res = pinik.solve(robot, target, seed=i, **GLOBAL)
        assert not res.reached and res.status == "out_of_reach" and not res.solutions
        assert res.stats.stop_reason == "beyond_reach"
        assert 0 < res.stats.local_searches <= 60  # a short search, not the budget of 2000
        # the closest configuration stretches towards the target (plain Pinocchio)
        tip = _tip(robot, res.best.q)
        to_target = target.position_goal - bound.center
        to_tip = tip - bound.center
        cosine = to_target @ to_tip / np.linalg.norm(to_target) / np.linalg.norm(to_tip)
        assert cosine > 0.9
        error = np.linalg.norm(tip - target.position_goal)
        assert error == pytest.approx(res.best.position_error, abs=1e-9)
        assert error >= bound.beyond(target.position_goal) - 1e-12
        # no worse than the whole budget's closest end point
        whole = ChainProblem(robot, target, SETTINGS).first_solution(Stream(i), WHOLE)
        assert res.best.cost <= whole.closest.f * (1 + 1e-3)


def test_beyond_the_bound_with_every_option(ur5):
    target = _far_pose(ur5, (1, 1, 0.2), 1.5)
    start = ur5.neutral()
    for keywords in ({"all_solutions": True}, {"time_limit": 1.0}, {"start": start}):
        res = pinik.solve(ur5, target, seed=2, **keywords, **GLOBAL)
        assert not res.reached and res.stats.stop_reason == "beyond_reach"
        assert res.stats.local_searches <= 60
    # where the closed form applies, its least-squares answers start the short search
    res = pinik.solve(ur5, target, seed=2)
    assert not res.reached and res.stats.stop_reason == "beyond_reach"
    # within the tolerance of the bound the search runs as before
    bound = ur5.chain.reach_bound
    across = np.cross(bound.axis, (1.0, 0.3, 0.0))
    edge = bound.center + (bound.ring + bound.radius) * across / np.linalg.norm(across)
    assert bound.beyond(edge) == pytest.approx(0.0, abs=1e-12)
    near = pinik.Target.position(edge)
    assert pinik.solve(ur5, near, seed=0, **GLOBAL).stats.stop_reason != "beyond_reach"


@pytest.mark.parametrize("name", ["ur5", "panda", "paper_arm"])
def test_an_unreachable_pose_inside_the_bound_stops_on_its_closest_minimum(name, request):
    robot = request.getfixturevalue(name)
    for i, target in enumerate(_unreachable_inside(robot, 3, seed=5)):
        res = pinik.solve(robot, target, seed=i, **GLOBAL)
        assert not res.reached and res.stats.stop_reason == "closest_converged"
        whole = ChainProblem(robot, target, SETTINGS).first_solution(Stream(i), WHOLE)
        assert whole.stop_reason in ("max_rounds", "max_local")
        assert res.stats.local_searches < whole.local_searches
        assert res.best.cost <= whole.closest.f * (1 + 1e-2)
        # several solutions: the same stop
        every = pinik.solve(robot, target, seed=i, all_solutions=True, **GLOBAL)
        assert not every.reached and every.stats.stop_reason == "closest_converged"
        # and the clock-watching search keeps the time limit's own reasons
        timed = pinik.solve(robot, target, seed=i, time_limit=0.5, **GLOBAL)
        assert not timed.reached
        assert timed.stats.stop_reason in ("closest_converged", "time_limit")


@pytest.mark.parametrize("name", ["ur5", "panda", "paper_arm", "kinova"])
def test_reachable_targets_are_all_still_found(name, request):
    robot = request.getfixturevalue(name)
    rng = np.random.default_rng(17)
    for i in range(50):
        q = robot.random_configuration(rng)
        M = robot.fk(q)
        res = pinik.solve(robot, pinik.Target.pose(M), seed=i, **GLOBAL)
        assert res.reached and res.stats.stop_reason == "first_solution"
        err = pin.log6(robot.fk(res.best.q).actInv(M)).vector
        assert np.linalg.norm(err) <= 2e-6


@pytest.mark.parametrize("name", ["ur5", "panda", "paper_arm"])
def test_compiled_and_generic_searches_stop_alike_on_unreachable_targets(name, request):
    robot = request.getfixturevalue(name)
    targets = _unreachable_inside(robot, 2, seed=9)
    first = mode_options(SETTINGS, True)
    several = search_options(SETTINGS, first_only=False)
    for i, target in enumerate(targets):
        problem = ChainProblem(robot, target, SETTINGS)
        for options in (first, several):
            a = problem.all_solutions(Stream(i), options)
            b = minimize(problem, problem.box, Stream(i), options)
            assert a.stop_reason == b.stop_reason == "closest_converged"
            assert (a.rounds, a.local_searches) == (b.rounds, b.local_searches)
            assert np.array_equal(a.closest.x, b.closest.x) and a.closest.f == b.closest.f
    # the batch kernel stops each target as the single search does
    k = ChainProblem(robot, targets[0], SETTINGS).kernel
    k = k._replace(goal=stack_goals([t.goal for t in targets]))
    search = search_arguments(robot.box, first)
    batch = first_solutions(
        k, search, np.array([11, 12], dtype=np.uint64), np.empty((0, robot.dof))
    )
    for j, target in enumerate(targets):
        one = ChainProblem(robot, target, SETTINGS).first_solution(Stream(11 + j), first)
        assert batch.stalled[j] and one.stop_reason == "closest_converged"
        assert batch.local_searches[j] == one.local_searches
        assert np.array_equal(batch.x[j], one.closest.x)


def test_the_stop_needs_repeats_and_no_success():
    from pinik.kernels.mlsl import count_repeats, stalled

    # the closest re-found within 1 %: counts; a clear improvement starts again; a worse one not
    assert count_repeats(np.array([1.0, 1.005, 0.999, 2.0]), np.inf, False, 0, 0.01) == 2
    assert count_repeats(np.array([1.0, 1.005, 0.5, 0.501]), np.inf, False, 0, 0.01) == 1
    assert stalled(0, 20, 5, 20, 5) and not stalled(1, 20, 5, 20, 5)
    assert not stalled(0, 19, 5, 20, 5) and not stalled(0, 20, 4, 20, 5)
    assert not stalled(0, 10**6, 10**6, 20, 0)  # 0 repeats needed: never


def test_a_batch_gives_solves_answers_for_unreachable_targets(panda):
    rng = np.random.default_rng(23)
    reachable = [pinik.Target.pose(panda.fk(panda.random_configuration(rng))) for _ in range(4)]
    beyond = [_far_pose(panda, d, 1.2) for d in [(1, 0, 0.2), (0, -1, 0.5)]]
    targets = reachable[:2] + beyond[:1] + _unreachable_inside(panda, 2, seed=3)
    targets += beyond[1:] + reachable[2:]
    batch = pinik.solve_many(
        panda, targets, seed=4, workers=1, chunk_size=4, progress=False, **GLOBAL
    )
    stops = set()
    for i, target in enumerate(targets):
        one = pinik.solve(panda, target, seed=4 + i, **GLOBAL)
        assert batch[i].reached == one.reached and np.array_equal(batch.q[i], one.best.q)
        assert batch.position_error[i] == one.best.position_error
        assert batch[i].best.cost == one.best.cost
        assert batch.stop_reasons[i] == one.stats.stop_reason
        assert batch.stats["local_searches"][i] == one.stats.local_searches
        stops.add(one.stats.stop_reason)
    assert stops == {"first_solution", "beyond_reach", "closest_converged"}


def test_searches_that_check_collisions_or_are_not_chains_do_not_stop_on_the_closest(ur5):
    from pinik.core.box import Box
    from pinik.search.minimize import SearchOptions

    target = _unreachable_inside(ur5, 1, seed=11)[0]
    world = pinik.World()
    world.add_box("wall", size=(0.1, 2.0, 2.0), placement=pin.SE3(np.eye(3), np.array([3.0, 0, 0])))
    res = pinik.solve(ur5, target, world=world, seed=0, **GLOBAL)
    assert not res.reached and res.stats.stop_reason != "closest_converged"
    # the generic minimiser keeps its budgets unless asked (SearchOptions.stall_repeats)
    problem = ChainProblem(ur5, target, SETTINGS)
    options = SearchOptions(first_only=True, max_rounds=60)
    found = minimize(
        problem, Box(ur5.lower, ur5.upper, ur5.periodic, ur5.center), Stream(0), options
    )
    assert found.stop_reason == "max_rounds"
