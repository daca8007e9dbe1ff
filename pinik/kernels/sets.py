"""Compiled kinematics and Levenberg-Marquardt of a target set: several frames of one tree.

A tree robot (two arms on a torso, an arm on a mobile base) solved for several
targets at once is several serial chains over one joint vector ``theta``: the
chain to each target frame (:meth:`pinik.Robot.frame_chain`) reads its joints'
columns of ``theta`` and has zero Jacobian columns for the others. A *set
problem* is the tuple

``(links, axes, box, goal, opts, link_start, axis_start, terms)``

* ``links``, ``axes``: every chain's rows (:mod:`pinik.kernels.layout`), one
  after the other; chain c has the rows ``link_start[c]:link_start[c + 1]`` and
  ``axis_start[c]:axis_start[c + 1]``.
* ``box``, ``opts``: as for one chain.
* ``goal`` (K, GOAL_SIZE): one goal per target (term).
* ``terms`` (K, 3) int: the chain of the term's frame, the chain of the frame it
  is measured in (-1: the base frame), the term's first residual row.

A relative term (frame b's placement in frame a's) has the residual of b's
placement ``T_a⁻¹ T_b`` against its goal. Its Jacobian follows from the two
chains' world-aligned Jacobians: ``v = R_aᵀ(v_b − v_a + (p_b − p_a) × ω_a)`` and
``ω = R_aᵀ(ω_b − ω_a)``. The objective is the sum of the terms' ``‖p − p_d‖ +
α·angle`` (geodesic angle or tilt); a local search succeeds when every term is
within the tolerances. The tests hold all of it to Pinocchio and to finite
differences.
"""

from typing import NamedTuple

import numpy as np

from pinik.kernels.descent import damped_step, project
from pinik.kernels.jit import kernel
from pinik.kernels.kinematics import fk, jacobian, repulsion, residual, residual_jacobian
from pinik.kernels.layout import (
    ALPHA,
    DAMPING,
    GOAL_KIND,
    KIND_RANK,
    KIND_ROWS,
    MAX_ITERATIONS,
    TOL_ORIENTATION,
    TOL_POSITION,
    WEIGHT,
)


class SetWork(NamedTuple):
    """Scratch arrays of one set search (:func:`make_set_work`)."""

    Rs: np.ndarray  # each chain's tip rotation (C, 3, 3)
    ps: np.ndarray  # each chain's tip position (C, 3)
    origins: np.ndarray  # joint origins of every chain (A, 3)
    zaxes: np.ndarray  # world joint axes of every chain (A, 3)
    Jc: np.ndarray  # each chain's tip Jacobian (C, 6, dof)
    Jrel: np.ndarray  # a relative term's frame Jacobian (6, dof)
    Rrel: np.ndarray  # a relative term's rotation (3, 3)
    prel: np.ndarray  # a relative term's position (3,)
    Jr: np.ndarray  # stacked residual Jacobian (rows, dof)
    e: np.ndarray  # stacked residual (rows,)
    e2: np.ndarray  # trial residual (rows,)
    w: np.ndarray  # each term's rotation vector / tilted axis (K, 3)
    w2: np.ndarray  # the same at the trial point (K, 3)
    tmp33: np.ndarray  # (3, 3)
    A: np.ndarray  # (dof, dof)
    g: np.ndarray  # (dof,)
    dq: np.ndarray  # (dof,)
    trial: np.ndarray  # (dof,)
    A0: np.ndarray  # (dof, dof)
    g0: np.ndarray  # (dof,)
    free: np.ndarray  # (dof,)


@kernel
def term_rows(goal):
    """Residual rows of each term (its kind's ``rows``) and their total."""
    k = goal.shape[0]
    rows = np.empty(k, dtype=np.int64)
    total = 0
    for i in range(k):
        rows[i] = KIND_ROWS[int(goal[i, GOAL_KIND])]
        total += rows[i]
    return rows, total


@kernel
def set_rank(goal):
    """Rows of the set's residual that constrain the tree (the sum of its kinds' ``rank``)."""
    total = 0
    for i in range(goal.shape[0]):
        total += KIND_RANK[int(goal[i, GOAL_KIND])]
    return total


@kernel
def make_set_work(n, problem):
    """Scratch arrays of a set search with n degrees of freedom."""
    links, axes, box, goal, opts, link_start, axis_start, terms = problem
    c = link_start.shape[0] - 1
    a = axes.shape[0]
    k = goal.shape[0]
    _, m = term_rows(goal)
    return SetWork(
        np.empty((c, 3, 3)),
        np.empty((c, 3)),
        np.empty((a, 3)),
        np.empty((a, 3)),
        np.zeros((c, 6, n)),
        np.empty((6, n)),
        np.empty((3, 3)),
        np.empty(3),
        np.zeros((m, n)),
        np.empty(m),
        np.empty(m),
        np.zeros((k, 3)),
        np.zeros((k, 3)),
        np.empty((3, 3)),
        np.empty((n, n)),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty((n, n)),
        np.empty(n),
        np.empty(n),
    )


@kernel
def set_fk(theta, problem, Rs, ps, origins, zaxes):
    """Every chain's tip placement, joint origins and world axes at ``theta``."""
    links, axes, box, goal, opts, link_start, axis_start, terms = problem
    for c in range(link_start.shape[0] - 1):
        a0, a1 = axis_start[c], axis_start[c + 1]
        fk(
            theta,
            links[link_start[c] : link_start[c + 1]],
            axes[a0:a1],
            Rs[c],
            ps[c],
            origins[a0:a1],
            zaxes[a0:a1],
        )


@kernel
def _relative(Ra, pa, Rb, pb, R, p):
    """Frame b's placement in frame a's: R = R_aᵀ R_b, p = R_aᵀ (p_b − p_a)."""
    dx, dy, dz = pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]
    for i in range(3):
        p[i] = Ra[0, i] * dx + Ra[1, i] * dy + Ra[2, i] * dz
        for j in range(3):
            R[i, j] = Ra[0, i] * Rb[0, j] + Ra[1, i] * Rb[1, j] + Ra[2, i] * Rb[2, j]


@kernel
def set_residual(problem, work, weight, e, w):
    """The stacked residual e of every term from the chains' placements in ``work``.

    Returns (rows, largest position error [m], largest orientation error [rad],
    sum of position errors, sum of orientation errors).
    """
    goal, terms = problem[3], problem[7]
    Rs, ps, Rrel, prel, tmp33 = work.Rs, work.ps, work.Rrel, work.prel, work.tmp33
    m = 0
    pmax, omax, psum, osum = 0.0, 0.0, 0.0, 0.0
    for k in range(goal.shape[0]):
        c, ref, off = terms[k, 0], terms[k, 1], terms[k, 2]
        if ref < 0:
            rows, pe, oe = residual(Rs[c], ps[c], goal[k], weight, e[off:], w[k], tmp33)
        else:
            _relative(Rs[ref], ps[ref], Rs[c], ps[c], Rrel, prel)
            rows, pe, oe = residual(Rrel, prel, goal[k], weight, e[off:], w[k], tmp33)
        m += rows
        pmax = max(pmax, pe)
        omax = max(omax, oe)
        psum += pe
        osum += oe
    return m, pmax, omax, psum, osum


@kernel
def set_jacobian(problem, work, weight):
    """The stacked residual Jacobian ``work.Jr``.

    Call it right after :func:`set_fk` and :func:`set_residual` at the same
    point, with that residual's ``w`` in ``work.w``.
    """
    links, axes, box, goal, opts, link_start, axis_start, terms = problem
    Rs, ps, Jc, Jrel, Rrel, Jr = work.Rs, work.ps, work.Jc, work.Jrel, work.Rrel, work.Jr
    n = box.shape[0]
    for c in range(link_start.shape[0] - 1):
        a0, a1 = axis_start[c], axis_start[c + 1]
        jacobian(ps[c], work.origins[a0:a1], work.zaxes[a0:a1], axes[a0:a1], Jc[c])
    for k in range(goal.shape[0]):
        c, ref, off = terms[k, 0], terms[k, 1], terms[k, 2]
        rows = KIND_ROWS[int(goal[k, GOAL_KIND])]
        if ref < 0:
            residual_jacobian(
                Rs[c], work.w[k], goal[k], weight, Jc[c], Jr[off : off + rows], work.tmp33
            )
            continue
        Ra, pa, pb, Ja, Jb = Rs[ref], ps[ref], ps[c], Jc[ref], Jc[c]
        dx, dy, dz = pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]
        for q in range(n):
            ox, oy, oz = Ja[3, q], Ja[4, q], Ja[5, q]
            # world-aligned relative velocity of b, then in a's axes
            vx = Jb[0, q] - Ja[0, q] + (dy * oz - dz * oy)
            vy = Jb[1, q] - Ja[1, q] + (dz * ox - dx * oz)
            vz = Jb[2, q] - Ja[2, q] + (dx * oy - dy * ox)
            wx, wy, wz = Jb[3, q] - ox, Jb[4, q] - oy, Jb[5, q] - oz
            for i in range(3):
                Jrel[i, q] = Ra[0, i] * vx + Ra[1, i] * vy + Ra[2, i] * vz
                Jrel[3 + i, q] = Ra[0, i] * wx + Ra[1, i] * wy + Ra[2, i] * wz
        residual_jacobian(Rrel, work.w[k], goal[k], weight, Jrel, Jr[off : off + rows], work.tmp33)


@kernel
def set_residual_and_jacobian(theta, problem, weight, e, J):
    """Stacked residual and Jacobian at one configuration (for tests and callers outside the LM).

    Returns (rows, largest position error, largest orientation error).
    """
    work = make_set_work(problem[2].shape[0], problem)
    set_fk(theta, problem, work.Rs, work.ps, work.origins, work.zaxes)
    m, pmax, omax, _, _ = set_residual(problem, work, weight, work.e, work.w)
    set_jacobian(problem, work, weight)
    for i in range(m):
        e[i] = work.e[i]
        for q in range(theta.shape[0]):
            J[i, q] = work.Jr[i, q]
    return m, pmax, omax


@kernel
def set_objective_batch(problem, thetas, known, nknown, gamma, u, out):
    """The set's objective Σ_k (‖p_k − p_d,k‖ + α·angle_k) + r at each row of ``thetas``."""
    box, opts = problem[2], problem[4]
    work = make_set_work(box.shape[0], problem)
    alpha = opts[ALPHA]
    for s in range(thetas.shape[0]):
        set_fk(thetas[s], problem, work.Rs, work.ps, work.origins, work.zaxes)
        _, _, _, psum, osum = set_residual(problem, work, 1.0, work.e, work.w)
        val = psum + alpha * osum
        if nknown > 0:
            val += repulsion(thetas[s], known, nknown, box, gamma, u)
        out[s] = val


@kernel
def set_lm(theta, problem, work):
    """Levenberg-Marquardt on the stacked residual of every term (as :func:`~.descent.lm`).

    Returns (status, largest position error, largest orientation error,
    iterations); status 1 when every term meets both tolerances.
    """
    box, opts = problem[2], problem[4]
    n = box.shape[0]
    tol_p, tol_o, weight = opts[TOL_POSITION], opts[TOL_ORIENTATION], opts[WEIGHT]
    max_iter = int(opts[MAX_ITERATIONS])
    lam = opts[DAMPING]
    e, e2, w, w2, trial = work.e, work.e2, work.w, work.w2, work.trial
    set_fk(theta, problem, work.Rs, work.ps, work.origins, work.zaxes)
    m, perr, oerr, _, _ = set_residual(problem, work, weight, e, w)
    cost = 0.0
    for i in range(m):
        cost += e[i] * e[i]
    have_jac = False
    it = 0
    limit = max_iter
    while it < limit:
        if perr <= tol_p and oerr <= tol_o:
            return 1, perr, oerr, it
        if limit == max_iter and perr <= 1e3 * tol_p and oerr <= 1e3 * tol_o:
            limit = 5 * max_iter
        if not have_jac:
            set_jacobian(problem, work, weight)
            have_jac = True
        it += 1
        if not damped_step(
            theta, box, work.Jr, e, m, lam, work.A, work.g, work.dq, work.A0, work.g0, work.free
        ):
            lam *= 10.0
            continue
        for a in range(n):
            trial[a] = theta[a] + work.dq[a]
        project(trial, box)
        set_fk(trial, problem, work.Rs, work.ps, work.origins, work.zaxes)
        m2, perr2, oerr2, _, _ = set_residual(problem, work, weight, e2, w2)
        cost2 = 0.0
        for i in range(m2):
            cost2 += e2[i] * e2[i]
        if cost2 < cost:
            for a in range(n):
                theta[a] = trial[a]
            e[:m2] = e2[:m2]
            w[:, :] = w2
            cost, perr, oerr = cost2, perr2, oerr2
            have_jac = False
            lam = max(lam * 0.3, 1e-9)
        else:
            # the chains' placements are the trial's now; the Jacobian kept is theta's
            lam *= 6.0
            if lam > 1e8:
                break
    if perr <= tol_p and oerr <= tol_o:
        return 1, perr, oerr, it
    return 0, perr, oerr, it
