"""Robots: a URDF reduced to one serial chain, with its tip frame and joint box.

:func:`load_robot` accepts a shipped model name (``"paper_arm"``), an
example-robot-data name (``"ur5"``, ``"panda"``, ...), a path to a ``.urdf``
file, or URDF text. It builds the Pinocchio model with a fixed base, keeps the
joints on the path from ``base`` to ``tip`` and locks every other joint at its
neutral value (:func:`pinocchio.buildReducedModel`).

The search works in *tangent* coordinates ``theta`` (one entry per degree of
freedom): a continuous joint is one angle there and two entries (cos, sin) in a
Pinocchio configuration ``q``. :meth:`Robot.q_from_theta` and
:meth:`Robot.theta_from_q` convert; every public result is a Pinocchio ``q``.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import (
    FrameNotFoundError,
    InvalidArgumentError,
    InvalidURDFError,
    PinikError,
    UnknownRobotError,
    UnsupportedJointError,
)
from .resources import models_dir, shipped_names

TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class URDFSource:
    """Where a model came from, kept so geometry can be loaded later on demand."""

    label: str
    path: str | None = None
    text: str | None = None
    package_dirs: tuple[str, ...] = ()

    def read_text(self) -> str:
        """The URDF text (read from the file when the source is a path)."""
        if self.text is not None:
            return self.text
        assert self.path is not None
        return Path(self.path).read_text()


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


def resolve_source(source: str | os.PathLike[str]) -> URDFSource:
    """Tell what ``source`` names: URDF text, a file, a shipped model or an example-robot-data robot."""
    if isinstance(source, os.PathLike):
        source = os.fspath(source)
    if not isinstance(source, str) or not source.strip():
        raise InvalidArgumentError(
            f"robot source must be a name, a .urdf path or URDF text, not {source!r}"
        )
    text = source.strip()
    if text.startswith("<") or "<robot" in text:
        return URDFSource(label="URDF text", text=source)
    path = Path(text).expanduser()
    if path.suffix.lower() in (".urdf", ".xml") or os.sep in text:
        if not path.is_file():
            raise InvalidURDFError(str(path), "no such file")
        return URDFSource(label=str(path), path=str(path), package_dirs=(str(path.parent),))
    shipped = models_dir() / f"{text}.urdf"
    if shipped.is_file():
        return URDFSource(label=text, path=str(shipped), package_dirs=(str(models_dir()),))
    found = _example_robot_source(text)
    if found is not None:
        return found
    raise UnknownRobotError(text, shipped_names(), example_robot_names())


@contextlib.contextmanager
def _captured_stderr():
    """Capture what C++ code writes to file descriptor 2 (urdfdom prints its parse errors there)."""
    captured: list[str] = []
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        yield captured
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), fd)
        try:
            yield captured
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            tmp.seek(0)
            captured.append(tmp.read().decode(errors="replace"))


def build_model(src: URDFSource) -> pin.Model:
    """Pinocchio model of a URDF with a fixed base (no free-flyer root joint)."""
    try:
        with _captured_stderr() as log:
            if src.text is not None:
                return pin.buildModelFromXML(src.text)
            return pin.buildModelFromUrdf(src.path)
    except (RuntimeError, ValueError, OSError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        detail = " ".join(" ".join(log).split())
        if detail:
            detail = detail.split(" at line ")[0]
            reason = f"{reason} ({detail})"
        raise InvalidURDFError(src.label, reason) from None


def build_geometry(model: pin.Model, src: URDFSource | None, kind: str) -> pin.GeometryModel:
    """Visual or collision geometry of ``model`` from its URDF (empty without a source)."""
    if src is None:
        return pin.GeometryModel()
    gtype = pin.GeometryType.VISUAL if kind == "visual" else pin.GeometryType.COLLISION
    dirs = list(src.package_dirs)
    if src.text is not None:
        return pin.buildGeomFromUrdfString(model, src.text, gtype, package_dirs=dirs)
    return pin.buildGeomFromUrdf(model, src.path, gtype, package_dirs=dirs)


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
        raise PinikError("the model has no movable joint below its base; nothing to solve")
    return model.frames[best[2]].name


def frame_names(model: pin.Model) -> list[str]:
    """Frame names, links and operational frames first, then joint frames."""
    first = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
    frames = list(model.frames)[1:]
    return [f.name for f in frames if f.type in first] + [
        f.name for f in frames if f.type not in first
    ]


def _frame_id(model: pin.Model, name: str, role: str) -> int:
    if not isinstance(name, str) or not model.existFrame(name):
        raise FrameNotFoundError(str(name), frame_names(model), role)
    return model.getFrameId(name)


class Robot:
    """A serial chain: the reduced Pinocchio model, its tip frame and its joint box.

    Attributes:
        name: where the model came from (robot name, file or ``"URDF text"``).
        model: the reduced Pinocchio model; only the chain's joints move.
        data: a Pinocchio data object for ``model``.
        tip: name of the tip (end-effector) frame.
        tip_id: its frame index in ``model``.
        base: name of the frame targets are expressed in (``None``: the model's world).
        base_placement: placement of ``base`` in the world (identity without a base).
        lower, upper: the search box in tangent coordinates [rad or m], one entry per DoF.
        periodic: True for joints whose range is a full turn or more; these are compared modulo 2π.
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
    ) -> None:
        self.name = name
        self.model = model
        self.data = model.createData()
        self.tip = tip
        self.tip_id = _frame_id(model, tip, "tip frame")
        self.base = base
        self._source = source
        self._locked = locked
        self._reference = reference
        self._full_model = full_model
        pin.framesForwardKinematics(model, self.data, pin.neutral(model))
        if base is None:
            self.base_placement = pin.SE3.Identity()
        else:
            self.base_placement = self.data.oMf[_frame_id(model, base, "base frame")].copy()
        self._base_inv = self.base_placement.inverse()
        self._setup_joints()

    # ------------------------------------------------------------------ joints
    def _setup_joints(self) -> None:
        model = self.model
        names, lower, upper, periodic, continuous = [], [], [], [], []
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nv == 0:
                continue
            motion = np.asarray(data.joints[j].S).reshape(6, -1)
            kind = jm.shortname()
            if jm.nv != 1 or motion.shape != (6, 1):
                raise UnsupportedJointError(
                    f"joint {model.names[j]!r} is a {kind}; pinik searches revolute, "
                    "continuous and prismatic joints only"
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
            elif np.linalg.norm(angular) > 0.5:  # revolute
                if not (np.isfinite(lo) and np.isfinite(hi)) or hi - lo >= TWO_PI * 10:
                    lo, hi = -np.pi, np.pi
                if hi < lo:
                    raise PinikError(f"joint {model.names[j]!r} has lower limit above upper limit")
                lower.append(lo)
                upper.append(hi)
                periodic.append(hi - lo >= TWO_PI - 1e-9)
                continuous.append(False)
            elif np.linalg.norm(linear) > 0.5:  # prismatic
                if not (np.isfinite(lo) and np.isfinite(hi)) or hi < lo:
                    raise PinikError(
                        f"prismatic joint {model.names[j]!r} needs finite limits in the URDF"
                    )
                lower.append(lo)
                upper.append(hi)
                periodic.append(False)
                continuous.append(False)
            else:
                raise UnsupportedJointError(f"joint {model.names[j]!r} ({kind}) has no usable axis")
        self.joint_names: tuple[str, ...] = tuple(names)
        self.lower = np.array(lower, dtype=float)
        self.upper = np.array(upper, dtype=float)
        self.periodic = np.array(periodic, dtype=bool)
        self.continuous = np.array(continuous, dtype=bool)
        self.center = np.where(self.continuous, 0.0, 0.5 * (self.lower + self.upper))
        # Index maps between tangent coordinates theta and Pinocchio q.
        q_index, cos_index, sin_index, cont_v = [], [], [], []
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nv == 0:
                continue
            if jm.nq == 2:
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
        return f"Robot({self.name!r}, tip={self.tip!r}, dof={self.dof}, joints={list(self.joint_names)})"

    def __reduce__(self):
        # rebuilt from the model (Pinocchio models pickle); caches are recomputed
        return (
            _rebuild_robot,
            (
                self.model,
                self.tip,
                self.base,
                self.name,
                self._source,
                self._locked,
                self._reference,
                self._full_model,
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
        d = np.asarray(theta_b, dtype=float) - np.asarray(theta_a, dtype=float)
        d[..., self.periodic] = np.mod(d[..., self.periodic] + np.pi, TWO_PI) - np.pi
        return d

    def distance(self, theta_a: np.ndarray, theta_b: np.ndarray) -> np.ndarray:
        """Euclidean joint distance e_C, periodic joints compared modulo 2π."""
        return np.linalg.norm(self.joint_delta(theta_a, theta_b), axis=-1)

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

    def placement(self, q: np.ndarray) -> pin.SE3:
        """:meth:`fk` without the input checks (``q`` must be a float array of size nq)."""
        pin.forwardKinematics(self.model, self.data, q)
        placement = pin.updateFramePlacement(self.model, self.data, self.tip_id)
        if self.base is None:
            return placement.copy()
        return self._base_inv * placement

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Tip Jacobian (6 × dof), linear part at the tip, axes of the base frame."""
        q = self.check_q(q)
        J = pin.computeFrameJacobian(
            self.model, self.data, q, self.tip_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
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
    def chain(self):  # -> pinik.chain.Chain
        """Compiled-kernel description of the chain (see :mod:`pinik.chain`)."""
        from .chain import Chain

        return Chain.from_robot(self)

    @functools.cached_property
    def reach(self) -> float:
        """An upper bound on the distance from the first joint to the tip [m]."""
        chain = self.chain
        links = float(np.linalg.norm(chain.links[1:, 9:], axis=1).sum())
        strokes = np.maximum(np.abs(self.lower), np.abs(self.upper))[chain.axes[:, 3] > 0.5].sum()
        return links + float(strokes)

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
        model.addFrame(
            pin.Frame(
                name, tip.parentJoint, self.tip_id, tip.placement * offset, pin.FrameType.OP_FRAME
            )
        )
        return _rebuild_robot(model, name, self.base, self.name, self._source, self._locked,
                              self._reference, self._full_model)  # fmt: skip

    # ---------------------------------------------------------------- geometry
    def geometry(self, kind: str = "visual") -> pin.GeometryModel:
        """Visual or collision geometry of the reduced model (loaded on first use)."""
        if kind not in ("visual", "collision"):
            raise InvalidArgumentError("geometry kind must be 'visual' or 'collision'")
        cache = self.__dict__.setdefault("_geometry", {})
        if kind not in cache:
            cache[kind] = self._load_geometry(kind)
        return cache[kind]

    def _load_geometry(self, kind: str) -> pin.GeometryModel:
        full = self.full_model
        geom = build_geometry(full, self._source, kind)
        if self._locked and self._source is not None:
            _, geom = pin.buildReducedModel(full, geom, list(self._locked), self._reference)
        return geom


def _rebuild_robot(model, tip, base, name, source, locked, reference, full_model) -> Robot:
    return Robot(
        model,
        tip,
        base=base,
        name=name,
        source=source,
        locked=locked,
        reference=reference,
        full_model=full_model,
    )


def load_robot(
    source: str | os.PathLike[str], tip: str | None = None, base: str | None = None
) -> Robot:
    """Load a robot as one serial chain.

    Args:
        source: a shipped model name (``"paper_arm"``), an example-robot-data name
            (``"ur5"``, ``"panda"``, ...), a path to a ``.urdf`` file, or URDF text.
        tip: the end-effector frame. Default: the deepest frame of the longest chain.
        base: the frame targets are expressed in; it must lie on the path to ``tip``.
            Joints upstream of it are locked. Default: the model's world frame.

    Returns:
        A :class:`Robot` whose model keeps only the joints from ``base`` to ``tip``;
        every other joint is locked at its neutral value.

    Raises:
        UnknownRobotError: ``source`` is no known name, file or URDF text.
        InvalidURDFError: the file cannot be read or parsed.
        FrameNotFoundError: ``tip`` or ``base`` is not a frame of the model.
    """
    src = resolve_source(source)
    full = build_model(src)
    if full.nv == 0:
        raise PinikError(f"{src.label} has no movable joint; nothing to solve")
    base_joint = 0
    if base is not None:
        base_joint = full.frames[_frame_id(full, base, "base frame")].parentJoint
    if tip is None:
        tip = _default_tip(full, base_joint)
    tip_joint = full.frames[_frame_id(full, tip, "tip frame")].parentJoint
    support = list(full.supports[tip_joint])
    if base_joint not in support:
        raise PinikError(
            f"base {base!r} is not on the path from the root to tip {tip!r}; "
            f"choose a base among the tip's ancestors"
        )
    keep = set(support[support.index(base_joint) + 1 :])
    if not any(full.joints[j].nv for j in keep):
        raise PinikError(f"no movable joint between base {base or 'world'!r} and tip {tip!r}")
    locked = tuple(j for j in range(1, full.njoints) if j not in keep)
    reference = pin.neutral(full)
    model = pin.buildReducedModel(full, list(locked), reference) if locked else full
    return Robot(
        model,
        tip,
        base=base,
        name=src.label,
        source=src,
        locked=locked,
        reference=reference,
        full_model=full,
    )
