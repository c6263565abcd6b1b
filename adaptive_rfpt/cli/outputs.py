"""The outputs of one ``adaptive-rfpt run`` in its folder, written as one set.

The folder is locked while the run writes (a second run into it is refused),
the files are written into a hidden staging folder inside it, and then moved
into place together with signals held back: a reader never sees files of two
runs, and a re-run replaces the earlier set as a whole (its files that the new
set lacks are removed, and the removal is reported). The result is written
first; an output that cannot be written (a full disk) is reported as missing
and never takes the result with it.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from ..atomic import FolderBusyError, deferred_signals, folder_lock, umask_mode
from .errors import CLIError, OutputError
from .messages import oserror_text

#: Files a run writes (the figures: plotting.RESULT_FIGURES): what an earlier set may hold.
RESULT = "result.npz"
PARTIAL = "result.partial.npz"
SUMMARY = "summary.json"
REPLAY = "replay.html"


def run_file_names() -> set[str]:
    from ..plotting import RESULT_FIGURES

    return {RESULT, PARTIAL, SUMMARY, REPLAY, *(f"{stem}.png" for stem in RESULT_FIGURES)}


class RunFolder:
    """Use as ``with RunFolder(path) as folder:``; :meth:`write` stages files,
    :meth:`commit` puts them in place."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.staged: dict[str, Path] = {}
        self.missing: dict[str, str] = {}
        self.replaced: list[str] = []
        self._stage: Path | None = None
        self._lock = None

    def __enter__(self) -> RunFolder:
        self._lock = folder_lock(self.path)
        try:
            self._lock.__enter__()
        except FolderBusyError:
            raise CLIError(f"another adaptive-rfpt run is writing into {self.path}: wait for it "
                           "or choose another --out folder") from None
        try:
            self._check_targets()
        except BaseException:
            self._lock.__exit__(None, None, None)
            raise
        return self

    def _check_targets(self) -> None:
        """Refuse, before anything runs, a folder where a file of the set cannot go
        (``result.npz`` being a folder would fail only at the final move)."""
        for name in sorted(run_file_names()):
            target = self.path / name
            if target.exists() and not target.is_file():
                raise CLIError(f"{target} is not a file: a run writes its {name} there; "
                               "remove it or choose another --out folder")

    def __exit__(self, *exc) -> None:
        """Remove the staging folder (unless :meth:`commit` failed and kept it) and
        release the lock."""
        try:
            if self._stage is not None:
                shutil.rmtree(self._stage, ignore_errors=True)
        finally:
            self._lock.__exit__(*exc)

    def _staging(self) -> Path:
        if self._stage is None:
            self._stage = Path(tempfile.mkdtemp(prefix=".incoming-", dir=self.path))
        return self._stage

    def write(self, name: str, writer: Callable[[Path], object], *, required: bool = False
              ) -> bool:
        """Stage ``name``: ``writer(path)`` writes it. An ``OSError`` (a full disk)
        makes it missing, or, when ``required``, an :class:`OutputError`."""
        path = self._staging() / name
        try:
            writer(path)
        except OSError as exc:
            path.unlink(missing_ok=True)
            if required:
                raise OutputError(f"could not write {self.path / name}: "
                                  f"{oserror_text(exc)}") from None
            self.missing[name] = oserror_text(exc)
            return False
        self.staged[name] = path
        return True

    def write_many(self, names: list[str], writer: Callable[[Path], object]) -> bool:
        """Stage several files that ``writer(folder)`` writes at once into the staging
        folder (all or none: on an ``OSError`` every one of ``names`` is missing)."""
        try:
            writer(self._staging())
        except OSError as exc:
            for name in names:
                (self._staging() / name).unlink(missing_ok=True)
                self.missing[name] = oserror_text(exc)
            return False
        for name in names:
            self.staged[name] = self._staging() / name
        return True

    def commit(self, last: str | None = None) -> list[str]:
        """Put the staged files in place (``last`` after the others) and remove the
        earlier set's other files; returns the names written."""
        earlier = {name for name in run_file_names() if (self.path / name).is_file()}
        order = sorted(self.staged, key=lambda name: name == last)
        mode = umask_mode()
        moved: list[str] = []
        with deferred_signals():
            try:
                for name in sorted(earlier - set(self.staged)):
                    (self.path / name).unlink(missing_ok=True)
                    self.replaced.append(name)
                for name in order:
                    os.chmod(self.staged[name], mode)
                    os.replace(self.staged[name], self.path / name)
                    moved.append(name)
            except OSError as exc:
                raise OutputError(self._keep_staged(order, moved, exc)) from None
        return order

    def _keep_staged(self, order: list[str], moved: list[str], exc: OSError) -> str:
        """A failed commit keeps what it could not move (in a visible folder next to
        the set) and says where it is."""
        kept = self._stage
        visible = self.path / f"unsaved-{kept.name.removeprefix('.incoming-')}"
        try:
            os.rename(kept, visible)
            kept = visible
        except OSError:
            pass
        self._stage = None  # __exit__ must not remove it
        left = [name for name in order if name not in moved]
        return (f"could not put the run's files in place in {self.path}: "
                f"{oserror_text(exc)}; the files not moved ({', '.join(left)}) are kept in "
                f"{kept}")
