"""Hands: a multi-finger URDF, its thumb and fingers, and the serial chain of each digit.

:func:`load_hand` reads any hand URDF (a shipped name such as ``"human_hand"``,
an example-robot-data name, a file or URDF text). The hand's root frame is the
carpus (wrist): a grasp places it in the world, and every fingertip is
``wrist * FK(q)``. Each digit is the chain of joints from the wrist to its tip;
the joints that all fingers share (the palm arch of the human hand) are the
*palm joints*; what is left of each finger, and the whole thumb, are the digit's
own joints.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pinik.collision.hand import HandCollisions
from pinik.core.errors import (
    FrameNotFoundError,
    InvalidArgumentError,
    InvalidHandError,
    UnsupportedJointError,
)
from pinik.model.frames import find_frame, frame_names
from pinik.model.loading import load_robot, resolve_source
from pinik.model.robot import Robot
from pinik.model.sources import URDFSource, build_geometry, read_description

_THUMB_NAMES = ("thumb", "pollex")
_FINGER_ORDER = ("index", "middle", "ring", "little", "pinky")


@dataclass(frozen=True)
class Digit:
    """One digit of a hand.

    Attributes:
        tip: name of the tip frame.
        joints: joint indices (in ``hand.model``) from the wrist to the tip.
        own: the digit's own joints: all for the thumb, those after the palm joints for a finger.
        base: name of the frame that the digit's own joints hang from.
    """

    tip: str
    joints: tuple[int, ...]
    own: tuple[int, ...]
    base: str


class Hand:
    """A multi-finger hand: its Pinocchio model, thumb, fingers and digit chains.

    Attributes:
        name: where the model came from.
        model: the hand's Pinocchio model; its root frame is the wrist (carpus).
        data: a data object for ``model``.
        wrist: name of the root frame.
        thumb: name of the thumb's tip frame.
        fingers: names of the fingers' tip frames, the last one being the "last
            finger" of the virtual shut grasp (the little finger).
        palm_joints: joints shared by every finger (before the fingers branch).
        lower, upper: joint limits (model.nq entries; revolute joints only).
        virtual_chain: the hand's virtual shut chain once
            :func:`pinik.hands.virtual.virtual_chain` has built it (None before;
            a pickled hand leaves it behind).
    """

    def __init__(
        self,
        model: pin.Model,
        thumb: str,
        fingers: tuple[str, ...],
        *,
        wrist: str,
        name: str = "hand",
        source=None,
    ) -> None:
        self.name = name
        self.model = model
        self.data = model.createData()
        self.wrist = wrist
        self.thumb = thumb
        self.fingers = tuple(fingers)
        self._source = source
        self._digit_robots: dict[str, Robot] = {}
        self.virtual_chain: object | None = None
        for j in range(1, model.njoints):
            if model.joints[j].nq != 1 or model.joints[j].nv != 1:
                raise UnsupportedJointError(
                    f"hand joint {model.names[j]!r} is a {model.joints[j].shortname()}; "
                    "hands need 1-DoF revolute or prismatic joints"
                )
        self.lower = model.lowerPositionLimit.copy()
        self.upper = model.upperPositionLimit.copy()
        paths = [self._path(tip) for tip in self.fingers]
        common: list[int] = []
        for joints in zip(*paths):
            if len(set(joints)) != 1:
                break
            common.append(joints[0])
        self.palm_joints = tuple(common)
        thumb_path = self._path(thumb)
        self.digits: dict[str, Digit] = {}
        thumb_own = tuple(j for j in thumb_path if j not in common)
        self.digits[thumb] = Digit(thumb, thumb_path, thumb_own, self._parent_frame(thumb_own[0]))
        for tip, joints in zip(self.fingers, paths):
            own = tuple(joints[len(common) :])
            if not own:
                raise InvalidHandError(
                    f"finger {tip!r} has no joint of its own beyond the palm joints"
                )
            self.digits[tip] = Digit(tip, joints, own, self._parent_frame(own[0]))
        self.tips = (thumb, *self.fingers)
        self.tip_ids = tuple(find_frame(model, t, "tip frame") for t in self.tips)

    def _path(self, tip: str) -> tuple[int, ...]:
        joint = self.model.frames[find_frame(self.model, tip, "tip frame")].parentJoint
        return tuple(int(j) for j in self.model.supports[joint] if j != 0)

    def _parent_frame(self, joint: int) -> str:
        """The body frame a joint hangs from (the frame of its parent joint's child link)."""
        parent = self.model.parents[joint]
        best = None
        for f in self.model.frames:
            if f.parentJoint == parent and f.type == pin.FrameType.BODY:
                if best is None:
                    best = f.name
        return best if best is not None else self.wrist

    def __getstate__(self) -> dict:
        # pickled without its geometry, collision checker (Pinocchio's GeometryData does
        # not pickle) and virtual chain: a copy in another process builds them again when it
        # needs them
        state = dict(self.__dict__)
        for name in ("collision_model", "visual_model", "collisions"):
            state.pop(name, None)
        state["virtual_chain"] = None
        return state

    def __repr__(self) -> str:
        return (
            f"Hand({self.name!r}, thumb={self.thumb!r}, fingers={list(self.fingers)}, nq={self.nq})"
        )

    @property
    def nq(self) -> int:
        """Size of a hand configuration."""
        return int(self.model.nq)

    def neutral(self) -> np.ndarray:
        """Zero where the limits allow it, else the nearest limit."""
        return np.clip(np.zeros(self.nq), self.lower, self.upper)

    def fingertips(self, q: np.ndarray, wrist: pin.SE3 | None = None) -> np.ndarray:
        """Positions of the thumb tip and the fingertips (thumb first) [m], (1 + fingers) × 3."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise InvalidArgumentError(
                f"hand configuration must have shape ({self.nq},), got {q.shape}"
            )
        pin.framesForwardKinematics(self.model, self.data, q)
        tips = np.array([self.data.oMf[i].translation for i in self.tip_ids])
        if wrist is not None:
            tips = tips @ wrist.rotation.T + wrist.translation
        return tips

    @property
    def source(self) -> URDFSource | None:
        """The URDF the hand was read from (None for a hand built from a bare model)."""
        return self._source

    def digit_robot(self, tip: str) -> Robot:
        """The digit's own joints as a :class:`~pinik.Robot` (base: the frame they hang from).

        Built once per digit and kept.
        """
        if tip not in self._digit_robots:
            digit = self.digits[tip]
            src = self._source
            if src is None:
                raise InvalidHandError("this hand has no URDF source to build digit chains from")
            text = src.text if src.text is not None else src.path
            self._digit_robots[tip] = load_robot(text, tip=tip, base=digit.base)
        return self._digit_robots[tip]

    @functools.cached_property
    def collision_model(self) -> pin.GeometryModel:
        """Collision geometry of the hand (coal primitives from the URDF)."""
        return build_geometry(self.model, self._source, "collision")

    @functools.cached_property
    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry of the hand."""
        return build_geometry(self.model, self._source, "visual")

    @functools.cached_property
    def collisions(self) -> HandCollisions:
        """The hand's collision checker (finger–finger, finger–palm, hand–object), built once."""
        return HandCollisions(self.model, self.collision_model)


def _leaf_tips(model: pin.Model, root_joint: int = 0) -> list[str]:
    """The deepest frame below every leaf joint (a joint with no child joint)."""
    children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]].append(j)
    tips = []
    for j in range(1, model.njoints):
        if children[j]:
            continue
        best, depth = None, -1
        for fid, f in enumerate(model.frames):
            if f.parentJoint != j:
                continue
            d, k = 0, fid
            while k != 0 and model.frames[k].parentJoint == j:
                k = model.frames[k].parentFrame
                d += 1
            if d > depth:
                best, depth = f.name, d
        if best is not None:
            tips.append(best)
    return tips


def _order_fingers(names: list[str]) -> list[str]:
    """Index first, little last, when the names say which is which; else model order."""

    def rank(name: str) -> int:
        low = name.lower()
        for i, key in enumerate(_FINGER_ORDER):
            if key in low:
                return i
        return len(_FINGER_ORDER)

    if all(rank(n) < len(_FINGER_ORDER) for n in names):
        return sorted(names, key=rank)
    return names


def load_hand(
    source: str | os.PathLike[str],
    *,
    thumb: str | None = None,
    fingers: list[str] | tuple[str, ...] | None = None,
    wrist: str | None = None,
) -> Hand:
    """Load a hand.

    Args:
        source: ``"human_hand"``, ``"paper_hand"``, an example-robot-data hand
            (e.g. ``"allegro_right_hand"``), a path to a URDF file, or URDF text.
        thumb: the thumb's tip frame. Default: the leaf frame whose name contains
            "thumb"; required when no tip name says so.
        fingers: the fingers' tip frames, the little (last) finger last. Default:
            every other leaf frame, ordered index → little when the names tell.
        wrist: the root frame (carpus). Default: the model's root body.

    Raises:
        FrameNotFoundError: a named frame does not exist (the message lists the tips found).
        InvalidHandError: the thumb cannot be told from the fingers, or fewer than two fingers.
    """
    desc = read_description(resolve_source(source))
    model, src = desc.model, desc.source
    if desc.mimic:
        followers = ", ".join(m.follower for m in desc.mimic)
        raise UnsupportedJointError(
            f"{src.label} has mimic joints ({followers}); grasps treat every hand joint as "
            "independent and would break the coupling, so hands with mimic joints are refused"
        )
    if model.nv == 0:
        raise InvalidHandError(f"{src.label} has no joints; a hand needs moving digits")
    tips = _leaf_tips(model)
    _check_frames_exist(model, tips, thumb, wrist, fingers)
    thumb, fingers = _choose_digits(src.label, tips, thumb, fingers)
    wrist = _choose_wrist(model, wrist)
    return Hand(model, thumb, fingers, wrist=wrist, name=src.label, source=src)


def _check_frames_exist(
    model: pin.Model,
    tips: list[str],
    thumb: str | None,
    wrist: str | None,
    fingers: list[str] | tuple[str, ...] | None,
) -> None:
    """Refuse a thumb, wrist or finger frame the model does not have (listing the tips first).

    Raises:
        FrameNotFoundError: a named frame does not exist.
    """
    names = frame_names(model)
    for role, name in (("thumb", thumb), ("wrist", wrist)):
        if name is not None and not model.existFrame(name):
            raise FrameNotFoundError(
                name, tips + [n for n in names if n not in tips], f"{role} frame"
            )
    for name in fingers or ():
        if not model.existFrame(name):
            raise FrameNotFoundError(
                name, tips + [n for n in names if n not in tips], "finger frame"
            )


def _choose_digits(
    label: str,
    tips: list[str],
    thumb: str | None,
    fingers: list[str] | tuple[str, ...] | None,
) -> tuple[str, tuple[str, ...]]:
    """The thumb (the one tip named like a thumb, unless given) and the fingers (the other tips).

    Raises:
        InvalidHandError: the thumb cannot be told from the fingers, is also a
            finger, or there is no finger.
    """
    if thumb is None:
        candidates = [t for t in tips if any(k in t.lower() for k in _THUMB_NAMES)]
        if len(candidates) != 1:
            raise InvalidHandError(
                f"cannot tell which digit of {label} is the thumb; name its tip frame "
                f"(thumb= or --thumb), one of the tips found: {', '.join(tips)}"
            )
        thumb = candidates[0]
    if fingers is None:
        fingers = _order_fingers([t for t in tips if t != thumb])
    fingers = tuple(fingers)
    if thumb in fingers:
        raise InvalidHandError(f"{thumb!r} is given both as the thumb and as a finger")
    if len(fingers) < 1:
        raise InvalidHandError(
            f"{label}: a hand needs a thumb and at least one finger; tips found: {tips}"
        )
    return thumb, fingers


def _choose_wrist(model: pin.Model, wrist: str | None) -> str:
    """The wrist frame: the model's root body by default; a given one must be fixed to the root.

    Raises:
        InvalidHandError: the given frame hangs from a digit's joint.
    """
    if wrist is None:
        return next(
            (f.name for f in model.frames if f.type == pin.FrameType.BODY), model.frames[0].name
        )
    if model.frames[find_frame(model, wrist, "wrist frame")].parentJoint != 0:
        raise InvalidHandError(
            f"wrist frame {wrist!r} must be fixed to the hand's root, not on a digit"
        )
    return wrist
