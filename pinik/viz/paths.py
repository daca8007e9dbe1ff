"""``show_path``: a tracked path in meshcat, with its tunnel and the paper's plots beside it.

The page shows the robot animated along the path (one key frame per point),
the tip's trajectory as a line through its points, the targets (grey, red where
missed), the tunnel in task space (:meth:`Scene.add_tunnel`; not for a path the
ladder made), a red ball where the path breaks, the world's obstacles, and the
plots of :mod:`pinik.viz.pathplot` (joint bands, or the ladder's rungs; joint
speed, tilt or orientation deviation, position residual) in a panel beside
the scene. A page of a 20-point path of the paper arm is about 1.2 MB
(meshcat's viewer is about 0.85 MB of it, the four plots about 0.15 MB). The
robot is drawn from its meshes thinned on :data:`~pinik.viz.scene.SOLID_CELL`
(each sent once; key frames hold poses only): a 50-point Panda path with a
world is about 2.7 MB. Pages of shipped robots stay below :data:`PAGE_LIMIT`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from pinik.core.errors import InvalidArgumentError
from pinik.viz.pathplot import PLOT_TITLES, path_pngs
from pinik.viz.scene import LIFT_COLOR, SOLID_CELL, Scene

if TYPE_CHECKING:
    from pinik.collision.world import World
    from pinik.ik.targets import Target
    from pinik.model.robot import Robot
    from pinik.path.tunnel import PathResult

PAGE_LIMIT = 5_000_000
"""Largest page size of a shipped robot's path [bytes]."""
TARGET_COLOR = 0x555555
MISSED_COLOR = 0xD62728


def _checked(robot, path, targets, others) -> list:
    from pinik.model.robot import Robot
    from pinik.path.tunnel import PathResult, as_targets

    if not isinstance(robot, Robot):
        raise InvalidArgumentError("show_path needs a pinik.Robot (from pinik.load_robot)")
    for p in (path, *(others or ())):
        if not isinstance(p, PathResult):
            raise InvalidArgumentError(
                f"show_path needs pinik.PathResult paths (from pinik.track), got {type(p).__name__}"
            )
        if p.q.ndim != 2 or p.q.shape[1] != robot.nq:
            raise InvalidArgumentError(
                f"the path's configurations have shape {p.q.shape}; {robot.name} needs "
                f"(n, {robot.nq}): show the path with the robot it was tracked with"
            )
    if targets is None:
        return []
    targets = as_targets(targets)
    if len(targets) != len(path.q):
        raise InvalidArgumentError(
            f"{len(targets)} targets for a path of {len(path.q)} points: "
            "pass the path's own targets"
        )
    return targets


def show_path(
    robot: Robot,
    path: PathResult,
    *,
    targets: Sequence[Target] | np.ndarray | None = None,
    world: World | None = None,
    scene: Scene | None = None,
    live: bool = False,
    base: pin.SE3 | None = None,
    others: Sequence[PathResult] | None = None,
    plots: bool = True,
    frames_per_step: int = 8,
) -> Scene:
    """Draw a tracked path: the robot animated along it, its trajectory, targets and tunnel.

    Args:
        robot: the robot the path was tracked with.
        path: from :func:`pinik.track`.
        targets: the path's targets (Targets or an (n, 3) array [m], base frame);
            drawn as points, and they decide whether the angle plot is the tilt
            (upright targets) or the orientation deviation. Default: not drawn.
        world: obstacles to draw (in the robot's base frame, as for :func:`pinik.track`).
        scene: draw into this scene (default: a new :class:`~pinik.viz.Scene`).
        live: the new scene drives a live meshcat viewer.
        base: placement of the robot's universe in the scene (default identity).
        others: other paths of the same targets, drawn lighter in the plots (default:
            the runs from the other starts ``track`` tried, ``path.others``; ``()``: none).
        plots: put the plots beside the scene (:meth:`~pinik.viz.Scene.add_image`).
        frames_per_step: animation frames between consecutive points.

    Returns:
        The scene; :meth:`Scene.export_html` writes it as one offline page.

    Raises:
        InvalidArgumentError: a robot, path or targets that do not go together.
    """
    targets = _checked(robot, path, targets, others)
    base = pin.SE3.Identity() if base is None else base
    if scene is None:
        scene = Scene(f"pinik: path of {robot.name}", live=live)
    frame = base * robot.base_placement  # the robot's base frame in the scene
    _draw_robot(scene, robot, path, world, base)
    tips = _draw_trajectory(scene, robot, path, targets, frame)
    if path.ladder is None:
        scene.add_tunnel("tunnel", robot, path, frame)
    for b in path.breaks:  # where the path breaks, a red ball at the tip
        scene.add_sphere(f"breaks/{b.index}", 0.015, tips[b.index], MISSED_COLOR, 0.5)
    scene.animate([("robot", path.q)], frames_per_step=frames_per_step, play=False)
    if plots:
        for name, png in path_pngs(robot, path, targets=targets or None, others=others).items():
            scene.add_image(png, PLOT_TITLES[name])
    reach = max(float(np.linalg.norm(tips - frame.translation, axis=1).max()), 0.3)
    centre = 0.5 * (tips.mean(axis=0) + frame.translation)
    scene.set_camera(centre + reach * np.array([0.9, -1.3, 0.8]), centre)
    scene.caption = _caption(robot, path)
    return scene


def _draw_robot(
    scene: Scene, robot: Robot, path: PathResult, world: World | None, base: pin.SE3
) -> None:
    """Draw the world's obstacles and the robot at the path's first point (contacts red)."""
    if world is not None:
        scene.add_world(world, base * robot.base_placement)
    scene.add_robot(
        "robot",
        robot.model,
        robot.geometry("visual"),
        path.q[0],
        base=base,
        robot=robot,
        world=world,
        cell=SOLID_CELL,
    )


def _draw_trajectory(
    scene: Scene, robot: Robot, path: PathResult, targets: list, frame: pin.SE3
) -> np.ndarray:
    """Draw the tip's trajectory (a line through its points) and the targets (red where missed).

    Returns:
        The tip positions in the scene [m], one row per point of the path.
    """
    tips = np.array([frame.act(robot.fk(q).translation) for q in path.q])
    scene.add_line("trajectory", tips, LIFT_COLOR)
    scene.add_points("trajectory_points", tips, radius=0.004, color=LIFT_COLOR)
    for i, t in enumerate(targets):
        color = TARGET_COLOR if path.reached[i] else MISSED_COLOR
        scene.add_sphere(f"targets/{i}", 0.006, frame.act(t.position_goal), color, 0.6)
    return tips


def _caption(robot: Robot, path: PathResult) -> str:
    head = (
        f"pinik: {robot.name}, {len(path.q)} points, {int(path.reached.sum())} reached, "
        f"max joint step {path.max_joint_step:.3f} rad, {path.elapsed:.2f} s, {path.status}."
    )
    breaks = f" Red balls: the {len(path.breaks)} breaks." if path.breaks else ""
    if path.ladder is not None:
        counts = [len(q) for q in path.ladder]
        return "\n".join(
            [
                head,
                f"Kept: the ladder's best path through {sum(counts)} rungs "
                f"({min(counts)}-{max(counts)} a point).",
                "Red: the tip's trajectory; grey: targets (red where missed)." + breaks,
                "Play the path: Open Controls > Animations.",
            ]
        )
    tried = len(path.candidates)
    abandoned = sum(1 for misses, _ in path.candidates if misses < 0)
    return "\n".join(
        [
            head,
            f"Kept: start {path.start_index}{' (slid)' if path.slid else ''} of {tried} runs "
            f"tried ({abandoned} abandoned once worse than the best).",
            "Red: the tip's trajectory; grey: targets (red where missed); "
            "purple: the tunnel (how far each point's box lets the tip move)." + breaks,
            "Play the path: Open Controls > Animations.",
        ]
    )
