"""The command line ``adaptive-rfpt``: run scenarios, reproduce the paper, plot, replay.

Commands (``adaptive-rfpt COMMAND --help`` shows each one's options and an
example), one module each::

    adaptive-rfpt run [NAME | FILE.toml] [options]   simulate one scenario (.run)
    adaptive-rfpt run --from-result RESULT.npz      re-run the scenario a result stored
    adaptive-rfpt paper [--out DIR] [--duration S]  the paper's Figures 1-7 and report (.paper)
    adaptive-rfpt plot RESULT.npz [--out DIR]       figures of a saved result (.plot)
    adaptive-rfpt replay RESULT.npz [--live] ...    Meshcat replay, HTML file or live (.replay)
    adaptive-rfpt robots                            robots available (.robots)
    adaptive-rfpt scenarios [--show NAME]           built-in scenarios, as TOML (.scenarios)
    adaptive-rfpt sweep FILE.toml --out DIR         a parameter sweep (.sweep)

Exit codes are in :mod:`.exits`, the command line's errors in :mod:`.errors`, what
it prints in :mod:`.messages`, argument types in :mod:`.arguments`, stop signals in
:mod:`.signals`; the entry point of the console script is :mod:`.entry`. This
package imports its modules only when asked (the console script starts fast, and
Ctrl-C during start-up is quiet).
"""

from __future__ import annotations

import importlib

#: Public names -> the module that defines them.
_EXPORTS = {
    "main": "app",
    "build_parser": "app",
    "ProgressBar": "run_progress",
    "progress_wanted": "run_progress",
    "parse_friction": "overrides",
    "format_summary": "report",
    "reliability_lines": "report",
    "EXIT_OK": "exits",
    "EXIT_FAILED": "exits",
    "EXIT_USAGE": "exits",
    "EXIT_LOST_TRACKING": "exits",
    "EXIT_INTERRUPTED": "exits",
    "CLIError": "errors",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
