"""Helpers shared by the tests (importable as ``helpers``)."""

from __future__ import annotations

import functools

import coal
import numpy as np
import pinocchio as pin
import yourdfpy

import pinik
from pinik.model import urdfgen


@functools.cache
def robot(name: str, tip: str | None = None) -> pinik.Robot:
    return pinik.load_robot(name, tip=tip)


def prismatic_urdf() -> str:
    """A 4-DoF arm with a prismatic joint (R P R R), written with yourdfpy."""
    links = [
        yourdfpy.Link(name=n, inertial=urdfgen.inertial())
        for n in ("base", "l1", "l2", "l3", "l4", "tool")
    ]
    joints = [
        yourdfpy.Joint(
            name="j1",
            type="revolute",
            parent="base",
            child="l1",
            origin=urdfgen.placement((0, 0, 0.1)),
            axis=np.array([0, 0, 1.0]),
            limit=yourdfpy.Limit(effort=1, velocity=1, lower=-2.5, upper=2.5),
        ),
        yourdfpy.Joint(
            name="slide",
            type="prismatic",
            parent="l1",
            child="l2",
            origin=urdfgen.placement((0, 0, 0.2)),
            axis=np.array([0, 0, 1.0]),
            limit=yourdfpy.Limit(effort=1, velocity=1, lower=0.0, upper=0.4),
        ),
        yourdfpy.Joint(
            name="j3",
            type="revolute",
            parent="l2",
            child="l3",
            origin=urdfgen.placement((0.3, 0, 0)),
            axis=np.array([0, 1.0, 0]),
            limit=yourdfpy.Limit(effort=1, velocity=1, lower=-2.0, upper=2.0),
        ),
        yourdfpy.Joint(
            name="j4",
            type="continuous",
            parent="l3",
            child="l4",
            origin=urdfgen.placement((0.25, 0, 0)),
            axis=np.array([1.0, 0, 0]),
        ),
        yourdfpy.Joint(
            name="tool_joint",
            type="fixed",
            parent="l4",
            child="tool",
            origin=urdfgen.placement((0.1, 0, 0.05)),
        ),
    ]
    return urdfgen.to_xml(yourdfpy.Robot(name="rprr", links=links, joints=joints))


def interrupted_run(code: str, folder, chunks: int = 1, timeout: float = 30.0):
    """Run ``code`` (given ``folder`` as argv[1]) in its own process group, press Ctrl-C on it.

    The script prints "ready" before its batch; the whole group gets SIGINT, as
    from a terminal, once ``chunks`` checkpoint files are in ``folder`` (workers
    start slowly on a busy machine). Returns the return code, stdout and stderr.
    """
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    env = {**os.environ, "PYTHONPATH": str(Path(pinik.__file__).resolve().parents[1])}
    folder = Path(folder)
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(folder)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        start_new_session=True,  # its own process group, as a terminal gives a command
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
        waited = time.perf_counter()
        while len(list(folder.glob("chunk_*.npz"))) < chunks and time.perf_counter() - waited < 120:
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C does: the whole group gets it
        out, err = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    return proc.returncode, out, err


PLANAR_L1, PLANAR_L2 = 0.5, 0.3
"""Link lengths of :func:`planar_urdf`'s arm [m]: it reaches the annulus 0.2 m ≤ r ≤ 0.8 m."""


def planar_urdf(kind: str = "revolute", elbow=(-np.pi, np.pi), capsules: bool = False) -> str:
    """A planar 2R arm: joints about z, links PLANAR_L1 and PLANAR_L2 along x, a tip frame.

    Args:
        kind: "revolute" (the shoulder limited to ±π, the elbow to ``elbow``) or "continuous".
        elbow: the elbow's range [rad].
        capsules: give the two links capsule collision shapes (radius 2 cm).
    """
    l1, l2 = PLANAR_L1, PLANAR_L2
    links = [yourdfpy.Link(name=n, inertial=urdfgen.inertial()) for n in ("base", "a", "b", "tip")]
    if capsules:
        links[1].collisions.extend(urdfgen.capsule_between((0, 0, 0), (l1, 0, 0), 0.02)[1])
        links[2].collisions.extend(urdfgen.capsule_between((0, 0, 0), (l2, 0, 0), 0.02)[1])

    def joint(name, parent, child, x, lower, upper):
        limit = yourdfpy.Limit(effort=1, velocity=1, lower=lower, upper=upper)
        return yourdfpy.Joint(
            name=name,
            type=kind,
            parent=parent,
            child=child,
            origin=urdfgen.placement((x, 0, 0)),
            axis=np.array([0, 0, 1.0]),
            limit=limit if kind == "revolute" else None,
        )

    joints = [
        joint("shoulder", "base", "a", 0.0, -np.pi, np.pi),
        joint("elbow", "a", "b", l1, *elbow),
        yourdfpy.Joint(
            name="tip_joint",
            type="fixed",
            parent="b",
            child="tip",
            origin=urdfgen.placement((l2, 0, 0)),
        ),
    ]
    return urdfgen.to_xml(yourdfpy.Robot(name="planar", links=links, joints=joints))


class CoalBoxes:
    """Signed distances of a robot's moving collision shapes to boxes, by coal directly."""

    def __init__(self, robot: pinik.Robot, boxes) -> None:
        self.robot = robot
        self.geom = robot.geometry("collision")
        self.gdata = self.geom.createData()
        self.data = robot.model.createData()
        base = robot.base_placement  # the world's frame is the robot's base frame
        self.boxes = [(coal.Box(*size), base * M) for _, size, M in boxes]

    def distances(self, q: np.ndarray) -> np.ndarray:
        """(moving shapes, boxes) signed distances [m] at q."""
        pin.updateGeometryPlacements(self.robot.model, self.data, self.geom, self.gdata, q)
        out = []
        for i, g in enumerate(self.geom.geometryObjects):
            if g.parentJoint == 0:
                continue
            Mg = self.gdata.oMg[i]
            row = []
            for box, Mb in self.boxes:
                request, result = coal.DistanceRequest(), coal.DistanceResult()
                request.enable_signed_distance = True
                coal.distance(
                    g.geometry,
                    coal.Transform3s(Mg.rotation, Mg.translation),
                    box,
                    coal.Transform3s(Mb.rotation, Mb.translation),
                    request,
                    result,
                )
                row.append(result.min_distance)
            out.append(row)
        return np.array(out)

    def collide(self, q: np.ndarray) -> bool:
        """Does any moving shape touch a box at q (coal.collide)?"""
        pin.updateGeometryPlacements(self.robot.model, self.data, self.geom, self.gdata, q)
        for i, g in enumerate(self.geom.geometryObjects):
            if g.parentJoint == 0:
                continue
            Mg = self.gdata.oMg[i]
            for box, Mb in self.boxes:
                result = coal.CollisionResult()
                coal.collide(
                    g.geometry,
                    coal.Transform3s(Mg.rotation, Mg.translation),
                    box,
                    coal.Transform3s(Mb.rotation, Mb.translation),
                    coal.CollisionRequest(),
                    result,
                )
                if result.isCollision():
                    return True
        return False


def frame_in_base(robot: pinik.Robot, q: np.ndarray, frame: str) -> pin.SE3:
    """A frame's placement in the robot's base frame, straight from Pinocchio."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    fid = robot.model.getFrameId(frame, pin.FrameType.BODY)
    if fid >= len(robot.model.frames):
        fid = robot.model.getFrameId(frame)
    return robot.base_placement.inverse() * data.oMf[fid]


def carried_box_path(robot: pinik.Robot, theta: np.ndarray, points: int):
    """A box held by a two-tip robot's tips at ``theta`` turns 0.2 rad and rises 0.1 m.

    Returns:
        The path (per point, each tip's goal) and the two grips (each tip in the box).
    """
    left, right = robot.tips
    q = robot.q_from_theta(theta)
    Ml, Mr = frame_in_base(robot, q, left), frame_in_base(robot, q, right)
    box = pin.SE3(np.eye(3), 0.5 * (Ml.translation + Mr.translation))
    grip_l, grip_r = box.inverse() * Ml, box.inverse() * Mr
    path = []
    for s in np.linspace(0, 1, points):
        B = pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.2 * s), box.translation + [0, 0, 0.1 * s])
        path.append({left: B * grip_l, right: B * grip_r})
    return path, grip_l, grip_r
