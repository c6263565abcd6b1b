"""The loop's settings, declared once, and the rules that tie them together.

:data:`LOOP` declares the loop's settings (the control period ``dt``, the
``duration``, the ``integrator``, the ``divergence_bound``; docs/method.md
§12) and :data:`LOG` the log's (``log_every``): their defaults, units and
allowed values (docs/settings.md), read by :func:`~.runner.simulate` and by
the scenario files' keys of the same names.

The rules that tie them together are in :mod:`.run_length`; the run budget
(cycles, logged rows, memory) is :func:`~adaptive_rfpt.budget.check_run_budget`.
"""

from __future__ import annotations

import numpy as np

from ..declarations import Component, Setting
from .integrators import INTEGRATORS

#: The loop (docs/method.md §12).
LOOP = Component(
    "loop",
    settings=(
        Setting("duration", np.float64, 20.0, "the simulated time", unit="s", low=0.0,
                strict=True),
        Setting("dt", np.float64, 1e-4, "the control period and integration step", unit="s",
                low=0.0, strict=True),
        Setting("integrator", np.int64, "euler", "how the plant's state is advanced over dt "
                "(euler is the paper's)", choices=tuple(INTEGRATORS)),
        Setting("divergence_bound", np.float64, 1e4, "a |q| or |dq| beyond this "
                "ends the run as diverged", unit="rad, m, rad/s, m/s", low=0.0, strict=True,
                infinite=True),
    ),
    doc="The control loop: its period, length, integrator and divergence bound.",
    section="§12",
)

#: The log of a run (docs/method.md §12).
LOG = Component(
    "log",
    settings=(
        Setting("log_every", np.int64, 1, "one logged row every this many cycles (from "
                "cycle 0)", low=1),
    ),
    doc="What a run keeps of its cycles.",
    section="§12",
)


__all__ = ["LOG", "LOOP"]
