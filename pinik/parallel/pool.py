"""Worker processes that stay up between batches: :class:`Pool`, and how batches use processes.

A batch (:func:`pinik.solve_many`, :func:`pinik.track_many`, :func:`pinik.grasp_many`)
is cut into chunks; each chunk is a job ``fn(subject, *args)`` whose subject is
the robot or hand. :meth:`Pool.run` spreads the jobs over the pool's processes
and hands each answer back as it arrives. Robots and hands are written once per
pool to its folder and loaded once per worker (not sent with every job), the
compiled kernels stay loaded in the workers, and at most a few jobs per worker
are in flight, so a million targets do not mean a million queued objects.

Faults: a worker that dies (killed, out of memory) takes nothing with it: the
pool is started again and the chunks that were in flight run again, up to
``retries`` times each. Ctrl-C reaches the whole process group; the workers
ignore it (no tracebacks from them), the parent stops the workers and raises
:class:`KeyboardInterrupt` to the batch, which returns what is done. A pool
whose workers were stopped starts new ones on its next batch.

Without a pool, a batch decides by itself (:func:`use_processes`): it solves its
first chunk here, measures the cost per target, and starts processes only if
they finish the rest sooner than this process would, start-up included.
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import pickle
import shutil
import signal
import tempfile
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import numpy as np

from pinik.core.checks import check_count
from pinik.core.errors import InvalidArgumentError

IN_FLIGHT = 2
"""Jobs queued per worker at a time (one running, one ready to start)."""

_START_ESTIMATE = 0.05
"""Assumed start-up time of a pool [s] until one has been measured in this process."""
_FIRST_BATCH = 0.02
"""What a new pool's one batch costs beyond its start-up [s]: loading the robot in every
worker, the hand-over of the first and last chunks, ending the processes (measured on
2 cores: 15–30 ms)."""
_measured_start: list[float] = []


def start_time() -> float:
    """What a new pool costs one batch here [s]: its measured (or estimated) start-up and more."""
    return (_measured_start[-1] if _measured_start else _START_ESTIMATE) + _FIRST_BATCH


def use_processes(remaining: int, per_target: float, workers: int) -> bool:
    """Whether ``workers`` new processes finish ``remaining`` targets sooner than this one.

    Args:
        remaining: targets still to solve.
        per_target: measured time per target in this process [s].
        workers: processes a pool would start.
    """
    if workers < 2 or remaining <= 0:
        return False
    here = remaining * per_target
    # the processes split the work, plus their start and a margin for the hand-over
    there = start_time() + 1.15 * here / workers
    return there < here


def run_chunks(subject, todo: list[int], job, accept, size, workers: int | None, on_pool) -> None:
    """Run a batch's chunks here, or on new processes when they pay off.

    Args:
        subject: the robot or hand each job runs on.
        todo: the chunks to run.
        job: ``job(k)`` gives chunk k's ``(k, fn, args)``.
        accept: ``accept(k, answer)`` takes ``fn(subject, *args)``.
        size: ``size(k)``, the number of targets (or calls) of chunk k.
        workers: processes; ``None``: chunk ``todo[0]`` runs here first and its
            measured cost per target decides (:func:`use_processes`) where the rest run.
        on_pool: ``on_pool(pool, chunks)`` runs the remaining chunks on a new pool.
    """
    todo = list(todo)
    if workers is None and todo:
        began = time.perf_counter()
        k, fn, args = job(todo.pop(0))
        accept(k, fn(subject, *args))
        per_target = (time.perf_counter() - began) / max(size(k), 1)
        workers = os.cpu_count() or 1
        if not use_processes(sum(size(k) for k in todo), per_target, workers):
            workers = 1
    if workers == 1 or len(todo) <= 1:
        for k in todo:
            k, fn, args = job(k)
            accept(k, fn(subject, *args))
        return
    with Pool(min(workers or 1, len(todo))) as pool:
        on_pool(pool, todo)


# ------------------------------------------------------------- worker side
_SUBJECTS: dict[str, object] = {}


def _init_worker() -> None:
    # Ctrl-C reaches every process of the terminal's group: the parent handles it
    # (it stops the pool and returns what is done), the workers must not print tracebacks
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _subject(path: str):
    """The robot or hand written to ``path``, loaded once per worker."""
    subject = _SUBJECTS.get(path)
    if subject is None:
        with open(path, "rb") as f:
            subject = pickle.load(f)
        _SUBJECTS[path] = subject
    return subject


def _job(k: int, fn: Callable, path: str, args: tuple):
    return k, fn(_subject(path), *args)


def _ready() -> int:
    return os.getpid()


# -------------------------------------------------------------- the pool
class Pool:
    """Worker processes kept between batches, with robots and compiled kernels loaded.

    Use it as a context manager and pass it to the batch calls::

        with pinik.Pool() as pool:
            first = pinik.solve_many(robot, targets, pool=pool)
            paths = pinik.track_many(robot, many_paths, pool=pool)

    Results are the same as without a pool (and as the one-by-one calls); a
    pool only saves starting processes on every call. The processes start with
    the first batch (or :meth:`start`) and end with :meth:`close` or the
    ``with`` block.

    Args:
        workers: number of processes (default: one per core).
    """

    def __init__(self, workers: int | None = None) -> None:
        count = check_count(workers, "workers", none=True)
        self.workers: int = (os.cpu_count() or 1) if count is None else count
        self._executor: ProcessPoolExecutor | None = None
        self._folder: Path | None = None
        self._subjects: dict[int, tuple[object, str]] = {}
        self._slots: Slots | None = None
        self._closed = False

    # ---------------------------------------------------------- lifetime
    def __enter__(self) -> Pool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # a pool left open ends with its owner
        try:
            self.close()
        except Exception:  # pragma: no cover - interpreter shutdown
            pass

    def __repr__(self) -> str:
        state = "closed" if self._closed else "running" if self._executor else "not started"
        return f"Pool(workers={self.workers}, {state})"

    def start(self) -> Pool:
        """Start the worker processes now (a batch starts them otherwise) and wait until they run.

        Raises:
            InvalidArgumentError: the pool was closed.
        """
        self._live()
        return self

    def close(self) -> None:
        """End the worker processes and remove the pool's folder; the pool cannot run again."""
        self._stop()
        self._closed = True
        if self._slots is not None:
            self._slots.close()
            self._slots = None
        if self._folder is not None:
            shutil.rmtree(self._folder, ignore_errors=True)
            self._folder = None
        self._subjects.clear()

    def _live(self) -> ProcessPoolExecutor:
        if self._closed:
            raise InvalidArgumentError("this Pool was closed; make a new pinik.Pool()")
        if self._executor is None:
            began = time.perf_counter()
            # Forked workers share this process's heap copy-on-write; frozen objects are
            # left alone by the workers' garbage collector, so those pages stay shared.
            # With Ctrl-C ignored while they are forked the workers are born ignoring it
            # (one that got it before its initializer ran would die and leave the pool
            # hanging); the parent's own handler is back right after.
            gc.freeze()
            handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                executor = ProcessPoolExecutor(
                    max_workers=self.workers, mp_context=_context(), initializer=_init_worker
                )
                ready = [executor.submit(_ready) for _ in range(self.workers)]
            finally:
                signal.signal(signal.SIGINT, handler)
                gc.unfreeze()
            self._executor = executor
            try:
                for fut in ready:
                    fut.result()
            except BaseException:
                self._stop()
                raise
            _measured_start.append(time.perf_counter() - began)
            del _measured_start[:-1]
        return self._executor

    def _stop(self) -> None:
        """End the processes now (queued jobs are dropped); the next batch starts new ones."""
        executor, self._executor = self._executor, None
        if executor is not None:
            stop_executor(executor)

    def _path(self, subject) -> str:
        """The file the workers load ``subject`` from (written on its first use in this pool)."""
        kept = self._subjects.get(id(subject))
        if kept is not None and kept[0] is subject:
            return kept[1]
        if self._folder is None:
            self._folder = Path(tempfile.mkdtemp(prefix="pinik-pool-", dir=_shared_folder()))
        path = self._folder / f"subject_{len(self._subjects):04d}.pkl"
        with open(path, "wb") as f:
            pickle.dump(subject, f, protocol=pickle.HIGHEST_PROTOCOL)
        self._subjects[id(subject)] = (subject, str(path))  # kept alive: the id stays its own
        return str(path)

    # --------------------------------------------------------------- work
    def run(
        self,
        subject,
        jobs: Iterable[tuple[int, Callable, tuple]],
        accept: Callable[[int, Any], None],
        lost: Callable[[int], None],
        retries: int = 2,
    ) -> None:
        """Run ``fn(subject, *args)`` for every job ``(k, fn, args)`` and ``accept(k, answer)``.

        Answers arrive in the order they finish. A job whose worker died runs
        again (in a new pool) up to ``retries`` times; after that ``lost(k)`` is
        called. Ctrl-C stops the workers and raises :class:`KeyboardInterrupt`.
        """
        path = self._path(subject)
        pending = iter(jobs)  # made as they are submitted: a job may take a slot
        again: list[tuple[int, Callable, tuple]] = []  # jobs of a worker that died
        attempts: dict[int, int] = {}
        while True:
            executor = self._live()
            running: dict[Future, tuple[int, Callable, tuple]] = {}
            broken = False
            try:
                while True:
                    while len(running) < IN_FLIGHT * self.workers and not broken:
                        job = again.pop() if again else next(pending, None)
                        if job is None:
                            break
                        try:
                            running[executor.submit(_job, job[0], job[1], path, job[2])] = job
                        except BrokenProcessPool:
                            again.append(job)
                            broken = True
                    if not running:
                        break
                    done, _ = wait(running, return_when=FIRST_COMPLETED)
                    for fut in done:
                        job = running.pop(fut)
                        try:
                            k, answer = fut.result()
                        except BrokenProcessPool:
                            broken = True
                            attempts[job[0]] = attempts.get(job[0], 0) + 1
                            if attempts[job[0]] > retries:
                                lost(job[0])
                            else:
                                again.append(job)
                            continue
                        accept(k, answer)
            except KeyboardInterrupt:
                self._stop()
                raise
            if not broken:
                return
            self._stop()  # a worker died: the next round starts a new pool

    def slots(self, count: int, rows: int, width_in: int, width_out: int) -> Slots:
        """Buffers shared with this pool's workers for ``count`` chunks in flight.

        Each slot holds up to ``rows`` rows of ``width_in`` numbers for a worker to
        read and ``width_out`` numbers for it to write back (float64), so a
        chunk's targets and answers cross no pipe. The pool keeps them for its
        next batch (one batch at a time runs on a pool) and removes them when it closes.
        """
        kept = self._slots
        if kept is not None and kept.fits(count, rows, width_in, width_out):
            kept.reset()  # every slot free (an interrupted batch may have left some taken)
            return kept
        if kept is not None:
            kept.close()
        if self._folder is None:
            self._folder = Path(tempfile.mkdtemp(prefix="pinik-pool-", dir=_shared_folder()))
        self._slots = Slots(self._folder, count, rows, width_in, width_out)
        return self._slots


class Slots:
    """Chunk buffers in a file every process maps (RAM-backed where /dev/shm exists).

    ``take()`` gives a free slot and its (input, output) arrays, ``give(slot)``
    returns it; a worker opens the same arrays with :func:`slot_arrays` from
    :attr:`spec`, which is what a job sends instead of the rows themselves.
    """

    _count = 0

    def __init__(self, folder: Path, count: int, rows: int, width_in: int, width_out: int):
        Slots._count += 1
        shape = (count, rows, width_in + width_out)
        name = f"slots_{os.getpid()}_{Slots._count:06d}.f64"
        self.path = _allocated(folder / name, 8 * count * rows * (width_in + width_out))
        self.spec = (str(self.path), shape, width_in)
        self._map = np.memmap(self.path, dtype=np.float64, mode="r+", shape=shape)
        self._buffer = np.asarray(self._map)  # a plain view: slicing a memmap costs more
        self.width_in = width_in
        self.reset()

    def reset(self) -> None:
        """Every slot free."""
        self._free = list(range(self._buffer.shape[0] - 1, -1, -1))

    def take(self) -> tuple[int, np.ndarray, np.ndarray]:
        """A free slot, its input rows (to fill) and its output rows (the worker's answers)."""
        slot = self._free.pop()
        return (slot, *self.arrays(slot))

    def fits(self, count: int, rows: int, width_in: int, width_out: int) -> bool:
        """Whether these buffers serve ``count`` slots of that many rows and widths."""
        have = self._buffer.shape
        return (
            have[0] >= count
            and have[1] >= rows
            and self.width_in == width_in
            and have[2] == width_in + width_out
        )

    def arrays(self, slot: int) -> tuple[np.ndarray, np.ndarray]:
        """The input and output rows of ``slot``."""
        block = self._buffer[slot]
        return block[:, : self.width_in], block[:, self.width_in :]

    def give(self, slot: int) -> None:
        """Slot ``slot`` is free again."""
        self._free.append(slot)

    def close(self) -> None:
        """Unmap and remove the buffer file."""
        mm = getattr(self._map, "_mmap", None)
        del self._buffer, self._map
        if mm is not None:
            mm.close()
        self.path.unlink(missing_ok=True)


_OPEN_SLOTS: dict[str, np.ndarray] = {}


def slot_arrays(spec: tuple, slot: int) -> tuple[np.ndarray, np.ndarray]:
    """In a worker: the (input, output) arrays of ``slot`` of the buffers ``spec`` names."""
    path, shape, width_in = spec
    buffer = _OPEN_SLOTS.get(path)
    if buffer is None:
        if len(_OPEN_SLOTS) > 4:  # buffers of earlier batches: their files are gone
            _OPEN_SLOTS.clear()
        buffer = np.asarray(np.memmap(path, dtype=np.float64, mode="r+", shape=shape))
        _OPEN_SLOTS[path] = buffer
    block = buffer[slot]
    return block[:, :width_in], block[:, width_in:]


def _allocated(path: Path, size: int) -> Path:
    """A file of ``size`` bytes, its space reserved now (in the temp folder if that is full).

    Reserving the space up front makes a full RAM disk fail here, with an
    error, rather than later with a crash when the mapping is written.
    """
    for where in (path, Path(tempfile.gettempdir()) / path.name):
        try:
            with open(where, "wb") as f:
                if hasattr(os, "posix_fallocate"):
                    os.posix_fallocate(f.fileno(), 0, size)
                else:  # pragma: no cover - macOS, Windows
                    f.truncate(size)
            return where
        except OSError:
            where.unlink(missing_ok=True)
    raise OSError(f"no room for {size} bytes of batch buffers in {path.parent} or the temp folder")


def _shared_folder() -> str | None:
    """Where buffers shared between processes go: RAM (/dev/shm) on Linux, else the temp folder."""
    return "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None


def _context():
    """Fork where it is safe and fast (Linux); the platform's default elsewhere."""
    methods = multiprocessing.get_all_start_methods()
    if os.name == "posix" and "fork" in methods and os.uname().sysname == "Linux":
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context()


def stop_executor(executor: ProcessPoolExecutor) -> None:
    """Shut an executor down now: cancel queued jobs, end its processes (within ~5 s).

    Every answer that matters is in by then; ending the processes rather than
    waiting for them to read their stop signal also ends a pool one of whose
    workers died while it held the pool's queue (the others would wait forever).
    """
    known = dict(getattr(executor, "_processes", None) or {})  # no public handle before 3.14
    executor.shutdown(wait=False, cancel_futures=True)
    ended = time.perf_counter() + 5.0
    while time.perf_counter() < ended:  # a worker may still be starting: look again
        known.update(getattr(executor, "_processes", None) or {})
        alive = [p for p in known.values() if p.is_alive()]
        if not alive:
            break
        for p in alive:
            p.terminate()
        for p in alive:
            p.join(timeout=0.5)
