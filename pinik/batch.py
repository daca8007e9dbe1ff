"""Many targets at once: ``solve_many`` on every core here, or on a Dask cluster.

Results come back in target order and are exactly ``solve(robot, targets[i],
seed=seed + i)``. Targets are cut into chunks; single-solution chunks run the
compiled search for all their targets in one call (no per-target Python
overhead), and chunks are spread over processes
(:class:`concurrent.futures.ProcessPoolExecutor`) or, with a
``dask.distributed.Client``, submitted as Dask tasks.

Faults: a target that raises gives an :class:`ErrorResult` in its place; a
worker process that dies loses nothing, its chunks are run again in a new pool
(Dask reschedules them itself); Ctrl-C returns what is done (``None`` for the
rest); the worker processes ignore Ctrl-C themselves, so an interrupted batch
prints no tracebacks. With ``checkpoint=folder`` every finished chunk is written
there as an ``.npz`` file and a later call with the same arguments resumes from
them. The folder is keyed by a digest of everything that determines the answers
(the model's chain, tip and base, the targets, the settings, the seed and the
solve options); a folder made for other work is refused with
:class:`~pinik.CheckpointMismatchError` instead of handing back its answers.
"""

from __future__ import annotations

import gc
import hashlib
import json
import os
import signal
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pinocchio as pin

from . import kernels
from .checks import check_count, check_flag, check_seed
from .errors import CheckpointMismatchError, InvalidArgumentError, PinikError
from .local import kernel_options, no_hints, search_arguments
from .progress import Progress
from .robot import Robot
from .search import SearchStats
from .settings import Settings, resolve_settings
from .solve import IKResult, Solution, assemble_batch, check_target, mode_options, solve
from .targets import Target


@dataclass(frozen=True)
class ErrorResult:
    """The answer for a target that could not be solved (bad input, or a lost worker)."""

    index: int
    message: str
    reached: bool = False
    best: None = None
    solutions: tuple = ()

    def to_dict(self) -> dict:
        """The error as a JSON-ready dictionary."""
        return {"index": self.index, "error": self.message, "reached": False}


def _validate(robot: Robot, targets: list, first_index: int) -> tuple[list, dict]:
    """Checked targets (None where invalid) and the error results of the invalid ones."""
    checked: list[Target | None] = []
    errors: dict[int, ErrorResult] = {}
    for k, target in enumerate(targets):
        try:
            checked.append(check_target(robot, target))
        except PinikError as exc:
            checked.append(None)
            errors[k] = ErrorResult(first_index + k, str(exc))
    return checked, errors


def kernel_chunk(robot: Robot, goals: np.ndarray, seeds: np.ndarray, settings: Settings):
    """Compiled single-solution searches for the ``goals`` rows (runs in any process).

    Returns the :class:`pinik.kernels.FirstSolutions` and the time they took [s].
    """
    chain = robot.chain
    search = search_arguments(chain.search_box, mode_options(settings, True))
    k = kernels.kernel(chain, goals, kernel_options(settings))
    began = time.perf_counter()
    found = kernels.first_solutions(k, search, seeds, no_hints(robot.dof))
    return found, time.perf_counter() - began


def full_chunk(
    robot: Robot, targets: list, seeds: list[int], settings: Settings, max_solutions: int | None
) -> dict:
    """Several-solution searches, one :func:`pinik.solve` per target, packed as arrays."""
    out: list[IKResult | ErrorResult] = []
    for k, target in enumerate(targets):
        try:
            out.append(
                solve(
                    robot,
                    target,
                    all_solutions=max_solutions is None,
                    max_solutions=max_solutions,
                    preset=settings,
                    seed=seeds[k],
                )
            )
        except Exception as exc:  # keep the batch going; the answer says what happened
            out.append(ErrorResult(k, f"{type(exc).__name__}: {exc}"))
    return _pack(out)


class _Chunk:
    """One chunk's work: what to send to a worker and how to turn its answer into results."""

    def __init__(self, robot, targets, first, seed, settings, several, max_solutions) -> None:
        self.robot, self.first, self.settings = robot, first, settings
        self.several, self.max_solutions = several, max_solutions
        self.checked, self.errors = _validate(robot, targets, first)
        self.valid = [k for k, t in enumerate(self.checked) if t is not None]
        self.seeds = [seed + first + k for k in self.valid]

    def job(self):
        if self.several:
            return full_chunk, (
                [self.checked[k] for k in self.valid],
                self.seeds,
                self.settings,
                self.max_solutions,
            )
        goals = kernels.stack_goals([self.checked[k].goal for k in self.valid])
        seeds = np.array(self.seeds, dtype=np.uint64)  # the states Stream(seed) starts from
        return kernel_chunk, (goals, seeds, self.settings)

    def results(self, answer) -> list:
        out = [self.errors.get(k) for k in range(len(self.checked))]
        if not self.valid:
            return out
        if self.several:
            for k, r in zip(self.valid, _unpack(answer, [self.checked[k] for k in self.valid], 0)):
                out[k] = replace(r, index=self.first + k) if isinstance(r, ErrorResult) else r
            return out
        found, elapsed = answer
        search = search_arguments(self.robot.chain.search_box, mode_options(self.settings, True))
        targets = [self.checked[k] for k in self.valid]
        done = assemble_batch(self.robot, targets, self.settings, found, search, elapsed)
        for k, result in zip(self.valid, done):
            out[k] = result
        return out


# ------------------------------------------------------------ checkpoints
def _pack(results: list) -> dict:
    """Results as flat arrays (for .npz checkpoints)."""
    n = len(results)
    reached = np.zeros(n, dtype=bool)
    error = np.array([r.message if isinstance(r, ErrorResult) else "" for r in results], dtype=str)
    counts = np.zeros(n, dtype=np.int64)
    qs, numbers, stats, stops = [], [], np.zeros((n, 5)), []
    for i, r in enumerate(results):
        stops.append(r.stats.stop_reason if isinstance(r, IKResult) else "")
        if not isinstance(r, IKResult):
            continue
        reached[i] = r.reached
        sols = list(r.solutions) if r.reached else [r.best]
        counts[i] = len(sols)
        for s in sols:
            qs.append(s.q)
            numbers.append([s.position_error, s.orientation_error, s.cost, float(s.reached)])
        st = r.stats
        stats[i] = [st.rounds, st.samples, st.local_searches, st.successes, st.elapsed]
    nq = len(qs[0]) if qs else 0
    return {
        "reached": reached,
        "error": error,
        "counts": counts,
        "q": np.array(qs).reshape(-1, nq),
        "numbers": np.array(numbers).reshape(-1, 4),
        "stats": stats,
        "stop": np.array(stops, dtype=str),
    }


def _unpack(arrays, targets: list, first_index: int) -> list:
    out: list[IKResult | ErrorResult] = []
    offset = 0
    for i, target in enumerate(targets):
        if arrays["error"][i]:
            out.append(ErrorResult(first_index + i, str(arrays["error"][i])))
            continue
        n = int(arrays["counts"][i])
        sols = tuple(
            Solution(arrays["q"][offset + j].copy(), *_numbers(arrays["numbers"][offset + j]))
            for j in range(n)
        )
        offset += n
        st = arrays["stats"][i]
        stats = SearchStats(
            int(st[0]), int(st[1]), int(st[2]), int(st[3]), str(arrays["stop"][i]), float(st[4])
        )
        reached = bool(arrays["reached"][i])
        out.append(IKResult(reached, sols[0], sols if reached else (), target, stats))
    return out


def _numbers(row: np.ndarray) -> tuple[float, float, float, bool]:
    """A packed solution's (position error, orientation error, cost, reached)."""
    return float(row[0]), float(row[1]), float(row[2]), bool(row[3])


def _hash(*chunks) -> str:
    h = hashlib.sha256()
    for c in chunks:
        h.update(c if isinstance(c, bytes) else str(c).encode())
        h.update(b"\x00")
    return h.hexdigest()


def model_digest(robot: Robot) -> str:
    """A digest of what a robot's answers depend on: joints, placements, limits, tip and base.

    Two robots with the same digest give the same IK answers; it ignores what
    does not change them (inertias, geometry, the name or path the model came from).
    """
    model = robot.model
    parts: list = [model.nq, model.nv, robot.tip, robot.base]
    for j in range(1, model.njoints):
        joint = model.joints[j]
        parts += [
            model.names[j],
            joint.shortname(),
            model.parents[j],
            joint.idx_q,
            joint.idx_v,
            model.jointPlacements[j].homogeneous.tobytes(),
        ]
    tip = model.frames[robot.tip_id]
    chain = robot.chain
    parts += [
        tip.parentJoint,
        tip.placement.homogeneous.tobytes(),
        robot.base_placement.homogeneous.tobytes(),
        np.asarray(model.lowerPositionLimit, dtype=float).tobytes(),
        np.asarray(model.upperPositionLimit, dtype=float).tobytes(),
        chain.links.tobytes(),
        chain.axes.tobytes(),
        chain.box.tobytes(),
        robot.continuous.tobytes(),
    ]
    return _hash(*parts)


def targets_digest(targets: list) -> str:
    """A digest of a batch's targets (their kernel goals; anything else by type and text)."""
    h = hashlib.sha256()
    for t in targets:
        if isinstance(t, Target):
            h.update(b"T")
            h.update(t.goal.tobytes())
        elif isinstance(t, pin.SE3):
            h.update(b"S")
            h.update(t.homogeneous.tobytes())
        else:
            h.update(f"?{type(t).__qualname__}:{t!r}"[:200].encode())
        h.update(b"\x00")
    return h.hexdigest()


def batch_key(robot: Robot, targets: list, settings: Settings, **options) -> dict:
    """What a checkpoint folder is for: a digest per part, and one over all of them."""
    parts = {
        "model": model_digest(robot),
        "targets": targets_digest(targets),
        "settings": _hash(repr(settings)),
        **{name: repr(value) for name, value in sorted(options.items())},
    }
    return {
        "format": 2,
        "key": _hash(*(f"{k}={v}" for k, v in sorted(parts.items()))),
        "parts": parts,
    }


class _Checkpoint:
    """A folder of finished chunks (``chunk_000012.npz``) and the key of the work they belong to."""

    def __init__(self, folder: str | os.PathLike, key: dict) -> None:
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise InvalidArgumentError(f"checkpoint {self.folder} is a file, not a folder")
        self.folder.mkdir(parents=True, exist_ok=True)
        meta = self.folder / "batch.json"
        if meta.is_file():
            try:
                saved = json.loads(meta.read_text())
            except (OSError, ValueError):
                saved = {}
            if not isinstance(saved, dict) or saved.get("key") != key["key"]:
                raise CheckpointMismatchError(self.folder, _differences(saved, key))
        elif any(self.folder.glob("chunk_*.npz")):
            raise CheckpointMismatchError(self.folder, ["batch.json is missing"])
        else:
            tmp = meta.with_suffix(".tmp")
            tmp.write_text(json.dumps(key, indent=1))
            tmp.replace(meta)

    def path(self, k: int) -> Path:
        return self.folder / f"chunk_{k:06d}.npz"

    def load(self, k: int, targets: list, first_index: int) -> list | None:
        p = self.path(k)
        if not p.is_file():
            return None
        try:
            with np.load(p) as arrays:
                if len(arrays["reached"]) != len(targets):
                    return None  # not this chunk's (a torn write): solve it again
                return _unpack(arrays, targets, first_index)
        except (OSError, ValueError, KeyError):
            return None

    def save(self, k: int, results: list) -> None:
        tmp = self.path(k).with_suffix(".tmp.npz")
        np.savez(tmp, **_pack(results))
        tmp.replace(self.path(k))


def _differences(saved, key: dict) -> list[str]:
    """Names of the parts of ``key`` that ``saved`` (a folder's batch.json) has otherwise."""
    parts = saved.get("parts") if isinstance(saved, dict) else None
    if not isinstance(parts, dict):
        return ["it was written by another pinik version"]
    names = sorted(set(parts) | set(key["parts"]))
    return [n for n in names if parts.get(n) != key["parts"].get(n)] or ["key"]


# ----------------------------------------------------------------- runners
_WORKER_ROBOT: Robot | None = None


def _init_worker(robot: Robot) -> None:
    # Ctrl-C reaches every process of the terminal's group: the parent handles it
    # (it stops the pool and returns what is done), the workers must not print tracebacks
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    global _WORKER_ROBOT
    _WORKER_ROBOT = robot


def _worker_job(k: int, fn, fn_args):
    return k, fn(_WORKER_ROBOT, *fn_args)


def _dask_job(robot, k: int, fn, fn_args):
    return k, fn(robot, *fn_args)


def solve_many(
    robot: Robot,
    targets,
    *,
    seed: int = 0,
    all_solutions: bool = False,
    max_solutions: int | None = None,
    tolerance: float | None = None,
    orientation_tolerance: float | None = None,
    preset: str | Settings | None = None,
    workers: int | None = None,
    client=None,
    chunk_size: int | None = None,
    progress: bool = True,
    checkpoint: str | os.PathLike | None = None,
    retries: int = 2,
) -> list:
    """Solve many targets; ``results[i] == solve(robot, targets[i], seed=seed + i, ...)``.

    Args:
        robot: the chain.
        targets: a sequence of Targets (or SE3 poses).
        seed: seed of the first target; target i uses ``seed + i``.
        all_solutions: look for every distinct solution (as in :func:`pinik.solve`).
        max_solutions: stop after this many distinct solutions.
        tolerance: position tolerance [m].
        orientation_tolerance: orientation tolerance [rad].
        preset: settings preset or Settings (as in :func:`pinik.solve`).
        workers: processes on this machine (default: every core; 1: this process only).
        client: a ``dask.distributed.Client``; chunks then run as Dask tasks.
        chunk_size: targets per chunk (default: about eight chunks per worker).
        progress: show a progress bar on standard error.
        checkpoint: folder to write finished chunks to and resume from.
        retries: how often a chunk whose worker died is run again.

    Returns:
        One entry per target, in order: an :class:`~pinik.IKResult`, an
        :class:`ErrorResult` for a target that could not be solved, or ``None``
        for targets not done when the batch was interrupted (Ctrl-C).
    """
    batch = _check_batch(
        robot,
        targets,
        seed=seed,
        all_solutions=all_solutions,
        max_solutions=max_solutions,
        preset=preset,
        tolerance=tolerance,
        orientation_tolerance=orientation_tolerance,
        workers=workers,
        client=client,
        chunk_size=chunk_size,
        progress=progress,
        retries=retries,
    )
    if not batch.targets:
        return []
    run = _Run(batch, checkpoint)
    try:
        if client is not None:
            _run_dask(client, robot, run.todo, run.job, run.accept, batch.retries)
        elif batch.workers == 1 or len(run.todo) <= 1:
            _run_here(robot, run.todo, run.job, run.accept)
        else:
            _run_pool(robot, batch.workers, run.todo, run.job, run.accept, batch.retries)
    except KeyboardInterrupt:
        run.interrupted()
    return run.results


@dataclass(frozen=True)
class _Batch:
    """The checked arguments of one :func:`solve_many` call."""

    robot: Robot
    targets: list
    seed: int
    settings: Settings
    several: bool
    max_solutions: int | None
    workers: int  # processes here (1 with a Dask client)
    client: object
    chunk_size: int | None
    progress: bool
    retries: int


def _check_batch(
    robot, targets, *, seed, all_solutions, max_solutions, workers, client, **rest
) -> _Batch:
    """Stage 1: the arguments of :func:`solve_many`, checked (or an error saying what to fix)."""
    if not isinstance(robot, Robot):
        raise InvalidArgumentError("robot must be a pinik.Robot (from pinik.load_robot)")
    if isinstance(targets, (Target, pin.SE3, str, bytes)):
        raise InvalidArgumentError("targets must be a sequence of Targets (or SE3 poses), not one")
    try:
        targets = list(targets)
    except TypeError:
        raise InvalidArgumentError(
            f"targets must be a sequence of Targets (or SE3 poses), got {type(targets).__name__}"
        ) from None
    seed = check_seed(seed, generator=False, none=False)
    if seed + len(targets) > 2**64:
        raise InvalidArgumentError(f"seed + number of targets must stay below 2**64, got {seed}")
    all_solutions = check_flag(all_solutions, "all_solutions")
    max_solutions = check_count(max_solutions, "max_solutions", none=True)
    progress = check_flag(rest["progress"], "progress")
    retries = check_count(rest["retries"], "retries", minimum=0)
    chunk_size = check_count(rest["chunk_size"], "chunk_size", none=True)
    settings = resolve_settings(
        rest["preset"],
        tolerance=rest["tolerance"],
        orientation_tolerance=rest["orientation_tolerance"],
    )
    several = all_solutions or (max_solutions is not None and max_solutions > 1)
    if client is None:
        count = check_count(workers, "workers", none=True)
        workers = (os.cpu_count() or 1) if count is None else count
    elif workers is not None:
        raise InvalidArgumentError(
            "pass either workers (processes here) or client (Dask), not both"
        )
    else:
        workers = 1
    return _Batch(
        robot, targets, int(seed), settings, bool(several), max_solutions,
        workers, client, chunk_size, progress, retries,
    )  # fmt: skip


class _Run:
    """Stage 2: a batch cut into chunks, the chunks a checkpoint already holds, and progress.

    ``todo`` lists the chunks ``(k, first, end)`` still to solve; ``job(k)`` gives a
    chunk's work, ``accept(k, results)`` stores its answers (and checkpoints them).
    """

    def __init__(self, batch: _Batch, checkpoint: str | os.PathLike | None) -> None:
        self.batch = batch
        targets, n = batch.targets, len(batch.targets)
        slots = batch.workers if batch.client is None else _dask_slots(batch.client)
        size = batch.chunk_size or max(16, min(2000, -(-n // (8 * max(slots, 1)))))
        self.chunks = [(k, i, min(i + size, n)) for k, i in enumerate(range(0, n, size))]
        self.results: list = [None] * n
        self.store = None
        if checkpoint is not None:
            key = batch_key(
                batch.robot,
                targets,
                batch.settings,
                seed=batch.seed,
                chunk_size=size,
                several=batch.several,
                max_solutions=batch.max_solutions,
            )
            self.store = _Checkpoint(checkpoint, key)
        self.todo = []
        for k, i, j in self.chunks:
            done = self.store.load(k, targets[i:j], i) if self.store is not None else None
            if done is not None:
                self.results[i:j] = done
            else:
                self.todo.append((k, i, j))
        self.bar = Progress(n, enabled=batch.progress)
        self.finished = n - sum(j - i for _, i, j in self.todo)
        self.bar.update(self.finished, "resumed" if self.finished else "")

    def job(self, k: int):
        """Chunk k's work and the (function, arguments) a worker runs for it."""
        b = self.batch
        _, i, j = self.chunks[k]
        work = _Chunk(b.robot, b.targets[i:j], i, b.seed, b.settings, b.several, b.max_solutions)
        return work, work.job()

    def accept(self, k: int, chunk_results: list) -> None:
        """Chunk k's answers, in place, checkpointed, counted on the progress bar."""
        _, i, j = self.chunks[k]
        self.results[i:j] = chunk_results
        if self.store is not None:
            self.store.save(k, chunk_results)
        self.finished += j - i
        self.bar.update(self.finished)

    def interrupted(self) -> None:
        """Say how far an interrupted batch got (its results hold ``None`` for the rest)."""
        if self.bar.enabled:
            n = len(self.results)
            print(f"\ninterrupted: {self.finished} of {n} targets done", flush=True)


def _dask_slots(client) -> int:
    return len(client.scheduler_info()["workers"])


def _run_here(robot, todo, job, accept) -> None:
    """Stage 3: every chunk in this process (single-solution chunks in one compiled call)."""
    for k, _, _ in todo:
        work, (fn, fn_args) = job(k)
        accept(k, work.results(fn(robot, *fn_args)))


def _run_pool(robot, workers, todo, job, accept, retries) -> None:
    """Stage 3: the chunks on a process pool; chunks of a worker that died run again."""
    pending = {k: job(k)[0] for k, _, _ in todo}
    attempts = dict.fromkeys(pending, 0)
    while pending:
        # Forked workers share this process's heap copy-on-write; frozen objects are
        # left alone by the workers' garbage collector, so those pages stay shared.
        # The workers are forked while the submits run; with Ctrl-C ignored meanwhile they
        # are born ignoring it (one that got it before its initializer ran would die and
        # leave the pool hanging at exit). The parent's own handler is back right after.
        gc.freeze()
        handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            pool = ProcessPoolExecutor(
                max_workers=workers, initializer=_init_worker, initargs=(robot,)
            )
            futures = {pool.submit(_worker_job, k, *work.job()): k for k, work in pending.items()}
        finally:
            signal.signal(signal.SIGINT, handler)
            gc.unfreeze()
        broken = False
        try:
            waiting = set(futures)
            while waiting:
                done, waiting = wait(waiting, return_when=FIRST_COMPLETED)
                for fut in done:
                    k = futures[fut]
                    try:
                        _, answer = fut.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    accept(k, pending.pop(k).results(answer))
        except KeyboardInterrupt:
            _stop(pool)
            raise
        # every answer is in: end the workers rather than wait for them to read their
        # stop signal (a worker killed while it held the pool's queue would leave the
        # others waiting for that signal forever)
        _stop(pool)
        if not broken:
            break
        for k in list(pending):  # a worker died: its chunk (and those queued with it) run again
            attempts[k] += 1
            if attempts[k] > retries:
                work = pending.pop(k)
                accept(
                    k,
                    [
                        ErrorResult(work.first + m, "the worker process died on this chunk")
                        for m in range(len(work.checked))
                    ],
                )


def _stop(pool: ProcessPoolExecutor) -> None:
    """Shut a pool down now: cancel the queued chunks, end its processes (within ~5 s)."""
    known = dict(getattr(pool, "_processes", None) or {})  # no public handle before 3.14
    pool.shutdown(wait=False, cancel_futures=True)
    ended = time.perf_counter() + 5.0
    while time.perf_counter() < ended:  # a worker may still be starting: look again
        known.update(getattr(pool, "_processes", None) or {})
        alive = [p for p in known.values() if p.is_alive()]
        if not alive:
            break
        for p in alive:
            p.terminate()
        for p in alive:
            p.join(timeout=0.5)


def _run_dask(client, robot, todo, job, accept, retries) -> None:
    """Stage 3: the chunks as Dask tasks (Dask reschedules those of a lost worker)."""
    try:
        from dask.distributed import as_completed
    except ImportError:  # pragma: no cover - the client itself needs it
        raise InvalidArgumentError(
            "client= needs dask.distributed: pip install 'pinik[dask]'"
        ) from None
    shared = client.scatter(robot, broadcast=True)
    works, futures = {}, {}
    for k, _, _ in todo:
        work, (fn, fn_args) = job(k)
        works[k] = work
        futures[client.submit(_dask_job, shared, k, fn, fn_args, retries=retries, pure=False)] = k
    try:
        for fut in as_completed(futures):
            k, answer = fut.result()
            accept(k, works[k].results(answer))
    except KeyboardInterrupt:
        client.cancel(list(futures))
        raise
