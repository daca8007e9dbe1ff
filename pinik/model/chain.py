"""A serial chain as the compiled kernels see it, read off its Pinocchio model.

The global search evaluates thousands of configurations and runs hundreds of
Levenberg-Marquardt iterations per target; one Pinocchio call from Python costs
about a microsecond, so the inner loops run in numba-compiled code
(:mod:`pinik.kernels`) on arrays read off the reduced Pinocchio model:

* each joint's placement in its parent (``model.jointPlacements``),
* each joint's axis (its motion subspace ``S`` at the neutral configuration),
* each joint's coupling to the search coordinates: a mimic joint
  (``pinocchio.JointModelMimic``) moves by ``scaling * theta[leader] + offset``,
* the tip frame's placement in the last joint.

Nothing here is a second kinematic model: :meth:`Chain.from_model` reads every
number from Pinocchio, and the tests hold forward kinematics, Jacobians and
residuals to Pinocchio's own values. The arrays' layouts are in
:mod:`pinik.kernels.layout`; outside :mod:`pinik.kernels` they are read
through the named views of :class:`Chain`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pinik.core.box import Box
from pinik.kernels import box_array
from pinik.kernels.layout import (
    AXIS_COLUMN,
    AXIS_OFFSET,
    AXIS_PRISMATIC,
    AXIS_SCALING,
    AXIS_SIZE,
    LINK_SIZE,
    LINK_TRANSLATION,
)
from pinik.model.reach import ReachBound, reach_bound


@dataclass(frozen=True)
class Chain:
    """Arrays describing a serial chain for the compiled kernels.

    Attributes:
        links: joint and tip placements, see :mod:`pinik.kernels.layout`.
        axes: joint axes and their couplings to the degrees of freedom.
        box: the joint box in the kernels' layout.
        search_box: the same joint box as a :class:`pinik.core.box.Box`.
    """

    links: np.ndarray
    axes: np.ndarray
    box: np.ndarray
    search_box: Box

    @property
    def dof(self) -> int:
        """Number of degrees of freedom (entries of ``theta``)."""
        return int(self.box.shape[0])

    @property
    def prismatic(self) -> np.ndarray:
        """(dof,) True where the degree of freedom is a length [m], False for an angle [rad]."""
        out = np.zeros(self.dof, dtype=bool)
        out[self.columns] = self.axes[:, AXIS_PRISMATIC] > 0.5
        return out

    @property
    def columns(self) -> np.ndarray:
        """(n,) the degree of freedom that drives each joint on the path."""
        return self.axes[:, AXIS_COLUMN].astype(int)

    @property
    def base_position(self) -> np.ndarray:
        """Origin of the first joint in the base frame [m]."""
        return self.links[0, LINK_TRANSLATION:].copy()

    @property
    def link_lengths(self) -> np.ndarray:
        """(n,) distance of each joint (and the tip) from the joint before it [m]."""
        return np.linalg.norm(self.links[1:, LINK_TRANSLATION:], axis=1)

    @functools.cached_property
    def reach_bound(self) -> ReachBound:
        """Where the tip can be at all in the joint box (:func:`pinik.model.reach.reach_bound`).

        A sound bound: no configuration in :attr:`search_box` puts the tip outside it.
        """
        box = self.search_box
        return reach_bound(self.links, self.axes, self.strokes(box.lower, box.upper))

    def on_columns(self, columns: np.ndarray, box: Box) -> Chain:
        """The same chain over a subset of the degrees of freedom.

        Args:
            columns: the degrees of freedom kept, ascending; they must include
                every one this chain's joints read.
            box: the joint box of those degrees of freedom.
        """
        index = {int(c): k for k, c in enumerate(columns)}
        axes = self.axes.copy()
        axes[:, AXIS_COLUMN] = [index[int(c)] for c in self.columns]
        return Chain(self.links, np.ascontiguousarray(axes), box_array(box), box)

    def strokes(self, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
        """Largest travel of each prismatic joint on the path for the box [lower, upper] [m]."""
        slides = self.axes[:, AXIS_PRISMATIC] > 0.5
        reach = np.maximum(np.abs(lower), np.abs(upper))[self.columns[slides]]
        return np.abs(self.axes[slides, AXIS_SCALING]) * reach + np.abs(
            self.axes[slides, AXIS_OFFSET]
        )

    @classmethod
    def from_model(
        cls, model: pin.Model, tip_id: int, base_placement: pin.SE3, box: Box, whole: bool = True
    ) -> Chain:
        """Read joint placements, axes, couplings and the tip placement off a Pinocchio model.

        Args:
            model: the reduced model; every joint with a degree of freedom must move
                the tip, unless ``whole`` is False.
            tip_id: the tip frame's index in ``model``.
            base_placement: placement of the frame targets are expressed in.
            box: the joint box, one entry per degree of freedom.
            whole: require that every joint moves the tip. Without, the chain is
                the path to the tip inside a tree (other joints: zero Jacobian columns).

        Raises:
            ValueError: the model is not one serial chain ending at the tip frame.
        """
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        tip_joint = model.frames[tip_id].parentJoint
        path = _serial_path(model, tip_joint, whole)
        link_rows, axis_rows = [], []
        for k, j in enumerate(path):
            placement = model.jointPlacements[j]
            if k == 0:
                placement = base_placement.inverse() * placement
            joint = model.joints[j]
            if joint.shortname() == "JointModelPlanar":
                # x and y slide along the parent's axes, then the yaw turns about z
                for axis in range(3):
                    link_rows.append(_link_row(placement if axis == 0 else pin.SE3.Identity()))
                    row = np.zeros(AXIS_SIZE)
                    row[axis] = 1.0
                    row[AXIS_PRISMATIC] = 1.0 if axis < 2 else 0.0
                    row[AXIS_COLUMN] = joint.idx_v + axis
                    row[AXIS_SCALING] = 1.0
                    axis_rows.append(row)
                continue
            link_rows.append(_link_row(placement))
            axis_rows.append(_axis_row(joint, joint_motion(data, j)))
        n = len(axis_rows)
        links = np.zeros((n + 1, LINK_SIZE))
        axes = np.zeros((n, AXIS_SIZE))
        links[:n] = link_rows
        axes[:] = axis_rows
        # the tip frame in the last joint of the path (a frame on a fixed link further on
        # is attached to that joint in the reduced model already)
        tip = model.frames[tip_id].placement
        if path[-1] != tip_joint:  # a frame on a joint without motion after the path
            tip = data.oMi[path[-1]].inverse() * data.oMi[tip_joint] * tip
        links[n] = _link_row(tip)
        return cls(np.ascontiguousarray(links), np.ascontiguousarray(axes), box_array(box), box)


def _serial_path(model: pin.Model, tip_joint: int, whole: bool) -> list[int]:
    """The moving joints from the root to ``tip_joint``, checked to be one serial chain.

    Raises:
        ValueError: no joint moves the tip; or, with ``whole``, the tip is not on the
            last joint or some joint with a degree of freedom does not move the tip.
    """
    path = [int(j) for j in model.supports[tip_joint] if j != 0 and _moves(model.joints[j])]
    if not whole and not path:
        raise ValueError("no joint moves this frame")
    if whole and (not path or path[-1] != tip_joint):
        raise ValueError("the tip frame is not attached to the last joint of the chain")
    for k, j in enumerate(path):
        if model.parents[j] != (path[k - 1] if k else 0):
            raise ValueError("the reduced model is not a serial chain")
    columns = {int(model.joints[j].idx_v) for j in path}
    for j in range(1, model.njoints if whole else 1):
        if model.joints[j].nv and int(model.joints[j].idx_v) not in columns:
            raise ValueError(f"joint {model.names[j]!r} does not move the tip")
    return path


def joint_motion(data: pin.Data, j: int) -> np.ndarray:
    """Joint j's motion subspace ``S`` (6, nv) as Pinocchio computed it in ``data``.

    Linear rows first, then angular; ``data`` must hold forward kinematics at the
    neutral configuration. The one place joint axes are read off a model.
    """
    S = np.asarray(data.joints[j].S)
    return S.reshape(6, -1)


def _moves(joint) -> bool:
    """A joint that moves (one with a degree of freedom, or a mimic joint)."""
    return bool(joint.nv or joint.shortname() == "JointModelMimic")


def _link_row(placement: pin.SE3) -> np.ndarray:
    row = np.empty(LINK_SIZE)
    row[:LINK_TRANSLATION] = placement.rotation.reshape(-1)
    row[LINK_TRANSLATION:] = placement.translation
    return row


def _axis_row(joint, motion: np.ndarray) -> np.ndarray:
    """One row of ``axes`` from a joint model and its motion subspace at neutral."""
    motion = motion.reshape(6)
    row = np.zeros(AXIS_SIZE)
    scaling, offset = 1.0, 0.0
    if joint.shortname() == "JointModelMimic":
        inner = joint.extract()
        scaling, offset = float(inner.scaling), float(inner.offset)
        motion = motion / scaling  # Pinocchio's mimic S is the leader's rate times scaling
    if np.linalg.norm(motion[3:]) > 0.5:
        row[:3] = motion[3:] / np.linalg.norm(motion[3:])
    else:
        row[:3] = motion[:3] / np.linalg.norm(motion[:3])
        row[AXIS_PRISMATIC] = 1.0
    row[AXIS_COLUMN] = joint.idx_v
    row[AXIS_SCALING] = scaling
    row[AXIS_OFFSET] = offset
    return row
