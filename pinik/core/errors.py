"""Exceptions raised by pinik.

Every error a user can cause derives from :class:`PinikError` and says what to
fix. They are raised while inputs are checked, before any search starts. An
unreachable target is not an error: :func:`pinik.solve` answers it with
``reached=False`` and the closest configuration it found.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence


def _listing(names: Iterable[str], limit: int = 40) -> str:
    names = list(names)
    shown = ", ".join(names[:limit])
    if len(names) > limit:
        shown += f", ... ({len(names) - limit} more)"
    return shown


class PinikError(Exception):
    """Base class of every error pinik raises on bad input."""


class UnknownRobotError(PinikError):
    """A robot name that is neither shipped, nor in example-robot-data, nor a file.

    The message names the close known names and the shipped ones, not all of
    them; ``pinik info`` without a robot lists every name (so does :attr:`known`).
    """

    def __init__(self, name: str, shipped: Iterable[str], others: Iterable[str] = ()) -> None:
        import difflib

        self.name = name
        self.known = sorted(set(shipped) | set(others))
        close = difflib.get_close_matches(name, self.known, n=3, cutoff=0.6)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        super().__init__(
            f"unknown robot {name!r}{hint}; shipped models: {_listing(sorted(shipped))}; "
            f"`pinik info` with no robot lists all {len(self.known)} names; "
            "or pass a .urdf path or URDF text"
        )


class FrameNotFoundError(PinikError):
    """A frame name that the model does not have."""

    def __init__(self, name: str, frames: Iterable[str], role: str = "frame") -> None:
        self.name = name
        self.frames = list(frames)
        super().__init__(
            f"{role} {name!r} is not in the model; frames that exist: {_listing(self.frames)}"
        )


class InvalidURDFError(PinikError):
    """A URDF file or text that cannot be read or turned into a model."""

    def __init__(self, source: str, reason: str) -> None:
        self.source = source
        self.reason = reason
        super().__init__(f"cannot load URDF {source}: {reason}")


class UnsupportedJointError(PinikError):
    """A joint type on the chain that pinik cannot search over."""


class InvalidTargetError(PinikError):
    """A target with NaN or infinite entries, a wrong shape, or a matrix that is not a rotation."""


class InvalidPoseError(InvalidTargetError):
    """A pose in no form pinik takes, or a malformed one (a 4x4 not rigid, a zero quaternion).

    A pose is a :class:`pinik.Target`, a ``pinocchio.SE3``, a 4x4 homogeneous
    matrix, (position, quaternion x y z w) or (position, 3x3 rotation).
    """


class InvalidArgumentError(PinikError, ValueError):
    """An argument outside its allowed range (a negative tolerance, a wrong-sized q, ...)."""


class OutputPathError(PinikError):
    """A file pinik was asked to write that cannot be written (checked before any work)."""

    def __init__(self, path: str, reason: str, what: str = "output file") -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"cannot write {what} {path}: {reason}")


class JointLimitError(PinikError):
    """Joint limits on the chain that cannot make a search box (lower above upper, none at all)."""


class NoMovableJointError(PinikError):
    """A model, or the path from base to tip, without a joint that moves."""


class FrameNotOnPathError(PinikError):
    """A base frame that is not on the path from the model's root to the tip."""


class MissingDependencyError(PinikError, ImportError):
    """An optional package needed for this input is not installed (the message names the extra)."""


class PinikWarning(UserWarning):
    """A problem pinik worked around, such as a URDF fault repaired away from the chain."""


class CheckpointMismatchError(InvalidArgumentError):
    """A checkpoint folder that holds the answers of other work (robot, targets, settings, ...)."""

    def __init__(self, folder, differences: Iterable[str]) -> None:
        self.folder = str(folder)
        self.differences = list(differences)
        super().__init__(
            f"checkpoint folder {self.folder} belongs to another batch "
            f"(differs in: {', '.join(self.differences)}); its answers are not for these "
            "arguments: pass another folder, or delete this one to start over"
        )


class UnknownDatasetError(PinikError):
    """A data-set name that is neither shipped nor a path to an existing file."""

    def __init__(self, name: str, known: Sequence[str] = ("I", "II")) -> None:
        self.name, self.known = name, list(known)
        super().__init__(
            f"unknown data set {name!r}: known data sets are {', '.join(self.known)} "
            "(case-insensitive, also 1 and 2), or pass a path to a JSON file"
        )


class InvalidDatasetError(PinikError):
    """A data-set file that cannot be read, or lacks what a data set needs."""

    def __init__(self, source: str, reason: str) -> None:
        self.source, self.reason = source, reason
        super().__init__(f"cannot load data set {source}: {reason}")


class InvalidHandError(PinikError):
    """A hand model pinik cannot grasp with.

    For instance: the thumb cannot be told, too few fingers, a wrist on a digit,
    or fingers of different structure for the virtual finger.
    """


class InvalidGoalError(InvalidTargetError):
    """Grasp goals that define no grasp (finger goals that coincide: no aim stick)."""


class InvalidWorldError(PinikError):
    """An obstacle or world file that cannot be used: a negative or NaN size, a missing mesh, a duplicate or unknown name."""  # noqa: E501


class InvalidSRDFError(PinikError):
    """An SRDF file (the collision pairs to skip) that is missing or cannot be read."""

    def __init__(self, source: str, reason: str) -> None:
        self.source = source
        self.reason = reason
        super().__init__(f"cannot use SRDF {source}: {reason}")


class NoCollisionGeometryError(PinikError):
    """A collision check asked of a robot whose chain has no collision geometry.

    Its URDF has no ``<collision>`` elements on the links that move: give them
    collision geometry, or ask for an approximation of the links.
    """


def _close_file(path) -> str | None:
    """A name in ``path``'s folder close to its name (as ``path`` spells the folder), or None."""
    import difflib
    from pathlib import Path

    path = Path(path)
    try:
        names = [p.name for p in path.parent.iterdir()]
    except OSError:
        return None
    close = difflib.get_close_matches(path.name, names, n=1, cutoff=0.6)
    if not close:
        return None
    return close[0] if str(path.parent) == "." else str(path.parent / close[0])


class MissingFileError(PinikError, FileNotFoundError):
    """An input file that does not exist; the message offers a close name in its folder.

    Attributes:
        path: the file as given.
        suggestion: a close existing name (``arm4.urdf`` for ``arm4.urfd``), or None.
    """

    def __init__(self, path, role: str = "") -> None:
        from pathlib import Path

        self.path, self.role = str(path), role
        self.suggestion = _close_file(path)
        folder = Path(path).parent
        if self.suggestion is not None:
            hint = f" (did you mean {self.suggestion}?)"
        elif not folder.is_dir():
            hint = f" (there is no folder {folder})"
        else:
            hint = ""
        lead = f"{role}: " if role else ""
        super().__init__(f"{lead}file not found: {self.path}{hint}")

    def __reduce__(self):
        return type(self), (self.path, self.role)  # pickles across worker processes
