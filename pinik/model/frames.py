"""Frames of a Pinocchio model by name: lookup, listing and the default tip.

A URDF may give a link and a joint the same name; :func:`find_frame` then takes
the link. :func:`frame_names` lists links and operational frames first, the
order error messages offer names in. :func:`default_tip` is the frame
:func:`pinik.load_robot` solves for when no tip is given.
"""

from __future__ import annotations

import pinocchio as pin

from pinik.core.errors import FrameNotFoundError, NoMovableJointError

_FRAME_PREFERENCE = (
    pin.FrameType.BODY,
    pin.FrameType.OP_FRAME,
    pin.FrameType.JOINT,
    pin.FrameType.FIXED_JOINT,
    pin.FrameType.SENSOR,
)


def frame_names(model: pin.Model) -> list[str]:
    """Frame names, links and operational frames first, then joint frames."""
    first = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
    frames = list(model.frames)[1:]
    return [f.name for f in frames if f.type in first] + [
        f.name for f in frames if f.type not in first
    ]


def find_frame(model: pin.Model, name: str, role: str = "frame") -> int:
    """Index of the frame called ``name``; links and operational frames win over joint frames.

    A URDF may give a link and a joint the same name (Baxter's ``left_hand``);
    Pinocchio then has two frames of that name, and ``model.getFrameId(name)``
    refuses to choose. Here the body (link) or operational frame is taken.

    Args:
        model: the Pinocchio model.
        name: the frame's name.
        role: what the frame is for, used in the error message ("tip frame", ...).

    Raises:
        FrameNotFoundError: no frame has that name (the message lists those that exist).
    """
    if isinstance(name, str):
        for kind in _FRAME_PREFERENCE:
            if model.existFrame(name, kind):
                return int(model.getFrameId(name, kind))
    raise FrameNotFoundError(str(name), frame_names(model), role)


def _frame_depth(model: pin.Model, fid: int) -> int:
    depth = 0
    while fid != 0 and depth < len(model.frames):
        fid = model.frames[fid].parentFrame
        depth += 1
    return depth


def default_tip(model: pin.Model, base_joint: int) -> str:
    """The deepest frame of the longest chain below ``base_joint``.

    Args:
        model: the Pinocchio model.
        base_joint: index of the joint the chain starts below (0: the world).

    Raises:
        NoMovableJointError: no joint moves below ``base_joint``.
    """
    best: tuple[int, int, int] | None = None
    for fid in range(1, len(model.frames)):
        joint = model.frames[fid].parentJoint
        support = list(model.supports[joint])
        if base_joint not in support:
            continue
        key = (len(support) - support.index(base_joint), _frame_depth(model, fid), fid)
        if best is None or key > best:
            best = key
    if best is None or best[0] <= 1:
        raise NoMovableJointError("the model has no movable joint below its base; nothing to solve")
    return model.frames[best[2]].name
