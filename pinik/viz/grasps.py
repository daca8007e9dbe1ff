"""``show_grasp``: a virtual shut grasp in meshcat, stage by stage (paper §III-C, Fig. 3 and 5).

The page shows the object, the fingertip goals (the thumb's in orange), the
virtual finger's goal (the mean of the finger goals, a larger violet sphere),
the virtual shut chain the grasp solved, drawn as its own Pinocchio model
(:attr:`pinik.hands.virtual.VirtualChain.robot`, with capsules along its links built
by :func:`chain_geometry`, in violet), the orientation stick (green, from the
virtual finger's root along the palm) and the aim stick (blue, from the
virtual finger's goal), and the hand at the answer. The page opens on the
finished grasp; its animation (paused until played) goes from the answer through
the grasp's stages:

1. ``virtual chain``: the thumb and palm joints and the wrist the chain gives,
   the fingers at rest;
2. ``fingers``: every real finger solved on its own (before the polish);
3. ``polish``: the answer.

The caption lists each stage's fingertip errors and the distances of the
fingertips from the object's surface. A grasp page is about 1.3 MB
(meshcat's viewer about 0.85 MB, the human hand's meshes most of the rest);
pages of shipped hands stay below :data:`PAGE_LIMIT`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin

from pinik.core.errors import InvalidArgumentError
from pinik.viz.pathplot import PLOT_DPI
from pinik.viz.scene import ORANGE, Scene, png_bytes

if TYPE_CHECKING:
    from pinik.collision.shapes import Shape
    from pinik.hands.grasp import GraspResult
    from pinik.hands.hand import Hand

PAGE_LIMIT = 5_000_000
"""Largest page size of a shipped hand's grasp [bytes]."""
VIRTUAL_COLOR = (0.55, 0.2, 0.85, 0.8)
"""RGBA of the virtual shut chain."""
GOAL_COLOR = 0x333333
VIRTUAL_GOAL_COLOR = (0.55, 0.2, 0.85, 1.0)
ORIENTATION_STICK_COLOR = 0x2CA02C
AIM_STICK_COLOR = 0x1F77B4
OBJECT_COLOR = (0.9, 0.8, 0.2, 1.0)


def chain_geometry(model: pin.Model, radius: float = 0.003) -> pin.GeometryModel:
    """Visual geometry for a model without any: a sphere at every joint, a capsule along every link.

    A link runs from a joint to each child joint and to each operational frame on it.

    Args:
        model: the model (e.g. a virtual shut chain's).
        radius: the capsules' radius [m] (the spheres are 1.5 times as large).
    """
    geometry = pin.GeometryModel()
    ends: dict[int, list[tuple[str, np.ndarray]]] = {j: [] for j in range(model.njoints)}
    for child in range(1, model.njoints):
        ends[model.parents[child]].append(
            (model.names[child], model.jointPlacements[child].translation)
        )
    for frame in model.frames:
        if frame.type == pin.FrameType.OP_FRAME:
            ends[frame.parentJoint].append((frame.name, frame.placement.translation))
    for j in range(1, model.njoints):
        name = model.names[j]
        geometry.addGeometryObject(
            pin.GeometryObject(f"{name}/joint", j, pin.SE3.Identity(), coal.Sphere(1.5 * radius))
        )
        for end, offset in ends[j]:
            length = float(np.linalg.norm(offset))
            if length < 1e-6:
                continue
            z = np.asarray(offset) / length
            R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), z).matrix()
            placement = pin.SE3(R, 0.5 * np.asarray(offset))
            geometry.addGeometryObject(
                pin.GeometryObject(f"{name}/to_{end}", j, placement, coal.Capsule(radius, length))
            )
    return geometry


@dataclass(frozen=True)
class GraspStage:
    """One stage of a grasp, as drawn.

    Attributes:
        name: ``"virtual chain"``, ``"fingers"`` or ``"polish"``.
        q: the hand configuration.
        wrist: the hand root's placement in the grasp's frame.
        errors: distance of each tip from its goal [m], thumb first.
        contact: signed distance of each tip from the object's surface [m]
            (negative inside; empty without an object).
    """

    name: str
    q: np.ndarray
    wrist: pin.SE3
    errors: np.ndarray
    contact: np.ndarray


def _surface_distances(points: np.ndarray, obj: Shape | None) -> np.ndarray:
    if obj is None:
        return np.zeros(0)
    shape = obj.geometry()
    placement = coal.Transform3s(obj.placement.rotation, obj.placement.translation)
    point = coal.Sphere(1e-9)
    out = []
    for p in points:
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        request.enable_signed_distance = True
        coal.distance(shape, placement, point, coal.Transform3s(np.eye(3), p), request, result)
        out.append(result.min_distance)
    return np.array(out)


def _goals(hand: Hand, result: GraspResult, goals) -> np.ndarray:
    """The goals drawn and measured against: ``goals`` (tips × 3), or the result's own."""
    if goals is None:
        return np.asarray(result.goals, dtype=float)
    arr = np.asarray(goals, dtype=float)
    if arr.shape != (len(hand.tips), 3) or not np.all(np.isfinite(arr)):
        raise InvalidArgumentError(
            f"goals must be finite, one row per tip of {hand.name} (thumb first): "
            f"shape ({len(hand.tips)}, 3), got {arr.shape}"
        )
    return arr


def grasp_stages(
    hand: Hand, result: GraspResult, obj: Shape | None = None, goals=None
) -> list[GraspStage]:
    """The stages of a grasp (virtual chain, fingers, polish), those the result keeps.

    The fingers stage is missing where the answer came from the whole-hand
    search (``result.fingers_q`` is None). Errors are measured against
    ``goals`` (tips × 3, thumb first; default the result's).
    """
    virtual = result.virtual
    if virtual is None:
        raise InvalidArgumentError("the grasp result holds no virtual shut chain to show")
    goals = _goals(hand, result, goals)
    postures = [
        (
            "virtual chain",
            virtual.chain.hand_configuration(hand, virtual.theta),
            virtual.chain.wrist(virtual.theta, virtual.thumb_goal),
        )
    ]
    if result.fingers_q is not None and result.fingers_wrist is not None:
        postures.append(("fingers", result.fingers_q, result.fingers_wrist))
    postures.append(("polish", result.q, result.wrist))
    stages = []
    for name, q, wrist in postures:
        tips = hand.fingertips(q, wrist)
        errors = np.linalg.norm(tips - goals, axis=1)
        stages.append(GraspStage(name, np.array(q), wrist, errors, _surface_distances(tips, obj)))
    return stages


def stick_ends(result: GraspResult, length: float | None = None) -> dict[str, np.ndarray]:
    """End points of the orientation stick and the aim stick (2 × 3 each) [m], grasp frame.

    The orientation stick starts at the virtual finger's root and points along
    :attr:`pinik.hands.virtual.VirtualChain.stick` (its direction in the virtual
    fingertip frame) of the solved chain; the aim stick starts at the virtual
    finger's goal (the mean of the finger goals) along the grasp's aim
    direction (:func:`pinik.hands.virtual.aim_direction`). Both are ``length`` long
    (default: the spread of the finger roots along the stick, at least 3 cm).
    """
    virtual = result.virtual
    if virtual is None:
        raise InvalidArgumentError("the grasp result holds no virtual shut chain to show")
    chain = virtual.chain
    model = chain.robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, chain.robot.q_from_theta(virtual.theta))
    thumb = pin.SE3(np.eye(3), np.asarray(virtual.thumb_goal, dtype=float))
    root = thumb.act(data.oMi[model.getJointId("virtual_0")].translation)
    tip = data.oMf[model.getFrameId("virtual_tip")]
    direction = tip.rotation @ chain.stick
    if length is None:
        length = max(float(np.ptp(chain.root_offsets)), 0.03)
    aim_start = np.asarray(result.goals, dtype=float)[1:].mean(axis=0)
    return {
        "orientation": np.array([root, root + length * direction]),
        "aim": np.array([aim_start, aim_start + length * np.asarray(virtual.aim)]),
    }


def add_virtual_grasp(
    scene: Scene,
    hand: Hand,
    result: GraspResult,
    *,
    goals=None,
    base: pin.SE3 | None = None,
    name: str = "virtual",
) -> pin.GeometryModel:
    """Draw a grasp's goals, its virtual finger goal, virtual shut chain and sticks.

    Nodes: ``<name>/goals/<i>`` (thumb first), ``<name>/virtual_goal``,
    ``<name>/chain`` (the chain's model), ``<name>/sticks/orientation`` and
    ``<name>/sticks/aim``.

    Args:
        scene: the scene.
        hand: the hand of the grasp.
        result: from :func:`pinik.grasp`.
        goals: the fingertip goals (tips × 3, thumb first) [m]; default the result's.
        base: placement of the grasp's frame in the scene (default identity).
        name: the layers' node.

    Returns:
        The geometry the chain is drawn with (:func:`chain_geometry`).
    """
    virtual = result.virtual
    if virtual is None:
        raise InvalidArgumentError("the grasp result holds no virtual shut chain to show")
    base = pin.SE3.Identity() if base is None else base
    goals = _goals(hand, result, goals)
    for i, goal in enumerate(goals):
        color = ORANGE if i == 0 else GOAL_COLOR
        scene.add_sphere(f"{name}/goals/{i}", 0.004, base.act(goal), color)
    scene.add_sphere(
        f"{name}/virtual_goal", 0.006, base.act(goals[1:].mean(axis=0)), VIRTUAL_GOAL_COLOR
    )
    chain = virtual.chain.robot
    geometry = chain_geometry(chain.model)
    thumb = pin.SE3(np.eye(3), np.asarray(virtual.thumb_goal, dtype=float))
    scene.add_robot(
        f"{name}/chain",
        chain.model,
        geometry,
        chain.q_from_theta(virtual.theta),
        base=base * thumb,
        color=VIRTUAL_COLOR,
    )
    for stick, color in (("orientation", ORIENTATION_STICK_COLOR), ("aim", AIM_STICK_COLOR)):
        ends = np.array([base.act(p) for p in stick_ends(result)[stick]])
        scene.add_line(f"{name}/sticks/{stick}", ends, color)
        scene.add_sphere(f"{name}/sticks/{stick}_end", 0.002, ends[1], color)
    return geometry


def show_grasp(
    hand: Hand,
    result: GraspResult,
    *,
    goals=None,
    obj: Shape | None = None,
    scene: Scene | None = None,
    live: bool = False,
    base: pin.SE3 | None = None,
    frames_per_stage: int = 30,
    plots: bool = True,
) -> Scene:
    """Draw a grasp: object, goals, virtual shut chain, sticks, and the hand's stages animated.

    Args:
        hand: the hand of the grasp.
        result: from :func:`pinik.grasp`.
        goals: the fingertip goals drawn, and the errors measured against
            (tips × 3, thumb first) [m]; default the result's own.
        obj: the grasped object (world frame of the grasp), drawn and used for
            the fingertips' distances from its surface.
        scene: draw into this scene (default a new one).
        live: the new scene drives a live meshcat viewer.
        base: placement of the grasp's frame in the scene (default identity).
        frames_per_stage: animation frames between stages (and each stage is held as long).
        plots: put the stages' plot (:func:`grasp_pngs`) beside the scene.

    Returns:
        The scene; :meth:`Scene.export_html` writes it as one offline page.

    Raises:
        InvalidArgumentError: no hand, or a result of another hand or without its virtual chain.
    """
    _check_grasp_arguments(hand, result)
    base = pin.SE3.Identity() if base is None else base
    goals = _goals(hand, result, goals)
    stages = grasp_stages(hand, result, obj, goals)
    if scene is None:
        scene = Scene(f"pinik: grasp with {hand.name}", live=live)
    if obj is not None:
        _add_object(scene, obj, base * obj.placement)
    add_virtual_grasp(scene, hand, result, goals=goals, base=base)
    _animate_stages(scene, hand, stages, base, frames_per_stage)
    if plots:
        scene.add_image(_stages_png(result.tips, stages), STAGES_TITLE)
    centre = base.act(goals.mean(axis=0))
    scene.set_camera(centre + np.array([0.12, -0.2, 0.12]), centre)
    scene.caption = _caption(hand, result, stages)
    return scene


def _check_grasp_arguments(hand, result) -> None:
    """Refuse anything but a pinik Hand and a GraspResult of that hand."""
    from pinik.hands.grasp import GraspResult
    from pinik.hands.hand import Hand

    if not isinstance(hand, Hand):
        raise InvalidArgumentError("show_grasp needs a pinik.Hand (from pinik.load_hand)")
    if not isinstance(result, GraspResult) or result.q.shape != (hand.nq,):
        raise InvalidArgumentError(
            f"show_grasp needs a pinik.GraspResult of {hand.name} (from pinik.grasp)"
        )


def _animate_stages(
    scene: Scene, hand: Hand, stages: list[GraspStage], base: pin.SE3, frames_per_stage: int
) -> None:
    """Draw the hand at the finished grasp and animate it through the stages, each held."""
    answer = stages[-1]  # the page opens on the finished grasp
    scene.add_robot("hand", hand.model, hand.visual_model, answer.q, base=base * answer.wrist)
    held = [s for s in [answer, *stages] for _ in range(2)]  # each held, then moved to the next
    scene.animate(
        [("hand", [s.q for s in held])],
        [("hand", [base * s.wrist for s in held])],
        frames_per_step=frames_per_stage,
        play=False,
    )


STAGES_TITLE = "fingertip errors and distances from the surface, per stage"


def _stages_png(tips: tuple[str, ...], stages: list[GraspStage]) -> bytes:
    """Bars of every tip's error (and distance from the object's surface) at every stage."""
    from matplotlib.figure import Figure

    panels = 2 if stages[0].contact.size else 1
    fig = Figure(figsize=(6.4, 2.4 * panels), dpi=80, layout="constrained")
    axes = np.atleast_1d(fig.subplots(panels, 1, sharex=True))
    x = np.arange(len(tips))
    width = 0.8 / len(stages)
    for k, stage in enumerate(stages):
        offset = (k - (len(stages) - 1) / 2) * width
        axes[0].bar(x + offset, stage.errors * 1e3, width, label=stage.name)
        if panels == 2:
            axes[1].bar(x + offset, stage.contact * 1e3, width, label=stage.name)
    axes[0].set_ylabel("tip error [mm]", fontsize=8)
    axes[0].legend(fontsize=7)
    if panels == 2:
        axes[1].set_ylabel("to the surface [mm]", fontsize=8)
    axes[-1].set_xticks(x, tips, fontsize=7)
    for ax in axes:
        ax.tick_params(labelsize=7)
    return png_bytes(fig, PLOT_DPI)


def grasp_pngs(hand: Hand, result: GraspResult, obj: Shape | None = None) -> dict[str, bytes]:
    """The grasp's plot as PNG bytes: ``{"stages": ...}`` (tip errors and surface distances)."""
    return {"stages": _stages_png(result.tips, grasp_stages(hand, result, obj))}


def _add_object(scene: Scene, obj: Shape, placement: pin.SE3) -> None:
    """The object, translucent so the virtual chain inside the grasp shows."""
    from pinik.collision.shapes import Shape

    if not isinstance(obj, Shape):
        raise InvalidArgumentError(
            f"cannot draw {type(obj).__name__}: use a pinik Box, Cylinder or Sphere"
        )
    scene.add_shape("object", obj, OBJECT_COLOR, placement, 0.45)


def _caption(hand: Hand, result: GraspResult, stages: list[GraspStage]) -> str:
    lines = [
        f"pinik: {hand.name}, {'reached' if result.reached else 'NOT reached'}, "
        f"{'collision-free' if result.collision_free else 'COLLIDING'}, "
        f"{result.elapsed * 1e3:.0f} ms. The hand shows the answer; play the animation "
        "(Open Controls ▸ Animations) to step through the stages: "
        + " → ".join(s.name for s in stages)
        + ".",
        "Violet: the virtual shut chain and the virtual finger's goal; green: orientation "
        "stick; blue: aim stick; orange: the thumb's goal.",
    ]
    tips = ", ".join(result.tips)
    for s in stages:
        line = f"{s.name}: tip errors [mm] ({tips}) " + " ".join(f"{e * 1e3:.2f}" for e in s.errors)
        if s.contact.size:
            line += "; to the surface [mm] " + " ".join(f"{d * 1e3:.2f}" for d in s.contact)
        lines.append(line)
    return "\n".join(lines)
