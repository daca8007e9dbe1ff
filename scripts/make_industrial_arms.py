"""Generate models/arms/<name>.urdf: four industrial 6-joint arms from their DH parameters.

The arms (an ABB, a KUKA, a Fanuc and a Stäubli) are the test and benchmark arms of
the closed-form IK beyond example-robot-data's URs. Each is written from one table of
standard Denavit-Hartenberg parameters,

    T_i = Rz(q_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i),   i = 1..6,
    base_link -> tool0 = B · T_1 ··· T_6 · F,

with a fixed base placement B, a fixed flange placement F and the joint limits of the
datasheet. The tables were read off the ROS-Industrial support packages of these arms
(their joint origins, axes and limits; sources below): with the same joint values, the
generated arm puts ``tool0`` where the ROS-Industrial model puts its ``tool0`` (the
flange frame: z out of the flange), so joint signs and zero positions are those of the
vendor's controller as ROS-Industrial models them. The OPW parameters (Brandstötter,
Angerer & Hofbaur 2014; the ``opw_kinematics`` package) of each arm are listed beside
its table: all four have a spherical wrist (axes 4, 5, 6 meet) and parallel axes 2 ∥ 3.

URDF: joint i rotates about the z axis of its frame (the DH frame i-1); the placement of
joint i+1 in link i is Rz(offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i); ``tool0`` sits at
row 6's placement times F in link 6. Links are capsules along the DH segments (visual
and collision), a cylinder at each joint axis.

Usage:
    python scripts/make_industrial_arms.py            # write models/arms/*.urdf
    python scripts/make_industrial_arms.py --check    # exit 1 if a shipped file differs
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy

from pinik.model import urdfgen

OUT_DIR = Path(__file__).resolve().parent.parent / "models" / "arms"
DEG = np.pi / 180.0


@dataclass(frozen=True)
class Arm:
    """One arm: its DH table, fixed placements, joint limits and where they come from.

    Attributes:
        title: the arm's product name.
        source: where the geometry and the limits were read.
        opw: the OPW parameters (a1, a2, b, c1, c2, c3, c4) [m], for reference.
        dh: six rows (a [m], alpha [deg], d [m], offset [deg]).
        limits: six (lower, upper) joint limits [rad].
        base_rpy: roll, pitch, yaw [deg] of B, the placement of DH frame 0 in base_link.
        flange_rpy: roll, pitch, yaw [deg] of F, tool0 in DH frame 6.
        joints: the six joint names (those of the ROS-Industrial model).
        radius: radius [m] of the links 1-3 (the wrist links get 0.7 of it).
        colour: RGBA of the arm's links.
    """

    title: str
    source: str
    opw: tuple[float, ...]
    dh: tuple[tuple[float, float, float, float], ...]
    limits: tuple[tuple[float, float], ...]
    base_rpy: tuple[float, float, float]
    flange_rpy: tuple[float, float, float]
    joints: tuple[str, ...]
    radius: float
    colour: tuple[float, float, float, float]


def _deg(lower: float, upper: float) -> tuple[float, float]:
    return (lower * DEG, upper * DEG)


_JOINTS = tuple(f"joint_{i}" for i in range(1, 7))

# a [m], alpha [deg], d [m], offset [deg]
ARMS = {
    "abb_irb120": Arm(
        title="ABB IRB 120-3/0.58",
        source=(
            "ROS-Industrial abb_irb120_support/urdf/irb120_3_58_macro.xacro "
            "(github.com/ros-industrial/abb), joint limits as listed there, the datasheet's axis "
            "ranges (+-165, +-110, -110..+70, +-160, +-120, +-400 deg)"
        ),
        opw=(0.0, -0.070, 0.0, 0.290, 0.270, 0.302, 0.072),
        dh=(
            (0.000, 90.0, 0.290, 180.0),
            (0.270, 0.0, 0.000, 90.0),
            (0.070, -90.0, 0.000, 0.0),
            (0.000, 90.0, 0.302, 0.0),
            (0.000, 90.0, 0.000, 180.0),
            (0.000, 0.0, 0.072, 0.0),
        ),  # fmt: skip
        limits=(
            _deg(-165, 165),
            _deg(-110, 110),
            _deg(-110, 70),
            _deg(-160, 160),
            _deg(-120, 120),
            _deg(-400, 400),
        ),  # fmt: skip
        base_rpy=(0.0, 0.0, 0.0),
        flange_rpy=(0.0, 0.0, 0.0),
        joints=_JOINTS,
        radius=0.045,
        colour=(0.95, 0.45, 0.1, 1.0),
    ),
    "kuka_kr6_r900_sixx": Arm(
        title="KUKA KR 6 R900 sixx (KR AGILUS)",
        source=(
            "ROS-Industrial kuka_kr6_support/urdf/kr6r900sixx_macro.xacro "
            "(github.com/ros-industrial/kuka_experimental), joint limits as listed there, the "
            "datasheet's axis ranges (A1 +-170, A2 -190..+45, A3 -120..+156, A4 +-185, "
            "A5 +-120, A6 +-350 deg)"
        ),
        opw=(0.025, -0.035, 0.0, 0.400, 0.455, 0.420, 0.080),
        dh=(
            (0.025, 90.0, -0.400, 0.0),
            (0.455, 0.0, 0.000, 0.0),
            (0.035, 90.0, 0.000, -90.0),
            (0.000, 90.0, -0.420, 180.0),
            (0.000, 90.0, 0.000, 180.0),
            (0.000, 0.0, -0.080, 0.0),
        ),  # fmt: skip
        limits=(
            _deg(-170, 170),
            _deg(-190, 45),
            _deg(-120, 156),
            _deg(-185, 185),
            _deg(-120, 120),
            _deg(-350, 350),
        ),  # fmt: skip
        base_rpy=(180.0, 0.0, 0.0),
        flange_rpy=(0.0, 180.0, 0.0),
        joints=tuple(f"joint_a{i}" for i in range(1, 7)),
        radius=0.05,
        colour=(0.96, 0.47, 0.0, 1.0),
    ),
    "fanuc_lrmate200id": Arm(
        title="FANUC LR Mate 200iD",
        source=(
            "ROS-Industrial fanuc_lrmate200id_support/urdf/lrmate200id_macro.xacro "
            "(github.com/ros-industrial/fanuc), joint limits as listed there [rad] "
            "(J1 340, J2 245, J3 420, J4 380, J5 250, J6 720 deg of travel)"
        ),
        opw=(0.050, -0.035, 0.0, 0.330, 0.330, 0.335, 0.080),
        dh=(
            (0.050, -90.0, 0.330, 0.0),
            (0.330, 180.0, 0.000, -90.0),
            (0.035, -90.0, 0.000, 0.0),
            (0.000, 90.0, -0.335, 0.0),
            (0.000, 90.0, 0.000, 180.0),
            (0.000, 0.0, -0.080, 0.0),
        ),  # fmt: skip
        limits=(
            (-2.965, 2.965),
            (-1.745329, 2.530727),
            (-2.450966, 4.886922),
            (-3.315, 3.315),
            (-2.18, 2.18),
            (-6.285, 6.285),
        ),  # fmt: skip
        base_rpy=(0.0, 0.0, 0.0),
        flange_rpy=(0.0, 180.0, 0.0),
        joints=_JOINTS,
        radius=0.045,
        colour=(0.98, 0.82, 0.0, 1.0),
    ),
    "staubli_tx2_60": Arm(
        title="Stäubli TX2-60",
        source=(
            "ROS-Industrial staubli_tx2_60_support/urdf/tx2_60_macro.xacro and "
            "config/opw_parameters_tx2_60.yaml (github.com/ros-industrial/staubli_experimental); "
            "joint limits as listed there from the Stäubli instruction manual "
            "(+-180, +-127.5, +-152.5, +-270, -121..+132.5, +-270 deg)"
        ),
        opw=(0.0, 0.0, 0.020, 0.375, 0.290, 0.310, 0.070),
        dh=(
            (0.000, 90.0, 0.375, 180.0),
            (0.290, 0.0, 0.020, 90.0),
            (0.000, 90.0, 0.000, 90.0),
            (0.000, 90.0, 0.310, 180.0),
            (0.000, 90.0, 0.000, 180.0),
            (0.000, 0.0, 0.070, 0.0),
        ),  # fmt: skip
        limits=(
            _deg(-180, 180),
            _deg(-127.5, 127.5),
            _deg(-152.5, 152.5),
            _deg(-270, 270),
            _deg(-121, 132.5),
            _deg(-270, 270),
        ),  # fmt: skip
        base_rpy=(0.0, 0.0, 0.0),
        flange_rpy=(0.0, 0.0, 0.0),
        joints=_JOINTS,
        radius=0.05,
        colour=(0.98, 0.75, 0.15, 1.0),
    ),
}
"""The arms by file name (``models/arms/<name>.urdf``, ``pinik.load_robot(name)``)."""


def row_placement(row: tuple[float, float, float, float]) -> np.ndarray:
    """Rz(offset) Tz(d) Tx(a) Rx(alpha): the placement of joint i+1 in link i (4x4)."""
    a, alpha, d, offset = row
    Rz = urdfgen.placement(rpy=(0.0, 0.0, offset * DEG))
    return Rz @ urdfgen.placement((a, 0.0, d), (alpha * DEG, 0.0, 0.0))


def header(name: str, arm: Arm) -> str:
    """The URDF's header comment: the table the file was generated from."""
    rows = "\n".join(
        f"  {i}       {a:+.3f}    {alpha:+6.1f}          {d:+.3f}    {off:+6.1f}           "
        f"{lo / DEG:+.2f} .. {hi / DEG:+.2f}"
        for i, ((a, alpha, d, off), (lo, hi)) in enumerate(zip(arm.dh, arm.limits), start=1)
    )
    opw = ", ".join(
        f"{k} = {v:.3f}" for k, v in zip(("a1", "a2", "b", "c1", "c2", "c3", "c4"), arm.opw)
    )
    lead = (
        f"{name}: {arm.title} (generated by scripts/make_industrial_arms.py; do not edit by hand)."
    )
    source = textwrap.fill(f"Source: {arm.source}.", width=92)
    opw_line = textwrap.fill(
        f"OPW parameters: {opw} [m]. tool0 is the flange frame (z out of the flange).", width=92
    )
    return f"""
{textwrap.fill(lead, width=92)}

{source}

Standard DH, T_i = Rz(q_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i);
base_link -> tool0 = B T_1 ... T_6 F with B = rpy{arm.base_rpy} deg, F = rpy{arm.flange_rpy} deg:

  joint   a_i [m]   alpha_i [deg]   d_i [m]   offset_i [deg]   limits [deg]
{rows}

{opw_line}
"""


def _link(name: str, row, radius: float, mat, joint_mat) -> yourdfpy.Link:
    """Link i: a motor cylinder on its joint axis and a capsule along its DH segments."""
    a, _, d, offset = row
    corner = np.array([0.0, 0.0, d])
    end = corner + a * np.array([np.cos(offset * DEG), np.sin(offset * DEG), 0.0])
    visuals, collisions = [], []
    motor_v, motor_c = urdfgen.cylinder_between(
        (0, 0, -radius), (0, 0, radius), 1.1 * radius, joint_mat
    )
    visuals.append(motor_v)
    collisions.append(motor_c)
    for start, stop in (((0.0, 0.0, 0.0), corner), (corner, end)):
        if np.linalg.norm(np.subtract(stop, start)) > 1e-9:
            v, c = urdfgen.capsule_between(start, stop, 0.8 * radius, mat, joint_mat)
            visuals += v
            collisions += c
    return yourdfpy.Link(
        name=name, inertial=urdfgen.inertial(1.0), visuals=visuals, collisions=collisions
    )


def build(name: str, arm: Arm) -> yourdfpy.Robot:
    """One arm as a yourdfpy robot."""
    body = urdfgen.material(f"{name}_body", arm.colour)
    dark = urdfgen.material("dark", (0.2, 0.2, 0.22, 1.0))
    base_v, base_c = urdfgen.cylinder_between((0, 0, 0), (0, 0, 0.05), 2.0 * arm.radius, dark)
    links = [yourdfpy.Link(name="base_link", visuals=[base_v], collisions=[base_c])]
    joints = []
    origin = urdfgen.placement(rpy=tuple(x * DEG for x in arm.base_rpy))
    parent = "base_link"
    for i, (row, (lower, upper), joint) in enumerate(zip(arm.dh, arm.limits, arm.joints)):
        child = f"link_{i + 1}"
        radius = arm.radius * (1.0 if i < 3 else 0.7)
        links.append(_link(child, row, radius, body, dark))
        joints.append(
            yourdfpy.Joint(
                name=joint,
                type="revolute",
                parent=parent,
                child=child,
                origin=origin,
                axis=np.array([0.0, 0.0, 1.0]),
                limit=yourdfpy.Limit(effort=100.0, velocity=3.0, lower=lower, upper=upper),
            )
        )
        origin = row_placement(row)
        parent = child
    flange_v, flange_c = urdfgen.cylinder_between(
        (0, 0, -0.01), (0, 0, 0.0), 0.6 * arm.radius, dark
    )
    links.append(yourdfpy.Link(name="tool0", visuals=[flange_v], collisions=[flange_c]))
    flange = urdfgen.placement(rpy=tuple(x * DEG for x in arm.flange_rpy))
    joints.append(
        yourdfpy.Joint(
            name="link_6-tool0",
            type="fixed",
            parent="link_6",
            child="tool0",
            origin=origin @ flange,
        )
    )
    return yourdfpy.Robot(name=name, links=links, joints=joints, materials=[body, dark])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the shipped files")
    parser.add_argument("--out", type=Path, default=OUT_DIR, help="folder (default: models/arms)")
    args = parser.parse_args(argv)
    files = {
        args.out / f"{name}.urdf": urdfgen.to_xml(build(name, arm), header(name, arm))
        for name, arm in ARMS.items()
    }
    return urdfgen.sync_generated(files, args.check)


if __name__ == "__main__":
    sys.exit(main())
