"""Design analysis: which robot, placed where, does a task best (the paper's structure analysis).

The paper motivates a *global* IK estimate by the evaluation of manipulator
structures: for the points of a task, does a design reach them, with how many
distinct solutions and how much slack? This module answers that for one robot
(:func:`evaluate_design`) and for several side by side (:func:`compare_designs`);
where to put a robot's base is :mod:`pinik.analysis.placement` (:func:`pinik.place_base`),
the reports and their pages (Markdown, HTML with plots) are :mod:`pinik.analysis.report`.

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

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from pinik import kernels
from pinik.analysis.options import DesignOptions, from_keywords
from pinik.analysis.report import DesignComparison, DesignReport, PathStats
from pinik.batch.many import track_many
from pinik.batch.solve import solve_many
from pinik.collision.world import World
from pinik.core.errors import InvalidArgumentError, PinikError
from pinik.core.kinds import TargetKind
from pinik.ik.settings import Settings
from pinik.ik.solve import solve
from pinik.ik.targets import Target, Targets
from pinik.model.robot import Robot
from pinik.parallel.pool import Pool
from pinik.path.tunnel import as_targets

__all__ = [
    "DesignComparison",
    "DesignOptions",
    "DesignReport",
    "PathStats",
    "compare_designs",
    "evaluate_design",
    "in_base_frame",
    "joint_margin",
    "manipulability",
]


# ------------------------------------------------------- frames and inputs
def check_targets(targets, what: str = "targets") -> Targets:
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


class TargetParts:
    """The parts of many targets as arrays, to express them in one base frame after another."""

    def __init__(self, targets: Targets) -> None:
        items = [targets[i] for i in range(len(targets))]
        self.n = len(items)
        self.kinds = targets.kinds
        self.positions = np.array([t.position_goal for t in items]).reshape(-1, 3)
        eye = np.eye(3)
        self.rotations = np.array(
            [eye if t.rotation_goal is None else t.rotation_goal for t in items]
        ).reshape(-1, 3, 3)
        up = (0.0, 0.0, 1.0)
        self.axes = np.array([up if t.axis is None else t.axis for t in items]).reshape(-1, 3)
        self.body_axes = np.array(
            [up if t.body_axis is None else t.body_axis for t in items]
        ).reshape(-1, 3)

    def goals(self, base: pin.SE3) -> np.ndarray:
        """Kernel goals of the targets expressed in the frame ``base`` (placed in the world)."""
        R, p = base.rotation, base.translation
        P = (self.positions - p) @ R  # Rᵀ (x − p), row by row
        goals = np.empty((self.n, kernels.GOAL_SIZE))
        for kind in map(TargetKind, np.unique(self.kinds).tolist()):
            rows = self.kinds == kind.value
            rotations = np.einsum("ji,njk->nik", R, self.rotations[rows])  # Rᵀ R_d
            part = Targets.of_kind(
                kind, P[rows], rotations, self.axes[rows] @ R, self.body_axes[rows]
            )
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
    parts = TargetParts(check_targets(targets))
    return parts.in_base(check_base(base))


def check_base(base) -> pin.SE3:
    """A base placement in the world: ``base`` if it is a ``pin.SE3``, the identity for None.

    Raises:
        InvalidArgumentError: ``base`` is something else.
    """
    if base is None:
        return pin.SE3.Identity()
    if not isinstance(base, pin.SE3):
        raise InvalidArgumentError(
            f"base must be a pinocchio.SE3 (the robot base in the world), got {type(base).__name__}"
        )
    return base


def check_robot(robot, what: str = "robot") -> Robot:
    """``robot`` if it is a :class:`~pinik.Robot` (``what`` names it in the error).

    Raises:
        InvalidArgumentError: it is something else.
    """
    if not isinstance(robot, Robot):
        raise InvalidArgumentError(
            f"{what} must be a pinik.Robot (from pinik.load_robot), got {type(robot).__name__}"
        )
    return robot


def world_in_base(world: World | None, base: pin.SE3) -> World | None:
    """The obstacles of ``world`` expressed in the base frame placed at ``base`` (None: none).

    Raises:
        InvalidArgumentError: ``world`` is not a :class:`~pinik.World`.
    """
    if world is None:
        return None
    if not isinstance(world, World):
        raise InvalidArgumentError(f"world must be a pinik.World, got {type(world).__name__}")
    inverse = base.inverse()
    return World(replace(o, placement=inverse * o.placement) for o in world.obstacles)


def check_paths(paths) -> list[Targets]:
    """Paths (each what :func:`pinik.track` takes) as Targets; None is no path.

    Raises:
        InvalidArgumentError: not a list of paths, or a path with a bad target.
    """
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
    fixed = target.kind.angular  # rotation directions the kind fixes: none, all, or two tilts
    if fixed in (0, 3):
        return J[: 3 + fixed]
    # the tilt: angular velocity about the two directions perpendicular to the world axis
    _, _, vt = np.linalg.svd(np.asarray(target.axis)[None, :])
    return np.vstack([J[:3], vt[3 - fixed :] @ J[3:]])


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


def margin_fractions(robot: Robot, theta: np.ndarray) -> np.ndarray:
    """Per row of ``theta`` (m, dof): the smallest joint margin over half its range, in [0, 1]."""
    half = 0.5 * (robot.upper - robot.lower)
    gaps = np.minimum(theta - robot.lower, robot.upper - theta)
    frac = np.where(robot.continuous | (half <= 0), 1.0, gaps / np.where(half > 0, half, 1.0))
    return np.clip(frac.min(axis=1), 0.0, 1.0)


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
    options: DesignOptions | None = None,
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
        pool: a :class:`pinik.Pool` to run the target searches and paths on.
        client: a ``dask.distributed.Client`` for the target searches (one
            :func:`pinik.solve_many` batch). Paths are tracked with
            :func:`pinik.track_many`, which has no Dask path: they run on
            ``pool`` or ``workers`` here; with a world, the collision checks of
            the solutions (and the searches again with the world) run in this
            process too.
        workers: processes here (see :func:`pinik.solve_many`); with a client,
            for the paths only.
        progress: show progress bars on standard error.
        tolerance: position tolerance [m] (default: the preset's).
        orientation_tolerance: orientation tolerance [rad].
        preset: settings preset or Settings.
        name: the design's name in the report (default: the robot's).
        options: ``seed`` to ``preset`` as one :class:`DesignOptions` value
            (those keywords then stay at their defaults).

    Returns:
        A :class:`DesignReport`.

    Raises:
        InvalidArgumentError: bad arguments (before any search).
        NoCollisionGeometryError: a world is given and the robot has no collision geometry.
    """
    began = time.perf_counter()
    robot = check_robot(robot)
    world_targets = check_targets(targets)
    path_list = check_paths(paths)
    base = check_base(base)
    keywords = {
        "seed": seed,
        "pool": pool,
        "client": client,
        "workers": workers,
        "progress": progress,
        "tolerance": tolerance,
        "orientation_tolerance": orientation_tolerance,
        "preset": preset,
    }
    opts = from_keywords(DesignOptions, options, keywords)
    design = _Design(robot, world_in_base(world, base), opts)
    local = TargetParts(world_targets).in_base(base)
    found = design.solve_targets(local)
    manip, margin = _measures(robot, local, found.reachable, found.q)
    return DesignReport(
        name=robot.name if name is None else str(name),
        base=base.copy(),
        positions=np.array([world_targets[i].position_goal for i in range(len(world_targets))]),
        reachable=found.reachable,
        solutions=found.solutions,
        manipulability=manip,
        joint_margin=margin,
        position_error=found.position_error,
        q=found.q,
        free_solutions=found.free,
        clearance=found.clearance,
        paths=design.track_paths([TargetParts(p).in_base(base) for p in path_list]),
        elapsed=time.perf_counter() - began,
    )


class _Found(NamedTuple):
    """The answers of a design's target searches, per target.

    Attributes:
        reachable: reached (with a world: by a collision-free solution).
        solutions: distinct solutions found.
        position_error: the best solution's position error [m].
        q: the best (with a world: the best free) configuration, (n, nq).
        free: with a world, the collision-free solutions per target (else None).
        clearance: with a world, the best free solution's clearance [m] (NaN: none).
    """

    reachable: np.ndarray
    solutions: np.ndarray
    position_error: np.ndarray
    q: np.ndarray
    free: np.ndarray | None
    clearance: np.ndarray | None


class _Design:
    """One robot's evaluation in its base frame: the world there, its collision model, options.

    Raises:
        NoCollisionGeometryError: a world is given and the robot has no collision geometry.
    """

    def __init__(self, robot: Robot, world: World | None, options: DesignOptions) -> None:
        self.robot, self.world, self.options = robot, world, options
        self.checker = None
        if world is not None:
            from pinik.collision.model import collision_model

            self.checker = collision_model(robot, world)  # raises without collision geometry

    def solve_targets(self, local: Targets) -> _Found:
        """All solutions of every target (one batch), and with a world the free ones."""
        o = self.options
        many = solve_many(
            self.robot,
            local,
            all_solutions=True,
            seed=o.seed,
            progress=o.progress,
            **o.runner,
            **o.settings,
        )
        reachable = many.reached.copy()
        best = many.q.copy()
        free = clearance = None
        if self.checker is not None:
            free, clearance, free_q = self._free_solutions(local, many, self.checker)
            reachable = free > 0
            best = np.where(reachable[:, None], free_q, best)
        counts, errors = many.solution_counts.copy(), many.position_error.copy()
        return _Found(reachable, counts, errors, best, free, clearance)

    def _free_solutions(
        self, local: Targets, many, checker
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Collision-free solutions per target, the best free one's clearance (NaN: none) and q.

        Every distinct solution is checked; a target whose solutions all collide is
        searched again with the world (``pinik.solve(world=...)``), which looks for
        free solutions in the whole joint space.
        """
        robot, o = self.robot, self.options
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
                res = solve(robot, local[i], world=self.world, seed=o.seed + i, **o.settings)
                if res.reached:
                    free[i], first = 1, res.best.q
            if first is not None:
                best[i] = first
                clear[i] = checker.clearance(first)
        return free, clear, best

    def track_paths(self, paths: list[Targets]) -> tuple[PathStats, ...]:
        """The tunnel's statistics of every path (in the base frame), tracked as one batch."""
        if not paths:
            return ()
        o = self.options
        local_paths = [list(p) for p in paths]
        tracked = track_many(
            self.robot,
            local_paths,
            seed=o.seed,
            pool=o.pool,
            workers=o.workers,
            progress=o.progress,
            world=self.world,
            **o.settings,
        )
        return tuple(PathStats.of(r, len(p)) for r, p in zip(tracked, local_paths))


def _measures(
    robot: Robot, local: Targets, reachable: np.ndarray, best: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Manipulability and joint margin at each reached target's best solution (NaN: not reached)."""
    manip = np.full(len(local), np.nan)
    margin = np.full(len(local), np.nan)
    for i in np.flatnonzero(reachable):
        manip[i] = manipulability(robot, best[i], local[int(i)])
        margin[i] = joint_margin(robot, best[i])
    return manip, margin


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
        **options: passed to :func:`evaluate_design` (``pool``, ``client``,
            ``workers``, ``tolerance``, ``progress``, ..., or ``options=`` a
            :class:`DesignOptions`).

    Returns:
        A :class:`DesignComparison`, ranked best first.
    """
    if not isinstance(robots, Mapping) or not robots:
        raise InvalidArgumentError(
            "robots must be a non-empty mapping of names to pinik.Robot, e.g. {'ur5': robot}"
        )
    for key, robot in robots.items():
        check_robot(robot, f"robots[{key!r}]")
    base_of = _bases_by_name(robots, bases)
    check_targets(targets)
    check_paths(paths)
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
        )
        for name, robot in robots.items()
    }
    ranking = tuple(sorted(reports, key=lambda n: reports[n].order_key()))
    return DesignComparison(reports, ranking)


def _bases_by_name(robots: Mapping[str, Robot], bases) -> dict:
    """Each robot's base placement (checked): ``bases`` by name, or one placement for all.

    Raises:
        InvalidArgumentError: ``bases`` names a robot not compared, or is not SE3 placements.
    """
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
        check_base(b)
    return base_of
