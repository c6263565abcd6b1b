"""One sweep point, run where a worker runs it: build, simulate, measure.

:func:`run_point` is what the execution backends send to local processes or
Dask workers; it imports nothing heavier than the scenarios. It never raises
for a bad point: divergence and any error become the outcome's ``status``
(``diverged`` or ``failed``) and ``message``. Only an interruption (Ctrl-C)
propagates.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..controllers.model_inertia import min_eig_model_inertia
from ..scenarios import Scenario
from ..simulation import DivergenceError

#: The metrics a sweep can keep (``[sweep] metrics``), in table order.
#: ``max_abs_error`` and ``rms_error`` give one column per joint (after the
#: transient; NaN for a run that stopped before its end) plus the worst joint;
#: ``parameter_error_final`` is
#: ``‖Θ^ − Θ‖ / ‖Θ‖`` at the end; ``min_eig_H_hat`` the smallest eigenvalue of
#: the controller's model inertia ``H^(q)`` at the final logged state;
#: ``diverged`` true for a diverged run; ``lost_tracking`` true for a run that
#: completed but lost tracking (status ``lost-tracking``, docs/method.md §15);
#: ``simulated_time`` how far the run got [s]; ``wall_time`` build + run + metrics [s].
METRICS = (
    "max_abs_error",
    "rms_error",
    "parameter_error_final",
    "min_eig_H_hat",
    "diverged",
    "lost_tracking",
    "simulated_time",
    "wall_time",
)
#: Metrics with one column per joint (plus the worst joint).
PER_JOINT_METRICS = ("max_abs_error", "rms_error")
#: Metrics a sweep may minimise to choose its best point (``[sweep] objective``).
OBJECTIVES = ("max_abs_error", "rms_error", "parameter_error_final", "wall_time")


@dataclass(frozen=True)
class PointTask:
    """What a worker needs to run one point (plain, picklable data)."""

    index: int
    key: str
    scenario: dict[str, Any]
    transient: float
    keep_result: bool = False


def run_point(task: PointTask) -> dict[str, Any]:
    """Run one point; returns its outcome (plain data, plus the result when kept).

    Keys: ``status`` (``completed``, ``lost-tracking``, ``diverged``, ``failed``),
    ``message``,
    ``joint_names``, ``max_abs_error`` and ``rms_error`` (per-joint lists),
    ``parameter_error_final``, ``min_eig_H_hat``, ``simulated_time``,
    ``wall_time`` and, when ``task.keep_result``, ``result``.
    """
    wall0 = time.perf_counter()
    outcome: dict[str, Any] = {"status": "failed", "message": "", "joint_names": []}
    try:
        built = Scenario.from_dict(task.scenario).build()
        try:
            result = built.run()
        except DivergenceError as exc:
            result = exc.result
        outcome.update(result_metrics(result, built.controller.space, task.transient))
        outcome["status"] = result.status
        outcome["message"] = result.message
        if task.keep_result:
            outcome["result"] = result
    except Exception as exc:  # noqa: BLE001 - a failing point must not stop the sweep
        outcome["status"] = "failed"
        outcome["message"] = _error_message(exc)
    outcome["wall_time"] = time.perf_counter() - wall0
    return outcome


def result_metrics(result, space, transient: float) -> dict[str, Any]:
    """The metrics of one result: see :data:`METRICS`."""
    summary = result.summary(transient)
    n = result.n
    has_rows = len(result.t) > 0
    # A run that stopped (diverged) before the transient has no errors after it.
    measured = has_rows and result.t[-1] >= transient - 1e-12
    return {
        "joint_names": list(result.joint_names),
        "max_abs_error": list(summary["max_abs_error"]) if measured else [np.nan] * n,
        "rms_error": list(summary["rms_error"]) if measured else [np.nan] * n,
        "parameter_error_final": float(summary.get("parameter_error_final", np.nan)),
        "min_eig_H_hat": (
            min_eig_model_inertia(space, result.q[-1], result.theta_hat[-1])
            if has_rows else np.nan
        ),
        "simulated_time": float(summary["simulated_time"]),
    }


def failed_outcome(message: str) -> dict[str, Any]:
    """The outcome of a point that could not be run at all (e.g. its worker died)."""
    return {"status": "failed", "message": message, "joint_names": [], "wall_time": np.nan}


def _error_message(exc: BaseException) -> str:
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (at {frames[-1].filename}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{where}"
