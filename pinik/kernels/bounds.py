"""Lower bounds of the distances of a collision model's pairs, from bounding spheres.

:meth:`pinik.collision.model.CollisionModel.clearance` and ``near`` measure with
coal only the pairs these bounds do not rule out. A robot shape's bounding
sphere rides on its joint; a pair's bound is the distance of the two spheres,
or, against a box obstacle, the distance of the shape's sphere to the box.
Where a bound is positive, the pair is at least that far apart.
"""

from __future__ import annotations

import math

from pinik.kernels.jit import kernel


@kernel
def sphere_bounds(
    R, t, joint_of, shapes, local, centres, first, second, radii, box_pairs, box_R, box_t, half, out
):
    """Each pair's distance bound into ``out``.

    Args:
        R: (k, 3, 3) the rotations of the joints that carry shapes.
        t: (k, 3) their positions.
        joint_of: for each moving shape, its joint (a row of ``R``).
        shapes: each moving shape's index.
        local: each moving shape's sphere centre in its joint's frame.
        centres: (g, 3) every shape's sphere centre in the world: fixed ones
            are read, moving ones overwritten.
        first: (p,) each pair's first shape (of the robot).
        second: (p,) each pair's second shape.
        radii: (g,) the spheres' radii.
        box_pairs: the pairs whose second shape is a box obstacle.
        box_R: the box's rotation for each of them.
        box_t: the box's centre.
        half: the box's half sides.
        out: (p,) receives the bounds.
    """
    for s in range(shapes.shape[0]):
        j = joint_of[s]
        g = shapes[s]
        for a in range(3):
            v = t[j, a]
            for b in range(3):
                v += R[j, a, b] * local[s, b]
            centres[g, a] = v
    for p in range(first.shape[0]):
        a, b = first[p], second[p]
        dx = centres[a, 0] - centres[b, 0]
        dy = centres[a, 1] - centres[b, 1]
        dz = centres[a, 2] - centres[b, 2]
        out[p] = math.sqrt(dx * dx + dy * dy + dz * dz) - radii[a] - radii[b]
    for k in range(box_pairs.shape[0]):
        p = box_pairs[k]
        a = first[p]
        outside = 0.0
        for c in range(3):
            v = 0.0  # the sphere's centre along the box's axis c
            for r in range(3):
                v += (centres[a, r] - box_t[k, r]) * box_R[k, r, c]
            gap = abs(v) - half[k, c]
            if gap > 0.0:
                outside += gap * gap
        out[p] = max(out[p], math.sqrt(outside) - radii[a])
