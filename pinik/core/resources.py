"""The files that ship with pinik, found through :mod:`importlib.resources`.

The repository keeps them in its top-level ``models/`` folder; the build installs
that folder as the package ``pinik.models``, so an installed wheel, an editable
install and a zipped install all read them the same way. Pinocchio's parsers need
real files: a package that does not live on the file system is extracted once.
"""

from __future__ import annotations

import atexit
import contextlib
import functools
from importlib import resources
from pathlib import Path

MODELS_PACKAGE = "pinik.models"
"""The package the shipped models are installed as."""

_extracted = contextlib.ExitStack()
atexit.register(_extracted.close)


@functools.cache
def models_dir() -> Path:
    """Folder of the shipped URDF models (``paper_arm.urdf``, the hands)."""
    root = resources.files(MODELS_PACKAGE)
    if isinstance(root, Path):
        return root
    return Path(_extracted.enter_context(resources.as_file(root)))


def scenes_dir() -> Path:
    """Folder of the shipped data sets (``I.json``, ``II.json``)."""
    return models_dir() / "scenes"


SHIPPED_FOLDERS = (".", "arms")
"""Folders of ``models/`` that hold shipped URDFs (the paper's models; the industrial arms)."""


def shipped_urdf(name: str) -> Path | None:
    """The shipped URDF file called ``name`` (``paper_arm``, ``abb_irb120``, ...), or None."""
    for folder in SHIPPED_FOLDERS:
        path = models_dir() / folder / f"{name}.urdf"
        if path.is_file():
            return path
    return None


def shipped_names() -> list[str]:
    """Names of the URDF models shipped with pinik."""
    return sorted(p.stem for f in SHIPPED_FOLDERS for p in (models_dir() / f).glob("*.urdf"))
