"""``pinik demo``: the main job, every task of a data set grasped and transported."""

from __future__ import annotations

import argparse

from pinik.cli.args import add_json_argument, add_seed_argument, count


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik demo``."""
    p = sub.add_parser("demo", help="the main job: grasp and transport every task of a data set")
    p.add_argument("--dataset", default="I", help="data set I (default) or II")
    p.add_argument("--arm", default="paper_arm", help="arm (default paper_arm)")
    p.add_argument("--hand", default="human_hand", help="hand (default human_hand)")
    p.add_argument(
        "--export", default="out/demo.html", help="HTML page to write (default out/demo.html)"
    )
    p.add_argument("--no-export", action="store_true", help="do not write the page")
    p.add_argument("--open", action="store_true", help="also show a live meshcat viewer")
    p.add_argument("--tasks", type=count(1), help="only the first N tasks")
    p.add_argument(
        "--world",
        metavar="SCENE.json",
        help="extra obstacles besides the table and the floor: a JSON world file "
        "(see pinik.World.from_file), in the data set's world frame, like the table",
    )
    add_seed_argument(p)
    add_json_argument(p)
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik demo``: grasp and transport every task of a data set."""
    from pinik.apps.demo import run_demo

    return run_demo(
        dataset=args.dataset,
        arm_name=args.arm,
        hand_name=args.hand,
        export=None if args.no_export else args.export,
        open_viewer=args.open,
        seed=args.seed,
        as_json=args.json,
        tasks=args.tasks,
        world=args.world,
    )
