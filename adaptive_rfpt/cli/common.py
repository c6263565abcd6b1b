"""The names ``adaptive-rfpt realtime`` (:mod:`.realtime`) still imports from here.

What this module used to hold now lives in modules named by what they hold:
:mod:`.exits` (exit codes), :mod:`.errors` (the command line's errors),
:mod:`.messages` (what a command prints), :mod:`.arguments` (argument types and
the sub-command parser), :mod:`.signals` (stop signals). Import from those;
this module goes once :mod:`.realtime` does.
"""

from __future__ import annotations

from .arguments import positive_float, subparser
from .exits import EXIT_FAILED, EXIT_LOST_TRACKING, EXIT_OK
from .messages import note, print_warnings, say, warn
from .signals import interrupted_code

__all__ = ["EXIT_FAILED", "EXIT_LOST_TRACKING", "EXIT_OK", "interrupted_code", "note",
           "positive_float", "print_warnings", "say", "subparser", "warn"]
