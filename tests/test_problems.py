"""The solve pipeline: SolveOptions and CollisionOptions as values, make_problem's choice of type.

Answers given with ``options=`` are held to the keywords' answers and re-checked
with plain Pinocchio forward kinematics (not pinik's own error measures).
"""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import pinik
import pinik.ik.problems as problems
import pinik.ik.solve as solve_module
from pinik.core.box import Box
from pinik.core.errors import InvalidArgumentError, InvalidPoseError
from pinik.ik.collisionproblem import CollisionProblem
from pinik.ik.local import ChainProblem
from pinik.ik.problems import PROBLEM_TYPES, make_problem, run
from pinik.ik.targetset import SetCollisionProblem, SetProblem, TargetSet


@pytest.fixture(scope="module")
def baxter():
    return pinik.load_robot("baxter", tips=["left_gripper", "right_gripper"])


def _frame_placement(robot, q, frame):
    """A frame's placement in the base frame, from Pinocchio alone."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    fid = robot.model.getFrameId(frame, pin.FrameType.BODY)
    if fid >= len(robot.model.frames):
        fid = robot.model.getFrameId(frame)
    return robot.base_placement.inverse() * data.oMf[fid]


def _pose_errors(M: pin.SE3, goal: pin.SE3) -> tuple[float, float]:
    position = float(np.linalg.norm(M.translation - goal.translation))
    return position, float(np.linalg.norm(pin.log3(M.rotation @ goal.rotation.T)))


def _goal(robot, seed):
    return robot.fk(robot.random_configuration(np.random.default_rng(seed)))


def test_make_problem_chooses_the_type_of_every_kind_of_input(ur5, panda, baxter):
    plain = pinik.SolveOptions()
    free = pinik.SolveOptions(collision=pinik.CollisionOptions(world=pinik.World()))
    M = _goal(ur5, 1)
    for target in (pinik.Target.pose(M), M, M.homogeneous, (M.translation, M.rotation)):
        problem = make_problem(ur5, target, plain)
        assert type(problem) is ChainProblem
        assert np.allclose(problem.target.goal, pinik.Target.pose(M).goal)
    tip = panda.fk(panda.neutral())
    assert type(make_problem(panda, pinik.Target.pose(tip), free)) is CollisionProblem
    # self-collision alone is a collision-checked problem too
    own = pinik.SolveOptions(collision=pinik.CollisionOptions(self_collision=True))
    assert type(make_problem(panda, pinik.Target.pose(tip), own)) is CollisionProblem
    hands = {
        "left_gripper": pinik.Target.position([0.6, 0.3, 0.2]),
        "right_gripper": pinik.Target.position([0.6, -0.3, 0.2]),
    }
    for given in (hands, list(t.on(f) for f, t in hands.items()), TargetSet.of(baxter, hands)):
        problem = make_problem(baxter, given, plain)
        assert type(problem) is SetProblem
        assert problem.targets.frames == ("left_gripper", "right_gripper")
    assert type(make_problem(baxter, hands, free)) is SetCollisionProblem
    # one target on another frame than the tip is a set of one; on the tip, a chain's
    one = pinik.Target.position([0.6, -0.3, 0.2], frame="right_gripper")
    assert type(make_problem(baxter, one, plain)) is SetProblem
    on_tip = pinik.Target.position([0.6, 0.3, 0.2], frame=baxter.tip)
    assert type(make_problem(baxter, on_tip, plain)) is ChainProblem
    assert set(PROBLEM_TYPES.values()) == {
        ChainProblem,
        SetProblem,
        CollisionProblem,
        SetCollisionProblem,
    }


def test_make_problem_refuses_bad_input_before_any_search(ur5, baxter, monkeypatch):
    def no_search(*args, **kwargs):
        raise AssertionError("a search ran")

    monkeypatch.setattr(problems, "minimize", no_search)
    with pytest.raises(InvalidArgumentError, match="pinik.Robot"):
        make_problem("ur5", pinik.Target.position([0.3, 0.1, 0.2]), pinik.SolveOptions())
    with pytest.raises(InvalidPoseError):
        make_problem(ur5, "a pose", pinik.SolveOptions())
    hands = {"left_gripper": pinik.Target.position([0.6, 0.3, 0.2])}
    boxed = pinik.SolveOptions(box=np.zeros((baxter.dof, 4)))
    with pytest.raises(InvalidArgumentError, match="pinik.core.box.Box"):
        make_problem(baxter, hands, boxed)


def test_options_give_the_answers_of_the_keywords(ur5, panda):
    for robot, seed in ((ur5, 2), (panda, 3)):
        M = _goal(robot, seed)
        target = pinik.Target.pose(M)
        for keywords in ({"seed": seed}, {"max_solutions": 3, "seed": seed}):
            by_keywords = pinik.solve(robot, target, **keywords)
            by_value = pinik.solve(robot, target, options=pinik.SolveOptions(**keywords))
            assert by_value.reached and len(by_value) == len(by_keywords)
            for a, b in zip(by_value.solutions, by_keywords.solutions):
                assert np.array_equal(a.q, b.q)
                position, orientation = _pose_errors(_frame_placement(robot, a.q, robot.tip), M)
                assert position <= 1e-5 and orientation <= 1e-5
                assert np.all(a.q >= robot.model.lowerPositionLimit - 1e-9)
                assert np.all(a.q <= robot.model.upperPositionLimit + 1e-9)


def test_make_problem_and_run_are_solve(ur5):
    M = _goal(ur5, 4)
    options = pinik.SolveOptions(all_solutions=True, seed=5)
    result = run(make_problem(ur5, M, options), options)
    same = pinik.solve(ur5, M, all_solutions=True, seed=5)
    assert len(result) == len(same) > 1
    assert all(np.array_equal(a.q, b.q) for a, b in zip(result.solutions, same.solutions))
    for s in result.solutions:
        position, orientation = _pose_errors(_frame_placement(ur5, s.q, ur5.tip), M)
        assert position <= 1e-5 and orientation <= 1e-5


def test_a_set_with_options_meets_every_term_by_pinocchio(baxter):
    q = baxter.random_configuration(np.random.default_rng(6))
    goals = {f: _frame_placement(baxter, q, f) for f in ("left_gripper", "right_gripper")}
    hands = {f: pinik.Target.pose(M) for f, M in goals.items()}
    options = pinik.SolveOptions(seed=1)
    result = pinik.solve(baxter, hands, options=options)
    assert result.reached
    assert [e.name for e in result.best.target_errors] == ["left_gripper", "right_gripper"]
    for frame, M in goals.items():
        position, orientation = _pose_errors(_frame_placement(baxter, result.best.q, frame), M)
        assert position <= 1e-5 and orientation <= 1e-5
    again = pinik.solve(baxter, hands, seed=1)
    assert np.array_equal(again.best.q, result.best.q)


def test_the_start_turn_and_the_box_hold_through_options(ur5):
    M = _goal(ur5, 7)
    near = ur5.random_configuration(np.random.default_rng(8))
    lower, upper = ur5.lower.copy(), ur5.upper.copy()
    lower[0], upper[0] = 0.0, np.pi
    box = Box(lower, upper, np.zeros(ur5.dof, dtype=bool), (lower + upper) / 2)
    options = pinik.SolveOptions(max_solutions=4, start=near, box=box, seed=2)
    result = pinik.solve(ur5, M, options=options)
    for s in result.solutions:
        theta = ur5.theta_from_q(s.q)
        assert np.all(theta >= box.lower - 1e-9) and np.all(theta <= box.upper + 1e-9)
        position, orientation = _pose_errors(_frame_placement(ur5, s.q, ur5.tip), M)
        assert position <= 1e-5 and orientation <= 1e-5


def test_solve_options_are_frozen_values():
    options = pinik.SolveOptions(max_solutions=3, seed=1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.max_solutions = 4  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.collision.clearance = 0.1  # type: ignore[misc]
    assert options == pinik.SolveOptions(max_solutions=3, seed=1)
    assert options.several and not pinik.SolveOptions().several
    assert options.settings is pinik.SolveOptions().settings  # the shared preset
    wider = dataclasses.replace(options, distinct=0.5)
    assert wider.settings.distinct == 0.5 and options.settings.distinct != 0.5
    assert pinik.SolveOptions(preset="paper").settings.tolerance == pinik.PRESETS["paper"].tolerance


BAD = [
    {"all_solutions": "yes"},
    {"max_solutions": 0},
    {"max_solutions": 2.5},
    {"seed": -1},
    {"time_limit": -1.0},
    {"time_limit": "1"},
    {"preset": "fastest"},
    {"tolerance": -1.0},
    {"world": "a world"},
    {"self_collision": 1},
    {"clearance": -0.01},
    {"clearance": 0.01},  # with nothing to keep it from
]


@pytest.mark.parametrize("bad", BAD, ids=[next(iter(b)) + "=" + repr(*b.values()) for b in BAD])
def test_bad_options_raise_what_the_keywords_raise(ur5, bad, monkeypatch):
    def no_problem(*args, **kwargs):
        raise AssertionError("a problem was made")

    with pytest.raises(pinik.PinikError) as by_value:
        pinik.SolveOptions.of(**bad)  # no robot, no target: nothing to search
    monkeypatch.setattr(problems, "make_problem", no_problem)
    monkeypatch.setattr(solve_module, "make_problem", no_problem)
    with pytest.raises(pinik.PinikError) as by_keyword:
        pinik.solve(ur5, pinik.Target.position([0.3, 0.1, 0.2]), **bad)
    assert type(by_value.value) is type(by_keyword.value) is InvalidArgumentError
    assert str(by_value.value) == str(by_keyword.value)
    name = next(iter(bad))
    assert name in str(by_value.value) or "preset" in str(by_value.value)  # says what to fix


def test_options_and_keywords_are_not_mixed(ur5):
    target = pinik.Target.position([0.3, 0.1, 0.2])
    with pytest.raises(InvalidArgumentError, match="either options= or keywords"):
        pinik.solve(ur5, target, options=pinik.SolveOptions(), seed=3)
    with pytest.raises(InvalidArgumentError, match="pinik.SolveOptions"):
        pinik.solve(ur5, target, options={"seed": 3})
    with pytest.raises(InvalidArgumentError, match="CollisionOptions"):
        pinik.SolveOptions(collision={"world": None})  # type: ignore[arg-type]
    # the defaults themselves are no conflict
    assert pinik.solve(ur5, target, options=pinik.SolveOptions(seed=3), clearance=0.0).reached


def test_collision_options_say_what_is_checked():
    world = pinik.World()
    assert not pinik.CollisionOptions().enabled
    checked = pinik.CollisionOptions(world=world)
    assert checked.with_world and checked.with_self  # self-collision follows the world
    alone = pinik.CollisionOptions(world=world, self_collision=False, clearance=0.01)
    assert alone.with_world and not alone.with_self and alone.clearance == 0.01
    own = pinik.CollisionOptions(self_collision=True)
    assert own.enabled and not own.with_world


def test_the_set_parts_cache_is_not_parked_on_the_robot(baxter):
    hands = {
        "left_gripper": pinik.Target.position([0.6, 0.3, 0.2]),
        "right_gripper": pinik.Target.position([0.6, -0.3, 0.2]),
    }
    groups = TargetSet.of(baxter, hands).groups(baxter)
    assert len(groups) == 2  # two arms on a fixed torso: two parts
    left, right = (set(cols.tolist()) for _, cols in groups)
    assert not left & right
    assert not any(name.startswith("_set") for name in vars(baxter))
