"""Placements of shapes and obstacles: the arguments accepted, and their form in files.

A placement argument is any of: a ``pin.SE3``; a 4x4 homogeneous matrix; a
``(position, rpy)`` pair (roll, pitch, yaw [rad], as ``pin.rpy.rpyToMatrix``);
a ``(position, rotation)`` pair with a 3x3 rotation matrix; a position alone
(3 numbers [m]); or None (the identity). Numbers must be finite and a rotation
proper (orthonormal with determinant +1, to :data:`ROTATION_TOLERANCE`; it is
stored projected onto the nearest exact rotation).

In a file (a world file's obstacle, a shape's dict form) a placement is
``position`` [m] (default the origin) and ``rpy`` [rad] or ``quaternion`` (x, y,
z, w; normalised when within 1e-3 of unit length) or neither (no rotation):
:func:`placement_from_entry` reads it and :func:`placement_entry` writes it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from pinik.core.errors import InvalidWorldError

ROTATION_TOLERANCE = 1e-6
"""Largest deviation of a rotation matrix from orthonormality that is accepted."""

PLACEMENT_FIELDS = ("position", "rpy", "quaternion")
"""The fields of a placement in a file."""


def finite_array(value: Any, what: str) -> np.ndarray:
    """``value`` as a float array, or an :class:`~pinik.InvalidWorldError` naming ``what``.

    Raises:
        InvalidWorldError: not numbers, or NaN or infinite numbers.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidWorldError(f"{what} must be numbers, got {value!r}") from None
    if not np.all(np.isfinite(array)):
        raise InvalidWorldError(f"{what} must be finite numbers (no NaN or inf), got {value!r}")
    return array


def _rotation(matrix: np.ndarray, what: str) -> np.ndarray:
    """A proper rotation matrix (projected onto the nearest exact one) or an error."""
    deviation = float(np.abs(matrix.T @ matrix - np.eye(3)).max())
    if deviation > ROTATION_TOLERANCE or np.linalg.det(matrix) <= 0.0:
        raise InvalidWorldError(
            f"{what} is not a rotation (orthonormal with determinant +1, to "
            f"{ROTATION_TOLERANCE:g}; deviation {deviation:.3g}, determinant "
            f"{np.linalg.det(matrix):.6g}): give a rotation matrix, rpy angles or a quaternion"
        )
    if deviation > 1e-12:
        u, _, vt = np.linalg.svd(matrix)
        matrix = u @ vt
    return matrix


def as_placement(value: Any, what: str = "placement") -> pin.SE3:
    """A placement argument as a new ``pin.SE3``, checked.

    Args:
        value: a ``pin.SE3``, a 4x4 homogeneous matrix, a ``(position, rpy)`` pair
            (position [m], roll-pitch-yaw [rad]), a ``(position, rotation)`` pair
            with a 3x3 rotation matrix, a position alone (3 numbers [m]) or None
            (the identity).
        what: how the error message names the value (e.g. ``obstacle 'table' placement``).

    Returns:
        The placement (a copy: later changes to ``value`` do not reach it).

    Raises:
        InvalidWorldError: NaN or infinite numbers, a wrong shape, or a matrix that
            is not a proper rotation.
    """
    if value is None:
        return pin.SE3.Identity()
    if isinstance(value, pin.SE3):
        rotation = _rotation(finite_array(value.rotation, what), what)
        return pin.SE3(rotation, finite_array(value.translation, what).copy())
    if isinstance(value, (tuple, list)) and len(value) == 2 and np.shape(value[1]) == (3, 3):
        position = finite_array(value[0], f"{what} position").reshape(-1)
        rotation = _rotation(finite_array(value[1], f"{what} rotation"), what)
        if position.shape != (3,):
            raise InvalidWorldError(f"{what} position must be 3 numbers [m], got {value[0]!r}")
        return pin.SE3(rotation, position.copy())
    array = finite_array(value, what)
    if array.shape == (3,):
        return pin.SE3(np.eye(3), array.copy())
    if array.shape == (2, 3):
        return pin.SE3(pin.rpy.rpyToMatrix(array[1]), array[0].copy())
    if array.shape == (4, 4):
        if np.abs(array[3] - (0.0, 0.0, 0.0, 1.0)).max() > ROTATION_TOLERANCE:
            raise InvalidWorldError(
                f"{what}: the last row of a 4x4 homogeneous matrix must be (0, 0, 0, 1), "
                f"got {array[3].tolist()}"
            )
        return pin.SE3(_rotation(array[:3, :3], what), array[:3, 3].copy())
    raise InvalidWorldError(
        f"{what} of shape {array.shape} is not a placement: give a pin.SE3, a 4x4 matrix, "
        "a (position, rpy) pair, a position (3 numbers) or None"
    )


def placement_entry(placement: pin.SE3) -> dict[str, list[float]]:
    """A placement's file fields: ``position`` and ``rpy``.

    A ``quaternion`` replaces ``rpy`` where roll-pitch-yaw cannot reproduce the
    rotation to 1e-12.
    """
    entry = {"position": (placement.translation + 0.0).tolist()}
    rotation = placement.rotation
    rpy = pin.rpy.matrixToRpy(rotation)
    if np.abs(pin.rpy.rpyToMatrix(rpy) - rotation).max() <= 1e-12:
        entry["rpy"] = (rpy + 0.0).tolist()  # + 0.0: no -0.0 in files
    else:
        entry["quaternion"] = pin.Quaternion(rotation).normalized().coeffs().tolist()
    return entry


def placement_from_entry(entry: dict[str, Any]) -> pin.SE3:
    """The placement of a file entry (its ``position`` and ``rpy`` or ``quaternion``).

    Raises:
        InvalidWorldError: both ``rpy`` and ``quaternion``, a quaternion not of
            unit length, or bad numbers.
    """
    position = entry.get("position", (0.0, 0.0, 0.0))
    if "rpy" in entry and "quaternion" in entry:
        raise InvalidWorldError("give either 'rpy' or 'quaternion', not both")
    if "quaternion" in entry:
        quat = finite_array(entry["quaternion"], "'quaternion'")
        norm = float(np.linalg.norm(quat)) if quat.shape == (4,) else 0.0
        if abs(norm - 1.0) > 1e-3:
            raise InvalidWorldError(
                f"'quaternion' must be 4 numbers (x, y, z, w) of unit length, "
                f"got {entry['quaternion']!r}"
            )
        x, y, z, w = quat / norm
        return as_placement((position, pin.Quaternion(w, x, y, z).matrix()), "'position'")
    rpy = finite_array(entry.get("rpy", (0.0, 0.0, 0.0)), "'rpy'")
    if rpy.shape != (3,):
        raise InvalidWorldError(f"'rpy' must be 3 angles [rad], got {entry['rpy']!r}")
    return as_placement((position, pin.rpy.rpyToMatrix(rpy)), "'position'")
