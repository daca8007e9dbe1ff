"""``pinik check``: the pairs of shapes of a configuration in contact (or closer than a margin)."""

from __future__ import annotations

import argparse

from pinik.cli.args import (
    add_json_argument,
    add_robot_arguments,
    add_self_collision_argument,
    add_world_argument,
    finite_float,
    nonnegative_float,
    world,
)
from pinik.cli.report import EXIT_COLLISION, millimetres, print_json
from pinik.core.tables import format_table


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik check``."""
    p = sub.add_parser(
        "check", help="list the shapes of a configuration in contact (or closer than a margin)"
    )
    add_robot_arguments(p)
    p.add_argument(
        "--q",
        nargs="+",
        type=finite_float,
        required=True,
        metavar="Q",
        help="the configuration: the robot's nq numbers (pinik info shows them) [rad or m]",
    )
    add_world_argument(p)
    add_self_collision_argument(p, True)
    p.add_argument(
        "--margin",
        type=nonnegative_float,
        default=0.0,
        metavar="M",
        help="also list pairs closer than this [m] (default 0: only pairs in contact)",
    )
    add_json_argument(p)
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik check``: the pairs of shapes in contact (or closer than ``--margin``) at a ``q``.

    Returns:
        0 when the configuration is free (pairs closer than the margin may still be
        listed), 1 when some pair is in contact.
    """
    import numpy as np

    from pinik import load_robot
    from pinik.core.errors import InvalidArgumentError

    robot = load_robot(args.robot, tip=args.tip, base=args.base)
    if len(args.q) != robot.nq:
        raise InvalidArgumentError(
            f"--q needs {robot.nq} values for {robot.name} (its configuration q; "
            f"see pinik info {args.robot}), got {len(args.q)}"
        )
    scene = world(args)
    if scene is None and not args.self_collision:
        raise InvalidArgumentError("nothing to check: give --world or leave --self-collision on")
    q = np.array(args.q, dtype=float)
    contacts = robot.collisions(q, scene, margin=args.margin, self_collision=args.self_collision)
    clearance = robot.clearance(q, scene, self_collision=args.self_collision)
    colliding = [c for c in contacts if c.distance < 0.0]
    if args.json:
        print_json(_payload(args, robot, q, contacts, clearance, free=not colliding))
        return EXIT_COLLISION if colliding else 0
    return _print_contacts(args, contacts, colliding, clearance)


def _payload(args: argparse.Namespace, robot, q, contacts, clearance, free: bool) -> dict:
    """What ``pinik check --json`` prints: the configuration, the clearance and every pair."""
    from pinik.ik.result import json_distance

    return {
        "robot": robot.name,
        "q": q.tolist(),
        "angles": robot.angles(q).tolist(),
        "world": args.world,
        "self_collision": args.self_collision,
        "margin": args.margin,
        "free": free,
        "clearance": json_distance(clearance),
        "contacts": [
            {
                "first": c.first,
                "second": c.second,
                "distance": c.distance,
                "point1": c.point1.tolist(),
                "point2": c.point2.tolist(),
                "normal": c.normal.tolist(),
            }
            for c in contacts
        ],
    }


def _print_contacts(args: argparse.Namespace, contacts, colliding, clearance) -> int:
    """The table of the pairs and the verdict; returns the exit status (1: in collision)."""
    if not contacts:
        print(f"no contacts; clearance {millimetres(clearance)} mm")
        return 0
    rows = [
        [c.first, c.second, millimetres(c.distance), "contact" if c.distance < 0 else "near"]
        for c in contacts
    ]
    print(format_table(["first", "second", "distance [mm]", "state"], rows))
    if colliding:
        print(
            f"in collision: {len(colliding)} pair(s) in contact, deepest "
            f"{-colliding[0].distance * 1e3:.3f} mm"
        )
        return EXIT_COLLISION
    print(
        f"free: clearance {millimetres(clearance)} mm; {len(contacts)} pair(s) closer than "
        f"{args.margin * 1e3:g} mm"
    )
    return 0
