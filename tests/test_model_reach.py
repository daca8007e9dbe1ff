"""The reach bound of a chain (pinik.model.reach): sound on Pinocchio's FK, close to the truth."""

import numpy as np
import pinocchio as pin
import pytest


def _tip_positions(robot, n, seed):
    """Tip positions of n random configurations, by plain Pinocchio forward kinematics."""
    rng = np.random.default_rng(seed)
    model, data = robot.model, robot.model.createData()
    out = np.empty((n, 3))
    for i in range(n):
        q = robot.q_from_theta(rng.uniform(robot.lower, robot.upper))
        pin.framesForwardKinematics(model, data, q)
        out[i] = data.oMf[robot.tip_id].translation
    return out


def _from_circle(points, bound):
    """Distance of each point from the bound's circle, computed here on its own."""
    w = points - bound.center
    along = w @ bound.axis
    across = np.linalg.norm(w - np.outer(along, bound.axis), axis=1)
    return np.sqrt(along**2 + (across - bound.ring) ** 2)


@pytest.mark.parametrize("name", ["ur5", "panda", "kinova", "paper_arm", "rprr"])
def test_no_configuration_puts_the_tip_outside_the_bound(name, request):
    robot = request.getfixturevalue(name)
    bound = robot.chain.reach_bound
    points = _tip_positions(robot, 4000, seed=3)
    assert np.all(_from_circle(points, bound) <= bound.radius + 1e-9)
    beyond = np.array([bound.beyond(p) for p in points])
    assert np.allclose(beyond, _from_circle(points, bound) - bound.radius, atol=1e-12)
    assert beyond.max() <= 1e-9
    # a point farther out along the farthest sample's direction is beyond by the difference
    far = points[np.argmax(beyond)]
    out = bound.center + (far - bound.center) * 3.0
    assert bound.beyond(out) > 0


@pytest.mark.parametrize(
    "name, within", [("ur5", 0.05), ("panda", 0.01), ("kinova", 0.01), ("paper_arm", 0.03)]
)
def test_the_bound_is_close_to_the_largest_reach_found_by_sampling(name, within, request):
    robot = request.getfixturevalue(name)
    bound = robot.chain.reach_bound
    largest = _from_circle(_tip_positions(robot, 20000, seed=4), bound).max()
    assert largest <= bound.radius <= (1 + within) * largest


def test_a_prismatic_stroke_widens_the_bound(rprr):
    from pinik.model.reach import reach_bound

    chain = rprr.chain
    box = chain.search_box
    strokes = chain.strokes(box.lower, box.upper)
    assert strokes.size and strokes.max() > 0
    without = reach_bound(chain.links, chain.axes, np.zeros_like(strokes))
    assert chain.reach_bound.radius == pytest.approx(without.radius + strokes.sum())
