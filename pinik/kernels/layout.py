"""Layouts of the flat arrays the compiled kernels read (all float64, C-contiguous).

numba wants flat arrays; these constants name their columns so the kernels read
``goal[GOAL_KIND]`` and ``opts[ALPHA]`` rather than bare positions. Code outside
:mod:`pinik.kernels` does not index these arrays: it builds them with the
functions of :mod:`pinik.kernels` and reads them through
:class:`pinik.model.chain.Chain`'s named views.

* ``links`` (n + 1, 12): rows ``[R (9, row-major), t (3)]`` for the n joints on the
  path from the base to the tip; row i is joint i's placement in joint i-1 (row 0
  already includes the base frame's inverse), the last row the tip frame in the
  last joint. Without mimic joints n = dof.
* ``axes`` (n, 7): the joint axis in its own frame, 1.0 for prismatic joints, the
  column of ``theta`` that drives the joint, and the scaling and offset of that
  coupling (1 and 0 except for mimic joints): the joint moves by
  ``scaling * theta[column] + offset``.
* ``box`` (dof, 4): lower, upper, 1.0 if periodic, centre of the periodic window.
* ``goal`` (GOAL_SIZE,): target kind, position, rotation (row-major), world axis,
  body axis.
* ``opts`` (OPTS_SIZE,): see the ``TOL_POSITION`` ... ``REACH_ORIENTATION`` indices.

The target kinds are one table, :data:`TARGET_KINDS`: the kernels read its row
counts and ranks (:data:`KIND_ROWS`, :data:`KIND_RANK`), :class:`pinik.TargetKind`
names its rows, and the code outside the kernels reads the rest of it through
that enum instead of branching on the kind.
"""

from typing import NamedTuple


class KindRow(NamedTuple):
    """One row of :data:`TARGET_KINDS`: what a target kind fixes and what its residual holds."""

    name: str
    """Its name: its :class:`pinik.TargetKind` member in upper case, its ``Target`` constructor."""
    rows: int
    """Rows of the residual its residual kernel writes (at most :data:`MAX_ROWS`)."""
    rank: int
    """Rank of that residual's Jacobian at a regular configuration: the tip motions it fixes."""
    angular: int
    """Tip rotation directions it fixes: 0 none, 3 all, 2 the two tilts away from ``GOAL_AXIS``."""
    rotation: bool
    """It reads ``GOAL_ROTATION`` (a whole orientation; the Euler metric applies to it)."""
    axes: bool
    """It reads ``GOAL_AXIS`` and ``GOAL_BODY_AXIS`` (a body axis kept along a world axis)."""
    angle: str
    """What its orientation error measures, as plots name it ("" for none)."""
    angle_label: str
    """The same in words, for an axis label."""


# The target kinds, one row each; a kind's code (``goal[GOAL_KIND]``) is its row.
# A new kind is a row here, its code below, its member in pinik.core.kinds.TargetKind
# and its branch of the residual kernels (kinematics.residual, residual_jacobian).
TARGET_KINDS = (
    KindRow("position", 3, 3, 0, False, False, "", ""),
    KindRow("pose", 6, 6, 3, True, False, "orientation", "orientation deviation"),
    KindRow("upright", 6, 5, 2, False, True, "tilt", "tilt of the carried axis"),
)
POSITION, POSE, UPRIGHT = 0, 1, 2

# the columns the kernels read, as constants (numba freezes module-level tuples)
KIND_ROWS = tuple(k.rows for k in TARGET_KINDS)
KIND_RANK = tuple(k.rank for k in TARGET_KINDS)
MAX_ROWS = max(KIND_ROWS)  # room for any kind's residual

# orientation metrics (the values of pinik.core.kinds.OrientationMetric)
GEODESIC, EULER_ZYX = 0, 1

# links: rotation (row-major) then translation
LINK_ROTATION, LINK_TRANSLATION, LINK_SIZE = 0, 9, 12

# axes
AXIS_PRISMATIC, AXIS_COLUMN, AXIS_SCALING, AXIS_OFFSET, AXIS_SIZE = 3, 4, 5, 6, 7

# box
BOX_LOWER, BOX_UPPER, BOX_PERIODIC, BOX_CENTER, BOX_SIZE = 0, 1, 2, 3, 4

# goal
GOAL_KIND, GOAL_POSITION, GOAL_ROTATION, GOAL_AXIS, GOAL_BODY_AXIS, GOAL_SIZE = 0, 1, 4, 13, 16, 19

# opts
TOL_POSITION = 0  # a local search stops once both errors are within these [m, rad]
TOL_ORIENTATION = 1
WEIGHT = 2  # weight of the orientation rows of the residual [m/rad]
MAX_ITERATIONS = 3
DAMPING = 4  # initial Levenberg-Marquardt damping
ALPHA = 5  # weight α of the orientation term of the objective [m/rad]
METRIC = 6  # GEODESIC or EULER_ZYX
REACH_POSITION = 7  # an end point is a solution when both errors are within these
REACH_ORIENTATION = 8
OPTS_SIZE = 9
