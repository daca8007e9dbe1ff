"""One compiled search for two kinds of problem: a serial chain and a target set.

The compiled searches of :mod:`pinik.kernels.mlsl` call the functions here for
the objective, the local search, its scratch arrays, the task's rank and the
walks. Each is resolved when numba compiles the search, from the problem's
type: a chain (:class:`pinik.kernels.Kernel`, five arrays) runs the chain's
kernels (:mod:`~pinik.kernels.kinematics`, :mod:`~pinik.kernels.descent`); a
target set (eight arrays, :mod:`pinik.kernels.sets`) runs the set's. Nothing is
decided at run time: a chain's search runs the same functions as before, called
through one more compiled layer (``scripts/bench_ik.py``: single solutions
unchanged, a UR5 several-solutions search a few per cent slower).
"""

import numpy as np
from numba.extending import overload

from pinik.kernels.curves import walk_starts
from pinik.kernels.descent import lm, make_work
from pinik.kernels.jit import kernel
from pinik.kernels.kinematics import objective_batch, task_rank
from pinik.kernels.sets import make_set_work, set_lm, set_objective_batch, set_rank

_CHAIN = 5


def _is_chain(problem) -> bool:
    return len(problem.types) == _CHAIN


def problem_objective(problem, thetas, known, nknown, gamma, u, out):
    """The objective at each row of ``thetas`` (compiled code only)."""
    raise NotImplementedError


def problem_lm(theta, problem, work):
    """One Levenberg-Marquardt search from ``theta`` (compiled code only)."""
    raise NotImplementedError


def problem_work(n, problem):
    """Scratch arrays of :func:`problem_lm` (compiled code only)."""
    raise NotImplementedError


def problem_rank(problem):
    """Residual rows that constrain the robot; the walks need one free joint (compiled only)."""
    raise NotImplementedError


def problem_sums(problem):
    """True for a set: its end points' objective is the sum over terms (compiled code only).

    A chain's end point has one position and one orientation error, and its
    objective follows from them; a set's local search reports the largest error
    of any term, and its objective (what ranks end points that miss, and so picks
    the closest configuration) is measured again as the sum of the terms'.
    """
    raise NotImplementedError


def problem_walk_starts(problem, x, step, away, has_away, out):
    """Start points along the curve of solutions through ``x`` (compiled code only).

    A chain's come from :func:`pinik.kernels.curves.walk_starts`; a set has none
    (its searches do not walk).
    """
    raise NotImplementedError


@overload(problem_objective)
def _objective(problem, thetas, known, nknown, gamma, u, out):
    if _is_chain(problem):
        return lambda problem, thetas, known, nknown, gamma, u, out: objective_batch(
            problem, thetas, known, nknown, gamma, u, out
        )
    return lambda problem, thetas, known, nknown, gamma, u, out: set_objective_batch(
        problem, thetas, known, nknown, gamma, u, out
    )


@overload(problem_lm)
def _lm(theta, problem, work):
    if _is_chain(problem):
        return lambda theta, problem, work: lm(theta, problem, work)
    return lambda theta, problem, work: set_lm(theta, problem, work)


@overload(problem_work)
def _work(n, problem):
    if _is_chain(problem):
        return lambda n, problem: make_work(n, problem[1].shape[0])
    return lambda n, problem: make_set_work(n, problem)


@overload(problem_rank)
def _rank(problem):
    if _is_chain(problem):
        return lambda problem: task_rank(problem[3])
    return lambda problem: set_rank(problem[3])


@overload(problem_sums)
def _sums(problem):
    if _is_chain(problem):
        return lambda problem: False
    return lambda problem: True


@overload(problem_walk_starts)
def _walk_starts(problem, x, step, away, has_away, out):
    if _is_chain(problem):
        return lambda problem, x, step, away, has_away, out: walk_starts(
            problem, x, step, away, has_away, out
        )
    return lambda problem, x, step, away, has_away, out: 0


@kernel
def lm_batch(problem, thetas, first_only, status, perr, oerr, iters):
    """Run :func:`problem_lm` from every row of ``thetas`` (in place), in order.

    With ``first_only`` the batch stops after the first converged row. Returns
    how many rows were run.
    """
    work = problem_work(problem[2].shape[0], problem)
    count = 0
    for s in range(thetas.shape[0]):
        st, pe, oe, it = problem_lm(thetas[s], problem, work)
        status[s] = st
        perr[s] = pe
        oerr[s] = oe
        iters[s] = it
        count += 1
        if first_only and st == 1:
            break
    return count


@kernel
def objective_rows(problem, thetas, out):
    """:func:`problem_objective` at each row of ``thetas``, without repulsion."""
    none = np.empty((0, thetas.shape[1]))
    problem_objective(problem, thetas, none, 0, 0.0, 1.0, out)
