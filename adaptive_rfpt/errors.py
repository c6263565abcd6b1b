"""Exceptions shared by every layer (layer 0: imports nothing of the package).

:class:`InputError` is the base of every error that reports *bad input*: a
file, a key of a scenario, a command-line option, a robot model. Its message
names the problem and the fix. The command line exits with 2 for it and
only for it; any other exception inside the library is an internal error.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input from the user; the message names the problem and the fix."""


__all__ = ["InputError"]
