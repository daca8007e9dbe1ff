"""The table of target kinds against what each kind's residual kernel actually computes.

Every test runs over every row of ``TARGET_KINDS``, so a new kind is held to its
row as soon as it has one: its residual's length, the rank of its Jacobian at
random configurations (numpy's ``matrix_rank``), that Jacobian against finite
differences of the residual, and the goal fields the residual reads.
"""

import numpy as np
import pinocchio as pin
import pytest
from helpers import robot

import pinik
from pinik import kernels
from pinik.core.kinds import TargetKind
from pinik.ik.settings import resolve_settings
from pinik.ik.targets import Targets
from pinik.ik.targetset import TargetSet
from pinik.kernels import layout

ARMS = [("ur5", "tool0"), ("kinova", None)]  # six joints: a regular configuration fixes any kind
WEIGHT = 0.7


def _target(kind: TargetKind, M: pin.SE3, rng, frame: str | None = None) -> pinik.Target:
    """A target of ``kind`` near the placement M, with the parts its row says it reads."""
    return pinik.Target(
        kind,
        M.translation + rng.normal(scale=0.05, size=3),
        rotation_goal=pin.exp3(rng.normal(size=3)) @ M.rotation if kind.rotation else None,
        axis=rng.normal(size=3) if kind.axes else None,
        body_axis=rng.normal(size=3) if kind.axes else None,
        frame=frame,
    )


def _residual(r, theta, goal):
    """The compiled residual and Jacobian of ``goal`` at ``theta``, cut to the rows written."""
    e = np.full(layout.MAX_ROWS, np.nan)
    J = np.full((layout.MAX_ROWS, r.dof), np.nan)
    m, _, _ = kernels.residual_and_jacobian(theta, r.chain.links, r.chain.axes, goal, WEIGHT, e, J)
    return m, e, J


def test_the_enum_names_the_rows_of_the_table():
    rows = layout.TARGET_KINDS
    assert [k.value for k in TargetKind] == list(range(len(rows)))
    assert [k.name for k in TargetKind] == [row.name.upper() for row in rows]
    for kind, row in zip(TargetKind, rows, strict=True):
        assert (kind.label, kind.rows, kind.rank, kind.angular) == row[:4]
        assert 0 < kind.rows <= layout.MAX_ROWS and kind.rank <= kind.rows
        assert callable(getattr(pinik.Target, kind.label))  # its constructor, by its name
    assert (layout.POSITION, layout.POSE, layout.UPRIGHT) == tuple(
        TargetKind[n].value for n in ("POSITION", "POSE", "UPRIGHT")
    )


@pytest.mark.parametrize("kind", list(TargetKind))
@pytest.mark.parametrize("name, tip", ARMS)
def test_residual_kernel_has_the_rows_and_rank_of_its_row(kind, name, tip):
    r = robot(name, tip)
    rng = np.random.default_rng(5 + kind.value)
    for _ in range(4):
        target = _target(kind, r.fk(r.random_configuration(rng)), rng)
        theta = rng.uniform(r.lower, r.upper)
        m, e, J = _residual(r, theta, target.goal)
        assert m == kind.rows == target.rows
        assert np.isfinite(e[:m]).all() and np.isfinite(J[:m]).all()
        assert int(kernels.task_rank(target.goal)) == kind.rank
        assert np.linalg.matrix_rank(J[:m]) == kind.rank
        # past the three position rows: the tip rotation directions the kind fixes
        assert np.linalg.matrix_rank(J[3:m]) == kind.angular


@pytest.mark.parametrize("kind", list(TargetKind))
def test_residual_kernel_jacobian_is_its_finite_differences(kind):
    r = robot("kinova")
    rng = np.random.default_rng(17 + kind.value)
    h = 1e-6
    for _ in range(3):
        target = _target(kind, r.fk(r.random_configuration(rng)), rng)
        theta = rng.uniform(r.lower, r.upper)
        m, _, J = _residual(r, theta, target.goal)
        fd = np.empty((m, r.dof))
        for j, step in enumerate(h * np.eye(r.dof)):
            fd[:, j] = (
                _residual(r, theta + step, target.goal)[1][:m]
                - _residual(r, theta - step, target.goal)[1][:m]
            ) / (2 * h)
        assert np.abs(fd - J[:m]).max() < 1e-6


@pytest.mark.parametrize("kind", list(TargetKind))
def test_residual_reads_the_goal_fields_its_row_names(kind):
    r = robot("ur5", "tool0")
    rng = np.random.default_rng(23 + kind.value)
    target = _target(kind, r.fk(r.random_configuration(rng)), rng)
    theta = rng.uniform(r.lower, r.upper)
    _, e, _ = _residual(r, theta, target.goal)
    fields = {
        "rotation": slice(layout.GOAL_ROTATION, layout.GOAL_AXIS),
        "axes": slice(layout.GOAL_AXIS, layout.GOAL_SIZE),
    }
    for flag, where in fields.items():
        other = target.goal.copy()
        if flag == "rotation":
            other[where] = pin.exp3(rng.normal(size=3)).reshape(-1)
        else:
            other[where] = np.concatenate([v / np.linalg.norm(v) for v in rng.normal(size=(2, 3))])
        changed = not np.array_equal(_residual(r, theta, other)[1][: kind.rows], e[: kind.rows])
        assert changed == getattr(kind, flag), flag


@pytest.mark.parametrize("kind", list(TargetKind))
def test_targets_of_a_kind_are_its_single_targets(kind):
    rng = np.random.default_rng(31 + kind.value)
    r = robot("ur5", "tool0")
    singles = [_target(kind, r.fk(r.random_configuration(rng)), rng) for _ in range(3)]
    rotations = np.array([t.rotation_goal if kind.rotation else np.eye(3) for t in singles])
    axes = np.array([t.axis if kind.axes else (0, 0, 1.0) for t in singles])
    body = np.array([t.body_axis if kind.axes else (0, 0, 1.0) for t in singles])
    many = Targets.of_kind(kind, [t.position_goal for t in singles], rotations, axes, body)
    assert np.array_equal(many.goals, np.array([t.goal for t in singles]))
    assert [t.kind for t in many] == [kind] * 3
    for back, single in zip(many, singles, strict=True):
        assert np.array_equal(back.goal, single.goal)


@pytest.fixture(scope="module")
def baxter():
    return pinik.load_robot("baxter", tips=["left_gripper", "right_gripper"])


@pytest.mark.parametrize("left", list(TargetKind))
@pytest.mark.parametrize("right", list(TargetKind))
def test_set_rows_and_rank_are_the_sum_over_its_terms(baxter, left, right):
    rng = np.random.default_rng(41 + 3 * left.value + right.value)
    q = baxter.random_configuration(rng)
    targets = [
        _target(kind, baxter.frame_placement(q, frame), rng, frame)
        for kind, frame in zip((left, right), baxter.tips, strict=True)
    ]
    tset = TargetSet.of(baxter, targets)
    k = tset.kernel(baxter, resolve_settings(None))
    assert k.rows == left.rows + right.rows
    assert int(kernels.set_rank(k.goal)) == left.rank + right.rank
    theta = rng.uniform(baxter.lower, baxter.upper)
    e, J = np.empty(k.rows), np.empty((k.rows, baxter.dof))
    m, _, _ = kernels.set_residual_and_jacobian(theta, tuple(k), WEIGHT, e, J)
    assert m == k.rows
    assert np.linalg.matrix_rank(J) == left.rank + right.rank
