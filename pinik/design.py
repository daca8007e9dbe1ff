"""Design analysis: which robot, placed where, does a task best (the paper's structure analysis).

The paper motivates a *global* IK estimate by the evaluation of manipulator
structures: for the points of a task, does a design reach them, with how many
distinct solutions and how much slack? This module answers that for one robot
(:func:`evaluate_design`), for several side by side (:func:`compare_designs`)
and for where to put a robot's base (:func:`place_base`).

Targets, paths and obstacles are given in a *world* frame; ``base`` (a
``pin.SE3``) is the placement of the robot's base frame in it, and everything
is expressed in the base frame before it is solved (positions and rotations are
transformed, upright axes rotated). The measures, per target, at the best
solution:

* ``solutions``: distinct solutions, all of them searched (``solve_many`` with
  ``all_solutions=True``); with a world, ``free_solutions`` counts those free of
  collisions (robot against the world and against itself);
* ``manipulability``: Yoshikawa's ``sqrt(det(J Jᵀ))`` of the tip Jacobian rows
  the target constrains (3 linear rows for a position, 6 for a pose, 3 linear
  and the 2 tilt rows for an upright target), the product of J's singular
  values (which is ``sqrt(det(Jᵀ J))`` when there are more rows than joints);
* ``joint_margin``: the smallest distance of the configuration to a joint limit
  [rad or m]; continuous joints have no limit (``inf``).

The ranking of designs (:meth:`DesignReport.order_key`): every target and path
reached first, then more targets reached, then the worst target's solution
count (collision-free ones with a world), then the median manipulability, then
the smallest joint margin.
"""

from __future__ import annotations

import base64
import html
import io
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from . import kernels
from .batch import ErrorResult, first_chunk, solve_many
from .checks import check_count, check_flag, check_number, check_seed
from .errors import InvalidArgumentError, PinikError
from .many import track_many
from .pool import Pool
from .robot import Robot
from .search import Box, LocalRuns, SearchOptions, Stream, minimize
from .settings import Settings, resolve_settings
from .solve import solve
from .targets import Target, TargetKind, Targets
from .tunnel import PathResult, as_targets
from .world import World

__all__ = [
    "BasePlacement",
    "BaseRegion",
    "DesignComparison",
    "DesignReport",
    "PathStats",
    "compare_designs",
    "evaluate_design",
    "in_base_frame",
    "manipulability",
    "joint_margin",
    "place_base",
    "placement_scores",
]

_TWO_PI = 2.0 * math.pi


# ------------------------------------------------------- frames and inputs
def _as_targets(targets, what: str = "targets") -> Targets:
    """Targets (arrays) from Targets, a sequence of Target/SE3, or an (n, 3) array of positions."""
    if isinstance(targets, Targets):
        out = targets
    elif isinstance(targets, (Target, pin.SE3, str, bytes)):
        raise InvalidArgumentError(f"{what} must be a sequence of targets, not a single one")
    elif isinstance(targets, np.ndarray) or (
        isinstance(targets, Sequence)
        and len(targets)
        and not isinstance(targets[0], (Target, pin.SE3))
    ):
        P = np.asarray(targets, dtype=float)
        if P.ndim != 2 or P.shape[1] != 3:
            raise InvalidArgumentError(
                f"{what} as an array must be (n, 3) positions [m], got shape {P.shape}"
            )
        out = Targets.positions(P)
    else:
        try:
            out = Targets.of(list(targets))
        except TypeError:
            raise InvalidArgumentError(
                f"{what} must be pinik.Targets, a sequence of Target, or (n, 3) positions, "
                f"got {type(targets).__name__}"
            ) from None
    if len(out) == 0:
        raise InvalidArgumentError(f"{what} is empty: give at least one target")
    return out


class _Parts:
    """The parts of many targets as arrays, to express them in one base frame after another."""

    def __init__(self, targets: Targets) -> None:
        items = [targets[i] for i in range(len(targets))]
        self.n = len(items)
        self.kinds = targets.kinds
        self.positions = np.array([t.position_goal for t in items]).reshape(-1, 3)
        eye = np.eye(3)
        self.rotations = np.array([eye if t.rotation_goal is None else t.rotation_goal
                                   for t in items]).reshape(-1, 3, 3)  # fmt: skip
        up = (0.0, 0.0, 1.0)
        self.axes = np.array([up if t.axis is None else t.axis for t in items]).reshape(-1, 3)
        self.body_axes = np.array([up if t.body_axis is None else t.body_axis
                                   for t in items]).reshape(-1, 3)  # fmt: skip

    def goals(self, base: pin.SE3) -> np.ndarray:
        """Kernel goals of the targets expressed in the frame ``base`` (placed in the world)."""
        R, p = base.rotation, base.translation
        P = (self.positions - p) @ R  # Rᵀ (x − p), row by row
        goals = np.empty((self.n, kernels.GOAL_SIZE))
        for kind in np.unique(self.kinds).tolist():
            rows = self.kinds == kind
            if kind == TargetKind.POSITION.value:
                part = Targets.positions(P[rows])
            elif kind == TargetKind.POSE.value:
                T = np.zeros((int(rows.sum()), 4, 4))
                T[:, :3, :3] = np.einsum("ji,njk->nik", R, self.rotations[rows])
                T[:, :3, 3] = P[rows]
                T[:, 3, 3] = 1.0
                part = Targets.poses(T)
            else:
                part = Targets.upright(P[rows], self.axes[rows] @ R, self.body_axes[rows])
            goals[rows] = part.goals
        return goals

    def in_base(self, base: pin.SE3) -> Targets:
        """The targets in the frame ``base``."""
        return Targets(self.goals(base))


def in_base_frame(targets, base: pin.SE3 | None) -> Targets:
    """World targets expressed in a robot base frame placed at ``base`` in the world.

    Positions become ``base⁻¹ · p``, rotations ``Rᵀ R_target``, upright axes
    ``Rᵀ a`` (the tip's body axis is the tip's own and stays as it is).

    Args:
        targets: :class:`~pinik.Targets`, a sequence of :class:`~pinik.Target`
            (or ``pin.SE3`` poses), or an (n, 3) array of positions [m].
        base: placement of the base frame in the world; None: the identity.
    """
    parts = _Parts(_as_targets(targets))
    return parts.in_base(_check_base(base))


def _check_base(base) -> pin.SE3:
    if base is None:
        return pin.SE3.Identity()
    if not isinstance(base, pin.SE3):
        raise InvalidArgumentError(
            f"base must be a pinocchio.SE3 (the robot base in the world), got {type(base).__name__}"
        )
    return base


def _check_robot(robot, what: str = "robot") -> Robot:
    if not isinstance(robot, Robot):
        raise InvalidArgumentError(
            f"{what} must be a pinik.Robot (from pinik.load_robot), got {type(robot).__name__}"
        )
    return robot


def _world_in_base(world: World | None, base: pin.SE3) -> World | None:
    """The obstacles of ``world`` expressed in the base frame placed at ``base``."""
    if world is None:
        return None
    if not isinstance(world, World):
        raise InvalidArgumentError(f"world must be a pinik.World, got {type(world).__name__}")
    inverse = base.inverse()
    return World(replace(o, placement=inverse * o.placement) for o in world.obstacles)


def _check_paths(paths) -> list[Targets]:
    if paths is None:
        return []
    if isinstance(paths, (Targets, np.ndarray, str, bytes)):
        raise InvalidArgumentError("paths must be a list of paths (each a sequence of targets)")
    try:
        items = list(paths)
    except TypeError:
        raise InvalidArgumentError(
            f"paths must be a list of paths, got {type(paths).__name__}"
        ) from None
    out = []
    for i, path in enumerate(items):
        try:
            out.append(Targets.of(as_targets(path)))
        except PinikError as exc:
            raise InvalidArgumentError(f"paths[{i}]: {exc}") from None
    return out


# ------------------------------------------------------------- measures
def _target_rows(robot: Robot, target: Target, q: np.ndarray) -> np.ndarray:
    """The tip Jacobian rows ``target`` constrains (base-frame axes)."""
    J = robot.jacobian(q)
    if target.kind is TargetKind.POSITION:
        return J[:3]
    if target.kind is TargetKind.POSE:
        return J
    assert target.axis is not None  # an upright target always has one
    # the tilt: angular velocity about the two directions perpendicular to the world axis
    _, _, vt = np.linalg.svd(np.asarray(target.axis)[None, :])
    return np.vstack([J[:3], vt[1:] @ J[3:]])


def manipulability(robot: Robot, q: np.ndarray, target: Target | None = None) -> float:
    """Yoshikawa's manipulability of the tip Jacobian rows a target constrains.

    ``sqrt(det(J Jᵀ))``, computed as the product of J's singular values (so
    ``sqrt(det(Jᵀ J))`` when J has more rows than joints, e.g. a planar arm's
    three position rows).

    Args:
        robot: the chain.
        q: a configuration (nq,).
        target: picks the rows: 3 linear rows for a position target, all 6 for
            a pose (the default without a target), 3 linear and 2 tilt rows for
            an upright one.
    """
    q = robot.check_q(q)
    J = robot.jacobian(q) if target is None else _target_rows(robot, target, q)
    return float(np.prod(np.linalg.svd(J, compute_uv=False)))


def joint_margin(robot: Robot, q: np.ndarray) -> float:
    """Smallest distance of ``q`` to a joint limit [rad or m]; ``inf`` if every joint is continuous.

    Args:
        robot: the chain.
        q: a configuration (nq,).
    """
    theta = robot.theta_from_q(robot.check_q(q))
    bounded = ~robot.continuous
    if not bounded.any():
        return math.inf
    gaps = np.minimum(theta - robot.lower, robot.upper - theta)[bounded]
    return float(gaps.min())


def _margin_fractions(robot: Robot, theta: np.ndarray) -> np.ndarray:
    """Per row of ``theta`` (m, dof): the smallest joint margin over half its range, in [0, 1]."""
    half = 0.5 * (robot.upper - robot.lower)
    gaps = np.minimum(theta - robot.lower, robot.upper - theta)
    frac = np.where(robot.continuous | (half <= 0), 1.0, gaps / np.where(half > 0, half, 1.0))
    return np.clip(frac.min(axis=1), 0.0, 1.0)


# -------------------------------------------------------------- reports
@dataclass(frozen=True)
class PathStats:
    """The tunnel's statistics of one path of a :class:`DesignReport`.

    Attributes:
        points: targets on the path.
        reached: how many were reached.
        max_joint_step: largest joint move between consecutive targets [rad or m].
        median_joint_step: median over the steps of the largest joint move [rad or m].
        error: why the path could not be tracked (None when it was).
    """

    points: int
    reached: int
    max_joint_step: float
    median_joint_step: float
    error: str | None = None

    @property
    def all_reached(self) -> bool:
        """Every target of the path was reached."""
        return self.error is None and self.reached == self.points

    @classmethod
    def of(cls, result: PathResult | ErrorResult | None, points: int) -> PathStats:
        """The statistics of a tracked path (or of a path that failed)."""
        if not isinstance(result, PathResult):
            message = result.message if isinstance(result, ErrorResult) else "not done"
            return cls(points, 0, math.nan, math.nan, message)
        steps = result.step_sizes
        median = float(np.median(steps)) if steps.size else 0.0
        return cls(points, int(result.reached.sum()), result.max_joint_step, median)

    def to_dict(self) -> dict:
        """The statistics as a JSON-ready dictionary."""
        return {
            "points": self.points,
            "reached": self.reached,
            "all_reached": self.all_reached,
            "max_joint_step": _json(self.max_joint_step),
            "median_joint_step": _json(self.median_joint_step),
            "error": self.error,
        }


@dataclass(frozen=True, eq=False)
class DesignReport:
    """How one robot, placed at ``base``, does on a set of targets (and paths).

    Per-target arrays have one row per target, in order; the measures of a
    target not reached are NaN (``joint_margin`` and ``manipulability``) and its
    solution counts 0.

    Attributes:
        name: the robot's name.
        base: placement of the robot's base frame in the world.
        positions: (n, 3) target positions in the world [m].
        reachable: (n,) the target is reached (by a collision-free solution with a world).
        solutions: (n,) distinct solutions found, all searched.
        free_solutions: (n,) of those, collision-free ones (None without a world); 1 for a
            target whose solutions all collide but a search with the world found a free one.
        manipulability: (n,) Yoshikawa's measure at the best solution.
        joint_margin: (n,) smallest distance of the best solution to a joint limit [rad or m].
        clearance: (n,) the best solution's distance to the world and itself [m]
            (None without a world).
        position_error: (n,) of the best configuration (the closest when not reached) [m].
        q: (n, nq) the best configuration (the best collision-free one with a world).
        paths: the tunnel's statistics of each path.
        elapsed: wall-clock time of the evaluation [s].
    """

    name: str
    base: pin.SE3
    positions: np.ndarray
    reachable: np.ndarray
    solutions: np.ndarray
    manipulability: np.ndarray
    joint_margin: np.ndarray
    position_error: np.ndarray
    q: np.ndarray
    free_solutions: np.ndarray | None = None
    clearance: np.ndarray | None = None
    paths: tuple[PathStats, ...] = ()
    elapsed: float = field(default=0.0, compare=False)

    # ------------------------------------------------------------ aggregates
    @property
    def counts(self) -> np.ndarray:
        """Solutions that count per target: collision-free ones with a world, else all."""
        return self.solutions if self.free_solutions is None else self.free_solutions

    @property
    def all_reached(self) -> bool:
        """Every target and every path was reached."""
        return bool(self.reachable.all()) and all(p.all_reached for p in self.paths)

    @property
    def worst_solutions(self) -> int:
        """The smallest solution count over the targets (collision-free ones with a world)."""
        return int(self.counts.min())

    @property
    def median_manipulability(self) -> float:
        """Median manipulability over the reached targets (0 if none is reached)."""
        m = self.manipulability[self.reachable]
        return float(np.median(m)) if m.size else 0.0

    @property
    def min_joint_margin(self) -> float:
        """Smallest joint margin over the reached targets [rad or m] (0 if none is reached)."""
        m = self.joint_margin[self.reachable]
        return float(m.min()) if m.size else 0.0

    def order_key(self) -> tuple:
        """Sort key of the ranking, best first (see the module's docstring)."""
        return (
            not self.all_reached,
            -int(self.reachable.sum()) - sum(p.reached for p in self.paths),
            -self.worst_solutions,
            -self.median_manipulability,
            -self.min_joint_margin,
        )

    # --------------------------------------------------------------- output
    def summary(self) -> str:
        """A few lines: what was reached, the solution counts, manipulability and margins."""
        n = len(self.reachable)
        reached = int(self.reachable.sum())
        kind = "collision-free " if self.free_solutions is not None else ""
        lines = [
            f"{self.name}: {reached} of {n} targets reached "
            f"({'all' if reached == n else f'{n - reached} not'}), in {self.elapsed:.2f} s.",
            f"{kind}solutions per target: min {self.worst_solutions}, "
            f"median {float(np.median(self.counts)):g}, max {int(self.counts.max())}; "
            f"median manipulability {self.median_manipulability:.4g}; "
            f"smallest joint margin {_fmt(self.min_joint_margin)}.",
        ]
        if self.clearance is not None:
            c = self.clearance[self.reachable]
            lines.append(f"smallest clearance {_fmt(float(c.min()) if c.size else math.nan)} m.")
        if self.paths:
            ok = sum(p.all_reached for p in self.paths)
            worst = max((p.max_joint_step for p in self.paths), default=math.nan)
            lines.append(
                f"paths: {ok} of {len(self.paths)} tracked in full; "
                f"largest joint step {_fmt(worst)}."
            )
        return "\n".join(lines)

    def _target_rows(self) -> tuple[list[str], list[list[str]]]:
        headers = ["#", "x [m]", "y [m]", "z [m]", "reached", "solutions"]
        if self.free_solutions is not None:
            headers += ["free", "clearance [mm]"]
        headers += ["manipulability", "joint margin"]
        rows = []
        for i, p in enumerate(self.positions):
            row = [str(i), *(f"{v:.3f}" for v in p), "yes" if self.reachable[i] else "NO",
                   str(int(self.solutions[i]))]  # fmt: skip
            if self.free_solutions is not None and self.clearance is not None:
                row += [str(int(self.free_solutions[i])), _fmt(1e3 * self.clearance[i])]
            row += [_fmt(self.manipulability[i]), _fmt(self.joint_margin[i])]
            rows.append(row)
        return headers, rows

    def _path_rows(self) -> tuple[list[str], list[list[str]]]:
        headers = ["path", "points", "reached", "max step", "median step"]
        rows = [[str(k), str(p.points), str(p.reached), _fmt(p.max_joint_step),
                 _fmt(p.median_joint_step)] for k, p in enumerate(self.paths)]  # fmt: skip
        return headers, rows

    def to_markdown(self) -> str:
        """The summary, a table of the targets and one of the paths, in Markdown."""
        out = [f"## {self.name}", "", self.summary().replace("\n", "  \n"), ""]
        out.append(_md_table(*self._target_rows()))
        if self.paths:
            out += ["", _md_table(*self._path_rows())]
        return "\n".join(out) + "\n"

    def to_dict(self) -> dict:
        """The report as a JSON-ready dictionary."""

        def col(a):
            return None if a is None else [_json(float(v)) for v in a]

        return {
            "name": self.name,
            "base": self.base.homogeneous.tolist(),
            "all_reached": self.all_reached,
            "reached": int(self.reachable.sum()),
            "targets": len(self.reachable),
            "worst_solutions": self.worst_solutions,
            "median_manipulability": self.median_manipulability,
            "min_joint_margin": _json(self.min_joint_margin),
            "reachable": self.reachable.tolist(),
            "solutions": self.solutions.tolist(),
            "free_solutions": None if self.free_solutions is None else self.free_solutions.tolist(),
            "manipulability": col(self.manipulability),
            "joint_margin": col(self.joint_margin),
            "clearance": col(self.clearance),
            "paths": [p.to_dict() for p in self.paths],
            "elapsed": self.elapsed,
        }

    def to_html(self, path: str | Path, robot: Robot | None = None) -> Path:
        """Write a self-contained page: summary, tables, plots and a 3D view of the targets.

        The plots (matplotlib, inline PNG) are per-target bars of the solution
        counts, manipulability and joint margins and a histogram of the
        solution counts; the 3D view (meshcat, offline) shows the targets
        coloured by solution count, with ``robot`` drawn at its base if given.

        Raises:
            OutputPathError: ``path`` cannot be written.
            InvalidArgumentError: matplotlib is not installed.
        """
        from .output import writable_path

        out = writable_path(path, "page")
        body = [f"<p>{html.escape(self.summary()).replace(chr(10), '<br>')}</p>"]
        body += _report_plots(self)
        view = _scene_html(self, robot)
        if view:
            body += ["<h2>Targets in 3D (colour: solution count)</h2>", view]
        body += ["<h2>Targets</h2>", _html_table(*self._target_rows())]
        if self.paths:
            body += ["<h2>Paths</h2>", _html_table(*self._path_rows())]
        out.write_text(_page(f"pinik design: {self.name}", body))
        return out


# ------------------------------------------------------- evaluate a design
def evaluate_design(
    robot: Robot,
    targets,
    *,
    paths=None,
    world: World | None = None,
    base: pin.SE3 | None = None,
    seed: int = 0,
    pool: Pool | None = None,
    client=None,
    workers: int | None = None,
    progress: bool = False,
    tolerance: float | None = None,
    orientation_tolerance: float | None = None,
    preset: str | Settings | None = None,
    name: str | None = None,
) -> DesignReport:
    """How a robot placed at ``base`` does on targets and paths given in the world frame.

    Args:
        robot: the chain.
        targets: :class:`~pinik.Targets`, a sequence of :class:`~pinik.Target`
            (or ``pin.SE3`` poses) or an (n, 3) array of positions [m], in the world.
        paths: paths to track (each what :func:`pinik.track` takes), in the world.
        world: obstacles in the world; then solutions count only when free of
            collisions (with the world and the robot itself).
        base: placement of the robot's base frame in the world (default identity).
        seed: seed of the searches (same seed, same report).
        pool: a :class:`pinik.Pool` to run the searches on.
        client: a ``dask.distributed.Client`` for the target searches.
        workers: processes here (see :func:`pinik.solve_many`).
        progress: show progress bars on standard error.
        tolerance: position tolerance [m] (default: the preset's).
        orientation_tolerance: orientation tolerance [rad].
        preset: settings preset or Settings.
        name: the design's name in the report (default: the robot's).

    Returns:
        A :class:`DesignReport`.

    Raises:
        InvalidArgumentError: bad arguments (before any search).
        NoCollisionGeometryError: a world is given and the robot has no collision geometry.
    """
    began = time.perf_counter()
    robot = _check_robot(robot)
    world_targets = _as_targets(targets)
    path_list = _check_paths(paths)
    base = _check_base(base)
    seed = check_seed(seed, generator=False, none=False)
    progress = check_flag(progress, "progress")
    local_world = _world_in_base(world, base)
    if local_world is not None:
        from .clearance import collision_model

        checker = collision_model(robot, local_world)  # raises without collision geometry
    options: dict[str, Any] = {
        "tolerance": tolerance,
        "orientation_tolerance": orientation_tolerance,
        "preset": preset,
    }
    local = _Parts(world_targets).in_base(base)
    many = solve_many(robot, local, all_solutions=True, seed=seed, pool=pool, client=client,
                      workers=workers, progress=progress, **options)  # fmt: skip
    reachable = many.reached.copy()
    best = many.q.copy()
    free = clearance = None
    if local_world is not None:
        free, clearance, free_q = _free_solutions(robot, local, many, checker, local_world,
                                                  seed, options)  # fmt: skip
        reachable = free > 0
        best = np.where(reachable[:, None], free_q, best)
    manip = np.full(len(local), np.nan)
    margin = np.full(len(local), np.nan)
    for i in np.flatnonzero(reachable):
        manip[i] = manipulability(robot, best[i], local[int(i)])
        margin[i] = joint_margin(robot, best[i])
    stats: tuple[PathStats, ...] = ()
    if path_list:
        local_paths = [list(_Parts(p).in_base(base)) for p in path_list]
        tracked = track_many(robot, local_paths, seed=seed, pool=pool, workers=workers,
                             progress=progress, world=local_world, **options)  # fmt: skip
        stats = tuple(PathStats.of(r, len(p)) for r, p in zip(tracked, local_paths))
    return DesignReport(
        name=robot.name if name is None else str(name),
        base=base.copy(),
        positions=np.array([world_targets[i].position_goal for i in range(len(world_targets))]),
        reachable=reachable,
        solutions=many.solution_counts.copy(),
        manipulability=manip,
        joint_margin=margin,
        position_error=many.position_error.copy(),
        q=best,
        free_solutions=free,
        clearance=clearance,
        paths=stats,
        elapsed=time.perf_counter() - began,
    )


def _free_solutions(robot, local: Targets, many, checker, world, seed, options):
    """Collision-free solutions per target, the best free one's clearance (NaN: none) and q.

    Every distinct solution is checked; a target whose solutions all collide is
    searched again with the world (``pinik.solve(world=...)``), which looks for
    free solutions in the whole joint space.
    """
    n = len(local)
    qs, offsets = many.all_solutions()
    free = np.zeros(n, dtype=np.int64)
    clear = np.full(n, np.nan)
    best = np.full((n, robot.nq), np.nan)
    for i in range(n):
        first = None
        for q in qs[offsets[i] : offsets[i + 1]]:
            if checker.free(q):
                free[i] += 1
                first = q if first is None else first
        if first is None:
            res = solve(robot, local[i], world=world, seed=seed + i, **options)
            if res.reached:
                free[i], first = 1, res.best.q
        if first is not None:
            best[i] = first
            clear[i] = checker.clearance(first)
    return free, clear, best


# ------------------------------------------------------ compare designs
@dataclass(frozen=True, eq=False)
class DesignComparison:
    """Several designs on the same targets, ranked (:meth:`DesignReport.order_key`).

    Attributes:
        reports: each design's report, by name, in the order given.
        ranking: the names, best first.
    """

    reports: dict[str, DesignReport]
    ranking: tuple[str, ...]

    @property
    def best(self) -> DesignReport:
        """The report of the best design."""
        return self.reports[self.ranking[0]]

    def _rows(self) -> tuple[list[str], list[list[str]]]:
        headers = ["rank", "design", "targets reached", "paths in full", "worst solutions",
                   "median manipulability", "min joint margin", "time [s]"]  # fmt: skip
        rows = []
        for k, name in enumerate(self.ranking, start=1):
            r = self.reports[name]
            paths = f"{sum(p.all_reached for p in r.paths)}/{len(r.paths)}" if r.paths else "-"
            rows.append([str(k), name, f"{int(r.reachable.sum())}/{len(r.reachable)}", paths,
                         str(r.worst_solutions), f"{r.median_manipulability:.4g}",
                         _fmt(r.min_joint_margin), f"{r.elapsed:.2f}"])  # fmt: skip
        return headers, rows

    def to_markdown(self) -> str:
        """The ranking as a Markdown table, then each design's report."""
        out = ["# Design comparison", "", _md_table(*self._rows()), "", _SCORE_TEXT, ""]
        out += [self.reports[name].to_markdown() for name in self.ranking]
        return "\n".join(out)

    def to_dict(self) -> dict:
        """The comparison as a JSON-ready dictionary."""
        return {
            "ranking": list(self.ranking),
            "reports": {name: r.to_dict() for name, r in self.reports.items()},
        }

    def to_html(self, path: str | Path) -> Path:
        """Write a self-contained page: the ranking, plots side by side and each report's tables.

        Raises:
            OutputPathError: ``path`` cannot be written.
            InvalidArgumentError: matplotlib is not installed.
        """
        from .output import writable_path

        out = writable_path(path, "page")
        body = [_html_table(*self._rows()), f"<p>{html.escape(_SCORE_TEXT)}</p>"]
        body += _comparison_plots(self)
        for name in self.ranking:
            r = self.reports[name]
            body += [f"<h2>{html.escape(name)}</h2>",
                     f"<p>{html.escape(r.summary()).replace(chr(10), '<br>')}</p>",
                     _html_table(*r._target_rows())]  # fmt: skip
            if r.paths:
                body.append(_html_table(*r._path_rows()))
        out.write_text(_page("pinik design comparison", body))
        return out


_SCORE_TEXT = (
    "Ranking: every target and path reached first, then more targets (and path points) "
    "reached, then the worst target's solution count (collision-free ones with a world), "
    "then the median manipulability, then the smallest joint margin."
)


def compare_designs(
    robots: Mapping[str, Robot],
    targets,
    *,
    paths=None,
    bases: Mapping[str, pin.SE3] | pin.SE3 | None = None,
    world: World | None = None,
    seed: int = 0,
    **options,
) -> DesignComparison:
    """Evaluate several robots on the same targets and rank them.

    Args:
        robots: the designs by name, e.g. ``{"ur5": r1, "panda": r2}``.
        targets: the targets in the world (as for :func:`evaluate_design`).
        paths: paths to track, in the world.
        bases: each robot's base placement in the world, by name (missing names:
            the identity), or one placement for all.
        world: obstacles in the world.
        seed: seed of every design's searches.
        **options: passed to :func:`evaluate_design` (``pool``, ``workers``,
            ``tolerance``, ``progress``, ...).

    Returns:
        A :class:`DesignComparison`, ranked best first.
    """
    if not isinstance(robots, Mapping) or not robots:
        raise InvalidArgumentError(
            "robots must be a non-empty mapping of names to pinik.Robot, e.g. {'ur5': robot}"
        )
    for key, robot in robots.items():
        _check_robot(robot, f"robots[{key!r}]")
    if isinstance(bases, pin.SE3) or bases is None:
        base_of = {name: bases for name in robots}
    elif isinstance(bases, Mapping):
        unknown = sorted(set(bases) - set(robots))
        if unknown:
            raise InvalidArgumentError(f"bases names robots that are not compared: {unknown}")
        base_of = {name: bases.get(name) for name in robots}
    else:
        raise InvalidArgumentError("bases must be a pinocchio.SE3 or a mapping of names to SE3")
    for b in base_of.values():
        _check_base(b)
    _as_targets(targets)
    _check_paths(paths)
    reports = {
        str(name): evaluate_design(
            robot,
            targets,
            paths=paths,
            world=world,
            base=base_of[name],
            seed=seed,
            name=str(name),
            **options,
        )  # fmt: skip
        for name, robot in robots.items()
    }
    ranking = tuple(sorted(reports, key=lambda n: reports[n].order_key()))
    return DesignComparison(reports, ranking)


# ------------------------------------------------------------ base placement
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
    does for one base), so a base's score does not depend on the others in the batch.
    """

    def __init__(self, robot: Robot, parts: _Parts, seed: int, settings: Settings,
                 slack: float, runner: dict) -> None:  # fmt: skip
        self.robot, self.parts, self.seed, self.settings = robot, parts, seed, settings
        self.slack, self.runner = slack, runner
        self.evaluations = 0

    def __call__(self, placements: Sequence[pin.SE3]) -> np.ndarray:
        n, m = len(placements), self.parts.n
        if n == 0:
            return np.zeros(0)
        self.evaluations += n
        if not any(v is not None for v in self.runner.values()):
            goals = np.vstack([self.parts.goals(b) for b in placements])
            seeds = np.tile(np.uint64(self.seed) + np.arange(m, dtype=np.uint64), n)
            packed = first_chunk(self.robot, goals, seeds, self.settings)
            perr, oerr = packed["numbers"][:, 0], packed["numbers"][:, 1]
            q, reached = packed["q"], packed["reached"]
        else:
            runs = [solve_many(self.robot, self.parts.in_base(b), seed=self.seed,
                               preset=self.settings, progress=False, **self.runner)
                    for b in placements]  # fmt: skip
            perr = np.concatenate([r.position_error for r in runs])
            oerr = np.concatenate([r.orientation_error for r in runs])
            q = np.vstack([r.q for r in runs])
            reached = np.concatenate([r.reached for r in runs])
        s = self.settings
        miss = np.maximum(perr - s.tolerance, 0.0) + s.alpha * np.maximum(
            oerr - s.orientation_tolerance, 0.0
        )
        theta = np.array([self.robot.theta_from_q(row) for row in q]).reshape(len(q), -1)
        frac = np.where(reached, _margin_fractions(self.robot, theta), 0.0)
        return miss.reshape(n, m).sum(axis=1) + self.slack * (1.0 - frac.reshape(n, m).mean(axis=1))


class _PlacementProblem:
    """The base-placement search as a :class:`pinik.search.Problem` over (x, y, yaw).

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
            if all(np.linalg.norm(self.box.delta(x, y) / self.box.scale) >= distinct
                   for y, _ in kept):  # fmt: skip
                kept.append((x, fs[k]))
                if len(kept) == count:
                    break
        return kept

    def local(self, x0: np.ndarray, first_only: bool) -> LocalRuns:
        from scipy.optimize import minimize as scipy_minimize

        free, box = self.free, self.box
        bounds = [(None, None) if box.periodic[k] else (box.lower[k], box.upper[k])
                  for k in np.flatnonzero(free)]  # fmt: skip
        xs, fs = [], []
        for start in np.atleast_2d(x0):
            full = start.copy()

            def f(v, full=full):
                full[free] = v
                return float(self.scores(full)[0])

            if free.any():
                v0 = start[free]
                simplex = np.vstack([v0] + [v0 + np.eye(len(v0))[k] * self.step[free][k]
                                            for k in range(len(v0))])  # fmt: skip
                for k, (lo, hi) in enumerate(bounds):
                    if lo is not None:
                        simplex[:, k] = np.clip(simplex[:, k], lo, hi)
                res = scipy_minimize(f, v0, method="Nelder-Mead", bounds=bounds, options={
                    "maxfev": self.max_evaluations, "initial_simplex": simplex,
                    "xatol": 1e-4, "fatol": 1e-7})  # fmt: skip
                full[free] = res.x
                value = float(res.fun)
            else:
                value = f(start[free])
            xs.append(full.copy())
            fs.append(value)
        x = np.array(xs).reshape(-1, box.dim)
        return LocalRuns(x, np.array(fs), np.ones(len(xs), dtype=bool))


def _scorer(robot, targets, paths, seed, *, preset, tolerance, orientation_tolerance,
            slack, search_local, runner) -> _Scorer:  # fmt: skip
    """The placement score of the targets and every path point (checked arguments)."""
    world_targets = _as_targets(targets)
    path_list = _check_paths(paths)
    goals = np.vstack([world_targets.goals] + [p.goals for p in path_list])
    settings = resolve_settings(preset, tolerance=tolerance,
                                orientation_tolerance=orientation_tolerance)  # fmt: skip
    cheap = replace(settings, max_local=min(settings.max_local, search_local))
    return _Scorer(robot, _Parts(Targets(goals)), seed, cheap, slack, runner)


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
    workers: int | None = None,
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
        workers: processes here (one batch per placement); default: one batch
            for all placements in this process.
    """
    robot = _check_robot(robot)
    seed = check_seed(seed, generator=False, none=False)
    slack = check_number(slack_weight, "slack_weight", minimum=0.0, strict=False)
    local = check_count(search_local, "search_local")
    placements = [_check_base(b) for b in placements]
    score = _scorer(robot, targets, paths, seed, preset=preset, tolerance=tolerance,
                    orientation_tolerance=orientation_tolerance, slack=slack,
                    search_local=local, runner={"pool": pool, "workers": workers})  # fmt: skip
    return score(placements)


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
) -> list[BasePlacement]:
    """Where to put a robot's base so that it does the task best.

    The region is searched with pinik's own global search
    (:func:`pinik.search.minimize`, multi-level single linkage over (x, y,
    yaw), Nelder-Mead local searches) on the smooth score of
    :func:`placement_scores`; the best ``candidates`` distinct placements it
    finds are evaluated in full with :func:`evaluate_design` (all solutions,
    paths, the world).

    Args:
        robot: the chain.
        targets: the targets in the world (as for :func:`evaluate_design`).
        region: where the base may stand.
        paths: paths to track, in the world (their points count in the score).
        world: obstacles in the world, for the full evaluations (the score
            itself ignores them).
        seed: seed of the search and of the evaluations (same seed, same answer).
        pool: a :class:`pinik.Pool` for the scoring batches and the evaluations.
        client: a ``dask.distributed.Client`` for the evaluations' target searches.
        workers: processes here for the scoring batches and the evaluations.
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

    Returns:
        Up to ``candidates`` :class:`BasePlacement`, best first: those whose
        report reaches every target and path first, then by score.

    Raises:
        InvalidArgumentError: bad arguments (before any search).
    """
    robot = _check_robot(robot)
    if not isinstance(region, BaseRegion):
        raise InvalidArgumentError(
            f"region must be a pinik.BaseRegion(lower=(x, y, yaw), upper=(x, y, yaw)), "
            f"got {type(region).__name__}"
        )
    seed = check_seed(seed, generator=False, none=False)
    candidates = check_count(candidates, "candidates")
    options = SearchOptions(
        samples_per_round=check_count(samples, "samples"),
        max_rounds=check_count(rounds, "rounds"),
        max_local=check_count(local_searches, "local_searches"),
        distinct=0.01,
        bayes=False,
    )
    slack = check_number(slack_weight, "slack_weight", minimum=0.0, strict=False)
    _world_in_base(world, pin.SE3.Identity())  # checks it
    settings: dict[str, Any] = {
        "preset": preset,
        "tolerance": tolerance,
        "orientation_tolerance": orientation_tolerance,
    }
    score = _scorer(robot, targets, paths, seed, slack=slack,
                    search_local=check_count(search_local, "search_local"),
                    runner={"pool": pool, "workers": workers}, **settings)  # fmt: skip
    problem = _PlacementProblem(region, score, check_count(local_evaluations, "local_evaluations"))
    found = minimize(problem, region.box, Stream(seed), options)
    out = []
    for x, f in problem.best(found.minima, candidates, 0.05):
        placement = region.placement(*x)
        report = evaluate_design(robot, targets, paths=paths, world=world, base=placement,
                                 seed=seed, pool=pool, client=client, workers=workers,
                                 progress=progress, **settings)  # fmt: skip
        out.append(BasePlacement(placement, float(f), report))
    out.sort(key=lambda c: (not c.report.all_reached, c.score))
    return out


# ------------------------------------------------------------------ pages
def _fmt(value: float) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if math.isinf(value):
        return "inf"
    return f"{value:.4g}"


def _json(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _md_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _html_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _page(title: str, body: Sequence[str]) -> str:
    style = (
        "body{font-family:sans-serif;margin:2em;max-width:1200px}"
        "table{border-collapse:collapse;margin:1em 0}"
        "td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}"
        "img{max-width:100%}iframe{width:100%;height:600px;border:1px solid #ccc}"
    )
    t = html.escape(title)
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{t}</title>"
            f"<style>{style}</style></head><body><h1>{t}</h1>\n"
            + "\n".join(body) + "\n</body></html>\n")  # fmt: skip


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise InvalidArgumentError(
            "design pages need matplotlib: pip install 'pinik[plot]'"
        ) from None
    return plt


def _png(fig) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90, bbox_inches="tight")
    _pyplot().close(fig)
    data = base64.b64encode(buffer.getvalue()).decode("ascii")
    return f"<img alt='plot' src='data:image/png;base64,{data}'>"


def _report_plots(report: DesignReport) -> list[str]:
    plt = _pyplot()
    n = len(report.reachable)
    index = np.arange(n)
    colors = np.where(report.reachable, "tab:blue", "tab:red")
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5))
    panels = [(axes[0, 0], report.counts, "solutions per target"),
              (axes[0, 1], np.nan_to_num(report.manipulability), "manipulability"),
              (axes[1, 0], np.nan_to_num(report.joint_margin, posinf=np.pi),
               "joint margin [rad or m]")]  # fmt: skip
    for ax, values, title in panels:
        ax.bar(index, values, color=colors)
        ax.set_title(title)
        ax.set_xlabel("target (red: not reached)")
    ax = axes[1, 1]
    top = int(report.counts.max())
    bins = np.arange(top + 2) - 0.5 if top <= 30 else 30
    ax.hist(report.counts, bins=bins, color="tab:blue")
    ax.set_title("histogram of solution counts")
    ax.set_xlabel("solutions")
    ax.set_ylabel("targets")
    fig.tight_layout()
    return [_png(fig)]


def _comparison_plots(comparison: DesignComparison) -> list[str]:
    plt = _pyplot()
    names = list(comparison.ranking)
    n = len(comparison.best.reachable)
    width = 0.8 / len(names)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for k, name in enumerate(names):
        r = comparison.reports[name]
        axes[0].bar(np.arange(n) + k * width, r.counts, width, label=name)
    axes[0].set_title("solutions per target")
    axes[0].set_xlabel("target")
    axes[0].legend()
    data = [np.nan_to_num(comparison.reports[name].manipulability) for name in names]
    axes[1].boxplot(data)
    axes[1].set_xticks(np.arange(1, len(names) + 1), names)
    axes[1].set_title("manipulability at the reached targets")
    fig.tight_layout()
    return [_png(fig)]


def _scene_html(report: DesignReport, robot: Robot | None) -> str:
    """An iframe: a meshcat page of the targets coloured by solution count ('' without meshcat)."""
    try:
        from matplotlib import colormaps

        from .viz import Scene
    except ImportError:
        return ""
    scene = Scene(f"{report.name}: targets by solution count")
    counts = report.counts.astype(float)
    top = max(float(counts.max()), 1.0)
    for i, (p, c) in enumerate(zip(report.positions, counts)):
        if report.reachable[i]:
            r, g, b, _ = colormaps["viridis"](c / top)
            color = (int(r * 255) << 16) | (int(g * 255) << 8) | int(b * 255)
        else:
            color = 0xD62728
        scene.add_sphere(f"targets/{i}", 0.012, p, color)
    if robot is not None:
        try:
            root = report.base * robot.base_placement.inverse()
            scene.add_robot("robot", robot.model, robot.geometry("visual"), robot.neutral(), root)
        except PinikError:
            pass
    scene.caption = "targets: viridis by solution count (yellow: most), red: not reached"
    page = scene.html()
    return f'<iframe srcdoc="{html.escape(page, quote=True)}"></iframe>'
