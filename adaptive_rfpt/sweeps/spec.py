"""Sweep files: a base scenario plus axes, read from TOML and validated.

A sweep file::

    [sweep]
    base = "paper-nominal-rfpt"   # built-in name, or a scenario TOML path (relative to
                                  # this file); or leave it out and give a [scenario] table
    name = "gains-vs-mass"        # default: the file's name without .toml
    metrics = ["max_abs_error", "rms_error", "parameter_error_final", "min_eig_H_hat",
               "diverged", "lost_tracking", "simulated_time", "wall_time"]  # default: all
    objective = "max_abs_error"   # minimised to pick the best point (default)
    transient = 2.0               # [s] errors are measured after it (default 2.0)
    seed = 1                      # of the random samples (default 0)

    [sweep.set]                   # fixed changes to the base, applied first
    duration = 5.0
    "gains.K_D" = 50.0

    [sweep.grid]                  # cartesian product, last axis varying fastest
    "gains.Lambda" = [5.0, 10.0, 20.0]                            # values
    "gains.K_c" = { start = -1e7, stop = -1e6, num = 3, scale = "log" }
    "log_every" = { start = 1, stop = 10, step = 3 }              # 1, 4, 7, 10
    "controller" = { values = ["modified-slotine-li", "modified-slotine-li-rfpt"] }

    [sweep.random]                # `samples` seeded draws, combined with every grid point
    samples = 4
    "model.mass_scale" = { distribution = "uniform", low = 0.5, high = 2.0 }
    "disturbances.0.Fc" = { distribution = "normal", mean = 10.0, std = 1.0 }
    # also: "log-uniform" (low, high: same sign), "choice" (values = [...])

    [scenario]                    # instead of `base`: an inline scenario (the keys of a
    name = "..."                  # scenario file, see adaptive_rfpt.scenarios.toml_io)

Keys of ``set``, ``grid`` and ``random`` are dotted paths into the scenario's
data (:mod:`adaptive_rfpt.scenarios.paths`, as in ``adaptive-rfpt run --set``);
quote them (``"gains.Lambda"``), or write them as TOML tables
(``[sweep.grid.gains]`` then ``Lambda = [...]``).
There are ``len(grid) * samples`` points (grid only: ``len(grid)``; neither:
the base alone); the same random draws are combined with every grid point.

When the file is read, the base, the fixed changes, every value of every
axis (the ends of a long range) and the first point are checked, so a bad
value stops the sweep before any run, with a message that names the file, the
point and the key; a sweep has at most :data:`MAX_POINTS` points and an axis
at most :data:`MAX_AXIS_VALUES` values. The points themselves are made when
first needed (:attr:`SweepSpec.points`: all of them, each checked;
:meth:`SweepSpec.point`: one), so a dry run of a million points answers at
once. Each point is keyed by a hash of its scenario (without name and
description) and the transient: that key is what a resumed sweep recognises.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..scenarios import BUILTIN_SCENARIOS, Scenario, get_scenario
from ..scenarios import value_checks as v
from ..scenarios.paths import (
    COSMETIC_FIELDS,
    FIELDS,
    PathError,
    check_root,
    set_path,
    split_path,
)
from ..scenarios.toml_io import load_scenario, parse_toml, read_toml_text, scenario_from_dict
from ..scenarios.value_checks import ScenarioError, Where
from .worker import METRICS, OBJECTIVES

__all__ = [
    "DISTRIBUTIONS",
    "MAX_AXIS_VALUES",
    "MAX_POINTS",
    "GridAxis",
    "RandomAxis",
    "SweepFileError",
    "SweepPoint",
    "SweepSpec",
    "load_sweep",
    "loads_sweep",
    "point_key",
    "sweep_from_dict",
]

#: Keys of the ``[sweep]`` table.
SWEEP_KEYS = ("base", "name", "description", "metrics", "objective", "transient", "seed",
              "set", "grid", "random")
#: Keys of a grid range table.
RANGE_KEYS = ("start", "stop", "num", "step", "scale", "values")
#: Random distributions -> their parameters.
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "log-uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "choice": ("values",),
}
#: Default transient [s] before errors are measured.
DEFAULT_TRANSIENT = 2.0
#: Most points of one sweep, and most values of one grid axis.
MAX_POINTS = 10**7
MAX_AXIS_VALUES = 10**6
#: Axis values checked one by one when the file is read (a longer axis: its ends).
CHECKED_VALUES = 1000


class SweepFileError(ScenarioError):
    """A sweep file (or sweep data) is invalid; the message names the file and key."""


@dataclass(frozen=True)
class GridAxis:
    """One grid axis: a dotted path and its values (``log``: plot on a log scale)."""

    path: str
    values: tuple[Any, ...]
    log: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {"path": self.path, "values": list(self.values), "log": self.log}


@dataclass(frozen=True)
class RandomAxis:
    """One random axis: a dotted path and a distribution with its parameters."""

    path: str
    distribution: str
    parameters: dict[str, Any]

    @property
    def log(self) -> bool:
        return self.distribution == "log-uniform"

    def draw(self, rng: np.random.Generator, count: int) -> list[Any]:
        """``count`` values (plain Python numbers or the choice's values)."""
        p = self.parameters
        if self.distribution == "uniform":
            return [float(x) for x in rng.uniform(p["low"], p["high"], count)]
        if self.distribution == "log-uniform":
            sign = math.copysign(1.0, p["low"])
            lo, hi = sorted((math.log(abs(p["low"])), math.log(abs(p["high"]))))
            return [sign * math.exp(float(x)) for x in rng.uniform(lo, hi, count)]
        if self.distribution == "normal":
            return [float(x) for x in rng.normal(p["mean"], p["std"], count)]
        values = p["values"]
        return [copy.deepcopy(values[int(i)]) for i in rng.integers(0, len(values), count)]

    def to_dict(self) -> dict[str, Any]:
        return {"path": self.path, "distribution": self.distribution, **self.parameters}


@dataclass
class SweepPoint:
    """One point: its index, key, the axis values (``params``) and full scenario data."""

    index: int
    key: str
    params: dict[str, Any]
    scenario: dict[str, Any]

    def build_scenario(self) -> Scenario:
        return Scenario.from_dict(self.scenario)


@dataclass
class SweepSpec:
    """A checked sweep: the base scenario and the axes; the points on demand."""

    name: str
    source: str
    base: Scenario
    fixed: dict[str, Any]
    grid: list[GridAxis]
    random: list[RandomAxis]
    samples: int
    seed: int
    metrics: list[str]
    objective: str
    transient: float
    description: str = ""
    base_dir: Path = field(default_factory=Path.cwd)

    @property
    def axes(self) -> list[GridAxis | RandomAxis]:
        """Grid axes then random axes, in file order."""
        return [*self.grid, *self.random]

    @property
    def axis_paths(self) -> list[str]:
        return [axis.path for axis in self.axes]

    @property
    def count(self) -> int:
        """Points of the sweep, duplicates included: the grid's size times the samples."""
        return math.prod(len(axis.values) for axis in self.grid) * \
            (self.samples if self.random else 1)

    @functools.cached_property
    def _base_data(self) -> dict[str, Any]:
        data = self.base.to_dict()
        for path, value in self.fixed.items():
            set_path(data, path, copy.deepcopy(value))
        return data

    @functools.cached_property
    def _draws(self) -> list[list[Any]]:
        rng = np.random.default_rng(self.seed)
        return [axis.draw(rng, self.samples) for axis in self.random]

    def params(self, index: int) -> dict[str, Any]:
        """The axis values of point ``index`` (last grid axis fastest, then the draws)."""
        if not 0 <= index < self.count:
            raise IndexError(f"point {index} of a sweep of {self.count} points")
        per_grid = self.samples if self.random else 1
        grid_index, sample = divmod(index, per_grid)
        values = []
        for axis in reversed(self.grid):
            grid_index, i = divmod(grid_index, len(axis.values))
            values.append(axis.values[i])
        values.reverse()
        values += [draws[sample] for draws in self._draws]
        return {axis.path: copy.deepcopy(x) for axis, x in zip(self.axes, values, strict=True)}

    def point(self, index: int) -> SweepPoint:
        """Point ``index``, checked (``SweepFileError`` naming the point and the key)."""
        params = self.params(index)
        scenario = point_scenario(self, self._base_data, params, index)
        return SweepPoint(index, point_key(scenario, self.transient), params, scenario)

    @functools.cached_property
    def _points(self) -> tuple[list[SweepPoint], int]:
        points, keys, duplicates = [], set(), 0
        for index in range(self.count):
            point = self.point(index)
            if point.key in keys:
                duplicates += 1
                continue
            keys.add(point.key)
            points.append(point)
        return points, duplicates

    @property
    def points(self) -> list[SweepPoint]:
        """Every point, checked, without duplicates (made on first use)."""
        return self._points[0]

    @property
    def duplicates(self) -> int:
        """Points left out of :attr:`points` because an earlier one is the same run."""
        return self._points[1]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able description (written to the output folder as ``sweep.json``)."""
        return {
            "name": self.name,
            "description": self.description,
            "source": self.source,
            "base": self.base.to_dict(),
            "set": copy.deepcopy(self.fixed),
            "grid": [axis.to_dict() for axis in self.grid],
            "random": [axis.to_dict() for axis in self.random],
            "samples": self.samples,
            "seed": self.seed,
            "metrics": list(self.metrics),
            "objective": self.objective,
            "transient": self.transient,
            "points": [{"point": p.index, "key": p.key, "params": p.params}
                       for p in self.points],
        }


def point_key(scenario: Mapping[str, Any], transient: float) -> str:
    """Stable 16-hex-digit key of a point: a hash of its scenario data (without
    name and description) and the transient its metrics use."""
    data = {k: x for k, x in scenario.items() if k not in COSMETIC_FIELDS}
    text = json.dumps({"scenario": data, "transient": float(transient)}, sort_keys=True,
                      separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def _label(params: Mapping[str, Any]) -> str:
    return ", ".join(f"{p} = {_short(x)}" for p, x in params.items()) or "the base"


def point_scenario(spec: SweepSpec, base_data, params, index: int) -> dict[str, Any]:
    """The checked scenario data of one point."""
    data = copy.deepcopy(base_data)
    for path, value in params.items():
        try:
            set_path(data, path, copy.deepcopy(value))
        except PathError as exc:
            section = "sweep.grid" if path in {a.path for a in spec.grid} else "sweep.random"
            raise SweepFileError(f"{spec.source}: [{section}]: {exc}") from None
    try:
        scenario = scenario_from_dict(
            data, source=f"{spec.source} (sweep point {index}: {_label(params)})",
            base_dir=spec.base_dir, default_name=data.get("name", "scenario"))
    except ScenarioError as exc:
        raise SweepFileError(str(exc)) from None
    if spec.transient >= scenario.duration:
        raise SweepFileError(
            f"{spec.source}: sweep.transient: {spec.transient} s is not shorter than the "
            f"duration {scenario.duration} s of sweep point {index} ({_label(params)}): errors "
            "are measured after the transient")
    return scenario.to_dict()


# -- reading ------------------------------------------------------------------------


def load_sweep(path: str | os.PathLike) -> SweepSpec:
    """Read and check a sweep TOML file (relative paths in it: against its folder)."""
    path = Path(path)
    text = read_toml_text(path, "sweep", SweepFileError)
    return loads_sweep(text, source=str(path), base_dir=path.parent, default_name=path.stem)


def loads_sweep(text: str, *, source: str = "<string>",
                base_dir: str | os.PathLike | None = None,
                default_name: str = "sweep") -> SweepSpec:
    """Parse and check sweep TOML text (``source`` names it in messages)."""
    data = parse_toml(text, source, SweepFileError)
    return sweep_from_dict(data, source=source, base_dir=base_dir, default_name=default_name)


def sweep_from_dict(data: Mapping[str, Any], *, source: str = "sweep",
                    base_dir: str | os.PathLike | None = None,
                    default_name: str = "sweep") -> SweepSpec:
    """Check plain sweep data (as read from TOML: ``{"sweep": {...}, "scenario": {...}}``)."""
    folder = Path(base_dir) if base_dir is not None else Path.cwd()
    top = Where(source, "", folder, SweepFileError)
    data = v.table(data, top, ("sweep", "scenario"))
    if "sweep" not in data:
        raise top.error("has no [sweep] table (a sweep file needs [sweep] with a base scenario "
                        "and [sweep.grid] and/or [sweep.random] axes)")
    where = top.at("sweep")
    sweep = v.table(data["sweep"], where, SWEEP_KEYS)
    base = _base(sweep, data.get("scenario"), where, top)
    name = v.string(sweep.get("name", default_name), where.at("name"))
    description = v.string(sweep.get("description", ""), where.at("description"),
                           nonempty=False)
    transient = float(v.number(sweep.get("transient", DEFAULT_TRANSIENT), where.at("transient"),
                               nonnegative=True, unit=" [s]"))
    seed = v.integer(sweep.get("seed", 0), where.at("seed"), 0, 2**63 - 1)
    metrics = _metrics(sweep.get("metrics", list(METRICS)), where.at("metrics"))
    objective = _objective(sweep.get("objective", "max_abs_error"), metrics,
                           where.at("objective"))
    fixed = _fixed(sweep.get("set", {}), where.at("set"))
    grid = _grid(sweep.get("grid", {}), where.at("grid"))
    random, samples = _random(sweep.get("random", {}), where.at("random"))
    _check_overlaps(fixed, grid, random, top)
    spec = SweepSpec(name=name, source=source, base=base, fixed=fixed, grid=grid,
                     random=random, samples=samples, seed=seed, metrics=metrics,
                     objective=objective, transient=transient, description=description,
                     base_dir=folder)
    if spec.count > MAX_POINTS:
        sizes = " x ".join([*(str(len(a.values)) for a in grid),
                            *([f"{samples} samples"] if random else [])])
        raise where.error(f"has {spec.count:.3g} points ({sizes}); the limit is "
                          f"{MAX_POINTS:.0e}: use fewer values or samples")
    _check_axes(spec)
    return spec


def _base(sweep: dict[str, Any], inline, where: Where, top: Where) -> Scenario:
    if inline is not None and "base" in sweep:
        raise where.at("base").error("and a [scenario] table are both given: keep one")
    if inline is not None:
        table = v.table(inline, top.at("scenario"))
        try:
            return scenario_from_dict(table, source=f"{top.source} [scenario]",
                                      base_dir=top.base_dir, default_name="scenario")
        except ScenarioError as exc:
            raise SweepFileError(str(exc)) from None
    here = where.at("base")
    base = v.require(sweep, "base", where, "give a built-in scenario name "
                     f"({', '.join(BUILTIN_SCENARIOS)}), a scenario TOML path, or an inline "
                     "[scenario] table")
    base = v.string(base, here)
    if base in BUILTIN_SCENARIOS:
        return get_scenario(base)
    path = Path(base).expanduser()
    if not path.is_absolute():
        path = top.folder() / path
    if path.is_file():
        try:
            return load_scenario(path)
        except ScenarioError as exc:
            raise here.error(str(exc)) from None
    close = v.suggest(base, BUILTIN_SCENARIOS)
    hint = f" (did you mean {close!r}?)" if close else ""
    raise here.error(f"is {base!r}{hint}: neither a built-in scenario "
                     f"({', '.join(BUILTIN_SCENARIOS)}) nor a scenario file (looked for {path})")


def _metrics(value, where: Where) -> list[str]:
    if not isinstance(value, list) or not value:
        raise where.error(f"must be a non-empty array of metric names ({', '.join(METRICS)}), "
                          f"got {v.describe_value(value)}")
    chosen = [v.choice(item, where.at(i), METRICS) for i, item in enumerate(value)]
    return [m for m in METRICS if m in chosen]


def _objective(value, metrics: list[str], where: Where) -> str:
    value = v.choice(value, where, OBJECTIVES)
    if value not in metrics:
        raise where.error(f"is {value!r}, which is not among sweep.metrics: add it there")
    return value


def _path(path: str, section: Where, own_keys: tuple[str, ...] = ()) -> str:
    """A valid dotted path; ``own_keys``: the section's own keys, for a did-you-mean."""
    close = v.suggest(path, own_keys) if own_keys else None
    if close and path.split(".")[0] not in FIELDS:
        raise section.at(path).error(f"unknown key (did you mean '{section.at(close).path}'?)")
    try:
        split_path(path)
        check_root(path)
    except PathError as exc:
        raise section.error(str(exc)) from None
    return path


def _axis_where(section: Where, path: str) -> Where:
    return Where(section.source, f'{section.path}."{path}"', section.base_dir, section.kind)


def _fixed(value, where: Where) -> dict[str, Any]:
    table = v.table(value, where)
    return {_path(path, where): item for path, item in _flatten(table, leaf=_value_leaf)}


def _grid(value, where: Where) -> list[GridAxis]:
    table = v.table(value, where)
    axes = []
    for path, item in _flatten(table, leaf=_grid_leaf):
        _path(path, where)
        values, log = _grid_values(item, _axis_where(where, path))
        axes.append(GridAxis(path, tuple(values), log))
    return axes


def _grid_values(item, where: Where) -> tuple[list[Any], bool]:
    if isinstance(item, list):
        if not item:
            raise where.error("is an empty array: give at least one value")
        if len(item) > MAX_AXIS_VALUES:
            raise where.error(f"has {len(item)} values; the limit is {MAX_AXIS_VALUES:.0e} "
                              "per axis")
        return list(item), False
    if not isinstance(item, Mapping):
        raise where.error("must be an array of values or a range table { start, stop, num "
                          "[, scale] } / { start, stop, step }, got "
                          f"{v.describe_value(item)} (fixed values go in [sweep.set])")
    v.table(item, where, RANGE_KEYS)
    scale = item.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise where.at("scale").error(f"is {scale!r}: choose 'linear' or 'log'")
    log = scale == "log"
    if "values" in item:
        others = sorted(set(item) - {"values", "scale"})
        if others:
            raise where.error(f"gives values and {', '.join(others)}: give values, or start, "
                              "stop and num or step")
        if not isinstance(item["values"], list):
            raise where.at("values").error(f"must be an array, got "
                                           f"{v.describe_value(item['values'])}")
        values, _ = _grid_values(item["values"], where.at("values"))
        return values, log
    for name in ("start", "stop"):
        v.require(item, name, where, "a range needs start, stop and num or step")
    start = v.number(item["start"], where.at("start"), limit=math.inf)
    stop = v.number(item["stop"], where.at("stop"), limit=math.inf)
    if ("num" in item) == ("step" in item):
        raise where.error("needs exactly one of num (how many values) and step")
    if "num" in item:
        num = v.integer(item["num"], where.at("num"), 1, MAX_AXIS_VALUES)
        if log:
            if start == 0 or stop == 0 or (start > 0) != (stop > 0):
                raise where.error(f"has scale = 'log' from {start!r} to {stop!r}: start and "
                                  "stop must be non-zero and of the same sign")
            values = np.geomspace(start, stop, num)
        else:
            values = np.linspace(start, stop, num)
        return [float(x) for x in values], log
    step = v.number(item["step"], where.at("step"), limit=math.inf)
    if log:
        raise where.at("scale").error("'log' needs num, not step")
    if step == 0 or (stop - start) * step < 0:
        raise where.at("step").error(f"= {step!r} never gets from {start!r} to {stop!r}")
    count = math.floor((stop - start) / step + 1e-9) + 1
    if count > MAX_AXIS_VALUES:
        raise where.error(f"has {count:.3g} values; the limit is {MAX_AXIS_VALUES:.0e} per "
                          "axis: use a larger step")
    integers = all(isinstance(x, int) for x in (start, stop, step))
    return [start + k * step if integers else float(start + k * step)
            for k in range(count)], False


def _random(value, where: Where) -> tuple[list[RandomAxis], int]:
    table = v.table(value, where)
    samples = table.pop("samples", None)
    axes = []
    for path, item in _flatten(table, leaf=_random_leaf):
        _path(path, where, ("samples",))
        axes.append(_distribution(path, item, _axis_where(where, path)))
    if axes and samples is None:
        raise where.at("samples").error("is missing: how many random points to draw")
    if samples is not None and not axes:
        raise where.error("has samples but no parameter to draw")
    return axes, (v.integer(samples, where.at("samples"), 1, MAX_POINTS) if axes else 1)


def _distribution(path: str, item, where: Where) -> RandomAxis:
    if not isinstance(item, Mapping):
        raise where.error(f"must be a table {{ distribution = ..., ... }}, got "
                          f"{v.describe_value(item)} (fixed values go in [sweep.set])")
    kind = v.choice(v.require(item, "distribution", where,
                              f"choose one of {', '.join(DISTRIBUTIONS)}"),
                    where.at("distribution"), DISTRIBUTIONS)
    names = DISTRIBUTIONS[kind]
    v.table(item, where, ("distribution", *names))
    for name in names:
        v.require(item, name, where, f"{kind} needs {' and '.join(names)}")
    if kind == "choice":
        values = item["values"]
        if not isinstance(values, list) or not values:
            raise where.at("values").error(f"must be a non-empty array, got "
                                           f"{v.describe_value(values)}")
        return RandomAxis(path, kind, {"values": list(values)})
    p = {name: v.number(item[name], where.at(name), limit=math.inf) for name in names}
    if kind == "normal" and p["std"] <= 0:
        raise where.at("std").error(f"must be > 0, got {p['std']!r}")
    if kind in ("uniform", "log-uniform") and not p["low"] < p["high"]:
        raise where.error(f"needs low < high, got low = {p['low']!r}, high = {p['high']!r}")
    if kind == "log-uniform" and (p["low"] == 0 or p["high"] == 0
                                  or (p["low"] > 0) != (p["high"] > 0)):
        raise where.error("is log-uniform: low and high must be non-zero and of the same sign")
    return RandomAxis(path, kind, p)


def _check_overlaps(fixed, grid, random, top: Where) -> None:
    seen: dict[str, str] = {}
    for section, axes in (("sweep.grid", grid), ("sweep.random", random)):
        for axis in axes:
            here = top.at(axis.path)
            if axis.path in fixed:
                raise here.error(f"is both in [sweep.set] and [{section}]")
            for other, where in seen.items():
                a, b = split_path(axis.path), split_path(other)
                n = min(len(a), len(b))
                if [str(x) for x in a[:n]] == [str(x) for x in b[:n]]:
                    same = "is also" if len(a) == len(b) else "overlaps"
                    raise here.error(f"in [{section}] {same} the axis '{other}' of [{where}]: "
                                     "each setting can vary along one axis only")
            seen[axis.path] = section


def _check_axes(spec: SweepSpec) -> None:
    """Check the fixed changes, every value of each axis on its own (the ends of a
    long axis) and the first point, before any run."""
    try:
        base = spec._base_data
    except PathError as exc:
        raise SweepFileError(f"{spec.source}: [sweep.set]: {exc}") from None
    spec.point(0)
    per_grid = spec.samples if spec.random else 1
    stride = per_grid
    strides = []
    for axis in reversed(spec.grid):
        strides.append(stride)
        stride *= len(axis.values)
    strides.reverse()
    first = spec.params(0)
    for axis, step in zip(spec.grid, strides, strict=True):
        count = len(axis.values)
        picks = range(count) if count <= CHECKED_VALUES else (0, count - 1)
        for i in picks:
            point_scenario(spec, base, {**first, axis.path: axis.values[i]}, i * step)
    for j, axis in enumerate(spec.random):
        draws = spec._draws[j]
        picks = range(len(draws)) if len(draws) <= CHECKED_VALUES else (0, len(draws) - 1)
        for i in picks:
            point_scenario(spec, base, {**first, axis.path: draws[i]}, i)


def _value_leaf(value) -> bool:
    """[sweep.set]: anything but a non-empty table is a value."""
    return not isinstance(value, Mapping) or not value


def _grid_leaf(value) -> bool:
    """[sweep.grid]: values, or a range table (one with a range key)."""
    return _value_leaf(value) or any(k in value for k in RANGE_KEYS)


def _random_leaf(value) -> bool:
    """[sweep.random]: a distribution table (or a mistake to report)."""
    return (_value_leaf(value) or "distribution" in value
            or not all(isinstance(x, Mapping) for x in value.values()))


def _flatten(table: Mapping[str, Any], *, leaf, prefix: str = ""):
    """(dotted path, value) pairs of a TOML table, descending into sub-tables
    that are not leaves (so ``[sweep.grid.gains]`` reads like ``"gains.X"``)."""
    for key, value in table.items():
        path = f"{prefix}{key}"
        if leaf(value):
            yield path, value
        else:
            yield from _flatten(value, leaf=leaf, prefix=path + ".")


def _short(value: Any, limit: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."

