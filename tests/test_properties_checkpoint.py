"""A checkpoint folder is refused for any option that changes the answers, and only for those.

Every keyword of :func:`pinik.solve` that ``solve_many`` passes on changes what
the solves return: the solution counts (``all_solutions``, ``max_solutions``),
the settings (``preset``, ``distinct``, the tolerances), the wall-clock budget
(``time_limit``: a search stopped at another time returns other answers), the
search region and start (``box``, ``start``), the collision checks (``world``,
``self_collision``, ``clearance``) and the seed; so does the robot's collision
geometry when collisions are checked. Each one, changed alone, must make a
resumed call raise :class:`~pinik.CheckpointMismatchError`. How the work runs
(``workers``, ``progress``, ``retries``) changes no answer and resumes.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import PLANAR_L1, PLANAR_L2, planar_urdf

import pinik
from pinik.core.box import Box

TARGETS = [pinik.Target.position([0.6, 0.3, 0.0]), pinik.Target.position([0.2, 0.55, 0.0])]


def _world(x: float) -> pinik.World:
    world = pinik.World()
    world.add_box("post", [0.05, 0.05, 0.3], [x, -0.5, 0.0])
    return world


def _box(upper: float) -> Box:
    return Box(np.array([-np.pi, -np.pi]), np.array([upper, np.pi]), np.zeros(2, bool), np.zeros(2))


BASE = dict(
    all_solutions=True,
    max_solutions=2,
    time_limit=30.0,
    box=_box(3.0),
    start=np.array([0.1, 0.2]),
    world=_world(0.5),
    self_collision=False,
    clearance=0.0,
)
"""The options of the first run; each case below changes one of them."""

CHANGES = {
    "max_solutions": dict(max_solutions=3),
    "max_solutions=1": dict(max_solutions=1),
    "no max_solutions": dict(max_solutions=None),
    "one solution": dict(all_solutions=False, max_solutions=None),
    "preset": dict(preset="paper"),
    "settings": dict(preset=pinik.Settings(max_rounds=7)),
    "distinct": dict(distinct=0.3),
    "tolerance": dict(tolerance=1e-4),
    "orientation_tolerance": dict(orientation_tolerance=1e-3),
    "time_limit": dict(time_limit=20.0),
    "no time_limit": dict(time_limit=None),
    "box": dict(box=_box(2.9)),
    "box by 1e-9": dict(box=_box(3.0 + 1e-9)),
    "start by 1e-9": dict(start=np.array([0.1, 0.2 + 1e-9])),
    "start": dict(start=np.array([0.1, 0.3])),
    "world": dict(world=_world(0.45)),
    "no world": dict(world=None),
    "self_collision": dict(self_collision=True),
    "clearance": dict(clearance=0.01),
}


@pytest.fixture(scope="module")
def arm() -> pinik.Robot:
    return pinik.load_robot(planar_urdf(capsules=True))


@pytest.fixture(scope="module")
def folder(arm, tmp_path_factory):
    """A checkpoint folder written by a run with :data:`BASE`, checked against Pinocchio."""
    import pinocchio as pin

    folder = tmp_path_factory.mktemp("ck") / "run"
    res = pinik.solve_many(arm, TARGETS, workers=1, progress=False, checkpoint=folder, **BASE)
    data = arm.model.createData()
    for r, t in zip(res, TARGETS):
        assert r.reached and 1 <= len(r.solutions) <= 2
        for s in r.solutions:
            pin.framesForwardKinematics(arm.model, data, s.q)
            tip = data.oMf[arm.model.getFrameId(arm.tip)].translation
            assert np.linalg.norm(tip - t.position_goal) <= 1e-5
    assert PLANAR_L1 + PLANAR_L2 > 0.67  # both targets inside the arm's reach
    return folder


@pytest.mark.parametrize("name", list(CHANGES))
def test_a_checkpoint_refuses_a_change_of_any_answer_changing_option(arm, folder, name):
    options = {**BASE, **CHANGES[name]}
    with pytest.raises(pinik.CheckpointMismatchError):
        pinik.solve_many(arm, TARGETS, workers=1, progress=False, checkpoint=folder, **options)


def test_a_checkpoint_refuses_another_seed(arm, folder):
    with pytest.raises(pinik.CheckpointMismatchError, match="seed"):
        pinik.solve_many(arm, TARGETS, seed=1, workers=1, progress=False, checkpoint=folder, **BASE)


def test_a_checkpoint_refuses_other_collision_geometry_when_collisions_are_checked(arm, folder):
    # the same joints and limits, thicker links: other collision-free answers
    thick = pinik.load_robot(planar_urdf()).with_capsules(0.1)
    with pytest.raises(pinik.CheckpointMismatchError):
        pinik.solve_many(thick, TARGETS, workers=1, progress=False, checkpoint=folder, **BASE)


def test_a_checkpoint_resumes_when_only_the_way_of_running_changes(arm, folder):
    # all_solutions=False with max_solutions=2 asks for the same two solutions
    before = sorted(p.stat().st_mtime_ns for p in folder.glob("chunk_*.npz"))
    options = {**BASE, "all_solutions": False}
    res = pinik.solve_many(
        arm, TARGETS, workers=1, progress=True, retries=3, checkpoint=folder, **options
    )
    assert res.resumed == len(TARGETS)  # every answer read back, none solved again
    assert sorted(p.stat().st_mtime_ns for p in folder.glob("chunk_*.npz")) == before


def _tetrahedron(path, edge: float) -> None:
    """An ASCII STL tetrahedron with edges along x, y and z of length ``edge`` [m]."""
    v = [(0, 0, 0), (edge, 0, 0), (0, edge, 0), (0, 0, edge)]
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    lines = ["solid t"]
    for f in faces:
        lines += ["facet normal 0 0 0", "outer loop"]
        lines += [f"vertex {v[i][0]} {v[i][1]} {v[i][2]}" for i in f]
        lines += ["endloop", "endfacet"]
    path.write_text("\n".join([*lines, "endsolid t", ""]))


def test_a_checkpoint_refuses_a_mesh_obstacle_whose_file_changed(arm, tmp_path):
    mesh = tmp_path / "rock.stl"
    _tetrahedron(mesh, 0.1)
    world = pinik.World()
    world.add_mesh("rock", mesh, [0.4, -0.5, 0.0])
    kw = dict(workers=1, progress=False, checkpoint=tmp_path / "ck", world=world)
    first = pinik.solve_many(arm, TARGETS, **kw)
    assert all(r.reached for r in first)
    again = pinik.solve_many(arm, TARGETS, **kw)
    assert again.resumed == len(TARGETS)
    _tetrahedron(mesh, 0.3)  # the same path, a larger rock
    with pytest.raises(pinik.CheckpointMismatchError, match="world"):
        pinik.solve_many(arm, TARGETS, **kw)
