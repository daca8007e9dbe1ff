"""Compiled kinematics of a serial chain: forward kinematics, Jacobians, residuals, the objective.

The arrays (``links``, ``axes``, ``box``, ``goal``, ``opts``; see
:mod:`pinik.kernels.layout`) are read off the Pinocchio model by
:meth:`pinik.model.chain.Chain.from_model`; the tests hold every function here to
Pinocchio's own values and to finite differences.
"""

import numpy as np

from pinik.kernels.jit import kernel
from pinik.kernels.layout import (
    ALPHA,
    AXIS_COLUMN,
    AXIS_OFFSET,
    AXIS_PRISMATIC,
    AXIS_SCALING,
    BOX_PERIODIC,
    GEODESIC,
    GOAL_AXIS,
    GOAL_BODY_AXIS,
    GOAL_KIND,
    GOAL_POSITION,
    GOAL_ROTATION,
    KIND_RANK,
    KIND_ROWS,
    LINK_TRANSLATION,
    MAX_ROWS,
    METRIC,
    POSE,
    POSITION,
    UPRIGHT,
)

_PI = np.pi
_TWO_PI = 2.0 * np.pi


# --------------------------------------------------------------------- SO(3)
@kernel
def log3(R, out):
    """Rotation vector of R (axis times angle, angle in [0, π]); robust near 0 and π."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    c = 0.5 * (tr - 1.0)
    c = min(1.0, max(-1.0, c))
    vx = R[2, 1] - R[1, 2]
    vy = R[0, 2] - R[2, 0]
    vz = R[1, 0] - R[0, 1]
    # sin θ from the skew part, cos θ from the trace: exact near 0, where arccos(c)
    # alone cannot resolve angles below about 1e-8
    theta = np.arctan2(0.5 * np.sqrt(vx * vx + vy * vy + vz * vz), c)
    if theta < 1e-5:
        k = 0.5 * (1.0 + theta * theta / 6.0)
        out[0], out[1], out[2] = k * vx, k * vy, k * vz
    elif theta > _PI - 1e-3:
        # axis from the symmetric part: (R + R^T)/2 - c I = (1 - c) n n^T
        d0 = R[0, 0] - c
        d1 = R[1, 1] - c
        d2 = R[2, 2] - c
        s = 1.0 - c
        if d0 >= d1 and d0 >= d2:
            n0 = np.sqrt(max(d0 / s, 0.0))
            n1 = 0.5 * (R[0, 1] + R[1, 0]) / (s * n0)
            n2 = 0.5 * (R[0, 2] + R[2, 0]) / (s * n0)
            sign = 1.0 if vx >= 0.0 else -1.0
        elif d1 >= d2:
            n1 = np.sqrt(max(d1 / s, 0.0))
            n0 = 0.5 * (R[0, 1] + R[1, 0]) / (s * n1)
            n2 = 0.5 * (R[1, 2] + R[2, 1]) / (s * n1)
            sign = 1.0 if vy >= 0.0 else -1.0
        else:
            n2 = np.sqrt(max(d2 / s, 0.0))
            n0 = 0.5 * (R[0, 2] + R[2, 0]) / (s * n2)
            n1 = 0.5 * (R[1, 2] + R[2, 1]) / (s * n2)
            sign = 1.0 if vz >= 0.0 else -1.0
        nn = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        k = sign * theta / nn
        out[0], out[1], out[2] = k * n0, k * n1, k * n2
    else:
        k = 0.5 * theta / np.sin(theta)
        out[0], out[1], out[2] = k * vx, k * vy, k * vz
    return theta


@kernel
def jlog_left_inverse(w, out):
    """Inverse left Jacobian of SO(3) at rotation vector w: d log(exp(δ) exp(w)) / dδ."""
    t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    theta = np.sqrt(t2)
    if theta < 1e-4:
        b = 1.0 / 12.0 + t2 / 720.0
    else:
        b = 1.0 / t2 - (1.0 + np.cos(theta)) / (2.0 * theta * np.sin(theta))
    # I - 0.5 [w]x + b [w]x^2 ; [w]x^2 = w w^T - t2 I
    for i in range(3):
        for j in range(3):
            out[i, j] = b * w[i] * w[j]
        out[i, i] += 1.0 - b * t2
    out[0, 1] += 0.5 * w[2]
    out[0, 2] -= 0.5 * w[1]
    out[1, 0] -= 0.5 * w[2]
    out[1, 2] += 0.5 * w[0]
    out[2, 0] += 0.5 * w[1]
    out[2, 1] -= 0.5 * w[0]


@kernel
def _euler_zyx(R, out):
    out[0] = np.arctan2(R[1, 0], R[0, 0])
    out[1] = np.arcsin(min(1.0, max(-1.0, -R[2, 0])))
    out[2] = np.arctan2(R[2, 1], R[2, 2])


# ---------------------------------------------------------------- kinematics
@kernel
def _through_link(L, r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz):
    """The frame (R, p) moved through a fixed link L: (R Rl, p + R t), R row by row.

    ``L`` holds the link's rotation Rl (row-major) and, at ``LINK_TRANSLATION``,
    its translation t.
    """
    t = LINK_TRANSLATION
    tx, ty, tz = L[t], L[t + 1], L[t + 2]
    px += r00 * tx + r01 * ty + r02 * tz
    py += r10 * tx + r11 * ty + r12 * tz
    pz += r20 * tx + r21 * ty + r22 * tz
    a00 = r00 * L[0] + r01 * L[3] + r02 * L[6]
    a01 = r00 * L[1] + r01 * L[4] + r02 * L[7]
    a02 = r00 * L[2] + r01 * L[5] + r02 * L[8]
    a10 = r10 * L[0] + r11 * L[3] + r12 * L[6]
    a11 = r10 * L[1] + r11 * L[4] + r12 * L[7]
    a12 = r10 * L[2] + r11 * L[5] + r12 * L[8]
    a20 = r20 * L[0] + r21 * L[3] + r22 * L[6]
    a21 = r20 * L[1] + r21 * L[4] + r22 * L[7]
    a22 = r20 * L[2] + r21 * L[5] + r22 * L[8]
    return a00, a01, a02, a10, a11, a12, a20, a21, a22, px, py, pz


@kernel
def _turned(r00, r01, r02, r10, r11, r12, r20, r21, r22, ax, ay, az, zx, zy, zz, q):
    """R exp([a] q) = c R + s R[a]x + (1 − c)(R a) aᵀ, R row by row, for unit axis a [rad].

    (zx, zy, zz) is R a, the joint's axis in the world.
    """
    c = np.cos(q)
    s = np.sin(q)
    v = 1.0 - c
    # rows of R times [a]x: (r_i . [a]x) = r_i x ... : (R[a]x)_{ij} = (r_i x a)_j with sign
    b00 = r01 * az - r02 * ay
    b01 = r02 * ax - r00 * az
    b02 = r00 * ay - r01 * ax
    b10 = r11 * az - r12 * ay
    b11 = r12 * ax - r10 * az
    b12 = r10 * ay - r11 * ax
    b20 = r21 * az - r22 * ay
    b21 = r22 * ax - r20 * az
    b22 = r20 * ay - r21 * ax
    return (
        c * r00 + s * b00 + v * zx * ax,
        c * r01 + s * b01 + v * zx * ay,
        c * r02 + s * b02 + v * zx * az,
        c * r10 + s * b10 + v * zy * ax,
        c * r11 + s * b11 + v * zy * ay,
        c * r12 + s * b12 + v * zy * az,
        c * r20 + s * b20 + v * zz * ax,
        c * r21 + s * b21 + v * zz * ay,
        c * r22 + s * b22 + v * zz * az,
    )


@kernel
def fk(theta, links, axes, R, p, origins, zaxes):
    """Tip rotation R and position p; joint origins and world axes for the Jacobian.

    Link by link (:func:`_through_link`), each joint after its link: a prismatic
    joint moves p along its world axis, a revolute one turns R (:func:`_turned`).
    """
    n = axes.shape[0]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    px, py, pz = 0.0, 0.0, 0.0
    for i in range(n + 1):
        r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = _through_link(
            links[i], r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz
        )
        if i == n:
            break
        ax, ay, az = axes[i, 0], axes[i, 1], axes[i, 2]
        zx = r00 * ax + r01 * ay + r02 * az
        zy = r10 * ax + r11 * ay + r12 * az
        zz = r20 * ax + r21 * ay + r22 * az
        origins[i, 0], origins[i, 1], origins[i, 2] = px, py, pz
        zaxes[i, 0], zaxes[i, 1], zaxes[i, 2] = zx, zy, zz
        q = axes[i, AXIS_SCALING] * theta[int(axes[i, AXIS_COLUMN])] + axes[i, AXIS_OFFSET]
        if axes[i, AXIS_PRISMATIC] > 0.5:
            px += zx * q
            py += zy * q
            pz += zz * q
        else:
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = _turned(
                r00, r01, r02, r10, r11, r12, r20, r21, r22, ax, ay, az, zx, zy, zz, q
            )
    R[0, 0], R[0, 1], R[0, 2] = r00, r01, r02
    R[1, 0], R[1, 1], R[1, 2] = r10, r11, r12
    R[2, 0], R[2, 1], R[2, 2] = r20, r21, r22
    p[0], p[1], p[2] = px, py, pz


@kernel
def jacobian(p, origins, zaxes, axes, J):
    """World-aligned tip Jacobian (6 × dof): linear velocity at the tip, then angular.

    Each joint on the path adds its column, times its scaling, to the column of
    the degree of freedom that drives it (a mimic joint to its leader's).
    """
    n = axes.shape[0]
    for k in range(J.shape[1]):
        for r in range(6):
            J[r, k] = 0.0
    for i in range(n):
        c = int(axes[i, AXIS_COLUMN])
        s = axes[i, AXIS_SCALING]
        zx, zy, zz = s * zaxes[i, 0], s * zaxes[i, 1], s * zaxes[i, 2]
        if axes[i, AXIS_PRISMATIC] > 0.5:
            J[0, c] += zx
            J[1, c] += zy
            J[2, c] += zz
        else:
            dx = p[0] - origins[i, 0]
            dy = p[1] - origins[i, 1]
            dz = p[2] - origins[i, 2]
            J[0, c] += zy * dz - zz * dy
            J[1, c] += zz * dx - zx * dz
            J[2, c] += zx * dy - zy * dx
            J[3, c] += zx
            J[4, c] += zy
            J[5, c] += zz


@kernel
def residual(R, p, goal, weight, e, tmp3, tmp33):
    """Residual e of the target at tip pose (R, p): returns (rows, position, orientation error).

    Each kind has its branch here and in :func:`residual_jacobian`, writing the
    rows its row of :data:`~pinik.kernels.layout.TARGET_KINDS` gives.

    Position rows are p - p_d. Pose rows add weight · log(R R_d^T); upright rows
    add weight · (R b - a) for body axis b and world axis a. Orientation error is
    the geodesic angle (pose) or the tilt angle (upright) [rad].
    """
    e[0] = p[0] - goal[GOAL_POSITION]
    e[1] = p[1] - goal[GOAL_POSITION + 1]
    e[2] = p[2] - goal[GOAL_POSITION + 2]
    perr = np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    kind = int(goal[GOAL_KIND])
    if kind == POSITION:
        return KIND_ROWS[POSITION], perr, 0.0
    if kind == POSE:
        # E = R R_d^T
        for i in range(3):
            for j in range(3):
                tmp33[i, j] = (
                    R[i, 0] * goal[GOAL_ROTATION + 3 * j]
                    + R[i, 1] * goal[GOAL_ROTATION + 1 + 3 * j]
                    + R[i, 2] * goal[GOAL_ROTATION + 2 + 3 * j]
                )
        theta = log3(tmp33, tmp3)
        e[3] = weight * tmp3[0]
        e[4] = weight * tmp3[1]
        e[5] = weight * tmp3[2]
        return KIND_ROWS[POSE], perr, theta
    bx, by, bz = goal[GOAL_BODY_AXIS], goal[GOAL_BODY_AXIS + 1], goal[GOAL_BODY_AXIS + 2]
    wx = R[0, 0] * bx + R[0, 1] * by + R[0, 2] * bz
    wy = R[1, 0] * bx + R[1, 1] * by + R[1, 2] * bz
    wz = R[2, 0] * bx + R[2, 1] * by + R[2, 2] * bz
    dx, dy, dz = wx - goal[GOAL_AXIS], wy - goal[GOAL_AXIS + 1], wz - goal[GOAL_AXIS + 2]
    e[3] = weight * dx
    e[4] = weight * dy
    e[5] = weight * dz
    chord = np.sqrt(dx * dx + dy * dy + dz * dz)
    tilt = 2.0 * np.arcsin(min(1.0, 0.5 * chord))
    tmp3[0], tmp3[1], tmp3[2] = wx, wy, wz
    return KIND_ROWS[UPRIGHT], perr, tilt


@kernel
def residual_jacobian(R, tmp3, goal, weight, J, Jr, tmp33):
    """Jacobian Jr of the residual from the tip Jacobian J (call right after :func:`residual`)."""
    n = J.shape[1]
    kind = int(goal[GOAL_KIND])
    for i in range(3):
        for k in range(n):
            Jr[i, k] = J[i, k]
    if kind == POSITION:
        return
    if kind == POSE:
        jlog_left_inverse(tmp3, tmp33)
        for i in range(3):
            for k in range(n):
                Jr[3 + i, k] = weight * (
                    tmp33[i, 0] * J[3, k] + tmp33[i, 1] * J[4, k] + tmp33[i, 2] * J[5, k]
                )
        return
    # d(R b)/dq = w x (R b) = -(R b) x w
    wx, wy, wz = tmp3[0], tmp3[1], tmp3[2]
    for k in range(n):
        ox, oy, oz = J[3, k], J[4, k], J[5, k]
        Jr[3, k] = weight * (oy * wz - oz * wy)
        Jr[4, k] = weight * (oz * wx - ox * wz)
        Jr[5, k] = weight * (ox * wy - oy * wx)


@kernel
def orientation_term(R, goal, tilt_or_angle, metric, tmp3, tmp3b):
    """Orientation term of the objective: geodesic angle (default) or Z-Y-X Euler distance."""
    kind = int(goal[GOAL_KIND])
    if kind != POSE or metric == GEODESIC:
        return tilt_or_angle if kind != POSITION else 0.0
    _euler_zyx(R, tmp3)
    Rd = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            Rd[i, j] = goal[GOAL_ROTATION + 3 * i + j]
    _euler_zyx(Rd, tmp3b)
    s = 0.0
    for i in range(3):
        d = tmp3[i] - tmp3b[i]
        d = (d + _PI) % _TWO_PI - _PI
        s += d * d
    return np.sqrt(s)


@kernel
def repulsion(theta, known, nknown, box, gamma, u):
    """The paper's residual r (Eq. 2) pushing ``theta`` away from known solutions."""
    n = theta.shape[0]
    r = 0.0
    per_joint = u / n
    for s in range(nknown):
        d2 = 0.0
        for j in range(n):
            d = theta[j] - known[s, j]
            if box[j, BOX_PERIODIC] > 0.5:
                d = (d + _PI) % _TWO_PI - _PI
            d2 += d * d
        if d2 >= u * u:
            continue
        for j in range(n):
            d = theta[j] - known[s, j]
            if box[j, BOX_PERIODIC] > 0.5:
                d = (d + _PI) % _TWO_PI - _PI
            d = abs(d)
            if d < per_joint:
                r += gamma * (per_joint - d)
    return r


@kernel
def objective_batch(problem, thetas, known, nknown, gamma, u, out):
    """The paper's objective O = ‖p_r − p_d‖ + α·‖o_r − o_d‖ + r for each row of ``thetas``.

    ``problem`` is a :class:`pinik.kernels.Kernel` as a plain tuple; ``known``
    (its first ``nknown`` rows) are the solutions the repulsion r (γ, u) pushes from.
    """
    links, axes, box, goal, opts = problem
    n = axes.shape[0]
    R = np.empty((3, 3))
    p = np.empty(3)
    origins = np.empty((n, 3))
    zaxes = np.empty((n, 3))
    e = np.empty(MAX_ROWS)
    tmp3 = np.empty(3)
    tmp3b = np.empty(3)
    tmp33 = np.empty((3, 3))
    alpha = opts[ALPHA]
    metric = int(opts[METRIC])
    for s in range(thetas.shape[0]):
        fk(thetas[s], links, axes, R, p, origins, zaxes)
        _, perr, oerr = residual(R, p, goal, 1.0, e, tmp3, tmp33)
        o = orientation_term(R, goal, oerr, metric, tmp3, tmp3b)
        val = perr + alpha * o
        if nknown > 0:
            val += repulsion(thetas[s], known, nknown, box, gamma, u)
        out[s] = val


@kernel
def fk_batch(thetas, links, axes, Rs, ps):
    """Tip rotations and positions for each row of ``thetas``."""
    n = axes.shape[0]
    origins = np.empty((n, 3))
    zaxes = np.empty((n, 3))
    for s in range(thetas.shape[0]):
        fk(thetas[s], links, axes, Rs[s], ps[s], origins, zaxes)


@kernel
def residual_and_jacobian(theta, links, axes, goal, weight, e, Jr):
    """Residual and its Jacobian at one configuration (for tests and callers outside the LM)."""
    n = axes.shape[0]
    R = np.empty((3, 3))
    p = np.empty(3)
    origins = np.empty((n, 3))
    zaxes = np.empty((n, 3))
    J = np.empty((6, theta.shape[0]))
    tmp3 = np.empty(3)
    tmp33 = np.empty((3, 3))
    fk(theta, links, axes, R, p, origins, zaxes)
    m, perr, oerr = residual(R, p, goal, weight, e, tmp3, tmp33)
    jacobian(p, origins, zaxes, axes, J)
    residual_jacobian(R, tmp3, goal, weight, J, Jr, tmp33)
    return m, perr, oerr


@kernel
def tip_jacobian(theta, links, axes, J):
    """World-aligned tip Jacobian at one configuration."""
    n = axes.shape[0]
    R = np.empty((3, 3))
    p = np.empty(3)
    origins = np.empty((n, 3))
    zaxes = np.empty((n, 3))
    fk(theta, links, axes, R, p, origins, zaxes)
    jacobian(p, origins, zaxes, axes, J)


@kernel
def task_rank(goal):
    """Rows of the target's residual that constrain the tip (its kind's ``rank``)."""
    return KIND_RANK[int(goal[GOAL_KIND])]
