"""The files subcommands read (points, poses, data sets) and the targets they become.

Every file a subcommand reads is checked to exist before any work
(:func:`check_input_files`); a file that cannot be read, or holds the wrong shape,
is an :class:`~pinik.core.errors.InvalidArgumentError` that names the option.
"""

from __future__ import annotations

import argparse
import json

INPUT_FILES = ("world", "targets", "points", "poses", "positions", "upright")
"""The options that name a file the command reads (``--upright`` of ``pinik batch``)."""

POSE_KEYS = ("position", "quaternion", "rpy", "rotation")
"""The keys of one pose of a JSON poses file: a position and one orientation."""


def check_input_files(args: argparse.Namespace) -> None:
    """Every file the command reads exists, before any work; ``--dataset`` too if it is a path.

    Raises:
        MissingFileError: a file is missing (the message offers a close name).
    """
    from pinik.model.sources import existing_file, looks_like_path

    for name in INPUT_FILES:
        value = getattr(args, name, None)
        if isinstance(value, str):  # not the flag --upright of pinik solve
            existing_file(value, f"--{name}")
    dataset = getattr(args, "dataset", None)
    if isinstance(dataset, str) and looks_like_path(dataset):
        existing_file(dataset, "--dataset")


def load_array(path: str, what: str):
    """The numbers of a ``.npy``, ``.npz`` or comma-separated text file.

    An ``.npz`` file gives its one array, or the one named ``what``; a text file
    gives its rows of numbers.

    Raises:
        InvalidArgumentError: the file is missing or does not hold numbers.
    """
    import numpy as np

    from pinik.core.errors import InvalidArgumentError

    try:
        if path.endswith(".npy"):
            return np.asarray(np.load(path), dtype=float)
        if path.endswith(".npz"):
            with np.load(path) as arrays:
                names = list(arrays.keys())
                if what not in names and len(names) != 1:
                    raise ValueError(f"it holds {names}: name the array {what!r}, or hold one")
                return np.asarray(arrays[what if what in names else names[0]], dtype=float)
        return np.loadtxt(path, delimiter=",", ndmin=2)
    except (OSError, ValueError, TypeError) as exc:
        raise InvalidArgumentError(f"cannot read {what} from {path}: {exc}") from None


def checked_poses(data, flag: str):
    """``data`` checked to be (n, 4, 4) homogeneous transforms (rows of 16 become 4x4).

    Raises:
        InvalidArgumentError: another shape, or a last row that is not 0 0 0 1.
    """
    import numpy as np

    from pinik.core.errors import InvalidArgumentError

    if data.ndim == 2 and data.shape[1] == 16:
        data = data.reshape(-1, 4, 4)  # a csv row is a 4x4 matrix, row by row
    if data.ndim != 3 or data.shape[1:] != (4, 4):
        raise InvalidArgumentError(
            f"{flag} must hold (n, 4, 4) poses (.npy, .npz) or rows of 16 numbers, "
            f"each a 4x4 matrix row by row (.csv); got shape {data.shape}"
        )
    bottom = ~np.all(data[:, 3] == (0.0, 0.0, 0.0, 1.0), axis=1)
    if bottom.any():
        raise InvalidArgumentError(
            f"{flag}: pose {int(np.argmax(bottom))} is not a homogeneous transform "
            "(its last row must be 0 0 0 1; was it written column by column?)"
        )
    return data


def pose_path(path: str) -> list:
    """The pose targets of ``--poses FILE``, every entry checked (errors name it).

    Raises:
        InvalidArgumentError: the file cannot be read or holds no (n, 4, 4) poses.
        InvalidTargetError: an entry is no pose (the message gives its index).
    """
    from pinik.core.errors import InvalidArgumentError

    flag = f"--poses {path}"
    if path.lower().endswith(".json"):
        entries = _json_entries(path, flag)
        return [_json_pose(e, f"{flag}: pose {i}") for i, e in enumerate(entries)]
    data = checked_poses(load_array(path, "poses"), flag)
    if len(data) == 0:
        raise InvalidArgumentError(f"{flag} holds no poses")
    return [_matrix_pose(T, f"{flag}: pose {i}") for i, T in enumerate(data)]


def _json_entries(path: str, flag: str) -> list:
    """The list of a JSON poses file (a list, or ``{"poses": [...]}``)."""
    from pathlib import Path

    from pinik.core.errors import InvalidArgumentError

    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidArgumentError(f"cannot read {flag}: {exc}") from None
    except ValueError as exc:
        raise InvalidArgumentError(f"{flag} is not JSON: {exc}") from None
    if isinstance(data, dict) and "poses" in data:
        data = data["poses"]
    if not isinstance(data, list) or not data:
        raise InvalidArgumentError(
            f"{flag} must hold a non-empty JSON list of poses, each "
            '{"position": [x, y, z], "quaternion": [x, y, z, w]} (or "rpy", or "rotation")'
        )
    return data


def _json_pose(entry, where: str):
    """A pose :class:`~pinik.Target` of a JSON entry (its orientation read as in target sets)."""
    from pinik import Target
    from pinik.core.errors import InvalidTargetError
    from pinik.ik.targetset import entry_rotation

    if not isinstance(entry, dict):
        raise InvalidTargetError(f"{where} must be an object with a position and an orientation")
    unknown = sorted(set(entry) - set(POSE_KEYS))
    if unknown:
        raise InvalidTargetError(f"{where} has unknown keys {unknown}; known: {list(POSE_KEYS)}")
    given = [k for k in POSE_KEYS[1:] if k in entry]
    if "position" not in entry or len(given) != 1:
        raise InvalidTargetError(
            f'{where} needs a "position" [m] and one orientation: "quaternion" (x, y, z, w), '
            f'"rpy" [rad] or "rotation" (3x3); it has {sorted(entry)}'
        )
    try:
        return Target.pose(entry["position"], entry_rotation(entry))
    except (InvalidTargetError, TypeError, ValueError) as exc:
        raise InvalidTargetError(f"{where}: {exc}") from None


def _matrix_pose(T, where: str):
    """A pose :class:`~pinik.Target` of a 4x4 homogeneous matrix."""
    from pinik import Target
    from pinik.core.errors import InvalidTargetError

    try:
        return Target.pose(T)
    except InvalidTargetError as exc:
        raise InvalidTargetError(f"{where}: {exc}") from None


def point_targets(args: argparse.Namespace, points):
    """The :class:`~pinik.Targets` of (n, 3) points, as ``--target`` and ``--axis`` say."""
    from pinik.ik.targets import Targets

    if args.target == "position":
        return Targets.positions(points)
    axis = (0.0, 0.0, -1.0) if args.axis is None else args.axis
    return Targets.upright(points, axis=axis)
