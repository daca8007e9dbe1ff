"""The two manipulation data sets of the paper's experiments (§IV-A, Fig. 4).

Each data set is a table with characteristic places ("shelf", "stove", "sink", ...)
inside a 40 cm x 40 cm area, trajectories of objects carried between them -- "lift"
(an arc through the air) or "push" (a straight line on the table) -- and the placement
of the robot base. The originals are not public: the shipped ``models/scenes/I.json``
and ``II.json`` are deterministic stand-ins written by ``scripts/make_datasets.py``.
Coordinates are in the world frame (z up), in metres; places and points are object
centres. ``load_dataset("II").trajectory("shelf_to_stove").points`` is a (20, 3) array.

:func:`world_of` gives a data set's obstacles as a :class:`pinik.World`: the table
(the drawn top, :data:`TABLE_MARGIN` wider than the working area on every side,
as a solid block down to the floor) and, where the robot base stands on one, the
floor, so that the arm, the hand and the carried object can be checked against them.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import pinocchio as pin

from pinik.collision.world import World
from pinik.core.errors import InvalidArgumentError, InvalidDatasetError, UnknownDatasetError
from pinik.core.resources import scenes_dir

DATASET_NAMES = ("I", "II")
"""Names of the shipped data sets."""

KINDS = ("lift", "push")

TABLE_MARGIN = 0.1
"""How far the table top reaches past the working area on every side [m] (as drawn)."""

TABLE_THICKNESS = 0.05
"""Thickness of the table block [m] when no floor is given (with one, it reaches the floor)."""

FLOOR_SIZE = 4.0
"""Side of the square floor slab, centred under the robot base [m]."""

FLOOR_THICKNESS = 0.05
"""Thickness of the floor slab [m]; its top is the floor."""
_ALIASES = {"i": "I", "1": "I", "ii": "II", "2": "II"}


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and bool(np.array_equal(a, b))
    return bool(a == b)  # SE3 and tuples of values compare element by element


class _Value:
    """Read-only array fields; field-wise equality that also compares arrays and SE3."""

    _arrays: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in self._arrays:
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        names = [f.name for f in fields(self)]  # type: ignore[arg-type]  # subclasses are dataclasses
        return all(_same(getattr(self, n), getattr(other, n)) for n in names)

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True, eq=False)
class Table(_Value):
    """The working area on the table top.

    Attributes:
        center: (2,) x, y of the centre of the area [m].
        size: (2,) extent of the area along x and y [m].
        height: z of the table top [m].
    """

    center: np.ndarray
    size: np.ndarray
    height: float
    _arrays = ("center", "size")

    @property
    def lower(self) -> np.ndarray:
        """(2,) smallest x, y of the area [m]."""
        return self.center - self.size / 2

    @property
    def upper(self) -> np.ndarray:
        """(2,) largest x, y of the area [m]."""
        return self.center + self.size / 2

    def contains(self, points: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Whether points (3,) or (N, 3) [m] are over the area and not below the table top."""
        p = np.asarray(points, dtype=float)
        inside = np.all((p[..., :2] >= self.lower - tol) & (p[..., :2] <= self.upper + tol), -1)
        return inside & (p[..., 2] >= self.height - tol)


@dataclass(frozen=True, eq=False)
class Place(_Value):
    """A characteristic place, where an object rests; ``position`` is its (3,) centre [m]."""

    name: str
    position: np.ndarray
    _arrays = ("position",)


@dataclass(frozen=True, eq=False)
class Trajectory(_Value):
    """An object carried from one place to another.

    Attributes:
        name: unique within its data set, e.g. ``"shelf_to_stove"``.
        kind: ``"lift"`` (an arc through the air) or ``"push"`` (straight on the table).
        start: name of the place where it starts.
        end: name of the place where it ends.
        points: (N, 3) object centres, the first at ``start``, the last at ``end`` [m].
    """

    name: str
    kind: str
    start: str
    end: str
    points: np.ndarray
    _arrays = ("points",)

    def __len__(self) -> int:
        return len(self.points)

    @property
    def steps(self) -> np.ndarray:
        """(N-1,) distances between consecutive points [m]."""
        return np.linalg.norm(np.diff(self.points, axis=0), axis=1)

    @property
    def length(self) -> float:
        """Length of the polyline through the points [m]."""
        return float(self.steps.sum())

    @property
    def max_step(self) -> float:
        """Largest distance between consecutive points [m]."""
        return float(self.steps.max(initial=0.0))


_Named = TypeVar("_Named", Place, Trajectory)


def _lookup(items: Sequence[_Named], key: str | int, what: str, many: str, owner: str) -> _Named:
    if isinstance(key, (int, np.integer)) and -len(items) <= key < len(items):
        return items[key]
    for item in items:
        if item.name == key:
            return item
    known = ", ".join(item.name for item in items)
    raise InvalidArgumentError(f"data set {owner} has no {what} {key!r}; {many}: {known}")


@dataclass(frozen=True, eq=False)
class Dataset(_Value):
    """One data set: table, places, trajectories and the robot base placement.

    Attributes:
        name: ``"I"`` or ``"II"`` for the shipped sets.
        description: what the data are and where they come from.
        table: the working area.
        places: the characteristic places.
        trajectories: the object paths between places.
        base: placement of the robot base in the world frame [m, rad].
        object_height: height of the carried object [m]; it rests at half this height.
        source: the file it was read from.
    """

    name: str
    description: str
    table: Table
    places: tuple[Place, ...]
    trajectories: tuple[Trajectory, ...]
    base: pin.SE3
    object_height: float = 0.1
    source: str = ""

    @property
    def rest_height(self) -> float:
        """Z of the centre of an object standing on the table [m]."""
        return self.table.height + self.object_height / 2

    def place(self, name: str) -> Place:
        """The place called ``name`` (raises InvalidArgumentError listing the places)."""
        return _lookup(self.places, name, "place", "places", self.name)

    def trajectory(self, key: str | int) -> Trajectory:
        """The trajectory called ``key``, or number ``key`` (0-based, negative from the end)."""
        return _lookup(self.trajectories, key, "trajectory", "trajectories", self.name)

    def trajectories_of(self, kind: str) -> tuple[Trajectory, ...]:
        """The trajectories of one kind, ``"lift"`` or ``"push"``."""
        if kind not in KINDS:
            raise InvalidArgumentError(f"trajectory kind must be one of {KINDS}, not {kind!r}")
        return tuple(t for t in self.trajectories if t.kind == kind)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(3,) lower and upper corners of the box around all places and points [m]."""
        pts = np.vstack([p.position for p in self.places] + [t.points for t in self.trajectories])
        return pts.min(axis=0), pts.max(axis=0)

    def in_base_frame(self, points: np.ndarray) -> np.ndarray:
        """World points (3,) or (N, 3) [m] expressed in the robot base frame [m]."""
        return (np.asarray(points, dtype=float) - self.base.translation) @ self.base.rotation


def load_dataset(name_or_path: str | os.PathLike[str]) -> Dataset:
    """Load a shipped data set by name (``"I"``, ``"II"``, ``"1"``, ``"2"``) or a JSON file.

    Raises:
        UnknownDatasetError: neither a known name nor an existing file.
        InvalidDatasetError: the file is not valid JSON or lacks what a data set needs.
    """
    key = os.fspath(name_or_path)
    canonical = _ALIASES.get(key.strip().lower())
    path = scenes_dir() / f"{canonical}.json" if canonical else Path(key)
    if not path.is_file():
        if canonical:
            raise InvalidDatasetError(str(path), "the shipped file is missing")
        raise UnknownDatasetError(key)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InvalidDatasetError(str(path), f"not readable JSON ({exc})") from None
    try:
        return _parse(doc, str(path))
    except (KeyError, TypeError, ValueError) as exc:
        reason = f"missing key {exc}" if isinstance(exc, KeyError) else str(exc)
        raise InvalidDatasetError(str(path), reason) from None


def _array(value: Any, shape: tuple[int | None, ...], what: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.ndim != len(shape) or any(n not in (None, m) for n, m in zip(shape, array.shape)):
        want = " x ".join("N" if n is None else str(n) for n in shape)
        raise ValueError(f"{what} must be {want} numbers, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{what} has NaN or infinite entries")
    return array


def _parse(doc: Any, source: str) -> Dataset:
    if not isinstance(doc, dict):
        raise ValueError("the top level must be a JSON object")
    t = doc["table"]
    table = Table(
        _array(t["center"], (2,), "table center"),
        _array(t["size"], (2,), "table size"),
        float(t["height"]),
    )
    places = tuple(
        Place(str(p["name"]), _array(p["position"], (3,), f"place {p['name']!r}"))
        for p in doc["places"]
    )
    names = [p.name for p in places]
    trajectories = []
    for tr in doc["trajectories"]:
        label = f"trajectory {tr['name']!r}"
        if tr["kind"] not in KINDS:
            raise ValueError(f"{label}: kind must be one of {KINDS}, not {tr['kind']!r}")
        for end in (tr["start"], tr["end"]):
            if end not in names:
                raise ValueError(f"{label}: unknown place {end!r} (places: {', '.join(names)})")
        points = _array(tr["points"], (None, 3), f"{label} points")
        if len(points) < 2:
            raise ValueError(f"{label} needs at least 2 points")
        trajectories.append(Trajectory(str(tr["name"]), tr["kind"], tr["start"], tr["end"], points))
    for what, items in (("place", places), ("trajectory", trajectories)):
        if len({item.name for item in items}) != len(items):
            raise ValueError(f"{what} names are not unique")
    b = doc.get("base", {})
    rpy = _array(b.get("rpy", [0.0] * 3), (3,), "base.rpy")
    base = pin.SE3(pin.rpy.rpyToMatrix(*rpy), _array(b.get("position", [0.0] * 3), (3,), "base"))
    height = float(doc.get("object", {}).get("height", 0.1))
    return Dataset(
        str(doc["name"]),
        str(doc.get("description", "")),
        table,
        places,
        tuple(trajectories),
        base,
        height,
        source,
    )


def world_of(dataset: Dataset, *, floor: float | None = None, base_frame: bool = False) -> World:
    """The obstacles of a data set: its table and, with ``floor``, the floor the base stands on.

    The table is a box whose top is the table top at ``table.height``,
    :data:`TABLE_MARGIN` wider than the working area on every side (the top the
    demo draws), reaching down to the floor (or :data:`TABLE_THICKNESS` thick
    without one). The floor is a :data:`FLOOR_SIZE` square slab under the robot
    base whose top is at height ``floor``.

    Args:
        dataset: the data set.
        floor: z of the floor in the world frame [m] (e.g. the bottom of the robot's
            base, see :func:`pinik.apps.rig.base_bottom`); None: no floor.
        base_frame: express the obstacles in the robot base frame (the frame
            :meth:`Dataset.in_base_frame` gives points in, which targets use)
            instead of the world frame.

    Returns:
        A :class:`pinik.World` with the obstacles ``"table"`` and (with a floor) ``"floor"``.

    Raises:
        InvalidArgumentError: ``floor`` is not finite or not below the table top.
    """
    if not isinstance(dataset, Dataset):
        raise InvalidArgumentError("dataset must be a pinik.apps.datasets.Dataset (load_dataset)")
    table = dataset.table
    top = float(table.height)
    thickness = TABLE_THICKNESS
    if floor is not None:
        floor = float(floor)
        if not np.isfinite(floor) or floor >= top:
            raise InvalidArgumentError(
                f"floor must be a finite height below the table top ({top} m), got {floor!r}"
            )
        thickness = top - floor
    into = dataset.base.inverse() if base_frame else pin.SE3.Identity()
    world = World()
    size = [*(np.asarray(table.size) + 2 * TABLE_MARGIN), thickness]
    centre = np.array([table.center[0], table.center[1], top - thickness / 2])
    world.add_box("table", size, into * pin.SE3(np.eye(3), centre))
    if floor is not None:
        under = dataset.base.translation
        centre = np.array([under[0], under[1], floor - FLOOR_THICKNESS / 2])
        world.add_box(
            "floor", [FLOOR_SIZE, FLOOR_SIZE, FLOOR_THICKNESS], into * pin.SE3(np.eye(3), centre)
        )
    return world
