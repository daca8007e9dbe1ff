"""Closed-form inverse kinematics of six-joint revolute chains that decompose into subproblems.

A chain is given by its joint axes as lines at the zero configuration, all in
the base frame: ``axes`` (6, 3) unit directions and ``points`` (6, 3) one point
on each axis, and ``tip0`` (4, 4) the tip's placement at zero. Joint k turns
everything after it about its line, so the tip's placement is
``g1(q1) ... g6(q6) tip0`` with ``gk`` the rotation by ``qk`` about line k (the
product of exponentials). :mod:`pinik.model.families` reads these lines off the
Pinocchio model and finds which of the families below a chain belongs to.

The subproblems are those of Paden and Kahan as written in IK-Geo (Elias and
Wen, "IK-Geo: Unified robot inverse kinematics using subproblem decomposition",
2022): ``sp1`` (rotate one vector onto another), ``sp2`` (two rotations about
two axes), ``sp3`` (a rotation that makes a distance), ``sp4`` (a rotation that
makes a projection). Each returns whether its equation held exactly; where it
cannot (the target out of reach), it returns the least-squares angle and says
so. The families:

* :data:`WRIST_PARALLEL`: axes 4, 5, 6 meet in one point (a spherical wrist),
  axes 2 and 3 are parallel (most industrial arms: ABB, KUKA, Fanuc, Stäubli);
* :data:`WRIST_MEETING`: a spherical wrist, axes 1 and 2 meet (PUMA-like arms);
* :data:`THREE_PARALLEL`: axes 2, 3, 4 are parallel and axes 5 and 6 meet
  (Universal Robots and their likes).

Each gives 8 answers, in fixed places: each branching step writes two (the
same one twice where it has one), so that an answer's place is its branch. A
chain whose reversed chain (tip to base) is one of them is solved by the
reversed chain (:mod:`pinik.model.families` builds it).
"""

import numpy as np

from pinik.kernels.descent import lm, make_work
from pinik.kernels.jit import kernel
from pinik.kernels.layout import (
    ALPHA,
    BOX_CENTER,
    BOX_LOWER,
    BOX_PERIODIC,
    BOX_UPPER,
    GOAL_POSITION,
    GOAL_ROTATION,
)

WRIST_PARALLEL, WRIST_MEETING, THREE_PARALLEL = 0, 1, 2
"""The decomposable families the closed-form kernel solves (codes of :func:`solve_6r`)."""

MAX_SOLUTIONS = 8
"""The most solutions :func:`solve_6r` returns (two per branch of three branching steps)."""

_EPS = 1e-12

COST_RESOLUTION = 1e-12
"""Costs closer than this rank as equal (``pinik.ik.result.COST_RESOLUTION``)."""

SINGULAR = 1e-7
"""How near two axes must line up [rad] for an answer to count as singular."""


@kernel
def _dot(a, b):
    """``a · b`` of two 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def _cross(a, b):
    """``a × b`` of two 3-vectors."""
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@kernel
def _mv(m, v):
    """``m v`` of a 3 × 3 matrix and a 3-vector (any strides: ``m.T`` is fine)."""
    out = np.empty(3)
    for i in range(3):
        out[i] = m[i, 0] * v[0] + m[i, 1] * v[1] + m[i, 2] * v[2]
    return out


@kernel
def _mm(a, b):
    """``a b`` of two 3 × 3 matrices (any strides)."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
    return out


@kernel
def _rot(k, theta, p, out):
    """``out = rot(k, θ) p`` (Rodrigues' formula; ``k`` a unit vector)."""
    c, s = np.cos(theta), np.sin(theta)
    kp = k[0] * p[0] + k[1] * p[1] + k[2] * p[2]
    cx = k[1] * p[2] - k[2] * p[1]
    cy = k[2] * p[0] - k[0] * p[2]
    cz = k[0] * p[1] - k[1] * p[0]
    for i in range(3):
        out[i] = c * p[i] + (1.0 - c) * kp * k[i]
    out[0] += s * cx
    out[1] += s * cy
    out[2] += s * cz


@kernel
def _rot_matrix(k, theta, out):
    """``out = rot(k, θ)`` as a 3 × 3 matrix."""
    c, s = np.cos(theta), np.sin(theta)
    v = 1.0 - c
    x, y, z = k[0], k[1], k[2]
    out[0, 0], out[0, 1], out[0, 2] = c + x * x * v, x * y * v - z * s, x * z * v + y * s
    out[1, 0], out[1, 1], out[1, 2] = y * x * v + z * s, c + y * y * v, y * z * v - x * s
    out[2, 0], out[2, 1], out[2, 2] = z * x * v - y * s, z * y * v + x * s, c + z * z * v


@kernel
def _trig(a, b, c, out):
    """Angles θ with ``a cos θ + b sin θ = c``: how many (0 none, 1, 2; −1 every θ).

    ``out`` always gets two angles (the same one twice when there are fewer), so
    the branches of a closed form keep their places. Without a solution, that is
    the least-squares angle (the nearest value of the left side to ``c``) and
    the count is 0.
    """
    r = np.hypot(a, b)
    if r < _EPS:
        out[0] = out[1] = 0.0
        return -1 if abs(c) < 1e-9 else 0
    phi = np.arctan2(b, a)
    ratio = c / r
    if ratio >= 1.0 or ratio <= -1.0:
        out[0] = out[1] = phi if ratio > 0.0 else phi + np.pi
        return 1 if abs(abs(ratio) - 1.0) < 1e-9 else 0  # tangent, to rounding
    delta = np.arccos(ratio)
    out[0] = phi + delta
    out[1] = phi - delta
    return 2


@kernel
def sp1(k, p1, p2):
    """Subproblem 1: the θ with ``rot(k, θ) p1 = p2``, and whether it holds exactly.

    The least-squares θ aligns the two vectors' parts across ``k``. It is
    exact when both have the same part along ``k`` and across it the same length.
    """
    a1 = k[0] * p1[0] + k[1] * p1[1] + k[2] * p1[2]
    a2 = k[0] * p2[0] + k[1] * p2[1] + k[2] * p2[2]
    x = np.empty(3)
    y = np.empty(3)
    for i in range(3):
        x[i] = p1[i] - a1 * k[i]
        y[i] = p2[i] - a2 * k[i]
    cross = (
        k[0] * (x[1] * y[2] - x[2] * y[1])
        + k[1] * (x[2] * y[0] - x[0] * y[2])
        + k[2] * (x[0] * y[1] - x[1] * y[0])
    )
    theta = np.arctan2(cross, x[0] * y[0] + x[1] * y[1] + x[2] * y[2])
    nx, ny = np.sqrt(_dot(x, x)), np.sqrt(_dot(y, y))
    scale = max(1.0, nx, ny, abs(a1), abs(a2))
    exact = abs(a1 - a2) < 1e-9 * scale and abs(nx - ny) < 1e-9 * scale
    return theta, exact


@kernel
def sp4(h, k, p, d, out):
    """Subproblem 4: the θ with ``hᵀ rot(k, θ) p = d`` (0, 1 or 2 of them; −1: every θ).

    Without a solution, ``out[0]`` is the least-squares θ and 0 is returned.
    """
    kp = k[0] * p[0] + k[1] * p[1] + k[2] * p[2]
    hk = h[0] * k[0] + h[1] * k[1] + h[2] * k[2]
    a = h[0] * (p[0] - kp * k[0]) + h[1] * (p[1] - kp * k[1]) + h[2] * (p[2] - kp * k[2])
    b = (
        h[0] * (k[1] * p[2] - k[2] * p[1])
        + h[1] * (k[2] * p[0] - k[0] * p[2])
        + h[2] * (k[0] * p[1] - k[1] * p[0])
    )
    return _trig(a, b, d - hk * kp, out)


@kernel
def sp3(k, p1, p2, d, out):
    """Subproblem 3: the θ with ``‖rot(k, θ) p1 − p2‖ = d`` (0, 1 or 2; −1: every θ).

    Without a solution, ``out[0]`` is the least-squares θ and 0 is returned.
    """
    k1 = k[0] * p1[0] + k[1] * p1[1] + k[2] * p1[2]
    k2 = k[0] * p2[0] + k[1] * p2[1] + k[2] * p2[2]
    x = np.empty(3)
    for i in range(3):
        x[i] = p1[i] - k1 * k[i]
    a = x[0] * (p2[0] - k2 * k[0]) + x[1] * (p2[1] - k2 * k[1]) + x[2] * (p2[2] - k2 * k[2])
    b = (
        p2[0] * (k[1] * p1[2] - k[2] * p1[1])
        + p2[1] * (k[2] * p1[0] - k[0] * p1[2])
        + p2[2] * (k[0] * p1[1] - k[1] * p1[0])
    )
    c = 0.5 * (_dot(p1, p1) + _dot(p2, p2) - d * d) - k1 * k2
    return _trig(a, b, c, out)


@kernel
def sp2(k1, p1, k2, p2, out):
    """Subproblem 2: θ1, θ2 with ``rot(k1, θ1) p1 = rot(k2, θ2) p2`` (``k1`` ∦ ``k2``).

    ``out`` (2, 2) gets the pairs (θ1, θ2) (one pair twice where the circles
    touch); returns how many differ (1 or 2) and whether they are exact (the
    two vectors of one length, the circles they sweep meet). Without an exact
    pair, the least-squares pair of the unit vectors.
    """
    n1, n2 = np.sqrt(_dot(p1, p1)), np.sqrt(_dot(p2, p2))
    exact = abs(n1 - n2) < 1e-9 * max(1.0, n1, n2)
    u1 = p1 / max(n1, _EPS)
    u2 = p2 / max(n2, _EPS)
    c12 = _dot(k1, k2)
    a1, a2 = _dot(k1, u1), _dot(k2, u2)
    det = 1.0 - c12 * c12
    alpha = (a1 - c12 * a2) / det
    beta = (a2 - c12 * a1) / det
    n = _cross(k1, k2)
    base = alpha * k1 + beta * k2
    g2 = (1.0 - _dot(base, base)) / _dot(n, n)
    count = 2
    if g2 <= 0.0:
        exact = exact and g2 > -1e-9
        g2, count = 0.0, 1
    g = np.sqrt(g2)
    for j in range(2):
        v = base + (g if j == 0 else -g) * n
        t1, _ = sp1(k1, u1, v)
        t2, _ = sp1(k2, u2, v)
        out[j, 0], out[j, 1] = t1, t2
    return count, exact


@kernel
def _about(k, point, theta, x, out):
    """``out`` = ``x`` turned by θ about the line through ``point`` along ``k``."""
    d = x - point
    _rot(k, theta, d, out)
    for i in range(3):
        out[i] += point[i]


@kernel
def _wrist(axes, rotation, q, out, count, exact_in, exact, singular):
    """Joints 4, 5, 6 of a spherical wrist for ``R4 R5 R6 = rotation``; rows added to ``out``.

    ``q`` holds joints 1–3; returns the new row count. ``exact[row]`` is False
    where the rotation is not reached exactly; ``singular[row]`` is True where
    axes 4 and 6 line up (joints 4 and 6 then turn as one: a family).
    """
    h4, h5, h6 = axes[3], axes[4], axes[5]
    pairs = np.empty((2, 2))
    target = _mv(rotation, h6)
    across = _cross(target, h4)
    aligned = _dot(across, across) < SINGULAR * SINGULAR
    _, ok = sp2(h5, h6, h4, target, pairs)
    m = np.empty((3, 3))
    r5 = np.empty((3, 3))
    # a vector across axis 6 fixes joint 6
    x = h5 - _dot(h5, h6) * h6
    if _dot(x, x) < 1e-12:
        x = h4 - _dot(h4, h6) * h6
    x = x / np.sqrt(_dot(x, x))
    for j in range(2):
        q5, q4 = pairs[j, 0], -pairs[j, 1]
        _rot_matrix(h4, q4, m)
        _rot_matrix(h5, q5, r5)
        rest = _mm(_mm(m, r5).T, rotation)
        q6, ok6 = sp1(h6, x, _mv(rest, x))
        out[count, 0], out[count, 1], out[count, 2] = q[0], q[1], q[2]
        out[count, 3], out[count, 4], out[count, 5] = q4, q5, q6
        exact[count] = exact_in and ok and ok6
        singular[count] = aligned
        count += 1
    return count


@kernel
def _meeting(d1, p1, d2, p2):
    """The point where two lines (directions ``d1``, ``d2``, through ``p1``, ``p2``) meet.

    For lines that only nearly meet, the midpoint of their closest points.
    """
    w = p1 - p2
    b = _dot(d1, d2)
    d, e = _dot(d1, w), _dot(d2, w)
    det = 1.0 - b * b
    t = (b * e - d) / det
    u = (e - b * d) / det
    return 0.5 * (p1 + t * d1 + p2 + u * d2)


@kernel
def _position_parallel(axes, points, wrist0, wrist, qs, exact):
    """Joints 1–3 placing the wrist point ``wrist0`` at ``wrist``, axes 2 ∥ 3; how many rows."""
    h1, h2, h3 = axes[0], axes[1], axes[2]
    o1, o2, o3 = points[0], points[1], points[2]
    first = np.empty(2)
    n1 = sp4(h2, h1, wrist - o1, _dot(h2, wrist0 - o1), first)
    ok1 = n1 != 0
    third = np.empty(2)
    w1 = np.empty(3)
    at3 = np.empty(3)
    count = 0
    for i in range(2):
        q1 = -first[i]
        _about(h1, o1, -q1, wrist, w1)
        target = w1 - o2
        n3 = sp3(h3, wrist0 - o3, o2 - o3, np.sqrt(_dot(target, target)), third)
        ok3 = n3 != 0
        for j in range(2):
            _about(h3, o3, third[j], wrist0, at3)
            q2, ok2 = sp1(h2, at3 - o2, target)
            qs[count, 0], qs[count, 1], qs[count, 2] = q1, q2, third[j]
            exact[count] = ok1 and ok3 and ok2
            count += 1
    return count


@kernel
def _position_meeting(axes, points, wrist0, wrist, qs, exact):
    """Joints 1–3 placing the wrist point ``wrist0`` at ``wrist``, axes 1 and 2 meeting."""
    h1, h2, h3 = axes[0], axes[1], axes[2]
    o3 = points[2]
    s = _meeting(axes[0], points[0], axes[1], points[1])
    reach = wrist - s
    third = np.empty(2)
    at3 = np.empty(3)
    pairs = np.empty((2, 2))
    n3 = sp3(h3, wrist0 - o3, s - o3, np.sqrt(_dot(reach, reach)), third)
    ok3 = n3 != 0
    count = 0
    for j in range(2):
        _about(h3, o3, third[j], wrist0, at3)
        _, ok12 = sp2(h2, at3 - s, h1, reach, pairs)
        for i in range(2):
            qs[count, 0], qs[count, 1], qs[count, 2] = -pairs[i, 1], pairs[i, 0], third[j]
            exact[count] = ok3 and ok12
            count += 1
    return count


@kernel
def _spherical_wrist(family, axes, points, tip0, target, out, exact, singular):
    """:func:`solve_6r` for the two spherical-wrist families."""
    wrist0 = _meeting(axes[3], points[3], axes[4], points[4])
    motion = _mm(target[:3, :3], tip0[:3, :3].T)
    wrist = target[:3, 3] + _mv(motion, wrist0 - tip0[:3, 3])
    qs = np.empty((4, 3))
    ok = np.empty(4, dtype=np.bool_)
    if family == WRIST_PARALLEL:
        n = _position_parallel(axes, points, wrist0, wrist, qs, ok)
    else:
        n = _position_meeting(axes, points, wrist0, wrist, qs, ok)
    r = np.empty((3, 3))
    arm = np.empty((3, 3))
    count = 0
    for i in range(n):
        arm[:] = np.eye(3)
        for k in range(3):
            _rot_matrix(axes[k], qs[i, k], r)
            arm = _mm(arm, r)
        count = _wrist(axes, _mm(arm.T, motion), qs[i], out, count, ok[i], exact, singular)
    return count


@kernel
def _three_parallel(axes, points, tip0, target, out, exact, singular):
    """:func:`solve_6r` for axes 2 ∥ 3 ∥ 4 with axes 5 and 6 meeting."""
    h1, h, h5, h6 = axes[0], axes[1], axes[4], axes[5]
    o1, o2, o3, o4 = points[0], points[1], points[2], points[3]
    # the meeting point of axes 5 and 6, where it is at zero and where the target puts it
    meet0 = _meeting(axes[4], points[4], axes[5], points[5])
    motion = _mm(target[:3, :3], tip0[:3, :3].T)
    meet = target[:3, 3] + _mv(motion, meet0 - tip0[:3, 3])
    across = _cross(h, h1 if abs(_dot(h, h1)) < 0.9 else h5)
    across /= np.sqrt(_dot(across, across))
    first = np.empty(2)
    fifth = np.empty(2)
    third = np.empty(2)
    r1 = np.empty((3, 3))
    r5 = np.empty((3, 3))
    r6 = np.empty((3, 3))
    m1 = np.empty(3)
    at3 = np.empty(3)
    n1 = sp4(h, h1, meet - o1, _dot(h, meet0 - o1), first)
    ok1 = n1 != 0
    count = 0
    for i in range(2):
        q1 = -first[i]
        _rot_matrix(h1, q1, r1)
        rest = _mm(r1.T, motion)  # = rot(h, q2 + q3 + q4) R5 R6
        n5 = sp4(h, h5, h6, _dot(h, _mv(rest, h6)), fifth)
        ok5 = n5 != 0
        for j in range(2):
            q5 = fifth[j]
            _rot_matrix(h5, q5, r5)
            back = _mv(r5.T, h)
            off = _cross(back, h6)
            aligned = _dot(off, off) < SINGULAR * SINGULAR  # axes 6 and 2–4 line up
            q6m, ok6 = sp1(h6, back, _mv(rest.T, h))
            q6 = -q6m
            _rot_matrix(h6, q6, r6)
            w = _mm(r5, r6)
            t, okt = sp1(h, across, _mv(rest, _mv(w.T, across)))
            _about(h1, o1, -q1, meet, m1)
            moved = np.empty(3)
            _rot(h, t, meet0 - o4, moved)
            o4t = m1 - moved  # where joints 2 and 3 must put axis 4's point
            target23 = o4t - o2
            n3 = sp3(h, o4 - o3, o2 - o3, np.sqrt(_dot(target23, target23)), third)
            ok3 = n3 != 0
            for m in range(2):
                q3 = third[m]
                _about(h, o3, q3, o4, at3)
                q2, ok2 = sp1(h, at3 - o2, target23)
                out[count, 0], out[count, 1], out[count, 2] = q1, q2, q3
                out[count, 3], out[count, 4], out[count, 5] = t - q2 - q3, q5, q6
                exact[count] = ok1 and ok5 and ok6 and okt and ok3 and ok2
                singular[count] = aligned
                count += 1
    return count


@kernel
def solve_6r(family, axes, points, tip0, target, out, exact, singular):
    """Every closed-form solution of a six-joint chain of ``family`` for a target pose.

    Args:
        family: :data:`WRIST_PARALLEL`, :data:`WRIST_MEETING` or :data:`THREE_PARALLEL`.
        axes: (6, 3) unit joint axes at the zero configuration, in the base frame.
        points: (6, 3) a point on each axis at zero [m].
        tip0: (4, 4) the tip's placement at zero.
        target: (4, 4) the target placement of the tip.
        out: (:data:`MAX_SOLUTIONS`, 6) receives the joint angles [rad], each up to
            whole turns (joint 4 of :data:`THREE_PARALLEL`, ``t − q2 − q3``, can
            pass ±2π; :func:`polished` turns them into the box).
        exact: (:data:`MAX_SOLUTIONS`,) receives whether each row meets the target
            exactly; a False row is the least-squares answer of its branch (the
            target is out of reach there).
        singular: (:data:`MAX_SOLUTIONS`,) receives whether each row is at a wrist
            singularity, where two axes line up and the row stands for a
            one-parameter family of solutions.

    Returns:
        How many rows were written.
    """
    if family == THREE_PARALLEL:
        return _three_parallel(axes, points, tip0, target, out, exact, singular)
    return _spherical_wrist(family, axes, points, tip0, target, out, exact, singular)


@kernel
def _rigid_inverse(m):
    """The inverse of a rigid motion (4 × 4)."""
    out = np.eye(4)
    out[:3, :3] = m[:3, :3].T
    out[:3, 3] = -_mv(m[:3, :3].T, m[:3, 3])
    return out


@kernel
def _held_lines(held, angle, axes, points, tip0, backwards, sub_axes, sub_points):
    """The six lines left with joint ``held`` at ``angle``, read backwards if asked; their tip0.

    The joints after the held one turn with it (as in
    :meth:`pinik.model.families.Lines.holding`); read backwards, the lines are
    put in the tip's frame at zero (:meth:`~pinik.model.families.Lines.reversed`).
    """
    turn = np.empty((3, 3))
    _rot_matrix(axes[held], angle, turn)
    pivot = points[held]
    k = 0
    for j in range(7):
        if j == held:
            continue
        if j < held:
            sub_axes[k] = axes[j]
            sub_points[k] = points[j]
        else:
            sub_axes[k] = _mv(turn, axes[j])
            sub_points[k] = pivot + _mv(turn, points[j] - pivot)
        k += 1
    tip = np.eye(4)
    tip[:3, :3] = _mm(turn, tip0[:3, :3])
    tip[:3, 3] = pivot + _mv(turn, tip0[:3, 3] - pivot)
    if not backwards:
        return tip
    inverse = _rigid_inverse(tip)
    r, t = inverse[:3, :3], inverse[:3, 3]
    a = sub_axes.copy()
    p = sub_points.copy()
    for j in range(6):
        sub_axes[j] = _mv(r, a[5 - j])
        sub_points[j] = _mv(r, p[5 - j]) + t
    return inverse


@kernel
def sweep_7r(family, backwards, held, axes, points, tip0, target, angles, out, exact, branch):
    """Closed-form solutions of a seven-joint chain, joint ``held`` swept over ``angles``.

    Args:
        family: the family of the six joints left, whatever the held joint's angle.
        backwards: the family is that of the six joints read from the tip.
        held: the swept joint (0-based).
        axes: (7, 3) the seven joints' axes at zero, as in :func:`solve_6r`.
        points: (7, 3) a point on each axis [m].
        tip0: (4, 4) the tip's placement at zero.
        target: (4, 4) the target placement of the tip.
        angles: the held joint's angles [rad].
        out: (len(angles) · :data:`MAX_SOLUTIONS`, 7) receives the joint angles.
        exact: receives whether each row meets the target exactly.
        branch: receives each row's branch of the six-joint solution (0 to 7); rows
            of one branch at neighbouring angles lie on one curve of solutions
            unless the branch passes a singularity between them.

    Returns:
        How many rows were written.
    """
    sub_axes = np.empty((6, 3))
    sub_points = np.empty((6, 3))
    rows = np.empty((MAX_SOLUTIONS, 6))
    ok = np.empty(MAX_SOLUTIONS, dtype=np.bool_)
    singular = np.empty(MAX_SOLUTIONS, dtype=np.bool_)
    inverse = _rigid_inverse(target)
    count = 0
    for angle in angles:
        tip = _held_lines(held, angle, axes, points, tip0, backwards, sub_axes, sub_points)
        goal = inverse if backwards else target
        n = solve_6r(family, sub_axes, sub_points, tip, goal, rows, ok, singular)
        for i in range(n):
            k = 0
            for j in range(7):
                if j == held:
                    out[count, j] = angle
                    continue
                out[count, j] = -rows[i, 5 - k] if backwards else rows[i, k]
                k += 1
            exact[count] = ok[i]
            branch[count] = i
            count += 1
    return count


@kernel
def _goal_pose(goal):
    """The pose a pose target's ``goal`` (:mod:`pinik.kernels.layout`) asks of the tip (4 × 4)."""
    pose = np.eye(4)
    for i in range(3):
        pose[i, 3] = goal[GOAL_POSITION + i]
        for j in range(3):
            pose[i, j] = goal[GOAL_ROTATION + 3 * i + j]
    return pose


@kernel
def _into_box(row, box):
    """Turn each joint of ``row`` (in place) by whole turns into ``box``; False if one cannot be.

    A periodic joint goes into the box's turn around its centre; a bounded one
    keeps its angle if that is inside its bounds, else takes the lowest turn of
    it above the lower bound (whatever the angle's magnitude).
    """
    two_pi = 2.0 * np.pi
    for j in range(row.shape[0]):
        if box[j, BOX_PERIODIC] > 0.5:
            c = box[j, BOX_CENTER]
            row[j] = c + np.mod(row[j] - c + np.pi, two_pi) - np.pi
            continue
        low, high = box[j, BOX_LOWER], box[j, BOX_UPPER]
        if low <= row[j] <= high:
            continue
        turned = row[j] + two_pi * np.ceil((low - row[j]) / two_pi)
        if turned > high:
            return False
        row[j] = turned
    return True


@kernel
def polished(problem, rows, out, status, perr, oerr, cost):
    """``rows`` turned into a chain problem's box and polished there; how many were kept.

    Args:
        problem: the chain's kernel arrays (links, axes, box, goal, opts), as
            the compiled searches read them.
        rows: (m, dof) joint angles [rad], e.g. closed-form answers.
        out: (m, dof) receives the rows that a turn of each joint brings inside the
            box (the others are left out), each polished by Levenberg-Marquardt
            (:func:`pinik.kernels.descent.lm`).
        status: receives each kept row's local search status (1: within the tolerances).
        perr: receives each kept row's position error [m].
        oerr: receives each kept row's orientation error [rad].
        cost: receives each kept row's objective ``perr + α · oerr`` (the
            objective of the geodesic metric; the Euler metric's is measured apart).

    The kept rows come best first (:func:`_best_first`).
    """
    box = problem[2]
    alpha = problem[4][ALPHA]
    work = make_work(box.shape[0], problem[1].shape[0])
    count = 0
    for i in range(rows.shape[0]):
        x = out[count]
        x[:] = rows[i]
        if not _into_box(x, box):
            continue
        st, pe, oe, _ = lm(x, problem, work)
        status[count], perr[count], oerr[count] = st, pe, oe
        cost[count] = pe + alpha * oe
        count += 1
    _best_first(out, status, perr, oerr, cost, count, box)
    return count


@kernel
def _rank(status, cost, middle, i):
    """The sort key of answer i: reached first, then cost to 1e-12, then nearness to the middle."""
    return (0 if status[i] == 1 else 1, np.round(cost[i] / COST_RESOLUTION), middle[i])


@kernel
def _best_first(out, status, perr, oerr, cost, n, box):
    """Sort the first ``n`` answers in place: reached first, by cost, ties nearest the middle.

    Costs count to :data:`COST_RESOLUTION` (exact answers differ by rounding);
    the middle of the box is its centre for periodic joints, the middle of the
    limits for the others. The order of pinik's results does not then hang on
    rounding.
    """
    two_pi = 2.0 * np.pi
    middle = np.empty(n)
    for i in range(n):
        d2 = 0.0
        for j in range(out.shape[1]):
            if box[j, BOX_PERIODIC] > 0.5:
                d = out[i, j] - box[j, BOX_CENTER]
                d = d - two_pi * np.floor((d + np.pi) / two_pi)
            else:
                d = out[i, j] - 0.5 * (box[j, BOX_LOWER] + box[j, BOX_UPPER])
            d2 += d * d
        middle[i] = d2
    row = np.empty(out.shape[1])
    for i in range(1, n):  # insertion sort: a handful of answers
        j = i
        while j > 0 and _rank(status, cost, middle, j) < _rank(status, cost, middle, j - 1):
            row[:] = out[j]
            out[j] = out[j - 1]
            out[j - 1] = row
            status[j], status[j - 1] = status[j - 1], status[j]
            perr[j], perr[j - 1] = perr[j - 1], perr[j]
            oerr[j], oerr[j - 1] = oerr[j - 1], oerr[j]
            cost[j], cost[j - 1] = cost[j - 1], cost[j]
            middle[j], middle[j - 1] = middle[j - 1], middle[j]
            j -= 1


@kernel
def answers(links, axes, box, goal, opts, lines, out, status, perr, oerr, cost, degenerate):
    """The closed-form answers of a six-joint chain's pose goal, polished in its box.

    Args:
        links: the chain's joint placements (:mod:`pinik.kernels.layout`).
        axes: the chain's joint axes.
        box: the search box (dof, 4).
        goal: the pose goal.
        opts: the local search's options.
        lines: (family, backwards, axes, points, tip0): the family of
            :func:`solve_6r`, whether it solves the chain read from the tip, and
            the lines its kernel solves (then the reversed chain's).
        out: receives the answers, as in :func:`polished` (:data:`MAX_SOLUTIONS` rows).
        status: receives each answer's local search status.
        perr: receives each answer's position error [m].
        oerr: receives each answer's orientation error [rad].
        cost: receives each answer's geodesic objective.
        degenerate: (1,) receives whether an answer is singular (it stands for a
            family of solutions, :func:`solve_6r`, of which its one representative
            need not reach the target).

    Returns:
        How many answers were written.
    """
    family, backwards, line_axes, points, tip0 = lines
    pose = _goal_pose(goal)
    rows = np.empty((MAX_SOLUTIONS, 6))
    exact = np.empty(MAX_SOLUTIONS, dtype=np.bool_)
    singular = np.empty(MAX_SOLUTIONS, dtype=np.bool_)
    target = _rigid_inverse(pose) if backwards else pose
    n = solve_6r(family, line_axes, points, tip0, target, rows, exact, singular)
    degenerate[0] = np.any(singular[:n])  # its representative may miss: the family may not
    if backwards:
        rows[:n] = -rows[:n, ::-1].copy()
    return polished((links, axes, box, goal, opts), rows[:n], out, status, perr, oerr, cost)


@kernel
def thin_branches(rows, exact, spacing, keep):
    """Mark, per branch, the exact samples ``spacing`` apart along its curve; how many.

    Args:
        rows: (m, 8, n) the answers at m held angles in ascending order, in fixed branch places.
        exact: (m, 8) which are exact.
        spacing: the joint distance kept between samples [rad] (angles modulo 2π).
        keep: (m, 8) receives True for each kept sample: the first and last of each
            run of exact samples, and between them each one at least ``spacing`` from
            the last kept.
    """
    m, branches, n = rows.shape
    two_pi = 2.0 * np.pi
    count = 0
    for b in range(branches):
        have = False
        anchor = 0
        for i in range(m):
            keep[i, b] = False
            if not exact[i, b]:
                have = False
                continue
            last = i + 1 == m or not exact[i + 1, b]
            far = True
            if have:
                d2 = 0.0
                for j in range(n):
                    d = rows[i, b, j] - rows[anchor, b, j]
                    d = d - two_pi * np.floor((d + np.pi) / two_pi)
                    d2 += d * d
                far = d2 >= spacing * spacing
            if far or last:
                keep[i, b] = True
                count += 1
                anchor = i
                have = True
    return count


@kernel
def fit_box(rows, box, inside):
    """Turn each row (in place) into ``box`` by whole turns; ``inside`` says which could be.

    Args:
        rows: (m, dof) joint angles [rad].
        box: the box (dof, 4) in the kernels' layout.
        inside: (m,) receives True for the rows now inside the box.
    """
    for i in range(rows.shape[0]):
        inside[i] = _into_box(rows[i], box)
