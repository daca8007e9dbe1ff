"""Output files: checked before the work that fills them, so a bad path fails at once."""

from __future__ import annotations

import os
from pathlib import Path

from pinik.core.errors import OutputPathError


def writable_path(path: str | os.PathLike[str], what: str = "output file") -> Path:
    """``path`` as a :class:`~pathlib.Path` once it is known that a file can be written there.

    Missing folders are created. The check opens the file for appending (and
    removes it again if it did not exist), so it answers what the operating
    system answers: read-only places, ``/proc``, a folder in the way, a full disk.

    Raises:
        OutputPathError: the file cannot be written; the message says why.
    """
    try:
        path = Path(os.fspath(path)).expanduser()
    except TypeError:
        raise OutputPathError(repr(path), "not a file path", what) from None
    if not str(path).strip():
        raise OutputPathError(repr(str(path)), "empty file name", what)
    if path.is_dir():
        raise OutputPathError(str(path), "it is a folder; give a file name", what)
    existed = path.exists()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "a"):
            pass
    except OSError as exc:
        raise OutputPathError(str(path), exc.strerror or str(exc), what) from None
    if not existed:
        path.unlink(missing_ok=True)
    return path
