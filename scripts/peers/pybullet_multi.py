"""pybullet's ``calculateInverseKinematics2`` (several end effectors), a peer for bench_multi.

``calculateInverseKinematics2`` takes one target *position* per end effector (it has
no orientation argument), so it is compared on position targets: both tips of a
tree at once. The URDF is loaded with ``useFixedBase`` in a DIRECT client; the
joints pybullet moves are mapped to the Pinocchio model's joints by name (the other
movable joints, such as Baxter's head and fingers, stay at 0, where they are in the
Pinocchio model's locked reference).

One attempt starts from ``start`` and repeats calls (each ``maxNumIterations`` 100,
``residualThreshold`` 1e-7, ``currentPositions`` the previous answer) until every
tip is within the tolerance by Pinocchio's FK, or ``max_calls`` calls, or ``budget``
seconds. Two modes: ``"dls"`` (pybullet's default damped least squares, no limit
arguments: its answers may leave the joint limits) and ``"nullspace"`` (the lower
and upper limits, ranges and rest poses passed, which selects pybullet's null-space
IK, the way it keeps joints inside limits).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import time
from collections.abc import Iterator, Mapping

import numpy as np
import pinocchio as pin


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Send the C library's stdout (pybullet's URDF warnings) to /dev/null meanwhile."""
    sys.stdout.flush()
    saved = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        yield
    finally:
        ctypes.CDLL(None).fflush(None)  # what C buffered goes to /dev/null too
        os.dup2(saved, 1)
        os.close(null)
        os.close(saved)


with quiet():  # pybullet prints its build banner on import
    import pybullet as pb


class PybulletMulti:
    """Solve several tip positions at once with ``calculateInverseKinematics2``."""

    def __init__(
        self,
        urdf: str,
        model: pin.Model,
        joint_names: list[str],
        frames: list[str],
        start: np.ndarray,
        *,
        mode: str = "dls",
        tolerance: float = 1e-5,
        max_calls: int = 100,
        budget: float = 0.5,
    ) -> None:
        with quiet():
            self.client = pb.connect(pb.DIRECT)
            self.body = pb.loadURDF(urdf, useFixedBase=True, physicsClientId=self.client)
        self.model = model
        self.data = model.createData()
        self.frames = list(frames)
        self.ids = [model.getFrameId(f) for f in self.frames]
        movable, links = [], {}
        for j in range(pb.getNumJoints(self.body, physicsClientId=self.client)):
            info = pb.getJointInfo(self.body, j, physicsClientId=self.client)
            links[info[12].decode()] = j
            if info[2] != pb.JOINT_FIXED:
                movable.append((j, info[1].decode(), info[8], info[9]))
        self.joints = [m[0] for m in movable]
        names = [m[1] for m in movable]
        self.index = np.array([names.index(n) for n in joint_names])
        self.links = [links[f] for f in self.frames]
        self.start = np.zeros(len(movable))
        self.start[self.index] = start
        self.mode = mode
        self.limit_args = {}
        if mode == "nullspace":
            lower = [m[2] for m in movable]
            upper = [m[3] for m in movable]
            self.limit_args = {
                "lowerLimits": lower,
                "upperLimits": upper,
                "jointRanges": [u - lo for lo, u in zip(lower, upper)],
                "restPoses": list(self.start),
            }
        elif mode != "dls":
            raise ValueError(f"unknown mode {mode!r}")
        self.tolerance = tolerance
        self.max_calls = max_calls
        self.budget = budget

    def close(self) -> None:
        """Disconnect the pybullet client."""
        pb.disconnect(self.client)

    def error(self, q: np.ndarray, targets: Mapping[str, np.ndarray]) -> float:
        """The largest tip position error [m]."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return max(
            float(np.linalg.norm(self.data.oMf[fid].translation - targets[f]))
            for f, fid in zip(self.frames, self.ids)
        )

    def solve(self, targets: Mapping[str, np.ndarray]) -> tuple[np.ndarray | None, np.ndarray]:
        """(answer within the tolerance or None, the last configuration) for tip positions."""
        start = time.perf_counter()
        for j, v in zip(self.joints, self.start):
            pb.resetJointState(self.body, j, v, physicsClientId=self.client)
        current = list(self.start)
        positions = [list(map(float, targets[f])) for f in self.frames]
        q = self.start[self.index]
        for _ in range(self.max_calls):
            current = list(
                pb.calculateInverseKinematics2(
                    self.body,
                    self.links,
                    positions,
                    currentPositions=current,
                    maxNumIterations=100,
                    residualThreshold=1e-7,
                    physicsClientId=self.client,
                    **self.limit_args,
                )
            )
            q = np.array(current)[self.index]
            if self.error(q, targets) <= self.tolerance:
                return q, q
            if time.perf_counter() - start > self.budget:
                break
        return None, q
