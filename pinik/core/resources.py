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


def shipped_names() -> list[str]:
    """Names of the URDF models shipped with pinik."""
    return sorted(p.stem for p in models_dir().glob("*.urdf"))
