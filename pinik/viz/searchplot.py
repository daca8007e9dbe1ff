"""What the global search did for one target, as data (:class:`SearchTrace`) and as a picture.

:func:`search_trace` runs the search of :func:`pinik.solve` again for a target
through :func:`pinik.search.minimize.minimize` with a recorder (the compiled search keeps
no trace; the Python driver runs the same method and gives the same minima for
the same seed). :func:`plot_search` draws, projected on the two joints that
separate the minima most (:func:`separating_joints`), the samples, the reduced
sample, the points local searches started from and the minima found, and beside
them the Bayesian estimate of the number of minima, ``W = w(n − 1)/(n − w − 2)``,
against rounds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pinik.core.errors import InvalidArgumentError
from pinik.search.minimize import LocalRuns, SearchResult, bayes_estimate
from pinik.viz.scene import png_bytes

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from pinik.collision.world import World
    from pinik.ik.result import IKResult
    from pinik.model.robot import Robot

__all__ = ["SearchTrace", "plot_search", "search_png", "search_trace", "separating_joints"]


@dataclass
class SearchTrace:
    """What one run of the global search did, round by round (joint coordinates θ [rad or m]).

    Attributes:
        joint_names: name of each coordinate (the robot's degrees of freedom).
        lower, upper: the search box per coordinate.
        periodic: coordinates compared modulo 2π.
        center: centre of the sampled turn of each periodic coordinate.
        samples: every point drawn (n, d), with ``sample_round`` (n,) the round it was drawn in.
        reduced: the reduced sample after the last round (m, d), best first.
        seeds: the points local searches started from (k, d), with ``seed_round``.
        ends: the local searches' end points (l, d); ``end_success``: they met the
            tolerance; ``end_walk``: they were steps along a curve of solutions.
        rounds: round numbers (0: the searches from hints) at which ``found``
            (distinct successful minima) and ``estimate`` (W, ∞ while undefined) were taken.
        minima: the distinct solutions the search gave, best first (the θ of
            ``result.solutions``; the closest configuration when none was reached).
        result: the search's answer packaged as :func:`pinik.solve` packages it.
        search: the raw search result (stop reason, counts).
    """

    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    periodic: np.ndarray
    center: np.ndarray
    samples: np.ndarray
    sample_round: np.ndarray
    reduced: np.ndarray
    seeds: np.ndarray
    seed_round: np.ndarray
    ends: np.ndarray
    end_success: np.ndarray
    end_walk: np.ndarray
    rounds: np.ndarray
    found: np.ndarray
    estimate: np.ndarray
    minima: np.ndarray
    result: IKResult = field(repr=False)
    search: SearchResult = field(repr=False)

    def wrapped(self, x: np.ndarray) -> np.ndarray:
        """``x`` (n, d) with periodic coordinates brought into the turn around ``center``."""
        x = np.array(x, dtype=float, copy=True).reshape(-1, len(self.lower))
        p, c = self.periodic, self.center
        x[:, p] = c[p] + np.mod(x[:, p] - c[p] + np.pi, 2 * np.pi) - np.pi
        return x


class _Recorder:
    """The search tracer that collects a :class:`SearchTrace`'s arrays."""

    def __init__(self, dim: int) -> None:
        self.dim = dim
        self.points: list[np.ndarray] = []
        self.point_round: list[int] = []
        self.last_reduced = np.empty((0, dim))
        self.starts: list[np.ndarray] = []
        self.start_round: list[int] = []
        self.end_x: list[np.ndarray] = []
        self.end_ok: list[np.ndarray] = []
        self.end_walk: list[bool] = []
        self.counts: list[tuple[int, int, float]] = []

    def samples(self, round: int, x: np.ndarray, f: np.ndarray) -> None:
        """Keep the round's points."""
        self.points.append(np.array(x, dtype=float))
        self.point_round.extend([round] * len(x))

    def reduced(self, round: int, x: np.ndarray, f: np.ndarray) -> None:
        """Keep the latest reduced sample."""
        self.last_reduced = np.array(x, dtype=float)

    def seeds(self, round: int, x: np.ndarray) -> None:
        """Keep the round's start points."""
        self.starts.append(np.array(x, dtype=float).reshape(-1, self.dim))
        self.start_round.extend([round] * len(x))

    def local_ends(self, round: int, runs: LocalRuns, walk: bool) -> None:
        """Keep a batch of local searches' ends."""
        self.end_x.append(np.array(runs.x, dtype=float).reshape(-1, self.dim))
        self.end_ok.append(np.array(runs.success, dtype=bool))
        self.end_walk.extend([walk] * len(runs.x))

    def minima(self, round: int, x: np.ndarray, solutions: int, w: int, n: int) -> None:
        """Keep the round's count of minima and its estimate W."""
        self.counts.append((round, solutions, bayes_estimate(w, n)))


def _stack(parts: list[np.ndarray], dim: int) -> np.ndarray:
    return np.vstack(parts) if parts else np.empty((0, dim))


def search_trace(
    robot: Robot,
    target: Any,
    *,
    seed: int = 0,
    all_solutions: bool = True,
    max_solutions: int | None = None,
    preset=None,
    distinct: float | None = None,
    tolerance: float | None = None,
    orientation_tolerance: float | None = None,
    world: World | None = None,
) -> SearchTrace:
    """Run the global search of :func:`pinik.solve` for ``target`` and record what it did.

    ``target`` may be a target set (see :func:`pinik.solve`); the trace is then the
    search over the whole set (``solve`` searches a set whose parts share no
    joint part by part).

    The arguments are those of :func:`pinik.solve`. Without a world the search
    is the one ``solve(..., method="global search")`` runs (the compiled search
    and :func:`~pinik.search.minimize.minimize` give the same minima for the same
    seed), so ``trace.result.solutions`` are its solutions; on an arm with a
    closed form (``robot.kinematic_family``), plain ``solve`` answers pose
    targets without a search, and the trace shows what the search would do.
    With a world the search is the collision-checked one of
    ``solve(..., world=)`` (which may answer a single-solution call from the
    plain search first, when its answer is free).

    Returns:
        A :class:`SearchTrace`.
    """
    from pinik.core.stream import Stream
    from pinik.ik.options import CollisionOptions, SolveOptions
    from pinik.ik.problems import make_problem, search
    from pinik.ik.result import assemble

    options = SolveOptions(
        all_solutions=all_solutions,
        max_solutions=max_solutions,
        distinct=distinct,
        tolerance=tolerance,
        orientation_tolerance=orientation_tolerance,
        preset=preset,
        seed=seed,
        collision=CollisionOptions() if world is None else CollisionOptions(world, True),
    )
    problem = make_problem(robot, target, options)
    box = problem.box
    rec = _Recorder(box.dim)
    found = search(problem, options, Stream(seed), time.perf_counter(), trace=rec)
    result = assemble(robot, problem.target, options.settings, found, options.max_solutions)
    chosen = result.solutions if result.reached else (result.best,)
    rounds = np.array([r for r, _, _ in rec.counts], dtype=int)
    return SearchTrace(
        joint_names=tuple(robot.joint_names),
        lower=box.lower.copy(),
        upper=box.upper.copy(),
        periodic=box.periodic.copy(),
        center=box.center.copy(),
        samples=_stack(rec.points, box.dim),
        sample_round=np.array(rec.point_round, dtype=int),
        reduced=rec.last_reduced,
        seeds=_stack(rec.starts, box.dim),
        seed_round=np.array(rec.start_round, dtype=int),
        ends=_stack(rec.end_x, box.dim),
        end_success=np.concatenate(rec.end_ok) if rec.end_ok else np.empty(0, bool),
        end_walk=np.array(rec.end_walk, dtype=bool),
        rounds=rounds,
        found=np.array([s for _, s, _ in rec.counts], dtype=int),
        estimate=np.array([e for _, _, e in rec.counts], dtype=float),
        minima=robot.theta_from_q(np.array([s.q for s in chosen], dtype=float)).reshape(
            len(chosen), box.dim
        ),
        result=result,
        search=found,
    )


def _spread(x: np.ndarray, periodic: np.ndarray) -> np.ndarray:
    """Variance of each coordinate of ``x`` (n, d), periodic ones about their circular mean."""
    x = np.asarray(x, dtype=float)
    dev = x - x.mean(axis=0)
    if periodic.any():
        mean = np.angle(np.exp(1j * x[:, periodic]).mean(axis=0))
        dev[:, periodic] = np.angle(np.exp(1j * (x[:, periodic] - mean)))
    return (dev**2).mean(axis=0)


def separating_joints(trace: SearchTrace) -> tuple[int, int]:
    """The two coordinates along which the minima spread most (largest variance first).

    Periodic coordinates are measured the short way round their circular mean.
    With fewer than two minima the local searches' ends decide, then the samples.
    A one-coordinate search gives ``(0, 0)``.
    """
    d = len(trace.lower)
    if d < 2:
        return 0, 0
    for points in (trace.minima, trace.ends, trace.samples):
        if len(points) >= 2:
            order = np.argsort(-_spread(points, trace.periodic), kind="stable")
            return int(order[0]), int(order[1])
    return 0, 1


def plot_search(trace: SearchTrace, path: str | Path | None = None) -> Figure:
    """Draw a :class:`SearchTrace`: the search in joint space and the estimate against rounds.

    Left: samples (grey), the reduced sample (blue), the local searches' starts
    (orange crosses) and ends (green: reached the target, black: missed it;
    walks along curves of solutions light green), and the minima (red stars,
    numbered as ``result.solutions``, 0 the best), on the two joints of
    :func:`separating_joints`, periodic joints within one turn. Right: distinct
    minima found and the Bayesian estimate W of the number of minima after each
    round (W is drawn where finite).

    Args:
        trace: from :func:`search_trace`.
        path: also save the figure there as PNG (folders created).

    Returns:
        The matplotlib figure (no window is opened).
    """
    if not isinstance(trace, SearchTrace):
        raise InvalidArgumentError(
            f"plot_search needs a SearchTrace (from search_trace), got {type(trace).__name__}"
        )
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 4.2), dpi=90, layout="constrained")
    ax, bx = fig.subplots(1, 2, width_ratios=(1.15, 1.0))
    _draw_joint_space(ax, trace)
    _draw_estimate(bx, trace)
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, format="png")
    return fig


def _draw_joint_space(ax, trace: SearchTrace) -> None:
    """The left panel of :func:`plot_search`: where the search looked, on two joints."""
    i, j = separating_joints(trace)
    layers = [
        (trace.samples, dict(s=4, c="0.75", label=f"samples ({len(trace.samples)})")),
        (trace.reduced, dict(s=9, c="tab:blue", label=f"reduced sample ({len(trace.reduced)})")),
        (trace.seeds, dict(s=30, c="tab:orange", marker="x", label=f"starts ({len(trace.seeds)})")),
        (
            trace.ends[~trace.end_walk & trace.end_success],
            dict(s=10, c="tab:green", label="local ends, reached"),
        ),
        (
            trace.ends[~trace.end_walk & ~trace.end_success],
            dict(s=6, c="0.2", label="local ends, missed"),
        ),
        (trace.ends[trace.end_walk], dict(s=6, c="#9fd89f", label="walk ends")),
    ]
    for points, style in layers:
        if len(points):
            w = trace.wrapped(points)
            ax.scatter(w[:, i], w[:, j], linewidths=1.0, **style)
    if len(trace.minima):
        m = trace.wrapped(trace.minima)
        kind = "minima" if trace.result.reached else "closest"
        ax.scatter(
            m[:, i],
            m[:, j],
            s=110,
            marker="*",
            c="tab:red",
            edgecolors="k",
            linewidths=0.5,
            zorder=5,
            label=f"{kind} ({len(m)})",
        )
        for k, (a, b) in enumerate(m[:, [i, j]]):
            ax.annotate(str(k), (a, b), xytext=(4, 4), textcoords="offset points", fontsize=8)
    names = trace.joint_names
    ax.set_xlabel(f"θ{i + 1} {names[i]}")
    ax.set_ylabel(f"θ{j + 1} {names[j]}")
    ax.set_title("where the search looked (joints that separate the minima most)", fontsize=10)
    ax.legend(fontsize=7, loc="best", framealpha=0.8)


def _draw_estimate(bx, trace: SearchTrace) -> None:
    """The right panel of :func:`plot_search`: minima found and the estimate W per round."""
    bx.step(trace.rounds, trace.found, where="post", c="tab:red", label="w: distinct minima")
    finite = np.isfinite(trace.estimate)
    if finite.any():
        bx.plot(
            trace.rounds[finite],
            trace.estimate[finite],
            "o-",
            ms=3,
            c="tab:blue",
            label="W = w(n−1)/(n−w−2)",
        )
    bx.set_xlabel("round")
    bx.set_ylabel("number of minima")
    bx.set_title(f"Bayesian estimate (stopped: {trace.search.stop_reason})", fontsize=10)
    bx.legend(fontsize=8, loc="best")
    bx.grid(alpha=0.3)


def search_png(trace: SearchTrace) -> bytes:
    """:func:`plot_search` of ``trace`` as PNG bytes (about 40–80 kB)."""
    return png_bytes(plot_search(trace))
