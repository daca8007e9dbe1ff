"""The virtual finger and the virtual shut chain of a hand (paper §III-C), as a new Pinocchio model.

The *virtual finger* is the mean of the real fingers: mean root placement, mean
link placements (so mean link lengths), mean joint axes and limits. Joints whose
mean axis is not parallel to the finger's flexion axis (abduction) are folded at
zero, so the virtual finger moves in one plane, as the paper's does.

The *virtual shut chain* starts at the thumb tip, which sits at the thumb's goal
with a free orientation (three revolute joints, z-y-x), runs back through the
thumb to the carpus (each thumb joint reversed: its placement inverted and its
axis negated, so the same joint value gives the same posture), then through the
palm joints and out along the virtual finger to the virtual fingertip. Solving it
for "virtual fingertip at the mean of the finger goals, orientation stick parallel
to the aim stick" gives the thumb joints, the palm joints and the wrist placement
in one global search.

The *orientation stick* is fixed to the palm: it points along the virtual
finger's flexion axis, towards the last finger's root. As the virtual finger
only flexes about that axis, the stick has a constant direction in the virtual
fingertip frame, which makes it an upright-type target of the chain's tip
(:meth:`pinik.Target.upright` with ``body_axis`` = the stick).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pinik.core.errors import InvalidGoalError, InvalidHandError
from pinik.hands.hand import Hand
from pinik.model.chain import joint_motion
from pinik.model.frames import find_frame
from pinik.model.robot import Robot

FREE_AXES = ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0))


def mean_rotation(rotations: list[np.ndarray]) -> np.ndarray:
    """Chordal mean of rotation matrices (the rotation nearest to their average)."""
    u, _, vt = np.linalg.svd(np.sum(rotations, axis=0))
    R = u @ vt
    if np.linalg.det(R) < 0:
        u[:, -1] *= -1
        R = u @ vt
    return R


def mean_placement(placements: list[pin.SE3]) -> pin.SE3:
    """Mean translation and chordal-mean rotation."""
    return pin.SE3(
        mean_rotation([p.rotation for p in placements]),
        np.mean([p.translation for p in placements], axis=0),
    )


@dataclass(frozen=True)
class VirtualFinger:
    """The mean of a hand's fingers.

    Attributes:
        root: placement of the first joint in the frame the fingers hang from.
        placements: placement of each joint in the previous joint's frame (first: ``root``).
        axes: joint axes in their own frames; prismatic flags.
        lower, upper: mean joint limits.
        tip: tip placement in the last joint's frame.
        folded: how many leading/intermediate joints were folded (abduction).
    """

    placements: tuple[pin.SE3, ...]
    axes: tuple[np.ndarray, ...]
    prismatic: tuple[bool, ...]
    lower: np.ndarray
    upper: np.ndarray
    tip: pin.SE3
    folded: int

    @property
    def root(self) -> pin.SE3:
        """Placement of the first joint in the frame the fingers hang from."""
        return self.placements[0]


def _joint_axis(data: pin.Data, j: int) -> tuple[np.ndarray, bool]:
    """Joint j's unit axis and whether it is prismatic (``data`` at the neutral configuration)."""
    S = joint_motion(data, j).reshape(6)
    if np.linalg.norm(S[3:]) > 0.5:
        return S[3:] / np.linalg.norm(S[3:]), False
    return S[:3] / np.linalg.norm(S[:3]), True


def virtual_finger(hand: Hand) -> VirtualFinger:
    """The mean of the hand's fingers (their own joints, after the palm joints)."""
    model = hand.model
    data = model.createData()
    pin.forwardKinematics(model, data, hand.neutral())
    chains = [hand.digits[f].own for f in hand.fingers]
    counts = {len(c) for c in chains}
    if len(counts) != 1:
        raise InvalidHandError(
            f"the fingers of {hand.name} have different numbers of joints "
            f"({', '.join(f'{f}: {len(c)}' for f, c in zip(hand.fingers, chains))}); "
            "the virtual finger needs fingers of the same structure"
        )
    joints = [_mean_joint(model, data, [c[k] for c in chains]) for k in range(counts.pop())]
    tip = mean_placement([model.frames[find_frame(model, f)].placement for f in hand.fingers])
    return _fold_across_flexion(joints, tip)


def _mean_joint(
    model: pin.Model, data: pin.Data, joints: list[int]
) -> tuple[pin.SE3, np.ndarray, bool, float, float]:
    """The mean of the fingers' k-th joints: placement, unit axis, prismatic, limits [rad or m].

    Raises:
        InvalidHandError: the joints mix revolute and prismatic ones.
    """
    placement = mean_placement([model.jointPlacements[j] for j in joints])
    ax = [_joint_axis(data, j) for j in joints]
    if len({p for _, p in ax}) != 1:
        raise InvalidHandError("fingers mix revolute and prismatic joints at the same place")
    a = np.mean([v for v, _ in ax], axis=0)
    lower = np.mean([model.lowerPositionLimit[model.joints[j].idx_q] for j in joints])
    upper = np.mean([model.upperPositionLimit[model.joints[j].idx_q] for j in joints])
    return placement, a / np.linalg.norm(a), ax[0][1], lower, upper


def _fold_across_flexion(
    joints: list[tuple[pin.SE3, np.ndarray, bool, float, float]], tip: pin.SE3
) -> VirtualFinger:
    """The virtual finger from its mean joints, folding those not parallel to the flexion axis.

    The flexion axis is the last joint's. A folded joint (abduction) is held at
    zero (or its nearest limit) and its motion carried into the next kept
    joint's placement; kept axes point along the flexion axis (their limits
    mirrored when turned).
    """
    n = len(joints)
    flexion = joints[-1][1]
    keep_p, keep_a, keep_pr, keep_lo, keep_hi = [], [], [], [], []
    carry = pin.SE3.Identity()
    folded = 0
    for k, (placement, axis, prismatic, lower, upper) in enumerate(joints):
        P = carry * placement
        parallel = abs(float(axis @ flexion)) > 0.99 and not prismatic
        if parallel or k == n - 1:
            keep_p.append(P)
            keep_a.append(axis if axis @ flexion > 0 else -axis)
            keep_pr.append(prismatic)
            lo, hi = (lower, upper) if axis @ flexion > 0 else (-upper, -lower)
            keep_lo.append(lo)
            keep_hi.append(hi)
            carry = pin.SE3.Identity()
        else:
            q0 = float(np.clip(0.0, lower, upper))
            motion = pin.exp6(
                pin.Motion(
                    axis * q0 if prismatic else np.zeros(3),
                    np.zeros(3) if prismatic else axis * q0,
                )
            )
            carry = P * motion
            folded += 1
    return VirtualFinger(
        tuple(keep_p),
        tuple(keep_a),
        tuple(keep_pr),
        np.array(keep_lo),
        np.array(keep_hi),
        tip,
        folded,
    )


@dataclass(frozen=True)
class VirtualChain:
    """The virtual shut chain of a hand, as a :class:`~pinik.Robot` over a synthesised model.

    Attributes:
        robot: the chain; its world frame is the thumb tip, its tip the virtual fingertip.
        finger: the virtual finger it ends in.
        thumb_joints: for each of the hand's thumb joints (wrist → tip order), its index
            in the chain's tangent coordinates (the reversed joint: same value).
        palm_joints: for each palm joint, its index in the chain's coordinates.
        hand_thumb, hand_palm: the corresponding joint indices in ``hand.model``.
        stick: the orientation stick, in the virtual fingertip frame (the target's body axis).
        stick_in_palm: the stick in the frame the fingers hang from.
        root_offsets: each finger root's offset along the stick [m].
        wrist_frame: name of the chain's frame at the hand's root.
    """

    robot: Robot
    finger: VirtualFinger
    thumb_joints: tuple[int, ...]
    palm_joints: tuple[int, ...]
    hand_thumb: tuple[int, ...]
    hand_palm: tuple[int, ...]
    stick: np.ndarray
    stick_in_palm: np.ndarray
    root_offsets: np.ndarray
    wrist_frame: str = "wrist"

    def hand_configuration(
        self, hand: Hand, theta: np.ndarray, q: np.ndarray | None = None
    ) -> np.ndarray:
        """Hand configuration with the thumb and palm joints of a chain solution (rest: ``q``)."""
        out = hand.neutral() if q is None else np.array(q, dtype=float)
        for jv, jh in zip(self.thumb_joints, self.hand_thumb):
            out[hand.model.joints[jh].idx_q] = theta[jv]
        for jv, jh in zip(self.palm_joints, self.hand_palm):
            out[hand.model.joints[jh].idx_q] = theta[jv]
        return out

    def wrist(self, theta: np.ndarray, thumb_goal: np.ndarray) -> pin.SE3:
        """Placement of the hand's root in the world for a chain solution."""
        model, data = self.robot.model, self.robot.data
        pin.framesForwardKinematics(model, data, self.robot.q_from_theta(theta))
        return (
            pin.SE3(np.eye(3), np.asarray(thumb_goal, float))
            * data.oMf[find_frame(model, self.wrist_frame)]
        )


def _add_joint(
    model: pin.Model,
    parent: int,
    axis: np.ndarray,
    prismatic: bool,
    placement: pin.SE3,
    name: str,
    lower: float,
    upper: float,
) -> int:
    jm = (
        pin.JointModelPrismaticUnaligned(axis)
        if prismatic
        else pin.JointModelRevoluteUnaligned(axis)
    )
    big = np.array([1e3])
    j = model.addJoint(parent, jm, placement, name, big, big, np.array([lower]), np.array([upper]))
    model.appendBodyToJoint(j, pin.Inertia.FromSphere(0.01, 0.005), pin.SE3.Identity())
    return j


def virtual_chain(hand: Hand) -> VirtualChain:
    """Build the virtual shut chain of ``hand``: once per hand, kept in ``hand.virtual_chain``.

    A hand's chain depends only on its model.
    """
    if not isinstance(hand.virtual_chain, VirtualChain):
        hand.virtual_chain = _build_chain(hand)
    return hand.virtual_chain


def _limits(model: pin.Model, joint: int) -> tuple[float, float]:
    i = model.joints[joint].idx_q
    return float(model.lowerPositionLimit[i]), float(model.upperPositionLimit[i])


def _build_chain(hand: Hand) -> VirtualChain:
    """The chain as named stages: free orientation, reversed thumb, palm, virtual finger, stick."""
    thumb = hand.digits[hand.thumb]
    if set(thumb.joints) & set(hand.palm_joints):
        raise InvalidHandError(
            f"the thumb of {hand.name} shares joints with the fingers; the virtual shut chain "
            "needs the thumb and the fingers to branch at the hand's root"
        )
    data_h = hand.model.createData()
    pin.forwardKinematics(hand.model, data_h, hand.neutral())
    finger = virtual_finger(hand)
    model = pin.Model()
    model.name = f"virtual shut chain of {hand.name}"
    j = 0
    for name, axis in zip(("free_z", "free_y", "free_x"), FREE_AXES):
        j = _add_joint(model, j, np.array(axis), False, pin.SE3.Identity(), name, -np.pi, np.pi)
    j, chain_thumb, wrist_in_last = _add_reversed_thumb(model, j, hand, data_h)
    model.addFrame(pin.Frame("wrist", j, 0, wrist_in_last, pin.FrameType.OP_FRAME))
    j, palm, carry = _add_palm(model, j, hand, data_h, wrist_in_last)
    palm_frame_in_last = carry
    for k, (P, a, pr) in enumerate(zip(finger.placements, finger.axes, finger.prismatic)):
        lo, hi = float(finger.lower[k]), float(finger.upper[k])
        j = _add_joint(model, j, a, pr, (carry * P) if k == 0 else P, f"virtual_{k}", lo, hi)
        carry = pin.SE3.Identity()
    model.addFrame(pin.Frame("virtual_tip", j, 0, finger.tip, pin.FrameType.OP_FRAME))
    robot = Robot(model, "virtual_tip", name=model.name)
    # tangent index of each joint: joints are added in order, one DoF each
    chain_index = {k: jv - 1 for k, jv in chain_thumb}
    stick_palm, roots = _orientation_stick(hand, finger)
    palm_joint = palm[-1] if palm else None
    stick = _stick_in_tip(robot, palm_joint, chain_thumb[-1][1], palm_frame_in_last, stick_palm)
    centre = np.mean(roots, axis=0)
    return VirtualChain(
        robot=robot,
        finger=finger,
        thumb_joints=tuple(chain_index[k] for k in range(len(thumb.joints))),
        palm_joints=tuple(jv - 1 for jv in palm),
        hand_thumb=tuple(thumb.joints),
        hand_palm=tuple(hand.palm_joints),
        stick=stick,
        stick_in_palm=stick_palm,
        root_offsets=np.array([(r - centre) @ stick_palm for r in roots]),
    )


def _add_reversed_thumb(
    model: pin.Model, j: int, hand: Hand, data_h: pin.Data
) -> tuple[int, list[tuple[int, int]], pin.SE3]:
    """The thumb from its tip back to the wrist: each joint's placement inverted, its axis negated.

    Returns the last joint added, (thumb position, chain joint) pairs in the order
    added, and the hand's root in the frame of the last reversed joint.
    """
    model_h = hand.model
    thumb_joints = hand.digits[hand.thumb].joints
    placement = model_h.frames[find_frame(model_h, hand.thumb)].placement.inverse()
    added = []
    for k in range(len(thumb_joints) - 1, -1, -1):
        jh = thumb_joints[k]
        axis, prismatic = _joint_axis(data_h, jh)
        lo, hi = _limits(model_h, jh)
        j = _add_joint(model, j, -axis, prismatic, placement, f"thumb_r{k}", lo, hi)
        added.append((k, j))
        placement = model_h.jointPlacements[jh].inverse()
    return j, added, placement


def _add_palm(
    model: pin.Model, j: int, hand: Hand, data_h: pin.Data, carry: pin.SE3
) -> tuple[int, list[int], pin.SE3]:
    """The palm joints, forward from the wrist.

    Returns the last joint added, the palm joints and the placement still to apply
    before the next joint (``carry`` if there are no palm joints).
    """
    model_h = hand.model
    palm = []
    for jh in hand.palm_joints:
        axis, prismatic = _joint_axis(data_h, jh)
        lo, hi = _limits(model_h, jh)
        placement = carry * model_h.jointPlacements[jh]
        j = _add_joint(model, j, axis, prismatic, placement, model_h.names[jh], lo, hi)
        palm.append(j)
        carry = pin.SE3.Identity()
    return j, palm, carry


def _orientation_stick(hand: Hand, finger: VirtualFinger) -> tuple[np.ndarray, list[np.ndarray]]:
    """The orientation stick in the palm frame, and the finger roots it is measured against.

    The stick lies along the flexion axis, pointing towards the last finger's root.
    """
    model_h = hand.model
    roots = [model_h.jointPlacements[hand.digits[f].own[0]].translation for f in hand.fingers]
    flexion_in_root = finger.root.rotation @ finger.axes[0]
    towards_last = roots[-1] - np.mean(roots, axis=0)
    if np.linalg.norm(towards_last) < 1e-9 and len(roots) > 1:
        towards_last = roots[-1] - roots[0]
    stick = flexion_in_root * (1.0 if flexion_in_root @ towards_last >= 0 else -1.0)
    return stick, roots


def _stick_in_tip(
    robot: Robot,
    palm_joint: int | None,
    last_thumb_joint: int,
    palm_frame_in_last: pin.SE3,
    stick_palm: np.ndarray,
) -> np.ndarray:
    """The stick in the virtual fingertip frame (constant: the finger only flexes about it).

    Checked on a few random postures of the chain.
    """
    model = robot.model
    data = model.createData()
    tip = find_frame(model, "virtual_tip")
    rng = np.random.default_rng(0)
    samples = []
    for _ in range(3):
        theta = rng.uniform(robot.lower, robot.upper)
        pin.framesForwardKinematics(model, data, robot.q_from_theta(theta))
        if palm_joint is not None:
            palm_frame = data.oMi[palm_joint]
        else:
            palm_frame = data.oMi[last_thumb_joint] * palm_frame_in_last
        samples.append(data.oMf[tip].rotation.T @ palm_frame.rotation @ stick_palm)
    if max(np.linalg.norm(s - samples[0]) for s in samples) > 1e-6:
        raise InvalidHandError(
            "the virtual finger does not move in one plane; cannot place the orientation stick"
        )
    return samples[0]


def aim_direction(finger_goals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Direction of the aim stick: from the virtual finger's goal towards P_g,goal (paper §III-C).

    The plane P_vFP passes through the virtual finger's goal (the mean of the
    finger goals). Its normal is estimated from the goals: the direction along
    which they spread the way the finger roots do, ``n ∝ Σ_f c_f (P_f − P_v)``
    with ``c_f`` the offset of finger f's root along the orientation stick.
    Goals on the other side of the plane than the last finger's goal are
    mirrored onto its side, and P_g,goal is the mean of the results: mirroring
    keeps the in-plane coordinates, so the aim stick is the normal, pointing to
    the last finger's side.

    Args:
        finger_goals: goals of the fingers, the last finger last (fingers × 3).
        offsets: the fingers' root offsets along the stick (fingers,) [m].
    """
    goals = np.asarray(finger_goals, dtype=float)
    mean = goals.mean(axis=0)
    c = np.asarray(offsets, dtype=float) - np.mean(offsets)
    normal = (c[:, None] * (goals - mean)).sum(axis=0)
    if np.linalg.norm(normal) < 1e-12:
        normal = goals[-1] - goals[0]
    if np.linalg.norm(normal) < 1e-12:
        raise InvalidGoalError("finger goals coincide: the aim stick has no direction")
    normal /= np.linalg.norm(normal)
    d = (goals - mean) @ normal
    side = np.sign(d[-1]) if abs(d[-1]) > 1e-12 else 1.0
    mirrored = goals - 2.0 * np.where(np.sign(d) == -side, d, 0.0)[:, None] * normal
    aim = mirrored.mean(axis=0) - mean
    if np.linalg.norm(aim) < 1e-12:
        return normal * side
    return aim / np.linalg.norm(aim)
