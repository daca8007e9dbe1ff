"""matplotlib plots of a tracked path and a page that shows plots beside its meshcat scene.

The plots of a :class:`pinik.PathResult` (paper §III-B, Fig. 2, 7 and 8):

* ``tunnel``: the tunnel as joint bands. For every joint j, θ_j,i against the
  point index i, with the box the point was searched in shaded,
  ``[c_j,i − l_j,i, c_j,i + l_j,i]`` (Eq. 4), where ``l`` is the path's
  ``box_sizes`` and the centre ``c`` is the previous configuration θ_i−1 (the
  first point's own θ_0: it was solved in the whole joint box).
* ``ladder`` (instead of ``tunnel`` for a path the ladder made,
  :mod:`pinik.path.ladder`): for every joint, the chosen θ_j,i against i over
  the joint values of every rung of every point (grey), with the breaks (red).
* ``speeds``: joint speed, |Δθ_j| per step, for every joint (Fig. 7).
* ``tilt`` (upright targets) or ``orientation``: the tilt of the carried axis, or
  the orientation deviation, per point (Fig. 8).
* ``residuals``: the tip position residual per point [mm] (Fig. 8).

The chosen path is drawn solid; the other runs the tunnel went the whole way
with (other starts, with and without sliding: :attr:`pinik.PathResult.others`),
or paths passed as ``others``, are drawn lighter. Runs cut short because they
were already worse than the kept one are not drawn.

The plots go beside the scene with :meth:`pinik.viz.Scene.add_image`, embedded
as base64 ``data:`` URLs, so the page stays one offline file.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from pinik.core.errors import InvalidArgumentError
from pinik.viz.scene import png_bytes

if TYPE_CHECKING:
    from pinik.ik.targets import Target
    from pinik.model.robot import Robot
    from pinik.path.tunnel import PathResult

PLOT_DPI = 80
"""Resolution of the PNGs [dots per inch]; a 6.4 × 3.6 inch plot is 512 × 288 pixels."""
CHOSEN_COLOR = "#1f77b4"
OTHER_ALPHA = 0.35
"""Opacity of the other paths' curves."""


@dataclass(frozen=True)
class JointBands:
    """The data of the joint-band plot: each point's joints and the box it was searched in.

    Attributes:
        index: point index i (n,).
        theta: joint coordinates θ (n × dof) [rad or m], continuous joints unwrapped.
        lower: lower edge of each point's box, ``c − l`` (n × dof).
        upper: upper edge, ``c + l`` (n × dof).
        joint_lower: the joint box's lower limits (dof,).
        joint_upper: its upper limits (dof,).
        names: the joints' names.
    """

    index: np.ndarray
    theta: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    names: tuple[str, ...]

    @property
    def half_widths(self) -> np.ndarray:
        """Half-width of every band, ``(upper − lower) / 2`` (n × dof): the path's ``box_sizes``."""
        return 0.5 * (self.upper - self.lower)


def _unwrapped(robot: Robot, q: np.ndarray) -> np.ndarray:
    theta = np.atleast_2d(robot.theta_from_q(np.atleast_2d(q)))
    cont = np.asarray(robot.continuous, dtype=bool)
    if cont.any():
        theta[:, cont] = np.unwrap(theta[:, cont], axis=0)
    return theta


def joint_bands(robot: Robot, path: PathResult) -> JointBands:
    """The joint-band data of a path (see the module's description)."""
    theta = _unwrapped(robot, path.q)
    centre = np.vstack([theta[:1], theta[:-1]])
    half = np.asarray(path.box_sizes, dtype=float)
    return JointBands(
        index=np.arange(len(theta)),
        theta=theta,
        lower=centre - half,
        upper=centre + half,
        joint_lower=np.asarray(robot.lower, dtype=float),
        joint_upper=np.asarray(robot.upper, dtype=float),
        names=tuple(robot.joint_names),
    )


@dataclass(frozen=True)
class PathCurves:
    """The curves of one path in the paper's Fig. 7 and 8.

    Attributes:
        label: the path's legend entry.
        speeds: |Δθ_j| of every step (n − 1 × dof) [rad or m per step].
        angle: tilt or orientation deviation per point (n,) [rad].
        residual: tip position residual per point (n,) [m].
    """

    label: str
    speeds: np.ndarray
    angle: np.ndarray
    residual: np.ndarray


def path_curves(path: PathResult, label: str = "chosen start") -> PathCurves:
    """The Fig. 7 and 8 curves of ``path``."""
    return PathCurves(
        label,
        np.abs(np.asarray(path.joint_steps, dtype=float)),
        np.asarray(path.orientation_errors, dtype=float),
        np.asarray(path.position_errors, dtype=float),
    )


def angle_plot(targets: Sequence[Target] | None) -> tuple[str, str]:
    """Name and axis label of the angle plot: what the targets' kind measures (upright: ``tilt``).

    Targets of several kinds, or of a kind with no orientation error, give ``orientation``.
    """
    kinds = {t.kind for t in targets or ()}
    kind = kinds.pop() if len(kinds) == 1 else None
    if kind is not None and kind.angle:
        return kind.angle, f"{kind.angle_label} [rad]"
    return "orientation", "orientation deviation [rad]"


def _joint_panels(names: Sequence[str], title: str) -> tuple[Figure, list]:
    """A figure with one panel per joint (two columns from four joints), labelled, and its axes."""
    dof = len(names)
    cols = 2 if dof > 3 else 1
    rows = int(np.ceil(dof / cols))
    fig = Figure(figsize=(6.4, 1.5 * rows + 0.6), dpi=PLOT_DPI, layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True).ravel()
    for ax, name in zip(axes, names):
        ax.set_ylabel(name, fontsize=7)
        ax.tick_params(labelsize=7)
    for ax in axes[dof:]:
        ax.set_visible(False)
    for ax in axes[max(dof - cols, 0) : dof]:
        ax.set_xlabel("point", fontsize=7)
    fig.suptitle(title, fontsize=9)
    return fig, list(axes[:dof])


def _tunnel_figure(bands: JointBands) -> Figure:
    fig, axes = _joint_panels(
        bands.names, "tunnel: θ and the box [θ − l, θ + l] each point was searched in"
    )
    for j, ax in enumerate(axes):
        ax.fill_between(
            bands.index,
            bands.lower[:, j],
            bands.upper[:, j],
            color=CHOSEN_COLOR,
            alpha=0.25,
            step="mid",
            linewidth=0,
        )
        ax.plot(bands.index, bands.theta[:, j], ".-", color=CHOSEN_COLOR, markersize=3)
        lo, hi = bands.joint_lower[j], bands.joint_upper[j]
        span = bands.theta[:, j].max() - bands.theta[:, j].min()
        pad = max(0.5 * span, 0.05)
        ax.set_ylim(max(lo, bands.theta[:, j].min() - pad), min(hi, bands.theta[:, j].max() + pad))
    return fig


@dataclass(frozen=True)
class LadderRungs:
    """The data of the ladder plot: the path, every rung, and the breaks.

    Attributes:
        theta: the path's joint coordinates (n × dof), continuous joints unwrapped.
        index: the point of every rung (N,).
        rungs: every rung's joint coordinates (N × dof), continuous joints taken
            in the turn around the path's value at their point.
        breaks: the points where the path breaks.
        joint_lower: the joint box's lower limits (dof,).
        joint_upper: its upper limits (dof,).
        names: the joints' names.
    """

    theta: np.ndarray
    index: np.ndarray
    rungs: np.ndarray
    breaks: tuple[int, ...]
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    names: tuple[str, ...]


def ladder_rungs(robot: Robot, path: PathResult) -> LadderRungs:
    """The ladder-plot data of a path the ladder made (``path.ladder``)."""
    if path.ladder is None:
        raise InvalidArgumentError("the path has no ladder: track made it with the tunnel")
    theta = _unwrapped(robot, path.q)
    cont = np.asarray(robot.continuous, dtype=bool)
    index, rows = [], []
    for i, q in enumerate(path.ladder):
        if len(q) == 0:
            continue
        x = np.atleast_2d(robot.theta_from_q(np.atleast_2d(q)))
        x[:, cont] = theta[i, cont] + np.mod(x[:, cont] - theta[i, cont] + np.pi, 2 * np.pi) - np.pi
        index.append(np.full(len(x), i))
        rows.append(x)
    dof = theta.shape[1]
    return LadderRungs(
        theta=theta,
        index=np.concatenate(index) if index else np.zeros(0, dtype=int),
        rungs=np.vstack(rows) if rows else np.zeros((0, dof)),
        breaks=tuple(sorted({b.index for b in path.breaks})),
        joint_lower=np.asarray(robot.lower, dtype=float),
        joint_upper=np.asarray(robot.upper, dtype=float),
        names=tuple(robot.joint_names),
    )


def _ladder_figure(ladder: LadderRungs) -> Figure:
    fig, axes = _joint_panels(
        ladder.names,
        "ladder: every point's rungs (grey), the path through them (blue), breaks (red)",
    )
    points = np.arange(len(ladder.theta))
    for j, ax in enumerate(axes):
        ax.scatter(ladder.index, ladder.rungs[:, j], s=1.5, color="grey", alpha=0.5, linewidths=0)
        for b in ladder.breaks:
            ax.axvline(b, color="#d62728", linewidth=0.8)
        ax.plot(points, ladder.theta[:, j], "-", color=CHOSEN_COLOR, linewidth=1.2)
        values = np.concatenate([ladder.theta[:, j], ladder.rungs[:, j]])
        lo, hi = ladder.joint_lower[j], ladder.joint_upper[j]
        pad = max(0.05 * (values.max() - values.min()), 0.05)
        ax.set_ylim(max(lo - pad, values.min() - pad), min(hi + pad, values.max() + pad))
    return fig


def _speed_figure(chosen: PathCurves, others: Sequence[PathCurves], starts) -> Figure:
    fig = Figure(figsize=(6.4, 3.0), dpi=PLOT_DPI, layout="constrained")
    ax = fig.subplots()
    steps = np.arange(1, len(chosen.speeds) + 1)
    for other in others:
        ax.plot(
            steps[: len(other.speeds)], other.speeds, color="grey", alpha=OTHER_ALPHA, linewidth=0.8
        )
    for j in range(chosen.speeds.shape[1] if chosen.speeds.ndim == 2 else 0):
        ax.plot(steps, chosen.speeds[:, j], ".-", markersize=3, label=f"joint {j + 1}")
    finite = [largest for _, largest in starts if np.isfinite(largest)]
    for k, largest in enumerate(finite):
        ax.axhline(
            largest,
            color="grey",
            alpha=OTHER_ALPHA,
            linestyle="--",
            linewidth=0.8,
            label="largest step of the other starts" if k == 0 else None,
        )
    ax.set_xlabel("step", fontsize=8)
    ax.set_ylabel("|Δθ| per step [rad]", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=6, ncol=4, loc="upper right")
    ax.set_title("joint speed (paper Fig. 7)", fontsize=9)
    return fig


def _per_point_figure(chosen, others, field: str, scale: float, ylabel: str, title: str) -> Figure:
    fig = Figure(figsize=(6.4, 2.6), dpi=PLOT_DPI, layout="constrained")
    ax = fig.subplots()
    for k, other in enumerate(others):
        values = getattr(other, field) * scale
        ax.plot(
            np.arange(len(values)),
            values,
            color="grey",
            alpha=OTHER_ALPHA,
            label=other.label if k == 0 else None,
        )
    values = getattr(chosen, field) * scale
    ax.plot(np.arange(len(values)), values, ".-", color=CHOSEN_COLOR, label=chosen.label)
    ax.set_xlabel("point", fontsize=8)
    ax.set_ylabel(ylabel, fontsize=8)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=9)
    return fig


def path_figures(
    robot: Robot,
    path: PathResult,
    *,
    targets: Sequence[Target] | None = None,
    others: Sequence[PathResult] | None = None,
) -> dict[str, Figure]:
    """The path's plots as matplotlib figures, by name (see the module's description).

    Args:
        robot: the robot the path was tracked with.
        path: the path.
        targets: the path's targets (decides ``tilt`` or ``orientation``).
        others: other paths of the same targets, drawn lighter; default (None) the
            runs from the other starts that ``track`` tried (``path.others``); ``()``: none.

    Returns:
        ``{"tunnel": ..., "speeds": ..., "tilt" or "orientation": ..., "residuals": ...}``,
        with ``"ladder"`` instead of ``"tunnel"`` for a path the ladder made.
    """
    chosen = path_curves(path)
    others = path.others if others is None else tuple(others)
    lighter = [path_curves(o, _label(path, o)) for o in others]
    # without the other runs themselves, their largest steps are shown as lines
    kept = [] if lighter else [c for k, c in enumerate(path.candidates) if k != _chosen_run(path)]
    name, label = angle_plot(targets)
    what = "tilt" if name == "tilt" else "orientation deviation"
    first = (
        {"ladder": _ladder_figure(ladder_rungs(robot, path))}
        if path.ladder is not None
        else {"tunnel": _tunnel_figure(joint_bands(robot, path))}
    )
    return {
        **first,
        "speeds": _speed_figure(chosen, lighter, kept),
        name: _per_point_figure(chosen, lighter, "angle", 1.0, label, f"{what} (paper Fig. 8)"),
        "residuals": _per_point_figure(
            chosen, lighter, "residual", 1e3, "position residual [mm]", "position residual (Fig. 8)"
        ),
    }


def _label(path: PathResult, other: PathResult) -> str:
    """The legend entry of another path: the other search, or the tunnel's other start."""
    if other.method != path.method:
        return f"the {other.method}"
    return f"start {other.start_index}{'' if other.slid else ', no slide'}"


def _chosen_run(path: PathResult) -> int:
    """Index in ``path.candidates`` of the kept run (two runs per start: slid, then not)."""
    return 2 * path.start_index + (0 if path.slid else 1)


def path_pngs(
    robot: Robot,
    path: PathResult,
    *,
    targets: Sequence[Target] | None = None,
    others: Sequence[PathResult] | None = None,
) -> dict[str, bytes]:
    """:func:`path_figures` as PNG bytes, by name."""
    figures = path_figures(robot, path, targets=targets, others=others)
    return {name: png_bytes(fig, PLOT_DPI) for name, fig in figures.items()}


def write_pngs(images: Mapping[str, bytes], folder: str | Path) -> list[Path]:
    """Write every image as ``folder/<name>.png`` (folder created); returns the files."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidArgumentError(f"cannot create the plots folder {folder}: {exc}") from None
    written = []
    for name, png in images.items():
        out = folder / f"{name}.png"
        out.write_bytes(png)
        written.append(out)
    return written


PLOT_TITLES = {
    "tunnel": "tunnel: joint bands [θ − l, θ + l]",
    "ladder": "ladder: every point's rungs and the path",
    "speeds": "joint speed |Δθ| per step",
    "tilt": "tilt of the carried axis",
    "orientation": "orientation deviation",
    "residuals": "position residual",
}
"""Titles of the path plots on the page, by name."""
