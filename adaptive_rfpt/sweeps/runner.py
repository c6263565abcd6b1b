"""Running a sweep: points to a backend, outcomes to the table, then the figure.

The output folder holds:

- ``results.csv`` — one row per finished point (see :mod:`.table`), appended as
  points finish and sorted by point at the end;
- ``sweep.json`` — the sweep as read (base scenario, axes, every point's key
  and values);
- ``summary.png`` — the summary figure (see :mod:`.figure`);
- ``points/<key>.npz`` — each point's :class:`SimulationResult` with
  ``keep_results``;
- ``results.parquet`` — the table again, with ``parquet=True`` (needs pyarrow,
  the ``parquet`` extra);
- ``results.previous.csv`` (then ``results.previous.2.csv``, ...) — the rows of
  another sweep that was in the folder, kept when ``overwrite=True`` replaces it.

Running the same sweep into the same folder again resumes it: points with a
``completed`` or ``diverged`` row (and, with ``keep_results``, an ``.npz`` that
loads: a corrupt one is run again) are not run again; ``failed`` points are.
A sweep that extends the one in the folder (every old row is one of its
points) resumes too; any other sweep is refused unless ``overwrite=True``:
rows are never dropped silently. One sweep at a time writes into a folder (a
lock file, released when its process ends).
"""

from __future__ import annotations

import contextlib
import datetime
import json
import math
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..atomic import FolderBusyError, folder_lock, write_atomic
from ..errors import InputError
from ..output_folder import check_output_folder
from .backends import SweepError, make_backend
from .spec import SweepFileError, SweepSpec, load_sweep, sweep_from_dict
from .sweep_progress import SweepProgress
from .table import (
    DONE_STATUSES,
    ResultsTable,
    outcome_values,
    parquet_available,
    parse_metric,
    table_columns,
    to_structured_array,
    write_parquet,
)
from .worker import PointTask

RESULTS_CSV = "results.csv"
PREVIOUS_CSV = "results.previous.csv"
RESULTS_PARQUET = "results.parquet"
SPEC_JSON = "sweep.json"
FIGURE_PNG = "summary.png"
POINTS_DIR = "points"


@dataclass
class SweepResult:
    """What a sweep produced: the table (``rows``, one dict per finished point,
    by point index), the best point and the files written."""

    spec: SweepSpec
    out_dir: Path
    columns: list[str]
    rows: list[dict[str, Any]]
    resumed: int = 0
    run: int = 0
    best: dict[str, Any] | None = None
    table_path: Path | None = None
    figure_path: Path | None = None
    parquet_path: Path | None = None
    wall_time: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def total(self) -> int:
        """Points in the sweep."""
        return len(self.spec.points)

    @property
    def remaining(self) -> int:
        """Points without a row yet (``max_points`` or an interruption)."""
        return self.total - len(self.rows)

    def count(self, status: str) -> int:
        """Rows with this status (``completed``, ``diverged``, ``failed``)."""
        return sum(1 for row in self.rows if row["status"] == status)

    @property
    def complete(self) -> bool:
        """Every point has a row and none failed."""
        return self.remaining == 0 and self.count("failed") == 0

    def column(self, name: str) -> list[Any]:
        """One column over the rows."""
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; the columns are {', '.join(self.columns)}")
        return [row.get(name) for row in self.rows]

    def to_array(self) -> np.ndarray:
        """The table as a numpy structured array (one field per column)."""
        return to_structured_array(self.rows, self.columns)


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep; ``result`` holds what was done (all of it is on disk)."""

    def __init__(self, message: str, result: SweepResult):
        super().__init__(message)
        self.result = result


def as_spec(spec_or_path) -> SweepSpec:
    """A :class:`SweepSpec` from a spec, a sweep TOML path, or sweep data (a mapping)."""
    if isinstance(spec_or_path, SweepSpec):
        return spec_or_path
    if isinstance(spec_or_path, Mapping):
        return sweep_from_dict(spec_or_path)
    if isinstance(spec_or_path, (str, os.PathLike)):
        return load_sweep(spec_or_path)
    raise TypeError(f"run_sweep needs a SweepSpec, a sweep file path or sweep data, not "
                    f"{type(spec_or_path).__name__}")


def run_sweep(
    spec_or_path,
    out_dir: str | os.PathLike,
    *,
    workers: int | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    keep_results: bool = False,
    max_points: int | None = None,
    progress: bool | None = None,
    figure: bool = True,
    overwrite: bool = False,
    parquet: bool = False,
) -> SweepResult:
    """Run every point of a sweep not done yet in ``out_dir``; returns the table.

    ``executor``: ``local`` (``workers`` processes, default one per core;
    ``workers=1`` runs in this process) or ``dask`` (the cluster at the
    ``scheduler`` address, or a local Dask cluster of ``workers`` processes).
    ``keep_results`` saves each point's result as ``points/<key>.npz``;
    ``max_points`` runs at most that many new points (the rest on a later call);
    ``progress``: report on stderr (``None``: live on a terminal, else only a
    final line; ``False``: nothing). ``overwrite`` replaces another sweep's table
    in the folder (its rows are kept in ``results.previous*.csv``); ``parquet``
    also writes ``results.parquet``. Raises :class:`SweepFileError` for an
    invalid sweep, :class:`SweepError` for a folder it cannot use and
    :class:`SweepInterrupted` on Ctrl-C.
    """
    spec = as_spec(spec_or_path)
    backend = make_backend(executor, workers=workers, scheduler=scheduler)
    if max_points is not None and (isinstance(max_points, bool)
                                   or not isinstance(max_points, int) or max_points < 0):
        raise SweepError(f"max_points must be a whole number >= 0, got {max_points!r}")
    if parquet and not parquet_available():
        raise SweepError("a Parquet table needs pyarrow: pip install 'adaptive_rfpt[parquet]'")
    out = Path(out_dir)
    try:
        check_output_folder(out)  # a file, a path under a file, a read-only file system
    except InputError as exc:
        raise SweepError(str(exc)) from None
    for name in (RESULTS_CSV, SPEC_JSON):
        if (out / name).exists() and not (out / name).is_file():
            raise SweepError(f"{out / name} is not a file: a sweep writes its {name} there; "
                             "remove it or use another folder")
    try:
        with folder_lock(out):
            return _run(spec, out, backend, keep_results, max_points, progress, figure,
                        overwrite, parquet)
    except FolderBusyError:
        raise SweepError(f"another sweep or run is writing into {out}: wait for it or use "
                         "another folder") from None


def _run(spec, out, backend, keep_results, max_points, progress, figure, overwrite,
         parquet) -> SweepResult:
    wall0 = time.perf_counter()
    joint_names = probe_joint_names(spec)
    columns = table_columns(spec.axis_paths, spec.metrics, joint_names)
    store = ResultsTable(out / RESULTS_CSV, columns)
    done, previous = _resume(spec, store, out, keep_results, overwrite)
    write_atomic(out / SPEC_JSON, json.dumps({**spec.to_dict(), "version": __version__},
                                             indent=1) + "\n")
    pending = [p for p in spec.points if p.key not in done]
    if max_points is not None:
        pending = pending[:max_points]
    tasks = [PointTask(p.index, p.key, p.scenario, spec.transient, keep_results)
             for p in pending]
    points = {p.key: p for p in spec.points}
    reporter = SweepProgress(
        len(spec.points), len(done), len(tasks), enabled=progress, label=spec.name,
        resumed_diverged=sum(1 for r in done.values() if r["status"] == "diverged"),
    ) if progress is not False else None
    rows = dict(done)
    run = 0
    interrupted = False
    try:
        with contextlib.closing(backend.run(tasks)) as outcomes:
            for task, outcome in outcomes:
                point = points[task.key]
                row = make_row(point, outcome, spec.metrics, joint_names)
                simulation = outcome.get("result")
                if keep_results and simulation is not None:
                    relative = f"{POINTS_DIR}/{point.key}.npz"
                    simulation.save(out / relative)
                    row["result_file"] = relative
                # kept before it is appended: the table rewritten after a Ctrl-C that
                # comes between the two still holds the row the file already showed
                rows[point.key] = row
                run += 1
                store.append(row)
                if reporter is not None:
                    reporter.update(row["status"])
    except KeyboardInterrupt:
        interrupted = True
    ordered = sorted(rows.values(), key=lambda r: r["point"])
    store.rewrite(ordered)
    result = SweepResult(spec=spec, out_dir=out, columns=columns, rows=ordered,
                         resumed=len(done), run=run, table_path=store.path)
    if previous is not None:
        result.extra["previous"] = previous
    result.best = best_row(ordered, spec.objective)
    if parquet:
        result.parquet_path = write_parquet(out / RESULTS_PARQUET, ordered, columns)
    if figure and ordered:
        from .figure import summary_figure

        try:
            result.figure_path = summary_figure(ordered, spec, out / FIGURE_PNG,
                                                objective=spec.objective, best=result.best)
        except Exception as exc:  # noqa: BLE001 - the table matters more than the figure
            result.extra["figure_error"] = f"{type(exc).__name__}: {exc}"
    result.wall_time = time.perf_counter() - wall0
    if reporter is not None:
        note = ("interrupted: re-run to resume" if interrupted
                else f"{result.remaining} points left: re-run to continue"
                if result.remaining else "")
        reporter.close(note)
    if interrupted:
        raise SweepInterrupted(
            f"sweep interrupted with {len(ordered)} of {len(spec.points)} points done; "
            "re-run the same sweep into the same folder to resume", result)
    return result


def probe_joint_names(spec: SweepSpec) -> list[str]:
    """Build the first point (catching what the file check cannot, before any run)
    and return its joint names (the per-joint columns of the table)."""
    point = spec.points[0]
    try:
        built = point.build_scenario().build()
    except Exception as exc:  # noqa: BLE001 - reported as a sweep file error
        label = ", ".join(f"{k} = {v!r}" for k, v in point.params.items()) or "the base"
        raise SweepFileError(f"{spec.source}: sweep point 0 ({label}) cannot be built: "
                             f"{type(exc).__name__}: {exc}") from None
    return list(built.plant.dynamics.joint_names)


def make_row(point, outcome: dict[str, Any], metrics: list[str],
             joint_names: list[str]) -> dict[str, Any]:
    """The table row of one point's outcome."""
    return {
        "point": point.index,
        "key": point.key,
        **point.params,
        **outcome_values(outcome, metrics, joint_names),
        "status": outcome["status"],
        "message": outcome.get("message", ""),
        "finished_at": datetime.datetime.now(datetime.timezone.utc).isoformat(
            timespec="microseconds"),
        "result_file": "",
    }


def best_row(rows: list[dict[str, Any]], objective: str) -> dict[str, Any] | None:
    """The completed row with the lowest objective (first by point on ties)."""
    candidates = [r for r in rows if r["status"] == "completed"
                  and isinstance(r.get(objective), float) and math.isfinite(r[objective])]
    return min(candidates, key=lambda r: (r[objective], r["point"])) if candidates else None


def _resume(spec, store: ResultsTable, out: Path, keep_results: bool,
            overwrite: bool) -> tuple[dict[str, dict], Path | None]:
    """Rows of the existing table that are still valid for this sweep, by key, and
    where the rows of another sweep were kept (None: there were none). The
    table is rewritten with just the valid rows."""
    header, old = store.read()
    if not header:
        return {}, None
    points = {p.key: p for p in spec.points}
    compatible = set(store.columns) <= set(header)
    foreign = [cells for cells in old if cells.get("key") not in points]
    previous = None
    if foreign or not compatible:
        if not overwrite:
            what = (f"{len(foreign)} of its {len(old)} rows are not points of this sweep"
                    if foreign else "its columns are not this sweep's")
            raise SweepError(f"{out} holds the results of another sweep ({what}): use another "
                             "folder, or --overwrite (overwrite=True) to replace them; the old "
                             "rows are then kept in results.previous.csv")
        previous = _free_previous(out)
        write_atomic(previous, store.path.read_bytes())
    done: dict[str, dict] = {}
    for cells in old:
        point = points.get(cells.get("key", ""))
        if point is None or not compatible or cells.get("status") not in DONE_STATUSES:
            continue
        if keep_results and not _readable_result(out, cells.get("result_file")):
            continue  # missing or corrupt: the point runs again
        try:
            row = _typed_row(point, cells, store.columns, spec.axis_paths)
        except ValueError:
            continue
        done[point.key] = row  # a later row of the same point wins
    store.rewrite(sorted(done.values(), key=lambda r: r["point"]))
    return done, previous


def _readable_result(out: Path, relative: str | None) -> bool:
    """Whether ``out/relative`` is a result file that loads (checked in full)."""
    from ..simulation import ResultFileError, SimulationResult

    if not relative or not (out / relative).is_file():
        return False
    try:
        SimulationResult.load(out / relative)
    except ResultFileError:
        return False
    return True


def _free_previous(out: Path) -> Path:
    """``results.previous.csv``, or the first ``results.previous.N.csv`` not taken."""
    path = out / PREVIOUS_CSV
    number = 2
    while path.exists():
        path = out / f"results.previous.{number}.csv"
        number += 1
    return path


def _typed_row(point, cells: dict[str, str], columns: list[str],
               axis_paths: list[str]) -> dict[str, Any]:
    row: dict[str, Any] = {}
    for column in columns:
        text = cells.get(column, "")
        if column == "point":
            row[column] = point.index
        elif column == "key":
            row[column] = point.key
        elif column in axis_paths:
            row[column] = point.params[column]
        elif column in ("status", "message", "finished_at", "result_file"):
            row[column] = text
        else:
            row[column] = parse_metric(column, text)
    return row
