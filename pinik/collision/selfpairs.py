"""Which pairs of a robot's collision geometries a self-collision check looks at.

Two geometries fixed to the same joint never move against each other (the same
link, links joined by fixed joints, links fixed to the world): their pair is never
checked. Of the other pairs, an SRDF's ``<disable_collisions>`` elements remove
those the robot's makers found always or never in contact (:func:`srdf_pairs`,
through :func:`pinocchio.removeCollisionPairs`). Without an SRDF, the pairs are
computed as MoveIt's setup assistant does (:func:`computed_pairs`): pairs on
adjacent links, pairs in collision at the neutral configuration and pairs in
collision in nearly all random configurations are dropped. :func:`self_pairs`
chooses between the two for a robot (an SRDF that disables no pair counts as
none, and SRDF pairs in collision in nearly every configuration are dropped
with a warning). Answers are cached on disk under a hash of the model and its
geometry.

Pairs are ``(first, second)`` geometry indices into the geometry model, with
``first < second``, sorted.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from pinik.core.errors import InvalidArgumentError, InvalidSRDFError, PinikWarning

Pair = tuple[int, int]

_CACHE_VERSION = 2
"""Bumped whenever the rules of :func:`computed_pairs` change (old cache files are ignored)."""

_SHAPE_SIZES = ("halfSide", "radius", "halfLength", "halfLengths", "radii", "n", "d")
"""Attributes of coal shapes that give their size, read where a shape has them."""


# ------------------------------------------------------------------- SRDF
def srdf_beside(urdf_path: str | os.PathLike[str]) -> Path | None:
    """The SRDF shipped with a URDF, if there is one.

    Looked for, in this order: ``<stem>.srdf`` next to the URDF,
    ``../srdf/<stem>.srdf``, the same without a ``_robot`` suffix of the stem
    (``ur5_robot.urdf`` -> ``ur5.srdf``), and the only ``.srdf`` file in
    ``../srdf`` (the layout of example-robot-data and ROS description packages).
    The stem drops ``.urdf``, ``.xml`` and ``.xacro`` suffixes.

    Args:
        urdf_path: path to the URDF (or xacro) file.

    Returns:
        The SRDF's resolved path, or None when none is found.
    """
    path = Path(urdf_path).expanduser()
    stem = path.name
    for suffix in (".xacro", ".urdf", ".xml"):
        stem = stem.removesuffix(suffix)
    folder = path.parent.parent / "srdf"
    candidates = [path.parent / f"{stem}.srdf", folder / f"{stem}.srdf"]
    if stem.endswith("_robot"):
        candidates.append(folder / f"{stem.removesuffix('_robot')}.srdf")
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    if folder.is_dir():
        found = sorted(p for p in folder.glob("*.srdf") if p.is_file())
        if len(found) == 1:
            return found[0].resolve()
    return None


def read_srdf(srdf: str | os.PathLike[str]) -> str:
    """The text of an SRDF file, checked to be XML with a ``<robot>`` root.

    Args:
        srdf: path to the SRDF file.

    Raises:
        InvalidSRDFError: the file is missing, unreadable, not XML, or not an SRDF.
    """
    label = os.fspath(srdf)
    path = Path(label).expanduser()
    if not path.is_file():
        raise InvalidSRDFError(label, "no such file; pass the path of the robot's .srdf file")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidSRDFError(label, f"cannot read the file ({exc})") from None
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InvalidSRDFError(label, f"not well-formed XML ({exc})") from None
    if root.tag != "robot":
        raise InvalidSRDFError(label, f"the root element is <{root.tag}>, not <robot>")
    return text


def _disabled_links(text: str) -> list[tuple[str, str]]:
    root = ET.fromstring(text)
    return [(tag.get("link1", ""), tag.get("link2", "")) for tag in root.iter("disable_collisions")]


def _check_links(model: pin.Model, links: list[tuple[str, str]], label: str) -> None:
    """Warn about SRDF links the model lacks; refuse an SRDF that names none of them."""
    names = {name for pair in links for name in pair}
    missing = sorted(name for name in names if not model.existBodyName(name))
    if not missing:
        return
    if len(missing) == len(names):
        raise InvalidSRDFError(
            label,
            f"it names none of the model's links ({', '.join(missing[:5])}, ...); "
            "is it the SRDF of another robot?",
        )
    shown = ", ".join(missing[:8]) + (", ..." if len(missing) > 8 else "")
    warnings.warn(
        f"SRDF {label} names links the model does not have ({shown}); "
        "their <disable_collisions> are ignored",
        PinikWarning,
        stacklevel=3,
    )


def srdf_pairs(
    model: pin.Model, geometry: pin.GeometryModel, srdf: str | os.PathLike[str]
) -> list[Pair]:
    """The pairs to check for self-collision: all pairs minus the SRDF's ``<disable_collisions>``.

    Works on a copy of ``geometry``: :meth:`pinocchio.GeometryModel.addAllCollisionPairs`,
    then :func:`pinocchio.removeCollisionPairs` with the SRDF. Pairs of two
    geometries fixed to the same joint (the same link, or links that are both
    fixed to the world or rigidly to each other) are not checked.

    Args:
        model: the (reduced) Pinocchio model; it keeps the frames of every link,
            so the SRDF's link names are found in it.
        geometry: the model's collision geometry.
        srdf: path to the SRDF file.

    Returns:
        ``(first, second)`` geometry indices, ``first < second``, sorted.

    Raises:
        InvalidSRDFError: the SRDF is missing or unreadable, or names none of
            the model's links.

    Warns:
        PinikWarning: the SRDF names links the model does not have.
    """
    label = os.fspath(srdf)
    text = read_srdf(srdf)
    _check_links(model, _disabled_links(text), label)
    geom = geometry.copy()
    geom.removeAllCollisionPairs()
    geom.addAllCollisionPairs()
    try:
        pin.removeCollisionPairsFromXML(model, geom, text, False)
    except Exception as exc:  # Pinocchio's XML reader raises RuntimeError and others
        raise InvalidSRDFError(label, f"Pinocchio cannot read it ({exc})") from None
    joints = [int(o.parentJoint) for o in geom.geometryObjects]
    pairs = {_ordered(cp.first, cp.second) for cp in geom.collisionPairs}
    return sorted(p for p in pairs if joints[p[0]] != joints[p[1]])


def _ordered(a: int, b: int) -> Pair:
    return (int(a), int(b)) if a < b else (int(b), int(a))


# ------------------------------------------------------------- computed
def _geometric_parent(model: pin.Model, joint: int, with_geometry: set[int]) -> int:
    """The nearest joint above ``joint`` that carries geometry (0: the world)."""
    parent = int(model.parents[joint])
    while parent != 0 and parent not in with_geometry:
        parent = int(model.parents[parent])
    return parent


def moving_pairs(model: pin.Model, geometry: pin.GeometryModel) -> list[Pair]:
    """All pairs of geometries on different joints that are not adjacent.

    Two joints are adjacent when one is the nearest joint above the other that
    carries geometry (joints without geometry are skipped; the world counts as
    joint 0). Geometries on the same joint (the same link, links fixed to each
    other or both to the world) never move against each other.

    Args:
        model: the Pinocchio model.
        geometry: its collision geometry.

    Returns:
        ``(first, second)`` geometry indices, ``first < second``, sorted.
    """
    joints = [int(o.parentJoint) for o in geometry.geometryObjects]
    with_geometry = set(joints)
    parent = {j: _geometric_parent(model, j, with_geometry) for j in with_geometry if j}
    pairs = []
    for a in range(len(joints)):
        for b in range(a + 1, len(joints)):
            ja, jb = joints[a], joints[b]
            if ja != jb and parent.get(ja) != jb and parent.get(jb) != ja:
                pairs.append((a, b))
    return pairs


def _joint_ranges(model: pin.Model) -> list[tuple[int, str, float, float]]:
    """Each joint with a configuration: (joint, "plain" or "angle", lower, upper)."""
    out = []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.nq == 0:  # a mimic joint: it follows its leader
            continue
        name = model.names[j]
        if jm.nq == 2 and jm.nv == 1:  # continuous: q = (cos, sin)
            out.append((j, "angle", -math.pi, math.pi))
            continue
        if jm.nq != 1 or jm.nv != 1:
            raise InvalidArgumentError(
                f"joint {name!r} is a {jm.shortname()}; computed self-collision pairs "
                "need revolute, continuous and prismatic joints (or pass an SRDF)"
            )
        lo = float(model.lowerPositionLimit[jm.idx_q])
        hi = float(model.upperPositionLimit[jm.idx_q])
        if not (math.isfinite(lo) and math.isfinite(hi)):
            if jm.shortname().startswith("JointModelP"):
                raise InvalidArgumentError(f"prismatic joint {name!r} needs finite limits")
            lo, hi = -math.pi, math.pi
        if hi < lo:
            raise InvalidArgumentError(f"joint {name!r} has its lower limit above its upper")
        out.append((j, "plain", lo, hi))
    return out


def neutral_configuration(model: pin.Model) -> np.ndarray:
    """Pinocchio's neutral configuration, moved into the joint limits where it lies outside."""
    q = np.array(pin.neutral(model), dtype=float)
    for j, kind, lo, hi in _joint_ranges(model):
        if kind == "plain":
            k = model.joints[j].idx_q
            q[k] = min(max(q[k], lo), hi)
    return q


def sample_configurations(model: pin.Model, samples: int, seed: int) -> np.ndarray:
    """Configurations drawn uniformly within the joint limits, the same for the same seed.

    Each joint's value is uniform in its limits (a revolute joint without finite
    limits in [-π, π]); a continuous joint's angle is uniform in [-π, π] and
    enters ``q`` as (cos, sin).

    Args:
        model: the Pinocchio model.
        samples: how many configurations.
        seed: seed of :func:`numpy.random.default_rng`.

    Returns:
        Configurations, shape (samples, nq).
    """
    ranges = _joint_ranges(model)
    unit = np.random.default_rng(seed).random((samples, len(ranges)))
    q = np.tile(neutral_configuration(model), (samples, 1))
    for column, (j, kind, lo, hi) in enumerate(ranges):
        value = lo + unit[:, column] * (hi - lo)
        k = model.joints[j].idx_q
        if kind == "angle":
            q[:, k], q[:, k + 1] = np.cos(value), np.sin(value)
        else:
            q[:, k] = value
    return q


class _PairChecker:
    """A geometry model holding only the given pairs, with its data, checked one ``q`` at a time."""

    def __init__(self, model: pin.Model, geometry: pin.GeometryModel, pairs: list[Pair]) -> None:
        self.model = model
        self.data = model.createData()
        self.geometry = geometry.copy()
        self.geometry.removeAllCollisionPairs()
        for a, b in pairs:
            self.geometry.addCollisionPair(pin.CollisionPair(a, b))
        self.geometry_data = pin.GeometryData(self.geometry)

    def colliding(self, q: np.ndarray, which: Iterable[int]) -> list[bool]:
        """Whether each pair in ``which`` (indices into the pairs) is in collision at ``q``."""
        pin.computeCollisions(self.model, self.data, self.geometry, self.geometry_data, q, False)
        results = self.geometry_data.collisionResults
        return [results[k].isCollision() for k in which]

    def deactivate(self, k: int) -> None:
        """Stop checking pair ``k``."""
        self.geometry_data.deactivateCollisionPair(k)


def _always_colliding(
    model: pin.Model,
    geometry: pin.GeometryModel,
    pairs: list[Pair],
    configurations: np.ndarray,
    always: float,
) -> set[Pair]:
    """The pairs in collision in at least ``always`` of ``configurations``.

    A pair stops being checked once its outcome is settled: when it has been in
    collision often enough, or free too often to still reach the share.
    """
    checker = _PairChecker(model, geometry, pairs)
    need = math.ceil(always * len(configurations) - 1e-9)
    allowed_free = len(configurations) - need
    hits = [0] * len(pairs)
    free = [0] * len(pairs)
    open_pairs = list(range(len(pairs)))
    for q in configurations:
        if not open_pairs:
            break
        settled = []
        for k, hit in zip(open_pairs, checker.colliding(q, open_pairs), strict=True):
            if hit:
                hits[k] += 1
            else:
                free[k] += 1
            if hits[k] >= need or free[k] > allowed_free:
                settled.append(k)
        for k in settled:
            checker.deactivate(k)
        done = set(settled)
        open_pairs = [k for k in open_pairs if k not in done]
    return {pairs[k] for k in range(len(pairs)) if hits[k] >= need}


def computed_pairs(
    model: pin.Model,
    geometry: pin.GeometryModel,
    *,
    samples: int = 2000,
    seed: int = 0,
    always: float = 0.95,
    cache: bool = True,
) -> list[Pair]:
    """Self-collision pairs without an SRDF, found as MoveIt's setup assistant finds them.

    Starts from :func:`moving_pairs` (drops pairs on the same joint and on
    adjacent joints), then drops the pairs in collision at
    :func:`neutral_configuration` and those in collision in at least ``always``
    of ``samples`` configurations of :func:`sample_configurations`. Pairs never
    seen in collision are kept (a sample may miss the postures where they touch).

    The answer is cached on disk, as JSON under a SHA-256 of the model's joints
    (kinds, placements, axes, a mimic joint's coupling and axis, limits), the
    geometries (names, joints, placements, shapes and sizes, a mesh's scaled
    vertices and its scale) and ``samples``, ``seed`` and ``always``, in the folder
    ``selfpairs`` of ``$PINIK_CACHE_DIR``, else ``$XDG_CACHE_HOME/pinik``, else
    ``~/.cache/pinik``. A cache file that cannot be read, or that belongs to
    other geometry, is recomputed and rewritten.

    Args:
        model: the (reduced) Pinocchio model.
        geometry: its collision geometry.
        samples: how many random configurations.
        seed: seed of the random configurations.
        always: share of the samples in collision from which a pair counts as
            always in collision, in (0, 1].
        cache: read and write the disk cache.

    Returns:
        ``(first, second)`` geometry indices, ``first < second``, sorted.

    Raises:
        InvalidArgumentError: ``samples`` below 1, ``always`` outside (0, 1], or a
            joint that cannot be sampled (not revolute, continuous or prismatic).
    """
    _check_sampling(samples, always)
    candidates = moving_pairs(model, geometry)
    if not candidates:
        return []
    names = [o.name for o in geometry.geometryObjects]
    path = cache_path(model, geometry, samples=samples, seed=seed, always=always)
    if cache:
        cached = _read_cache(path, names)
        if cached is not None:
            return cached[0]
    pairs = _compute(model, geometry, candidates, int(samples), int(seed), float(always))
    if cache:
        _write_cache(path, names, pairs)
    return pairs


def _check_sampling(samples: int, always: float) -> None:
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise InvalidArgumentError(f"samples must be a positive integer, not {samples!r}")
    if not (isinstance(always, (int, float)) and 0.0 < always <= 1.0):
        raise InvalidArgumentError(f"always must be a share in (0, 1], not {always!r}")


def self_pairs(
    model: pin.Model,
    geometry: pin.GeometryModel,
    srdf: str | os.PathLike[str] | None = None,
    *,
    samples: int = 2000,
    seed: int = 0,
    always: float = 0.95,
    cache: bool = True,
) -> list[Pair]:
    """The pairs a robot's self-collision check looks at: from its SRDF, or computed.

    With an SRDF that has ``<disable_collisions>``, the :func:`srdf_pairs`
    minus any pair in collision in at least ``always`` of ``samples`` random
    configurations: such a pair (two adjacent links the SRDF forgot, say) can
    never be avoided, and checking it would leave no configuration free; a
    :class:`~pinik.core.errors.PinikWarning` names them. Without an SRDF, or with one
    that disables no pair (it says nothing about collisions), the
    :func:`computed_pairs`. Both answers are cached on disk (see :func:`computed_pairs`).

    Args:
        model: the (reduced) Pinocchio model.
        geometry: its collision geometry.
        srdf: path to the SRDF file, or None.
        samples: how many random configurations.
        seed: seed of the random configurations.
        always: share of the samples from which a pair counts as always in collision.
        cache: read and write the disk cache.

    Returns:
        ``(first, second)`` geometry indices, ``first < second``, sorted.

    Raises:
        InvalidSRDFError: the SRDF is missing or unreadable, or names none of
            the model's links.
        InvalidArgumentError: see :func:`computed_pairs`.

    Warns:
        PinikWarning: the SRDF leaves pairs that are always in collision, or names
            links the model does not have.
    """
    _check_sampling(samples, always)
    text = None if srdf is None else read_srdf(srdf)
    if srdf is None or text is None or not _disabled_links(text):
        return computed_pairs(
            model, geometry, samples=samples, seed=seed, always=always, cache=cache
        )
    pairs = srdf_pairs(model, geometry, srdf)
    names = [o.name for o in geometry.geometryObjects]
    path = cache_path(model, geometry, samples=samples, seed=seed, always=always, srdf_text=text)
    cached = _read_cache(path, names) if cache else None
    if cached is None:
        configurations = sample_configurations(model, int(samples), int(seed))
        stuck = _always_colliding(model, geometry, pairs, configurations, float(always))
        cached = [p for p in pairs if p not in stuck], sorted(stuck)
        if cache:
            _write_cache(path, names, *cached)
    kept, stuck_pairs = cached
    if stuck_pairs:
        _warn_unavoidable(srdf, names, stuck_pairs, always)
    return kept


def _warn_unavoidable(
    srdf: str | os.PathLike[str], names: list[str], stuck: list[Pair], always: float
) -> None:
    """Warn that the SRDF leaves pairs in collision nearly always (they are not checked)."""
    shown = ", ".join(f"{names[a]}–{names[b]}" for a, b in stuck[:6])
    more = ", ..." if len(stuck) > 6 else ""
    warnings.warn(
        f"SRDF {os.fspath(srdf)} leaves {len(stuck)} pairs in collision in at "
        f"least {always:.0%} of random configurations ({shown}{more}); they cannot be "
        "avoided and are not checked (add <disable_collisions> for them to the SRDF)",
        PinikWarning,
        stacklevel=4,
    )


def _compute(
    model: pin.Model,
    geometry: pin.GeometryModel,
    candidates: list[Pair],
    samples: int,
    seed: int,
    always: float,
) -> list[Pair]:
    """The candidates free at the neutral configuration and not nearly always in collision."""
    checker = _PairChecker(model, geometry, candidates)
    at_neutral = checker.colliding(neutral_configuration(model), range(len(candidates)))
    candidates = [p for p, hit in zip(candidates, at_neutral, strict=True) if not hit]
    configurations = sample_configurations(model, samples, seed)
    dropped = _always_colliding(model, geometry, candidates, configurations, always)
    return [p for p in candidates if p not in dropped]


# ----------------------------------------------------------------- cache
def cache_dir() -> Path:
    """The folder of the computed-pairs cache (``selfpairs`` under pinik's cache folder)."""
    root = os.environ.get("PINIK_CACHE_DIR")
    if root:
        base = Path(root).expanduser()
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg).expanduser() if xdg else Path.home() / ".cache") / "pinik"
    return base / "selfpairs"


def _array(x) -> list[float]:
    return [float(v) for v in np.asarray(x, dtype=float).ravel()]


def _shape(shape) -> dict[str, object]:
    """A coal shape's type and sizes (a mesh: its vertices and triangles)."""
    out: dict[str, object] = {"type": type(shape).__name__}
    for name in _SHAPE_SIZES:
        value = getattr(shape, name, None)
        if value is not None and not callable(value):
            out[name] = _array(value)
    for name in ("vertices", "points"):  # a mesh (BVH model) or a convex hull
        read = getattr(shape, name, None)
        if callable(read):
            points = np.ascontiguousarray(np.asarray(read(), dtype=float))
            out[name] = hashlib.sha256(points.tobytes()).hexdigest()
    for name in ("num_tris", "num_polygons"):
        if hasattr(shape, name):
            out[name] = int(getattr(shape, name))
    if hasattr(shape, "getSweptSphereRadius"):
        out["swept"] = float(shape.getSweptSphereRadius())
    return out


def _mimic(joint) -> list[float]:
    """A mimic joint's scaling, offset and leader's entry in ``q`` ([] for other joints)."""
    if joint.shortname() != "JointModelMimic":
        return []
    inner = joint.extract()
    return [float(inner.scaling), float(inner.offset), float(inner.idx_q)]


def _fingerprint(model: pin.Model, geometry: pin.GeometryModel) -> dict[str, object]:
    """What the computed pairs depend on, as JSON-ready data."""
    data = model.createData()
    pin.forwardKinematics(model, data, neutral_configuration(model))
    joints = []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        joints.append(
            {
                "type": jm.shortname(),
                "parent": int(model.parents[j]),
                "placement": _array(model.jointPlacements[j].homogeneous),
                "axis": _array(data.joints[j].S),  # a mimic joint's too (it has no nv)
                "q": [int(jm.idx_q), int(jm.nq)],
                "mimic": _mimic(jm),
            }
        )
    geometries = [
        {
            "name": o.name,
            "joint": int(o.parentJoint),
            "placement": _array(o.placement.homogeneous),
            "scale": _array(o.meshScale),
            "shape": _shape(o.geometry),
        }
        for o in geometry.geometryObjects
    ]
    return {
        "joints": joints,
        "lower": _array(model.lowerPositionLimit),
        "upper": _array(model.upperPositionLimit),
        "geometries": geometries,
    }


def cache_path(
    model: pin.Model,
    geometry: pin.GeometryModel,
    *,
    samples: int = 2000,
    seed: int = 0,
    always: float = 0.95,
    srdf_text: str | None = None,
) -> Path:
    """The cache file :func:`computed_pairs` (or, with ``srdf_text``, :func:`self_pairs`) uses."""
    key = {
        "version": _CACHE_VERSION,
        "model": _fingerprint(model, geometry),
        "samples": int(samples),
        "seed": int(seed),
        "always": float(always),
        "srdf": None if srdf_text is None else hashlib.sha256(srdf_text.encode()).hexdigest(),
    }
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()
    return cache_dir() / f"{digest}.json"


def _read_cache(path: Path, names: list[str]) -> tuple[list[Pair], list[Pair]] | None:
    """Kept and dropped pairs of a cache file (None: missing, unreadable, other geometry)."""
    try:
        content = json.loads(path.read_text())
        if content.get("version") != _CACHE_VERSION or content.get("geometry") != names:
            return None
        lists = [[(int(a), int(b)) for a, b in content[key]] for key in ("pairs", "unavoidable")]
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return None
    if any(not 0 <= a < b < len(names) for pairs in lists for a, b in pairs):
        return None
    return sorted(set(lists[0])), sorted(set(lists[1]))


def _write_cache(
    path: Path, names: list[str], pairs: list[Pair], unavoidable: Sequence[Pair] = ()
) -> None:
    """Write the cache file atomically; a cache folder that cannot be written is skipped."""
    content = {
        "version": _CACHE_VERSION,
        "geometry": names,
        "pairs": [list(p) for p in pairs],
        "unavoidable": [list(p) for p in unavoidable],
    }
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=path.parent, suffix=".tmp", delete=False) as tmp:
            json.dump(content, tmp)
    except OSError:
        return
    try:
        os.replace(tmp.name, path)
    except OSError:
        with contextlib.suppress(OSError):
            os.unlink(tmp.name)
