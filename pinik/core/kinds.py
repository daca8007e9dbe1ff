"""Target kinds (position, pose, upright) and orientation metrics, by the kernels' codes.

The kinds are the rows of one table, :data:`pinik.kernels.layout.TARGET_KINDS`:
a kind's code is its row, and :class:`TargetKind` names the rows and reads the
rest of each (residual rows, rank, the goal fields it uses, its labels), so no
code outside the residual kernels and a kind's own constructor branches on it.
"""

from __future__ import annotations

import enum

from pinik.kernels import layout


class TargetKind(enum.Enum):
    """What part of the tip pose a target fixes (a row of the kinds' table)."""

    POSITION = layout.POSITION
    POSE = layout.POSE
    UPRIGHT = layout.UPRIGHT

    @property
    def label(self) -> str:
        """The kind's name in lower case, as messages write it (``"pose"``)."""
        return layout.TARGET_KINDS[self.value].name

    @property
    def rows(self) -> int:
        """Rows of its residual."""
        return layout.TARGET_KINDS[self.value].rows

    @property
    def rank(self) -> int:
        """Rank of its residual's Jacobian at a regular configuration (tip motions it fixes)."""
        return layout.TARGET_KINDS[self.value].rank

    @property
    def angular(self) -> int:
        """Tip rotation directions it fixes: 0 none, 3 all, 2 the tilts away from its axis."""
        return layout.TARGET_KINDS[self.value].angular

    @property
    def rotation(self) -> bool:
        """It has a whole orientation goal (``Target.rotation_goal``)."""
        return layout.TARGET_KINDS[self.value].rotation

    @property
    def axes(self) -> bool:
        """It keeps a body axis along a world axis (``Target.axis``, ``Target.body_axis``)."""
        return layout.TARGET_KINDS[self.value].axes

    @property
    def angle(self) -> str:
        """What its orientation error measures, as plots name it (``"tilt"``; ``""``: none)."""
        return layout.TARGET_KINDS[self.value].angle

    @property
    def angle_label(self) -> str:
        """The same in words, for an axis label (``"tilt of the carried axis"``)."""
        return layout.TARGET_KINDS[self.value].angle_label


class OrientationMetric(enum.Enum):
    """How the orientation term of the objective measures a rotation difference."""

    GEODESIC = layout.GEODESIC
    """Angle of R R_dᵀ [rad]: frame-independent, the default."""
    EULER_ZYX = layout.EULER_ZYX
    """Norm of the difference of Z-Y-X Euler angles [rad], as in the paper."""
