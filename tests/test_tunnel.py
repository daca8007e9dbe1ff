"""Adaptive tunneling: paths tracked with small steps, unreachable points, starts, determinism."""

import numpy as np
import pinocchio as pin
import pytest

import pinik
from pinik.core.box import Box
from pinik.path.tunnel import TunnelParameters, track, tunnel_box


def _line(a, b, n=20):
    return np.linspace(a, b, n)


def _arc(a, b, height, n=20):
    s = np.linspace(0, 1, n)[:, None]
    pts = (1 - s) * np.asarray(a) + s * np.asarray(b)
    pts[:, 2] += height * np.sin(np.pi * s[:, 0])
    return pts


def _assert_reached_by_pinocchio(robot, path, points, down=False, which=None):
    """Re-check pinik's ``reached`` with Pinocchio's FK: tip on each point (and z down)."""
    data = robot.model.createData()
    frame = robot.model.getFrameId(robot.tip)
    for i in range(len(points)) if which is None else which:
        pin.framesForwardKinematics(robot.model, data, path.q[i])
        M = data.oMf[frame]
        assert np.linalg.norm(M.translation - points[i]) <= 1e-6, f"point {i}"
        if down:
            assert M.rotation[:, 2] @ [0, 0, -1] >= np.cos(1e-6), f"point {i} tilted"


PATHS = {
    "ur5": [
        ("straight", _line([0.35, -0.2, 0.1], [0.45, 0.2, 0.1])),
        ("arc", _arc([0.3, -0.15, 0.1], [0.5, 0.15, 0.1], 0.2)),
    ],
    "paper_arm": [
        ("straight", _line([0.4, -0.2, 0.0], [0.6, 0.2, 0.0])),
        ("arc", _arc([0.4, 0.2, 0.0], [0.6, -0.1, 0.0], 0.2)),
    ],
}


@pytest.mark.parametrize("arm, kind", [(a, k) for a in PATHS for k in (0, 1)])
def test_paths_are_reached_with_small_steps(arm, kind, ur5, paper_arm):
    robot = ur5 if arm == "ur5" else paper_arm
    name, points = PATHS[arm][kind]
    targets = [pinik.Target.upright(p, axis=(0, 0, -1)) for p in points]
    path = track(robot, targets, seed=0)
    assert path.all_reached, name
    _assert_reached_by_pinocchio(robot, path, points, down=True)
    for q, t in zip(path.q, targets):  # verified with Pinocchio's FK
        perr, tilt = t.errors(robot, q)
        assert perr <= 1e-6 and tilt <= 1e-6
    spacing = np.linalg.norm(np.diff(points, axis=0), axis=1).max()
    assert path.max_joint_step < 0.25 and spacing < 0.05
    assert path.q.shape == (20, robot.nq) and path.joint_steps.shape == (19, robot.dof)
    # the reported steps are the configurations' differences
    assert np.allclose(path.joint_steps[3], pin.difference(robot.model, path.q[3], path.q[4]))
    assert path.max_joint_step == pytest.approx(np.abs(path.joint_steps).max())


def test_tunnel_beats_jumping_between_solutions(ur5):
    """Picking any solution per point jumps; the tunnel keeps steps small."""
    points = _line([0.35, -0.2, 0.1], [0.45, 0.2, 0.1])
    targets = [pinik.Target.upright(p, axis=(0, 0, -1)) for p in points]
    path = track(ur5, targets, seed=1)
    jumps = [pinik.solve(ur5, t, seed=i).best.q for i, t in enumerate(targets)]
    jump = max(np.abs(pin.difference(ur5.model, a, b)).max() for a, b in zip(jumps, jumps[1:]))
    assert path.max_joint_step < jump


def test_unreachable_middle_point_is_marked_and_the_path_goes_on(ur5):
    points = _line([0.35, -0.2, 0.2], [0.45, 0.2, 0.2], 9)
    targets = [pinik.Target.position(p) for p in points]
    targets[4] = pinik.Target.position([2.5, 0.0, 0.2])  # far beyond the UR5's reach
    path = track(ur5, targets, seed=0)
    assert not path.reached[4] and path.reached[[0, 1, 2, 3, 5, 6, 7, 8]].all()
    _assert_reached_by_pinocchio(ur5, path, points, which=[0, 1, 2, 3, 5, 6, 7, 8])
    assert path.position_errors[4] > 1.5
    # the closest configuration stretches towards the far point
    assert np.linalg.norm(ur5.fk(path.q[4]).translation) > 0.8


def test_start_configuration_is_honoured(ur5):
    points = _line([0.35, -0.2, 0.2], [0.4, 0.0, 0.2], 8)
    targets = [pinik.Target.upright(p, axis=(0, 0, -1)) for p in points]
    first = pinik.solve(ur5, targets[0], all_solutions=True, seed=0).solutions
    for sol in first[:3]:
        start = sol.q + 0.01
        path = track(ur5, targets, start=start, seed=0)
        assert path.all_reached
        _assert_reached_by_pinocchio(ur5, path, points, down=True)
        assert np.abs(pin.difference(ur5.model, start, path.q[0])).max() < 0.1
        assert ur5.distance(ur5.theta_from_q(path.q[0]), ur5.theta_from_q(sol.q)) < 0.1


def test_same_seed_same_path(paper_arm):
    points = _arc([0.4, 0.2, 0.0], [0.6, -0.1, 0.0], 0.2, 10)
    targets = [pinik.Target.upright(p, axis=(0, 0, -1)) for p in points]
    a, b = track(paper_arm, targets, seed=4), track(paper_arm, targets, seed=4)
    assert np.array_equal(a.q, b.q)


def test_continuous_joint_steps_take_the_short_way(kinova):
    # a path that turns the first (continuous) joint through ±π
    r = 0.45
    angles = np.linspace(np.pi - 0.3, np.pi + 0.3, 12)
    points = np.column_stack([r * np.cos(angles), r * np.sin(angles), np.full(12, 0.4)])
    path = track(kinova, points, seed=0)
    assert path.all_reached
    _assert_reached_by_pinocchio(kinova, path, points)
    assert path.max_joint_step < 0.3


def test_tunnel_box_is_eq4_cut_at_the_limits(panda, kinova):
    theta = panda.lower + 0.01
    box, whole = tunnel_box(panda, theta, np.full(panda.dof, 0.05))
    assert isinstance(box, Box)
    assert np.allclose(box.lower, panda.lower) and np.allclose(box.upper, theta + 0.05)
    assert not whole
    box, whole = tunnel_box(panda, theta, np.full(panda.dof, 10.0))
    assert whole and np.allclose(box.lower, panda.lower) and np.allclose(box.upper, panda.upper)
    theta = kinova.center.copy()
    box, whole = tunnel_box(kinova, theta, np.full(kinova.dof, 4.0))
    assert box.periodic[kinova.continuous].all() and whole


def test_paper_preset_and_bad_input(ur5):
    points = _line([0.35, -0.2, 0.2], [0.45, 0.2, 0.2], 6)
    path = track(ur5, points, preset="paper", seed=0)
    assert path.all_reached and path.position_errors.max() <= 0.02
    for q, p in zip(path.q, points):  # the paper's tolerance, t = 20 mm, by Pinocchio's FK
        assert np.linalg.norm(ur5.fk(q).translation - p) <= 0.02
    with pytest.raises(pinik.PinikError, match="positions"):
        track(ur5, np.zeros((4, 2)))
    with pytest.raises(pinik.PinikError, match="k_best"):
        track(ur5, points, k_best=0)
    with pytest.raises(pinik.PinikError):
        TunnelParameters(l_c=-1)
    with pytest.raises(pinik.PinikError, match="single Target"):
        track(ur5, pinik.Target.position([0.3, 0, 0.3]))


def test_time_limit_ends_the_path(ur5):
    points = _line([0.35, -0.2, 0.2], [0.45, 0.2, 0.2], 5000)
    path = track(ur5, points, seed=0, time_limit=0.05)
    assert path.stop_reason == "time_limit" and not path.all_reached
    assert path.elapsed < 1.0


def test_nearest_solution_slides_along_the_solution_set(paper_arm):
    from pinik.ik.local import ChainProblem, nearest_solution
    from pinik.ik.settings import resolve_settings

    target = pinik.Target.upright([0.5, 0.3, 0.1], axis=(0, 0, -1))
    sols = pinik.solve(paper_arm, target, max_solutions=10, seed=2).solutions
    problem = ChainProblem(paper_arm, target, resolve_settings(None))
    a, b = paper_arm.theta_from_q(sols[0].q), paper_arm.theta_from_q(sols[1].q)
    reference = a + 0.05  # near one solution, off the solution set
    moved = nearest_solution(problem, b + 0.0, reference)
    # still a solution, and nearer the reference than where it started
    perr, tilt = target.errors(paper_arm, paper_arm.q_from_theta(moved))
    assert perr <= 1e-6 and tilt <= 1e-6
    assert paper_arm.distance(moved, reference) <= paper_arm.distance(b, reference)
    moved_a = nearest_solution(problem, a, reference)
    assert paper_arm.distance(moved_a, reference) <= paper_arm.distance(a, reference)
    assert paper_arm.distance(moved_a, reference) < 0.05 * np.sqrt(6)


def test_missed_targets_grow_the_box_by_eq6(ur5, monkeypatch):
    """A jump wider than l_c makes the first boxes miss; each miss grows l_j by δ = m·|e − t|/M."""
    import pinik.path.tunnel as tunnel_module

    points = np.vstack([_line([0.35, -0.2, 0.2], [0.35, -0.1, 0.2], 3), [[0.45, 0.1, 0.3]]])
    targets = [pinik.Target.position(p) for p in points]
    params = TunnelParameters(l_c=0.01, m=20.0, min_growth=0.01)
    boxes, results = [], []
    real_box, real_solve = tunnel_module.tunnel_box, tunnel_module.solved

    def spy_box(robot, theta, half):
        boxes.append(np.array(half, dtype=float))
        return real_box(robot, theta, half)

    def spy_solve(robot, target, options):
        res = real_solve(robot, target, options)
        if options.box is not None:
            results.append(res)
        return res

    monkeypatch.setattr(tunnel_module, "tunnel_box", spy_box)
    monkeypatch.setattr(tunnel_module, "solved", spy_solve)
    path = track(ur5, targets, tunnel=params, k_best=1, seed=0)
    assert path.all_reached
    for q, p in zip(path.q, points):  # checked with Pinocchio, not pinik's own flag
        assert np.linalg.norm(ur5.fk(q).translation - p) <= 1e-6
    assert path.attempts[3] > 1  # the jump missed at first
    assert len(boxes) == len(results)
    tol = pinik.ik.settings.resolve_settings(None).tolerance
    grown_by_delta = 0
    for k in range(len(boxes) - 1):
        if np.all(boxes[k + 1] == params.l_c):  # a new target starts from l_c again
            continue
        assert not results[k].reached
        delta = params.m * abs(results[k].best.cost - tol) / ur5.dof  # Eq. 6
        growth = boxes[k + 1] - boxes[k]
        assert np.allclose(growth, max(delta, params.min_growth * boxes[k][0]), rtol=1e-12)
        assert np.all(growth > 0)
        grown_by_delta += delta >= params.min_growth * boxes[k][0]
    assert grown_by_delta >= 1  # Eq. 6 itself, not only the minimum growth, was used
    # the reported box of the jump is l_c plus the growth of every missed attempt
    assert np.all(path.box_sizes[3] > params.l_c)
    assert any(np.array_equal(path.box_sizes[3], b) for b in boxes)
    assert np.allclose(path.box_sizes[3], path.box_sizes[3][0])  # every l_j grows alike
