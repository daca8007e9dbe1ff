"""How pinik's kernels are compiled and where their machine code is kept.

Every compiled function of pinik is decorated with :func:`kernel` (numba's
``njit(cache=True)``), which keeps the machine code in one folder per *kernel
key*. The key names every input the code depends on: the text of every file that
holds kernels (a callee's change recompiles its callers, which numba's own
per-file stamps miss), the numba, numpy and Python versions. The machine's CPU
is checked by numba itself for each entry.

A built wheel ships the kernels compiled when the wheel was built (the folder
``pinik/kernels/compiled``, written by ``python -m pinik.apps.warmup``). The first time a
process of that install needs them, they are copied into the user's cache, so a
fresh install answers at once. When the code must be compiled after all (an
editable checkout, another CPU, other numba or numpy versions), pinik says so
once on stderr, and :func:`compile_seconds` tells how much time went into it,
which ``SearchStats.compile_time`` reports per call.

Where the cache lives: ``$PINIK_KERNEL_CACHE`` if set, else ``pinik/`` inside
``$NUMBA_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/pinik`` (``~/.cache/pinik``).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import threading
import time
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any, TypeVar

import numba
import numpy as np
from numba.core import caching, event

PACKAGE = Path(__file__).resolve().parent.parent
"""The folder of the ``pinik`` package."""

KERNEL_FILES = (
    "kernels/analytic.py",
    "kernels/bounds.py",
    "kernels/curves.py",
    "kernels/descent.py",
    "kernels/kinematics.py",
    "kernels/layout.py",
    "kernels/mlsl.py",
    "kernels/problems.py",
    "kernels/sets.py",
    "kernels/jit.py",
    "ik/targets.py",
)
"""The files (relative to the package) whose text the compiled code depends on."""

SHIPPED = PACKAGE / "kernels" / "compiled"
"""Where a built wheel keeps the kernels compiled at build time."""

KEY_FILE = "KEY"
"""The file in a kernel folder that names the key it was compiled for."""

COMPILE_ESTIMATE = "20-60 s"
"""What the first compile of the main kernels takes on 2 cores (``scripts/bench_startup.py``)."""

F = TypeVar("F", bound=Callable[..., Any])


@cache
def kernel_key() -> str:
    """The key this install's compiled code is kept under: :func:`package_key` of pinik."""
    return package_key(PACKAGE)


def package_key(package: Path) -> str:
    """The kernel key of the package in ``package`` (16 hex digits).

    It changes when the text of any file in :data:`KERNEL_FILES` changes, or the
    numba, numpy or Python version.
    """
    digest = hashlib.sha256()
    for versions in (numba.__version__, np.__version__, sys.version):
        digest.update(versions.encode())
    for name in KERNEL_FILES:
        digest.update(name.encode())
        digest.update((package / name).read_bytes())
    return digest.hexdigest()[:16]


def cache_root() -> Path:
    """The folder that holds one kernel folder per key (see the module docstring)."""
    if os.environ.get("PINIK_KERNEL_CACHE"):
        return Path(os.environ["PINIK_KERNEL_CACHE"])
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"]) / "pinik"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "pinik"


@cache
def cache_dir() -> Path:
    """The kernel folder of this key, seeded from the shipped kernels the first time."""
    folder = cache_root() / f"kernels-{kernel_key()}"
    folder.mkdir(parents=True, exist_ok=True)
    if not (folder / KEY_FILE).is_file():
        if shipped_key() == kernel_key():
            shutil.copytree(SHIPPED, folder, dirs_exist_ok=True)
        (folder / KEY_FILE).write_text(kernel_key())
    return folder


def shipped_key() -> str | None:
    """The key of the shipped kernels, or None when this install ships none."""
    try:
        return (SHIPPED / KEY_FILE).read_text().strip()
    except OSError:
        return None


class KernelLocator(caching._CacheLocator):
    """numba's cache locator for pinik's kernels: :func:`cache_dir`, stamped :func:`kernel_key`."""

    def __init__(self, py_func, py_file):
        self._lineno = py_func.__code__.co_firstlineno
        relative = Path(py_file).resolve().relative_to(PACKAGE)
        self._path = str(cache_dir() / relative.parent)

    def get_cache_path(self) -> str:
        """The folder of this function's entries."""
        return self._path

    def get_source_stamp(self) -> str:
        """The kernel key: an entry of another key is stale."""
        return kernel_key()

    def get_disambiguator(self) -> str:
        """The function's first line, which tells apart functions of one name."""
        return str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file):
        """This locator for a function of pinik, None for any other (numba's own then)."""
        try:
            Path(py_file).resolve().relative_to(PACKAGE)
        except ValueError:
            return None
        try:
            self = cls(py_func, py_file)
            self.ensure_cache_path()
        except OSError:
            return None  # no writable cache: numba's own locators decide
        return self


class CompileClock(event.Listener):
    """Adds up the time numba spends compiling pinik's functions, and says so once on stderr."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self._depth = 0
        self._began = 0.0
        self._announced = False
        self._lock = threading.Lock()

    @staticmethod
    def _ours(ev: event.Event) -> bool:
        dispatcher = (ev.data or {}).get("dispatcher")
        module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
        return module == "pinik" or module.startswith("pinik.")

    def on_start(self, ev: event.Event) -> None:
        """A compile begins: start the clock at the outermost one; say so the first time."""
        if not self._ours(ev):
            return
        with self._lock:
            if self._depth == 0:
                self._began = time.perf_counter()
                if not self._announced:
                    self._announced = True
                    print(
                        "pinik: compiling kernels (once for this install, about"
                        f" {COMPILE_ESTIMATE}; they are cached after)...",
                        file=sys.stderr,
                        flush=True,
                    )
            self._depth += 1

    def on_end(self, ev: event.Event) -> None:
        """A compile ends: add the outermost one's time."""
        if not self._ours(ev):
            return
        with self._lock:
            self._depth -= 1
            if self._depth == 0:
                self.seconds += time.perf_counter() - self._began


_CLOCK = CompileClock()
event.register("numba:compile", _CLOCK)
if KernelLocator not in caching.CacheImpl._locator_classes:
    caching.CacheImpl._locator_classes.insert(0, KernelLocator)


def compile_seconds() -> float:
    """Seconds this process has spent compiling pinik's kernels so far [s]."""
    return _CLOCK.seconds


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba (``njit``), its machine code kept in :func:`cache_dir`."""
    return numba.njit(cache=True)(fn)  # type: ignore[return-value]
