"""Sweep files: a base scenario plus axes, read from TOML and validated.

A sweep file::

    [sweep]
    base = "paper-nominal-rfpt"   # built-in name, or a scenario TOML path (relative to
                                  # this file); or leave it out and give a [scenario] table
    name = "gains-vs-mass"        # default: the file's name without .toml
    metrics = ["max_abs_error", "rms_error", "parameter_error_final", "min_eig_H_hat",
               "diverged", "simulated_time", "wall_time"]        # default: all of these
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
    name = "..."                  # scenario file, see adaptive_rfpt.scenario_files)

Keys of ``set``, ``grid`` and ``random`` are dotted paths into the scenario's
data (:mod:`adaptive_rfpt.sweeps.paths`); quote them (``"gains.Lambda"``), or
write them as TOML tables (``[sweep.grid.gains]`` then ``Lambda = [...]``).
There are ``len(grid) * samples`` points (grid only: ``len(grid)``; neither:
the base alone); the same random draws are combined with every grid point.

Every point's scenario is validated with
:func:`~adaptive_rfpt.scenario_files.scenario_from_dict` when the file is
read, so a bad value stops the sweep before any run, with a message that names
the file, the point and the key. Each point is keyed by a hash of its scenario
(without name and description) and the transient: that key is what a resumed
sweep recognises.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import itertools
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..scenario_files import (
    ScenarioFileError,
    TomlReader,
    describe_value,
    load_scenario,
    parse_toml,
    read_toml_text,
    scenario_from_dict,
)
from ..scenarios import BUILTIN_SCENARIOS, Scenario, get_scenario
from .paths import COSMETIC_FIELDS, FIELDS, PathError, check_root, set_path, split_path
from .worker import METRICS, OBJECTIVES

__all__ = [
    "DISTRIBUTIONS",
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


class SweepFileError(ScenarioFileError):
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
    """A validated sweep: the base scenario, the axes and every point."""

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
    points: list[SweepPoint]
    description: str = ""
    duplicates: int = 0
    base_dir: Path = field(default_factory=Path.cwd)

    @property
    def axes(self) -> list[GridAxis | RandomAxis]:
        """Grid axes then random axes, in file order."""
        return [*self.grid, *self.random]

    @property
    def axis_paths(self) -> list[str]:
        return [axis.path for axis in self.axes]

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
    data = {k: v for k, v in scenario.items() if k not in COSMETIC_FIELDS}
    text = json.dumps({"scenario": data, "transient": float(transient)}, sort_keys=True,
                      separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


# -- reading ------------------------------------------------------------------------


def load_sweep(path: str | os.PathLike) -> SweepSpec:
    """Read and validate a sweep TOML file (relative paths in it: against its folder)."""
    path = Path(path)
    text = read_toml_text(path, "sweep", SweepFileError)
    return loads_sweep(text, source=str(path), base_dir=path.parent, default_name=path.stem)


def loads_sweep(
    text: str,
    *,
    source: str = "<string>",
    base_dir: str | os.PathLike | None = None,
    default_name: str = "sweep",
) -> SweepSpec:
    """Parse and validate sweep TOML text (``source`` names it in messages)."""
    data = parse_toml(text, source, SweepFileError)
    return sweep_from_dict(data, source=source, base_dir=base_dir, default_name=default_name)


def sweep_from_dict(
    data: Mapping[str, Any],
    *,
    source: str = "sweep",
    base_dir: str | os.PathLike | None = None,
    default_name: str = "sweep",
) -> SweepSpec:
    """Validate plain sweep data (as read from TOML: ``{"sweep": {...}, "scenario": {...}}``)."""
    reader = _Reader(source, Path(base_dir) if base_dir is not None else Path.cwd())
    return reader.sweep(data, default_name)


class _Reader(TomlReader):
    error = SweepFileError

    def number(self, value, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"must be a number, got {describe_value(value)}")
        if not math.isfinite(value):
            raise self.fail(key, f"must be finite, got {value!r}")
        return value

    # -- the file --
    def sweep(self, data, default_name: str) -> SweepSpec:
        data = self.table(data, "")
        self.unknown_keys(data, ("sweep", "scenario"), "")
        if "sweep" not in data:
            raise self.fail("", "has no [sweep] table (a sweep file needs [sweep] with a "
                                "base scenario and [sweep.grid] and/or [sweep.random] axes)")
        sweep = self.table(data["sweep"], "sweep")
        self.unknown_keys(sweep, SWEEP_KEYS, "sweep.")
        base = self.base(sweep, data.get("scenario"))

        name = sweep.get("name", default_name)
        if not isinstance(name, str) or not name.strip():
            raise self.fail("sweep.name", f"must be a non-empty string, got {describe_value(name)}")
        description = sweep.get("description", "")
        if not isinstance(description, str):
            raise self.fail("sweep.description",
                            f"must be a string, got {describe_value(description)}")
        transient = float(self.number(sweep.get("transient", DEFAULT_TRANSIENT),
                                      "sweep.transient"))
        if transient < 0:
            raise self.fail("sweep.transient", f"must be >= 0 [s], got {transient!r}")
        seed = self.integer(sweep.get("seed", 0), "sweep.seed", 0)
        metrics = self.metrics(sweep.get("metrics", list(METRICS)))
        objective = self.objective(sweep.get("objective", "max_abs_error"), metrics)

        fixed = self.fixed(sweep.get("set", {}))
        grid = self.grid(sweep.get("grid", {}))
        random, samples = self.random(sweep.get("random", {}))
        self.check_overlaps(fixed, grid, random)
        points, duplicates = self.points(base, fixed, grid, random, samples, seed, transient)
        return SweepSpec(
            name=name, source=self.source, base=base, fixed=fixed, grid=grid, random=random,
            samples=samples, seed=seed, metrics=metrics, objective=objective,
            transient=transient, points=points, description=description,
            duplicates=duplicates, base_dir=self.base_dir,
        )

    def base(self, sweep: dict[str, Any], inline) -> Scenario:
        if inline is not None and "base" in sweep:
            raise self.fail("sweep.base", "and a [scenario] table are both given: keep one")
        if inline is not None:
            table = self.table(inline, "scenario")
            try:
                return scenario_from_dict(table, source=f"{self.source} [scenario]",
                                          base_dir=self.base_dir, default_name="scenario")
            except ScenarioFileError as exc:
                raise SweepFileError(str(exc)) from None
        if "base" not in sweep:
            raise self.fail("sweep.base", "is missing: give a built-in scenario name "
                                          f"({', '.join(BUILTIN_SCENARIOS)}), a scenario TOML "
                                          "path, or an inline [scenario] table")
        base = sweep["base"]
        if not isinstance(base, str) or not base.strip():
            raise self.fail("sweep.base", f"must be a scenario name or path, got "
                                          f"{describe_value(base)}")
        if base in BUILTIN_SCENARIOS:
            return get_scenario(base)
        path = Path(base).expanduser()
        if not path.is_absolute():
            path = self.base_dir / path
        if path.is_file():
            try:
                return load_scenario(path)
            except ScenarioFileError as exc:
                raise SweepFileError(f"{self.source}: 'sweep.base': {exc}") from None
        close = difflib.get_close_matches(base, list(BUILTIN_SCENARIOS), n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise self.fail("sweep.base", f"is {base!r}{hint}: neither a built-in scenario "
                                      f"({', '.join(BUILTIN_SCENARIOS)}) nor a scenario file "
                                      f"(looked for {path})")

    def metrics(self, value) -> list[str]:
        if not isinstance(value, list) or not value:
            raise self.fail("sweep.metrics", f"must be a non-empty array of metric names "
                                             f"({', '.join(METRICS)}), got {describe_value(value)}")
        chosen = []
        for i, item in enumerate(value):
            if not isinstance(item, str):
                raise self.fail(f"sweep.metrics[{i}]",
                                f"must be a string, got {describe_value(item)}")
            if item not in METRICS:
                close = difflib.get_close_matches(item, METRICS, n=1, cutoff=0.6)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise self.fail(f"sweep.metrics[{i}]", f"is {item!r}{hint}: the metrics are "
                                                       f"{', '.join(METRICS)}")
            if item not in chosen:
                chosen.append(item)
        return [m for m in METRICS if m in chosen]

    def objective(self, value, metrics: list[str]) -> str:
        if not isinstance(value, str) or value not in OBJECTIVES:
            close = (difflib.get_close_matches(value, OBJECTIVES, n=1, cutoff=0.6)
                     if isinstance(value, str) else [])
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise self.fail("sweep.objective", f"is {value!r}{hint}: choose one of "
                                               f"{', '.join(OBJECTIVES)}")
        if value not in metrics:
            raise self.fail("sweep.objective", f"is {value!r}, which is not among "
                                               "sweep.metrics: add it there")
        return value

    # -- sections --
    def path(self, path: str, section: str, keys: tuple[str, ...] = ()) -> str:
        """A valid dotted path; ``keys``: the section's own keys, for a did-you-mean."""
        close = difflib.get_close_matches(path, keys, n=1, cutoff=0.6)
        if close and path.split(".")[0] not in FIELDS:
            raise SweepFileError(f"{self.source}: unknown key '{section}.{path}' (did you mean "
                                 f"'{section}.{close[0]}'?)")
        try:
            split_path(path)
            check_root(path)
        except PathError as exc:
            raise SweepFileError(f"{self.source}: [{section}]: {exc}") from None
        return path

    def fixed(self, value) -> dict[str, Any]:
        table = self.table(value, "sweep.set")
        out: dict[str, Any] = {}
        for path, item in _flatten(table, leaf=_value_leaf):
            out[self.path(path, "sweep.set")] = item
        return out

    def grid(self, value) -> list[GridAxis]:
        table = self.table(value, "sweep.grid")
        axes = []
        for path, item in _flatten(table, leaf=_grid_leaf):
            key = f'sweep.grid."{path}"'
            self.path(path, "sweep.grid")
            values, log = self.grid_values(item, key)
            axes.append(GridAxis(path, tuple(values), log))
        return axes

    def grid_values(self, item, key: str) -> tuple[list[Any], bool]:
        if isinstance(item, list):
            if not item:
                raise self.fail(key, "is an empty array: give at least one value")
            return list(item), False
        if not isinstance(item, Mapping):
            raise self.fail(key, f"must be an array of values or a range table "
                                 f"{{ start, stop, num [, scale] }} / {{ start, stop, step }}, "
                                 f"got {describe_value(item)} (fixed values go in [sweep.set])")
        self.unknown_keys(item, RANGE_KEYS, key + ".")
        scale = item.get("scale", "linear")
        if scale not in ("linear", "log"):
            raise self.fail(f"{key}.scale", f"is {scale!r}: choose 'linear' or 'log'")
        log = scale == "log"
        if "values" in item:
            others = sorted(set(item) - {"values", "scale"})
            if others:
                raise self.fail(key, f"gives values and {', '.join(others)}: give values, or "
                                     "start, stop and num or step")
            if not isinstance(item["values"], list):
                raise self.fail(f"{key}.values", f"must be an array, got "
                                                 f"{describe_value(item['values'])}")
            values, _ = self.grid_values(item["values"], f"{key}.values")
            return values, log
        for name in ("start", "stop"):
            if name not in item:
                raise self.fail(f"{key}.{name}", "is missing (a range needs start, stop and "
                                                 "num or step)")
        start = self.number(item["start"], f"{key}.start")
        stop = self.number(item["stop"], f"{key}.stop")
        if ("num" in item) == ("step" in item):
            raise self.fail(key, "needs exactly one of num (how many values) and step")
        if "num" in item:
            num = self.integer(item["num"], f"{key}.num", 1)
            if log:
                if start == 0 or stop == 0 or (start > 0) != (stop > 0):
                    raise self.fail(key, f"has scale = 'log' from {start!r} to {stop!r}: start "
                                         "and stop must be non-zero and of the same sign")
                values = np.geomspace(start, stop, num)
            else:
                values = np.linspace(start, stop, num)
            return [float(v) for v in values], log
        step = self.number(item["step"], f"{key}.step")
        if log:
            raise self.fail(f"{key}.scale", "'log' needs num, not step")
        if step == 0 or (stop - start) * step < 0:
            raise self.fail(f"{key}.step", f"= {step!r} never gets from {start!r} to {stop!r}")
        count = int(math.floor((stop - start) / step + 1e-9)) + 1
        if count > 100_000:
            raise self.fail(key, f"has {count} values; use fewer")
        integers = all(isinstance(x, int) for x in (start, stop, step))
        values = [start + k * step if integers else float(start + k * step)
                  for k in range(count)]
        return values, False

    def random(self, value) -> tuple[list[RandomAxis], int]:
        table = self.table(value, "sweep.random")
        samples = table.pop("samples", None)
        axes = []
        for path, item in _flatten(table, leaf=_random_leaf):
            key = f'sweep.random."{path}"'
            self.path(path, "sweep.random", ("samples",))
            axes.append(self.distribution(path, item, key))
        if axes and samples is None:
            raise self.fail("sweep.random.samples", "is missing: how many random points to draw")
        if samples is not None and not axes:
            raise self.fail("sweep.random", "has samples but no parameter to draw")
        return axes, (self.integer(samples, "sweep.random.samples", 1) if axes else 1)

    def distribution(self, path: str, item, key: str) -> RandomAxis:
        if not isinstance(item, Mapping):
            raise self.fail(key, f"must be a table {{ distribution = ..., ... }}, got "
                                 f"{describe_value(item)} (fixed values go in [sweep.set])")
        kind = item.get("distribution")
        if kind is None:
            raise self.fail(f"{key}.distribution", f"is missing: choose one of "
                                                   f"{', '.join(DISTRIBUTIONS)}")
        if kind not in DISTRIBUTIONS:
            close = (difflib.get_close_matches(kind, list(DISTRIBUTIONS), n=1, cutoff=0.6)
                     if isinstance(kind, str) else [])
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise self.fail(f"{key}.distribution", f"is {kind!r}{hint}: choose one of "
                                                   f"{', '.join(DISTRIBUTIONS)}")
        names = DISTRIBUTIONS[kind]
        self.unknown_keys(item, ("distribution", *names), key + ".")
        for name in names:
            if name not in item:
                raise self.fail(f"{key}.{name}", f"is missing ({kind} needs "
                                                 f"{' and '.join(names)})")
        if kind == "choice":
            values = item["values"]
            if not isinstance(values, list) or not values:
                raise self.fail(f"{key}.values", f"must be a non-empty array, got "
                                                 f"{describe_value(values)}")
            return RandomAxis(path, kind, {"values": list(values)})
        p = {name: self.number(item[name], f"{key}.{name}") for name in names}
        if kind == "normal" and p["std"] <= 0:
            raise self.fail(f"{key}.std", f"must be > 0, got {p['std']!r}")
        if kind in ("uniform", "log-uniform") and not p["low"] < p["high"]:
            raise self.fail(key, f"needs low < high, got low = {p['low']!r}, "
                                 f"high = {p['high']!r}")
        if kind == "log-uniform" and (p["low"] == 0 or p["high"] == 0
                                      or (p["low"] > 0) != (p["high"] > 0)):
            raise self.fail(key, "is log-uniform: low and high must be non-zero and of the "
                                 "same sign")
        return RandomAxis(path, kind, p)

    def check_overlaps(self, fixed, grid, random) -> None:
        seen: dict[str, str] = {}
        for section, axes in (("sweep.grid", grid), ("sweep.random", random)):
            for axis in axes:
                if axis.path in fixed:
                    raise self.fail(axis.path, f"is both in [sweep.set] and [{section}]")
                for other, where in seen.items():
                    a, b = split_path(axis.path), split_path(other)
                    n = min(len(a), len(b))
                    if [str(x) for x in a[:n]] == [str(x) for x in b[:n]]:
                        same = "is also" if len(a) == len(b) else "overlaps"
                        raise self.fail(axis.path, f"in [{section}] {same} the axis '{other}' "
                                                   f"of [{where}]: each setting can vary "
                                                   "along one axis only")
                seen[axis.path] = section

    def points(self, base, fixed, grid, random, samples, seed, transient):
        base_data = base.to_dict()
        try:
            for path, value in fixed.items():
                set_path(base_data, path, copy.deepcopy(value))
        except PathError as exc:
            raise SweepFileError(f"{self.source}: [sweep.set]: {exc}") from None
        rng = np.random.default_rng(seed)
        draws = [axis.draw(rng, samples) for axis in random]
        random_rows = [[d[i] for d in draws] for i in range(samples)] if random else [[]]
        grid_rows = list(itertools.product(*(axis.values for axis in grid)))
        points: list[SweepPoint] = []
        keys: set[str] = set()
        duplicates = 0
        axes = [*grid, *random]
        for grid_row in grid_rows:
            for random_row in random_rows:
                params = {axis.path: copy.deepcopy(v)
                          for axis, v in zip(axes, (*grid_row, *random_row), strict=True)}
                index = len(points)
                scenario = self.point_scenario(base_data, params, index, transient,
                                               {axis.path for axis in grid})
                key = point_key(scenario, transient)
                if key in keys:
                    duplicates += 1
                    continue
                keys.add(key)
                points.append(SweepPoint(index, key, params, scenario))
        return points, duplicates

    def point_scenario(self, base_data, params, index, transient, grid_paths) -> dict[str, Any]:
        data = copy.deepcopy(base_data)
        label = ", ".join(f"{p} = {_short(v)}" for p, v in params.items()) or "the base"
        for path, value in params.items():
            try:
                set_path(data, path, copy.deepcopy(value))
            except PathError as exc:
                section = "sweep.grid" if path in grid_paths else "sweep.random"
                raise SweepFileError(f"{self.source}: [{section}]: {exc}") from None
        try:
            scenario = scenario_from_dict(
                data, source=f"{self.source} (sweep point {index}: {label})",
                base_dir=self.base_dir, default_name=data.get("name", "scenario"),
            )
        except ScenarioFileError as exc:
            raise SweepFileError(str(exc)) from None
        if transient >= scenario.duration:
            raise SweepFileError(
                f"{self.source}: 'sweep.transient' = {transient} s is not shorter than the "
                f"duration {scenario.duration} s of sweep point {index} ({label}): errors are "
                "measured after the transient"
            )
        return scenario.to_dict()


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
