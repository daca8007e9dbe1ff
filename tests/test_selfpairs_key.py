"""The self-collision pairs' cache key changes with every input the pairs depend on.

:func:`pinik.collision.selfpairs.computed_pairs` and :func:`~pinik.collision.selfpairs.self_pairs`
keep their answers on disk under :func:`~pinik.collision.selfpairs.cache_path`, a hash of the
model and its collision geometry. A key that misses an input hands a changed robot the pairs
of the robot it was before. Each test here changes one input of a small arm in its URDF (a
joint limit, a joint axis, a shape's size, a mesh's scale), or the sample count or the SRDF's
text, and checks that the key changes; an unchanged model keeps its key. The arm's axes are
not along x, y or z, so that Pinocchio's joint type does not change with the axis and only
the axis can tell the two models apart.
"""

from __future__ import annotations

import pickle

import numpy as np
import pinocchio as pin
import pytest
import trimesh

import pinik
from pinik.collision import selfpairs

# ----------------------------------------------------------------- the arm
ARM = {
    "base_box": "0.4 0.4 0.1",
    "l1_radius": "0.03",
    "l1_length": "0.5",
    "l3_radius": "0.03",
    "finger_box": "0.01 0.01 0.04",
    "mesh": "cube.stl",
    "mesh_scale": "1 1 1",
    "j1_axis": "0 0.6 0.8",
    "j1_lower": "-2.0",
    "j1_upper": "2.0",
    "slide_axis": "0.6 0 -0.8",
    "slide_lower": "-0.1",
    "slide_upper": "0.3",
    "j3_axis": "0.8 0.6 0",
    "j3_lower": "-1.0",
    "j3_upper": "1.0",
    "jm_axis": "0 0.8 0.6",
}
"""The arm's inputs; a test changes one of them."""

URDF = """<robot name="key_arm">
  <link name="base"><collision><origin xyz="0 0 -0.05"/>
    <geometry><box size="{base_box}"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.25"/>
    <geometry><cylinder radius="{l1_radius}" length="{l1_length}"/></geometry></collision></link>
  <link name="l2"><collision>
    <geometry><mesh filename="{folder}/{mesh}" scale="{mesh_scale}"/></geometry></collision></link>
  <link name="l3"><collision><origin xyz="0 0 0.05"/>
    <geometry><sphere radius="{l3_radius}"/></geometry></collision></link>
  <link name="finger"><collision><origin xyz="0 0 0.02"/>
    <geometry><box size="{finger_box}"/></geometry></collision></link>
  <link name="finger_tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="{j1_axis}"/><limit lower="{j1_lower}" upper="{j1_upper}" effort="1" velocity="1"/>
  </joint>
  <joint name="slide" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.5"/><axis xyz="{slide_axis}"/>
    <limit lower="{slide_lower}" upper="{slide_upper}" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 0.06"/><axis xyz="{j3_axis}"/>
    <limit lower="{j3_lower}" upper="{j3_upper}" effort="1" velocity="1"/></joint>
  <joint name="jm" type="revolute"><parent link="l3"/><child link="finger"/>
    <origin xyz="0 0 0.1"/><axis xyz="{jm_axis}"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="j3" multiplier="0.5" offset="0.1"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="finger"/><child link="finger_tip"/>
    <origin xyz="0 0 0.04"/></joint>
</robot>
"""

SRDF = """<robot name="key_arm">
{disabled}
</robot>
"""


def _disable(*pairs: tuple[str, str]) -> str:
    return SRDF.format(
        disabled="\n".join(
            f'  <disable_collisions link1="{a}" link2="{b}" reason="Adjacent"/>' for a, b in pairs
        )
    )


@pytest.fixture()
def folder(tmp_path, monkeypatch):
    """A folder with the arm's meshes (a cube and a wider box), and the cache kept in it."""
    monkeypatch.setenv("PINIK_CACHE_DIR", str(tmp_path / "cache"))
    trimesh.creation.box(extents=(0.05, 0.05, 0.12)).export(tmp_path / "cube.stl")
    trimesh.creation.box(extents=(0.06, 0.05, 0.12)).export(tmp_path / "wider.stl")
    return tmp_path


def _arm(folder, **change: str) -> pinik.Robot:
    """The arm with the inputs in ``change`` changed, loaded from a file (its geometry too)."""
    unknown = set(change) - set(ARM)
    assert not unknown, unknown
    path = folder / f"arm_{len(list(folder.glob('arm_*.urdf')))}.urdf"
    path.write_text(URDF.format(folder=folder, **{**ARM, **change}))
    return pinik.load_robot(path, tip="finger_tip")


def _key(robot: pinik.Robot, **options) -> str:
    return selfpairs.cache_path(robot.model, robot.geometry("collision"), **options).name


def _joint(robot: pinik.Robot, name: str):
    return robot.model.joints[robot.model.getJointId(name)]


# ------------------------------------------------------------------ tests
def test_the_arm_is_what_the_tests_assume(folder):
    robot = _arm(folder)
    assert robot.joint_names == ("j1", "slide", "j3")
    assert [m.follower for m in robot.mimic] == ["jm"]  # a mimic joint on the chain
    kinds = {n: _joint(robot, n).shortname() for n in ("j1", "slide", "j3")}
    assert kinds == {
        "j1": "JointModelRevoluteUnaligned",
        "slide": "JointModelPrismaticUnaligned",
        "j3": "JointModelRevoluteUnaligned",
    }
    geometry = robot.geometry("collision")
    shapes = [type(o.geometry).__name__ for o in geometry.geometryObjects]
    assert shapes == ["Box", "Cylinder", "BVHModelOBBRSS", "Sphere", "Box"]


def test_an_unchanged_model_keeps_its_key(folder):
    robot = _arm(folder)
    again = _arm(folder)  # another file, the same arm
    assert _key(again) == _key(robot)
    assert _key(pickle.loads(pickle.dumps(robot))) == _key(robot)  # as a worker process has it
    assert _key(robot, srdf_text=_disable(("l1", "l3"))) == _key(
        again, srdf_text=_disable(("l1", "l3"))
    )


@pytest.mark.parametrize("joint", ["j1", "slide", "j3"])
@pytest.mark.parametrize("side", ["lower", "upper"])
def test_the_key_follows_every_joint_limit(folder, joint, side):
    before = _arm(folder)
    nudged = f"{float(ARM[f'{joint}_{side}']) + 0.01:g}"
    after = _arm(folder, **{f"{joint}_{side}": nudged})
    k = _joint(after, joint).idx_q
    limits = {"lower": after.model.lowerPositionLimit, "upper": after.model.upperPositionLimit}
    assert limits[side][k] == pytest.approx(float(nudged))
    assert _key(after) != _key(before)


@pytest.mark.parametrize("joint", ["j1", "slide", "j3", "jm"])
def test_the_key_follows_every_axis(folder, joint):
    before = _arm(folder)
    x, y, z = (float(v) for v in ARM[f"{joint}_axis"].split())
    after = _arm(folder, **{f"{joint}_axis": f"{y} {z} {x}"})  # another axis, the same kind
    assert _joint(after, joint).shortname() == _joint(before, joint).shortname()
    j = after.model.getJointId(joint)
    placements = [r.model.jointPlacements[j].homogeneous for r in (before, after)]
    assert np.array_equal(*placements)
    assert _key(after) != _key(before)


@pytest.mark.parametrize(
    "change",
    [
        {"base_box": "0.4 0.41 0.1"},
        {"l1_radius": "0.031"},
        {"l1_length": "0.51"},
        {"l3_radius": "0.031"},
        {"finger_box": "0.01 0.01 0.041"},
        {"mesh": "wider.stl"},
    ],
    ids=lambda change: next(iter(change)),
)
def test_the_key_follows_every_shape_size(folder, change):
    before = _arm(folder)
    after = _arm(folder, **change)
    old, new = (r.geometry("collision").geometryObjects for r in (before, after))
    placements = [[o.placement.homogeneous for o in objects] for objects in (old, new)]
    assert np.array_equal(*placements)  # only a size changed
    assert _key(after) != _key(before)


def test_the_key_follows_a_mesh_scale(folder):
    before = _arm(folder)
    after = _arm(folder, mesh_scale="1 1 1.5")
    mesh = [r.geometry("collision").geometryObjects[2] for r in (before, after)]
    # Pinocchio scales the mesh's vertices as it loads them: the collisions see the scale
    vertices = [np.asarray(m.geometry.vertices()) for m in mesh]
    assert np.allclose(vertices[1], vertices[0] * [1.0, 1.0, 1.5])
    assert _key(after) != _key(before)


def test_the_key_follows_the_sampling(folder):
    robot = _arm(folder)
    key = _key(robot, samples=200, seed=0, always=0.95)
    assert _key(robot, samples=201, seed=0, always=0.95) != key
    assert _key(robot, samples=200, seed=1, always=0.95) != key
    assert _key(robot, samples=200, seed=0, always=0.9) != key
    # the pairs are filed under the key of the samples they were computed with
    model, geometry = robot.model, robot.geometry("collision")
    cache = folder / "cache" / "selfpairs"
    for samples in (40, 41):
        selfpairs.computed_pairs(model, geometry, samples=samples)
        assert (cache / _key(robot, samples=samples)).is_file()
    srdf = folder / "arm.srdf"
    srdf.write_text(_disable(("base", "l1")))
    for samples in (40, 41):
        selfpairs.self_pairs(model, geometry, srdf, samples=samples)
        assert (cache / _key(robot, samples=samples, srdf_text=srdf.read_text())).is_file()
    assert len(list(cache.glob("*.json"))) == 4


def test_the_key_follows_the_srdf_text(folder):
    robot = _arm(folder)
    one, two = _disable(("base", "l1")), _disable(("base", "l1"), ("l1", "l3"))
    keys = {_key(robot), _key(robot, srdf_text=one), _key(robot, srdf_text=two)}
    assert len(keys) == 3
    # the same SRDF file rewritten: a robot loaded after the edit gets the new file's pairs
    srdf = folder / "arm.srdf"
    srdf.write_text(one)
    first = pinik.load_robot(robot.urdf_path, tip="finger_tip", srdf=srdf)
    assert first.self_collision_pairs() == selfpairs.self_pairs(
        first.model, first.geometry("collision"), srdf, cache=False
    )
    srdf.write_text(two)
    second = pinik.load_robot(robot.urdf_path, tip="finger_tip", srdf=srdf)
    pairs = second.self_collision_pairs()
    fresh = selfpairs.self_pairs(second.model, second.geometry("collision"), srdf, cache=False)
    assert pairs == fresh
    assert pairs != first.self_collision_pairs()  # the edit changed the answer


def test_the_key_reads_every_geometry_placement_and_joint_placement(folder):
    robot = _arm(folder)
    model, geometry = robot.model, robot.geometry("collision")
    key = _key(robot)
    for k in range(len(geometry.geometryObjects)):
        moved = geometry.copy()
        moved.geometryObjects[k].placement = pin.SE3(np.eye(3), np.array([0.0, 0.001, 0.0]))
        assert selfpairs.cache_path(model, moved).name != key
    for j in range(1, model.njoints):
        other = pin.Model(model)
        other.jointPlacements[j] = other.jointPlacements[j] * pin.SE3(
            np.eye(3), np.array([0.001, 0.0, 0.0])
        )
        assert selfpairs.cache_path(other, geometry).name != key
