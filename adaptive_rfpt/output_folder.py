"""The folder a run writes into: it exists (or can be created) and is writable,
checked before anything runs, so a run never simulates for minutes and then
fails to save."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import InputError

__all__ = ["OutputFolderError", "check_output_folder"]


class OutputFolderError(InputError):
    """The output folder cannot be created or written."""


def check_output_folder(path: str | os.PathLike) -> Path:
    """Create ``path`` (and its parents) if needed and check that files can be
    written into it; raises :class:`OutputFolderError` naming the problem and the fix."""
    path = Path(path)
    fix = "choose another folder with --out DIR"
    for parent in (path, *path.parents):
        if parent.exists() and not parent.is_dir():
            raise OutputFolderError(
                f"cannot use the output folder {path}: {parent} is a file, not a folder; {fix}"
            )
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise OutputFolderError(f"cannot create the output folder {path}: {reason}; {fix}") \
            from None
    try:
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise OutputFolderError(f"the output folder {path} is not writable: {reason}; {fix}") \
            from None
    return path

