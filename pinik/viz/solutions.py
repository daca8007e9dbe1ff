"""Every solution of one IK target in meshcat: :func:`show_solutions`.

The scene holds the target (a point; for pose targets also a triad of axes, red
x, green y, blue z; for upright targets the axis), the best solution drawn
solid (node ``robot``), each other distinct solution ``result.solutions[k]`` as a
translucent ghost coloured by its cost (all ghosts are one meshcat object
under ``solutions``, which sends each link's mesh once), and an animation
that moves the solid robot through the solutions one by one (meshcat's
Animations panel: drag its time slider; solution k is shown from t = k s). The
ghosts can be hidden in meshcat's scene tree (Scene ▸ meshcat ▸ solutions).
An unreachable target shows the closest configuration and a line from the tip
to the target (``miss/line``) labelled with the distance. With a world, its
obstacles are drawn and the links in contact red.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import meshcat.animation
import meshcat.geometry as g
import numpy as np
import pinocchio as pin

from pinik.core.errors import InvalidArgumentError
from pinik.ik.targets import Target
from pinik.ik.targetset import TargetSet
from pinik.viz.scene import GHOST_CELL, SOLID_CELL, Scene, png_bytes, thin_visuals

if TYPE_CHECKING:
    from pinik.collision.world import World
    from pinik.ik.result import IKResult
    from pinik.model.robot import Robot
    from pinik.viz.searchplot import SearchTrace

__all__ = [
    "GHOST_ALPHA",
    "GHOST_CELL",
    "MAX_GHOSTS",
    "SOLID_CELL",
    "ghost_colors",
    "ghost_visuals",
    "show_solutions",
]

MAX_GHOSTS = 24
"""Ghosts drawn by default (a page holds the ghosts' meshes once, and each ghost's poses)."""
GHOST_ALPHA = 0.35
"""Opacity of a ghost."""
HOLD_FRAMES = 30
"""Animation frames each solution is held for (at 30 frames per second: 1 s)."""
_MISS_COLOR = 0x111111
_TARGET_COLOR = 0xE377C2


class _Plane(g.Geometry):
    """three.js's PlaneGeometry: a rectangle in the x-y plane, facing +z."""

    def __init__(self, width: float, height: float) -> None:
        super().__init__()
        self.width, self.height = float(width), float(height)

    def lower(self, object_data):
        """The geometry as three.js JSON."""
        return {
            "uuid": self.uuid,
            "type": "PlaneGeometry",
            "width": self.width,
            "height": self.height,
            "widthSegments": 1,
            "heightSegments": 1,
        }


def ghost_colors(costs) -> list[tuple[float, float, float, float]]:
    """RGBA (alpha :data:`GHOST_ALPHA`) of each cost on the viridis colormap, log scale.

    The lowest cost is dark purple, the highest yellow; equal costs share the
    colormap's middle.
    """
    from matplotlib import colormaps

    c = np.log10(np.maximum(np.asarray(costs, dtype=float), 1e-16))
    span = float(c.max() - c.min()) if c.size else 0.0
    t = (c - c.min()) / span if span > 0 else np.full(c.shape, 0.5)
    cmap = colormaps["viridis"]
    rgb = [cmap(float(x)) for x in t]
    return [(float(c[0]), float(c[1]), float(c[2]), GHOST_ALPHA) for c in rgb]


def ghost_visuals(visual_model: pin.GeometryModel, cell: float = GHOST_CELL) -> pin.GeometryModel:
    """A light copy of a visual model for ghosts: :func:`~pinik.viz.scene.thin_visuals` at ``cell``.

    A ghost of the UR5 then takes about a tenth of the page its DAE files would.
    """
    return thin_visuals(visual_model, cell)


def _turn(z, v) -> np.ndarray:
    """A rotation taking the unit z axis onto the direction ``v``."""
    return pin.Quaternion.FromTwoVectors(np.asarray(z, float), np.asarray(v, float)).matrix()


def _draw_target(
    scene: Scene, target: Target, base: pin.SE3, size: float, node: str = "target"
) -> np.ndarray:
    """The target at ``base`` (the robot's base frame in the scene); returns its position."""
    p = base.act(np.asarray(target.position_goal, float))
    scene.add_sphere(f"{node}/point", 0.02 * size, p, _TARGET_COLOR)
    length, radius = 0.15 * size, 0.006 * size
    axes = []
    if target.kind.rotation and target.rotation_goal is not None:
        R = base.rotation @ np.asarray(target.rotation_goal, float)
        axes = [("x", R[:, 0], 0xD62728), ("y", R[:, 1], 0x2CA02C), ("z", R[:, 2], 0x1F77B4)]
    elif target.kind.axes and target.axis is not None:
        axes = [("axis", base.rotation @ np.asarray(target.axis, float), 0x1F77B4)]
    for name, v, color in axes:
        M = pin.SE3(_turn([0, 0, 1], v), p + 0.5 * length * v)
        scene.add_cylinder(f"{node}/{name}", radius, length, M, color)
    return p


def _set_terms(robot: Robot, tset, q: np.ndarray) -> list[tuple[str, Target, str]]:
    """Each term of a target set as (label, its goal in the base frame, its frame).

    A relative term's goal is where its frame should be given where the other
    frame is at ``q``.
    """
    out = []
    for t, name in zip(tset.targets, tset.names):
        if t.relative_to is None:
            out.append((name, t, t.frame))
            continue
        M = robot.frame_placement(q, t.relative_to)
        p = M.act(np.asarray(t.position_goal, float))
        rot = None if t.rotation_goal is None else M.rotation @ t.rotation_goal
        goal = Target.position(p) if rot is None else Target.pose(p, rot)
        out.append((name, goal, t.frame))
    return out


def _label(scene: Scene, node: str, text: str, position, facing, width: float) -> None:
    """Text on a transparent square at ``position``, facing the horizontal direction ``facing``."""
    texture = g.GenericTexture(
        {"type": "_text", "text": text, "font_size": 48, "font_face": "sans-serif"}
    )
    material = g.MeshBasicMaterial(map=texture, transparent=True, opacity=1.0)
    scene.vis[node].set_object(g.Mesh(_Plane(width, width), material))
    n = np.array([facing[0], facing[1], 0.0])
    n = n / np.linalg.norm(n) if np.linalg.norm(n) > 1e-9 else np.array([0.0, -1.0, 0.0])
    up = np.array([0.0, 0.0, 1.0])
    M = np.eye(4)
    M[:3, :3] = np.column_stack([np.cross(up, n), up, n])
    M[:3, 3] = position
    scene.vis[node].set_transform(M)


def _legend_png(costs: list[float], colors) -> bytes:
    """A strip that maps ghost colours to solutions and costs (PNG)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.2, 1.25), dpi=90, layout="constrained")
    ax = fig.subplots()
    x = np.log10(np.maximum(np.asarray(costs, float), 1e-16))
    ax.scatter(x, np.zeros_like(x), c=[c[:3] for c in colors], s=90, edgecolors="k")
    for k, v in enumerate(x):
        ax.annotate(
            str(k), (v, 0.0), xytext=(0, 7), textcoords="offset points", fontsize=7, ha="center"
        )
    ax.set_yticks([])
    ax.set_ylim(-1, 1.6)
    ax.set_xlabel("log10 cost of solution k (the paper's objective; 0: the best, solid)")
    return png_bytes(fig)


def _size(robot: Robot, q: np.ndarray, target_position: np.ndarray) -> float:
    """A length for the scene [m]: how far the robot's joints and the target are from the origin."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    reach = max((float(np.linalg.norm(M.translation)) for M in data.oMi), default=0.0)
    return max(reach, float(np.linalg.norm(target_position)), 0.3)


def _step_through(scene: Scene, view_name: str, qs: list[np.ndarray]) -> None:
    """Animation whose time k [s] shows solution k on the solid robot (paused at the start).

    Solutions are free of the world they were solved against, so the frames
    colour no contacts (red copies an animation binds to would show before it
    plays).
    """
    anim = meshcat.animation.Animation(default_framerate=30)
    view = scene.robots[view_name]
    for k, q in enumerate(qs):
        for frame_no in (k * HOLD_FRAMES, (k + 1) * HOLD_FRAMES - 1):
            with anim.at_frame(scene.vis, frame_no) as frame:
                view.record(frame, q, False)
    scene.vis.set_animation(anim, play=False, repetitions=1)


def show_solutions(
    robot: Robot,
    result: IKResult,
    *,
    target: Target | None = None,
    world: World | None = None,
    scene: Scene | None = None,
    live: bool = False,
    max_ghosts: int = MAX_GHOSTS,
    trace: SearchTrace | None = None,
    title: str | None = None,
) -> Scene:
    """Draw a :func:`pinik.solve` result: the target, the best solution, the others as ghosts.

    The exported page (:meth:`Scene.export_html`) is about 0.9 MB for the
    paper arm with a few ghosts; a robot with mesh files is drawn from thinned
    meshes (:data:`SOLID_CELL`, the ghosts :data:`GHOST_CELL`), each sent once
    however many ghosts share it (UR5 with all its solutions: about 2 MB), and an
    embedded search picture adds 0.1–0.5 MB.

    Args:
        robot: the robot solved for.
        result: the answer of :func:`pinik.solve` for ``robot``.
        target: the target (default ``result.target``).
        world: the obstacles solved against (drawn, and links in contact red).
        scene: draw into this scene (default: a new one).
        live: make the new scene a live meshcat viewer (``Scene(live=True)``).
        max_ghosts: ghosts drawn at most (the best ones after the best).
        trace: a :class:`~pinik.viz.searchplot.SearchTrace` of the search
            (:func:`~pinik.viz.searchplot.search_trace`) to show beside the scene.
        title: the page's title.

    Returns:
        The scene (export it, or serve it when live).

    Raises:
        InvalidArgumentError: ``result`` is not an IKResult, or ``max_ghosts`` is negative.
    """
    _check_show_arguments(result, max_ghosts)
    target = result.target if target is None else target
    if scene is None:
        scene = Scene(title or f"pinik solve: {robot.name}", live=live)
    base = robot.base_placement
    best = result.best
    terms, size, goal = _draw_targets(scene, robot, target, best.q)
    if world is not None:
        scene.add_world(world, base)
    sols = list(result.solutions) if result.reached else [best]
    colors = ghost_colors([s.cost for s in sols])
    shown = sols[1 : 1 + max_ghosts]
    _draw_robot(scene, robot, world, best.q, [s.q for s in shown], colors[1 : 1 + len(shown)])
    view = _aim_camera(scene, goal, base.translation, size)
    lines = [_headline(robot, target, result)]
    if result.reached:
        lines += _solution_lines(sols, shown, colors)
        if shown:
            _step_through(scene, "robot", [s.q for s in sols[: 1 + len(shown)]])
    else:
        lines += _draw_misses(scene, robot, result, terms, goal, view, size)
    if world is not None:
        lines.append(f"Obstacles in grey ({len(world)}); links in contact red.")
    scene.caption = "\n".join(lines)
    _add_images(scene, sols, colors, len(shown), trace)
    return scene


def _check_show_arguments(result, max_ghosts) -> None:
    """Refuse a result that is not an IKResult and a ``max_ghosts`` that is not a count."""
    from pinik.ik.result import IKResult

    if not isinstance(result, IKResult):
        raise InvalidArgumentError(
            f"show_solutions needs the IKResult of pinik.solve, got {type(result).__name__}"
        )
    if isinstance(max_ghosts, bool) or not isinstance(max_ghosts, int) or max_ghosts < 0:
        raise InvalidArgumentError(f"max_ghosts must be a whole number ≥ 0, got {max_ghosts!r}")


def _draw_targets(
    scene: Scene, robot: Robot, target, q: np.ndarray
) -> tuple[list | None, float, np.ndarray]:
    """Draw the target (or every term of a target set) in the world frame.

    Returns:
        The set's terms (None for one target), the scene's size [m] and the goal
        the camera looks at (the mean of a set's goal positions) [m].
    """
    base = robot.base_placement
    terms = _set_terms(robot, target, q) if isinstance(target, TargetSet) else None
    if terms is None:
        size = _size(robot, q, base.act(np.asarray(target.position_goal, float)))
        return None, size, _draw_target(scene, target, base, size)
    points = [base.act(np.asarray(term.position_goal, float)) for _, term, _ in terms]
    size = _size(robot, q, np.mean(points, axis=0))
    for k, (_, term, _) in enumerate(terms):
        _draw_target(scene, term, base, size, node=f"target/{k}")
    return terms, size, np.mean(points, axis=0)


def _draw_robot(
    scene: Scene,
    robot: Robot,
    world: World | None,
    q: np.ndarray,
    ghosts: list[np.ndarray],
    colors,
) -> None:
    """Draw the solid robot at ``q`` (links in contact with ``world`` red) and the ghosts."""
    visual = robot.geometry("visual")
    checked = world is not None
    scene.add_robot(
        "robot",
        robot.model,
        visual,
        q,
        robot=robot if checked else None,
        world=world,
        show_collisions=checked,
        cell=SOLID_CELL,
    )
    if ghosts:
        scene.add_ghosts("solutions", robot.model, visual, ghosts, colors)


def _aim_camera(scene: Scene, goal: np.ndarray, origin: np.ndarray, size: float) -> np.ndarray:
    """Look at the middle of the goal and the robot's base from a corner; the view direction."""
    centre = 0.5 * (goal + origin)
    camera = centre + size * np.array([1.0, -1.35, 0.9])
    scene.set_camera(camera, centre)
    return camera - centre


def _draw_misses(
    scene: Scene,
    robot: Robot,
    result: IKResult,
    terms: list | None,
    goal: np.ndarray,
    view: np.ndarray,
    size: float,
) -> list[str]:
    """Draw how far the best answer stays from the target (each target of a set it missed).

    Returns:
        One caption line per target missed.
    """
    base = robot.base_placement
    best = result.best
    if terms is None:
        return [_draw_miss(scene, robot, best, goal, base, view, size)]
    missed = set(result.failed_targets)
    lines = []
    for k, (name, term, frame) in enumerate(terms):
        if name in missed:
            at = base.act(np.asarray(term.position_goal, float))
            tip = base.act(robot.frame_placement(best.q, frame).translation)
            lines.append(
                _draw_miss(
                    scene, robot, best, at, base, view, size, node=f"miss/{k}", tip=tip, what=name
                )
            )
    return lines


def _add_images(scene: Scene, sols: list, colors, nshown: int, trace: SearchTrace | None) -> None:
    """Add the ghost colour legend (when ghosts are drawn) and the search picture (with a trace)."""
    if nshown:
        drawn = 1 + nshown
        scene.add_image(
            _legend_png([s.cost for s in sols[:drawn]], colors[:drawn]),
            "ghost colours: cost of each solution",
        )
    if trace is not None:
        from pinik.viz.searchplot import search_png

        scene.add_image(search_png(trace), "what the global search did")


def _headline(robot: Robot, target, result: IKResult) -> str:
    if isinstance(target, TargetSet):
        names = ", ".join(target.names)
        return (
            f"pinik solve: {robot.name}: a set of {len(target)} targets ({names}) "
            f"— {result.status}."
        )
    p = ", ".join(f"{v:.3f}" for v in np.asarray(target.position_goal, float))
    kind = target.kind.name.lower()
    where = f"{kind} target at ({p}) m"
    found = f", by {result.method}" if result.method != "global search" else ""
    return f"pinik solve: {robot.name}, tip {robot.tip}: {where} — {result.status}{found}."


def _solution_lines(sols, shown, colors) -> list[str]:
    best = sols[0]
    lines = [
        f"{len(sols)} distinct solution{'s' if len(sols) != 1 else ''}; solid: the best "
        f"(cost {best.cost:.3g}, position error {best.position_error:.2g} m)."
    ]
    if shown:
        more = "" if len(shown) == len(sols) - 1 else f" (the best {len(shown)} of {len(sols) - 1})"
        lines.append(
            f"Translucent ghosts: the other solutions{more}, coloured by cost on viridis "
            "(dark purple lowest, yellow highest; legend at the top left); ghost k is "
            "result.solutions[k]; hide them all at solutions in the scene tree "
            "(Open Controls ▸ Scene)."
        )
        lines.append(
            "Step through them: Open Controls ▸ Animations, drag the time slider: "
            f"the solid robot shows solution k from t = k s (k = 0 … {len(shown)})."
        )
    return lines


def _draw_miss(
    scene: Scene,
    robot: Robot,
    best,
    goal,
    base,
    facing,
    size,
    node: str = "miss",
    tip=None,
    what: str = "the target",
) -> str:
    """The line from the closest configuration's tip (or ``tip``) to the target, and its label."""
    if tip is None:
        tip = base.act(robot.fk(best.q).translation)
    scene.add_line(f"{node}/line", np.array([tip, goal]), _MISS_COLOR)
    d = float(np.linalg.norm(goal - tip))
    text = f"{1000 * d:.1f} mm" if d < 1.0 else f"{d:.3f} m"
    _label(
        scene, f"{node}/label", text, 0.5 * (tip + goal) + [0, 0, 0.04 * size], facing, 0.3 * size
    )
    tilt = best.orientation_error
    extra = (
        ""
        if math.isclose(tilt, 0.0) or what != "the target"
        else (f", orientation off by {tilt:.3g} rad")
    )
    return (
        f"Not reached: the closest configuration found (drawn) misses {what} by "
        f"{text}{extra}; the black line runs from its frame to the target."
    )
