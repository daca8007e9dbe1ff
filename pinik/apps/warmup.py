"""Compile the kernels of pinik's common calls ahead of their first use.

A new process of a fresh install would otherwise compile them on its first
call (see :mod:`pinik.kernels.jit`). :func:`warm_up` makes each kind of call once
on the shipped paper arm and human hand: one solution, several, all, within a
time limit, from a start, position and upright targets, a target set, a
collision-checked solve, a batch, paths (the tunnel, and the ladder along
curves of solutions) and a grasp. The wheel build runs
``python -m pinik.apps.warmup --ship``, which also copies the compiled code into the
package (``pinik/kernels/compiled``) so that every install of the wheel starts
with it. ``pinik warmup`` does the same for an install made another way (an
editable checkout, a container image before it is frozen).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from collections.abc import Callable

import numpy as np

from pinik.batch.solve import solve_many
from pinik.collision.shapes import Cylinder
from pinik.collision.world import World
from pinik.hands.goals import grasp_goals
from pinik.hands.grasp import grasp
from pinik.hands.hand import load_hand
from pinik.ik.solve import solve
from pinik.ik.targets import Target, Targets
from pinik.kernels import jit
from pinik.model.loading import load_robot
from pinik.path.tunnel import track

Q = np.array([0.3, 1.2, -0.8, 0.5, 0.9, -0.4])
"""A configuration of the paper arm whose tip poses the warm-up targets."""


def _tasks() -> list[tuple[str, Callable[[], object]]]:
    arm = load_robot("paper_arm")
    pose = arm.fk(Q)
    target = Target.pose(pose.translation, pose.rotation)
    world = World()
    world.add_box("block", size=(0.2, 0.2, 0.2), placement=_shift(0.6, 0.6, 0.1))
    elbow = Target.position(arm.frame_placement(Q, "link3").translation, frame="link3")
    points = [arm.fk(Q + 0.02 * i).translation for i in range(4)]
    poses = np.stack([arm.fk(Q + 0.05 * i).homogeneous for i in range(4)])
    inside = Target.position((0.6, 0.6, 0.1))
    path = [Target.position(p) for p in points]
    upright = [Target.upright(p, axis=(0, 0, 1)) for p in points]  # curves of solutions
    hand = load_hand("human_hand")
    cylinder = Cylinder(radius=0.03, length=0.15)
    return [
        ("one solution", lambda: solve(arm, target, seed=0)),
        ("all solutions", lambda: solve(arm, target, all_solutions=True, seed=0)),
        ("several solutions", lambda: solve(arm, target, max_solutions=3, seed=0)),
        ("a time limit", lambda: solve(arm, target, all_solutions=True, time_limit=0.5, seed=0)),
        ("a start", lambda: solve(arm, target, start=Q, seed=0)),
        ("a position", lambda: solve(arm, Target.position(points[0]), seed=0)),
        ("upright", lambda: solve(arm, Target.upright(points[0], axis=(0, 0, 1)), seed=0)),
        ("the paper preset", lambda: solve(arm, target, preset="paper", seed=0)),
        ("unreachable", lambda: solve(arm, Target.position((5.0, 0.0, 0.0)), seed=0)),
        ("a target set", lambda: solve(arm, {arm.tip: target, "link3": elbow}, seed=0)),
        ("with a world", lambda: solve(arm, target, world=world, seed=0)),
        ("all with a world", lambda: solve(arm, target, world=world, all_solutions=True, seed=0)),
        ("only in collision", lambda: solve(arm, inside, world=world, seed=0, time_limit=2.0)),
        ("a batch", lambda: solve_many(arm, Targets.poses(poses), progress=False)),
        ("a path", lambda: track(arm, path, seed=0)),
        ("a path, a world", lambda: track(arm, path, world=world, seed=0)),
        ("an upright path", lambda: track(arm, upright, seed=0)),
        ("a ladder", lambda: track(arm, upright, world=world, ladder="always", seed=0)),
        ("a grasp", lambda: grasp(hand, *grasp_goals(cylinder, hand), obj=cylinder, seed=0)),
    ]


def _shift(x: float, y: float, z: float) -> np.ndarray:
    placement = np.eye(4)
    placement[:3, 3] = (x, y, z)
    return placement


def warm_up(report: Callable[[str], None] | None = None) -> float:
    """Make each common kind of call once, so that its kernels are compiled and cached.

    Args:
        report: called with one line per call made (e.g. ``print``); None says nothing.

    Returns:
        The seconds spent compiling [s] (0 when every kernel was already cached).
    """
    before = jit.compile_seconds()
    for name, call in _tasks():
        began = time.perf_counter()
        call()
        if report is not None:
            report(f"  {name}: {time.perf_counter() - began:.2f} s")
    return jit.compile_seconds() - before


def ship() -> None:
    """Copy this process's compiled kernels into the package, where a built wheel keeps them."""
    shutil.rmtree(jit.SHIPPED, ignore_errors=True)
    shutil.copytree(jit.cache_dir(), jit.SHIPPED)
    (jit.SHIPPED / jit.KEY_FILE).write_text(jit.kernel_key())


def main(argv: list[str] | None = None) -> int:
    """``python -m pinik.apps.warmup [--ship]``: compile the kernels of the common calls."""
    parser = argparse.ArgumentParser(prog="python -m pinik.apps.warmup", description=__doc__)
    parser.add_argument(
        "--ship", action="store_true", help="also copy them into the package (the wheel build)"
    )
    args = parser.parse_args(argv)
    print(f"pinik: compiling the kernels into {jit.cache_dir()}", file=sys.stderr)
    spent = warm_up(lambda line: print(line, file=sys.stderr))
    print(f"pinik: {spent:.1f} s compiling", file=sys.stderr)
    if args.ship:
        ship()
    return 0


if __name__ == "__main__":
    sys.exit(main())
