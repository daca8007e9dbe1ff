"""Where to put a robot's base: :func:`place_base`, its region and its score.

A :class:`BaseRegion` is a box of (x, y, yaw) at a height; :func:`place_base`
searches it with pinik's own global search (:func:`pinik.search.minimize.minimize`) on
the smooth score of :func:`placement_scores`, then evaluates the best
placements in full with :func:`pinik.evaluate_design`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin

from pinik.analysis.design import (
    TargetParts,
    check_base,
    check_paths,
    check_robot,
    check_targets,
    evaluate_design,
    margin_fractions,
    world_in_base,
)
from pinik.analysis.options import DesignOptions, PlacementOptions, from_keywords
from pinik.analysis.report import DesignReport
from pinik.batch.solve import first_chunk, solve_many
from pinik.collision.world import World
from pinik.core.box import Box
from pinik.core.checks import check_number
from pinik.core.errors import InvalidArgumentError
from pinik.core.stream import Stream
from pinik.ik.settings import Settings, resolve_settings
from pinik.ik.targets import Targets
from pinik.model.robot import Robot
from pinik.parallel.pool import Pool
from pinik.search.minimize import LocalRuns, minimize

__all__ = ["BasePlacement", "BaseRegion", "PlacementOptions", "place_base", "placement_scores"]

_TWO_PI = 2.0 * math.pi


def _triple(value, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgumentError(f"BaseRegion {name} must be three numbers (x, y, yaw)") from None
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise InvalidArgumentError(
            f"BaseRegion {name} must be three finite numbers (x [m], y [m], yaw [rad]), "
            f"got {value!r}"
        )
    return arr


@dataclass(frozen=True)
class BaseRegion:
    """Where a base may stand: a box of (x, y, yaw) in the world, at height ``z``.

    A yaw range of a full turn or more is searched as an angle (periodic);
    ``lower[2] == upper[2]`` fixes the yaw, and so on for x and y.

    Attributes:
        lower: (x [m], y [m], yaw [rad]) lower corner.
        upper: (x [m], y [m], yaw [rad]) upper corner.
        z: height of the base frame [m].

    Raises:
        InvalidArgumentError: not three finite numbers each, or ``lower`` above ``upper``.
    """

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    z: float = 0.0

    def __post_init__(self) -> None:
        lower, upper = _triple(self.lower, "lower"), _triple(self.upper, "upper")
        bad = [n for n, lo, hi in zip(("x", "y", "yaw"), lower, upper) if lo > hi]
        if bad:
            raise InvalidArgumentError(
                f"BaseRegion lower is above upper in {', '.join(bad)}: "
                f"lower={lower.tolist()}, upper={upper.tolist()}; swap them"
            )
        z = check_number(self.z, "BaseRegion z", minimum=-math.inf, strict=False)
        object.__setattr__(self, "lower", tuple(float(v) for v in lower))
        object.__setattr__(self, "upper", tuple(float(v) for v in upper))
        object.__setattr__(self, "z", float(z))

    @property
    def box(self) -> Box:
        """The region as a search box over (x, y, yaw)."""
        lower, upper = np.array(self.lower), np.array(self.upper)
        periodic = np.array([False, False, upper[2] - lower[2] >= _TWO_PI - 1e-9])
        return Box(lower, upper, periodic, 0.5 * (lower + upper))

    def placement(self, x: float, y: float, yaw: float) -> pin.SE3:
        """The base placement at (x [m], y [m], yaw [rad]) and the region's height."""
        return pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, float(yaw)), np.array([x, y, self.z]))


@dataclass(frozen=True, eq=False)
class BasePlacement:
    """A candidate base placement and how the robot does there.

    Attributes:
        placement: the base frame in the world.
        score: the search's score there (:func:`placement_scores`; lower is better) [m].
        report: the full :class:`DesignReport` at this placement.
    """

    placement: pin.SE3
    score: float
    report: DesignReport

    @property
    def xy_yaw(self) -> tuple[float, float, float]:
        """(x [m], y [m], yaw [rad]) of the placement."""
        t = self.placement.translation
        yaw = float(pin.rpy.matrixToRpy(self.placement.rotation)[2])
        return float(t[0]), float(t[1]), yaw


class _Scorer:
    """The placement score of many bases: one compiled batch of single-solution searches.

    Target i is solved with seed ``seed + i`` at every base (as ``solve_many``
    does for one base), so a base's score does not depend on the others in the
    batch, nor on where it runs: here (one compiled batch), on a Dask
    ``client`` (the same compiled batch cut into one task per block of
    placements) or through ``solve_many`` on a pool or processes (one batch per
    placement).
    """

    def __init__(
        self, robot: Robot, parts: TargetParts, settings: Settings, options: PlacementOptions
    ) -> None:
        self.robot, self.parts, self.settings = robot, parts, settings
        self.seed, self.slack = options.seed, options.slack_weight
        self.runner = options.design.runner
        self.evaluations = 0
        self.shared: Any = None  # the robot scattered to a Dask client

    def __call__(self, placements: Sequence[pin.SE3]) -> np.ndarray:
        n, m = len(placements), self.parts.n
        if n == 0:
            return np.zeros(0)
        self.evaluations += n
        perr, oerr, q, reached = self._searched(placements)
        s = self.settings
        miss = np.maximum(perr - s.tolerance, 0.0) + s.alpha * np.maximum(
            oerr - s.orientation_tolerance, 0.0
        )
        theta = np.array([self.robot.theta_from_q(row) for row in q]).reshape(len(q), -1)
        frac = np.where(reached, margin_fractions(self.robot, theta), 0.0)
        return miss.reshape(n, m).sum(axis=1) + self.slack * (1.0 - frac.reshape(n, m).mean(axis=1))

    def _searched(self, placements: Sequence[pin.SE3]) -> tuple[np.ndarray, ...]:
        """Position and orientation errors, q and reached of every target at every placement.

        Rows are placement by placement, target by target.
        """
        client = self.runner.get("client")
        if client is not None or all(v is None for v in self.runner.values()):
            n, m = len(placements), self.parts.n
            goals = np.vstack([self.parts.goals(b) for b in placements])
            seeds = np.tile(np.uint64(self.seed) + np.arange(m, dtype=np.uint64), n)
            packed = self._first(goals, seeds, n, client)
            numbers = packed["numbers"]
            return numbers[:, 0], numbers[:, 1], packed["q"], packed["reached"]
        runs = [
            solve_many(
                self.robot,
                self.parts.in_base(b),
                seed=self.seed,
                preset=self.settings,
                progress=False,
                **self.runner,
            )
            for b in placements
        ]
        return (
            np.concatenate([r.position_error for r in runs]),
            np.concatenate([r.orientation_error for r in runs]),
            np.vstack([r.q for r in runs]),
            np.concatenate([r.reached for r in runs]),
        )

    def _first(self, goals: np.ndarray, seeds: np.ndarray, n: int, client) -> dict:
        """:func:`~pinik.batch.solve.first_chunk` of the rows here, or Dask tasks of placements."""
        if client is None:
            return first_chunk(self.robot, goals, seeds, self.settings)
        workers = max(len(client.scheduler_info()["workers"]), 1)
        cuts = np.linspace(0, n, min(n, 2 * workers) + 1).round().astype(int) * self.parts.n
        if self.shared is None:  # one copy on the cluster for every call
            self.shared = client.scatter(self.robot, broadcast=True, hash=False)
        robot = self.shared
        futures = [
            client.submit(first_chunk, robot, goals[i:j], seeds[i:j], self.settings, pure=False)
            for i, j in zip(cuts[:-1], cuts[1:])
        ]
        parts = client.gather(futures)
        return {
            name: np.concatenate([p[name] for p in parts]) for name in ("numbers", "q", "reached")
        }


class _PlacementProblem:
    """The base-placement search as a :class:`pinik.search.minimize.Problem` over (x, y, yaw).

    Local searches are bounded Nelder-Mead runs (scipy) over the coordinates
    the region lets vary; every end point counts as a minimum. Every placement
    scored is kept (``seen``), so the best ones sampled compete with the minima.
    """

    def __init__(self, region: BaseRegion, score: _Scorer, max_evaluations: int) -> None:
        self.region, self.score, self.max_evaluations = region, score, max_evaluations
        box = region.box
        self.box = box
        self.free = box.upper > box.lower
        self.step = 0.1 * np.where(box.periodic, _TWO_PI, box.upper - box.lower)
        self.seen_x: list[np.ndarray] = []
        self.seen_f: list[np.ndarray] = []

    def placements(self, x: np.ndarray) -> list[pin.SE3]:
        return [self.region.placement(*row) for row in np.atleast_2d(x)]

    def scores(self, x: np.ndarray) -> np.ndarray:
        """The score at each row of ``x`` (remembered)."""
        x = np.atleast_2d(np.asarray(x, dtype=float)).copy()
        f = self.score(self.placements(x))
        self.seen_x.append(x)
        self.seen_f.append(f)
        return f

    def objective(self, x: np.ndarray, known: np.ndarray) -> np.ndarray:
        return self.scores(x)

    def best(self, minima: list, count: int, distinct: float) -> list[tuple[np.ndarray, float]]:
        """The ``count`` best placements among ``minima`` and every one scored.

        Two placements closer than ``distinct`` (a fraction of the region's size) are one.
        """
        xs = [m.x for m in minima] + [x for block in self.seen_x for x in block]
        fs = [m.f for m in minima] + [float(f) for block in self.seen_f for f in block]
        kept: list[tuple[np.ndarray, float]] = []
        for k in np.argsort(np.array(fs), kind="stable").tolist():
            x = np.asarray(xs[k])
            if all(
                np.linalg.norm(self.box.delta(x, y) / self.box.scale) >= distinct for y, _ in kept
            ):
                kept.append((x, fs[k]))
                if len(kept) == count:
                    break
        return kept

    def local(self, x0: np.ndarray, first_only: bool) -> LocalRuns:
        from scipy.optimize import minimize as scipy_minimize

        free, box = self.free, self.box
        bounds = [
            (None, None) if box.periodic[k] else (box.lower[k], box.upper[k])
            for k in np.flatnonzero(free)
        ]
        xs, fs = [], []
        for start in np.atleast_2d(x0):
            full = start.copy()

            def f(v, full=full):
                full[free] = v
                return float(self.scores(full)[0])

            if free.any():
                v0 = start[free]
                simplex = np.vstack(
                    [v0] + [v0 + np.eye(len(v0))[k] * self.step[free][k] for k in range(len(v0))]
                )
                for k, (lo, hi) in enumerate(bounds):
                    if lo is not None:
                        simplex[:, k] = np.clip(simplex[:, k], lo, hi)
                res = scipy_minimize(
                    f,
                    v0,
                    method="Nelder-Mead",
                    bounds=bounds,
                    options={
                        "maxfev": self.max_evaluations,
                        "initial_simplex": simplex,
                        "xatol": 1e-4,
                        "fatol": 1e-7,
                    },
                )
                full[free] = res.x
                value = float(res.fun)
            else:
                value = f(start[free])
            xs.append(full.copy())
            fs.append(value)
        x = np.array(xs).reshape(-1, box.dim)
        return LocalRuns(x, np.array(fs), np.ones(len(xs), dtype=bool))


def _scorer(robot: Robot, targets, paths, options: PlacementOptions) -> _Scorer:
    """The placement score of the targets and every path point (checked arguments)."""
    world_targets = check_targets(targets)
    path_list = check_paths(paths)
    goals = np.vstack([world_targets.goals] + [p.goals for p in path_list])
    settings = resolve_settings(
        options.preset,
        tolerance=options.tolerance,
        orientation_tolerance=options.orientation_tolerance,
    )
    cheap = replace(settings, max_local=min(settings.max_local, options.search_local))
    return _Scorer(robot, TargetParts(Targets(goals)), cheap, options)


def placement_scores(
    robot: Robot,
    targets,
    placements: Sequence[pin.SE3],
    *,
    paths=None,
    seed: int = 0,
    slack_weight: float = 1e-3,
    search_local: int = 16,
    preset: str | Settings | None = None,
    tolerance: float | None = None,
    orientation_tolerance: float | None = None,
    pool: Pool | None = None,
    client=None,
    workers: int | None = None,
    options: PlacementOptions | None = None,
) -> np.ndarray:
    """The score :func:`place_base` minimises, at each of ``placements`` (lower is better) [m].

    ``score = Σ_i miss_i + w · (1 − mean_i s_i)`` over the targets and every
    path point, from one single-solution search per target (with at most
    ``search_local`` local searches, so a target out of reach costs little):
    ``miss_i`` is how far the closest configuration found is from being
    reached, the position error beyond the tolerance plus α times the
    orientation error beyond its tolerance [m]; ``s_i`` in [0, 1] is the
    solution's smallest joint margin as a fraction of half its joint's range
    (1 for continuous joints, 0 for a target not reached). A placement that
    reaches everything scores at most ``w``; one that misses by more than ``w``
    in total always scores worse.

    Args:
        robot: the chain.
        targets: the targets in the world (as for :func:`evaluate_design`).
        placements: base placements in the world.
        paths: paths whose points count as targets too.
        seed: target i is searched with seed ``seed + i`` at every placement.
        slack_weight: w [m].
        search_local: local searches per target and placement at most.
        preset: settings preset or Settings.
        tolerance: position tolerance [m].
        orientation_tolerance: orientation tolerance [rad].
        pool: a :class:`pinik.Pool` to run the searches on (one batch per placement).
        client: a ``dask.distributed.Client``: the batch of all placements runs
            there as tasks of whole placements (same scores as here).
        workers: processes here (one batch per placement); default: one batch
            for all placements in this process.
        options: ``seed`` to ``workers`` as one :class:`PlacementOptions` value
            (those keywords then stay at their defaults; the search's budget
            fields are not used here): the score :func:`place_base` minimises
            with the same options.
    """
    robot = check_robot(robot)
    keywords = {
        "seed": seed,
        "slack_weight": slack_weight,
        "search_local": search_local,
        "preset": preset,
        "tolerance": tolerance,
        "orientation_tolerance": orientation_tolerance,
        "pool": pool,
        "client": client,
        "workers": workers,
    }
    opts = from_keywords(PlacementOptions, options, keywords)
    placements = [check_base(b) for b in placements]
    return _scorer(robot, targets, paths, opts)(placements)


def place_base(
    robot: Robot,
    targets,
    *,
    region: BaseRegion,
    paths=None,
    world: World | None = None,
    seed: int = 0,
    pool: Pool | None = None,
    client=None,
    workers: int | None = None,
    candidates: int = 5,
    rounds: int = 4,
    samples: int = 48,
    local_searches: int = 12,
    local_evaluations: int = 60,
    slack_weight: float = 1e-3,
    search_local: int = 16,
    progress: bool = False,
    preset: str | Settings | None = None,
    tolerance: float | None = None,
    orientation_tolerance: float | None = None,
    options: PlacementOptions | None = None,
) -> list[BasePlacement]:
    """Where to put a robot's base so that it does the task best.

    The region is searched with pinik's own global search
    (:func:`pinik.search.minimize.minimize`, multi-level single linkage over (x, y,
    yaw), Nelder-Mead local searches) on the smooth score of
    :func:`placement_scores`; the best ``candidates`` distinct placements it
    finds are evaluated in full with :func:`evaluate_design` (all solutions,
    paths, the world). Every batch runs where ``pool``, ``client`` or
    ``workers`` say; the same seed gives the same placements wherever they run.

    Args:
        robot: the chain.
        targets: the targets in the world (as for :func:`evaluate_design`).
        region: where the base may stand.
        paths: paths to track, in the world (their points count in the score).
        world: obstacles in the world, for the full evaluations (the score
            itself ignores them).
        seed: seed of the search and of the evaluations (same seed, same answer).
        pool: a :class:`pinik.Pool` for the scoring batches and the evaluations.
        client: a ``dask.distributed.Client``: the scoring batches and the
            evaluations' target searches run there; the evaluations' paths
            and collision checks do not (see :func:`evaluate_design`).
        workers: processes here for the scoring batches and the evaluations
            (with a client: for the evaluations' paths only).
        candidates: placements to evaluate in full and return.
        rounds: rounds of the global search.
        samples: placements sampled per round.
        local_searches: Nelder-Mead runs at most.
        local_evaluations: score evaluations per Nelder-Mead run at most.
        slack_weight: w of the score [m].
        search_local: local IK searches per target in the score at most.
        progress: show progress bars of the evaluations on standard error.
        preset: settings preset or Settings.
        tolerance: position tolerance [m].
        orientation_tolerance: orientation tolerance [rad].
        options: ``seed`` to ``orientation_tolerance`` as one
            :class:`PlacementOptions` value (those keywords then stay at their defaults).

    Returns:
        Up to ``candidates`` :class:`BasePlacement`, best first: those whose
        report reaches every target and path first, then by score.

    Raises:
        InvalidArgumentError: bad arguments (before any search).
    """
    robot = check_robot(robot)
    _check_region(region)
    keywords = {
        "seed": seed,
        "pool": pool,
        "client": client,
        "workers": workers,
        "candidates": candidates,
        "rounds": rounds,
        "samples": samples,
        "local_searches": local_searches,
        "local_evaluations": local_evaluations,
        "slack_weight": slack_weight,
        "search_local": search_local,
        "progress": progress,
        "preset": preset,
        "tolerance": tolerance,
        "orientation_tolerance": orientation_tolerance,
    }
    opts = from_keywords(PlacementOptions, options, keywords)
    world_in_base(world, pin.SE3.Identity())  # checks it
    problem = _PlacementProblem(
        region, _scorer(robot, targets, paths, opts), opts.local_evaluations
    )
    found = minimize(problem, region.box, Stream(opts.seed), opts.search)
    best = problem.best(found.minima, opts.candidates, 0.05)
    placements = [(region.placement(*x), f) for x, f in best]
    return _evaluated(robot, targets, paths, world, placements, opts.design)


def _check_region(region) -> None:
    """Raises InvalidArgumentError unless ``region`` is a :class:`BaseRegion`."""
    if not isinstance(region, BaseRegion):
        raise InvalidArgumentError(
            f"region must be a pinik.BaseRegion(lower=(x, y, yaw), upper=(x, y, yaw)), "
            f"got {type(region).__name__}"
        )


def _evaluated(
    robot: Robot,
    targets,
    paths,
    world: World | None,
    placements: list[tuple[pin.SE3, float]],
    options: DesignOptions,
) -> list[BasePlacement]:
    """The candidate placements (with their scores) evaluated in full, best first.

    Those whose report reaches every target and path come first, then by score.
    """
    out = []
    for placement, score in placements:
        report = evaluate_design(
            robot, targets, paths=paths, world=world, base=placement, options=options
        )
        out.append(BasePlacement(placement, float(score), report))
    out.sort(key=lambda c: (not c.report.all_reached, c.score))
    return out
