"""Target kinds (position, pose, upright) and orientation metrics, by the kernels' codes."""

from __future__ import annotations

import enum

from pinik import kernels


class TargetKind(enum.Enum):
    """What part of the tip pose a target fixes."""

    POSITION = kernels.POSITION
    POSE = kernels.POSE
    UPRIGHT = kernels.UPRIGHT


class OrientationMetric(enum.Enum):
    """How the orientation term of the objective measures a rotation difference."""

    GEODESIC = kernels.GEODESIC
    """Angle of R R_dᵀ [rad]: frame-independent, the default."""
    EULER_ZYX = kernels.EULER_ZYX
    """Norm of the difference of Z-Y-X Euler angles [rad], as in the paper."""
