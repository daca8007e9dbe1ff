"""Loading robots: what a source names, its full model, and the chain reduced from it.

:func:`load_robot` accepts a shipped model name (``"paper_arm"``), an
example-robot-data name (``"ur5"``, ``"panda"``, ...), a path to a URDF, MJCF
or ``.xacro`` file, URDF or MJCF text, a ``pinocchio.Model`` or a
``pinocchio.RobotWrapper`` (reading descriptions: :mod:`pinik.model.sources`). It
builds the Pinocchio model with a fixed base, keeps the joints on the path from
``base`` to ``tip`` and locks every other joint at its neutral value
(:func:`pinocchio.buildReducedModel`). Mimic joints on the chain follow their
leader (:mod:`pinik.model.mimic`). The stages: :func:`resolve_source` tells what
the source is, the full model is read, the chain's joints are chosen, the rest
are locked, and a :class:`pinik.model.robot.Robot` is made of what is left.
"""

from __future__ import annotations

import functools
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from pinik.collision.selfpairs import read_srdf, srdf_beside
from pinik.core.errors import (
    FrameNotOnPathError,
    InvalidArgumentError,
    InvalidURDFError,
    JointLimitError,
    NoMovableJointError,
    PinikWarning,
    UnknownRobotError,
    UnsupportedJointError,
)
from pinik.core.resources import shipped_names, shipped_urdf
from pinik.model import sources
from pinik.model.frames import default_tip, find_frame
from pinik.model.mimic import MimicJoint, held_configuration
from pinik.model.mimic import couple as couple_mimic
from pinik.model.mimic import leaders as mimic_leaders
from pinik.model.robot import Robot
from pinik.model.sources import URDFSource, read_description


def example_robot_names() -> list[str]:
    """Names example-robot-data can load from a URDF."""
    from example_robot_data.robots_loader import ROBOTS

    return sorted(n for n, cls in ROBOTS.items() if getattr(cls, "urdf_filename", ""))


def _example_robot_source(name: str) -> URDFSource | None:
    from example_robot_data.robots_loader import ROBOTS
    from example_robot_data.utils import getModelPath

    cls = ROBOTS.get(name)
    if cls is None or not getattr(cls, "urdf_filename", ""):
        return None
    sub = os.path.join(cls.path, cls.urdf_subpath, cls.urdf_filename)
    root = getModelPath(sub)
    return URDFSource(
        label=name,
        path=os.path.join(root, sub),
        package_dirs=(root, os.path.normpath(os.path.join(root, "..", ".."))),
    )


_NAME_LIMIT = 255
"""Longest robot name or file name accepted; longer strings that are not XML are no source."""


def _preview(text: str, size: int = 40) -> str:
    """A short, printable excerpt of ``text`` for an error message."""
    head = repr(text[:size]) + ("..." if len(text) > size else "")
    return f"text of {len(text)} characters ({head})"


def _decode(data: bytes) -> str:
    """Bytes as text, if they are text; binary data is no robot source."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = ""
    if not text or "\0" in text:
        raise InvalidURDFError(f"binary data of {len(data)} bytes", "not URDF text")
    return text


def _file_source(path: Path) -> URDFSource:
    """A URDF, MJCF or xacro file; the format is told by the root element, not the suffix."""
    path = sources.existing_file(path)
    dirs = (str(path.parent),)
    if path.suffix.lower() == ".xacro":
        text = sources.expand_xacro(path)
        return URDFSource(label=str(path), path=str(path), text=text, package_dirs=dirs)
    head = URDFSource(label=str(path), path=str(path)).read_text()
    fmt = "mjcf" if sources.root_tag(head) == "mujoco" else "urdf"
    return URDFSource(label=str(path), path=str(path), package_dirs=dirs, format=fmt)


def resolve_source(source: str | os.PathLike[str] | bytes) -> URDFSource:
    """Tell what ``source`` names: URDF or MJCF text, a file, or a shipped or named robot."""
    if isinstance(source, os.PathLike):
        source = os.fspath(source)
    if isinstance(source, (bytes, bytearray)):
        source = _decode(bytes(source))
    if not isinstance(source, str) or not source.strip():
        raise InvalidArgumentError(
            f"robot source must be a name, a .urdf path or URDF text, not {source!r:.80}"
        )
    text = source.strip()
    if text.startswith("<") or "<robot" in text or "<mujoco" in text:
        if sources.root_tag(text) == "mujoco":
            return URDFSource(label="MJCF text", text=source, format="mjcf")
        return URDFSource(label="URDF text", text=source)
    if len(text) > _NAME_LIMIT or not text.isprintable():
        raise InvalidURDFError(
            _preview(text), "not URDF text (no <robot> element), nor a file path or robot name"
        )
    path = Path(text).expanduser()
    if sources.looks_like_path(text):
        return _file_source(path)
    shipped = shipped_urdf(text)
    if shipped is not None:
        return URDFSource(label=text, path=str(shipped), package_dirs=(str(shipped.parent),))
    found = _example_robot_source(text)
    if found is not None:
        return found
    raise UnknownRobotError(text, shipped_names(), example_robot_names())


_FLOATING_ROOTS = ("JointModelFreeFlyer", "JointModelPlanar")


@dataclass(frozen=True)
class _Full:
    """The unreduced model of any source, with what reduction needs to know."""

    model: pin.Model
    label: str
    source: URDFSource | None = None
    mimic: tuple[MimicJoint, ...] = ()
    unlimited: tuple[str, ...] = ()
    geometry: dict[str, pin.GeometryModel] | None = None

    @functools.cached_property
    def leaders(self) -> dict[int, tuple[int, float, float]]:
        """Each mimic follower's joint index -> (its leader's index, multiplier, offset)."""
        return mimic_leaders(self.model, self.mimic, self.label)


def _full_model(source, visual_model, collision_model) -> _Full:
    """The full model of a name, path, text, ``pin.Model`` or ``RobotWrapper``."""
    model = getattr(source, "model", None) if not isinstance(source, pin.Model) else source
    if isinstance(model, pin.Model):  # a Pinocchio model, or a RobotWrapper holding one
        visual = visual_model if visual_model is not None else getattr(source, "visual_model", None)
        collision = (
            collision_model
            if collision_model is not None
            else getattr(source, "collision_model", None)
        )
        pairs = (("visual", visual), ("collision", collision))
        geometry = {k: g for k, g in pairs if g is not None}
        label = model.name or "Pinocchio model"
        return _Full(pin.Model(model), label, geometry=geometry)
    if visual_model is not None or collision_model is not None:
        raise InvalidArgumentError("visual_model= and collision_model= go with a pinocchio.Model")
    src = resolve_source(source)
    desc = read_description(src)
    return _Full(desc.model, src.label, desc.source, desc.mimic, desc.unlimited)


def _chain_joints(
    full: _Full, tips: Sequence[str | None], base: str | None, mobile: bool = False
) -> tuple[list[str], set[int]]:
    """The tip frames and the joints to keep: base to every tip, plus the leaders of followers."""
    model = full.model
    if model.nv == 0:
        raise NoMovableJointError(f"{full.label} has no movable joint; nothing to solve")
    base_joint = 0
    if base is not None:
        base_joint = model.frames[find_frame(model, base, "base frame")].parentJoint
    names: list[str] = []
    keep: set[int] = set()
    for tip in tips:
        if tip is None:
            tip = default_tip(model, base_joint)
        joint = model.frames[find_frame(model, tip, "tip frame")].parentJoint
        support = list(model.supports[joint])
        if base_joint not in support:
            raise FrameNotOnPathError(
                f"base {base!r} is not on the path from the root to tip {tip!r}; "
                f"choose a base among the tip's ancestors"
            )
        keep |= set(support[support.index(base_joint) + 1 :])
        names.append(tip)
    if base is None:  # a floating root (a RobotWrapper's free flyer) is held: the base is fixed
        held = _FLOATING_ROOTS if not mobile else ("JointModelFreeFlyer",)
        keep -= {j for j in keep if model.parents[j] == 0 and model.joints[j].shortname() in held}
    leaders = full.leaders
    keep |= {leaders[j][0] for j in keep if j in leaders}
    if not any(model.joints[j].nv or j in leaders for j in keep):
        raise NoMovableJointError(
            f"no movable joint between base {base or 'world'!r} and tip {names[0]!r}"
        )
    return names, keep


@dataclass(frozen=True)
class _Reduced:
    """A full model reduced to the chain, with what a :class:`Robot` keeps of the reduction."""

    full: _Full
    model: pin.Model  # the chain, mimic followers coupled to their leaders
    uncoupled: pin.Model  # the same chain, every follower a joint of its own
    locked: tuple[int, ...]  # the full model's locked joints
    reference: np.ndarray  # the full configuration they are locked at

    def robot(self, tips: list[str], tree: bool, base: str | None, srdf: Path | None) -> Robot:
        """The robot whose tip is ``tips[0]`` (a ``tree``: with all ``tips``), on ``base``."""
        full = self.full
        return Robot(
            self.model,
            tips[0],
            base=base,
            name=full.label,
            source=full.source,
            locked=self.locked,
            reference=self.reference,
            full_model=full.model,
            urdf_model=self.uncoupled if self.model is not self.uncoupled else None,
            geometry=full.geometry,
            srdf=srdf,
            tips=tuple(tips) if tree else None,
        )


def _reduce(full: _Full, keep: set[int], base_box=None) -> _Reduced:
    """The chain of the joints ``keep`` (mimic-coupled), every other joint locked.

    With ``base_box``, the planar joint's x and y limits are set to it (:func:`_with_base_box`).
    """
    model = full.model
    locked = tuple(j for j in range(1, model.njoints) if j not in keep)
    rules = full.leaders if full.mimic else {}  # a given mimic model is coupled already
    reference = held_configuration(model, rules)
    try:
        reduced = pin.buildReducedModel(model, list(locked), reference) if locked else model
        coupled = couple_mimic(model, rules, keep, reduced, full.label)
    except (InvalidURDFError, UnsupportedJointError):
        raise
    except Exception as exc:
        raise InvalidURDFError(full.label, f"cannot reduce it to the chain: {exc}") from None
    if base_box is not None:
        coupled, reduced = _with_base_box(coupled, reduced, base_box)
    return _Reduced(full, coupled, reduced, locked, reference)


def load_robot(
    source: str | os.PathLike[str] | bytes | pin.Model | pin.RobotWrapper,
    tip: str | None = None,
    base: str | None = None,
    *,
    tips: Sequence[str] | None = None,
    base_box=None,
    visual_model: pin.GeometryModel | None = None,
    collision_model: pin.GeometryModel | None = None,
    srdf: str | os.PathLike[str] | None = None,
) -> Robot:
    """Load a robot as one serial chain.

    Args:
        source: a shipped model name (``"paper_arm"``), an example-robot-data name
            (``"ur5"``, ``"panda"``, ...), a path to a URDF, MJCF (MuJoCo XML, told by
            its ``<mujoco>`` root) or ``.xacro`` file (needs the ``xacro`` package),
            URDF or MJCF text, a ``pinocchio.Model``, or a ``pinocchio.RobotWrapper``
            (what ``example_robot_data.load`` returns; its geometry comes along, a
            free-flyer root is held fixed).
        tip: the end-effector frame. Default: the deepest frame of the longest chain.
        base: the frame targets are expressed in; it must lie on the path to ``tip``.
            Joints upstream of it are locked. Default: the model's world frame.
        tips: several tip frames instead of ``tip`` (e.g. both grippers of a
            dual-arm robot): every joint that moves any of them is kept (a tree),
            the rest locked. Solve such a robot for a target set, a mapping
            ``{frame: Target}`` (see :func:`pinik.solve`); the first tip is
            :attr:`Robot.tip`.
        base_box: the box of a planar joint (a mobile base, URDF ``type="planar"``):
            ``((x_min, y_min), (x_max, y_max))`` [m] in its parent's frame. Its
            three degrees of freedom (x, y, yaw) are searched like the others;
            the yaw is a full turn. A base made of prismatic x, y and a revolute
            yaw joint needs nothing: its URDF limits are its box.
        visual_model: visual geometry of a ``pinocchio.Model`` source.
        collision_model: collision geometry of a ``pinocchio.Model`` source.
        srdf: an SRDF file whose ``<disable_collisions>`` say which pairs of links
            are not checked for self-collision. Default: the SRDF shipped beside
            the URDF (example-robot-data has them for panda, ur5, ...), if any;
            without one, the pairs are computed (see :meth:`Robot.self_collision_pairs`).

    Returns:
        A :class:`Robot` whose model keeps only the joints from ``base`` to ``tip``;
        every other joint is locked at its neutral value. URDF mimic joints on the
        chain become Pinocchio mimic joints: they follow their leader and are no
        degree of freedom (see :meth:`Robot.urdf_q`).

    Raises:
        UnknownRobotError: ``source`` is no known name, file or URDF text.
        MissingFileError: ``source`` names a file (it has a folder separator or a
            suffix) that does not exist; the message offers a close name in its folder.
        InvalidURDFError: the file cannot be read or parsed, or is no tree.
        FrameNotFoundError: ``tip`` or ``base`` is not a frame of the model.
        FrameNotOnPathError: ``base`` is not upstream of ``tip``.
        NoMovableJointError: no joint moves between ``base`` and ``tip``.
        JointLimitError: a joint on the chain has no usable limits.
        MissingDependencyError: a ``.xacro`` file without the ``xacro`` package.
        InvalidSRDFError: ``srdf`` is missing, unreadable or not an SRDF.

    Warns:
        PinikWarning: a URDF fault that does not touch the chain was repaired.
    """
    full = _full_model(source, visual_model, collision_model)
    srdf_path = _srdf_of(full, srdf)
    found, keep = _chain_joints(full, _tip_names(tip, tips), base, mobile=base_box is not None)
    _check_unlimited(full, keep)
    return _reduce(full, keep, base_box).robot(found, tips is not None, base, srdf_path)


def _with_base_box(model: pin.Model, reduced: pin.Model, base_box) -> tuple[pin.Model, pin.Model]:
    """Copies of the models with the planar joint's x and y limits set to ``base_box``."""
    try:
        box = np.asarray(base_box, dtype=float)
    except (TypeError, ValueError):
        box = np.empty(0)
    if box.shape != (2, 2) or not np.all(np.isfinite(box)) or np.any(box[0] >= box[1]):
        raise InvalidArgumentError(
            f"base_box must be ((x_min, y_min), (x_max, y_max)) with min < max [m], "
            f"got {base_box!r}"
        )
    out = []
    for m in (model, reduced):
        planar = [j for j in range(1, m.njoints) if m.joints[j].shortname() == "JointModelPlanar"]
        if not planar:
            raise InvalidArgumentError("base_box= is for a planar joint, and the chain has none")
        m = pin.Model(m)
        q0 = m.joints[planar[0]].idx_q
        lower, upper = m.lowerPositionLimit.copy(), m.upperPositionLimit.copy()
        lower[q0 : q0 + 2], upper[q0 : q0 + 2] = box[0], box[1]
        m.lowerPositionLimit, m.upperPositionLimit = lower, upper
        out.append(m)
    return (out[0], out[0]) if model is reduced else (out[0], out[1])


def _tip_names(tip: str | None, tips: Sequence[str] | None) -> list[str | None]:
    """The tips asked for: ``tip`` alone, or the checked list ``tips``."""
    if tips is None:
        return [tip]
    if tip is not None:
        raise InvalidArgumentError("give tip= (one chain) or tips= (several), not both")
    if isinstance(tips, str) or not all(isinstance(t, str) for t in tips):
        raise InvalidArgumentError(f"tips must be a list of frame names, got {tips!r:.80}")
    names = list(tips)
    if not names:
        raise InvalidArgumentError("tips is empty; name at least one tip frame")
    if len(set(names)) != len(names):
        raise InvalidArgumentError(f"tips names a frame twice: {names}")
    return list(names)


def _srdf_of(full: _Full, srdf: str | os.PathLike[str] | None) -> Path | None:
    """The SRDF given (checked to be readable), else the one beside the URDF file, if any."""
    if srdf is not None:
        if not isinstance(srdf, (str, os.PathLike)):
            raise InvalidArgumentError(f"srdf must be a path to an .srdf file, not {srdf!r:.80}")
        read_srdf(srdf)
        return Path(os.fspath(srdf)).expanduser().resolve()
    if full.source is not None and full.source.path is not None:
        return srdf_beside(full.source.path)
    return None


def _check_unlimited(full: _Full, keep: set[int]) -> None:
    """Joints without ``<limit>``: an error on the chain, a warning elsewhere (they are locked)."""
    names = {full.model.names[j] for j in keep}
    for joint in full.unlimited:
        if joint in names:
            raise JointLimitError(
                f"{full.label}: joint {joint!r} is on the chain but has no <limit> in the URDF; "
                "give it lower and upper limits"
            )
        warnings.warn(
            f"{full.label}: joint {joint!r} has no <limit> (urdfdom rejects that); "
            "it is not on the chain, so it is locked",
            PinikWarning,
            stacklevel=3,
        )
