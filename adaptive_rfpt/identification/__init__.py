"""Identification of a robot's parameters from a log of its joints (docs/method.md §17).

Layer: above simulation (it reads result files); imports robots, dynamics,
trajectories and simulation.result only; only the command line and the
scenarios import it. It calls no Pinocchio algorithm itself: the regressors
come from :mod:`adaptive_rfpt.dynamics`. The names below load on first use
(the command line's parsers import :mod:`.defaults` only, not SciPy).
"""

from __future__ import annotations

import importlib

#: Public name -> the module that defines it.
_EXPORTS = {
    "Identification": "pipeline",
    "IdentifySettings": "pipeline",
    "identify": "pipeline",
    "JointLog": "log",
    "LogError": "log",
    "read_log": "readers",
}


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = sorted(_EXPORTS)
