"""Many targets at once: ``solve_many`` in this process, on every core, in a Pool, or on Dask.

Results come back in target order and are exactly ``solve(robot, targets[i],
seed=seed + i)``. Targets are cut into chunks; single-solution chunks run the
compiled search for all their targets in one call, and a chunk's answers are
packed into arrays where they are solved (no Python object per target on
either side of a process boundary). The answer is a :class:`BatchResult`: a
sequence whose ``result[i]`` is the :class:`~pinik.IKResult` of target i, backed
by arrays (``reached``, ``q``, the errors, the solution counts).

Where the chunks run: on a :class:`pinik.Pool` passed as ``pool=`` (its
processes stay up between batches), on a ``dask.distributed.Client``, in new
processes (``workers=k``), in this process (``workers=1``), or, by default,
where it is fastest: the first chunk is solved here and processes are started
only if they finish the rest sooner, their start-up included
(:func:`pinik.parallel.pool.use_processes`).

Faults: a target that raises gives an :class:`ErrorResult` in its place; a
worker process that dies loses nothing, its chunks run again; Ctrl-C returns
what is done (``None`` for the rest) and the workers print no tracebacks. With
``checkpoint=folder`` every finished chunk is written there as an ``.npz`` file
as it arrives, and a later call with the same arguments resumes from them. The
folder is keyed by a digest of everything that determines the answers (the
model's chain, tip and base, the targets, the settings, the seed and the solve
options, and the collision geometry when collisions are checked); a folder made
for other work is refused with :class:`~pinik.CheckpointMismatchError` instead
of handing back its answers.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from pinik import kernels
from pinik.batch.checkpoint import Checkpoint, batch_key, file_digest, saved_chunk_size
from pinik.batch.result import FIRST_STOPS, STATS_COLUMNS, BatchResult, ErrorResult, pack
from pinik.core.box import Box
from pinik.core.checks import check_count, check_flag, check_seed
from pinik.core.errors import InvalidArgumentError, PinikError
from pinik.core.kinds import TargetKind
from pinik.core.progress import Progress
from pinik.ik.analytic import exact_rows
from pinik.ik.local import ChainProblem, kernel_options, no_hints, polished, search_arguments
from pinik.ik.options import AUTO, GLOBAL_SEARCH, CollisionOptions, SolveOptions, mode_options
from pinik.ik.problems import check_target
from pinik.ik.result import IKResult
from pinik.ik.settings import Settings
from pinik.ik.solve import SETTINGS_OPTIONS, CheckedOptions, check_solve_options, solve
from pinik.ik.targets import Target, Targets
from pinik.kernels import layout
from pinik.model.robot import Robot
from pinik.parallel.pool import IN_FLIGHT, Pool, Slots, run_chunks, slot_arrays
from pinik.search.minimize import Minimum

if TYPE_CHECKING:
    from pinik.collision.world import Obstacle

__all__ = ["BatchResult", "ErrorResult", "solve_many"]


# ------------------------------------------------------------ chunks (any process)
def first_chunk(
    robot: Robot, goals: np.ndarray, seeds: np.ndarray, settings: Settings, exact: bool = False
) -> dict:
    """Compiled single-solution searches for the ``goals`` rows, packed (runs in any process).

    Row i is ``solve(robot, target_i, seed=seeds[i])`` with ``settings``: with
    ``exact`` (the robot's closed form answers poses), pose rows get their best
    closed-form answer (:func:`exact_chunk`); the rows beyond the robot's reach
    bound get :func:`solve`'s answer (its short search for the closest
    configuration), the others one compiled search for all (:func:`searched_chunk`).
    """
    if exact:
        return exact_chunk(robot, goals, seeds, settings)
    return _first_searched(robot, goals, seeds, settings, GLOBAL_SEARCH)


def _first_searched(
    robot: Robot, goals: np.ndarray, seeds: np.ndarray, settings: Settings, method: str
) -> dict:
    """:func:`first_chunk` by search: rows beyond reach by ``solve(method=method)``."""
    bound = robot.chain.reach_bound
    positions = goals[:, layout.GOAL_POSITION : layout.GOAL_ROTATION]
    far = np.array([bound.beyond(p) > settings.tolerance for p in positions], dtype=bool)
    if not far.any():
        return searched_chunk(robot, goals, seeds, settings)
    out = _packed(robot, len(goals))
    near = ~far
    if near.any():
        part = searched_chunk(robot, goals[near], seeds[near], settings)
        for name in ("reached", "counts", "q", "numbers", "stats", "stop"):
            out[name][near] = part[name]
    targets = Targets(goals[far])
    for j, i in enumerate(np.flatnonzero(far).tolist()):
        res = solve(robot, targets[j], seed=int(seeds[i]), preset=settings, method=method)
        best, stats = res.best, res.stats
        out["q"][i] = best.q
        out["numbers"][i] = (
            best.position_error,
            best.orientation_error,
            best.cost,
            float(best.reached),
        )
        out["stats"][i] = (*stats[:4], stats.elapsed, 0)
        out["stop"][i] = FIRST_STOPS.index(stats.stop_reason)
    return out


def exact_chunk(robot: Robot, goals: np.ndarray, seeds: np.ndarray, settings: Settings) -> dict:
    """:func:`first_chunk` with the closed form: pose rows it reaches from it, the rest searched.

    Row i is still ``solve(robot, target_i, seed=seeds[i])``: its closed-form
    answer (:func:`pinik.ik.analytic.exact_rows`, the kernel call ``solve`` makes),
    or, where that reaches nothing (out of reach) or the row is no pose, the
    search's (:func:`first_chunk` of those rows, or ``solve`` itself).
    """
    n = len(goals)
    poses = goals[:, layout.GOAL_KIND] == TargetKind.POSE.value
    start = time.perf_counter()
    x, reached, perr, oerr, cost, answered, hits = exact_rows(robot, goals[poses], settings)
    per_row = (time.perf_counter() - start) / max(int(poses.sum()), 1)
    rest = np.ones(n, dtype=bool)
    rest[np.flatnonzero(poses)[reached]] = False
    if rest.all():
        out = _first_searched(robot, goals, seeds, settings, AUTO)
    else:
        out = _packed(robot, n)
    if rest.any() and not rest.all():
        part = _first_searched(robot, goals[rest], seeds[rest], settings, AUTO)
        for name in ("reached", "counts", "q", "numbers", "stats", "stop"):
            out[name][rest] = part[name]
    rows = np.flatnonzero(poses)[reached]
    out["reached"][rows] = True
    out["q"][rows] = robot.q_from_theta(x[reached])
    out["numbers"][rows] = np.column_stack([perr, oerr, cost, np.ones(len(x))])[reached]
    stats = np.column_stack(
        [
            np.zeros(len(x)),
            np.zeros(len(x)),
            answered,
            hits,
            np.full(len(x), per_row),
            np.ones(len(x)),
        ]
    )
    out["stats"][rows] = stats[reached]
    out["stop"][rows] = FIRST_STOPS.index("closed_form")
    return out


def _packed(robot: Robot, n: int) -> dict:
    """Empty packed answers of ``n`` single solutions."""
    return {
        "reached": np.zeros(n, dtype=bool),
        "counts": np.ones(n, dtype=np.int64),
        "q": np.empty((n, robot.nq)),
        "numbers": np.zeros((n, 4)),
        "stats": np.zeros((n, len(STATS_COLUMNS))),
        "stop": np.zeros(n, dtype=np.int16),
        "stop_names": np.array(FIRST_STOPS),
    }


def searched_chunk(robot: Robot, goals: np.ndarray, seeds: np.ndarray, settings: Settings) -> dict:
    """The compiled first-solution search of every ``goals`` row (see :func:`first_chunk`).

    The closest configuration of a row without a solution is polished as
    :func:`solve` polishes it (:meth:`pinik.ik.local.ChainProblem.polish_closest`).
    """
    chain = robot.chain
    search = search_arguments(chain.search_box, mode_options(settings, True))
    k = kernels.kernel(chain, goals, kernel_options(settings))
    began = time.perf_counter()
    found = kernels.first_solutions(k, search, seeds, no_hints(robot.dof))
    elapsed = time.perf_counter() - began
    n = len(goals)
    perr, oerr = found.position_error.copy(), found.orientation_error.copy()
    within = (perr <= settings.tolerance) & (oerr <= settings.orientation_tolerance)
    x, f = found.x, found.f.copy()
    q = robot.q_from_theta(x)
    # the codes of FIRST_STOPS, as pinik.ik.local.first_stop_reason names them
    budget = np.where(found.local_searches >= search.max_local, 1, 2)
    stop = np.where(found.found, 0, np.where(found.stalled, 3, budget))
    for i in np.flatnonzero(found.local_searches == 0):  # no local search ran: the neutral pose
        target = Targets(goals[i : i + 1])[0]
        q[i] = robot.neutral()
        perr[i], oerr[i] = target.placement_errors(robot.placement(q[i]))
        f[i] = np.inf
        within[i] = perr[i] <= settings.tolerance and oerr[i] <= settings.orientation_tolerance
    for i in np.flatnonzero((found.successes == 0) & (found.local_searches > 0)).tolist():
        # as solve() polishes an unreached target's closest configuration
        problem = ChainProblem(robot, Targets(goals[i : i + 1])[0], settings)
        closest = Minimum(x[i], float(f[i]), False, info=np.array([perr[i], oerr[i]]))
        better = polished(problem, closest)
        if better is not closest and better.info is not None:
            q[i] = robot.q_from_theta(better.x)
            f[i] = better.f
            perr[i], oerr[i] = float(better.info[0]), float(better.info[1])
            within[i] = perr[i] <= settings.tolerance and oerr[i] <= settings.orientation_tolerance
    reached = found.found & within & (found.local_searches > 0)
    stats = np.column_stack(
        [
            found.rounds,
            found.rounds * search.samples_per_round,
            found.local_searches,
            found.successes,
            np.full(n, elapsed / max(n, 1)),
            found.found,
        ]
    ).astype(float)
    return {
        "reached": reached,
        "counts": np.ones(n, dtype=np.int64),
        "q": q,
        "numbers": np.column_stack([perr, oerr, f, within]),
        "stats": stats,
        "stop": stop.astype(np.int16),
        "stop_names": np.array(FIRST_STOPS),
    }


def solve_chunk(robot: Robot, goals: np.ndarray, seeds: np.ndarray, options: dict) -> dict:
    """``solve(robot, target_i, seed=seeds[i], **options)`` per ``goals`` row, packed.

    The chunks of batches with several solutions per target, a time limit,
    collision checking, a box or start configurations.
    """
    targets = Targets(goals)
    common = SolveOptions.of(**options)  # checked before the batch began
    out: list[IKResult | str] = []
    for i in range(len(targets)):
        try:
            out.append(solve(robot, targets[i], options=replace(common, seed=int(seeds[i]))))
        except Exception as exc:  # keep the batch going; the answer says what happened
            out.append(f"{type(exc).__name__}: {exc}")
    return pack(out, robot.nq)


def first_chunk_in_slot(
    robot: Robot, spec: tuple, slot: int, m: int, seeds, settings: Settings, exact: bool = False
) -> int:
    """:func:`first_chunk` of the ``m`` goals in a shared slot, its answers written back there.

    ``seeds`` is the first seed of consecutive targets, or one seed per goal.
    """
    goals, out = slot_arrays(spec, slot)
    if isinstance(seeds, int):
        seeds = np.uint64(seeds) + np.arange(m, dtype=np.uint64)
    packed = first_chunk(robot, goals[:m], seeds, settings, exact)
    for name, columns in _slot_columns(robot.nq).items():
        out[:m, columns] = packed[name].reshape(m, -1)
    return m


def read_slot(out: np.ndarray, nq: int) -> dict:
    """The packed answers :func:`first_chunk_in_slot` wrote to ``out`` (its m rows)."""
    columns = _slot_columns(nq)
    return {
        "reached": out[:, columns["reached"]][:, 0] > 0.5,
        "counts": np.ones(len(out), dtype=np.int64),
        "q": out[:, columns["q"]],
        "numbers": out[:, columns["numbers"]],
        "stats": out[:, columns["stats"]],
        "stop": out[:, columns["stop"]][:, 0].astype(np.int16),
        "stop_names": np.array(FIRST_STOPS),
    }


def _slot_columns(nq: int) -> dict[str, slice]:
    """Where a slot's answer row keeps each packed array (q, errors and cost, stats, ...)."""
    widths = {"q": nq, "numbers": 4, "stats": len(STATS_COLUMNS), "reached": 1, "stop": 1}
    columns, start = {}, 0
    for name, width in widths.items():
        columns[name] = slice(start, start + width)
        start += width
    return columns


def slot_width(nq: int) -> int:
    """Numbers in a slot's answer row for a robot of ``nq`` configuration entries."""
    return _slot_columns(nq)["stop"].stop


# --------------------------------------------------------------- the call
def solve_many(
    robot: Robot,
    targets,
    *,
    seed: int = 0,
    workers: int | None = None,
    pool: Pool | None = None,
    client=None,
    chunk_size: int | None = None,
    progress: bool = True,
    checkpoint: str | os.PathLike | None = None,
    retries: int = 2,
    **options,
) -> BatchResult:
    """Solve many targets; ``results[i] == solve(robot, targets[i], seed=seed + i, ...)``.

    Args:
        robot: the chain.
        targets: a :class:`~pinik.Targets` (arrays: ``Targets.poses(T)``,
            ``Targets.positions(P)``, ...), an (n, 4, 4) array of poses or (n, 3)
            of positions, or a sequence of Targets or poses in any form
            (:func:`pinik.ik.targets.as_target`: SE3, 4x4, (position, quaternion
            x y z w), (position, rotation)).
        seed: seed of the first target; target i uses ``seed + i``.
        workers: processes on this machine. ``None`` (the default): this process,
            or every core when that finishes sooner (decided from the first
            chunk's measured cost); ``1``: this process only; ``k``: k processes.
        pool: a started or new :class:`pinik.Pool` to run on (its processes stay
            up for the next batch); replaces ``workers``.
        client: a ``dask.distributed.Client``; chunks then run as Dask tasks.
        chunk_size: targets per chunk (default: about four chunks per worker,
            at most 2000).
        progress: show a progress bar on standard error.
        checkpoint: folder to write finished chunks to (as they finish) and resume from.
        retries: how often a chunk whose worker died is run again.
        **options: every keyword of :func:`pinik.solve` (``all_solutions``,
            ``max_solutions``, ``distinct``, ``tolerance``, ``orientation_tolerance``,
            ``preset``, ``time_limit``, ``box``, ``start``, ``world``,
            ``self_collision``, ``clearance``), passed to the solve of every
            target: ``time_limit`` is each target's budget [s]. With nothing but
            settings and solution counts, single solutions run the compiled
            batch search.

    Returns:
        A :class:`BatchResult`: entry i is an :class:`~pinik.IKResult`, an
        :class:`ErrorResult` for a target that could not be solved, or ``None``
        for targets not done when the batch was interrupted (Ctrl-C).

    Raises:
        InvalidArgumentError: bad arguments (before any search).
        InvalidTargetError: array targets with a bad row.
        CheckpointMismatchError: ``checkpoint`` holds the chunks of other work.
    """
    batch = _check_batch(
        robot,
        targets,
        options,
        seed=seed,
        workers=workers,
        pool=pool,
        client=client,
        chunk_size=chunk_size,
        progress=progress,
        retries=retries,
    )
    run = _Run(batch, checkpoint)
    try:
        if run.todo:
            _execute(batch, run)
    except KeyboardInterrupt:
        run.interrupted()
    return run.result


@dataclass(frozen=True)
class _Batch:
    """The checked arguments of one :func:`solve_many` call."""

    robot: Robot
    targets: object  # as given: Targets or a list
    goals: np.ndarray  # (n, GOAL_SIZE); rows of invalid entries are zeros
    invalid: dict[int, str]  # entries that are no target, and why
    seed: int
    solve: CheckedOptions  # the keywords of every target's solve
    workers: int | None  # None: decide
    pool: Pool | None
    client: Any  # a dask.distributed.Client
    chunk_size: int | None
    progress: bool
    retries: int


def _goals(robot: Robot, targets) -> tuple[object, np.ndarray, dict[int, str]]:
    """The targets as given, their goals, and the entries that are no valid target."""
    if isinstance(targets, Targets):
        return targets, targets.goals, {}
    if isinstance(targets, (Target, pin.SE3, str, bytes)):
        raise InvalidArgumentError("targets must be a sequence of Targets (or poses), not one")
    if isinstance(targets, np.ndarray):
        if targets.ndim == 3 and targets.shape[1:] == (4, 4):
            targets = Targets.poses(targets)
        elif targets.ndim == 2 and targets.shape[1] == 3:
            targets = Targets.positions(targets)
        else:
            raise InvalidArgumentError(
                f"targets as an array must be (n, 4, 4) poses or (n, 3) positions, got shape "
                f"{targets.shape} (Targets.upright(P, axis) makes upright targets)"
            )
        return targets, targets.goals, {}
    try:
        targets = list(targets)
    except TypeError:
        raise InvalidArgumentError(
            f"targets must be a sequence of Targets (or poses), got {type(targets).__name__}"
        ) from None
    goals = np.zeros((len(targets), kernels.GOAL_SIZE))
    invalid: dict[int, str] = {}
    for k, target in enumerate(targets):
        try:
            goals[k] = check_target(robot, target).goal
        except PinikError as exc:
            invalid[k] = str(exc)
    return targets, goals, invalid


def _check_batch(robot, targets, options: dict, *, seed, workers, pool, client, **rest) -> _Batch:
    """Stage 1: the arguments of :func:`solve_many`, checked (or an error saying what to fix)."""
    if not isinstance(robot, Robot):
        raise InvalidArgumentError("robot must be a pinik.Robot (from pinik.load_robot)")
    checked = check_solve_options(robot, options, "solve_many")
    given, goals, invalid = _goals(robot, targets)
    seed = check_seed(seed, generator=False, none=False)
    if seed + len(goals) > 2**64:
        raise InvalidArgumentError(f"seed + number of targets must stay below 2**64, got {seed}")
    progress = check_flag(rest["progress"], "progress")
    retries = check_count(rest["retries"], "retries", minimum=0)
    chunk_size = check_count(rest["chunk_size"], "chunk_size", none=True)
    given_ways = [
        name
        for name, v in (("workers", workers), ("pool", pool), ("client", client))
        if v is not None
    ]
    if len(given_ways) > 1:
        raise InvalidArgumentError(
            f"pass one of workers (processes here), pool (a pinik.Pool) or client (Dask), "
            f"not {' and '.join(given_ways)}"
        )
    if pool is not None and not isinstance(pool, Pool):
        raise InvalidArgumentError(f"pool must be a pinik.Pool, got {type(pool).__name__}")
    if workers is not None:
        workers = check_count(workers, "workers")
    return _Batch(
        robot,
        given,
        goals,
        invalid,
        int(seed),
        checked,
        workers,
        pool,
        client,
        chunk_size,
        progress,
        retries,
    )


def _checked(collision: CollisionOptions) -> tuple[bool, bool] | None:
    """What the batch's solves check: None, or (against the world, against itself)."""
    return (collision.with_world, collision.with_self) if collision.enabled else None


def _option_keys(options: Mapping[str, Any]) -> dict[str, str]:
    """The solve options beyond the settings as stable text for a checkpoint's key.

    A world is given by its obstacles (not its address; a mesh by its file's
    contents too), a box by its bounds in full (its repr rounds them to 8 digits).
    """
    out = {}
    for name, value in options.items():
        if name in SETTINGS_OPTIONS:  # in the key's settings, solution count and several
            continue
        if hasattr(value, "obstacles"):  # a World: its obstacles, not its address
            value = [_obstacle_key(o) for o in value.obstacles]
        elif isinstance(value, Box):
            value = [
                np.asarray(v).tolist()
                for v in (value.lower, value.upper, value.periodic, value.center)
            ]
        elif isinstance(value, np.ndarray):
            value = value.tolist()
        out[f"solve_{name}"] = repr(value)
    return out


def _obstacle_key(obstacle: Obstacle) -> dict[str, Any]:
    """An obstacle as it enters a checkpoint's key: its file entry, and a mesh file's contents."""
    entry = obstacle.to_dict()
    if obstacle.path is not None:
        entry["file"] = file_digest(obstacle.path)
    return entry


def _slots(batch: _Batch) -> int:
    """Processes the batch may use (for the default chunk size)."""
    if batch.pool is not None:
        return batch.pool.workers
    if batch.client is not None:
        return len(batch.client.scheduler_info()["workers"])
    return batch.workers or os.cpu_count() or 1


class _Run:
    """Stage 2: a batch cut into chunks, the chunks a checkpoint already holds, and progress.

    ``todo`` lists the chunks still to solve; ``job(k)`` gives chunk k's
    ``(k, fn, args)``, ``accept(k, packed)`` stores its answers (and checkpoints them).
    """

    def __init__(self, batch: _Batch, checkpoint: str | os.PathLike | None) -> None:
        self.batch = batch
        n = len(batch.goals)
        # a folder being resumed keeps its own chunks (made with other workers, say)
        saved = saved_chunk_size(checkpoint) if checkpoint is not None else None
        # about four chunks per worker: fewer hand-overs, and still a balanced end
        size = batch.chunk_size or saved or max(16, min(2000, -(-n // (4 * max(_slots(batch), 1)))))
        self.chunks = [(i, min(i + size, n)) for i in range(0, n, size)]
        self.result = BatchResult(batch.robot, batch.targets, batch.solve.several)
        self.store = None
        if checkpoint is not None:
            opts = batch.solve
            key = batch_key(
                batch.robot,
                batch.goals,
                batch.invalid,
                opts.settings,
                _checked(opts.collision),
                seed=batch.seed,
                chunk_size=size,
                several=opts.several,
                max_solutions=opts.max_solutions,
                **_option_keys(opts.options),
            )
            self.store = Checkpoint(checkpoint, key)
        self.slots: Slots | None = None
        self.slot_of: dict[int, int] = {}
        self.size = size
        self.todo: list[int] = []
        for k, (i, j) in enumerate(self.chunks):
            done = self.store.load(k, j - i) if self.store is not None else None
            if done is not None:
                self.result.fill(np.arange(i, j), done)
            else:
                self.todo.append(k)
        self.bar = Progress(n, enabled=batch.progress)
        self.finished = n - sum(self.chunks[k][1] - self.chunks[k][0] for k in self.todo)
        self.result.resumed = self.finished
        self.bar.update(self.finished, "resumed" if self.finished else "")

    def size_of(self, k: int) -> int:
        """The number of targets of chunk k."""
        i, j = self.chunks[k]
        return j - i

    def rows(self, k: int) -> np.ndarray:
        """The valid targets of chunk k (the others have an error already)."""
        i, j = self.chunks[k]
        rows = np.arange(i, j)
        if self.batch.invalid:
            rows = rows[[r not in self.batch.invalid for r in range(i, j)]]
        return rows

    def job(self, k: int):
        """Chunk k's ``(k, fn, args)``: what a process runs for it, with the robot as subject."""
        b = self.batch
        rows = self.rows(k)
        seeds = (np.uint64(b.seed) + rows.astype(np.uint64)).astype(np.uint64)
        if not b.solve.compiled or b.solve.several:
            return k, solve_chunk, (b.goals[rows], seeds, dict(b.solve.options))
        return k, first_chunk, (b.goals[rows], seeds, b.solve.settings, b.solve.closed_form)

    def slot_job(self, k: int):
        """Chunk k's job with its goals in a shared slot (single solutions on a pool)."""
        assert self.slots is not None
        b = self.batch
        rows = self.rows(k)
        slot, goals, _ = self.slots.take()
        self.slot_of[k] = slot
        m = len(rows)
        i, j = self.chunks[k]
        contiguous = m == j - i
        goals[:m] = b.goals[i:j] if contiguous else b.goals[rows]
        seeds = b.seed + i if contiguous else (np.uint64(b.seed) + rows.astype(np.uint64))
        spec = self.slots.spec
        return k, first_chunk_in_slot, (spec, slot, m, seeds, b.solve.settings, b.solve.closed_form)

    def accept_slot(self, k: int, m: int) -> None:
        """Chunk k's answers from its slot (then the slot is free)."""
        assert self.slots is not None
        slot = self.slot_of.pop(k)
        self.accept(k, read_slot(self.slots.arrays(slot)[1][:m], self.batch.robot.nq))
        self.slots.give(slot)

    def lost_slot(self, k: int) -> None:
        assert self.slots is not None
        self.slots.give(self.slot_of.pop(k))
        self.lost(k)

    def accept(self, k: int, packed: dict) -> None:
        """Chunk k's answers, in place, checkpointed, counted on the progress bar."""
        i, j = self.chunks[k]
        invalid = self.batch.invalid
        for r in [r for r in invalid if i <= r < j] if invalid else ():
            self.result.error(r, invalid[r])
        rows = self.rows(k)
        self.result.fill(rows, packed)
        if self.store is not None:  # the chunk as it came, unless entries of it were no target
            self.store.save(k, packed if len(rows) == j - i else self.result.packed(i, j))
        self.finished += j - i
        self.bar.update(self.finished)

    def lost(self, k: int) -> None:
        """Chunk k's worker died on it more often than ``retries``: an error for each target."""
        i, j = self.chunks[k]
        for r in range(i, j):
            self.result.error(r, self.batch.invalid.get(r, "the worker process died on this chunk"))
        self.finished += j - i
        self.bar.update(self.finished)

    def interrupted(self) -> None:
        """Say how far an interrupted batch got (its results hold ``None`` for the rest)."""
        self.result.interrupted = True
        if self.bar.enabled:
            n = len(self.result)
            print(
                f"\ninterrupted: {self.finished} of {n} targets done", file=sys.stderr, flush=True
            )


def _execute(batch: _Batch, run: _Run) -> None:
    """Stage 3: the chunks here, on a pool, on new processes or on Dask."""
    robot, todo = batch.robot, list(run.todo)
    if batch.client is not None:
        _run_dask(batch.client, robot, [run.job(k) for k in todo], run.accept, batch.retries)
        return
    if batch.pool is not None:
        _run_pool(batch.pool, run, todo)
        return
    run_chunks(
        robot,
        todo,
        run.job,
        run.accept,
        run.size_of,
        batch.workers,
        lambda pool, chunks: _run_pool(pool, run, chunks),
    )


def _run_pool(pool: Pool, run: _Run, todo: list[int]) -> None:
    """The chunks on a pool; single-solution chunks pass their rows through shared slots."""
    b = run.batch
    if not b.solve.compiled or b.solve.several:
        pool.run(b.robot, (run.job(k) for k in todo), run.accept, run.lost, b.retries)
        return
    run.slots = pool.slots(
        IN_FLIGHT * pool.workers + 1, run.size, kernels.GOAL_SIZE, slot_width(b.robot.nq)
    )
    try:
        pool.run(
            b.robot, (run.slot_job(k) for k in todo), run.accept_slot, run.lost_slot, b.retries
        )
    finally:
        run.slots = None  # the pool keeps them for its next batch


def _dask_job(robot, k: int, fn, fn_args):
    return k, fn(robot, *fn_args)


def _run_dask(client, robot, jobs, accept, retries) -> None:
    """The chunks as Dask tasks (Dask reschedules those of a lost worker)."""
    try:
        from dask.distributed import as_completed
    except ImportError:  # pragma: no cover - the client itself needs it
        raise InvalidArgumentError(
            "client= needs dask.distributed: pip install 'pinik[dask]'"
        ) from None
    # a key of its own (not the robot's hash): a batch right after another would otherwise
    # reuse the key the scheduler is releasing, and its tasks would lose their robot
    shared = client.scatter(robot, broadcast=True, hash=False)
    futures = [
        client.submit(_dask_job, shared, k, fn, args, retries=retries, pure=False)
        for k, fn, args in jobs
    ]
    try:
        for fut in as_completed(futures):
            k, answer = fut.result()
            accept(k, answer)
    except KeyboardInterrupt:
        client.cancel(futures)
        raise
