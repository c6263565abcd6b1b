"""The command line's own errors: bad usage or input (exit 2), an output that could
not be written (exit 1)."""

from __future__ import annotations

from ..errors import InputError


class CLIError(InputError):
    """Bad usage or input: printed as ``adaptive-rfpt: error: ...``, exit code 2."""


class OutputError(Exception):
    """An output could not be written (a full disk, a folder made read-only, ...): not
    bad input, so the command exits with 1 (one line naming what is missing)."""


class StdoutError(OutputError):
    """The standard output cannot be written (``> /dev/full``)."""
