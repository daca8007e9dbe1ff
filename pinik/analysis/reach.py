"""Reachability maps: which cells of a workspace grid a robot reaches, and in how many ways.

For each cell centre of a grid over a box (or over the robot's whole reach
sphere, :func:`reach_sphere`), targets are built for a set of orientations (or
the position alone) and solved with :func:`pinik.solve_many`: the map holds,
per cell, the fraction of orientations reached and the mean number of distinct
solutions of the reached ones. Cells whose centre lies beyond the reach
(:func:`beyond_reach`) are not searched. Maps save to ``.npz``, plot as PNG slices (matplotlib) and
draw as a meshcat point cloud.
"""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from pinik.batch.solve import solve_many
from pinik.core.checks import check_count, check_flag, check_seed
from pinik.core.errors import InvalidArgumentError
from pinik.ik.targets import Targets
from pinik.model.robot import Robot
from pinik.parallel.pool import Pool


def sample_rotations(count: int, seed: int = 0) -> np.ndarray:
    """``count`` rotations drawn uniformly (random unit quaternions), reproducibly."""
    rng = np.random.default_rng(seed)
    quats = rng.normal(size=(int(count), 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    return np.array([pin.Quaternion(w, x, y, z).matrix() for x, y, z, w in quats])


@dataclass(frozen=True)
class ReachabilityMap:
    """A reachability map over a grid.

    Attributes:
        centers: cell centres (nx, ny, nz, 3) [m], in the robot's base frame.
        fraction: fraction of the orientations reached per cell (nx, ny, nz).
        solutions: mean number of distinct solutions over the reached samples (0: none).
        orientations: the orientations sampled (k, 3, 3), or None for position targets.
        robot: the robot's name and tip, for the record.
        searched: cells that were searched (nx, ny, nz): those whose centre is not
            beyond the reach (:func:`beyond_reach`); the others are unreachable
            without a search. None
            for a map made without the record (a file of an older pinik).
        configurations: of a position map, a configuration ``q`` that puts the tip
            on each reached cell's centre (nx, ny, nz, nq), NaN in the others;
            None for maps with orientations.
    """

    centers: np.ndarray
    fraction: np.ndarray
    solutions: np.ndarray
    orientations: np.ndarray | None
    robot: str = ""
    searched: np.ndarray | None = None
    configurations: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int, int]:
        """Cells along x, y and z."""
        return tuple(self.fraction.shape)

    def save(self, path: str | Path) -> Path:
        """Write the map as ``.npz``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(
            path,
            centers=self.centers,
            fraction=self.fraction,
            solutions=self.solutions,
            orientations=np.zeros((0, 3, 3)) if self.orientations is None else self.orientations,
            robot=np.array(self.robot),
            searched=np.zeros((0,), bool) if self.searched is None else self.searched,
            configurations=(np.zeros((0,)) if self.configurations is None else self.configurations),
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> ReachabilityMap:
        """Read a map written by :meth:`save`."""
        with np.load(path) as data:
            orientations = data["orientations"]
            searched = data["searched"] if "searched" in data.files else np.zeros(0, bool)
            q = data["configurations"] if "configurations" in data.files else np.zeros(0)
            return cls(
                data["centers"],
                data["fraction"],
                data["solutions"],
                orientations if len(orientations) else None,
                str(data["robot"]),
                searched if searched.size else None,
                q if q.size else None,
            )

    def _slice_index(self, axis: str, value: float | None) -> tuple[int, int]:
        if axis not in "xyz" or len(axis) != 1:
            raise InvalidArgumentError("axis must be 'x', 'y' or 'z'")
        a = "xyz".index(axis)
        coords = np.moveaxis(self.centers[..., a], a, 0)[:, 0, 0]
        index = len(coords) // 2 if value is None else int(np.argmin(np.abs(coords - value)))
        return a, index

    def plot_slice(self, path: str | Path, axis: str = "z", value: float | None = None) -> Path:
        """A PNG of the slice through the cells nearest ``value`` along ``axis`` (default: mid)."""
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            raise InvalidArgumentError(
                "plots need matplotlib (a dependency of pinik): pip install matplotlib"
            ) from None
        a, index = self._slice_index(axis, value)
        frac = np.take(self.fraction, index, axis=a)
        sols = np.take(self.solutions, index, axis=a)
        centers = np.take(self.centers, index, axis=a)
        u, v = [k for k in range(3) if k != a]
        extent = [
            centers[..., u].min(),
            centers[..., u].max(),
            centers[..., v].min(),
            centers[..., v].max(),
        ]
        fig, axes = plt.subplots(1, 2, figsize=(9, 4), dpi=90)
        for ax, data, title, cmap in (
            (axes[0], frac, "reached fraction of orientations", "viridis"),
            (axes[1], sols, "distinct solutions (mean)", "magma"),
        ):
            im = ax.imshow(data.T, origin="lower", extent=extent, cmap=cmap, aspect="equal")
            ax.set_xlabel(f"{'xyz'[u]} [m]")
            ax.set_ylabel(f"{'xyz'[v]} [m]")
            ax.set_title(title, fontsize=10)
            fig.colorbar(im, ax=ax, shrink=0.8)
        level = centers[0, 0, a]
        fig.suptitle(f"{self.robot}: slice {axis} = {level:.3f} m")
        fig.tight_layout()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path)
        plt.close(fig)
        return path

    def add_to_scene(
        self,
        scene,
        name: str = "reachability",
        base: pin.SE3 | None = None,
        point_size: float = 0.02,
    ) -> None:
        """Draw the reached cells as a point cloud coloured by reached fraction (meshcat)."""
        import meshcat.geometry as g

        base = pin.SE3.Identity() if base is None else base
        mask = self.fraction > 0
        points = self.centers[mask] @ base.rotation.T + base.translation
        f = self.fraction[mask]
        colors = np.column_stack([1.0 - f, 0.3 + 0.5 * f, 0.2 + 0.6 * f])
        scene.vis[name].set_object(
            g.PointCloud(
                position=points.T.astype(np.float32),
                color=colors.T.astype(np.float32),
                size=point_size,
            )
        )


MAX_CELLS = 10_000_000
"""Largest grid :func:`reachability` builds (cells)."""


def grid(lower, upper, resolution) -> np.ndarray:
    """Cell centres (nx, ny, nz, 3) of a box cut into cells of ``resolution`` [m] (or counts)."""
    try:
        lower, upper = np.asarray(lower, float), np.asarray(upper, float)
        res = np.asarray(resolution, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgumentError("region and resolution must be numbers") from None
    if lower.shape != (3,) or upper.shape != (3,) or not np.all(upper >= lower):
        raise InvalidArgumentError("region must be (lower xyz, upper xyz) with lower <= upper")
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        raise InvalidArgumentError("region contains NaN or infinite entries")
    if isinstance(resolution, (bool, np.bool_)):
        raise InvalidArgumentError("resolution must be a cell size [m] or three counts, not a bool")
    if res.ndim == 0:
        if not (res > 0 and np.isfinite(res)):
            raise InvalidArgumentError(
                f"resolution must be a positive cell size [m], got {resolution!r}"
            )
        counts = np.maximum(1.0, np.round((upper - lower) / res))
    else:
        if res.shape != (3,) or not np.all(np.isfinite(res)) or np.any(res != np.round(res)):
            raise InvalidArgumentError("resolution as counts must be three positive whole numbers")
        if np.any(res < 1):
            raise InvalidArgumentError("resolution as counts must be three positive whole numbers")
        counts = res
    cells = float(np.prod(counts))
    if cells > MAX_CELLS:
        raise InvalidArgumentError(
            f"the grid would have {cells:.3g} cells (more than {MAX_CELLS:,}); "
            "choose a coarser resolution or a smaller region"
        )
    counts = counts.astype(int)
    axes = [lo + (np.arange(c) + 0.5) * (hi - lo) / c for lo, hi, c in zip(lower, upper, counts)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)


REACHED_BLOCK = 100_000
"""Targets per :func:`pinik.solve_many` call of the first pass (is it reachable?)."""

COUNTED_BLOCK = 20_000
"""Targets per :func:`pinik.solve_many` call of the second pass (how many solutions?).

A batch that looks for several solutions keeps every solution it found until
it returns; cutting the pass into blocks of this many targets bounds that.
"""


def reach_sphere(robot: Robot) -> tuple[np.ndarray, float]:
    """A sphere the tip never leaves: its centre and radius [m], in the base frame.

    The centre is the first joint's origin; the radius the sum of the link
    lengths and of the prismatic strokes (:attr:`pinik.Robot.reach`), a sound
    bound: no configuration puts the tip farther away. Cells whose centre lies
    outside are unreachable and are not searched.
    """
    return robot.chain.base_position, robot.reach


def beyond_reach(robot: Robot, points: np.ndarray) -> np.ndarray:
    """(n,) True where no configuration can put the tip at ``points`` (n, 3) [m].

    Sound: a point is called beyond only when it lies outside the chain's
    reach bound (:attr:`pinik.model.chain.Chain.reach_bound`: the tip stays
    near the circle the second joint's origin turns on, and so inside
    :func:`reach_sphere`). The maps search only the other cells.
    """
    return robot.chain.reach_bound.beyond_each(points) > 1e-9


def sphere_region(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """The cube (lower, upper corners [m]) around :func:`reach_sphere`: the whole reach's box."""
    centre, radius = reach_sphere(robot)
    return centre - radius, centre + radius


DEFAULT_RESOLUTION = 0.05
"""Cell size [m] of a map given neither ``resolution`` nor ``cells``."""

REGION_SOLUTIONS = 16
"""Distinct solutions counted per sample by default in a map of a region."""


def reachability(
    robot: Robot,
    region=None,
    resolution=None,
    orientations=None,
    *,
    cells: int | None = None,
    max_solutions: int | None = None,
    seed: int = 0,
    workers: int | None = None,
    pool: Pool | None = None,
    client=None,
    progress: bool = True,
    checkpoint: str | os.PathLike | None = None,
) -> ReachabilityMap:
    """Map where ``robot`` reaches, over a box or over its whole reach sphere.

    Two passes of :func:`pinik.solve_many`: a single-solution search of every
    sample (cell and orientation) whose cell centre is within reach
    (:func:`beyond_reach`; the others are unreachable, unsearched) says which
    are reached; only those are then searched again for up to
    ``max_solutions`` distinct solutions (sample j of that pass uses seed
    ``seed + j``). Each pass runs in blocks (:data:`REACHED_BLOCK`,
    :data:`COUNTED_BLOCK` targets) whose targets are built from the grid when
    the block runs, so the memory of a map is its own arrays (some tens of
    bytes per cell, and a configuration per cell in a position map: 8 bytes
    per entry of ``q``) plus one block's; the blocks do not change the answers.

    Without ``region``, the grid covers the reach sphere (the cube of
    :func:`sphere_region`) and the map answers the one-solution question,
    reached or not (``max_solutions`` 1, no second pass): a map of a million
    cells, ``reachability(robot, cells=1_000_000)``, then costs one compiled
    first-solution search per cell in the sphere. Ask ``max_solutions=16`` to
    count solutions there too (about as many searches again, each longer).

    Args:
        robot: the chain.
        region: (lower, upper) corners of the box to map [m], base frame; None
            (the default): the cube around the reach sphere.
        resolution: cell size [m], or three cell counts (default 0.05 m, unless
            ``cells`` is given).
        orientations: None (position targets), a number of uniformly sampled
            orientations, or rotation matrices (k, 3, 3).
        cells: cut the box into about this many cubic cells instead of giving
            ``resolution`` (the cube of the reach sphere: ``round(cells ** (1/3))``
            a side).
        max_solutions: distinct solutions counted at most per sample (redundant
            targets, such as positions for a 6-joint arm, have infinitely many);
            default 16 for a region, 1 (reached or not) for the reach sphere.
        seed: seed of the first target (as in :func:`pinik.solve_many`).
        workers: processes on this machine (one pool for every block).
        pool: a :class:`pinik.Pool` to run on instead.
        client: a ``dask.distributed.Client`` to run on instead (same map).
        progress: show progress on standard error (a line per block, a bar per block).
        checkpoint: folder to keep finished chunks in, to resume an interrupted
            map: the first pass writes to ``reached/``, the second to
            ``solutions/`` (one sub-folder per block); a second call with the
            same arguments reads them back instead of searching again.

    Raises:
        InvalidArgumentError: bad arguments (before any search).
        CheckpointMismatchError: ``checkpoint`` holds the chunks of another map.
        KeyboardInterrupt: the map was interrupted (finished chunks stay in ``checkpoint``).
    """
    if not isinstance(robot, Robot):
        raise InvalidArgumentError("robot must be a pinik.Robot (from pinik.load_robot)")
    if max_solutions is None:
        max_solutions = REGION_SOLUTIONS if region is not None else 1
    max_solutions = check_count(max_solutions, "max_solutions")
    seed = check_seed(seed, generator=False, none=False)
    workers = check_count(workers, "workers", none=True)
    progress = check_flag(progress, "progress")
    lower, upper = _corners(robot, region)
    centers = grid(lower, upper, _cell_size(lower, upper, resolution, cells))
    rotations = _rotations(orientations, seed)
    folder = _checkpoint_folder(checkpoint)
    samples = _Samples(centers.reshape(-1, 3), robot, rotations)
    if progress:
        print(
            f"reachability: {len(samples.cells):,} of {len(samples.points):,} cells lie within "
            f"reach: {len(samples):,} searches",
            file=sys.stderr,
            flush=True,
        )
    with _runner(robot, workers, pool, client, len(samples)) as where:
        where["progress"] = progress
        hit, counted, q = _two_passes(robot, samples, seed, max_solutions, where, folder)
    return _map_of(robot, centers, samples, hit, counted, q)


def _corners(robot: Robot, region) -> tuple[np.ndarray, np.ndarray]:
    """The corners of the box to map: ``region``, or the cube of the reach sphere (None)."""
    if region is None:
        return sphere_region(robot)
    try:
        lower, upper = region
    except (TypeError, ValueError):
        raise InvalidArgumentError("region must be a pair (lower xyz, upper xyz) [m]") from None
    return lower, upper


def _cell_size(lower, upper, resolution, cells):
    """The ``resolution`` :func:`grid` takes: as given, from ``cells``, or the default."""
    if cells is None:
        return DEFAULT_RESOLUTION if resolution is None else resolution
    if resolution is not None:
        raise InvalidArgumentError("give resolution or cells, not both")
    cells = check_count(cells, "cells")
    try:
        extent = np.asarray(upper, float) - np.asarray(lower, float)
    except (TypeError, ValueError):
        raise InvalidArgumentError("region must be numbers") from None
    volume = float(np.prod(extent)) if extent.shape == (3,) else 0.0
    if not (np.isfinite(volume) and volume > 0):
        raise InvalidArgumentError(
            "cells needs a region with a volume (lower < upper on every axis); "
            "give resolution (a cell size [m] or three counts) instead"
        )
    return (volume / cells) ** (1.0 / 3.0)


def _checkpoint_folder(checkpoint: str | os.PathLike | None) -> Path | None:
    """The folder of a map's finished chunks (None: none).

    Raises:
        InvalidArgumentError: ``checkpoint`` is a file.
    """
    folder = None if checkpoint is None else Path(checkpoint)
    if folder is not None and folder.exists() and not folder.is_dir():
        raise InvalidArgumentError(f"checkpoint {folder} is a file, not a folder")
    return folder


def _two_passes(
    robot: Robot,
    samples: _Samples,
    seed: int,
    max_solutions: int,
    where: dict,
    folder: Path | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The samples reached (first pass) and their distinct solutions (second pass).

    Returns:
        The indices of the reached samples, each one's solution count (all 1
        when ``max_solutions`` is 1: the first pass says it), and of a position
        map the first pass's configuration of every sample (None with orientations).
    """
    everything = np.arange(len(samples))
    reached = folder and folder / "reached"
    q = np.full((len(samples), robot.nq), np.nan) if samples.rotations is None else None
    first = _blocks(robot, samples, everything, seed, None, where, reached, REACHED_BLOCK, q)
    hit = np.flatnonzero(first)
    if max_solutions == 1:
        return hit, np.ones(len(hit), dtype=np.int64), q
    counted = folder and folder / "solutions"
    counts = _blocks(robot, samples, hit, seed, max_solutions, where, counted, COUNTED_BLOCK)
    return hit, counts, q


def _map_of(
    robot: Robot,
    centers: np.ndarray,
    samples: _Samples,
    hit: np.ndarray,
    counted: np.ndarray,
    q: np.ndarray | None,
) -> ReachabilityMap:
    """The map of the reached samples ``hit``, their solution counts and configurations ``q``."""
    k = samples.k
    n = len(samples.points)
    reached = np.zeros((n, k), dtype=bool)
    counts = np.zeros((n, k))
    cell, o = samples.cells[hit // k], hit % k
    reached[cell, o] = True
    counts[cell, o] = np.maximum(1, counted)  # a second search that missed still leaves one
    fraction = reached.mean(axis=1)
    mean_solutions = np.where(
        reached.any(axis=1), counts.sum(axis=1) / np.maximum(reached.sum(axis=1), 1), 0.0
    )
    shape = centers.shape[:3]
    searched = np.zeros(n, dtype=bool)
    searched[samples.cells] = True
    configurations = None
    if q is not None:  # a position map: sample t is cell samples.cells[t]
        configurations = np.full((n, robot.nq), np.nan)
        configurations[samples.cells[hit]] = q[hit]
        configurations = configurations.reshape(*shape, robot.nq)
    return ReachabilityMap(
        centers,
        fraction.reshape(shape),
        mean_solutions.reshape(shape),
        samples.rotations,
        f"{robot.name} ({robot.tip})",
        searched.reshape(shape),
        configurations,
    )


def _rotations(orientations, seed: int) -> np.ndarray | None:
    """The orientations of a map: None, a count to sample, or rotation matrices (k, 3, 3)."""
    if orientations is None:
        return None
    if np.ndim(orientations) == 0:
        return sample_rotations(check_count(orientations, "orientations"), seed)
    try:
        rotations = np.asarray(orientations, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgumentError("orientations must be a count or rotations (k, 3, 3)") from None
    if rotations.ndim != 3 or rotations.shape[1:] != (3, 3) or len(rotations) == 0:
        raise InvalidArgumentError(
            f"orientations must be a count or rotations (k, 3, 3), got shape {rotations.shape}"
        )
    return rotations


class _Samples:
    """The samples of a map, cell by orientation, built as Targets only for the rows asked for.

    Sample ``t`` is cell ``cells[t // k]`` (cells beyond the chain's reach
    are left out: nothing is reachable there) with orientation ``t % k``.
    """

    def __init__(self, points: np.ndarray, robot: Robot, rotations: np.ndarray | None) -> None:
        self.points, self.rotations = points, rotations
        self.k = 1 if rotations is None else len(rotations)
        self.cells = np.flatnonzero(~beyond_reach(robot, points))

    def __len__(self) -> int:
        return len(self.cells) * self.k

    def targets(self, rows: np.ndarray) -> Targets:
        """The targets of samples ``rows``."""
        P = self.points[self.cells[rows // self.k]]
        if self.rotations is None:
            return Targets.positions(P)
        T = np.zeros((len(rows), 4, 4))
        T[:, :3, :3] = self.rotations[rows % self.k]
        T[:, :3, 3] = P
        T[:, 3, 3] = 1.0
        return Targets.poses(T)


@contextmanager
def _runner(robot: Robot, workers: int | None, pool: Pool | None, client, samples: int):
    """Where the blocks run: as given, but on one pool for all blocks instead of one each.

    ``workers=k`` (k > 1) starts one pool of k processes for the whole map;
    the default (None) starts one of every core for a map of more than one
    block, and otherwise lets :func:`pinik.solve_many` decide.
    """
    if pool is None and client is None and workers != 1:
        count = workers if workers is not None else (os.cpu_count() or 1)
        if count > 1 and (workers is not None or samples > REACHED_BLOCK):
            with Pool(count) as shared:
                yield {"pool": shared}
            return
    yield {"workers": workers, "pool": pool, "client": client}


def _blocks(
    robot: Robot,
    samples: _Samples,
    rows: np.ndarray,
    seed: int,
    max_solutions: int | None,
    where: dict,
    folder: Path | None,
    size: int,
    keep: np.ndarray | None = None,
) -> np.ndarray:
    """One pass over samples ``rows`` in blocks: reached (first pass) or solution counts.

    Row ``rows[j]`` is solved with seed ``seed + j``, whatever the blocks; its
    best configuration goes to ``keep[j]`` when ``keep`` is given.
    """
    out = np.zeros(len(rows), dtype=bool if max_solutions is None else np.int64)
    starts = range(0, len(rows), size)
    for b, i in enumerate(starts):
        j = min(i + size, len(rows))
        if where["progress"] and len(starts) > 1:
            what = "reachable" if max_solutions is None else "solutions"
            print(
                f"{what}: block {b + 1} of {len(starts)} "
                f"(searches {i:,} to {j:,} of {len(rows):,})",
                file=sys.stderr,
                flush=True,
            )
        saved = None if folder is None else folder / f"block_{b:05d}"
        done = solve_many(
            robot,
            samples.targets(rows[i:j]),
            seed=seed + i,
            max_solutions=max_solutions,
            checkpoint=saved,
            **where,
        )
        if done.interrupted:
            raise KeyboardInterrupt
        out[i:j] = done.reached if max_solutions is None else done.solution_counts
        if keep is not None:
            keep[i:j] = done.q
    return out
