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
"""

# target kinds and orientation metrics (the values of pinik.ik.targets' enums)
POSITION, POSE, UPRIGHT = 0, 1, 2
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
