"""Robots: a serial chain (or a tree of chains) with its tip frames and joint box.

A :class:`Robot` holds the reduced Pinocchio model :func:`pinik.load_robot`
builds (:mod:`pinik.model.loading`): only the joints from ``base`` to ``tip``
move, every other joint is locked at its neutral value. Mimic joints on the
chain follow their leader (:mod:`pinik.model.mimic`); :meth:`Robot.urdf_q` gives
them back their entries.

The search works in *tangent* coordinates ``theta`` (one entry per degree of
freedom): a continuous joint is one angle there and two entries (cos, sin) in a
Pinocchio configuration ``q``. :meth:`Robot.q_from_theta` and
:meth:`Robot.theta_from_q` convert; every public result is a Pinocchio ``q``.
The joints' search ranges are read once, one record per joint
(:mod:`pinik.model.joints`).
"""

from __future__ import annotations

import copy
import functools
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from pinik.collision.selfpairs import self_pairs
from pinik.core.box import Box
from pinik.core.checks import check_number
from pinik.core.errors import InvalidArgumentError, PinikError
from pinik.model.chain import Chain
from pinik.model.families import KinematicFamily, find_family
from pinik.model.frames import find_frame
from pinik.model.joints import TWO_PI, JointRecord, joint_records
from pinik.model.mimic import CoupledModel, MimicJoint
from pinik.model.sources import URDFSource, build_geometry

if TYPE_CHECKING:
    from pinik.collision.model import Contact
    from pinik.collision.world import World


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
        """Read the chain's joints; derive the joint box and the maps between ``theta`` and ``q``.

        One :class:`~pinik.model.joints.JointRecord` per joint with a degree of
        freedom (:func:`~pinik.model.joints.joint_records`, which checks each
        joint's kind and range); :attr:`joint_names`, :attr:`lower`,
        :attr:`upper`, :attr:`periodic`, :attr:`prismatic`, ``continuous`` and
        ``center`` are their degrees of freedom in order. The index maps: an
        entry of ``theta`` held in ``q`` as itself is copied (``_plain_q`` from
        ``_plain_v``); an angle held as (cos, sin) (``_cont_v``) goes to
        ``_cos_q`` and ``_sin_q``. Then the mimic joints (:meth:`_setup_mimic`).

        Raises:
            UnsupportedJointError: a joint pinik cannot search.
            JointLimitError: a joint without a usable range.
        """
        records: tuple[JointRecord, ...] = joint_records(self.model)
        self.joint_names: tuple[str, ...] = tuple(n for r in records for n in r.coordinates)
        self.lower = np.array([x for r in records for x in r.lower], dtype=float)
        self.upper = np.array([x for r in records for x in r.upper], dtype=float)
        self.periodic = np.array([x for r in records for x in r.periodic], dtype=bool)
        self.continuous = np.array([x for r in records for x in r.continuous], dtype=bool)
        self.prismatic = np.array([x for r in records for x in r.prismatic], dtype=bool)
        self.center = np.where(self.continuous, 0.0, 0.5 * (self.lower + self.upper))
        plain = [pair for r in records for pair in r.plain]
        turns = [turn for r in records for turn in r.turns]
        self._plain_q = np.array([q for q, _ in plain], dtype=int)
        self._plain_v = np.array([v for _, v in plain], dtype=int)
        self._cos_q = np.array([c for c, _, _ in turns], dtype=int)
        self._sin_q = np.array([s for _, s, _ in turns], dtype=int)
        self._cont_v = np.array([v for _, _, v in turns], dtype=int)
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

    @functools.cached_property
    def kinematic_family(self) -> KinematicFamily:
        """What the chain's geometry allows (:mod:`pinik.model.families`).

        Where it has a closed form (``kinematic_family.closed_form``), pose targets
        are solved in closed form (:func:`pinik.solve`'s ``method``); ``str()`` of it
        says what was found, e.g. "spherical wrist, axes 2 ∥ 3" or "general (a
        prismatic joint)". A tree robot is ``"general"``.
        """
        if self.is_tree:
            return KinematicFamily("general", reason="a tree of several tips")
        return find_family(self.chain)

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
