"""The results table of a sweep: one CSV row per point, appended as points finish.

Columns: ``point`` (index in the sweep), ``key`` (the point's hash), one column
per axis (its dotted path), the metric columns (per-joint ones as
``max_abs_error[cart]``; ``max_abs_error`` alone is the worst joint), then
``status`` (``completed``, ``lost-tracking``, ``diverged`` or ``failed``), ``message``,
``finished_at`` (UTC, ISO 8601) and ``result_file`` (the point's ``.npz``,
relative to the output folder, when kept).

Values are written so they read back exactly: floats with ``repr``, booleans as
``true``/``false``, tables and arrays as JSON. Rows are appended and flushed
one at a time, so an interrupted sweep keeps every finished point; whenever
the file is rewritten (on resume, and sorted by point at the end) that is done
atomically (:mod:`adaptive_rfpt.atomic`), with the mode the umask gives.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_path, write_atomic
from .worker import PER_JOINT_METRICS

#: Columns before the axes and after the metrics.
LEAD_COLUMNS = ("point", "key")
TAIL_COLUMNS = ("status", "message", "finished_at", "result_file")
#: Statuses of a finished point (a failed one is run again on resume).
DONE_STATUSES = ("completed", "lost-tracking", "diverged")


def metric_columns(metrics: Iterable[str], joint_names: list[str]) -> list[str]:
    """Table columns of the chosen metrics."""
    columns = []
    for metric in metrics:
        columns.append(metric)
        if metric in PER_JOINT_METRICS:
            columns += [f"{metric}[{name}]" for name in joint_names]
    return columns


def table_columns(axis_paths: list[str], metrics: list[str], joint_names: list[str]) -> list[str]:
    return [*LEAD_COLUMNS, *axis_paths, *metric_columns(metrics, joint_names), *TAIL_COLUMNS]


def outcome_values(outcome: dict[str, Any], metrics: list[str],
                   joint_names: list[str]) -> dict[str, Any]:
    """Metric columns of one outcome (per-joint values by name; NaN where absent)."""
    values: dict[str, Any] = {}
    names = list(outcome.get("joint_names") or [])
    for metric in metrics:
        if metric == "diverged":
            values[metric] = outcome["status"] == "diverged"
        elif metric == "lost_tracking":
            values[metric] = outcome["status"] == "lost-tracking"
        elif metric in PER_JOINT_METRICS:
            per_joint = [float(x) for x in outcome.get(metric) or []]
            values[metric] = max(per_joint) if per_joint and not any(
                math.isnan(x) for x in per_joint) else math.nan
            by_name = dict(zip(names, per_joint, strict=False))
            for name in joint_names:
                values[f"{metric}[{name}]"] = by_name.get(name, math.nan)
        else:
            values[metric] = float(outcome.get(metric, math.nan))
    return values


# -- cells --------------------------------------------------------------------------


def format_cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, str):
        return value
    return json.dumps(value, sort_keys=True)


def parse_metric(column: str, text: str) -> Any:
    """A metric cell read back (``diverged``, ``lost_tracking`` as bool, the others as
    float)."""
    if column in ("diverged", "lost_tracking"):
        if text not in ("true", "false"):
            raise ValueError(f"{column} is {text!r}")
        return text == "true"
    return float(text) if text else math.nan


# -- the file -----------------------------------------------------------------------


class ResultsTable:
    """``results.csv`` of one output folder (only the sweep's own process writes it)."""

    def __init__(self, path: Path, columns: list[str]):
        self.path = Path(path)
        self.columns = list(columns)

    def read(self) -> tuple[list[str], list[dict[str, str]]]:
        """Header and well-formed rows of the existing file (a torn last line is skipped)."""
        if not self.path.is_file():
            return [], []
        text = self.path.read_text(encoding="utf-8", errors="replace")
        if not text.endswith("\n"):
            text = text[: text.rfind("\n") + 1]  # drop a line cut by an interruption
        reader = csv.reader(io.StringIO(text, newline=""))
        try:
            header = next(reader)
        except StopIteration:
            return [], []
        rows = []
        try:
            for cells in reader:
                if len(cells) == len(header):
                    rows.append(dict(zip(header, cells, strict=True)))
        except csv.Error:  # a damaged line: keep the rows before it
            pass
        return header, rows

    def rewrite(self, rows: list[dict[str, Any]]) -> None:
        """Replace the file by ``rows`` (atomically)."""
        buffer = io.StringIO(newline="")
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(self.columns)
        for row in rows:
            writer.writerow([format_cell(row.get(c)) for c in self.columns])
        write_atomic(self.path, buffer.getvalue())

    def append(self, row: dict[str, Any]) -> None:
        """Append one row and flush it to disk."""
        new = not self.path.is_file() or self.path.stat().st_size == 0
        try:
            with open(self.path, "a", encoding="utf-8", newline="") as handle:
                writer = csv.writer(handle, lineterminator="\n")
                if new:
                    writer.writerow(self.columns)
                writer.writerow([format_cell(row.get(c)) for c in self.columns])
                handle.flush()
                os.fsync(handle.fileno())
        except OSError as exc:  # a full disk: name the table (the rows before it are kept)
            raise OSError(exc.errno, exc.strerror or str(exc), str(self.path)) from None


def to_structured_array(rows: list[dict[str, Any]], columns: list[str]) -> np.ndarray:
    """The rows as a numpy structured array, one field per column (booleans,
    integers, floats and strings get their own dtypes; anything else is object)."""
    dtype = []
    for column in columns:
        values = [row.get(column) for row in rows]
        if values and all(isinstance(v, (bool, np.bool_)) for v in values):
            kind: Any = bool
        elif values and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool)
                            for v in values):
            kind = np.int64
        elif values and all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
                            for v in values):
            kind = np.float64
        elif all(isinstance(v, str) for v in values):
            kind = f"U{max([len(v) for v in values] + [1])}"
        else:
            kind = object
        dtype.append((column, kind))
    array = np.empty(len(rows), dtype=dtype)
    for i, row in enumerate(rows):
        array[i] = tuple(row.get(column) for column in columns)
    return array


def write_parquet(path: Path, rows: list[dict[str, Any]], columns: list[str]) -> Path:
    """Write the table as Parquet (needs pyarrow: the ``parquet`` extra); tables and
    arrays in cells are stored as JSON text."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    data = {}
    for column in columns:
        values = [row.get(column) for row in rows]
        if any(isinstance(v, (list, dict)) for v in values):
            values = [None if v is None else json.dumps(v, sort_keys=True) for v in values]
        data[column] = values
    with atomic_path(path) as tmp:
        pq.write_table(pa.table(data), str(tmp))
    return Path(path)


def parquet_available() -> bool:
    """Whether pyarrow (the ``parquet`` extra) is installed."""
    import importlib.util

    return importlib.util.find_spec("pyarrow") is not None
