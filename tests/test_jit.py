"""Where compiled kernels are kept, what their key covers, and that compiles are told and timed."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

from pinik.kernels import jit

PACKAGE = Path(jit.__file__).resolve().parent.parent


def _key_of(package: Path) -> str:
    return jit.package_key(package)


def test_the_key_changes_with_every_kernel_file(tmp_path):
    copy = tmp_path / "pinik"
    for name in jit.KERNEL_FILES:
        (copy / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(PACKAGE / name, copy / name)
    base = _key_of(copy)
    assert base == jit.kernel_key()
    seen = {base}
    for name in jit.KERNEL_FILES:
        path = copy / name
        text = path.read_bytes()
        path.write_bytes(text + b"\n# one more line\n")
        changed = _key_of(copy)
        assert changed not in seen, name
        seen.add(changed)
        path.write_bytes(text)
        assert _key_of(copy) == base


def _pinik_imports(path: Path) -> set[Path]:
    """The package files a module imports (relative imports only)."""
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = path.parent
            for _ in range(node.level - 1):
                base = base.parent
            stem = base.joinpath(*(node.module or "").split(".")) if node.module else base
            for candidate in (stem.with_suffix(".py"), stem / "__init__.py"):
                if candidate.is_file():
                    found.add(candidate)
    return found


def test_the_key_covers_every_file_with_kernels_and_what_they_import():
    listed = {PACKAGE / name for name in jit.KERNEL_FILES}
    with_kernels = {p for p in PACKAGE.rglob("*.py") if "@kernel\n" in p.read_text()}
    assert with_kernels, "no kernels found"
    assert with_kernels <= listed
    # the compiled code reads the constants and functions of the kernel modules it imports
    kernel_modules = {p for p in with_kernels if p.parent.name == "kernels"}
    for module in kernel_modules:
        assert _pinik_imports(module) <= listed, module


def _python(code: str, cache: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PINIK_KERNEL_CACHE=str(cache))
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        cwd=PACKAGE.parent,
    )


# A specialisation no call of pinik makes (float32 matrices): quick to compile.
COUNTED = """
    import numpy as np
    import pinik
    from pinik.ik import targets
    from pinik.kernels import jit
    from pinik.ik.solve import counts_compile_time

    arm = pinik.load_robot("paper_arm")
    target = pinik.Target.position(arm.fk(np.full(6, 0.4)).translation)
    pinik.solve(arm, target, seed=0)  # the cache's kernels (compiled now if it lacks them)

    def solve_and_compile():
        targets._orthonormality(np.eye(3, dtype=np.float32))
        return pinik.solve(arm, target, seed=1)

    counted = counts_compile_time(solve_and_compile)()
    again = pinik.solve(arm, target, seed=2)
    print(counted.stats.compile_time, again.stats.compile_time, jit.compile_seconds())
"""


def test_a_compile_is_said_once_counted_and_cached_for_the_next_process(tmp_path):
    cache = tmp_path / "cache"
    folder = cache / f"kernels-{jit.kernel_key()}"
    shutil.copytree(jit.cache_dir(), folder)
    for entry in folder.rglob("*_orthonormality*"):
        entry.unlink()
    first = _python(COUNTED, cache)
    assert first.returncode == 0, first.stderr
    assert first.stderr.count("pinik: compiling kernels") == 1
    counted, again, total = map(float, first.stdout.split())
    assert 0.0 < counted <= total
    assert again == 0.0
    second = _python(COUNTED, cache)
    assert second.returncode == 0, second.stderr
    assert "compiling" not in second.stderr
    assert second.stdout.split() == ["0.0", "0.0", "0.0"]
    assert list(folder.rglob("*_orthonormality*.nbc"))


def _solve_in_worker(seed: int) -> tuple[bool, float]:
    import numpy as np

    import pinik

    arm = pinik.load_robot("paper_arm")
    target = pinik.Target.pose(arm.fk(np.full(6, 0.2 + 0.1 * seed)))
    result = pinik.solve(arm, target, all_solutions=True, seed=seed)
    return result.reached, jit.compile_seconds()


def test_a_new_worker_process_loads_what_this_one_compiled():
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    reached, _ = _solve_in_worker(0)  # compiled here, or loaded, and kept on disk
    assert reached
    context = multiprocessing.get_context("spawn")  # a new interpreter, as a Dask worker is
    with ProcessPoolExecutor(1, mp_context=context) as workers:
        reached, seconds = workers.submit(_solve_in_worker, 1).result(timeout=600)
    assert reached
    assert seconds == 0.0
