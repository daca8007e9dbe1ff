"""``pinik grasp``: a multi-finger hand grasping an object (goals on its surface)."""

from __future__ import annotations

import argparse

from pinik.cli.args import (
    add_json_argument,
    add_seed_argument,
    add_view_arguments,
    add_xyz,
    positive_float,
)
from pinik.cli.report import plots_folder, print_json, print_written, show_view, view_page
from pinik.core.tables import format_table


def add_parser(sub) -> argparse.ArgumentParser:
    """The sub-parser of ``pinik grasp``."""
    p = sub.add_parser("grasp", help="solve a grasp of an object with a multi-finger hand")
    p.add_argument(
        "hand", help="human_hand, paper_hand, an example-robot-data hand or a .urdf path"
    )
    p.add_argument("--thumb", help="thumb tip frame (default: the tip whose name says thumb)")
    p.add_argument(
        "--object",
        default="cylinder:0.03,0.15",
        help="cylinder:RADIUS,LENGTH, box:X,Y,Z or sphere:RADIUS [m] (default cylinder:0.03,0.15)",
    )
    add_xyz(p, "--at", "object centre [m] (default 0 0 0)", default=(0.0, 0.0, 0.0))
    add_xyz(
        p,
        "--side",
        "direction from the object's axis to the thumb (default 0 1 0)",
        default=(0.0, 1.0, 0.0),
    )
    add_seed_argument(p)
    p.add_argument("--time-limit", type=positive_float, help="wall-clock budget [s]")
    add_json_argument(p)
    add_view_arguments(p, plots=True)
    return p


def run(args: argparse.Namespace) -> int:
    """``pinik grasp``: a hand grasping an object (goals on its surface)."""
    import numpy as np
    import pinocchio as pin

    from pinik.collision.shapes import parse_object
    from pinik.hands.goals import grasp_goals
    from pinik.hands.grasp import grasp
    from pinik.hands.hand import load_hand

    page = view_page(args)
    plots_folder(args)
    hand = load_hand(args.hand, thumb=args.thumb)
    obj = parse_object(args.object, pin.SE3(np.eye(3), np.array(args.at)))
    thumb, fingers = grasp_goals(obj, hand, side=args.side)
    result = grasp(hand, thumb, fingers, obj=obj, seed=args.seed, time_limit=args.time_limit)
    if args.json:
        payload = {"hand": hand.name, "object": args.object}
        payload.update(result.to_dict())
        if args.plots is not None:
            payload["plots"] = [str(f) for f in _write_plots(args, hand, result, obj)]
        print_json(payload)
    else:
        _print_grasp(args, hand, result)
        if args.plots is not None:
            print_written(_write_plots(args, hand, result, obj))
    _grasp_view(args, hand, result, obj, page)
    return 0


def _print_grasp(args: argparse.Namespace, hand, result) -> None:
    """The grasp's line, its fingertip errors and where the wrist is."""
    import numpy as np
    import pinocchio as pin

    state = "reached" if result.reached else "NOT reached (closest posture)"
    contact = "collision-free" if result.collision_free else "COLLIDING"
    print(
        f"hand {hand.name} grasping {args.object} at {list(args.at)}: {state}, "
        f"{contact}, {result.elapsed * 1e3:.1f} ms"
    )
    rows = [[tip, f"{e * 1e3:.4f}"] for tip, e in zip(result.tips, result.fingertip_errors)]
    print(format_table(["tip", "error [mm]"], rows))
    w = result.wrist
    rpy = np.round(pin.rpy.matrixToRpy(w.rotation), 4).tolist()
    print(f"wrist at {np.round(w.translation, 4).tolist()} m, rpy {rpy} rad")


def _write_plots(args: argparse.Namespace, hand, result, obj) -> list:
    """Write the grasp's plot (``stages.png``) into ``--plots DIR``; returns the files."""
    from pinik.viz.grasps import grasp_pngs
    from pinik.viz.pathplot import write_pngs

    return write_pngs(grasp_pngs(hand, result, obj), args.plots)


def _grasp_view(args: argparse.Namespace, hand, result, obj, page) -> None:
    """``--html``/``--open``: the grasp and its virtual shut chain in meshcat."""
    if page is None and not args.open:
        return
    from pinik.viz import Scene, show_grasp

    scene = Scene(f"pinik grasp: {hand.name}", live=args.open)
    show_grasp(hand, result, obj=obj, scene=scene)
    show_view(args, scene, page)
