"""A batch's answers: :class:`BatchResult` (arrays, a row per target) and :class:`ErrorResult`.

A chunk's answers travel between processes, and are checkpointed, as a dict of
arrays (the packed answers below); :meth:`BatchResult.fill` stores them,
:meth:`BatchResult.packed` gives them back, and ``result[i]`` makes the
:class:`~pinik.IKResult` of target i only when it is asked for.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pinik.ik.result import IKResult, Solution, found_by
from pinik.ik.targets import Target, as_target
from pinik.model.robot import Robot
from pinik.search.minimize import SearchStats


@dataclass(frozen=True)
class ErrorResult:
    """The answer for a target that could not be solved (bad input, or a lost worker)."""

    index: int
    message: str
    reached: bool = False
    best: None = None
    solutions: tuple = ()

    def to_dict(self) -> dict:
        """The error as a JSON-ready dictionary, its keys the names of the attributes."""
        return {"index": self.index, "message": self.message, "reached": False}


# ------------------------------------------------------------ packed answers
# A chunk's answers travel (and are checkpointed) as a dict of arrays, rows in
# target order: "reached" (c,), "counts" (c,) solutions per target (the best
# alone when not reached; 0 for an error), "q" (m, nq) and "numbers" (m, 4:
# position error, orientation error, cost, reached) of the solutions, best
# first, "stats" (c, 6: rounds, samples, local searches, successes, elapsed,
# distinct solutions), "stop" (c,) codes into "stop_names", optionally "status"
# (c,) codes into "status_names" (the IKResult status: without them it follows
# "reached"), and, when targets raised, "error_rows" and "error_messages".
STATS_COLUMNS = ("rounds", "samples", "local_searches", "successes", "elapsed", "solutions")
FIRST_STOPS = (
    "first_solution",
    "max_local",
    "max_rounds",
    "closest_converged",
    "beyond_reach",
    "closed_form",
)
"""The stop reasons of a first-solution search, in the order of their codes."""


def pack(results: list, nq: int) -> dict:
    """Results (an :class:`IKResult`, or an error message) as the packed arrays."""
    n = len(results)
    reached = np.zeros(n, dtype=bool)
    counts = np.zeros(n, dtype=np.int64)
    qs, numbers, stats, stops = [], [], np.zeros((n, len(STATS_COLUMNS))), []
    statuses = []
    for i, r in enumerate(results):
        stops.append(r.stats.stop_reason if isinstance(r, IKResult) else "")
        statuses.append(r.status if isinstance(r, IKResult) else "")
        if not isinstance(r, IKResult):
            continue
        reached[i] = r.reached
        sols = list(r.solutions) if r.reached else [r.best]
        counts[i] = len(sols)
        for s in sols:
            qs.append(s.q)
            numbers.append([s.position_error, s.orientation_error, s.cost, float(s.reached)])
        st = r.stats
        stats[i] = [
            st.rounds,
            st.samples,
            st.local_searches,
            st.successes,
            st.elapsed,
            st.solutions,
        ]
    names, codes = np.unique(np.array(stops, dtype=str), return_inverse=True)
    status_names, status_codes = np.unique(np.array(statuses, dtype=str), return_inverse=True)
    out = {
        "reached": reached,
        "counts": counts,
        "q": np.array(qs, dtype=float).reshape(-1, nq),
        "numbers": np.array(numbers, dtype=float).reshape(-1, 4),
        "stats": stats,
        "stop": codes.astype(np.int16),
        "stop_names": names,
        "status": status_codes.astype(np.int16),
        "status_names": status_names,
    }
    failed = [i for i, r in enumerate(results) if isinstance(r, str)]
    if failed:
        out["error_rows"] = np.array(failed, dtype=np.int64)
        out["error_messages"] = np.array([results[i] for i in failed], dtype=str)
    return out


# -------------------------------------------------------------- the result
class BatchResult(Sequence):
    """The answers of :func:`solve_many`: a sequence of results backed by arrays.

    ``result[i]`` is the :class:`~pinik.IKResult` of target i (made when asked
    for), an :class:`ErrorResult` if it could not be solved, or ``None`` if the
    batch was interrupted before it. The arrays hold every target at once
    (rows of targets not done or in error are ``False`` / NaN).

    Attributes:
        targets: the targets, as given (a :class:`~pinik.Targets` or a list).
        reached: (n,) a solution meets the tolerances.
        done: (n,) the target was solved (False only after an interruption).
        q: (n, nq) the best configuration (the closest one when not reached).
        angles: (n, dof) the same as one joint value per degree of freedom [rad or m].
        position_error: (n,) of the best configuration [m].
        orientation_error: (n,) of the best configuration [rad].
        cost: (n,) the objective at the best configuration.
        solution_counts: (n,) distinct solutions found (0 when not reached).
        errors: {index: message} of the targets that raised.
        interrupted: the batch was stopped (Ctrl-C) before every target was done.
        resumed: targets whose answers were read from the checkpoint folder.
    """

    def __init__(self, robot: Robot, targets, several: bool) -> None:
        n = len(targets)
        self.robot = robot
        self.targets = targets
        self.several = several
        self.reached = np.zeros(n, dtype=bool)
        self.done = np.zeros(n, dtype=bool)
        self.q = np.full((n, robot.nq), np.nan)
        self.position_error = np.full(n, np.nan)
        self.orientation_error = np.full(n, np.nan)
        self.cost = np.full(n, np.nan)
        self.solution_counts = np.zeros(n, dtype=np.int64)
        self.errors: dict[int, str] = {}
        self.interrupted = False
        self.resumed = 0
        self._best_ok = np.zeros(n, dtype=bool)
        self._stats = np.zeros((n, len(STATS_COLUMNS)))
        self._stop = np.zeros(n, dtype=np.int16)
        self._stop_names: list[str] = [""]
        self._status = np.zeros(n, dtype=np.int16)  # codes into _status_names; "": from reached
        self._status_names: list[str] = [""]
        self._blocks: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    # ------------------------------------------------------------ filling
    def fill(self, rows: np.ndarray, packed: dict) -> None:
        """Store packed answers for the target indices ``rows`` (in that order)."""
        counts = np.asarray(packed["counts"])
        rows = np.asarray(rows, dtype=np.int64)
        if len(rows) and rows[-1] - rows[0] == len(rows) - 1:
            at: slice | np.ndarray = slice(int(rows[0]), int(rows[-1]) + 1)  # a run: no gathers
        else:
            at = rows
        q, numbers = np.asarray(packed["q"]), np.asarray(packed["numbers"])
        self.done[at] = True
        self.reached[at] = packed["reached"]
        self.solution_counts[at] = np.where(packed["reached"], counts, 0)
        self._stats[at] = packed["stats"]
        names = np.asarray(packed["stop_names"], dtype=str).tolist()
        for name in names:
            if name not in self._stop_names:
                self._stop_names.append(name)
        codes = np.array([self._stop_names.index(name) for name in names], dtype=np.int16)
        self._stop[at] = codes[np.asarray(packed["stop"], dtype=np.int64)]
        if "status" in packed:
            self._status[at] = self._codes(self._status_names, packed["status_names"])[
                np.asarray(packed["status"], dtype=np.int64)
            ]
        best: slice | np.ndarray = at
        first: slice | np.ndarray = slice(None)
        if len(q) != len(rows):  # several rows for some targets: the best is each one's first
            starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
            best, first = rows[counts > 0], starts[counts > 0]
            for k in np.flatnonzero(counts > 1) if self.several else ():
                block = slice(starts[k], starts[k] + counts[k])
                self._blocks[int(rows[k])] = (q[block].copy(), numbers[block].copy())
        self.q[best] = q[first]
        self.position_error[best] = numbers[first, 0]
        self.orientation_error[best] = numbers[first, 1]
        self.cost[best] = numbers[first, 2]
        self._best_ok[best] = numbers[first, 3] > 0.5
        for k, message in zip(packed.get("error_rows", ()), packed.get("error_messages", ())):
            self.errors[int(rows[k])] = str(message)

    @staticmethod
    def _codes(known: list[str], names) -> np.ndarray:
        """The codes in ``known`` (extended as needed) of a packed array's ``names``."""
        names = np.asarray(names, dtype=str).tolist()
        for name in names:
            if name not in known:
                known.append(name)
        return np.array([known.index(name) for name in names], dtype=np.int16)

    def error(self, i: int, message: str) -> None:
        """Mark target i as failed with ``message``."""
        self.done[i] = True
        self.errors[int(i)] = message

    def packed(self, i: int, j: int) -> dict:
        """Targets i..j-1 as packed arrays (what a checkpoint holds)."""
        rows = range(i, j)
        counts, qs, numbers = [], [], []
        for r in rows:
            if r in self.errors:
                counts.append(0)
                continue
            block = self._blocks.get(r)
            if block is not None:
                qs.append(block[0])
                numbers.append(block[1])
                counts.append(len(block[0]))
            else:
                qs.append(self.q[r : r + 1])
                numbers.append(
                    np.array(
                        [
                            [
                                self.position_error[r],
                                self.orientation_error[r],
                                self.cost[r],
                                float(self._best_ok[r]),
                            ]
                        ]
                    )
                )
                counts.append(1)
        nq = self.robot.nq
        failed = [r - i for r in rows if r in self.errors]
        out = {
            "reached": self.reached[i:j].copy(),
            "counts": np.array(counts, dtype=np.int64),
            "q": np.concatenate(qs).reshape(-1, nq) if qs else np.zeros((0, nq)),
            "numbers": np.concatenate(numbers).reshape(-1, 4) if numbers else np.zeros((0, 4)),
            "stats": self._stats[i:j].copy(),
            "stop": self._stop[i:j].copy(),
            "stop_names": np.array(self._stop_names, dtype=str),
            "status": self._status[i:j].copy(),
            "status_names": np.array(self._status_names, dtype=str),
        }
        if failed:
            out["error_rows"] = np.array(failed, dtype=np.int64)
            out["error_messages"] = np.array([self.errors[i + k] for k in failed], dtype=str)
        return out

    # ------------------------------------------------------------- reading
    def __len__(self) -> int:
        return len(self.reached)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        n = len(self)
        i = int(i)
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError(f"target index {i} out of range for {n} targets")
        if not self.done[i]:
            return None
        message = self.errors.get(i)
        if message is not None:
            return ErrorResult(i, message)
        block = self._blocks.get(i)
        angles = self.robot.angles
        if block is not None:
            qs, numbers = block
            sols = tuple(
                Solution(qs[k].copy(), *_numbers(numbers[k]), angles=angles(qs[k]))
                for k in range(len(qs))
            )
            best = sols[0]
        else:
            q = self.q[i].copy()
            best = Solution(
                q,
                float(self.position_error[i]),
                float(self.orientation_error[i]),
                float(self.cost[i]),
                bool(self._best_ok[i]),
                angles=angles(q),
            )
            sols = (best,)
        reached = bool(self.reached[i])
        st = self._stats[i]
        stats = SearchStats(
            int(st[0]),
            int(st[1]),
            int(st[2]),
            int(st[3]),
            self._stop_names[self._stop[i]],
            float(st[4]),
            int(st[5]),
        )
        status = self._status_names[self._status[i]]
        method = found_by(stats)
        found = sols if reached else ()
        return IKResult(reached, best, found, self._target(i), stats, status, method=method)

    def _target(self, i: int) -> Target:
        t = self.targets[i]
        return t if isinstance(t, Target) else as_target(t)

    def solutions(self, i: int) -> np.ndarray:
        """The distinct solutions of target i as configurations (k, nq), best first."""
        block = self._blocks.get(int(i))
        if block is not None:
            return block[0].copy()
        return self.q[i : i + 1].copy() if self.reached[i] else np.zeros((0, self.robot.nq))

    def all_solutions(self) -> tuple[np.ndarray, np.ndarray]:
        """Every target's distinct solutions at once: ``(q, offsets)``.

        Target i's solutions are ``q[offsets[i]:offsets[i + 1]]`` (best first),
        ``q`` of shape (m, nq) and ``offsets`` of shape (n + 1,).
        """
        counts = self.solution_counts
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        q = np.empty((int(offsets[-1]), self.robot.nq))
        single = (counts == 1) & self.reached
        q[offsets[:-1][single]] = self.q[single]
        for i, (block, _) in self._blocks.items():
            if self.reached[i]:
                q[offsets[i] : offsets[i + 1]] = block
        return q, offsets

    @property
    def angles(self) -> np.ndarray:
        """(n, dof) the best configurations as joint values, :meth:`pinik.Robot.angles` of ``q``."""
        return self.robot.angles(self.q)

    @property
    def stats(self) -> dict[str, np.ndarray]:
        """Search statistics per target: rounds, samples, local searches, successes, elapsed [s]."""
        return {name: self._stats[:, k].copy() for k, name in enumerate(STATS_COLUMNS)}

    @property
    def stop_reasons(self) -> np.ndarray:
        """Why each target's search stopped, (n,) strings ("" where not done or in error)."""
        return np.array(self._stop_names, dtype=str)[self._stop]

    def summary(self) -> str:
        """One line: how many targets were reached, not reached, in error and not done."""
        n = len(self)
        errors = len(self.errors)
        reached = int(self.reached.sum())
        missing = n - int(self.done.sum())
        parts = [f"{reached} reached", f"{int(self.done.sum()) - reached - errors} not reached"]
        if errors:
            parts.append(f"{errors} errors")
        if missing:
            parts.append(f"{missing} not done")
        return f"{n} targets: " + ", ".join(parts)

    def __repr__(self) -> str:
        return f"BatchResult({self.summary()})"


def _numbers(row: np.ndarray) -> tuple[float, float, float, bool]:
    """A packed solution's (position error, orientation error, cost, reached)."""
    return float(row[0]), float(row[1]), float(row[2]), bool(row[3] > 0.5)
