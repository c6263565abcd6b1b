"""Sweeps: many runs of a scenario over gains, model errors and disturbances.

A sweep file (TOML, see :mod:`.spec`) extends a scenario with grid and random
axes over dotted paths of its settings; :func:`run_sweep` runs every point on
local processes or a Dask cluster, one table row per point (see
:mod:`.runner`), and draws a summary figure. Re-running resumes.

Example::

    from adaptive_rfpt.sweeps import run_sweep
    result = run_sweep("gains.toml", "out/gains", workers=2)
    print(result.best)

The command line: ``adaptive-rfpt sweep FILE.toml --out DIR``
(:mod:`adaptive_rfpt.cli.sweep`).
"""

from .backends import EXECUTORS, SweepError, default_workers
from .runner import SweepInterrupted, SweepResult, run_sweep
from .spec import (
    MAX_AXIS_VALUES,
    MAX_POINTS,
    GridAxis,
    RandomAxis,
    SweepFileError,
    SweepPoint,
    SweepSpec,
    load_sweep,
    loads_sweep,
    point_key,
    sweep_from_dict,
)
from .worker import METRICS, OBJECTIVES, PointTask, run_point

__all__ = [
    "EXECUTORS",
    "MAX_AXIS_VALUES",
    "MAX_POINTS",
    "METRICS",
    "OBJECTIVES",
    "GridAxis",
    "PointTask",
    "RandomAxis",
    "SweepError",
    "SweepFileError",
    "SweepInterrupted",
    "SweepPoint",
    "SweepResult",
    "SweepSpec",
    "default_workers",
    "load_sweep",
    "loads_sweep",
    "point_key",
    "run_point",
    "run_sweep",
    "sweep_from_dict",
]
