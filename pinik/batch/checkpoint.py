"""Checkpoint folders of :func:`pinik.solve_many`: finished chunks on disk, keyed by the work.

A folder holds ``batch.json`` (a digest of everything that determines the
answers: the model's chain, tip and base, the targets, the settings, the seed
and the solve options, and the collision geometry when collisions are checked)
and one ``chunk_NNNNNN.npz`` of packed answers per finished chunk, each written
to a temporary name and renamed. A folder made for
other work is refused with :class:`~pinik.CheckpointMismatchError` naming what differs.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
from pathlib import Path

import numpy as np

from pinik.core.errors import CheckpointMismatchError, InvalidArgumentError
from pinik.ik.settings import Settings
from pinik.model.robot import Robot


def _hash(*chunks) -> str:
    h = hashlib.sha256()
    for c in chunks:
        h.update(c if isinstance(c, bytes) else str(c).encode())
        h.update(b"\x00")
    return h.hexdigest()


def model_digest(robot: Robot) -> str:
    """A digest of what a robot's answers depend on: joints, placements, limits, tip and base.

    Two robots with the same digest give the same IK answers; it ignores what
    does not change them (inertias, geometry, the name or path the model came from).
    """
    model = robot.model
    parts: list = [model.nq, model.nv, robot.tip, robot.base]
    for j in range(1, model.njoints):
        joint = model.joints[j]
        parts += [
            model.names[j],
            joint.shortname(),
            model.parents[j],
            joint.idx_q,
            joint.idx_v,
            model.jointPlacements[j].homogeneous.tobytes(),
        ]
    tip = model.frames[robot.tip_id]
    chain = robot.chain
    parts += [
        tip.parentJoint,
        tip.placement.homogeneous.tobytes(),
        robot.base_placement.homogeneous.tobytes(),
        np.asarray(model.lowerPositionLimit, dtype=float).tobytes(),
        np.asarray(model.upperPositionLimit, dtype=float).tobytes(),
        chain.links.tobytes(),
        chain.axes.tobytes(),
        chain.box.tobytes(),
        robot.continuous.tobytes(),
    ]
    return _hash(*parts)


def geometry_digest(robot: Robot, self_collision: bool) -> str:
    """A digest of the collision geometry a collision-checked batch's answers depend on.

    Every collision shape (its link, placement and scale, a mesh's vertices and
    triangles, a primitive's parameters) and, with ``self_collision``, the pairs
    checked against each other.
    """
    parts: list = []
    for o in robot.geometry("collision").geometryObjects:
        shape = o.geometry
        parts += [o.name, o.parentJoint, o.placement.homogeneous.tobytes()]
        parts += [np.asarray(o.meshScale, dtype=float).tobytes(), type(shape).__name__]
        if hasattr(shape, "vertices"):  # a mesh: its points and triangles
            parts.append(np.asarray(shape.vertices(), dtype=float).tobytes())
            tris = [shape.tri_indices(i) for i in range(shape.num_tris)]
            parts.append(np.array([[t[0], t[1], t[2]] for t in tris], dtype=np.int64).tobytes())
        else:  # a primitive (box, sphere, capsule, ...): coal's own serialisation of it,
            # its bounding box computed (a collision check computes it on the shape itself)
            shape = shape.clone()
            shape.computeLocalAABB()
            parts.append(pickle.dumps(shape))
    if self_collision:
        parts.append(sorted(robot.self_collision_pairs()))
    return _hash(*parts)


def file_digest(path: str | os.PathLike) -> str:
    """A digest of a file's contents (a mesh obstacle's), or a note that it cannot be read."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError as error:
        return f"unreadable: {error}"


def targets_digest(goals: np.ndarray, errors: dict[int, str]) -> str:
    """A digest of a batch's targets: their kernel goals, and which entries were no target."""
    h = hashlib.sha256(np.ascontiguousarray(goals).tobytes())
    for i, message in sorted(errors.items()):
        h.update(f"\x00{i}:{message}".encode())
    return h.hexdigest()


def batch_key(
    robot: Robot,
    goals: np.ndarray,
    errors: dict,
    settings: Settings,
    collisions: tuple[bool, bool] | None = None,
    **options,
) -> dict:
    """What a checkpoint folder is for: a digest per part, and one over all of them.

    Args:
        robot: the robot the batch solves for.
        goals: the targets' kernel goals (k, GOAL_SIZE).
        errors: target index → message, for the entries that are no target.
        settings: the solver settings.
        collisions: what the solves check (against the world, against itself), or
            None: the collision geometry is then no part of the key.
        **options: every other option that changes the answers, as stable text.
    """
    geometry = {} if collisions is None else {"geometry": geometry_digest(robot, collisions[1])}
    parts = {
        "model": model_digest(robot),
        **geometry,
        "targets": targets_digest(goals, errors),
        "settings": _hash(repr(settings)),
        **{name: repr(value) for name, value in sorted(options.items())},
    }
    return {
        "format": 3,
        "key": _hash(*(f"{k}={v}" for k, v in sorted(parts.items()))),
        "parts": parts,
    }


class Checkpoint:
    """A folder of finished chunks (``chunk_000012.npz``) and the key of the work they belong to."""

    def __init__(self, folder: str | os.PathLike, key: dict) -> None:
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise InvalidArgumentError(f"checkpoint {self.folder} is a file, not a folder")
        self.folder.mkdir(parents=True, exist_ok=True)
        meta = self.folder / "batch.json"
        if meta.is_file():
            try:
                saved = json.loads(meta.read_text())
            except (OSError, ValueError):
                saved = {}
            if not isinstance(saved, dict) or saved.get("key") != key["key"]:
                raise CheckpointMismatchError(self.folder, _differences(saved, key))
        elif any(self.folder.glob("chunk_*.npz")):
            raise CheckpointMismatchError(self.folder, ["batch.json is missing"])
        else:
            tmp = meta.with_suffix(".tmp")
            tmp.write_text(json.dumps(key, indent=1))
            tmp.replace(meta)

    def path(self, k: int) -> Path:
        """The file of chunk k."""
        return self.folder / f"chunk_{k:06d}.npz"

    def load(self, k: int, size: int) -> dict | None:
        """Chunk k's packed answers, or None if it is not there (or torn: it runs again)."""
        p = self.path(k)
        if not p.is_file():
            return None
        try:
            with np.load(p) as arrays:
                packed = {name: arrays[name] for name in arrays.files}
        except (OSError, ValueError, KeyError, EOFError):
            return None
        if len(packed.get("reached", ())) != size or int(np.sum(packed["counts"])) != len(
            packed.get("q", ())
        ):
            return None
        return packed

    def save(self, k: int, packed: dict) -> None:
        """Write chunk k's packed answers (to a temporary name, then renamed: never torn)."""
        tmp = self.path(k).with_suffix(".tmp.npz")
        np.savez(tmp, **packed)
        tmp.replace(self.path(k))


def saved_chunk_size(folder: str | os.PathLike) -> int | None:
    """The chunk size a checkpoint folder was made with, if it has one."""
    try:
        saved = json.loads((Path(folder) / "batch.json").read_text())
        size = int(saved["parts"]["chunk_size"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return size if size > 0 else None


def _differences(saved, key: dict) -> list[str]:
    """Names of the parts of ``key`` that ``saved`` (a folder's batch.json) has otherwise."""
    parts = saved.get("parts") if isinstance(saved, dict) else None
    if not isinstance(parts, dict) or saved.get("format") != key["format"]:
        return ["it was written by another pinik version"]
    names = sorted(set(parts) | set(key["parts"]))
    return [n for n in names if parts.get(n) != key["parts"].get(n)] or ["key"]
