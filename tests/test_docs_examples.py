"""Every code block of the README and the user guide runs, so the examples cannot rot.

The ```python blocks of one page run in order in one namespace, like a notebook,
in a temporary working folder (examples that write files write them there). A
block that needs a live viewer, a browser or a cluster starts with the comment
``# doc: no-run  (the reason)`` and is only compiled; one that needs an optional
extra starts with ``# doc: needs MODULE`` and is skipped (with the page's test)
when the module is missing. The README's blocks use names its text describes
(``points``, ``T``, a ``panda`` and its ``target``...): :data:`README_SETUP`
gives them small values before its blocks run.

Every ``pinik ...`` command of a shell block (```sh, ```bash, ```console) is
parsed by the command's own parser, so each documented option exists and the
options of a line go together; a world file of a ```json block is read by
:meth:`pinik.World.from_file`.
"""

import importlib.util
import json
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
PAGES = sorted((DOCS / "guide").glob("*.md")) + [DOCS / "index.md", ROOT / "README.md"]
ALL_PAGES = PAGES + sorted(DOCS.glob("*.md")) + sorted((DOCS / "reference").glob("*.md"))
FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
NO_RUN = re.compile(r"# doc: no-run\s+\(\S.*\)")
NEEDS = re.compile(r"^# doc: needs ([\w., ]+)")
SHELLS = ("sh", "bash", "console", "shell")

README_SETUP = """
import numpy as np
import pinocchio as pin

import pinik

_rng = np.random.default_rng(0)
_ur5 = pinik.load_robot("ur5", tip="tool0")
points = np.linspace([0.35, -0.15, 0.25], [0.45, 0.15, 0.25], 4)       # a short path [m]
T = np.array([_ur5.fk(_ur5.random_configuration(_rng)).homogeneous for _ in range(4)])
panda = pinik.load_robot("panda", tip="panda_hand")
q = panda.neutral()
target = pinik.Target.pose(panda.fk(q))
targets = [pinik.Target.position(p) for p in np.linspace([0.4, 0.1, 0.5], [0.4, 0.2, 0.5], 3)]
_world = pinik.World()
_world.add_box("block", (0.1, 0.1, 0.1), pin.SE3(np.eye(3), np.array([0.6, -0.4, 0.1])))
_world.to_file("scene.json")
_baxter = pinik.load_robot("baxter", tips=["left_gripper", "right_gripper"])
_qb = _baxter.neutral()
M_left = _baxter.frame_placement(_qb, "left_gripper")
M_right = _baxter.frame_placement(_qb, "right_gripper")
M = M_right.inverse() * M_left                          # the left gripper in the right one's frame
L, R = M_left, M_right
box_poses = [pin.SE3(np.eye(3), np.array([0.0, 0.0, dz])) for dz in (0.0, 0.01, 0.02)]
"""
"""Small values of the names the README's blocks use (run before its first block)."""

SETUP = {"README": README_SETUP}


def blocks(page: Path, languages: tuple[str, ...]) -> list[tuple[int, str]]:
    """(line number of the first code line, code) of each block in ``languages`` of a page."""
    text = page.read_text(encoding="utf-8")
    return [
        (text.count("\n", 0, m.start(2)) + 1, m.group(2))
        for m in FENCE.finditer(text)
        if m.group(1) in languages
    ]


def python_blocks(page: Path) -> list[tuple[int, str]]:
    return blocks(page, ("python",))


def test_the_guide_has_examples():
    assert len(PAGES) > 5
    assert sum(len(python_blocks(p)) for p in PAGES) > 20


def test_every_block_that_does_not_run_says_why():
    for page in ALL_PAGES:
        for line, code in python_blocks(page):
            if "doc: no-run" in code:
                assert NO_RUN.match(code.lstrip()), f"{page.name}:{line}: no-run without a reason"


def test_every_python_block_is_on_a_page_that_runs():
    outside = [p.name for p in ALL_PAGES if p not in PAGES and python_blocks(p)]
    assert outside == []


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.stem)
def test_examples_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__docs__"}
    if page.stem in SETUP:
        exec(compile(SETUP[page.stem], f"setup of {page.name}", "exec"), namespace)
    missing = []
    for line, code in python_blocks(page):
        # padded so that a traceback points at the line of the page
        compiled = compile("\n" * (line - 1) + code, str(page), "exec")
        if NO_RUN.match(code.lstrip()):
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


def shell_commands(page: Path) -> list[tuple[int, list[str]]]:
    """(line, arguments) of every ``pinik`` command in the shell blocks of a page."""
    found = []
    for first, code in blocks(page, SHELLS):
        text = code.replace("\\\n", " ")
        for offset, raw in enumerate(text.splitlines()):
            words = shlex.split(raw, comments=True)
            if words[:1] == ["$"]:
                words = words[1:]
            if words[:1] == ["pinik"]:
                found.append((first + offset, words[1:]))
    return found


def test_the_pages_have_shell_commands():
    assert sum(len(shell_commands(p)) for p in ALL_PAGES) > 50


@pytest.mark.parametrize("page", [p for p in ALL_PAGES if shell_commands(p)], ids=lambda p: p.stem)
def test_every_shell_command_parses(page, capsys):
    from pinik.cli.main import build_parser

    for line, argv in shell_commands(page):
        if "--help" in argv or "--version" in argv:
            continue  # these print and exit by design
        try:
            build_parser().parse_args(argv)
        except SystemExit:
            err = capsys.readouterr().err.strip()
            pytest.fail(f"{page.name}:{line}: pinik {' '.join(argv)}: {err}")


@pytest.mark.parametrize(
    "page", [p for p in ALL_PAGES if blocks(p, ("json",))], ids=lambda p: p.stem
)
def test_world_files_of_the_pages_load(page, tmp_path):
    import pinik

    for line, code in blocks(page, ("json",)):
        data = json.loads(code)
        if not (isinstance(data, dict) and "obstacles" in data):
            continue
        for obstacle in data["obstacles"]:
            if obstacle.get("type") == "mesh":  # a small tetrahedron for the mesh it names
                mesh = tmp_path / obstacle["path"]
                corners = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\n"
                mesh.write_text(corners + "f 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
        file = tmp_path / f"world_{line}.json"
        file.write_text(code)
        world = pinik.World.from_file(file)
        assert sorted(world.names) == sorted(o["name"] for o in data["obstacles"]), line
