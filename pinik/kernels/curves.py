"""The curve of solutions through a redundant chain's solution, and the joint distances on it.

When a chain has one joint more than its target constrains, its solutions form
curves; the several-solutions search walks along them (:func:`walk_starts`).
The distances it measures (:func:`joint_distance`, periodic joints the short way
round, :func:`wrap`) are those of :meth:`pinik.core.box.Box.distance`, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from pinik.kernels.descent import project
from pinik.kernels.jit import kernel
from pinik.kernels.kinematics import residual_and_jacobian, task_rank
from pinik.kernels.layout import BOX_PERIODIC, MAX_ROWS, WEIGHT

_PI = np.pi
_TWO_PI = 2.0 * np.pi


@kernel
def wrap(t):
    """``(t + π) % 2π − π`` with Python's float modulo, bit for bit.

    The division is skipped when t + π already lies in [0, 2π) (then the modulo is t + π).
    """
    a = t + _PI
    if 0.0 <= a < _TWO_PI:
        return a - _PI
    return a % _TWO_PI - _PI


@kernel
def pairwise_sum(v, n):
    """Sum of ``v[:n]`` in numpy's pairwise order (``np.add.reduce``; n ≤ 128), bit for bit."""
    if n < 8:
        s = 0.0
        for i in range(n):
            s += v[i]
        return s
    r0, r1, r2, r3, r4, r5, r6, r7 = v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]
    i = 8
    while i + 8 <= n:
        r0 += v[i]
        r1 += v[i + 1]
        r2 += v[i + 2]
        r3 += v[i + 3]
        r4 += v[i + 4]
        r5 += v[i + 5]
        r6 += v[i + 6]
        r7 += v[i + 7]
        i += 8
    s = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        s += v[i]
        i += 1
    return s


@kernel
def joint_distance(x, m, periodic, squares):
    """``Box.distance(m, x)``: periodic coordinates the short way round, summed as numpy does."""
    d = x.shape[0]
    for c in range(d):
        t = x[c] - m[c]
        if periodic[c]:
            t = wrap(t)
        squares[c] = t * t
    return math.sqrt(pairwise_sum(squares, d))


@kernel
def walk_starts(problem, x, step, away, has_away, out):
    """Start points one ``step`` along a curve of solutions through the solution ``x``.

    When the chain has one joint more than the target constrains (a 7-joint arm
    and a pose, a 6-joint arm and an upright target), the solutions through a
    regular solution form a curve whose tangent is the null vector of the
    residual's Jacobian. The starts are ``x ± step·t`` (projected into the box);
    with ``has_away`` the one nearer ``away`` (the minimum the walk came from) is
    left out. ``out`` (2, d) receives them. Returns how many (0: no curve here, or
    a singular point, or another number of free joints).
    """
    links, axes, box, goal, opts = problem
    d = x.shape[0]
    if d - task_rank(goal) != 1:
        return 0
    e = np.empty(MAX_ROWS)
    J = np.empty((MAX_ROWS, d))
    m, _, _ = residual_and_jacobian(x, links, axes, goal, opts[WEIGHT], e, J)
    _, S, Vt = np.linalg.svd(J[:m])
    if S[d - 2] <= 1e-9 * S[0]:
        return 0
    periodic = np.empty(d, dtype=np.bool_)
    for j in range(d):
        periodic[j] = box[j, BOX_PERIODIC] > 0.5
    squares = np.empty(d)
    count = 0
    near = np.inf
    for sign in (1.0, -1.0):
        for j in range(d):
            out[count, j] = x[j] + sign * step * Vt[d - 1, j]
        project(out[count], box)
        if not has_away:
            count += 1
            continue
        dist = joint_distance(out[count], away, periodic, squares)
        if count == 0:
            near = dist
            count = 1
        elif dist < near:
            return 1  # the first start leads away
        else:
            out[0, :] = out[1]
            return 1
    return count


@kernel
def minor_det(J, m, skip, A):
    """Determinant of the m × m matrix of ``J[:m]`` without column ``skip`` (LU, partial pivots)."""
    c = 0
    for j in range(m + 1):
        if j == skip:
            continue
        for i in range(m):
            A[i, c] = J[i, j]
        c += 1
    det = 1.0
    for k in range(m):
        p = k
        for i in range(k + 1, m):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        if A[p, k] == 0.0:
            return 0.0
        if p != k:
            for j in range(m):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            det = -det
        det *= A[k, k]
        for i in range(k + 1, m):
            f = A[i, k] / A[k, k]
            for j in range(k + 1, m):
                A[i, j] -= f * A[k, j]
    return det


@kernel
def walk_rows(problem, X, step, out):
    """:func:`walk_starts` from each row of ``X`` (m, d) (no ``away``), in one call.

    ``out`` (2m, d) receives the starts of every row one after another; returns
    how many rows it holds. Where the residual has d − 1 rows, the tangent is
    the Jacobian's vector of signed minors (its null vector; its norm is the
    product of the singular values σ), taken when it shows the Jacobian
    regular by :func:`walk_starts`' test (σ_min > 10⁻⁹ σ_max follows from
    ‖minors‖ > 10⁻⁹ ‖J‖_F^(d−1)), else :func:`walk_starts` decides with the
    SVD. The tangent's sign makes its largest entry positive; the start along
    it comes first.
    """
    links, axes, box, goal, opts = problem
    n, d = X.shape
    one = np.empty((2, d))
    e = np.empty(MAX_ROWS)
    J = np.empty((MAX_ROWS, d))
    A = np.empty((d, d))
    t = np.empty(d)
    count = 0
    curve = d - task_rank(goal) == 1
    for r in range(n):
        x = X[r]
        k = -1
        if curve:
            m, _, _ = residual_and_jacobian(x, links, axes, goal, opts[WEIGHT], e, J)
            if m == d - 1:
                frob = 0.0
                for i in range(m):
                    for j in range(d):
                        frob += J[i, j] * J[i, j]
                size = 0.0
                for j in range(d):
                    t[j] = (-1.0) ** j * minor_det(J, m, j, A)
                    size += t[j] * t[j]
                size = math.sqrt(size)
                if size > 1e-9 * math.sqrt(frob) ** (d - 1):
                    big = 0
                    for j in range(d):
                        if abs(t[j]) > abs(t[big]):
                            big = j
                    scale = step / size if t[big] > 0 else -step / size
                    for sign in range(2):
                        f = scale if sign == 0 else -scale
                        for j in range(d):
                            one[sign, j] = x[j] + f * t[j]
                        project(one[sign], box)
                    k = 2
        if k < 0:
            k = walk_starts(problem, x, step, x, False, one)
        for s in range(k):
            out[count, :] = one[s]
            count += 1
    return count


@kernel
def slide(links, axes, goal, weight, lower, upper, periodic, x, ref, iterations):
    """Move the solution ``x`` (in place) along the solution set towards ``ref``.

    Each step is ``δ = −J⁺e + (I − J⁺J)(ref − x)``: the Gauss-Newton correction
    of the residual plus the part of the way to ``ref`` that does not disturb
    it (``ref − x`` periodic coordinates the short way round, :func:`wrap`).
    Singular values below 10⁻⁶ of the largest are dropped from J⁺. Bounded
    coordinates are clipped into ``[lower, upper]``; periodic ones are left
    unwrapped. Stops after ``iterations`` steps or when neither part moves.
    """
    d = x.shape[0]
    e = np.empty(MAX_ROWS)
    J = np.empty((MAX_ROWS, d))
    pull = np.empty(d)
    for _ in range(iterations):
        m, _, _ = residual_and_jacobian(x, links, axes, goal, weight, e, J)
        U, S, Vt = np.linalg.svd(J[:m].copy(), full_matrices=False)
        r = S.shape[0]
        cut = 1e-6 * max(S[0], 1e-12)
        for j in range(d):
            t = ref[j] - x[j]
            pull[j] = wrap(t) if periodic[j] else t
        correction_sq = 0.0
        pull_sq = 0.0
        step = np.zeros(d)
        for k in range(r):
            if S[k] <= cut:
                continue
            ue = 0.0
            for i in range(m):
                ue += U[i, k] * e[i]
            vp = 0.0
            for j in range(d):
                vp += Vt[k, j] * pull[j]
            c = -ue / S[k]
            for j in range(d):
                step[j] += c * Vt[k, j]
                pull[j] -= vp * Vt[k, j]  # rows of Vt are orthonormal: one at a time
        for j in range(d):
            correction_sq += step[j] * step[j]
            pull_sq += pull[j] * pull[j]
            v = x[j] + step[j] + pull[j]
            if not periodic[j]:
                v = min(max(v, lower[j]), upper[j])
            x[j] = v
        if pull_sq < 1e-18 and correction_sq < 1e-24:
            break


@kernel
def farthest_first(theta, periodic, head):
    """The rows of ``theta`` (m, d) in farthest-first order, and their distances.

    The distance of two rows is their largest coordinate difference (periodic
    coordinates the short way round, :func:`wrap`). The first ``head`` rows
    (at least one) come first, in their order; then, again and again, the row
    farthest from all those before it (the lowest index among equals).

    Returns:
        (m,) the order; (m, m) the distances.
    """
    m, d = theta.shape
    gap = np.zeros((m, m))
    for a in range(m):
        for b in range(a + 1, m):
            g = 0.0
            for j in range(d):
                t = theta[b, j] - theta[a, j]
                if periodic[j]:
                    t = wrap(t)
                g = max(g, abs(t))
            gap[a, b] = g
            gap[b, a] = g
    order = np.empty(m, dtype=np.int64)
    if m == 0:
        return order, gap
    h = min(max(head, 1), m)
    taken = np.zeros(m, dtype=np.bool_)
    near = np.full(m, np.inf)
    for k in range(h):
        order[k] = k
        taken[k] = True
        for b in range(m):
            near[b] = min(near[b], gap[k, b])
    for n in range(h, m):
        best, at = -1.0, -1
        for b in range(m):
            if not taken[b] and near[b] > best:
                best, at = near[b], b
        order[n] = at
        taken[at] = True
        for b in range(m):
            near[b] = min(near[b], gap[at, b])
    return order, gap
