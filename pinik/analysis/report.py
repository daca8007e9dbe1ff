"""What a design analysis found, and how it reads: reports, their summary, Markdown and HTML.

:class:`DesignReport` (one robot, from :func:`pinik.evaluate_design`) and
:class:`DesignComparison` (several, ranked, from :func:`pinik.compare_designs`)
hold the measures; their ``summary``, ``to_markdown`` and ``to_html`` methods
render them with the tables, plots and page of :mod:`pinik.analysis.page`.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from pinik.analysis.page import html_table, markdown_table, page, paragraph, png, pyplot
from pinik.batch.solve import ErrorResult
from pinik.core.errors import PinikError
from pinik.model.robot import Robot
from pinik.path.tunnel import PathResult


# -------------------------------------------------------------- reports
@dataclass(frozen=True)
class PathStats:
    """The tunnel's statistics of one path of a :class:`DesignReport`.

    Attributes:
        points: targets on the path.
        reached: how many were reached.
        max_joint_step: largest joint move between consecutive targets [rad or m].
        median_joint_step: median over the steps of the largest joint move [rad or m].
        error: why the path could not be tracked (None when it was).
    """

    points: int
    reached: int
    max_joint_step: float
    median_joint_step: float
    error: str | None = None

    @property
    def all_reached(self) -> bool:
        """Every target of the path was reached."""
        return self.error is None and self.reached == self.points

    @classmethod
    def of(cls, result: PathResult | ErrorResult | None, points: int) -> PathStats:
        """The statistics of a tracked path (or of a path that failed)."""
        if not isinstance(result, PathResult):
            message = result.message if isinstance(result, ErrorResult) else "not done"
            return cls(points, 0, math.nan, math.nan, message)
        steps = result.step_sizes
        median = float(np.median(steps)) if steps.size else 0.0
        return cls(points, int(result.reached.sum()), result.max_joint_step, median)

    def to_dict(self) -> dict:
        """The statistics as a JSON-ready dictionary."""
        return {
            "points": self.points,
            "reached": self.reached,
            "all_reached": self.all_reached,
            "max_joint_step": _json(self.max_joint_step),
            "median_joint_step": _json(self.median_joint_step),
            "error": self.error,
        }


@dataclass(frozen=True, eq=False)
class DesignReport:
    """How one robot, placed at ``base``, does on a set of targets (and paths).

    Per-target arrays have one row per target, in order; the measures of a
    target not reached are NaN (``joint_margin`` and ``manipulability``) and its
    solution counts 0.

    Attributes:
        name: the robot's name.
        base: placement of the robot's base frame in the world.
        positions: (n, 3) target positions in the world [m].
        reachable: (n,) the target is reached (by a collision-free solution with a world).
        solutions: (n,) distinct solutions found, all searched.
        free_solutions: (n,) of those, collision-free ones (None without a world); 1 for a
            target whose solutions all collide but a search with the world found a free one.
        manipulability: (n,) Yoshikawa's measure at the best solution.
        joint_margin: (n,) smallest distance of the best solution to a joint limit [rad or m].
        clearance: (n,) the best solution's distance to the world and itself [m]
            (None without a world).
        position_error: (n,) of the best configuration (the closest when not reached) [m].
        q: (n, nq) the best configuration (the best collision-free one with a world).
        paths: the tunnel's statistics of each path.
        elapsed: wall-clock time of the evaluation [s].
    """

    name: str
    base: pin.SE3
    positions: np.ndarray
    reachable: np.ndarray
    solutions: np.ndarray
    manipulability: np.ndarray
    joint_margin: np.ndarray
    position_error: np.ndarray
    q: np.ndarray
    free_solutions: np.ndarray | None = None
    clearance: np.ndarray | None = None
    paths: tuple[PathStats, ...] = ()
    elapsed: float = field(default=0.0, compare=False)

    # ------------------------------------------------------------ aggregates
    @property
    def counts(self) -> np.ndarray:
        """Solutions that count per target: collision-free ones with a world, else all."""
        return self.solutions if self.free_solutions is None else self.free_solutions

    @property
    def all_reached(self) -> bool:
        """Every target and every path was reached."""
        return bool(self.reachable.all()) and all(p.all_reached for p in self.paths)

    @property
    def worst_solutions(self) -> int:
        """The smallest solution count over the targets (collision-free ones with a world)."""
        return int(self.counts.min())

    @property
    def median_manipulability(self) -> float:
        """Median manipulability over the reached targets (0 if none is reached)."""
        m = self.manipulability[self.reachable]
        return float(np.median(m)) if m.size else 0.0

    @property
    def min_joint_margin(self) -> float:
        """Smallest joint margin over the reached targets [rad or m] (0 if none is reached)."""
        m = self.joint_margin[self.reachable]
        return float(m.min()) if m.size else 0.0

    def order_key(self) -> tuple:
        """Sort key of the ranking, best first (see the module's docstring)."""
        return (
            not self.all_reached,
            -int(self.reachable.sum()) - sum(p.reached for p in self.paths),
            -self.worst_solutions,
            -self.median_manipulability,
            -self.min_joint_margin,
        )

    # --------------------------------------------------------------- output
    def summary(self) -> str:
        """A few lines: what was reached, the solution counts, manipulability and margins."""
        from pinik.analysis.report import report_summary

        return report_summary(self)

    def to_markdown(self) -> str:
        """The summary, a table of the targets and one of the paths, in Markdown."""
        from pinik.analysis.report import report_markdown

        return report_markdown(self)

    def to_dict(self) -> dict:
        """The report as a JSON-ready dictionary."""

        def col(a):
            return None if a is None else [_json(float(v)) for v in a]

        return {
            "name": self.name,
            "base": self.base.homogeneous.tolist(),
            "all_reached": self.all_reached,
            "reached": int(self.reachable.sum()),
            "targets": len(self.reachable),
            "worst_solutions": self.worst_solutions,
            "median_manipulability": self.median_manipulability,
            "min_joint_margin": _json(self.min_joint_margin),
            "reachable": self.reachable.tolist(),
            "solutions": self.solutions.tolist(),
            "free_solutions": None if self.free_solutions is None else self.free_solutions.tolist(),
            "manipulability": col(self.manipulability),
            "joint_margin": col(self.joint_margin),
            "clearance": col(self.clearance),
            "paths": [p.to_dict() for p in self.paths],
            "elapsed": self.elapsed,
        }

    def to_html(self, path: str | Path, robot: Robot | None = None) -> Path:
        """Write a self-contained page: summary, tables, plots and a 3D view of the targets.

        The plots (matplotlib, inline PNG) are per-target bars of the solution
        counts, manipulability and joint margins and a histogram of the
        solution counts; the 3D view (meshcat, offline) shows the targets
        coloured by solution count, with ``robot`` drawn at its base if given.

        Raises:
            OutputPathError: ``path`` cannot be written.
            InvalidArgumentError: matplotlib is not installed.
        """
        from pinik.analysis.report import report_html

        return report_html(self, path, robot)


# ------------------------------------------------------ compare designs
@dataclass(frozen=True, eq=False)
class DesignComparison:
    """Several designs on the same targets, ranked (:meth:`DesignReport.order_key`).

    Attributes:
        reports: each design's report, by name, in the order given.
        ranking: the names, best first.
    """

    reports: dict[str, DesignReport]
    ranking: tuple[str, ...]

    @property
    def best(self) -> DesignReport:
        """The report of the best design."""
        return self.reports[self.ranking[0]]

    def to_markdown(self) -> str:
        """The ranking as a Markdown table, then each design's report."""
        from pinik.analysis.report import comparison_markdown

        return comparison_markdown(self)

    def to_dict(self) -> dict:
        """The comparison as a JSON-ready dictionary."""
        return {
            "ranking": list(self.ranking),
            "reports": {name: r.to_dict() for name, r in self.reports.items()},
        }

    def to_html(self, path: str | Path) -> Path:
        """Write a self-contained page: the ranking, plots side by side and each report's tables.

        Raises:
            OutputPathError: ``path`` cannot be written.
            InvalidArgumentError: matplotlib is not installed.
        """
        from pinik.analysis.report import comparison_html

        return comparison_html(self, path)


def _json(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


RANKING_TEXT = (
    "Ranking: every target and path reached first, then more targets (and path points) "
    "reached, then the worst target's solution count (collision-free ones with a world), "
    "then the median manipulability, then the smallest joint margin."
)


def format_number(value: float | None) -> str:
    """A measure for a table: four significant digits, ``-`` for NaN or None, ``inf``."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if math.isinf(value):
        return "inf"
    return f"{value:.4g}"


# ----------------------------------------------------------- one report
def report_summary(report: DesignReport) -> str:
    """A few lines: what was reached, the solution counts, manipulability and margins."""
    n = len(report.reachable)
    reached = int(report.reachable.sum())
    kind = "collision-free " if report.free_solutions is not None else ""
    lines = [
        f"{report.name}: {reached} of {n} targets reached "
        f"({'all' if reached == n else f'{n - reached} not'}), in {report.elapsed:.2f} s.",
        f"{kind}solutions per target: min {report.worst_solutions}, "
        f"median {float(np.median(report.counts)):g}, max {int(report.counts.max())}; "
        f"median manipulability {report.median_manipulability:.4g}; "
        f"smallest joint margin {format_number(report.min_joint_margin)}.",
    ]
    if report.clearance is not None:
        c = report.clearance[report.reachable]
        smallest = float(c.min()) if c.size else math.nan
        lines.append(f"smallest clearance {format_number(smallest)} m.")
    if report.paths:
        ok = sum(p.all_reached for p in report.paths)
        worst = max((p.max_joint_step for p in report.paths), default=math.nan)
        lines.append(
            f"paths: {ok} of {len(report.paths)} tracked in full; "
            f"largest joint step {format_number(worst)}."
        )
    return "\n".join(lines)


def target_rows(report: DesignReport) -> tuple[list[str], list[list[str]]]:
    """The headers and rows of a report's table of targets."""
    headers = ["#", "x [m]", "y [m]", "z [m]", "reached", "solutions"]
    if report.free_solutions is not None:
        headers += ["free", "clearance [mm]"]
    headers += ["manipulability", "joint margin"]
    rows = []
    for i, p in enumerate(report.positions):
        row = [
            str(i),
            *(f"{v:.3f}" for v in p),
            "yes" if report.reachable[i] else "NO",
            str(int(report.solutions[i])),
        ]
        if report.free_solutions is not None and report.clearance is not None:
            row += [str(int(report.free_solutions[i])), format_number(1e3 * report.clearance[i])]
        row += [format_number(report.manipulability[i]), format_number(report.joint_margin[i])]
        rows.append(row)
    return headers, rows


def path_rows(report: DesignReport) -> tuple[list[str], list[list[str]]]:
    """The headers and rows of a report's table of paths."""
    headers = ["path", "points", "reached", "max step", "median step"]
    rows = [
        [
            str(k),
            str(p.points),
            str(p.reached),
            format_number(p.max_joint_step),
            format_number(p.median_joint_step),
        ]
        for k, p in enumerate(report.paths)
    ]
    return headers, rows


def report_markdown(report: DesignReport) -> str:
    """The summary, a table of the targets and one of the paths, in Markdown."""
    out = [f"## {report.name}", "", report_summary(report).replace("\n", "  \n"), ""]
    out.append(markdown_table(*target_rows(report)))
    if report.paths:
        out += ["", markdown_table(*path_rows(report))]
    return "\n".join(out) + "\n"


def report_html(report: DesignReport, path: str | Path, robot: Robot | None = None) -> Path:
    """Write a report's self-contained page (see :meth:`DesignReport.to_html`).

    Raises:
        OutputPathError: ``path`` cannot be written.
        InvalidArgumentError: matplotlib is not installed.
    """
    from pinik.core.output import writable_path

    out = writable_path(path, "page")
    body = [paragraph(report_summary(report))]
    body += _report_plots(report)
    view = _scene_html(report, robot)
    if view:
        body += ["<h2>Targets in 3D (colour: solution count)</h2>", view]
    body += ["<h2>Targets</h2>", html_table(*target_rows(report))]
    if report.paths:
        body += ["<h2>Paths</h2>", html_table(*path_rows(report))]
    out.write_text(page(f"pinik design: {report.name}", body))
    return out


# ------------------------------------------------------- a comparison
def ranking_rows(comparison: DesignComparison) -> tuple[list[str], list[list[str]]]:
    """The headers and rows of a comparison's ranking table, best first."""
    headers = [
        "rank",
        "design",
        "targets reached",
        "paths in full",
        "worst solutions",
        "median manipulability",
        "min joint margin",
        "time [s]",
    ]
    rows = []
    for k, name in enumerate(comparison.ranking, start=1):
        r = comparison.reports[name]
        paths = f"{sum(p.all_reached for p in r.paths)}/{len(r.paths)}" if r.paths else "-"
        rows.append(
            [
                str(k),
                name,
                f"{int(r.reachable.sum())}/{len(r.reachable)}",
                paths,
                str(r.worst_solutions),
                f"{r.median_manipulability:.4g}",
                format_number(r.min_joint_margin),
                f"{r.elapsed:.2f}",
            ]
        )
    return headers, rows


def comparison_markdown(comparison: DesignComparison) -> str:
    """The ranking as a Markdown table, then each design's report."""
    out = [
        "# Design comparison",
        "",
        markdown_table(*ranking_rows(comparison)),
        "",
        RANKING_TEXT,
        "",
    ]
    out += [report_markdown(comparison.reports[name]) for name in comparison.ranking]
    return "\n".join(out)


def comparison_html(comparison: DesignComparison, path: str | Path) -> Path:
    """Write a comparison's self-contained page (see :meth:`DesignComparison.to_html`).

    Raises:
        OutputPathError: ``path`` cannot be written.
        InvalidArgumentError: matplotlib is not installed.
    """
    from pinik.core.output import writable_path

    out = writable_path(path, "page")
    body = [html_table(*ranking_rows(comparison)), paragraph(RANKING_TEXT)]
    body += _comparison_plots(comparison)
    for name in comparison.ranking:
        r = comparison.reports[name]
        body += [
            f"<h2>{html.escape(name)}</h2>",
            paragraph(report_summary(r)),
            html_table(*target_rows(r)),
        ]
        if r.paths:
            body.append(html_table(*path_rows(r)))
    out.write_text(page("pinik design comparison", body))
    return out


def _report_plots(report: DesignReport) -> list[str]:
    plt = pyplot()
    n = len(report.reachable)
    index = np.arange(n)
    colors = np.where(report.reachable, "tab:blue", "tab:red")
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5))
    panels = [
        (axes[0, 0], report.counts, "solutions per target"),
        (axes[0, 1], np.nan_to_num(report.manipulability), "manipulability"),
        (axes[1, 0], np.nan_to_num(report.joint_margin, posinf=np.pi), "joint margin [rad or m]"),
    ]
    for ax, values, title in panels:
        ax.bar(index, values, color=colors)
        ax.set_title(title)
        ax.set_xlabel("target (red: not reached)")
    ax = axes[1, 1]
    top = int(report.counts.max())
    bins = np.arange(top + 2) - 0.5 if top <= 30 else 30
    ax.hist(report.counts, bins=bins, color="tab:blue")
    ax.set_title("histogram of solution counts")
    ax.set_xlabel("solutions")
    ax.set_ylabel("targets")
    fig.tight_layout()
    return [png(fig)]


def _comparison_plots(comparison: DesignComparison) -> list[str]:
    plt = pyplot()
    names = list(comparison.ranking)
    n = len(comparison.best.reachable)
    width = 0.8 / len(names)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for k, name in enumerate(names):
        r = comparison.reports[name]
        axes[0].bar(np.arange(n) + k * width, r.counts, width, label=name)
    axes[0].set_title("solutions per target")
    axes[0].set_xlabel("target")
    axes[0].legend()
    data = [np.nan_to_num(comparison.reports[name].manipulability) for name in names]
    axes[1].boxplot(data)
    axes[1].set_xticks(np.arange(1, len(names) + 1), names)
    axes[1].set_title("manipulability at the reached targets")
    fig.tight_layout()
    return [png(fig)]


def _scene_html(report: DesignReport, robot: Robot | None) -> str:
    """An iframe: a meshcat page of the targets coloured by solution count ('' without meshcat)."""
    try:
        from matplotlib import colormaps

        from pinik.viz import Scene
    except ImportError:
        return ""
    scene = Scene(f"{report.name}: targets by solution count")
    counts = report.counts.astype(float)
    top = max(float(counts.max()), 1.0)
    for i, (p, c) in enumerate(zip(report.positions, counts)):
        if report.reachable[i]:
            r, g, b, _ = colormaps["viridis"](c / top)
            color = (int(r * 255) << 16) | (int(g * 255) << 8) | int(b * 255)
        else:
            color = 0xD62728
        scene.add_sphere(f"targets/{i}", 0.012, p, color)
    if robot is not None:
        try:
            root = report.base * robot.base_placement.inverse()
            scene.add_robot("robot", robot.model, robot.geometry("visual"), robot.neutral(), root)
        except PinikError:
            pass
    scene.caption = "targets: viridis by solution count (yellow: most), red: not reached"
    page = scene.html()
    return f'<iframe srcdoc="{html.escape(page, quote=True)}"></iframe>'
