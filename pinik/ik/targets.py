"""Targets for the tip frame, their residuals and Jacobians, and the paper's objectives.

A target knows two things (the same small contract as a task in pink): its
residual ``e(q)`` and the residual's Jacobian ``∂e/∂θ``. Both are computed here
from Pinocchio and serve as the reference that the compiled kernels in
:mod:`pinik.model.chain` are tested against.

* :meth:`Target.position`: ``e = p − p_d`` (3 rows).
* :meth:`Target.pose`: ``e = [p − p_d; w·log(R R_dᵀ)]`` (6 rows).
* :meth:`Target.upright`: ``e = [p − p_d; w·(R b − a)]`` (6 rows): the body axis
  ``b`` of the tip stays parallel to the world axis ``a``; rotation about ``a``
  is free (a cup of coffee carried without spilling).

The paper's objectives (§III-A) are :func:`objective`: ``O_k = ‖p_r − p_d‖ + r``
for positions and ``O_o = ‖p_r − p_d‖ + α‖o_r − o_d‖ + r`` with orientations, the
orientation term being the geodesic angle by default or the distance of Z-Y-X
Euler angles (the paper's choice), and ``r`` the repulsion of Eq. 2.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import overload

import numpy as np
import pinocchio as pin

from pinik import kernels
from pinik.core.errors import InvalidPoseError, InvalidTargetError
from pinik.core.kinds import OrientationMetric, TargetKind
from pinik.kernels import layout
from pinik.kernels.jit import kernel
from pinik.model.robot import Robot


def _vector(value, name: str, size: int = 3) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidTargetError(f"{name} must be {size} numbers, got {value!r}") from None
    if arr.shape != (size,):
        raise InvalidTargetError(f"{name} must have shape ({size},), got {arr.shape}")
    if not math.isfinite(arr.sum()) and not np.all(np.isfinite(arr)):  # the sum may overflow
        raise InvalidTargetError(f"{name} contains NaN or infinite entries: {arr}")
    return arr


def _unit(value, name: str) -> np.ndarray:
    """A direction scaled to unit length; any finite non-zero vector is one (no overflow)."""
    arr = _vector(value, name)
    largest = float(np.max(np.abs(arr)))
    if largest == 0.0:
        raise InvalidTargetError(f"{name} must be a non-zero direction, got {arr}")
    arr = arr / largest  # largest entry ±1: the norm neither overflows nor underflows
    return arr / math.sqrt(float(arr @ arr))


def _rotation(value) -> np.ndarray:
    try:
        R = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidTargetError(f"rotation must be a 3x3 matrix, got {value!r}") from None
    if R.shape != (3, 3):
        raise InvalidTargetError(f"rotation must have shape (3, 3), got {R.shape}")
    ortho, det = _orthonormality(R)  # NaN propagates into both
    if not ortho <= 1e-6:
        if not np.all(np.isfinite(R)):
            raise InvalidTargetError("rotation contains NaN or infinite entries")
        raise InvalidTargetError(f"rotation is not a rotation matrix (|RᵀR − I| = {ortho:.2g})")
    if det < 0:
        raise InvalidTargetError("rotation is not a rotation matrix (det = -1: a reflection)")
    if ortho > 1e-12:  # re-orthonormalise so small input noise does not limit the accuracy
        u, _, vt = np.linalg.svd(R)
        R = u @ vt
    return R


@kernel
def _orthonormality(R):
    """Largest entry of |RᵀR − I| and the determinant of R."""
    worst = 0.0
    for i in range(3):
        for j in range(3):
            v = R[0, i] * R[0, j] + R[1, i] * R[1, j] + R[2, i] * R[2, j] - (1.0 if i == j else 0.0)
            worst = max(worst, abs(v)) if v == v else np.nan
    det = (
        R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
        - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
        + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0])
    )
    return worst, det


@kernel
def _orthonormality_rows(R):
    """:func:`_orthonormality` of each matrix of R (n, 3, 3): the same test, row by row."""
    n = R.shape[0]
    ortho = np.empty(n)
    det = np.empty(n)
    for i in range(n):
        ortho[i], det[i] = _orthonormality(R[i])
    return ortho, det


_UP = (0.0, 0.0, 1.0)


def _frame_name(value, name: str) -> str | None:
    """A frame name (a non-empty string) or None."""
    if value is None:
        return None
    if not isinstance(value, str) or not value:
        raise InvalidTargetError(f"{name} must be a frame name (a string), got {value!r:.80}")
    return value


def is_numeric(value) -> bool:
    """``value`` converts to one float array (a number, a vector, rows of a matrix, a stack)."""
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


@dataclass(frozen=True, eq=False)
class Target:
    """A goal for the tip frame, in the robot's base frame.

    Build one with :meth:`position`, :meth:`pose` or :meth:`upright`. They and the
    plain constructor ``Target(kind, position_goal, ...)`` check their inputs and
    raise :class:`~pinik.InvalidTargetError` on NaN, wrong shapes, a matrix that
    is not a rotation, a zero axis, or parts the kind does not use.

    Attributes:
        kind: what part of the tip pose the target fixes.
        position_goal: target position [m], shape (3,).
        rotation_goal: target orientation (3x3 rotation) of a pose target, else None.
        axis: world direction (unit) the body axis points along for an upright target.
        body_axis: the tip frame's axis (unit) that stays upright.
        goal: the target packed for the compiled kernels (derived).
        frame: the frame the target is for, in a target set (None: the robot's tip).
        relative_to: for a relative target (:meth:`relative`), the frame whose
            placement ``frame`` is measured in (None: the base frame).
    """

    kind: TargetKind
    position_goal: np.ndarray
    rotation_goal: np.ndarray | None = None
    axis: np.ndarray | None = None
    body_axis: np.ndarray | None = None
    goal: np.ndarray = field(init=False, repr=False)
    frame: str | None = None
    relative_to: str | None = None

    def __post_init__(self) -> None:
        # the plain constructor: check everything (the classmethods build through _checked)
        kind = self.kind
        if not isinstance(kind, TargetKind):
            try:
                kind = TargetKind[kind.upper()] if isinstance(kind, str) else TargetKind(kind)
            except (KeyError, ValueError, TypeError):
                choices = [k.name.lower() for k in TargetKind]
                raise InvalidTargetError(
                    f"kind must be a TargetKind (one of {choices}), got {kind!r}"
                ) from None
        position = _vector(self.position_goal, "position_goal")
        rotation, axis, body_axis = self.rotation_goal, self.axis, self.body_axis
        reads = {"rotation_goal": kind.rotation, "axis": kind.axes, "body_axis": kind.axes}
        given = [
            name for name, used in reads.items() if not used and getattr(self, name) is not None
        ]
        if given:
            makers = ", ".join(f"Target.{k.label}" for k in TargetKind)
            raise InvalidTargetError(
                f"a {kind.label} target has no {', '.join(given)}; use one of {makers}"
            )
        if kind.rotation:
            if rotation is None:
                raise InvalidTargetError(f"a {kind.label} target needs a rotation_goal (3x3)")
            rotation = _rotation(rotation)
        if kind.axes:
            axis = _unit(_UP if axis is None else axis, "axis")
            body_axis = _unit(_UP if body_axis is None else body_axis, "body_axis")
        self._set(kind, position, rotation, axis, body_axis)
        object.__setattr__(self, "frame", _frame_name(self.frame, "frame"))
        object.__setattr__(self, "relative_to", _frame_name(self.relative_to, "relative_to"))

    def _set(self, kind, position, rotation, axis, body_axis) -> None:
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "position_goal", position)
        object.__setattr__(self, "rotation_goal", rotation)
        object.__setattr__(self, "axis", axis)
        object.__setattr__(self, "body_axis", body_axis)
        goal = kernels.encode_goal(kind.value, position, rotation, axis, body_axis)
        object.__setattr__(self, "goal", goal)

    @classmethod
    def _checked(
        cls, kind, position, rotation=None, axis=None, body_axis=None, frame=None, relative_to=None
    ) -> Target:
        """A target from parts already checked by a classmethod (skips __post_init__'s checks)."""
        self = object.__new__(cls)
        self._set(kind, position, rotation, axis, body_axis)
        if frame is not None:
            object.__setattr__(self, "frame", _frame_name(frame, "frame"))
        if relative_to is not None:
            object.__setattr__(self, "relative_to", _frame_name(relative_to, "relative_to"))
        return self

    # ------------------------------------------------------------ constructors
    @classmethod
    def position(cls, position, *, frame: str | None = None) -> Target:
        """Reach a point with the tip; any orientation.

        Args:
            position: target position [m], shape (3,).
            frame: the frame that must reach it, in a target set (default: the tip);
                any frame the robot's joints move, e.g. an elbow.
        """
        return cls._checked(TargetKind.POSITION, _vector(position, "position"), frame=frame)

    @classmethod
    def pose(cls, position, rotation=None, *, frame: str | None = None) -> Target:
        """Reach a full pose (position and orientation).

        Args:
            position: target position [m], shape (3,); or the whole pose in any
                form :func:`as_target` takes (a ``pinocchio.SE3``, a 4x4 homogeneous
                matrix, (position, quaternion) or (position, rotation)).
            rotation: target orientation, a 3x3 rotation matrix or a unit
                quaternion (x, y, z, w) (omit it when ``position`` is a whole pose).
            frame: the frame that must reach it, in a target set (default: the tip).

        Raises:
            InvalidPoseError: a pose in no accepted form, or a malformed one.
        """
        if isinstance(position, Target) and rotation is None:
            if position.kind is not TargetKind.POSE:
                raise InvalidPoseError(
                    f"Target.pose of a {position.kind.name.lower()} target; {POSE_FORMS}"
                )
        return as_target(position, rotation, frame=frame)

    @classmethod
    def upright(
        cls, position, axis=(0.0, 0.0, 1.0), body_axis=(0.0, 0.0, 1.0), *, frame: str | None = None
    ) -> Target:
        """Reach a point keeping a body axis of the tip parallel to a world axis.

        Args:
            position: target position [m], shape (3,).
            axis: world direction the body axis must point along (default: up).
            body_axis: the tip frame's axis that must stay upright (default: its z).
            frame: the frame it is for, in a target set (default: the tip).
        """
        return cls._checked(
            TargetKind.UPRIGHT,
            _vector(position, "position"),
            axis=_unit(axis, "axis"),
            body_axis=_unit(body_axis, "body_axis"),
            frame=frame,
        )

    @classmethod
    def relative(cls, frame_a: str, frame_b: str, pose) -> Target:
        """Frame b's placement in frame a's: a hand-over, a tool held between two hands.

        Args:
            frame_a: the frame the goal is measured in (e.g. the left gripper).
            frame_b: the frame that must be there (e.g. the right gripper).
            pose: b's placement in a: a pose in any form :func:`as_target` takes (a
                pose target), or a position (3,) [m] (orientation free).

        Returns:
            A pose or position target on ``frame_b`` with ``relative_to=frame_a``;
            solve it in a target set (:func:`pinik.solve` with a list or mapping).
        """
        a, b = _frame_name(frame_a, "frame_a"), _frame_name(frame_b, "frame_b")
        if a == b:
            raise InvalidTargetError(f"a relative target needs two frames, got {a!r} twice")
        arr = np.asarray(pose, dtype=float) if is_numeric(pose) else None
        if arr is not None and arr.shape == (3,):
            return cls._checked(TargetKind.POSITION, _vector(arr, "pose"), frame=b, relative_to=a)
        return pose_target(pose_goal(pose), frame=b, relative_to=a)

    def on(self, frame: str) -> Target:
        """The same goal for another frame (a copy; a relative target keeps its reference)."""
        return Target._checked(
            self.kind,
            self.position_goal,
            self.rotation_goal,
            self.axis,
            self.body_axis,
            frame,
            self.relative_to,
        )

    @property
    def rows(self) -> int:
        """Number of residual rows."""
        return self.kind.rows

    # ------------------------------------------------- Pinocchio reference
    def residual(self, robot: Robot, q: np.ndarray, weight: float = 1.0) -> np.ndarray:
        """Residual e(q); orientation rows scaled by ``weight`` [m/rad]."""
        M = robot.fk(q)
        e_pos = M.translation - self.position_goal
        if self.kind is TargetKind.POSITION:
            return e_pos
        if self.kind is TargetKind.POSE:
            assert self.rotation_goal is not None  # a pose target always has one
            return np.concatenate([e_pos, weight * pin.log3(M.rotation @ self.rotation_goal.T)])
        return np.concatenate([e_pos, weight * (M.rotation @ self.body_axis - self.axis)])

    def jacobian(self, robot: Robot, q: np.ndarray, weight: float = 1.0) -> np.ndarray:
        """Jacobian ∂e/∂θ of :meth:`residual` (rows × dof), from Pinocchio's frame Jacobian."""
        J = robot.jacobian(q)
        if self.kind is TargetKind.POSITION:
            return J[:3]
        M = robot.fk(q)
        if self.kind is TargetKind.POSE:
            # world-frame error E = R R_dᵀ moves as exp([ω dt]) E: d log E = Jl⁻¹ ω = Jr⁻¹ᵀ ω
            assert self.rotation_goal is not None
            jl_inv = pin.Jlog3(M.rotation @ self.rotation_goal.T).T
            return np.vstack([J[:3], weight * jl_inv @ J[3:]])
        b = M.rotation @ self.body_axis
        return np.vstack([J[:3], weight * -pin.skew(b) @ J[3:]])

    def errors(self, robot: Robot, q: np.ndarray) -> tuple[float, float]:
        """Position error [m] and orientation error [rad] (geodesic angle, or tilt if upright)."""
        return self.placement_errors(robot.fk(q))

    def placement_errors(self, M: pin.SE3) -> tuple[float, float]:
        """Position and orientation errors of a tip placement ``M``."""
        d = M.translation - self.position_goal
        perr = math.sqrt(float(d @ d))
        if self.kind is TargetKind.POSITION:
            return perr, 0.0
        if self.kind is TargetKind.POSE:
            assert self.rotation_goal is not None
            w = pin.log3(M.rotation @ self.rotation_goal.T)
            return perr, math.sqrt(float(w @ w))
        c = float((M.rotation @ self.body_axis) @ self.axis)
        return perr, math.acos(min(1.0, max(-1.0, c)))

    def orientation_term(
        self, robot: Robot, q: np.ndarray, metric: OrientationMetric = OrientationMetric.GEODESIC
    ) -> float:
        """The ``‖o_r − o_d‖`` term of the paper's O_o [rad]."""
        if not self.kind.rotation or metric is OrientationMetric.GEODESIC:
            return self.errors(robot, q)[1]
        zyx = pin.rpy.matrixToRpy(robot.fk(q).rotation)[::-1]
        zyx_d = pin.rpy.matrixToRpy(self.rotation_goal)[::-1]
        d = np.mod(zyx - zyx_d + np.pi, 2 * np.pi) - np.pi
        return float(np.linalg.norm(d))


# ------------------------------------------------------------------ poses
POSE_FORMS = (
    "a pose is a pinik.Target, a pinocchio.SE3, a 4x4 homogeneous matrix [m], "
    "(position [m], quaternion x y z w) or (position [m], 3x3 rotation)"
)
"""The forms :func:`as_target` takes, as its errors name them."""

_RIGID = 1e-9
"""Largest deviation of a 4x4 matrix's last row from (0, 0, 0, 1) that is still a rigid motion."""

_GOAL_SIZE, _GOAL_POSITION, _GOAL_ROTATION = (
    layout.GOAL_SIZE,
    layout.GOAL_POSITION,
    layout.GOAL_ROTATION,
)
_GOAL_AXIS, _GOAL_BODY_AXIS, _POSE = layout.GOAL_AXIS, layout.GOAL_BODY_AXIS, layout.POSE
_GOAL_KIND = layout.GOAL_KIND


@kernel
def _pose_goal(p, R):
    """The kernel goal of the pose (p, R), |RᵀR − I|, det R, and whether p and R are finite."""
    worst, det = _orthonormality(R)
    goal = np.zeros(_GOAL_SIZE)
    goal[_GOAL_KIND] = _POSE
    finite = True
    for i in range(3):
        goal[_GOAL_POSITION + i] = p[i]
        finite = finite and math.isfinite(p[i])
        for j in range(3):
            goal[_GOAL_ROTATION + 3 * i + j] = R[i, j]
            finite = finite and math.isfinite(R[i, j])
    goal[_GOAL_AXIS + 2] = 1.0
    goal[_GOAL_BODY_AXIS + 2] = 1.0
    return goal, worst, det, finite


@kernel
def _quaternion_rotation(quat):
    """The rotation matrix of a quaternion (x, y, z, w) scaled to unit length, and its norm."""
    x, y, z, w = quat[0], quat[1], quat[2], quat[3]
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    R = np.empty((3, 3))
    if not norm > 0.0 or not math.isfinite(norm):
        R[:] = np.nan
        return R, norm
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    R[0, 0], R[0, 1], R[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    R[1, 0], R[1, 1], R[1, 2] = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    R[2, 0], R[2, 1], R[2, 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    return R, norm


def _numbers(value, what: str) -> np.ndarray:
    """``value`` as a C-ordered float array (a copy), or the pose error naming ``what``."""
    if isinstance(value, (str, bytes)):
        raise InvalidPoseError(f"{what} must be numbers, got {value!r:.60}; {POSE_FORMS}")
    try:
        return np.array(value, dtype=float, order="C")
    except (TypeError, ValueError):
        raise InvalidPoseError(f"{what} must be numbers, got {value!r:.60}; {POSE_FORMS}") from None


def rotation_part(value) -> np.ndarray:
    """A 3x3 rotation, or the matrix of a quaternion (x, y, z, w) (not yet checked as a rotation).

    Raises:
        InvalidPoseError: not numbers, neither shape, or a zero or non-finite quaternion.
    """
    arr = _numbers(value, "rotation")
    if arr.shape == (3, 3):
        return arr
    if arr.shape == (4,):
        R, norm = _quaternion_rotation(arr)
        if not math.isfinite(norm):
            raise InvalidPoseError(f"the quaternion contains NaN or infinite entries: {arr}")
        if not norm > 1e-9:
            raise InvalidPoseError(
                f"the quaternion (x, y, z, w) = {arr} has zero norm; give a unit quaternion"
            )
        return R
    raise InvalidPoseError(
        f"rotation must be a 3x3 matrix or a quaternion (x, y, z, w), got shape {arr.shape}; "
        f"{POSE_FORMS}"
    )


@kernel
def _matrix_goal(T):
    """:func:`_pose_goal` of a 4x4 matrix, and how far its last row is off 0 0 0 1."""
    bottom = abs(T[3, 0]) + abs(T[3, 1]) + abs(T[3, 2]) + abs(T[3, 3] - 1.0)
    goal, worst, det, finite = _pose_goal(T[:3, 3], T[:3, :3])
    return goal, worst, det, finite, bottom


def _matrix_goal_of(value):
    """:func:`_matrix_goal` of a 4x4 homogeneous matrix given as numbers (its last row checked)."""
    if type(value) is np.ndarray and value.dtype == np.float64 and value.flags.c_contiguous:
        arr = value  # read, not kept: the goal holds a copy of the numbers
    else:
        arr = _numbers(value, "pose")
    if arr.shape != (4, 4):
        got = f"an array of shape {arr.shape}" if arr.ndim else type(value).__name__
        hint = ""
        if arr.shape == (3,):
            hint = (
                " (a position alone: a pose needs a rotation; "
                "Target.position(p) is the target of a position)"
            )
        elif arr.shape == (7,):
            hint = " (7 numbers are ambiguous: give (position, quaternion x y z w) as a pair)"
        raise InvalidPoseError(
            f"target must be a pinik.Target or a pose, got {got}{hint}; {POSE_FORMS}"
        )
    goal, worst, det, finite, bottom = _matrix_goal(arr)
    if not bottom <= _RIGID and np.isfinite(arr[3]).all():
        raise InvalidPoseError(
            f"the 4x4 matrix is not a rigid motion: its last row is {arr[3]}, not 0 0 0 1 "
            "(was it written column by column?)"
        )
    return goal, worst, det, finite


def is_pose_pair(value) -> bool:
    """``value`` is one pose (or position) written as a list or tuple of numbers.

    (position, rotation), a nested 4x4 or three numbers, told apart from a list
    of targets (a target set), whose entries are targets, poses or mappings.
    """
    if not isinstance(value, (list, tuple)) or not value:
        return False
    first = value[0]
    if isinstance(first, (np.ndarray, numbers.Real)):
        return True
    return isinstance(first, (list, tuple)) and bool(first) and isinstance(first[0], numbers.Real)


def pose_goal(value, rotation=None) -> tuple[np.ndarray, float, float, bool]:
    """The kernel goal of a pose in any form, and what :func:`pose_target` checks of it.

    Args:
        value: a ``pinocchio.SE3``, a 4x4 homogeneous matrix, a pair (position,
            quaternion x y z w) or (position, 3x3 rotation); or the position (3,)
            when ``rotation`` is given.
        rotation: a 3x3 rotation or a quaternion (x, y, z, w), with a position.

    Returns:
        The goal (GOAL_SIZE,), |RᵀR − I|, det R, and whether every entry is finite.

    Raises:
        InvalidPoseError: no pose form (the message names the accepted ones), a
            quaternion of zero norm, or a 4x4 whose last row is not 0 0 0 1.
    """
    if rotation is None:
        if type(value) is pin.SE3:
            return _matrix_goal(value.homogeneous)[:4]
        if isinstance(value, (tuple, list)) and len(value) == 2:
            return pose_goal(value[0], value[1])
        if isinstance(value, pin.SE3):
            return _matrix_goal(value.homogeneous)[:4]
        if isinstance(value, (str, bytes, Mapping, Target)) or not is_numeric(value):
            raise InvalidPoseError(
                f"target must be a pinik.Target or a pose, got {type(value).__name__}; {POSE_FORMS}"
            )
        return _matrix_goal_of(value)
    if isinstance(value, (pin.SE3, Target)):
        raise InvalidPoseError("pass either a whole pose or a position and a rotation")
    position = _numbers(value, "position")
    if position.shape != (3,):
        raise InvalidPoseError(f"position must have shape (3,), got {position.shape}")
    return _pose_goal(position, rotation_part(rotation))


def pose_target(found, *, frame=None, relative_to=None) -> Target:
    """The pose target of :func:`pose_goal`'s answer, once its numbers are checked.

    A rotation a little off orthonormal (|RᵀR − I| ≤ 1e-6, input noise) is
    re-orthonormalised, as :meth:`Target.pose` always did. The target's
    ``position_goal`` and ``rotation_goal`` are views of its ``goal``.

    Raises:
        InvalidPoseError: NaN or infinite entries, or a matrix that is not a rotation.
    """
    goal, worst, det, finite = found
    if not (finite and worst <= 1e-12 and det > 0.0):  # the rare path: say what is wrong, or repair
        try:
            position = _vector(goal[_GOAL_POSITION:_GOAL_ROTATION], "position")
            rotation = _rotation(goal[_GOAL_ROTATION:_GOAL_AXIS].reshape(3, 3))
        except InvalidTargetError as exc:
            raise InvalidPoseError(str(exc)) from None
        goal = _pose_goal(position, rotation)[0]
    self = object.__new__(Target)
    fields = self.__dict__  # a frozen dataclass: filled as its own _set does, without checks
    fields["kind"] = TargetKind.POSE
    fields["position_goal"] = goal[_GOAL_POSITION:_GOAL_ROTATION]
    fields["rotation_goal"] = goal[_GOAL_ROTATION:_GOAL_AXIS].reshape(3, 3)
    fields["goal"] = goal
    if frame is not None:
        fields["frame"] = _frame_name(frame, "frame")
    if relative_to is not None:
        fields["relative_to"] = _frame_name(relative_to, "relative_to")
    return self


def as_target(value, rotation=None, *, frame: str | None = None) -> Target:
    """A target from a :class:`Target` (returned as it is) or a pose in any form.

    The one conversion behind every function that takes a target: a pose is a
    :class:`Target`, a ``pinocchio.SE3``, a 4x4 homogeneous matrix [m],
    ``(position, quaternion)`` with the quaternion as (x, y, z, w) (scaled to
    unit length), or ``(position, rotation)`` with a 3x3 rotation matrix; or,
    with ``rotation`` given, ``value`` is the position (3,) [m].

    Args:
        value: the target or pose.
        rotation: the orientation (3x3 or quaternion x, y, z, w) of a position ``value``.
        frame: the frame the pose is for, in a target set (a Target keeps its own
            unless it has none).

    Raises:
        InvalidPoseError: no accepted form (a position alone, 7 numbers, a
            string, ...), or a malformed one: NaN or infinite entries, a rotation
            that is not one, a quaternion of zero norm, a 4x4 whose last row is
            not 0 0 0 1.
    """
    if isinstance(value, Target) and rotation is None:
        return value if frame is None or value.frame == frame else value.on(frame)
    return pose_target(pose_goal(value, rotation), frame=frame)


def _pose(value, i: int) -> Target:
    """Pose i of a sequence (a pose target), or the error naming it."""
    try:
        target = as_target(value)
    except InvalidPoseError as exc:
        raise InvalidPoseError(f"pose {i}: {exc}") from None
    if target.kind is not TargetKind.POSE:
        raise InvalidPoseError(f"pose {i} is a {target.kind.name.lower()} target, not a pose")
    return target


def _rows(value, name: str, width: int) -> np.ndarray:
    """An (n, width) float array of finite numbers, or an error naming the first bad row."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidTargetError(f"{name} must be an array of shape (n, {width})") from None
    if arr.ndim == 1 and arr.shape[0] == width:
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != width:
        raise InvalidTargetError(f"{name} must have shape (n, {width}), got {arr.shape}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise InvalidTargetError(f"{name}[{int(np.argmax(bad))}] contains NaN or infinite entries")
    return arr


def _units(value, name: str, n: int) -> np.ndarray:
    """Unit directions (n, 3) from one direction (3,) or one per target (n, 3), as :func:`_unit`."""
    arr = _rows(value, name, 3)
    if arr.shape[0] not in (1, n):
        raise InvalidTargetError(f"{name} must have shape (3,) or ({n}, 3), got {arr.shape}")
    largest = np.abs(arr).max(axis=1)
    if (largest == 0.0).any():
        raise InvalidTargetError(f"{name}[{int(np.argmax(largest == 0.0))}] is a zero direction")
    units = np.array([_unit(row, name) for row in arr])  # the same arithmetic as one target's
    return np.repeat(units, n, axis=0) if len(units) == 1 else units


def _rotations(value, n: int) -> np.ndarray:
    """Rotation matrices (n, 3, 3) checked and re-orthonormalised as :func:`_rotation` does."""
    R = np.ascontiguousarray(value, dtype=float)
    ortho, det = _orthonormality_rows(R)
    bad = ~(ortho <= 1e-6)
    if bad.any():
        i = int(np.argmax(bad))
        if not np.all(np.isfinite(R[i])):
            raise InvalidTargetError(f"rotation {i} contains NaN or infinite entries")
        raise InvalidTargetError(
            f"rotation {i} is not a rotation matrix (|RᵀR − I| = {ortho[i]:.2g})"
        )
    if (det < 0).any():
        i = int(np.argmax(det < 0))
        raise InvalidTargetError(f"rotation {i} is not a rotation matrix (det = -1: a reflection)")
    noisy = np.flatnonzero(ortho > 1e-12)
    if noisy.size:
        R = R.copy()
        for k in noisy.tolist():
            u, _, vt = np.linalg.svd(R[k])
            R[k] = u @ vt
    return R


def _goal_rows(kind: int, positions: np.ndarray, rotations=None, axes=None, body_axes=None):
    """Kernel goals (n, GOAL_SIZE), row i equal to :func:`pinik.kernels.encode_goal` of target i."""
    n = positions.shape[0]
    goals = np.zeros((n, layout.GOAL_SIZE))
    goals[:, layout.GOAL_KIND] = kind
    goals[:, layout.GOAL_POSITION : layout.GOAL_ROTATION] = positions
    rot = np.broadcast_to(np.eye(3), (n, 3, 3)) if rotations is None else rotations
    goals[:, layout.GOAL_ROTATION : layout.GOAL_AXIS] = rot.reshape(n, 9)
    goals[:, layout.GOAL_AXIS : layout.GOAL_BODY_AXIS] = _UP if axes is None else axes
    goals[:, layout.GOAL_BODY_AXIS :] = _UP if body_axes is None else body_axes
    return goals


class Targets(Sequence):
    """Many targets as one array: what :func:`pinik.solve_many` takes without a Python object each.

    Build them with :meth:`poses`, :meth:`positions`, :meth:`upright` or
    :meth:`of` (a list of :class:`Target`). ``targets[i]`` is the :class:`Target`
    of row i (the same target :meth:`Target.pose` and friends would build, so
    ``solve(robot, targets[i])`` gives the batch's answer for it); a slice is a
    ``Targets`` again. Every constructor checks all rows at once and raises
    :class:`~pinik.InvalidTargetError` naming the first bad one.

    Attributes:
        goals: the targets packed for the compiled kernels, (n, GOAL_SIZE), read-only.
    """

    __slots__ = ("goals",)

    def __init__(self, goals: np.ndarray) -> None:
        goals = np.ascontiguousarray(goals, dtype=float)
        if goals.ndim != 2 or goals.shape[1] != layout.GOAL_SIZE:
            raise InvalidTargetError(
                f"goals must have shape (n, {layout.GOAL_SIZE}), got {goals.shape}; "
                "build targets with Targets.poses, Targets.positions or Targets.upright"
            )
        kinds = goals[:, layout.GOAL_KIND]
        if not np.isin(kinds, [k.value for k in TargetKind]).all():
            raise InvalidTargetError("goals hold an unknown target kind")
        goals.setflags(write=False)
        self.goals = goals

    @classmethod
    def poses(cls, T) -> Targets:
        """Pose targets from homogeneous matrices, or from a sequence of poses in any form.

        Args:
            T: tip poses in the base frame, shape (n, 4, 4) (or (n, 3, 4)) [m]; or
                a sequence of poses, each in a form :func:`as_target` takes
                (``pinocchio.SE3``, 4x4, (position, quaternion), (position, rotation)).

        Raises:
            InvalidPoseError: a pose in no accepted form, or a malformed one (the
                message names the first).
        """
        if not (isinstance(T, np.ndarray) or is_numeric(T)):  # SE3s, (position, rotation) pairs
            if isinstance(T, (str, bytes)):
                raise InvalidPoseError(f"T must be an array of shape (n, 4, 4); {POSE_FORMS}")
            return cls.of([_pose(t, i) for i, t in enumerate(T)])
        arr = np.array(T, dtype=float)
        if arr.ndim != 3 or arr.shape[1:] not in ((4, 4), (3, 4)):
            raise InvalidPoseError(f"T must have shape (n, 4, 4), got {arr.shape}; {POSE_FORMS}")
        if arr.shape[1] == 4:
            bottom = np.abs(arr[:, 3] - (0.0, 0.0, 0.0, 1.0)).max(axis=1)
            bad = ~(bottom <= _RIGID)
            if bad.any() and np.isfinite(arr[:, 3]).all():
                raise InvalidPoseError(
                    f"pose {int(np.argmax(bad))} is not a rigid motion: its last row is "
                    f"{arr[int(np.argmax(bad)), 3]}, not 0 0 0 1 (was it written column by column?)"
                )
        positions = _rows(arr[:, :3, 3], "T[:, :3, 3]", 3)
        return cls(_goal_rows(layout.POSE, positions, _rotations(arr[:, :3, :3], len(arr))))

    @classmethod
    def positions(cls, P) -> Targets:
        """Position targets.

        Args:
            P: tip positions in the base frame, shape (n, 3) [m].
        """
        return cls.of_kind(TargetKind.POSITION, P)

    @classmethod
    def upright(cls, P, axis=_UP, body_axis=_UP) -> Targets:
        """Upright targets (see :meth:`Target.upright`).

        Args:
            P: tip positions in the base frame, shape (n, 3) [m].
            axis: world direction the body axis points along, (3,) or one per target (n, 3).
            body_axis: the tip frame's axis that stays upright, (3,) or (n, 3).
        """
        return cls.of_kind(TargetKind.UPRIGHT, P, axes=axis, body_axes=body_axis)

    @classmethod
    def of_kind(cls, kind: TargetKind, P, rotations=None, axes=_UP, body_axes=_UP) -> Targets:
        """Targets of one kind from the parts it reads (the others are left out).

        Args:
            kind: the targets' kind.
            P: tip positions in the base frame, shape (n, 3) [m].
            rotations: orientations (n, 3, 3) of a kind with a rotation goal.
            axes: world axes (3,) or (n, 3) of a kind that keeps a body axis upright.
            body_axes: the tip frame's axes, (3,) or (n, 3), for the same kinds.

        Raises:
            InvalidTargetError: a row is no target (NaN, not a rotation, a zero axis).
        """
        positions = _rows(P, "P", 3)
        n = len(positions)
        R = _rotations(rotations, n) if kind.rotation else None
        if not kind.axes:
            return cls(_goal_rows(kind.value, positions, R))
        axes, body_axes = _units(axes, "axis", n), _units(body_axes, "body_axis", n)
        return cls(_goal_rows(kind.value, positions, R, axes, body_axes))

    @classmethod
    def of(cls, targets) -> Targets:
        """Targets from a sequence of :class:`Target` or poses (the forms of :func:`as_target`)."""
        if isinstance(targets, Targets):
            return targets
        goals = []
        for i, t in enumerate(targets):
            try:
                goals.append(as_target(t).goal)
            except InvalidPoseError as exc:
                raise InvalidPoseError(f"targets[{i}]: {exc}") from None
        return cls(np.array(goals, dtype=float).reshape(-1, layout.GOAL_SIZE))

    def __len__(self) -> int:
        return int(self.goals.shape[0])

    @overload
    def __getitem__(self, i: int) -> Target: ...

    @overload
    def __getitem__(self, i: slice) -> Targets: ...

    def __getitem__(self, i):
        if isinstance(i, slice):
            return Targets(self.goals[i])
        g = self.goals[i]  # IndexError past the end, as a list
        kind = TargetKind(int(g[layout.GOAL_KIND]))
        position = g[layout.GOAL_POSITION : layout.GOAL_ROTATION].copy()
        rotation = axis = body_axis = None  # only the parts the kind reads
        if kind.rotation:
            rotation = g[layout.GOAL_ROTATION : layout.GOAL_AXIS].reshape(3, 3).copy()
        if kind.axes:
            axis = g[layout.GOAL_AXIS : layout.GOAL_BODY_AXIS].copy()
            body_axis = g[layout.GOAL_BODY_AXIS :].copy()
        return Target._checked(kind, position, rotation, axis, body_axis)

    @property
    def kinds(self) -> np.ndarray:
        """Each target's kind as its :class:`TargetKind` value (n,)."""
        return self.goals[:, layout.GOAL_KIND].astype(np.int64)

    def __repr__(self) -> str:
        counts = np.bincount(self.kinds, minlength=len(TargetKind))
        parts = [f"{c} {TargetKind(k).label}" for k, c in enumerate(counts.tolist()) if c]
        return f"Targets({len(self)}: {', '.join(parts) or 'empty'})"


def repulsion(robot: Robot, theta: np.ndarray, known: np.ndarray, gamma: float, u: float) -> float:
    """The residual r of the paper's Eq. 2 for tangent coordinates ``theta``.

    For every known solution closer than ``u`` (Euclidean joint distance e_C,
    periodic joints modulo 2π), each joint j with ``e_C,j < u/M`` adds
    ``γ·|e_C,j − u/M|``.
    """
    r = 0.0
    per_joint = u / robot.dof
    for other in np.atleast_2d(known):
        d = np.abs(robot.joint_delta(other, theta))
        if np.linalg.norm(d) < u:
            near = d < per_joint
            r += gamma * float(np.sum(per_joint - d[near]))
    return r


def objective(
    robot: Robot,
    target: Target,
    q: np.ndarray,
    *,
    alpha: float = 0.3,
    metric: OrientationMetric = OrientationMetric.GEODESIC,
    known: np.ndarray | None = None,
    gamma: float = 1.0 / 3.0,
    u: float = 0.2,
) -> float:
    """The paper's O_k (positions) or O_o (with orientation), plus the repulsion r.

    Args:
        robot: the chain.
        target: the goal.
        q: a Pinocchio configuration.
        alpha: weight of the orientation term [m/rad] (paper: 300 mm/rad).
        metric: geodesic angle or Z-Y-X Euler distance.
        known: tangent coordinates of solutions already found, shape (k, dof).
        gamma: scale γ of the repulsion (paper: 1/3).
        u: joint distance below which two configurations are the same [rad] (paper: 0.2).
    """
    perr = target.errors(robot, q)[0]
    value = perr + alpha * target.orientation_term(robot, q, metric)
    if known is not None and len(known):
        value += repulsion(robot, robot.theta_from_q(q), known, gamma, u)
    return value
