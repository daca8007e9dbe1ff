"""The chain's joints as the search sees them: one :class:`JointRecord` per moving joint.

Each joint of a reduced Pinocchio model with a degree of freedom becomes one
record: its kind, where its entries sit in ``q`` and ``v``, and per degree of
freedom a name, a search range and whether the range is a full turn.
:class:`pinik.model.robot.Robot` derives its joint box and the index maps
between search coordinates ``theta`` and Pinocchio's ``q`` from the records.

The search ranges:

* a revolute joint: its URDF limits; without finite limits, or with a range of ten
  turns or more, one turn [-π, π]; a range of a full turn or more is periodic;
* a continuous joint (``q = (cos, sin)``): one periodic turn [-π, π];
* a prismatic joint: its URDF limits [m], which must be finite;
* a planar joint (a mobile base, ``q = (x, y, cos, sin)``): x and y [m] in the
  limits its model was given (``load_robot(..., base_box=)``), the yaw a periodic turn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pinik.core.errors import JointLimitError, UnsupportedJointError
from pinik.model.chain import joint_motion

TWO_PI = 2.0 * np.pi

REVOLUTE, CONTINUOUS, PRISMATIC, PLANAR = "revolute", "continuous", "prismatic", "planar"
"""The kinds of joint the search handles (:attr:`JointRecord.kind`)."""


@dataclass(frozen=True)
class JointRecord:
    """One joint of the chain with its degrees of freedom, in the order of ``theta``.

    Attributes:
        name: the joint's name in the model.
        index: its index in the model (``model.joints[index]``).
        kind: ``"revolute"``, ``"continuous"``, ``"prismatic"`` or ``"planar"``.
        idx_q: its first entry in a configuration ``q``.
        idx_v: its first entry in ``theta`` (the tangent coordinates, ``v``).
        coordinates: the names of its degrees of freedom (the joint's name; a
            planar joint's ``<name>_x``, ``<name>_y``, ``<name>_yaw``).
        lower, upper: the search range of each degree of freedom [rad or m].
        periodic: per degree of freedom, True when its range is a full turn or more.
    """

    name: str
    index: int
    kind: str
    idx_q: int
    idx_v: int
    coordinates: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    periodic: tuple[bool, ...]

    @property
    def prismatic(self) -> tuple[bool, ...]:
        """Per degree of freedom, True for a length [m] (a slide)."""
        if self.kind == PLANAR:
            return (True, True, False)
        return (self.kind == PRISMATIC,)

    @property
    def continuous(self) -> tuple[bool, ...]:
        """Per degree of freedom, True for an angle held in ``q`` as (cos, sin)."""
        if self.kind == PLANAR:
            return (False, False, True)
        return (self.kind == CONTINUOUS,)

    @property
    def plain(self) -> tuple[tuple[int, int], ...]:
        """``(q index, theta index)`` of each degree of freedom held in ``q`` as itself."""
        if self.kind == PLANAR:
            return ((self.idx_q, self.idx_v), (self.idx_q + 1, self.idx_v + 1))
        if self.kind == CONTINUOUS:
            return ()
        return ((self.idx_q, self.idx_v),)

    @property
    def turns(self) -> tuple[tuple[int, int, int], ...]:
        """``(cos q index, sin q index, theta index)`` of each angle held as (cos, sin)."""
        if self.kind == PLANAR:
            return ((self.idx_q + 2, self.idx_q + 3, self.idx_v + 2),)
        if self.kind == CONTINUOUS:
            return ((self.idx_q, self.idx_q + 1, self.idx_v),)
        return ()


def joint_range(name: str, lo: float, hi: float, prismatic: bool) -> tuple[float, float]:
    """The search range of a revolute or prismatic joint from its URDF limits.

    Args:
        name: the joint's name (for the error message).
        lo: its lower limit [rad or m].
        hi: its upper limit [rad or m].
        prismatic: True for a prismatic joint.

    Raises:
        JointLimitError: the lower limit is above the upper, or a prismatic joint
            has no finite limits.
    """
    kind = "prismatic joint" if prismatic else "joint"
    finite = math.isfinite(lo) and math.isfinite(hi)
    if finite and hi < lo:
        raise JointLimitError(
            f"{kind} {name!r} has its lower limit {lo:g} above its upper limit {hi:g}"
        )
    if prismatic:
        if not finite:
            raise JointLimitError(f"prismatic joint {name!r} needs finite limits in the URDF")
        return lo, hi
    if not finite or hi - lo >= TWO_PI * 10:
        return -np.pi, np.pi
    return lo, hi


def joint_records(model: pin.Model) -> tuple[JointRecord, ...]:
    """One record per joint of ``model`` that has a degree of freedom, in model order.

    Mimic joints (no degree of freedom of their own) have none. The axes come
    from Pinocchio's motion subspace at the neutral configuration.

    Args:
        model: the reduced Pinocchio model.

    Raises:
        UnsupportedJointError: a joint that is not revolute, continuous,
            prismatic or planar, or has no usable axis.
        JointLimitError: a joint without a usable range (see :func:`joint_range`;
            a planar joint needs finite x and y limits).
    """
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    limits = (model.lowerPositionLimit, model.upperPositionLimit)  # each read is a copy
    records = []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.nv == 0:
            continue
        if jm.shortname() == "JointModelPlanar":
            records.append(_planar_record(model.names[j], j, jm, limits))
        else:
            records.append(_axis_record(model.names[j], j, jm, joint_motion(data, j), limits))
    return tuple(records)


Limits = tuple[np.ndarray, np.ndarray]
"""A model's lower and upper position limits, one entry per entry of ``q``."""


def _planar_record(name: str, j: int, jm: pin.JointModel, limits: Limits) -> JointRecord:
    """A mobile base ``jm`` (joint ``j``): x and y [m] in the parent's plane, then the yaw [rad]."""
    lower, upper = [], []
    for axis in range(2):
        lo = float(limits[0][jm.idx_q + axis])
        hi = float(limits[1][jm.idx_q + axis])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise JointLimitError(
                f"planar joint {name!r} has no box for its x and y; give "
                "load_robot(..., base_box=((x_min, y_min), (x_max, y_max))) [m]"
            )
        lower.append(lo)
        upper.append(hi)
    return JointRecord(
        name,
        j,
        PLANAR,
        int(jm.idx_q),
        int(jm.idx_v),
        (f"{name}_x", f"{name}_y", f"{name}_yaw"),
        (lower[0], lower[1], -np.pi),
        (upper[0], upper[1], np.pi),
        (False, False, True),
    )


def _axis_record(
    name: str, j: int, jm: pin.JointModel, motion: np.ndarray, limits: Limits
) -> JointRecord:
    """Joint ``j`` (``jm``), one degree of freedom along or about an axis (subspace ``motion``)."""
    kind = jm.shortname()
    if jm.nv != 1 or motion.shape != (6, 1):
        raise UnsupportedJointError(
            f"joint {name!r} is a {kind}; pinik searches revolute, "
            "continuous, prismatic and planar joints only"
        )
    linear, angular = math.hypot(*motion[:3, 0]), math.hypot(*motion[3:, 0])  # norms
    lo = float(limits[0][jm.idx_q])
    hi = float(limits[1][jm.idx_q])
    if jm.nq == 2:  # continuous: q = (cos, sin)
        what, lo, hi, periodic = CONTINUOUS, -np.pi, np.pi, True
    elif angular > 0.5 or linear > 0.5:
        prismatic = angular <= 0.5
        lo, hi = joint_range(name, lo, hi, prismatic)
        what = PRISMATIC if prismatic else REVOLUTE
        periodic = not prismatic and hi - lo >= TWO_PI - 1e-9
    else:
        raise UnsupportedJointError(f"joint {name!r} ({kind}) has no usable axis")
    return JointRecord(
        name, j, what, int(jm.idx_q), int(jm.idx_v), (name,), (lo,), (hi,), (periodic,)
    )
