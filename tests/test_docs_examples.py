"""Every ```python block of the user guide runs, so the examples cannot rot.

The blocks of one page run in order in one namespace, like a notebook, in a
temporary working folder (examples that write files write them there). A block
that needs the network or a GUI starts with the comment ``# doc: no-run`` and is
only compiled; one that needs an optional extra starts with ``# doc: needs
MODULE`` and is skipped (with the page's test) when the module is missing.
"""

import importlib.util
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"
PAGES = sorted((DOCS / "guide").glob("*.md")) + [DOCS / "index.md"]
FENCE = re.compile(r"^```python[^\n]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
NO_RUN = "# doc: no-run"
NEEDS = re.compile(r"^# doc: needs ([\w., ]+)")


def python_blocks(page: Path) -> list[tuple[int, str]]:
    """(line number of the first code line, code) of each ```python block of a page."""
    text = page.read_text(encoding="utf-8")
    return [(text.count("\n", 0, m.start(1)) + 1, m.group(1)) for m in FENCE.finditer(text)]


def test_the_guide_has_examples():
    assert len(PAGES) > 5
    assert sum(len(python_blocks(p)) for p in PAGES) > 20


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.stem)
def test_examples_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__docs__"}
    missing = []
    for line, code in python_blocks(page):
        # padded so that a traceback points at the line of the page
        compiled = compile("\n" * (line - 1) + code, str(page), "exec")
        if code.lstrip().startswith(NO_RUN):
            continue
        needs = NEEDS.match(code.lstrip())
        if needs:
            absent = [
                m
                for m in re.split(r"[, ]+", needs.group(1).strip())
                if importlib.util.find_spec(m) is None
            ]
            if absent:
                missing.append(f"line {line}: {', '.join(absent)}")
                continue
        exec(compiled, namespace)
    if missing:
        pytest.skip(f"blocks not run, modules missing: {'; '.join(missing)}")
