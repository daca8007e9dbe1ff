"""Generate models/human_hand.urdf (20 DoF) and models/paper_hand.urdf (16 DoF).

The paper (§IV-A): "The human-like hand has a thumb and four fingers with three
DoF each (resp. link length: 30 mm). The hand has one additional DoF between the
root of the thumb and the roots of the fingers ... Each finger joint has a range
from 0 to 120 degree." That is ``paper_hand``: thumb 3 + palm arch 1 + 4 x 3 = 16
revolute joints. ``human_hand`` is the 20-DoF hand of the paper's introduction:
the same hand plus a side-to-side (abduction) joint at the root of each finger,
human-like thumb limits and a slightly shorter little finger (3 x 25 mm).

Both hands share one frame convention (see ``frame_convention``): the root link
``palm`` is the carpus, its origin at the wrist, so the hand can be attached to an
arm's tip. The kinematic structure and the joint limits are exposed as data
(``HANDS``) for the tests and for anyone who needs them without parsing a URDF.

Usage:
    python scripts/make_hands.py            # write models/human_hand.urdf, models/paper_hand.urdf
    python scripts/make_hands.py --check    # exit 1 if a shipped file differs
"""

from __future__ import annotations

import argparse
import re
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy

from pinik.model import urdfgen

OUT_DIR = Path(__file__).resolve().parent.parent / "models"

DEG = np.pi / 180.0

# Geometry of the palm [m], in the palm (wrist) frame.
PALM_LENGTH = 0.08  # wrist (z = 0) to the finger roots (z = PALM_LENGTH)
PALM_WIDTH = 0.08  # y from -0.04 (little finger side) to +0.04 (thumb side)
PALM_THICKNESS = 0.024  # x from -0.012 (back of the hand) to +0.012 (palm side)
PALM_SPLIT = 0.05  # z where the carpus part ends and the arched metacarpal part begins
FINGERS = ("index", "middle", "ring", "little")
FINGER_ROOT_Y = {"index": 0.03, "middle": 0.01, "ring": -0.01, "little": -0.03}  # 20 mm apart
ARCH_AXIS_Y = FINGER_ROOT_Y["index"]  # the palm arch turns about the index metacarpal line
THUMB_ROOT = (0.008, 0.045, 0.02)  # thumb side of the palm, a little to the palm side, 20 mm up
THUMB_SPLAY = 45.0 * DEG  # the open thumb points 45 deg away from the fingers, in the palm plane

FLEX_AXIS = (0.0, 1.0, 0.0)  # positive flexion turns +z towards +x (the palm side)
ABD_AXIS = (1.0, 0.0, 0.0)  # positive abduction turns +z towards -y (the little finger)
ARCH_AXIS = (0.0, 0.0, 1.0)  # positive arch turns -y (ring, little) towards +x (cupping)
OPPOSITION_AXIS = (0.0, 0.0, -1.0)  # positive opposition turns the thumb (+y) towards +x

DEG90, DEG120, ABDUCTION, ARCH = (a * DEG for a in (90.0, 120.0, 20.0, 30.0))


def _wrap(text: str) -> str:
    """One paragraph, re-wrapped; "3 x 30 mm", "y = 0.03" and the like stay on one line."""
    text = re.sub(r"(\d) (x|mm)\b", "\\1\u00a0\\2", " ".join(text.split()))
    text = re.sub(r"\b(x) (\d)", "\\1\u00a0\\2", text)
    text = text.replace(" = ", "\u00a0=\u00a0")
    return textwrap.fill(text, width=92).replace("\u00a0", " ")


def frame_convention(abduction: bool = True) -> str:
    """The frame and sign convention of the hands (the same for both; text for the header)."""
    abd = (
        "abduction is about +x, positive tilts the finger towards the little finger (-y), the "
        "same for all four fingers;"
        if abduction
        else ""
    )
    signs = _wrap(
        f"""Signs: flexion is about +y of the link frame, positive curls the digit towards the
        palm side (+x); {abd} palm_arch is about +z through the index metacarpal line
        (y = {ARCH_AXIS_Y:+.2f}), positive cups the palm (ring and little roots move towards +x);
        thumb_cmc (opposition) is about -z through the thumb root, positive swings the thumb
        from the palm plane to in front of the palm (+x); after 90 deg of opposition, thumb
        flexion moves the thumb tip across the front of the palm towards the fingers (-y)."""
    )
    return (
        """\
Frames (a right hand; right-handed frames; SI units):
  root link `palm` = carpus, its origin at the wrist (the point to attach to an arm's tip);
  +z  along the palm towards the fingers (the open fingers point along +z),
  +x  the palm normal, out of the palm side (the side the fingers curl towards);
      -x is the back of the hand,
  +y  across the palm towards the thumb side (index at y = +0.03, little at y = -0.03).
  At q = 0 every finger link frame is parallel to the palm frame, its z axis along the
  phalanx; the thumb frames from thumb_proximal on have z along the thumb and, at
  q = 0, x along the palm's +x.
"""
        + signs
    )


@dataclass(frozen=True)
class Digit:
    """One serial digit: its joints (root first), phalanx length [m] and radius [m]."""

    name: str
    joints: tuple[tuple[str, float, float], ...]  # (name, lower, upper), root first
    length: float
    radius: float
    link_joints: tuple[str, ...]  # the joint at the start of each phalanx, root first
    links: tuple[str, ...]  # the three phalanx links, root first

    @property
    def tip(self) -> str:
        """Name of the tip link (and BODY frame) at the end of the distal phalanx."""
        return f"{self.name}_tip"


@dataclass(frozen=True)
class HandSpec:
    """Everything the generator builds a hand from; the tests compare the URDF to it."""

    name: str
    abduction: bool
    arch: tuple[str, float, float]
    digits: tuple[Digit, ...]  # the thumb first, then index, middle, ring, little

    @property
    def joints(self) -> list[tuple[str, float, float]]:
        """(name, lower, upper) of every revolute joint: thumb, palm arch, fingers."""
        thumb, *fingers = self.digits
        out = list(thumb.joints) + [self.arch]
        for finger in fingers:
            out += list(finger.joints)
        return out

    @property
    def tips(self) -> list[str]:
        return [d.tip for d in self.digits]

    def digit(self, name: str) -> Digit:
        return next(d for d in self.digits if d.name == name)


def _thumb(cmc: float, mcp: float, ip: float) -> Digit:
    return Digit(
        name="thumb",
        joints=(("thumb_cmc", 0.0, cmc), ("thumb_mcp", 0.0, mcp), ("thumb_ip", 0.0, ip)),
        length=0.03,
        radius=0.009,
        link_joints=("thumb_cmc", "thumb_mcp", "thumb_ip"),
        links=("thumb_metacarpal", "thumb_proximal", "thumb_distal"),
    )


def _finger(name: str, length: float, radius: float, abduction: float | None) -> Digit:
    flex = (f"{name}_mcp", f"{name}_pip", f"{name}_dip")
    joints = [(j, 0.0, DEG120) for j in flex]
    if abduction is not None:
        joints.insert(0, (f"{name}_abd", -abduction, abduction))
    return Digit(
        name=name,
        joints=tuple(joints),
        length=length,
        radius=radius,
        link_joints=flex,
        links=(f"{name}_proximal", f"{name}_middle", f"{name}_distal"),
    )


HANDS: dict[str, HandSpec] = {
    "human_hand": HandSpec(
        name="human_hand",
        abduction=True,
        arch=("palm_arch", 0.0, ARCH),
        digits=(
            _thumb(DEG90, DEG90, DEG90),
            _finger("index", 0.03, 0.008, ABDUCTION),
            _finger("middle", 0.03, 0.008, ABDUCTION),
            _finger("ring", 0.03, 0.008, ABDUCTION),
            _finger("little", 0.025, 0.007, ABDUCTION),
        ),
    ),
    "paper_hand": HandSpec(
        name="paper_hand",
        abduction=False,
        arch=("palm_arch", 0.0, ARCH),
        digits=(
            _thumb(DEG120, DEG120, DEG120),
            _finger("index", 0.03, 0.008, None),
            _finger("middle", 0.03, 0.008, None),
            _finger("ring", 0.03, 0.008, None),
            _finger("little", 0.03, 0.008, None),
        ),
    ),
}

SUMMARY = {
    "human_hand": "the 20-DoF human-like hand (paper §I),\n"
    "thumb 3 + palm arch 1 + 4 fingers x (abduction + 3 flexion) = 20 revolute joints",
    "paper_hand": "the 16-DoF hand of the paper's experiments (§IV-A),\n"
    "thumb 3 + palm arch 1 + 4 fingers x 3 flexion = 16 revolute joints",
}


JOINT_ROLES = {
    "thumb_cmc": "thumb opposition",
    "thumb_mcp": "thumb flexion",
    "thumb_ip": "thumb flexion",
    "palm_arch": "palm arch, carries the four finger roots",
    "abd": "abduction (side to side)",
    "mcp": "flexion",
    "pip": "flexion",
    "dip": "flexion",
}


def header(spec: HandSpec) -> str:
    """The comment written at the top of the URDF: frames, joints, limits, geometry."""
    rows = []
    for name, lower, upper in spec.joints:
        role = JOINT_ROLES.get(name) or JOINT_ROLES[name.rsplit("_", 1)[1]]
        rows.append(
            f"  {name:<11} {lower / DEG:6.1f} .. {upper / DEG:5.1f}"
            f"   [{lower:+.6f}, {upper:.6f}]   {role}"
        )
    lengths = ", ".join(f"{d.name} 3 x {d.length * 1000:.0f} mm" for d in spec.digits)
    radii = ", ".join(f"{d.name} {d.radius * 1000:.0f} mm" for d in spec.digits)
    roots = ", ".join(f"{FINGER_ROOT_Y[f]:+.2f} ({f})" for f in FINGERS)
    palm = _wrap(
        f"""Palm: {PALM_LENGTH * 1000:.0f} mm from the wrist to the finger roots,
        {PALM_WIDTH * 1000:.0f} mm wide, {PALM_THICKNESS * 1000:.0f} mm thick. Finger roots
        at z = {PALM_LENGTH:.2f}, x = 0, y = {roots}; thumb root at
        ({", ".join(f"{c:.3f}" for c in THUMB_ROOT)}). The thumb hangs off `palm`; the four
        fingers hang off `palm_fingers`, which is attached to `palm` by palm_arch, the one
        joint between the thumb root and the finger roots. Phalanges (joint origin to the next
        joint origin, the last one to the tip frame): {lengths}."""
    )
    tips = _wrap(
        f"""Tip frames: a fixed joint `<digit>_tip_joint` and a link `<digit>_tip` at the end
        of each distal phalanx (z along it): {", ".join(spec.tips)}."""
    )
    knuckle = (
        """, skipping links without geometry (a finger's `<finger>_knuckle`, between its
        abduction and mcp joints)"""
        if spec.abduction
        else ""
    )
    touch = (
        """Tilting one finger towards a straight neighbour touches it after a few degrees, as
        real fingers do."""
        if spec.abduction
        else ""
    )
    geometry = _wrap(
        f"""Geometry: a box for each palm part (`palm`: z 0 .. {PALM_SPLIT:.2f},
        `palm_fingers`: z {PALM_SPLIT:.2f} .. {PALM_LENGTH:.2f}), a capsule (cylinder and two
        spheres) per phalanx, the same shapes for visual and collision. Capsule radii ({radii})
        are below half the 20 mm finger spacing, so the open hand (q = 0, and every joint at
        its lower limit) has no collision between non-adjacent links. Adjacent means joined by
        a joint{knuckle}: each proximal phalanx is adjacent to palm_fingers, thumb_metacarpal
        and palm_fingers to palm. Drop those pairs (pairs on one link are never added) before
        checking collisions. {touch}"""
    )
    return "\n".join(
        [
            "",
            f"{spec.name}: {SUMMARY[spec.name]}.",
            "Generated by scripts/make_hands.py; do not edit by hand.",
            "",
            frame_convention(spec.abduction),
            "",
            palm,
            "",
            f"Revolute joints ({len(spec.joints)}), limits in deg and [rad]:",
            *rows,
            "",
            tips,
            "",
            geometry,
            "",
        ]
    )


def _pos(v) -> np.ndarray:
    return np.round(np.asarray(v, dtype=float), 12)


def build(spec: HandSpec) -> yourdfpy.Robot:
    """The hand described by ``spec`` as a yourdfpy robot."""
    brown = urdfgen.material("palm_brown", (0.55, 0.35, 0.2, 1.0))
    magenta = urdfgen.material("finger_magenta", (0.6, 0.1, 0.45, 1.0))
    green = urdfgen.material("joint_green", (0.2, 0.7, 0.3, 1.0))
    limits = {name: (lower, upper) for name, lower, upper in spec.joints}
    links: list[yourdfpy.Link] = []
    joints: list[yourdfpy.Joint] = []

    def revolute(name, parent, child, origin, axis):
        lower, upper = limits[name]
        joints.append(
            yourdfpy.Joint(
                name=name,
                type="revolute",
                parent=parent,
                child=child,
                origin=origin,
                axis=np.array(axis, dtype=float),
                limit=yourdfpy.Limit(effort=1.0, velocity=2.0, lower=lower, upper=upper),
            )
        )

    def phalanx(name, direction, length, radius, mass=0.02):
        end = _pos(np.asarray(direction, float) * length)
        visuals, collisions = urdfgen.capsule_between((0, 0, 0), end, radius, magenta, green)
        links.append(
            yourdfpy.Link(
                name=name, inertial=urdfgen.inertial(mass), visuals=visuals, collisions=collisions
            )
        )
        return end

    def tip(digit: Digit, parent: str, end):
        links.append(yourdfpy.Link(name=digit.tip))
        joints.append(
            yourdfpy.Joint(
                name=f"{digit.tip}_joint",
                type="fixed",
                parent=parent,
                child=digit.tip,
                origin=urdfgen.placement(end),
            )
        )

    # Palm (carpus): the part from the wrist to PALM_SPLIT, fixed to the root.
    palm_v, palm_c = urdfgen.box_at(
        urdfgen.placement((0, 0, PALM_SPLIT / 2)), (PALM_THICKNESS, PALM_WIDTH, PALM_SPLIT), brown
    )
    links.append(
        yourdfpy.Link(
            name="palm", inertial=urdfgen.inertial(0.25), visuals=[palm_v], collisions=[palm_c]
        )
    )

    # Thumb: hangs off the palm directly.
    thumb = spec.digit("thumb")
    splay_dir = _pos((0.0, np.sin(THUMB_SPLAY), np.cos(THUMB_SPLAY)))
    revolute(
        "thumb_cmc", "palm", "thumb_metacarpal", urdfgen.placement(THUMB_ROOT), OPPOSITION_AXIS
    )
    end = phalanx("thumb_metacarpal", splay_dir, thumb.length, thumb.radius, 0.03)
    revolute(
        "thumb_mcp",
        "thumb_metacarpal",
        "thumb_proximal",
        urdfgen.placement(end, (-THUMB_SPLAY, 0.0, 0.0)),
        FLEX_AXIS,
    )
    end = phalanx("thumb_proximal", (0, 0, 1), thumb.length, thumb.radius)
    revolute("thumb_ip", "thumb_proximal", "thumb_distal", urdfgen.placement(end), FLEX_AXIS)
    end = phalanx("thumb_distal", (0, 0, 1), thumb.length, thumb.radius)
    tip(thumb, "thumb_distal", end)

    # Palm arch: the metacarpal part of the palm, carrying the four finger roots.
    arch_name = spec.arch[0]
    revolute(arch_name, "palm", "palm_fingers", urdfgen.placement((0, ARCH_AXIS_Y, 0)), ARCH_AXIS)
    meta_v, meta_c = urdfgen.box_at(
        urdfgen.placement((0, -ARCH_AXIS_Y, 0.5 * (PALM_SPLIT + PALM_LENGTH))),
        (PALM_THICKNESS, PALM_WIDTH, PALM_LENGTH - PALM_SPLIT),
        brown,
    )
    links.append(
        yourdfpy.Link(
            name="palm_fingers",
            inertial=urdfgen.inertial(0.1),
            visuals=[meta_v],
            collisions=[meta_c],
        )
    )

    # Fingers: (abduction,) mcp, pip, dip, tip.
    for finger in spec.digits[1:]:
        root = urdfgen.placement(_pos((0, FINGER_ROOT_Y[finger.name] - ARCH_AXIS_Y, PALM_LENGTH)))
        parent = "palm_fingers"
        if spec.abduction:
            knuckle = f"{finger.name}_knuckle"
            revolute(f"{finger.name}_abd", parent, knuckle, root, ABD_AXIS)
            links.append(yourdfpy.Link(name=knuckle, inertial=urdfgen.inertial(0.005)))
            parent, root = knuckle, np.eye(4)
        for joint, link in zip(finger.link_joints, finger.links):
            revolute(joint, parent, link, root, FLEX_AXIS)
            end = phalanx(link, (0, 0, 1), finger.length, finger.radius)
            parent, root = link, urdfgen.placement(end)
        tip(finger, parent, end)

    return yourdfpy.Robot(
        name=spec.name, links=links, joints=joints, materials=[brown, magenta, green]
    )


def urdf_text(name: str) -> str:
    """The URDF text of the hand ``name`` ("human_hand" or "paper_hand")."""
    spec = HANDS[name]
    return urdfgen.to_xml(build(spec), header(spec))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the shipped files")
    parser.add_argument(
        "--out-dir", type=Path, default=OUT_DIR, help="where to write (default: models/)"
    )
    args = parser.parse_args(argv)
    files = {args.out_dir / f"{name}.urdf": urdf_text(name) for name in HANDS}
    return urdfgen.sync_generated(files, args.check)


if __name__ == "__main__":
    sys.exit(main())
