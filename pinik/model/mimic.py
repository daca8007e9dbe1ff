"""Mimic joints: URDF ``<mimic>`` rules turned into Pinocchio mimic joints on a chain.

A model built without mimic support gives every joint its own ``q``, so a
search over it would move a follower independently of its leader. Here the
reduced chain model is *coupled*: each follower on the chain becomes a
``pinocchio.JointModelMimic`` of its leader (``pinocchio.transformJointIntoMimic``),
so it has no entry in ``q`` and no degree of freedom; Pinocchio's kinematics
(and the compiled kernels of :mod:`pinik.model.chain`, which read the coupling off
the model) move it by ``multiplier * q_leader + offset``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pinik.core.errors import InvalidURDFError, PinikWarning, UnsupportedJointError

Rule = tuple[int, float, float]
"""(joint index of the leader, multiplier, offset)."""


@dataclass(frozen=True)
class MimicJoint:
    """A mimic rule: ``q[follower] = multiplier * q[leader] + offset``.

    Attributes:
        follower: the joint that follows; on a chain it is no degree of freedom.
        leader: the joint it follows.
        multiplier: factor on the leader's value.
        offset: added to it [rad or m].
    """

    follower: str
    leader: str
    multiplier: float = 1.0
    offset: float = 0.0


def leaders(model: pin.Model, tags: tuple[MimicJoint, ...], label: str) -> dict[int, Rule]:
    """Each follower's joint index and the rule to the joint it finally follows.

    Rules of followers of followers are composed. A model built with Pinocchio
    mimic joints already contributes its own (with unit multiplier: only the
    structure matters there).

    Raises:
        InvalidURDFError: a rule names a joint that does not exist, or rules form a loop.
    """
    index = {model.names[j]: j for j in range(1, model.njoints)}
    direct: dict[int, Rule] = {}
    for m in tags:
        if m.follower not in index:
            continue
        if m.leader not in index:
            raise InvalidURDFError(label, f"joint {m.follower!r} mimics {m.leader!r}, no joint")
        direct[index[m.follower]] = (index[m.leader], m.multiplier, m.offset)
    for k, j in enumerate(model.mimicking_joints):
        direct[int(j)] = (int(model.mimicked_joints[k]), 1.0, 0.0)
    out = {}
    for follower, (leader, a, b) in direct.items():
        seen = {follower}
        while leader in direct:
            if leader in seen:
                loop = model.names[leader]
                raise InvalidURDFError(label, f"mimic joints form a loop at {loop!r}")
            seen.add(leader)
            nxt, a2, b2 = direct[leader]
            leader, a, b = nxt, a * a2, a * b2 + b
        out[follower] = (leader, a, b)
    return out


def held_configuration(model: pin.Model, rules: dict[int, Rule]) -> np.ndarray:
    """The configuration locked joints are held at: neutral, with followers by their rule."""
    q = pin.neutral(model)
    for follower, (leader, a, b) in rules.items():
        jf, jl = model.joints[follower], model.joints[leader]
        if jf.nq == 1 and jl.nq == 1:
            q[jf.idx_q] = a * q[jl.idx_q] + b
    return q


@dataclass(frozen=True)
class CoupledModel:
    """A model without mimic coupling, and the rules and ranges that couple it.

    Pinocchio 4.1 does not pickle ``JointModelMimic`` faithfully (the unpickled
    model crashes), so a robot with mimic joints is pickled as this and coupled
    again when it is unpickled.

    Attributes:
        plain: the model in which every follower is a joint of its own.
        rules: the followers and the joints they follow.
        ranges: (joint name, (lower, upper)) of the joints whose range the coupling narrows.
    """

    plain: pin.Model
    rules: tuple[MimicJoint, ...]
    ranges: tuple[tuple[str, tuple[float, float]], ...] = ()

    def build(self) -> pin.Model:
        """The model with each follower a Pinocchio mimic joint of its leader."""
        model = self.plain
        for rule in self.rules:
            model = pin.transformJointIntoMimic(
                model,
                model.getJointId(rule.leader),
                model.getJointId(rule.follower),
                rule.multiplier,
                rule.offset,
            )
        for name, (lo, hi) in self.ranges:
            idx = model.joints[model.getJointId(name)].idx_q
            model.lowerPositionLimit[idx], model.upperPositionLimit[idx] = lo, hi
        return model


def couple(
    full: pin.Model, rules: dict[int, Rule], keep: set[int], reduced: pin.Model, label: str
) -> pin.Model:
    """``reduced`` (a reduction of ``full``) with the followers in ``keep`` made mimic joints.

    Pinocchio wants a mimic joint after the joint it follows; when a URDF lists
    them the other way round (it orders sibling joints by name), the first joint
    of the group becomes the degree of freedom and the rules are rewritten in its
    terms. Its range is narrowed so that every follower stays inside its own limits.

    Raises:
        UnsupportedJointError: a coupled joint is not a revolute or prismatic joint.
        InvalidURDFError: Pinocchio refuses the coupling.
    """
    groups: dict[int, list[Rule]] = {}
    for follower, (leader, a, b) in rules.items():
        if follower in keep:
            groups.setdefault(leader, [(leader, 1.0, 0.0)]).append((follower, a, b))
    out, ranges = [], []
    for members in groups.values():
        ids = [(reduced.getJointId(full.names[j]), a, b) for j, a, b in members]
        for j, _, _ in ids:
            jm = reduced.joints[j]
            if jm.nq != 1 or jm.nv != 1:
                raise UnsupportedJointError(
                    f"mimic joint {reduced.names[j]!r} is a {jm.shortname()}; "
                    "pinik couples revolute and prismatic joints only"
                )
        primary, a0, b0 = min(ids)
        # q_j = a q_L + b and q_primary = a0 q_L + b0, so q_j = (a/a0) q_primary + b - a b0/a0
        group = [(j, a / a0, b - a * b0 / a0) for j, a, b in ids if j != primary]
        ranges.append((reduced.names[primary], _group_range(reduced, primary, group)))
        out += [MimicJoint(reduced.names[j], reduced.names[primary], m, c) for j, m, c in group]
    if not out:
        return reduced
    try:
        return CoupledModel(reduced, tuple(out), tuple(ranges)).build()
    except Exception as exc:  # Pinocchio's own checks
        raise InvalidURDFError(label, f"cannot couple its mimic joints: {exc}") from None


def _group_range(model: pin.Model, primary: int, group: list[Rule]) -> tuple[float, float]:
    """The primary joint's range that keeps every follower (q = m q_primary + c) in its limits."""
    idx = model.joints[primary].idx_q
    own = float(model.lowerPositionLimit[idx]), float(model.upperPositionLimit[idx])
    lo, hi = own
    for j, m, c in group:
        k = model.joints[j].idx_q
        f_lo, f_hi = float(model.lowerPositionLimit[k]), float(model.upperPositionLimit[k])
        if m == 0.0 or not (np.isfinite(f_lo) and np.isfinite(f_hi)) or f_lo > f_hi:
            continue
        ends = sorted(((f_lo - c) / m, (f_hi - c) / m))
        lo, hi = max(lo, ends[0]), min(hi, ends[1])
    if lo > hi:
        warnings.warn(
            f"the limits of joint {model.names[primary]!r} and of its mimic joints do not "
            "overlap; searching its own range",
            PinikWarning,
            stacklevel=5,
        )
        return own
    return lo, hi
