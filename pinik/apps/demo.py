"""``pinik demo``: the paper's experiment on a data set, end to end, and its scene as a web page.

For every trajectory of the data set, an object is grasped at the trajectory's
start with the virtual shut grasp, the arm is solved globally for the grasp's
wrist placement (all solutions), and the object is carried along the trajectory,
upright, by adaptive tunneling. The data set's table (and the floor the arm's base
stands on) is the world: the arm, the hand and the held object are kept free of
it and of each other, and every carry is walked again by
:func:`pinik.apps.transport.collision_report`. A task that cannot be done without
collision says so, with the stage and the pair. A summary table closes the run; the scene (table,
places, trajectories, extra obstacles; for the done task with the most arm
solutions, the first on ties: every other arm solution as a translucent ghost,
its tunnel and its virtual shut grasp (:func:`pinik.viz.add_virtual_grasp`); and
an animation of every transport) is written as one offline HTML page.
``--world scene.json`` adds obstacles (in the data set's world frame, like the
table) to the table and the floor.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pinik.core.errors import InvalidWorldError
from pinik.core.output import writable_path
from pinik.core.tables import format_table

if TYPE_CHECKING:
    from pinik.collision.world import World

DEFAULT_EXPORT = Path("out/demo.html")


@dataclass(frozen=True)
class TaskSummary:
    """How one transport task of the demo went (one row of its table).

    Attributes:
        task: the trajectory's name.
        kind: ``"lift"`` or ``"push"``.
        arm_solutions: distinct arm solutions for the grasp's wrist placement.
        path_reached: every point of the carry was reached.
        max_joint_step: largest joint step along the carry [rad] (None without a path).
        fingertip_error: largest fingertip error of the grasp [m] (None without a grasp).
        collision_free: the grasp is free of collisions.
        failed: the stage that failed (``"grasp"``, ``"arm"``, ``"path"``), or None.
        time: wall-clock time of the task [s].
        reason: why the stage failed, in one sentence (the pair that collides), or None.
        configurations: configurations walked by the collision report (0 without one).
        worst_overlap: deepest overlap of any pair in the walk [m] (None without one).
    """

    task: str
    kind: str
    arm_solutions: int
    path_reached: bool
    max_joint_step: float | None
    fingertip_error: float | None
    collision_free: bool
    failed: str | None
    time: float
    reason: str | None = None
    configurations: int = 0
    worst_overlap: float | None = None

    def row(self) -> list[str]:
        """The task as a row of the demo's table."""
        return [
            self.task,
            self.kind,
            str(self.arm_solutions),
            "yes" if self.path_reached else "NO",
            "-" if self.max_joint_step is None else f"{self.max_joint_step:.3f}",
            "-" if self.fingertip_error is None else f"{self.fingertip_error * 1e3:.4f}",
            "yes" if self.collision_free else "NO",
            "-" if self.worst_overlap is None else f"{self.worst_overlap * 1e3:.2f}",
            "done" if self.failed is None else f"NO ({self.failed})",
            f"{self.time:.2f}",
        ]


_HEADERS = [
    "task",
    "kind",
    "arm solutions",
    "path reached",
    "max joint step [rad]",
    "fingertip error [mm]",
    "grasp collision-free",
    "worst overlap [mm]",
    "result",
    "time [s]",
]


def run_demo(
    dataset: str = "I",
    arm_name: str = "paper_arm",
    hand_name: str = "human_hand",
    export: str | Path | None = DEFAULT_EXPORT,
    open_viewer: bool = False,
    seed: int = 0,
    as_json: bool = False,
    tasks: int | None = None,
    world: World | str | Path | None = None,
) -> int:
    """Run the grasp-and-transport demo; returns the exit status (0: every task done).

    Args:
        dataset: data set ``"I"`` or ``"II"``.
        arm_name: the arm (a name or URDF for :func:`pinik.load_robot`).
        hand_name: the hand (for :func:`pinik.load_hand`).
        export: the HTML page to write (None: none).
        open_viewer: also show a live meshcat viewer.
        seed: seed of the first task's searches (task ``i`` uses ``seed + i``).
        as_json: print JSON instead of the table.
        tasks: only the first ``tasks`` tasks (None: all).
        world: extra obstacles, a :class:`pinik.World` or its JSON file, in the
            data set's world frame (the frame of its table and places). They are
            added to the table and the floor; the arm, the hand and the held
            object are kept free of them too, and they are drawn in the page.

    Raises:
        OutputPathError: ``export`` cannot be written (checked before any work).
        InvalidWorldError: ``world`` cannot be read, or an obstacle's name is
            taken by the data set's own (``"table"``, ``"floor"``).
    """
    if export is not None:
        export = writable_path(export, "page")
    extra = _extra_world(world)
    from pinik.apps.datasets import load_dataset
    from pinik.apps.rig import attach_hand
    from pinik.collision.shapes import Cylinder
    from pinik.hands.hand import load_hand
    from pinik.model.loading import load_robot

    began = time.perf_counter()
    data = load_dataset(dataset)
    rig = attach_hand(load_robot(arm_name), load_hand(hand_name))
    obj = Cylinder(radius=0.03, length=data.object_height)
    world = _task_world(data, rig, extra)
    chosen = list(data.trajectories)[: tasks or None]
    results = _run_tasks(data, rig, obj, world, chosen, seed, as_json)
    page = None
    if export is not None or open_viewer:
        page = _scene(data, rig, obj, results, export, open_viewer, arm_name, hand_name, extra)
    summary = [_summarise(trajectory, res, elapsed) for trajectory, res, elapsed in results]
    total = time.perf_counter() - began
    ok = all(s.failed is None for s in summary)
    if as_json:
        _print_json(data.name, arm_name, hand_name, summary, ok, total, page, world.names)
    else:
        _print_report(data.name, arm_name, hand_name, summary, total, page, world.names)
    return 0 if ok else 1


def _task_world(data, rig, extra: World | None) -> World:
    """The obstacles of the tasks in the arm's base frame: the table, the floor, ``extra``.

    The floor counts when the arm's base reaches below the table top; ``extra``
    is in the data set's world frame.
    """
    from pinik.apps.datasets import world_of
    from pinik.apps.rig import base_bottom

    floor = data.base.translation[2] + base_bottom(rig.arm)
    world = world_of(data, floor=floor if floor < data.table.height else None, base_frame=True)
    if extra is not None:
        world = _joined(world, extra, data.base.inverse())
    return world


def _extra_world(world) -> World | None:
    """The extra obstacles of ``run_demo(world=)``: a World, or read from its JSON file."""
    from pinik.collision.world import World

    if world is None or isinstance(world, World):
        return world
    if isinstance(world, (str, Path)):
        return World.from_file(world)
    raise InvalidWorldError(
        f"world must be a pinik.World or the path of its JSON file, got {type(world).__name__}"
    )


def _joined(world: World, extra: World, into) -> World:
    """``world`` with the obstacles of ``extra`` (world frame) moved by ``into`` (to base frame).

    Raises:
        InvalidWorldError: an obstacle of ``extra`` has the name of one of ``world``.
    """
    from pinik.collision.world import Obstacle

    joined = world.copy()
    for o in extra:
        if o.name in joined:
            raise InvalidWorldError(
                f"obstacle name {o.name!r} is the data set's own ({', '.join(world.names)}): "
                "rename it in the world file"
            )
        joined.add(Obstacle(o.name, o.kind, o.size, into * o.placement, o.path))
    return joined


def _run_tasks(data, rig, obj, world, trajectories, seed: int, quiet: bool) -> list:
    """Grasp and carry ``obj`` along each trajectory: (trajectory, TransportResult, time)."""
    from pinik.apps.transport import transport
    from pinik.core.progress import Progress

    results = []
    bar = Progress(len(trajectories), enabled=not quiet)
    for i, trajectory in enumerate(trajectories):
        bar.update(i, trajectory.name)
        started = time.perf_counter()
        points = data.in_base_frame(trajectory.points)
        res = transport(rig, obj, points, world=world, seed=seed + i)
        results.append((trajectory, res, time.perf_counter() - started))
    bar.update(len(trajectories), "done")
    return results


def _summarise(trajectory, res, elapsed: float) -> TaskSummary:
    return TaskSummary(
        task=trajectory.name,
        kind=trajectory.kind,
        arm_solutions=0 if res.arm is None else len(res.arm.solutions),
        path_reached=bool(res.path is not None and res.path.all_reached),
        max_joint_step=None if res.path is None else float(res.path.max_joint_step),
        fingertip_error=None if res.grasp is None else float(res.grasp.max_error),
        collision_free=bool(res.grasp is not None and res.grasp.collision_free),
        failed=res.failed,
        time=elapsed,
        reason=res.reason,
        configurations=0 if res.report is None else res.report.configurations,
        worst_overlap=None if res.report is None else res.report.worst_overlap,
    )


def _print_json(dataset, arm_name, hand_name, summary, ok, total, page, obstacles) -> None:
    payload = {
        "dataset": dataset,
        "arm": arm_name,
        "hand": hand_name,
        "obstacles": list(obstacles),
        "tasks": [asdict(s) for s in summary],
        "all_reached": ok,
        "time": total,
        "export": None if page is None else str(page),
    }
    json.dump(payload, sys.stdout, indent=2, default=float)
    sys.stdout.write("\n")


def _print_report(dataset, arm_name, hand_name, summary, total, page, obstacles) -> None:
    print(
        f"pinik demo: data set {dataset}, {arm_name} with {hand_name}, "
        f"{len(summary)} transport tasks, obstacles: {', '.join(obstacles)}"
    )
    print(format_table(_HEADERS, [s.row() for s in summary]))
    failed = [s for s in summary if s.failed]
    print(
        f"{len(summary) - len(failed)}/{len(summary)} tasks done, {len(failed)} impossible "
        f"without collision or large joint steps, in {total:.1f} s"
    )
    for s in failed:
        print(f"  {s.task}: {s.failed} stage: {s.reason}")
    if page is not None:
        print(f"scene written to {page} (open it in a browser; it works offline)")


def _scene(data, rig, obj, results, export, open_viewer, arm_name, hand_name, extra=None):
    from pinik.viz import PALETTE, Scene, add_virtual_grasp
    from pinik.viz.scene import SOLID_CELL

    scene = Scene(f"pinik demo: data set {data.name}", live=open_viewer)
    scene.add_dataset(data)
    if extra is not None:
        scene.add_world(extra)
    base = data.base
    done = [(t, r) for t, r, _ in results if r.ok]  # a failed carry is not shown as done
    tracks, placements = [], []
    for _, res in done:
        tracks.append(res.configurations(rig))
        placements.extend(base * M for M in res.object_placements(rig))
    first_q = tracks[0][0] if tracks else rig.configuration(rig.arm.neutral(), rig.hand.neutral())
    scene.add_robot("robot", rig.model, rig.visual_model, first_q, base=base, cell=SOLID_CELL)
    if done:  # the layers of the done task with the most arm solutions (the first on ties)
        trajectory, res = max(done, key=lambda d: len(d[1].arm.solutions))
        others = res.arm.solutions[1:]  # every other arm solution, a ghost
        if others:
            qs = [rig.configuration(sol.q, res.grasp.q) for sol in others]
            colors = [PALETTE[k % len(PALETTE)] for k in range(len(others))]
            scene.add_ghosts("solutions", rig.model, rig.visual_model, qs, colors, base=base)
        add_virtual_grasp(scene, rig.hand, res.grasp, base=base * rig.arm.base_placement)
        carrier = rig.arm.with_tool(res.carry_tool, name="held_object")
        scene.add_tunnel("tunnel", carrier, res.path, base)
        scene.add_shape("object", obj, placement=placements[0])
        scene.add_points("targets", [base.act(p) for p in res.points], radius=0.004)
        scene.animate([("robot", np.vstack(tracks))], [("object", placements)])
    centre = np.array([*data.table.center, data.table.height])
    scene.set_camera(centre + np.array([0.25, -0.75, 0.5]), centre + np.array([-0.15, 0.0, 0.1]))
    lines = [
        f"pinik: {arm_name} with {hand_name}, data set {data.name} — "
        f"{len(done)} of {len(results)} transport tasks done (animation loops)."
    ]
    for t, r, _ in results:
        if not r.ok:
            lines.append(f"{t.name}: not done ({r.failed} stage): {r.reason}")
    if done:
        ghosts = len(res.arm.solutions) - 1
        lines.append(
            f"Ghost{'s' if ghosts != 1 else ''} in colour: {ghosts} other collision-free arm "
            f"solution{'s' if ghosts != 1 else ''} for the grasp of {trajectory.name}; purple: "
            "its tunnel; violet: its virtual shut chain, with the orientation stick (green) "
            "and the aim stick (blue); red: lifted, green: pushed trajectories."
        )
    scene.caption = "\n".join(lines)
    page = scene.export_html(export) if export is not None else None
    if open_viewer:
        scene.serve()
    return page
