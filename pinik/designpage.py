"""Pages of the design analysis: the summary, Markdown tables and self-contained HTML with plots.

Rendering only reads reports: :class:`~pinik.design.DesignReport` and
:class:`~pinik.design.DesignComparison` call these functions from their
``summary``, ``to_markdown`` and ``to_html`` methods. The plots need
matplotlib (the ``plot`` extra); the 3D view of the targets is a meshcat page
embedded offline.
"""

from __future__ import annotations

import base64
import html
import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .design import DesignComparison, DesignReport
from .errors import InvalidArgumentError, PinikError
from .robot import Robot

RANKING_TEXT = (
    "Ranking: every target and path reached first, then more targets (and path points) "
    "reached, then the worst target's solution count (collision-free ones with a world), "
    "then the median manipulability, then the smallest joint margin."
)
"""How :func:`pinik.compare_designs` ranks designs, in words (on its pages)."""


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
        row = [str(i), *(f"{v:.3f}" for v in p), "yes" if report.reachable[i] else "NO",
               str(int(report.solutions[i]))]  # fmt: skip
        if report.free_solutions is not None and report.clearance is not None:
            row += [str(int(report.free_solutions[i])), format_number(1e3 * report.clearance[i])]
        row += [format_number(report.manipulability[i]), format_number(report.joint_margin[i])]
        rows.append(row)
    return headers, rows


def path_rows(report: DesignReport) -> tuple[list[str], list[list[str]]]:
    """The headers and rows of a report's table of paths."""
    headers = ["path", "points", "reached", "max step", "median step"]
    rows = [[str(k), str(p.points), str(p.reached), format_number(p.max_joint_step),
             format_number(p.median_joint_step)] for k, p in enumerate(report.paths)]  # fmt: skip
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
    from .output import writable_path

    out = writable_path(path, "page")
    body = [_paragraph(report_summary(report))]
    body += _report_plots(report)
    view = _scene_html(report, robot)
    if view:
        body += ["<h2>Targets in 3D (colour: solution count)</h2>", view]
    body += ["<h2>Targets</h2>", html_table(*target_rows(report))]
    if report.paths:
        body += ["<h2>Paths</h2>", html_table(*path_rows(report))]
    out.write_text(_page(f"pinik design: {report.name}", body))
    return out


# ------------------------------------------------------- a comparison
def ranking_rows(comparison: DesignComparison) -> tuple[list[str], list[list[str]]]:
    """The headers and rows of a comparison's ranking table, best first."""
    headers = ["rank", "design", "targets reached", "paths in full", "worst solutions",
               "median manipulability", "min joint margin", "time [s]"]  # fmt: skip
    rows = []
    for k, name in enumerate(comparison.ranking, start=1):
        r = comparison.reports[name]
        paths = f"{sum(p.all_reached for p in r.paths)}/{len(r.paths)}" if r.paths else "-"
        rows.append([str(k), name, f"{int(r.reachable.sum())}/{len(r.reachable)}", paths,
                     str(r.worst_solutions), f"{r.median_manipulability:.4g}",
                     format_number(r.min_joint_margin), f"{r.elapsed:.2f}"])  # fmt: skip
    return headers, rows


def comparison_markdown(comparison: DesignComparison) -> str:
    """The ranking as a Markdown table, then each design's report."""
    out = ["# Design comparison", "", markdown_table(*ranking_rows(comparison)), "",
           RANKING_TEXT, ""]  # fmt: skip
    out += [report_markdown(comparison.reports[name]) for name in comparison.ranking]
    return "\n".join(out)


def comparison_html(comparison: DesignComparison, path: str | Path) -> Path:
    """Write a comparison's self-contained page (see :meth:`DesignComparison.to_html`).

    Raises:
        OutputPathError: ``path`` cannot be written.
        InvalidArgumentError: matplotlib is not installed.
    """
    from .output import writable_path

    out = writable_path(path, "page")
    body = [html_table(*ranking_rows(comparison)), _paragraph(RANKING_TEXT)]
    body += _comparison_plots(comparison)
    for name in comparison.ranking:
        r = comparison.reports[name]
        body += [f"<h2>{html.escape(name)}</h2>", _paragraph(report_summary(r)),
                 html_table(*target_rows(r))]  # fmt: skip
        if r.paths:
            body.append(html_table(*path_rows(r)))
    out.write_text(_page("pinik design comparison", body))
    return out


# ------------------------------------------------------------ pieces
def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def html_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """An HTML table, its cells escaped."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _paragraph(text: str) -> str:
    return f"<p>{html.escape(text).replace(chr(10), '<br>')}</p>"


def _page(title: str, body: Sequence[str]) -> str:
    style = (
        "body{font-family:sans-serif;margin:2em;max-width:1200px}"
        "table{border-collapse:collapse;margin:1em 0}"
        "td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}"
        "img{max-width:100%}iframe{width:100%;height:600px;border:1px solid #ccc}"
    )
    t = html.escape(title)
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{t}</title>"
            f"<style>{style}</style></head><body><h1>{t}</h1>\n"
            + "\n".join(body) + "\n</body></html>\n")  # fmt: skip


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise InvalidArgumentError(
            "design pages need matplotlib: pip install matplotlib (a dependency of pinik)"
        ) from None
    return plt


def _png(fig) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90, bbox_inches="tight")
    _pyplot().close(fig)
    data = base64.b64encode(buffer.getvalue()).decode("ascii")
    return f"<img alt='plot' src='data:image/png;base64,{data}'>"


def _report_plots(report: DesignReport) -> list[str]:
    plt = _pyplot()
    n = len(report.reachable)
    index = np.arange(n)
    colors = np.where(report.reachable, "tab:blue", "tab:red")
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5))
    panels = [(axes[0, 0], report.counts, "solutions per target"),
              (axes[0, 1], np.nan_to_num(report.manipulability), "manipulability"),
              (axes[1, 0], np.nan_to_num(report.joint_margin, posinf=np.pi),
               "joint margin [rad or m]")]  # fmt: skip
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
    return [_png(fig)]


def _comparison_plots(comparison: DesignComparison) -> list[str]:
    plt = _pyplot()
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
    return [_png(fig)]


def _scene_html(report: DesignReport, robot: Robot | None) -> str:
    """An iframe: a meshcat page of the targets coloured by solution count ('' without meshcat)."""
    try:
        from matplotlib import colormaps

        from .viz import Scene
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
