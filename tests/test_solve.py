"""solve(): FK targets reached, several and all solutions, unreachable targets, determinism."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import pinik
from pinik.core.stream import Stream
from pinik.ik.local import ChainProblem
from pinik.ik.options import search_options
from pinik.ik.problems import CLOSEST_REPEATS
from pinik.ik.settings import resolve_settings
from pinik.search.minimize import minimize

# the property test (solve(FK(q)) on random configurations) is tests/test_properties.py


def test_upright_targets_on_the_paper_arm(paper_arm):
    target = pinik.Target.upright([0.5, 0.4, 0.3])
    res = pinik.solve(paper_arm, target, max_solutions=25, seed=1)
    assert res.reached and len(res.solutions) == 25
    for s in res.solutions:
        M = paper_arm.fk(s.q)
        assert np.linalg.norm(M.translation - target.position_goal) <= 1e-6
        assert np.arccos(np.clip(M.rotation[:, 2] @ [0, 0, 1], -1, 1)) <= 1e-6


@pytest.mark.parametrize("method, stop", [("auto", "closed_form"), ("global search", "bayes")])
def test_all_solutions_are_distinct_verified_and_sorted(ur5, method, stop):
    rng = np.random.default_rng(12)
    M = ur5.fk(ur5.random_configuration(rng))
    res = pinik.solve(ur5, pinik.Target.pose(M), all_solutions=True, seed=3, method=method)
    assert 2 <= len(res.solutions) <= 8  # a 6R arm with this geometry has at most 8
    thetas = [ur5.theta_from_q(s.q) for s in res.solutions]
    for i in range(len(thetas)):
        for j in range(i):
            assert ur5.distance(thetas[i], thetas[j]) >= 0.2
    costs = [round(s.cost / 1e-12) for s in res.solutions]  # equal to 1e-12: rounding
    assert costs == sorted(costs)
    for s in res.solutions:
        assert np.allclose(ur5.fk(s.q).homogeneous, M.homogeneous, atol=1e-5)
    assert res.stats.stop_reason == stop


def test_all_solutions_of_a_generic_ur5_pose_are_eight_and_include_q(ur5):
    """Eight solutions of an arm pose away from singularities (the analytic check: test_oracles)."""
    q = np.array([0.4, -1.1, 1.3, -0.9, 1.2, 0.5])
    res = pinik.solve(ur5, pinik.Target.pose(ur5.fk(q)), all_solutions=True, seed=0)
    assert len(res.solutions) == 8
    found = np.array([ur5.theta_from_q(s.q) for s in res.solutions])
    assert np.min(ur5.distance(found, q)) < 1e-5


def test_max_solutions_and_distinct(paper_arm):
    t = pinik.Target.upright([0.6, 0.2, 0.4])
    res = pinik.solve(paper_arm, t, max_solutions=5, distinct=0.5, seed=0)
    assert len(res.solutions) == 5
    th = [paper_arm.theta_from_q(s.q) for s in res.solutions]
    assert min(paper_arm.distance(a, b) for i, a in enumerate(th) for b in th[:i]) >= 0.5


def test_unreachable_target_returns_the_closest_stretched_configuration(ur5):
    target = pinik.Target.position([3.0, 0.0, 0.5])
    res = pinik.solve(ur5, target, seed=0)
    assert not res.reached and res.solutions == ()
    best = res.best
    assert not best.reached and best.position_error > 2.0
    # the closest configuration points the stretched arm at the target: no random start does better
    rng = np.random.default_rng(0)
    others = [target.errors(ur5, ur5.random_configuration(rng))[0] for _ in range(2000)]
    assert best.position_error <= min(others)
    tip = ur5.fk(best.q).translation
    shoulder = ur5.chain.links[0, 9:] + np.array([0, 0, 0])
    direction = (target.position_goal - shoulder) / np.linalg.norm(target.position_goal - shoulder)
    assert (tip - shoulder) @ direction / np.linalg.norm(tip - shoulder) > 0.95
    assert np.linalg.norm(tip - shoulder) > 0.8  # stretched out (UR5 reach ≈ 0.85 m)


def test_same_seed_same_answer(ur5, kinova):
    rng = np.random.default_rng(4)
    for r in (ur5, kinova):
        t = pinik.Target.pose(r.fk(r.random_configuration(rng)))
        for kwargs in ({}, {"all_solutions": True}):
            a = pinik.solve(r, t, seed=17, **kwargs)
            b = pinik.solve(r, t, seed=17, **kwargs)
            assert [s.q.tolist() for s in a.solutions] == [s.q.tolist() for s in b.solutions]


def test_compiled_first_solution_equals_generic_search(ur5, kinova, paper_arm):
    """The fused single-solution kernel is the generic MLSL, step for step."""
    settings_ = resolve_settings(None)
    options = search_options(settings_, first_only=True)
    rng = np.random.default_rng(8)
    for r in (ur5, kinova, paper_arm):
        for i in range(40):
            M = r.fk(r.random_configuration(rng))
            t = (
                pinik.Target.pose(M)
                if i % 4
                else pinik.Target.position(M.translation * (1 + 3 * (i % 8 == 0)))
            )
            problem = ChainProblem(r, t, settings_)
            hints = None if i % 3 else rng.uniform(r.lower, r.upper, size=(1 + i % 2, r.dof))
            a = problem.first_solution(Stream(i), options, hints)
            b = minimize(problem, problem.box, Stream(i), options, hints=hints)
            assert (a.rounds, a.local_searches, len(a.minima)) == (
                b.rounds,
                b.local_searches,
                len(b.minima),
            )
            assert np.array_equal(a.closest.x, b.closest.x)


def test_single_solve_equals_the_generic_search_packaged(ur5, kinova):
    """solve()'s direct path for one solution gives what minimize() + assemble() give."""
    from pinik.ik.result import assemble

    rng = np.random.default_rng(21)
    for r in (ur5, kinova):
        settings_ = resolve_settings(None, tolerance=1e-5, orientation_tolerance=1e-5)
        options = search_options(settings_, first_only=True)
        for i in range(30):
            M = r.fk(r.random_configuration(rng))
            far = i % 5 == 0  # out of reach: the closest end point comes back
            away = 5.0 * M.translation / np.linalg.norm(M.translation)  # 5 m from the base
            t = pinik.Target.position(away) if far else pinik.Target.pose(M)
            res = pinik.solve(
                r, t, seed=i, tolerance=1e-5, orientation_tolerance=1e-5, method="global search"
            )
            problem = ChainProblem(r, t, settings_)
            # beyond the reach bound only the short search for the closest configuration runs
            mode = dataclasses.replace(options, stall_after=0, stall_repeats=CLOSEST_REPEATS)
            found = minimize(problem, problem.box, Stream(i), mode if far else options)
            if far:
                found = dataclasses.replace(found, stop_reason="beyond_reach")
            ref = assemble(r, t, settings_, found)
            assert res.reached == ref.reached == (not far)
            assert np.array_equal(res.best.q, ref.best.q)
            assert res.best.position_error == pytest.approx(ref.best.position_error, abs=1e-12)
            assert len(res.solutions) == len(ref.solutions)
            assert (res.stats.rounds, res.stats.samples, res.stats.local_searches) == (
                ref.stats.rounds,
                ref.stats.samples,
                ref.stats.local_searches,
            )
            assert res.stats.stop_reason == ref.stats.stop_reason
            # the answer is right by plain Pinocchio too
            if res.reached:
                err = pin.log6(r.fk(res.best.q).actInv(M)).vector
                assert np.linalg.norm(err[:3]) <= 1e-5 and np.linalg.norm(err[3:]) <= 1e-5


def test_paper_preset(paper_arm):
    t = pinik.Target.upright([0.5, -0.3, 0.2])
    res = pinik.solve(paper_arm, t, all_solutions=True, preset="paper", seed=0)
    assert res.reached
    # reached at the paper's 20 mm tolerance, yet the local search converged tightly
    assert all(s.position_error < 1e-5 for s in res.solutions)
    assert pinik.PRESETS["paper"].tolerance == 0.02 and pinik.PRESETS[
        "paper"
    ].gamma == pytest.approx(1 / 3)


def test_time_limit_is_honoured(paper_arm):
    import time

    t = pinik.Target.upright([0.5, -0.3, 0.2])
    # without a limit the search takes about 10 ms (walks along the curves of solutions)
    start = time.perf_counter()
    res = pinik.solve(paper_arm, t, all_solutions=True, time_limit=0.002, seed=0)
    assert time.perf_counter() - start < 1.0
    assert res.stats.stop_reason == "time_limit" and res.reached
    whole = pinik.solve(paper_arm, t, all_solutions=True, time_limit=5.0, seed=0)
    assert whole.stats.stop_reason == "bayes" and len(whole.solutions) > len(res.solutions)


def test_se3_target_is_accepted(ur5):
    M = ur5.fk(ur5.neutral())
    assert pinik.solve(ur5, M, seed=0).reached


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"target": "up"}, "must be a pinik.Target"),
        ({"time_limit": -1.0}, "time_limit"),
        ({"tolerance": 0.0}, "tolerance"),
        ({"max_solutions": 0}, "max_solutions"),
        ({"preset": "fast"}, "unknown preset"),
    ],
)
def test_bad_arguments_raise_before_search(ur5, kwargs, match):
    kwargs = dict(kwargs)
    target = kwargs.pop("target", pinik.Target.position([0.3, 0.2, 0.3]))
    with pytest.raises(pinik.PinikError, match=match):
        pinik.solve(ur5, target, **kwargs)


def test_robot_argument_checked():
    with pytest.raises(pinik.InvalidArgumentError, match="pinik.Robot"):
        pinik.solve("ur5", pinik.Target.position([0, 0, 0]))


def test_start_configuration_finds_the_nearby_solution(ur5):
    q = np.array([0.4, -1.1, 1.3, -0.9, 1.2, 0.5])
    target = pinik.Target.pose(ur5.fk(q))
    near = q + 0.05
    for seed in range(5):
        res = pinik.solve(ur5, target, start=near, seed=seed)
        assert res.reached and ur5.distance(ur5.theta_from_q(res.best.q), q) < 1e-5
    with pytest.raises(pinik.InvalidArgumentError, match="start"):
        pinik.solve(ur5, target, start=np.zeros(4))


def test_start_gives_the_turn_nearest_the_start(ur5):
    """UR5 joints span ±2π: the answer near a start at 3.1 rad is 3.2, not 3.2 − 2π."""
    q = np.array([3.2, -1.1, 1.3, -0.9, 1.2, -3.3])
    target = pinik.Target.pose(ur5.fk(q))
    res = pinik.solve(ur5, target, start=q + 0.02, seed=0)
    assert np.allclose(res.best.q, q, atol=1e-5)


def _same_search(a, b) -> None:
    """Two SearchResults are the same search: counts, stop reason, minima and closest point."""
    assert (a.rounds, a.samples, a.local_searches, a.successes, a.stop_reason) == (
        b.rounds,
        b.samples,
        b.local_searches,
        b.successes,
        b.stop_reason,
    )
    assert len(a.minima) == len(b.minima)
    for m, n in zip(a.minima, b.minima):
        assert (
            np.array_equal(m.x, n.x) and m.f == n.f and (m.hits, m.success) == (n.hits, n.success)
        )
        assert np.array_equal(m.info, n.info)
    assert (a.closest is None) == (b.closest is None)
    if a.closest is not None:
        assert np.array_equal(a.closest.x, b.closest.x) and a.closest.f == b.closest.f
        assert a.closest.success == b.closest.success
        assert np.array_equal(a.closest.info, b.closest.info)


def test_compiled_all_solutions_equals_generic_search(ur5, kinova, paper_arm):
    """The fused several-solutions kernel is the generic MLSL, step for step.

    Pose, position and upright targets (the last two have a continuum of solutions:
    hundreds of minima, the repulsion and the merge at work), with and without a
    limit on the minima, the precise preset (Bayes) and the paper's (stop_value),
    start points, periodic joints (UR5, Kinova) and bounded ones (paper arm).
    """
    rng = np.random.default_rng(31)
    case = 0
    for r in (ur5, kinova, paper_arm):
        for preset in ("precise", "paper"):
            settings_ = resolve_settings(preset)
            for max_minima in (None, 3):
                for kind in ("pose", "position", "upright"):
                    case += 1
                    M = r.fk(r.random_configuration(rng))
                    if kind == "pose":
                        t = pinik.Target.pose(M)
                    elif kind == "position":
                        t = pinik.Target.position(M.translation)
                    else:
                        t = pinik.Target.upright(M.translation)
                    options = search_options(settings_, first_only=False, max_minima=max_minima)
                    if kind != "pose":
                        # a continuum of solutions may run to max_rounds: keep the generic one short
                        rounds = 8 + case % 5 if preset == "precise" else 30
                        options = dataclasses.replace(options, max_rounds=rounds)
                    problem = ChainProblem(r, t, settings_)
                    hints = None if case % 3 else rng.uniform(r.lower, r.upper, size=(2, r.dof))
                    a = problem.all_solutions(Stream(case), options, hints)
                    b = minimize(problem, problem.box, Stream(case), options, hints=hints)
                    _same_search(a, b)
    # an unreachable target: no minima, the closest end point comes back the same
    problem = ChainProblem(ur5, pinik.Target.position([3.0, 0.0, 0.5]), resolve_settings(None))
    options = dataclasses.replace(
        search_options(problem.settings, first_only=False), max_rounds=6, stall_repeats=None
    )
    a = problem.all_solutions(Stream(5), options)
    b = minimize(problem, problem.box, Stream(5), options)
    _same_search(a, b)
    assert a.minima == [] and a.stop_reason == "max_rounds"
    # with the stop on a converged closest minimum (the default), both stop at the same round
    options = search_options(problem.settings, first_only=False)
    a = problem.all_solutions(Stream(5), options)
    b = minimize(problem, problem.box, Stream(5), options)
    _same_search(a, b)
    assert a.stop_reason == "closest_converged" and a.local_searches < options.max_local
    # a local search budget
    options = dataclasses.replace(search_options(problem.settings, first_only=False), max_local=7)
    problem = ChainProblem(
        kinova, pinik.Target.position(kinova.fk(kinova.neutral()).translation), problem.settings
    )
    a = problem.all_solutions(Stream(6), options)
    _same_search(a, minimize(problem, problem.box, Stream(6), options))
    assert a.stop_reason == "max_local"


def test_compiled_all_solutions_minima_are_solutions_apart(ur5):
    """Each minimum meets the tolerances on Pinocchio's FK and lies ``distinct`` from the others."""
    settings_ = resolve_settings(None)
    options = search_options(settings_, first_only=False)
    M = ur5.fk(ur5.random_configuration(np.random.default_rng(2)))
    found = ChainProblem(ur5, pinik.Target.pose(M), settings_).all_solutions(Stream(1), options)
    assert found.minima and all(m.success for m in found.minima)
    assert sum(m.hits for m in found.minima) == found.successes
    for k, m in enumerate(found.minima):
        q = ur5.q_from_theta(m.x)
        err = pin.log6(M.actInv(ur5.fk(q))).vector
        assert np.linalg.norm(err) <= 1e-5
        assert m.info[0] == pytest.approx(
            np.linalg.norm(ur5.fk(q).translation - M.translation), abs=1e-9
        )
        for n in found.minima[:k]:
            assert ur5.distance(m.x, n.x) >= settings_.distinct
    assert [m.f for m in found.minima] == sorted(m.f for m in found.minima)


def test_solve_all_solutions_equals_the_generic_search_packaged(ur5, kinova, paper_arm):
    """solve(all_solutions=True) gives what minimize() + assemble() give: the same q, exactly."""
    from pinik.ik.result import assemble

    rng = np.random.default_rng(17)
    cases = [
        (ur5, "precise", None),
        (kinova, "precise", None),
        (ur5, "precise", 3),
        (paper_arm, "paper", None),
        (paper_arm, "precise", 12),
    ]
    for i, (r, preset, max_solutions) in enumerate(cases * 2):
        settings_ = resolve_settings(preset)
        M = r.fk(r.random_configuration(rng))
        t = pinik.Target.upright(M.translation) if r is paper_arm else pinik.Target.pose(M)
        kwargs = (
            {"all_solutions": True} if max_solutions is None else {"max_solutions": max_solutions}
        )
        res = pinik.solve(r, t, preset=preset, seed=i, method="global search", **kwargs)
        options = search_options(settings_, first_only=False, max_minima=max_solutions)
        problem = ChainProblem(r, t, settings_)
        found = minimize(problem, problem.box, Stream(i), options)
        ref = assemble(r, t, settings_, found, max_solutions)
        assert res.reached == ref.reached
        assert len(res.solutions) == len(ref.solutions) > 0
        for s, e in zip(res.solutions, ref.solutions):
            assert np.array_equal(s.q, e.q)
            assert (s.position_error, s.orientation_error, s.cost) == (
                e.position_error,
                e.orientation_error,
                e.cost,
            )
        assert res.stats[:5] == ref.stats[:5]


def test_all_solutions_with_a_time_limit_use_the_clock_watching_search(ur5, monkeypatch):
    """A time limit needs the search that watches the clock: the compiled one is not used."""

    def refuse(*args, **kwargs):
        raise AssertionError("the compiled several-solutions search cannot watch a time limit")

    monkeypatch.setattr(ChainProblem, "all_solutions", refuse)
    M = ur5.fk(ur5.random_configuration(np.random.default_rng(3)))
    search = {"method": "global search"}  # a UR5's pose is else answered in closed form
    res = pinik.solve(
        ur5, pinik.Target.pose(M), all_solutions=True, time_limit=5.0, seed=0, **search
    )
    assert res.reached
    with pytest.raises(AssertionError, match="time limit"):
        pinik.solve(ur5, pinik.Target.pose(M), all_solutions=True, seed=0, **search)


def _pose_error(robot, q, M) -> float:
    return float(np.linalg.norm(pin.log6(M.actInv(robot.fk(q))).vector))


def test_walk_steps_along_the_self_motion_of_a_redundant_chain(panda, ur5, paper_arm):
    """kernels.walk's starts lie a step along the tangent of the solution curve (Pinocchio FK)."""
    from pinik import kernels

    q = np.array([0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.5])  # away from the joint limits
    M = panda.fk(panda.q_from_theta(q))
    problem = ChainProblem(panda, pinik.Target.pose(M), resolve_settings(None))
    starts = kernels.walk(problem.kernel, q, 0.24)
    assert starts.shape == (2, 7)
    t = (starts[0] - q) / 0.24
    assert np.allclose(starts[1], q - 0.24 * t) and np.linalg.norm(t) == pytest.approx(1.0)
    # along t the pose changes only to second order; along any other direction to first order
    err = [_pose_error(panda, panda.q_from_theta(q + h * t), M) for h in (1e-3, 2e-3)]
    assert err[0] < 1e-5 and err[1] / err[0] == pytest.approx(4.0, rel=0.05)
    other = np.random.default_rng(0).normal(size=7)
    other -= (other @ t) * t
    other /= np.linalg.norm(other)
    assert _pose_error(panda, panda.q_from_theta(q + 1e-3 * other), M) > 50 * err[0]
    # with the point the walk came from, only the start leading away is left
    away = kernels.walk(problem.kernel, q, 0.24, away=q - 0.1 * t)
    assert away.shape == (1, 7) and np.allclose(away[0], starts[0])
    # no curve: a pose of a 6-joint arm (isolated solutions); a curve: an upright target
    qu = np.array([0.4, -1.1, 1.3, -0.9, 1.2, 0.5])
    pose6 = ChainProblem(ur5, pinik.Target.pose(ur5.fk(qu)), resolve_settings(None))
    assert kernels.walk(pose6.kernel, qu, 0.24).shape == (0, 6)
    qp = np.array([1.0, 2.0, 2.5, 1.5, 2.0, 1.0])
    up = ChainProblem(
        paper_arm, pinik.Target.upright(paper_arm.fk(qp).translation), resolve_settings(None)
    )
    assert kernels.walk(
        up.kernel, paper_arm.theta_from_q(paper_arm.q_from_theta(qp)), 0.24
    ).shape == (2, 6)


def test_all_solutions_of_a_panda_pose_cover_its_self_motion(panda):
    """The solutions of a 7-joint pose lie on its curve of solutions, distinct apart, and cover it.

    q itself is a solution: some solution lies within (walk + 1)/2 · distinct of it, and the
    compiled search is the generic one step for step (walks included).
    """
    q = np.array([0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.5])
    M = panda.fk(panda.q_from_theta(q))
    res = pinik.solve(panda, pinik.Target.pose(M), all_solutions=True, seed=2)
    u = resolve_settings(None).distinct
    thetas = np.array([panda.theta_from_q(s.q) for s in res.solutions])
    assert len(thetas) > 10
    for i, s in enumerate(res.solutions):
        assert _pose_error(panda, s.q, M) < 1e-5
        assert np.all(panda.distance(thetas[:i], thetas[i]) >= u)
    assert (
        np.min(panda.distance(thetas, q))
        < 0.5 * (1 + search_options(resolve_settings(None)).walk) * u
    )
    settings_ = resolve_settings(None)
    options = search_options(settings_, first_only=False)
    problem = ChainProblem(panda, pinik.Target.pose(M), settings_)
    hints = np.array([q + 0.05])
    _same_search(
        problem.all_solutions(Stream(3), options, hints),
        minimize(problem, problem.box, Stream(3), options, hints=hints),
    )
