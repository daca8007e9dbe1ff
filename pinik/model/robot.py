"""Robots: a URDF reduced to one serial chain, with its tip frame and joint box.

:func:`load_robot` accepts a shipped model name (``"paper_arm"``), an
example-robot-data name (``"ur5"``, ``"panda"``, ...), a path to a URDF, MJCF
or ``.xacro`` file, URDF or MJCF text, a ``pinocchio.Model`` or a
``pinocchio.RobotWrapper`` (reading descriptions: :mod:`pinik.model.sources`). It
builds the Pinocchio model with a fixed base, keeps the joints on the path from
``base`` to ``tip`` and locks every other joint at its neutral value
(:func:`pinocchio.buildReducedModel`). Mimic joints on the chain follow their
leader (:mod:`pinik.model.mimic`); :meth:`Robot.urdf_q` gives them back their entries.

The search works in *tangent* coordinates ``theta`` (one entry per degree of
freedom): a continuous joint is one angle there and two entries (cos, sin) in a
Pinocchio configuration ``q``. :meth:`Robot.q_from_theta` and
:meth:`Robot.theta_from_q` convert; every public result is a Pinocchio ``q``.
"""

from __future__ import annotations

import copy
import functools
import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from pinik.collision.selfpairs import read_srdf, self_pairs, srdf_beside
from pinik.core.box import Box
from pinik.core.checks import check_number
from pinik.core.errors import (
    FrameNotFoundError,
    FrameNotOnPathError,
    InvalidArgumentError,
    InvalidURDFError,
    JointLimitError,
    NoMovableJointError,
    PinikError,
    PinikWarning,
    UnknownRobotError,
    UnsupportedJointError,
)
from pinik.core.resources import models_dir, shipped_names
from pinik.model import sources
from pinik.model.chain import Chain, joint_motion
from pinik.model.mimic import CoupledModel, MimicJoint, held_configuration
from pinik.model.mimic import couple as couple_mimic
from pinik.model.mimic import leaders as mimic_leaders
from pinik.model.sources import URDFSource, build_geometry, read_description

if TYPE_CHECKING:
    from pinik.collision.model import Contact
    from pinik.collision.world import World

TWO_PI = 2.0 * np.pi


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
    shipped = models_dir() / f"{text}.urdf"
    if shipped.is_file():
        return URDFSource(label=text, path=str(shipped), package_dirs=(str(models_dir()),))
    found = _example_robot_source(text)
    if found is not None:
        return found
    raise UnknownRobotError(text, shipped_names(), example_robot_names())


def _frame_depth(model: pin.Model, fid: int) -> int:
    depth = 0
    while fid != 0 and depth < len(model.frames):
        fid = model.frames[fid].parentFrame
        depth += 1
    return depth


def _default_tip(model: pin.Model, base_joint: int) -> str:
    """The deepest frame of the longest chain below ``base_joint``."""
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


def frame_names(model: pin.Model) -> list[str]:
    """Frame names, links and operational frames first, then joint frames."""
    first = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
    frames = list(model.frames)[1:]
    return [f.name for f in frames if f.type in first] + [
        f.name for f in frames if f.type not in first
    ]


_FRAME_PREFERENCE = (
    pin.FrameType.BODY,
    pin.FrameType.OP_FRAME,
    pin.FrameType.JOINT,
    pin.FrameType.FIXED_JOINT,
    pin.FrameType.SENSOR,
)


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


def _joint_range(name: str, lo: float, hi: float, prismatic: bool) -> tuple[float, float]:
    """The search range of a revolute or prismatic joint from its URDF limits."""
    kind = "prismatic joint" if prismatic else "joint"
    if np.isfinite(lo) and np.isfinite(hi) and hi < lo:
        raise JointLimitError(
            f"{kind} {name!r} has its lower limit {lo:g} above its upper limit {hi:g}"
        )
    if prismatic:
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise JointLimitError(f"prismatic joint {name!r} needs finite limits in the URDF")
        return lo, hi
    if not (np.isfinite(lo) and np.isfinite(hi)) or hi - lo >= TWO_PI * 10:
        return -np.pi, np.pi
    return lo, hi


class Robot:
    """A serial chain: the reduced Pinocchio model, its tip frame and its joint box.

    Attributes:
        name: where the model came from (robot name, file or ``"URDF text"``).
        model: the reduced Pinocchio model; only the chain's joints move.
        data: a Pinocchio data object for ``model``.
        tip: name of the tip (end-effector) frame (the first of ``tips``).
        tip_id: its frame index in ``model``.
        tips: every tip frame the model was reduced for (one name for a serial
            chain; several for a tree, e.g. both grippers of a dual-arm robot).
        base: name of the frame targets are expressed in (``None``: the model's world).
        base_placement: placement of ``base`` in the world (identity without a base).
        lower, upper: the search box in tangent coordinates [rad or m], one entry per DoF.
        periodic: True for joints whose range is a full turn or more; these are compared modulo 2π.
        prismatic: True for joints that slide (their entries are lengths [m]), one per DoF.
        mimic: the chain's mimic joints (followers), each tied to a degree of freedom;
            they have no entry in ``q`` (see :meth:`urdf_q`).
    """

    def __init__(
        self,
        model: pin.Model,
        tip: str,
        *,
        base: str | None = None,
        name: str = "robot",
        source: URDFSource | None = None,
        locked: tuple[int, ...] = (),
        reference: np.ndarray | None = None,
        full_model: pin.Model | None = None,
        urdf_model: pin.Model | None = None,
        geometry: dict[str, pin.GeometryModel] | None = None,
        srdf: Path | None = None,
        tips: tuple[str, ...] | None = None,
    ) -> None:
        self.name = name
        self.model = model
        self.data = model.createData()
        self.tip = tip
        self.tip_id = find_frame(model, tip, "tip frame")
        self.tips: tuple[str, ...] = (tip,) if tips is None else tuple(tips)
        for other in self.tips:
            find_frame(model, other, "tip frame")
        self.base = base
        self._source = source
        self._locked = locked
        self._reference = reference
        self._full_model = full_model
        self._urdf_model = urdf_model
        self._full_geometry = geometry
        self._geometry: dict[str, pin.GeometryModel] = {}  # loaded on first use, by kind
        self._srdf = srdf
        self._self_pairs: list[tuple[int, int]] | None = None  # computed on first use
        pin.framesForwardKinematics(model, self.data, pin.neutral(model))
        if base is None:
            self.base_placement = pin.SE3.Identity()
        else:
            self.base_placement = self.data.oMf[find_frame(model, base, "base frame")].copy()
        self._base_inv = self.base_placement.inverse()
        self._setup_joints()

    # ------------------------------------------------------------------ joints
    def _setup_joints(self) -> None:
        model = self.model
        names, lower, upper, periodic, continuous, slides = [], [], [], [], [], []
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nv == 0:
                continue
            motion = joint_motion(data, j)
            kind = jm.shortname()
            if kind == "JointModelPlanar":
                # a mobile base: x and y [m] in the parent's plane, then the yaw [rad]
                q0 = jm.idx_q
                for axis in range(2):
                    lo = float(model.lowerPositionLimit[q0 + axis])
                    hi = float(model.upperPositionLimit[q0 + axis])
                    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                        raise JointLimitError(
                            f"planar joint {model.names[j]!r} has no box for its x and y; give "
                            "load_robot(..., base_box=((x_min, y_min), (x_max, y_max))) [m]"
                        )
                    names.append(f"{model.names[j]}_{'xy'[axis]}")
                    lower.append(lo)
                    upper.append(hi)
                    periodic.append(False)
                    continuous.append(False)
                    slides.append(True)
                names.append(f"{model.names[j]}_yaw")
                lower.append(-np.pi)
                upper.append(np.pi)
                periodic.append(True)
                continuous.append(True)
                slides.append(False)
                continue
            if jm.nv != 1 or motion.shape != (6, 1):
                raise UnsupportedJointError(
                    f"joint {model.names[j]!r} is a {kind}; pinik searches revolute, "
                    "continuous, prismatic and planar joints only"
                )
            linear, angular = motion[:3, 0], motion[3:, 0]
            lo = float(model.lowerPositionLimit[jm.idx_q])
            hi = float(model.upperPositionLimit[jm.idx_q])
            names.append(model.names[j])
            if jm.nq == 2:  # continuous: q = (cos, sin)
                lower.append(-np.pi)
                upper.append(np.pi)
                periodic.append(True)
                continuous.append(True)
                slides.append(False)
            elif np.linalg.norm(angular) > 0.5 or np.linalg.norm(linear) > 0.5:
                prismatic = np.linalg.norm(angular) <= 0.5
                lo, hi = _joint_range(model.names[j], lo, hi, bool(prismatic))
                lower.append(lo)
                upper.append(hi)
                periodic.append(not prismatic and hi - lo >= TWO_PI - 1e-9)
                continuous.append(False)
                slides.append(bool(prismatic))
            else:
                raise UnsupportedJointError(f"joint {model.names[j]!r} ({kind}) has no usable axis")
        self.joint_names: tuple[str, ...] = tuple(names)
        self.lower = np.array(lower, dtype=float)
        self.upper = np.array(upper, dtype=float)
        self.periodic = np.array(periodic, dtype=bool)
        self.continuous = np.array(continuous, dtype=bool)
        self.prismatic = np.array(slides, dtype=bool)
        self.center = np.where(self.continuous, 0.0, 0.5 * (self.lower + self.upper))
        # Index maps between tangent coordinates theta and Pinocchio q.
        q_index, cos_index, sin_index, cont_v = [], [], [], []
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nv == 0:
                continue
            if jm.shortname() == "JointModelPlanar":  # q = (x, y, cos, sin), theta = (x, y, yaw)
                q_index += [(jm.idx_q, jm.idx_v), (jm.idx_q + 1, jm.idx_v + 1)]
                cos_index.append(jm.idx_q + 2)
                sin_index.append(jm.idx_q + 3)
                cont_v.append(jm.idx_v + 2)
            elif jm.nq == 2:
                cos_index.append(jm.idx_q)
                sin_index.append(jm.idx_q + 1)
                cont_v.append(jm.idx_v)
            else:
                q_index.append((jm.idx_q, jm.idx_v))
        self._plain_q = np.array([a for a, _ in q_index], dtype=int)
        self._plain_v = np.array([b for _, b in q_index], dtype=int)
        self._cos_q = np.array(cos_index, dtype=int)
        self._sin_q = np.array(sin_index, dtype=int)
        self._cont_v = np.array(cont_v, dtype=int)
        self._setup_mimic()

    def _setup_mimic(self) -> None:
        """Followers of the model's mimic joints, and the map from ``q`` to :meth:`urdf_q`."""
        model = self.model
        mimic, source, scale, offset, names = [], [], [], [], []
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.shortname() == "JointModelMimic":
                inner = jm.extract()
                leader = next(
                    k
                    for k in range(1, model.njoints)
                    if model.joints[k].nv and model.joints[k].idx_q == inner.idx_q
                )
                mimic.append(
                    MimicJoint(
                        model.names[j],
                        model.names[leader],
                        float(inner.scaling),
                        float(inner.offset),
                    )
                )
                source.append(inner.idx_q)
                scale.append(inner.scaling)
                offset.append(inner.offset)
                names.append(model.names[j])
                continue
            if jm.nq == 0:
                continue
            source.extend(range(jm.idx_q, jm.idx_q + jm.nq))
            scale.extend([1.0] * jm.nq)
            offset.extend([0.0] * jm.nq)
            names.append(model.names[j])
        self.mimic: tuple[MimicJoint, ...] = tuple(mimic)
        self.urdf_joint_names: tuple[str, ...] = tuple(names)
        """Names of the joints of :attr:`urdf_model`, in the order of :meth:`urdf_q`."""
        self._urdf_source = np.array(source, dtype=int)
        self._urdf_scale = np.array(scale, dtype=float)
        self._urdf_offset = np.array(offset, dtype=float)

    def urdf_q(self, q: np.ndarray) -> np.ndarray:
        """The configuration with one entry per URDF joint, mimic followers included.

        A mimic follower is no degree of freedom: it has no entry in ``q``. This
        adds it back, as ``multiplier * q_leader + offset``, so the result is a
        configuration of :attr:`urdf_model` (the same chain, built without mimic
        coupling). Without mimic joints on the chain it is ``q`` itself.

        Args:
            q: configuration(s) of :attr:`model`, shape (nq,) or (n, nq).

        Returns:
            Configuration(s) of :attr:`urdf_model`, shape (nq + len(mimic),) or (n, ...).
        """
        q = np.asarray(q, dtype=float)
        if q.shape[-1] != self.nq:
            raise InvalidArgumentError(
                f"configuration has {q.shape[-1]} entries; {self.name} needs nq={self.nq}"
            )
        if not self.mimic:
            return q.copy()
        return q[..., self._urdf_source] * self._urdf_scale + self._urdf_offset

    @property
    def urdf_model(self) -> pin.Model | None:
        """The reduced model without mimic coupling: every follower is a joint of its own.

        Its configurations are those of :meth:`urdf_q`. It is :attr:`model` when the
        chain has no mimic joint, and ``None`` when the robot was made from a
        Pinocchio model that already had mimic joints.
        """
        if not self.mimic:
            return self.model
        return self._urdf_model

    @property
    def urdf_path(self) -> Path | None:
        """The file the robot was loaded from (URDF, MJCF or xacro); None for text or a model."""
        if self._source is None or self._source.path is None:
            return None
        return Path(self._source.path)

    @property
    def nq(self) -> int:
        """Size of a Pinocchio configuration ``q``."""
        return int(self.model.nq)

    @property
    def dof(self) -> int:
        """Number of degrees of freedom (size of ``theta``), the paper's M."""
        return int(self.model.nv)

    @property
    def full_model(self) -> pin.Model:
        """The unreduced model (all joints of the URDF)."""
        return self._full_model if self._full_model is not None else self.model

    def __repr__(self) -> str:
        joints = list(self.joint_names)
        return f"Robot({self.name!r}, tip={self.tip!r}, dof={self.dof}, joints={joints})"

    def __reduce__(self):
        # rebuilt from the model (Pinocchio models pickle); caches are recomputed
        model: pin.Model | CoupledModel = self.model
        if self.mimic:  # Pinocchio 4.1 pickles mimic joints wrongly: couple again on loading
            if self._urdf_model is None:
                raise PinikError(
                    f"{self.name}: a robot made from a Pinocchio model with mimic joints cannot "
                    "be pickled (Pinocchio 4.1 pickles mimic joints wrongly); load it from its URDF"
                )
            ranges = tuple(
                (
                    m.leader,
                    (
                        float(self.model.lowerPositionLimit[k]),
                        float(self.model.upperPositionLimit[k]),
                    ),
                )
                for m in self.mimic
                for k in [self.model.joints[self.model.getJointId(m.leader)].idx_q]
            )
            model = CoupledModel(self._urdf_model, self.mimic, ranges)
        return (
            _rebuild_robot,
            (
                model,
                self.tip,
                self.base,
                self.name,
                self._source,
                self._locked,
                self._reference,
                self._full_model,
                self._urdf_model,
                self._full_geometry,
                self._srdf,
                self.tips,
            ),
        )

    # ----------------------------------------------------- coordinate changes
    def q_from_theta(self, theta: np.ndarray) -> np.ndarray:
        """Pinocchio configuration(s) from tangent coordinates; accepts (dof,) or (n, dof)."""
        theta = np.asarray(theta, dtype=float)
        if not self._cont_v.size:
            return theta.copy()
        q = np.empty(theta.shape[:-1] + (self.nq,))
        q[..., self._plain_q] = theta[..., self._plain_v]
        if self._cont_v.size:
            ang = theta[..., self._cont_v]
            q[..., self._cos_q] = np.cos(ang)
            q[..., self._sin_q] = np.sin(ang)
        return q

    def theta_from_q(self, q: np.ndarray) -> np.ndarray:
        """Tangent coordinates from Pinocchio configuration(s); accepts (nq,) or (n, nq)."""
        q = np.asarray(q, dtype=float)
        if q.shape[-1] != self.nq:
            raise InvalidArgumentError(
                f"configuration has {q.shape[-1]} entries; {self.name} needs nq={self.nq}"
            )
        theta = np.empty(q.shape[:-1] + (self.dof,))
        theta[..., self._plain_v] = q[..., self._plain_q]
        if self._cont_v.size:
            theta[..., self._cont_v] = np.arctan2(q[..., self._sin_q], q[..., self._cos_q])
        return theta

    def angles(self, q: np.ndarray) -> np.ndarray:
        """One joint value per degree of freedom, beside the Pinocchio ``q``.

        The angle [rad] of each revolute joint, the position [m] of each
        prismatic one, and for a continuous joint (two entries cos, sin in ``q``)
        its angle ``atan2(sin, cos)`` in (−π, π]; a planar base gives x, y [m] and
        its yaw [rad]. The order is :attr:`joint_names`; these are the
        coordinates the search runs in. :meth:`q_from_angles` is the inverse.

        Args:
            q: a configuration (nq,) or several (n, nq).

        Returns:
            (dof,) or (n, dof) joint values.

        Raises:
            InvalidArgumentError: ``q`` of another size.
        """
        q = np.asarray(q, dtype=float)
        if not self._cont_v.size and q.shape[-1:] == (self.nq,):
            return q.copy()  # one entry per joint, in the same order
        return self.theta_from_q(q)

    def angles_of_theta(self, theta: np.ndarray) -> np.ndarray:
        """:meth:`angles` of the configuration at search coordinates ``theta``, without ``q``.

        The same values (to rounding): ``theta`` itself, each continuous joint's
        angle wrapped into [−π, π). The solvers use it for the angles of their
        answers, whose coordinates they have.

        Args:
            theta: search coordinates (dof,) or (n, dof).
        """
        theta = np.array(theta, dtype=float)
        if not self._cont_v.size:
            return theta
        if theta.ndim == 1:  # one answer: a few floats, cheaper than numpy's indexing
            for j in self._cont_v.tolist():
                theta[j] = (theta[j] + math.pi) % (2.0 * math.pi) - math.pi
            return theta
        turn = theta[..., self._cont_v]
        theta[..., self._cont_v] = np.mod(turn + np.pi, 2.0 * np.pi) - np.pi
        return theta

    def q_from_angles(self, angles: np.ndarray) -> np.ndarray:
        """The Pinocchio configuration(s) of joint values from :meth:`angles`.

        Args:
            angles: joint values (dof,) or (n, dof) [rad or m].

        Raises:
            InvalidArgumentError: ``angles`` of another size.
        """
        angles = np.asarray(angles, dtype=float)
        if angles.shape[-1:] != (self.dof,):
            raise InvalidArgumentError(
                f"angles have {angles.shape[-1:] or 'no'} entries; {self.name} has dof={self.dof} "
                f"({', '.join(self.joint_names)})"
            )
        return self.q_from_theta(angles)

    def wrap(self, theta: np.ndarray) -> np.ndarray:
        """Periodic joints moved into one turn around the centre of their range."""
        theta = np.array(theta, dtype=float)
        c = self.center[self.periodic]
        theta[..., self.periodic] = (
            c + np.mod(theta[..., self.periodic] - c + np.pi, TWO_PI) - np.pi
        )
        return theta

    def joint_delta(self, theta_a: np.ndarray, theta_b: np.ndarray) -> np.ndarray:
        """Per-joint difference ``b - a``, periodic joints taken the short way round."""
        return self.box.delta(theta_a, theta_b)

    def distance(self, theta_a: np.ndarray, theta_b: np.ndarray) -> np.ndarray:
        """Euclidean joint distance e_C, periodic joints compared modulo 2π."""
        return self.box.distance(theta_a, theta_b)

    @functools.cached_property
    def box(self) -> Box:
        """The joint box (``lower``, ``upper``, ``periodic``, ``center``) as a search box."""
        return Box(self.lower, self.upper, self.periodic, self.center)

    # -------------------------------------------------------------- kinematics
    def check_q(self, q: np.ndarray) -> np.ndarray:
        """``q`` as a float array, checked for shape (nq,) and finite entries."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise InvalidArgumentError(
                f"configuration has shape {q.shape}; {self.name} needs ({self.nq},)"
            )
        if not np.all(np.isfinite(q)):
            raise InvalidArgumentError("configuration contains NaN or infinite entries")
        return q

    def fk(self, q: np.ndarray) -> pin.SE3:
        """Placement of the tip frame in the base frame for configuration ``q``."""
        return self.placement(self.check_q(q))

    def placement(self, q: np.ndarray, fid: int | None = None) -> pin.SE3:
        """:meth:`fk` without the input checks (``q`` must be a float array of size nq).

        ``fid``: another frame's index (:meth:`frame_id`); default the tip.
        """
        pin.forwardKinematics(self.model, self.data, q)
        fid = self.tip_id if fid is None else fid
        placement = pin.updateFramePlacement(self.model, self.data, fid)
        if self.base is None:
            return placement.copy()
        return self._base_inv * placement

    def jacobian(self, q: np.ndarray, fid: int | None = None) -> np.ndarray:
        """Tip Jacobian (6 × dof), linear part at the tip, axes of the base frame.

        ``fid``: another frame's index (:meth:`frame_id`); default the tip.
        """
        q = self.check_q(q)
        fid = self.tip_id if fid is None else fid
        J = pin.computeFrameJacobian(
            self.model, self.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        R = self._base_inv.rotation
        return np.vstack([R @ J[:3], R @ J[3:]])

    def neutral(self) -> np.ndarray:
        """The neutral configuration, moved into the joint box where needed."""
        theta = np.clip(self.theta_from_q(pin.neutral(self.model)), self.lower, self.upper)
        return self.q_from_theta(theta)

    def random_configuration(self, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """A configuration drawn uniformly from the joint box."""
        rng = np.random.default_rng(rng)
        return self.q_from_theta(rng.uniform(self.lower, self.upper))

    @functools.cached_property
    def chain(self) -> Chain:
        """Compiled-kernel description of the chain to :attr:`tip` (:mod:`pinik.model.chain`)."""
        if self.is_tree:
            return self.frame_chain(self.tip)
        return Chain.from_model(self.model, self.tip_id, self.base_placement, self.box)

    @property
    def is_tree(self) -> bool:
        """The robot was loaded with several tips: some of its joints do not move :attr:`tip`."""
        return len(self.tips) > 1

    def frame_chain(self, frame: str) -> Chain:
        """The serial chain from the base to any frame of the model, over the whole joint box.

        Its ``theta`` is the robot's (every degree of freedom); joints that do not
        move ``frame`` have zero Jacobian columns. Tree robots solve target sets
        with one such chain per frame (:func:`pinik.solve` with a mapping).

        Raises:
            FrameNotFoundError: no frame of that name.
        """
        cache = self.__dict__.setdefault("_frame_chains", {})
        if frame not in cache:
            cache[frame] = Chain.from_model(
                self.model,
                self.frame_id(frame, "target frame"),
                self.base_placement,
                self.box,
                whole=False,
            )
        return cache[frame]

    def frame_id(self, frame: str, role: str = "frame") -> int:
        """A frame's index in :attr:`model` (:func:`find_frame`, kept once looked up).

        Raises:
            FrameNotFoundError: no frame of that name (the message calls it ``role``).
        """
        ids = self.__dict__.setdefault("_frame_ids", {})
        if frame not in ids:
            ids[frame] = find_frame(self.model, frame, role)
        return ids[frame]

    def frame_placement(self, q: np.ndarray, frame: str) -> pin.SE3:
        """Placement of any frame of the model in the base frame at configuration ``q``."""
        return self.placement(self.check_q(q), self.frame_id(frame))

    def frame_jacobian(self, q: np.ndarray, frame: str) -> np.ndarray:
        """A frame's Jacobian (6 × nv), linear part at the frame, axes of the base frame."""
        return self.jacobian(q, self.frame_id(frame))

    @functools.cached_property
    def reach(self) -> float:
        """An upper bound on the distance from the first joint to the tip [m]."""
        chain = self.chain
        return float(chain.link_lengths.sum() + chain.strokes(self.lower, self.upper).sum())

    def with_tool(self, offset: pin.SE3, name: str = "tool_point") -> Robot:
        """The same chain with a new tip frame at ``offset`` in the current tip frame.

        Useful for a tool or a held object: targets then address that frame.
        """
        if not isinstance(offset, pin.SE3):
            raise InvalidArgumentError("offset must be a pinocchio.SE3")
        model = pin.Model(self.model)
        tip = model.frames[self.tip_id]
        if model.existFrame(name):
            raise InvalidArgumentError(f"the model already has a frame named {name!r}")
        frame = pin.Frame(
            name, tip.parentJoint, self.tip_id, tip.placement * offset, pin.FrameType.OP_FRAME
        )
        model.addFrame(frame)
        urdf_model = self._urdf_model
        if urdf_model is not None:
            urdf_model = pin.Model(urdf_model)
            urdf_model.addFrame(frame)
        return _rebuild_robot(
            model,
            name,
            self.base,
            self.name,
            self._source,
            self._locked,
            self._reference,
            self._full_model,
            urdf_model,
            self._full_geometry,
            self._srdf,
        )

    # -------------------------------------------------------------- collisions
    def collisions(
        self,
        q: np.ndarray,
        world: World | None = None,
        *,
        margin: float = 0.0,
        self_collision: bool = True,
    ) -> list[Contact]:
        """The pairs of shapes closer than ``margin`` [m] at ``q``, closest first.

        Checks the robot's collision geometry against ``world`` (obstacles in the
        frame targets are given in) and, with ``self_collision``, against itself
        (the pairs of :meth:`self_collision_pairs`). Meshes are measured by their
        convex hulls (see :mod:`pinik.ik.collisionproblem`).

        Raises:
            NoCollisionGeometryError: the robot has no collision geometry.
        """
        from pinik.collision.model import collision_model

        q = self.check_q(q)
        margin = check_number(margin, "margin", minimum=0.0, strict=False)
        return collision_model(self, world, self_collision).contacts(q, margin)

    def clearance(
        self, q: np.ndarray, world: World | None = None, *, self_collision: bool = True
    ) -> float:
        """Smallest signed distance [m] of the robot to ``world`` and (by default) itself at ``q``.

        Negative: the deepest penetration. ``inf`` when nothing is checked.
        """
        from pinik.collision.model import collision_model

        q = self.check_q(q)
        return collision_model(self, world, self_collision).clearance(q)

    # ---------------------------------------------------------------- geometry
    def geometry(self, kind: str = "visual") -> pin.GeometryModel:
        """Visual or collision geometry of the reduced model (loaded on first use)."""
        if kind not in ("visual", "collision"):
            raise InvalidArgumentError("geometry kind must be 'visual' or 'collision'")
        if kind not in self._geometry:
            self._geometry[kind] = self._load_geometry(kind)
        return self._geometry[kind]

    def _load_geometry(self, kind: str) -> pin.GeometryModel:
        full = self.full_model
        if self._full_geometry is not None:
            given = self._full_geometry.get(kind)
            geom = pin.GeometryModel() if given is None else given.copy()
        else:
            geom = build_geometry(full, self._source, kind)
        if self._locked and geom.ngeoms:
            _, geom = pin.buildReducedModel(full, geom, list(self._locked), self._reference)
        return geom

    # ---------------------------------------------------------- self-collision
    @property
    def srdf(self) -> Path | None:
        """The SRDF whose ``<disable_collisions>`` apply: the one given, or the one beside the URDF.

        ``None`` when none was given and none ships with the model (see
        :func:`pinik.collision.selfpairs.srdf_beside`); the pairs are then computed.
        """
        return self._srdf

    @property
    def has_collision_geometry(self) -> bool:
        """True when a link that moves (on a joint of the chain) has collision geometry."""
        return any(o.parentJoint > 0 for o in self.geometry("collision").geometryObjects)

    def with_capsules(self, radius: float = 0.04) -> Robot:
        """This robot with capsules of ``radius`` [m] along its links as collision geometry.

        For robots whose URDF has no collision geometry (see
        :func:`pinik.collision.model.link_capsules`); its self-collision pairs are then
        computed (no SRDF applies to capsules). The capsules stay with this
        object: a copy sent to another process has the URDF's geometry again.
        """
        from pinik.collision.model import link_capsules

        robot = copy.copy(self)
        robot.data = self.model.createData()
        robot._geometry = {**self._geometry, "collision": link_capsules(self, radius)}
        robot._srdf = None
        robot._self_pairs = None
        return robot

    def self_collision_pairs(self) -> list[tuple[int, int]]:
        """The pairs of collision geometries a self-collision check looks at.

        With an SRDF (:attr:`srdf`), all pairs minus its ``<disable_collisions>``
        (:func:`pinik.collision.selfpairs.srdf_pairs`) and minus pairs in collision in
        nearly every configuration (with a warning); without one, or with one
        that disables no pair, the pairs computed as MoveIt's setup assistant
        does (:func:`pinik.collision.selfpairs.computed_pairs`). See
        :func:`pinik.collision.selfpairs.self_pairs`; the answer is cached on disk. Pairs
        on the same joint are never checked. Computed on the first call and kept.

        Returns:
            ``(first, second)`` indices into ``geometry("collision")``, ``first < second``.

        Raises:
            InvalidSRDFError: the SRDF cannot be read or is for another robot.

        Warns:
            PinikWarning: the SRDF leaves pairs that are always in collision.
        """
        if self._self_pairs is None:
            self._self_pairs = self_pairs(self.model, self.geometry("collision"), self._srdf)
        return list(self._self_pairs)


def _rebuild_robot(
    model,
    tip,
    base,
    name,
    source,
    locked,
    reference,
    full_model,
    urdf_model=None,
    geometry=None,
    srdf=None,
    tips=None,
) -> Robot:
    if isinstance(model, CoupledModel):
        model = model.build()
    return Robot(
        model,
        tip,
        base=base,
        name=name,
        source=source,
        locked=locked,
        reference=reference,
        full_model=full_model,
        urdf_model=urdf_model,
        geometry=geometry,
        srdf=srdf,
        tips=tips,
    )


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
            tip = _default_tip(model, base_joint)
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


def _reduce(
    full: _Full, keep: set[int]
) -> tuple[pin.Model, pin.Model, tuple[int, ...], np.ndarray]:
    """The chain model (mimic-coupled), the same uncoupled, the locked joints and their values."""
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
    return coupled, reduced, locked, reference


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
            (``"ur5"``, ``"panda"``, ...), a path to a URDF, MJCF (MuJoCo XML,
            told by its ``<mujoco>`` root) or ``.xacro`` file (needs the
            ``xacro`` package), URDF or MJCF text, a ``pinocchio.Model``, or a
            ``pinocchio.RobotWrapper`` (what ``example_robot_data.load`` returns;
            its geometry comes along, a free-flyer root is held fixed).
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
    names = _tip_names(tip, tips)
    found, keep = _chain_joints(full, names, base, mobile=base_box is not None)
    tip = found[0]
    _check_unlimited(full, keep)
    model, reduced, locked, reference = _reduce(full, keep)
    if base_box is not None:
        model, reduced = _with_base_box(model, reduced, base_box)
    return Robot(
        model,
        tip,
        base=base,
        name=full.label,
        source=full.source,
        locked=locked,
        reference=reference,
        full_model=full.model,
        urdf_model=reduced if model is not reduced else None,
        geometry=full.geometry,
        srdf=srdf_path,
        tips=tuple(found) if tips is not None else None,
    )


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
