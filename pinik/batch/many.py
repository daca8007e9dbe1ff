"""Batches of paths and grasps: ``track_many`` and ``grasp_many``, with ``solve_many``'s contract.

``track_many(robot, paths, seed=s)[i] == track(robot, paths[i], seed=s + i)``
and ``grasp_many(hand, goals, seed=s)[i] == grasp(hand, *goals[i], seed=s + i)``,
with every other option passed on unchanged. The calls run here, on new
processes or on a :class:`pinik.Pool` (``pool=``), decided as for
:func:`pinik.solve_many`: the first call runs here and processes are started
only if they finish the rest sooner. A call that raises gives an
:class:`~pinik.ErrorResult` in its place (an option the call does not have is
refused at once); Ctrl-C returns what is done, ``None`` for the rest.
"""

from __future__ import annotations

import inspect
import os
import sys
from collections.abc import Callable, Sequence

from pinik.batch.solve import ErrorResult
from pinik.core.checks import check_count, check_flag, check_seed
from pinik.core.errors import InvalidArgumentError
from pinik.core.progress import Progress
from pinik.hands.grasp import GraspResult, grasp
from pinik.hands.hand import Hand
from pinik.model.robot import Robot
from pinik.parallel.pool import Pool, run_chunks
from pinik.path.tunnel import PathResult, track


def track_many(
    robot: Robot,
    paths: Sequence,
    *,
    seed: int = 0,
    workers: int | None = None,
    pool: Pool | None = None,
    progress: bool = True,
    retries: int = 2,
    **options,
) -> list[PathResult | ErrorResult | None]:
    """Track many paths; ``results[i] == track(robot, paths[i], seed=seed + i, **options)``.

    Args:
        robot: the chain.
        paths: the paths, each what :func:`pinik.track` takes as ``targets``.
        seed: seed of the first path; path i uses ``seed + i``.
        workers: processes here (default: decided from the first path's cost; 1:
            this process only).
        pool: a :class:`pinik.Pool` to run on instead.
        progress: show a progress bar on standard error.
        retries: how often a path whose worker died is tracked again.
        **options: passed to every :func:`pinik.track` call (``tolerance``,
            ``world``, ``time_limit``, ...).

    Returns:
        One :class:`~pinik.PathResult` per path, an :class:`~pinik.ErrorResult`
        for a path that raised, or ``None`` for paths not done after Ctrl-C.
    """
    if not isinstance(robot, Robot):
        raise InvalidArgumentError("robot must be a pinik.Robot (from pinik.load_robot)")
    items = _items(paths, "paths")
    return _map(robot, track, items, seed, options, workers, pool, progress, retries)


def grasp_many(
    hand: Hand,
    goals: Sequence,
    *,
    seed: int = 0,
    workers: int | None = None,
    pool: Pool | None = None,
    progress: bool = True,
    retries: int = 2,
    **options,
) -> list[GraspResult | ErrorResult | None]:
    """Solve many grasps; ``results[i] == grasp(hand, *goals[i], seed=seed + i, **options)``.

    Args:
        hand: from :func:`pinik.load_hand`.
        goals: one ``(thumb_goal, finger_goals)`` pair per grasp [m], as
            :func:`pinik.grasp_goals` returns them.
        seed: seed of the first grasp; grasp i uses ``seed + i``.
        workers: processes here (default: decided from the first grasp's cost).
        pool: a :class:`pinik.Pool` to run on instead.
        progress: show a progress bar on standard error.
        retries: how often a grasp whose worker died is solved again.
        **options: passed to every :func:`pinik.grasp` call (``obj``,
            ``tolerance``, ``time_limit``, ...).

    Returns:
        One :class:`~pinik.GraspResult` per grasp, an :class:`~pinik.ErrorResult`
        for a grasp that raised, or ``None`` for grasps not done after Ctrl-C.
    """
    if not isinstance(hand, Hand):
        raise InvalidArgumentError("hand must be a pinik.Hand (from pinik.load_hand)")
    items = _items(goals, "goals")
    for i, pair in enumerate(items):
        if not isinstance(pair, (tuple, list)) or len(pair) != 2:
            raise InvalidArgumentError(
                f"goals[{i}] must be a (thumb_goal, finger_goals) pair, as pinik.grasp_goals gives"
            )
    return _map(hand, _grasp_pair, items, seed, options, workers, pool, progress, retries)


def _grasp_pair(hand: Hand, pair, **options) -> GraspResult:
    thumb_goal, finger_goals = pair
    return grasp(hand, thumb_goal, finger_goals, **options)


def _items(value, name: str) -> list:
    if isinstance(value, (str, bytes)):
        raise InvalidArgumentError(f"{name} must be a sequence, got a string")
    try:
        return list(value)
    except TypeError:
        raise InvalidArgumentError(
            f"{name} must be a sequence, got {type(value).__name__}"
        ) from None


def call_chunk(subject, fn: Callable, items: list, seeds: list[int], options: dict) -> list:
    """``fn(subject, item, seed=s, **options)`` for each item (a call that raises: its message)."""
    out: list = []
    for item, s in zip(items, seeds):
        try:
            out.append(fn(subject, item, seed=s, **options))
        except Exception as exc:  # keep the batch going; the entry says what happened
            out.append(_Failed(f"{type(exc).__name__}: {exc}"))
    return out


class _Failed(str):
    """The message of a call that raised (told apart from a result by its type)."""


def _map(subject, fn, items, seed, options, workers, pool, progress, retries) -> list:
    """The calls of :func:`track_many` and :func:`grasp_many`: checked, run, in order."""
    seed = check_seed(seed, generator=False, none=False)
    progress = check_flag(progress, "progress")
    retries = check_count(retries, "retries", minimum=0)
    workers = _checked_where(workers, pool)
    _check_options(grasp if fn is _grasp_pair else fn, options)
    n = len(items)
    slots = pool.workers if pool is not None else workers or os.cpu_count() or 1
    size = max(1, min(16, n // (8 * slots)))
    chunks = [(i, min(i + size, n)) for i in range(0, n, size)]
    out = _Answers(n, chunks, Progress(n, enabled=progress))

    def job(k: int):
        i, j = chunks[k]
        return k, call_chunk, (fn, items[i:j], [seed + r for r in range(i, j)], options)

    def on_pool(runner: Pool, todo: list[int]) -> None:
        runner.run(subject, (job(k) for k in todo), out.accept, out.lost, retries)

    try:
        todo = list(range(len(chunks)))
        if pool is not None:
            on_pool(pool, todo)
        else:
            run_chunks(
                subject,
                todo,
                job,
                out.accept,
                lambda k: chunks[k][1] - chunks[k][0],
                workers,
                on_pool,
            )
    except KeyboardInterrupt:
        if out.bar.enabled:
            print(f"\ninterrupted: {out.finished} of {n} done", file=sys.stderr, flush=True)
    return out.results


def _checked_where(workers, pool) -> int | None:
    """The processes to start here (None: decided later), checked against ``pool``.

    Raises:
        InvalidArgumentError: both are given, ``pool`` is not a Pool, or ``workers`` is not a count.
    """
    if workers is not None and pool is not None:
        raise InvalidArgumentError("pass either workers (processes here) or pool, not both")
    if pool is not None and not isinstance(pool, Pool):
        raise InvalidArgumentError(f"pool must be a pinik.Pool, got {type(pool).__name__}")
    return check_count(workers, "workers", none=True)


def _check_options(target: Callable, options: dict) -> None:
    """Raises InvalidArgumentError unless every option is a keyword of ``target`` (seed aside)."""
    if "seed" in options:
        raise InvalidArgumentError("pass seed= itself: call i uses seed + i")
    allowed = [n for n in list(inspect.signature(target).parameters)[2:] if n != "seed"]
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise InvalidArgumentError(
            f"{target.__name__}_many() got unknown option(s) {unknown}; it takes every keyword "
            f"of pinik.{target.__name__}: {', '.join(allowed)}"
        )


class _Answers:
    """The answers of a batch of calls, in order, filled chunk by chunk as chunks come back.

    A call that raised becomes an :class:`~pinik.ErrorResult`; so does every call of
    a chunk whose worker process died. The progress bar counts the calls answered.
    """

    def __init__(self, n: int, chunks: list[tuple[int, int]], bar: Progress) -> None:
        self.results: list = [None] * n
        self.chunks, self.bar = chunks, bar
        self.finished = 0

    def accept(self, k: int, answers: list) -> None:
        """The answers of chunk ``k``."""
        for m, answer in enumerate(answers):
            i = self.chunks[k][0] + m
            self.results[i] = ErrorResult(i, str(answer)) if isinstance(answer, _Failed) else answer
        self._count(len(answers))

    def lost(self, k: int) -> None:
        """Chunk ``k`` is lost: its worker process died."""
        i, j = self.chunks[k]
        self.results[i:j] = [
            ErrorResult(r, "the worker process died on this call") for r in range(i, j)
        ]
        self._count(j - i)

    def _count(self, calls: int) -> None:
        self.finished += calls
        self.bar.update(self.finished)
