"""Pages of the design analysis: the summary, Markdown tables and self-contained HTML with plots.

Rendering only reads reports: :class:`~pinik.analysis.report.DesignReport` and
:class:`~pinik.analysis.report.DesignComparison` call these functions from their
``summary``, ``to_markdown`` and ``to_html`` methods. The plots need
matplotlib (the ``plot`` extra); the 3D view of the targets is a meshcat page
embedded offline.
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Sequence

from pinik.core.errors import InvalidArgumentError

"""How :func:`pinik.compare_designs` ranks designs, in words (on its pages)."""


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


def paragraph(text: str) -> str:
    """One HTML paragraph, escaped, its line breaks kept."""
    return f"<p>{html.escape(text).replace(chr(10), '<br>')}</p>"


def page(title: str, body: Sequence[str]) -> str:
    """A whole self-contained HTML page: a title and the body's parts."""
    style = (
        "body{font-family:sans-serif;margin:2em;max-width:1200px}"
        "table{border-collapse:collapse;margin:1em 0}"
        "td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}"
        "img{max-width:100%}iframe{width:100%;height:600px;border:1px solid #ccc}"
    )
    t = html.escape(title)
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{t}</title>"
        f"<style>{style}</style></head><body><h1>{t}</h1>\n"
        + "\n".join(body)
        + "\n</body></html>\n"
    )


def pyplot():
    """matplotlib.pyplot on the Agg backend (files only, no window)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise InvalidArgumentError(
            "design pages need matplotlib: pip install matplotlib (a dependency of pinik)"
        ) from None
    return plt


def png(fig) -> str:
    """A matplotlib figure as an inline PNG ``<img>``; the figure is closed."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90, bbox_inches="tight")
    pyplot().close(fig)
    data = base64.b64encode(buffer.getvalue()).decode("ascii")
    return f"<img alt='plot' src='data:image/png;base64,{data}'>"
