"""pink's differential IK with one FrameTask per tip, as a peer for scripts/bench_multi.py.

Runs in the benchmark's own environment (pin-pink and daqp next to pinik) on the same
Pinocchio model pinik solves (``robot.model``, the joints that move no tip locked).
Every tip gets a ``FrameTask`` with position and orientation cost 1; from the start
configuration (the benchmark passes the neutral one), ``pink.solve_ik`` with the
daqp QP solver gives a velocity, ``Configuration.integrate_inplace`` applies it over
``dt``, until every tip is within the tolerance (position [m] and rotation angle
[rad], by Pinocchio's FK), or ``max_iters`` steps, or ``budget`` seconds.

Limits: by default pink's ``ConfigurationLimit`` only (the URDF position limits,
gain 0.5), so every iterate stays inside the joint box. pink's own default set
(``default_limits=True``) also holds a ``VelocityLimit``, a controller's limit that
caps each step at ``dt`` times the URDF velocity; an IK answer has no velocity, so
the benchmark's main variant leaves it out and reports the default set separately.
A QP with no solution (``NoSolutionFound``) ends the attempt as a failure, counted
in ``qp_failures``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping

import numpy as np
import pink
import pinocchio as pin
from pink.exceptions import PinkError
from pink.limits import ConfigurationLimit
from pink.tasks import FrameTask


class PinkMulti:
    """Solve several frame poses at once with pink, started from ``start``."""

    def __init__(
        self,
        model: pin.Model,
        frames: list[str],
        start: np.ndarray,
        *,
        dt: float = 1.0,
        lm_damping: float = 1e-3,
        tolerance: float = 1e-5,
        max_iters: int = 2000,
        budget: float = 0.5,
        default_limits: bool = False,
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.frames = list(frames)
        self.ids = [model.getFrameId(f) for f in self.frames]
        self.start = np.array(start, dtype=float)
        self.dt = dt
        self.lm_damping = lm_damping
        self.tolerance = tolerance
        self.max_iters = max_iters
        self.budget = budget
        self.limits = None if default_limits else [ConfigurationLimit(model, config_limit_gain=0.5)]
        self.qp_failures = 0

    def error(self, q: np.ndarray, targets: Mapping[str, pin.SE3]) -> float:
        """The largest position [m] or rotation [rad] error over the tips."""
        pin.framesForwardKinematics(self.model, self.data, q)
        worst = 0.0
        for frame, fid in zip(self.frames, self.ids):
            F, M = self.data.oMf[fid], targets[frame]
            worst = max(
                worst,
                float(np.linalg.norm(F.translation - M.translation)),
                float(np.linalg.norm(pin.log3(F.rotation.T @ M.rotation))),
            )
        return worst

    def solve(self, targets: Mapping[str, pin.SE3]) -> tuple[np.ndarray | None, int]:
        """The configuration that meets every target (None if none found) and the steps taken."""
        start = time.perf_counter()
        configuration = pink.Configuration(self.model, self.data, self.start)
        tasks = []
        for frame in self.frames:
            task = FrameTask(
                frame, position_cost=1.0, orientation_cost=1.0, lm_damping=self.lm_damping
            )
            task.set_target(targets[frame])
            tasks.append(task)
        for k in range(1, self.max_iters + 1):
            try:
                v = pink.solve_ik(configuration, tasks, self.dt, solver="daqp", limits=self.limits)
            except PinkError:
                self.qp_failures += 1
                return None, k
            configuration.integrate_inplace(v, self.dt)
            if self.error(configuration.q, targets) <= self.tolerance:
                return np.array(configuration.q), k
            if time.perf_counter() - start > self.budget:
                break
        return None, k
