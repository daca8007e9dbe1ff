"""Compiled Levenberg-Marquardt on a target's residual, inside a joint box.

Damped normal equations ``(JᵀJ + λ(diag JᵀJ + ε)) δ = −Jᵀe``, a step kept only
when it lowers the residual, bounded joints clamped to their limits (held there
when the step pushes against them) and periodic joints wrapped into one turn.
"""

from typing import NamedTuple

import numpy as np

from pinik.kernels.jit import kernel
from pinik.kernels.kinematics import fk, jacobian, residual, residual_jacobian
from pinik.kernels.layout import (
    BOX_CENTER,
    BOX_LOWER,
    BOX_PERIODIC,
    BOX_UPPER,
    DAMPING,
    MAX_ITERATIONS,
    MAX_ROWS,
    TOL_ORIENTATION,
    TOL_POSITION,
    WEIGHT,
)

_PI = np.pi
_TWO_PI = 2.0 * np.pi


@kernel
def project(theta, box):
    """Clamp bounded joints into the box and wrap periodic joints into their window."""
    for j in range(theta.shape[0]):
        if box[j, BOX_PERIODIC] > 0.5:
            c = box[j, BOX_CENTER]
            theta[j] = c + (theta[j] - c + _PI) % _TWO_PI - _PI
        elif theta[j] < box[j, BOX_LOWER]:
            theta[j] = box[j, BOX_LOWER]
        elif theta[j] > box[j, BOX_UPPER]:
            theta[j] = box[j, BOX_UPPER]


@kernel
def solve_spd(A, b, x, n):
    """Solve A x = b for symmetric positive definite A (n × n) by Cholesky; A is overwritten."""
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if s <= 0.0:
            return False
        d = np.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= A[i, k] * A[j, k]
            A[i, j] = t / d
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= A[i, k] * x[k]
        x[i] = t / A[i, i]
    for i in range(n - 1, -1, -1):
        t = x[i]
        for k in range(i + 1, n):
            t -= A[k, i] * x[k]
        x[i] = t / A[i, i]
    return True


@kernel
def damped_step(theta, box, Jr, e, m, lam, A, g, dq, A0, g0, free):
    """The Levenberg-Marquardt step dq of residual e (m rows) with Jacobian Jr at ``theta``.

    Solves ``(JᵀJ + λ(diag JᵀJ + ε)) dq = −Jᵀe``; a bounded joint resting on a
    limit that the step pushes against is held there (``free`` 0) and the step
    solved again for the others. Returns False when the matrix is not positive
    definite (the caller raises the damping).
    """
    n = box.shape[0]
    for a in range(n):
        s = 0.0
        for i in range(m):
            s += Jr[i, a] * e[i]
        g0[a] = -s
        for b in range(a + 1):
            s = 0.0
            for i in range(m):
                s += Jr[i, a] * Jr[i, b]
            A0[a, b] = s
            A0[b, a] = s
    for a in range(n):
        A0[a, a] += lam * (A0[a, a] + 1e-6)
        free[a] = 1.0
    for _ in range(3):
        for a in range(n):
            g[a] = g0[a] * free[a]
            for b in range(n):
                A[a, b] = A0[a, b] * free[a] * free[b]
            if free[a] == 0.0:
                A[a, a] = 1.0
        if not solve_spd(A, g, dq, n):
            return False
        changed = False
        for a in range(n):
            if free[a] == 1.0 and box[a, BOX_PERIODIC] < 0.5:
                if (theta[a] <= box[a, BOX_LOWER] and dq[a] < 0.0) or (
                    theta[a] >= box[a, BOX_UPPER] and dq[a] > 0.0
                ):
                    free[a] = 0.0
                    changed = True
        if not changed:
            break
    return True


@kernel
def _squared_norm(e, m):
    """The sum of the squares of the first ``m`` entries of ``e``."""
    s = 0.0
    for i in range(m):
        s += e[i] * e[i]
    return s


@kernel
def lm(theta, problem, work):
    """Levenberg-Marquardt on the target residual from ``theta`` (modified in place).

    Steps that leave the box are clamped (bounded joints) or wrapped (periodic
    joints); a step is kept only if it lowers the squared residual, otherwise the
    damping grows. Once within 1000 tolerances of a solution the iteration limit
    grows fivefold: near singular solutions convergence is only linear. Returns
    (status, position error, orientation error, iterations) with status 1 when
    both tolerances are met, 0 when the search stalled.
    """
    links, axes, box, goal, opts = problem
    n = box.shape[0]
    tol_p, tol_o, weight = opts[TOL_POSITION], opts[TOL_ORIENTATION], opts[WEIGHT]
    max_iter = int(opts[MAX_ITERATIONS])
    lam = opts[DAMPING]
    R, p, origins, zaxes, J, Jr, e, tmp3, tmp33, A, g, dq, trial, e2, w3, A0, g0, free = work
    fk(theta, links, axes, R, p, origins, zaxes)
    m, perr, oerr = residual(R, p, goal, weight, e, tmp3, tmp33)
    cost = _squared_norm(e, m)
    have_jac = False
    it = 0
    limit = max_iter
    while it < limit:
        if perr <= tol_p and oerr <= tol_o:
            return 1, perr, oerr, it
        if limit == max_iter and perr <= 1e3 * tol_p and oerr <= 1e3 * tol_o:
            # close to a solution but converging slowly (a singular one): allow more steps
            limit = 5 * max_iter
        if not have_jac:
            jacobian(p, origins, zaxes, axes, J)
            residual_jacobian(R, tmp3, goal, weight, J, Jr, tmp33)
            have_jac = True
        it += 1
        if not damped_step(theta, box, Jr, e, m, lam, A, g, dq, A0, g0, free):
            lam *= 10.0
            continue
        for a in range(n):
            trial[a] = theta[a] + dq[a]
        project(trial, box)
        fk(trial, links, axes, R, p, origins, zaxes)
        m2, perr2, oerr2 = residual(R, p, goal, weight, e2, w3, tmp33)
        cost2 = _squared_norm(e2, m2)
        if cost2 < cost:
            for a in range(n):
                theta[a] = trial[a]
            for i in range(m2):
                e[i] = e2[i]
            tmp3[0], tmp3[1], tmp3[2] = w3[0], w3[1], w3[2]
            cost, perr, oerr = cost2, perr2, oerr2
            have_jac = False
            lam = max(lam * 0.3, 1e-9)
        else:
            lam *= 6.0
            if lam > 1e8:
                break
    if perr <= tol_p and oerr <= tol_o:
        return 1, perr, oerr, it
    return 0, perr, oerr, it


class Work(NamedTuple):
    """Scratch arrays of one Levenberg-Marquardt search (made once per batch: :func:`make_work`)."""

    R: np.ndarray  # tip rotation (3, 3)
    p: np.ndarray  # tip position (3,)
    origins: np.ndarray  # joint origins (joints, 3)
    zaxes: np.ndarray  # world joint axes (joints, 3)
    J: np.ndarray  # tip Jacobian (6, dof)
    Jr: np.ndarray  # residual Jacobian (MAX_ROWS, dof)
    e: np.ndarray  # residual (MAX_ROWS,)
    tmp3: np.ndarray  # rotation vector / tilted axis of the residual (3,)
    tmp33: np.ndarray  # (3, 3) scratch
    A: np.ndarray  # normal matrix with held joints (dof, dof)
    g: np.ndarray  # right-hand side with held joints (dof,)
    dq: np.ndarray  # step (dof,)
    trial: np.ndarray  # trial configuration (dof,)
    e2: np.ndarray  # trial residual (MAX_ROWS,)
    w3: np.ndarray  # trial rotation vector (3,)
    A0: np.ndarray  # damped normal matrix (dof, dof)
    g0: np.ndarray  # −Jᵀe (dof,)
    free: np.ndarray  # 1.0 for joints the step moves, 0.0 for joints held at a limit (dof,)


@kernel
def make_work(n, rows):
    """Scratch arrays of one Levenberg-Marquardt search: n degrees of freedom, ``rows`` joints."""
    return Work(
        np.empty((3, 3)),
        np.empty(3),
        np.empty((rows, 3)),
        np.empty((rows, 3)),
        np.empty((6, n)),
        np.empty((MAX_ROWS, n)),
        np.empty(MAX_ROWS),
        np.empty(3),
        np.empty((3, 3)),
        np.empty((n, n)),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(MAX_ROWS),
        np.empty(3),
        np.empty((n, n)),
        np.empty(n),
        np.empty(n),
    )
