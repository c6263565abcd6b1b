"""What a component of the control cycle is made of, declared once (layer 0).

A component (the RFPT deformation, a tuning law, the error metric, ...)
declares its *settings* (the model part, like Pinocchio's ``Model``: chosen
before a run, frozen once the object is built) apart from its *state* (the
data part, like Pinocchio's ``Data``: what the cycle writes, set back by
``reset``). A :class:`Component` made of :class:`Setting` and
:class:`StateField` entries gives everything else that used to be written
by hand in several places:

- the record dtypes the compiled laws read by name (:attr:`Component.settings_dtype`,
  :attr:`Component.state_dtype`; a record is a NumPy structured array of
  shape (1,), see :func:`adaptive_rfpt.kernels.record`);
- the defaults (:attr:`Component.defaults`: the one place a default is written);
- the checks of a value with the problem named in the scenario files' words
  (:meth:`Setting.problem`), and of a whole table of settings with the key and
  a did-you-mean (:meth:`Component.check`), raising :class:`SettingError`;
- the rows of the generated table of every setting (:meth:`Component.rows`,
  docs/settings.md).

A setting's value in Python is what a user writes (a number, a bool, one of
its ``choices`` as a string, None where ``off`` allows it); its value in the
record is a number of the setting's dtype (the index of a choice, ``off`` for
None).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from .errors import InputError
from .value_words import describe_value, suggest

#: Dtypes a setting may have.
_KINDS = {np.float64: "number", np.int64: "whole number", np.bool_: "true or false"}


class SettingError(InputError):
    """A setting has a wrong value or an unknown name; the message names the key."""


@dataclass(frozen=True)
class Setting:
    """One setting: ``name``, record ``dtype`` (``np.float64``, ``np.int64``,
    ``np.bool_``), ``default`` (its Python value), ``unit`` (as printed, e.g.
    ``"1/s"``; empty: dimensionless), ``doc`` (one line).

    Allowed values: a number within ``low``/``high`` (``strict``: the bounds
    themselves excluded; ``strict_high``, if given, says it for ``high`` alone),
    ``nonzero``; ``choices`` (strings or booleans, e.g. ``(True, False, "auto")``;
    stored as their index); ``off``: None is
    allowed and stored as this number. ``array``: a gain that may also be a
    vector or a matrix (kept in an array of its owner, not in the settings
    record; the bounds apply to a scalar, the owner checks an array's shape and
    definiteness). ``infinite``: ``inf`` is allowed too
    (within the bounds). ``required``: there is no default (``default`` None):
    the value must be given.
    """

    name: str
    dtype: type
    default: Any
    doc: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    strict: bool = False
    nonzero: bool = False
    choices: tuple[str | bool, ...] | None = None
    off: float | None = None
    array: bool = False
    infinite: bool = False
    required: bool = False
    strict_high: bool | None = None

    def problem(self, value: Any) -> str | None:
        """What is wrong with ``value`` (``"must be > 0, got -1"``), None if nothing."""
        if value is None:
            return None if self.off is not None else f"must be a {self.kind}, got None"
        if self.choices is not None:
            if self._choice_index(value) is None:
                words = [c for c in self.choices if isinstance(c, str)]
                close = suggest(value, words) if isinstance(value, str) else None
                hint = f" (did you mean {close!r}?)" if close else ""
                shown = repr(value) if isinstance(value, str) else describe_value(value)
                return f"is {shown}{hint}: choose one of {self.allowed()}"
            return None
        if self.array and isinstance(value, (list, tuple, np.ndarray)):
            return None
        if self.dtype is np.bool_:
            return None if isinstance(value, (bool, np.bool_)) else \
                f"must be true or false, got {describe_value(value)}"
        whole = self.dtype is np.int64
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer,
                                                              np.floating)):
            return f"must be a {self.kind}{self._unit()}, got {describe_value(value)}"
        if whole and int(value) != value:
            return f"must be a whole number, got {value!r}"
        if math.isnan(float(value)) or not (self.infinite or math.isfinite(float(value))):
            return f"must be finite, got {value!r}"
        x = float(value)
        if self.low is not None and (x <= self.low if self.strict else x < self.low):
            return f"must be {'>' if self.strict else '>='} {self._bound(self.low)}" \
                   f"{self._unit()}, got {value!r}"
        if self.high is not None and (x >= self.high if self._below else x > self.high):
            return f"must be {'<' if self._below else '<='} {self._bound(self.high)}" \
                   f"{self._unit()}, got {value!r}"
        if self.nonzero and x == 0.0:
            return f"must not be 0{self._unit()}"
        return None

    def _choice_index(self, value: Any) -> int | None:
        """The index of ``value`` among the choices (a bool matches a bool only: 1 is
        not true), None if it is none of them."""
        for i, choice in enumerate(self.choices or ()):
            if isinstance(value, (bool, np.bool_)) == isinstance(choice, bool) \
                    and isinstance(value, (str, bool, np.bool_)) and value == choice:
                return i
        return None

    @property
    def kind(self) -> str:
        """What the value is, in words (``number``, ``whole number``, ...)."""
        return "choice" if self.choices is not None else _KINDS[self.dtype]

    @property
    def _below(self) -> bool:
        """Whether ``high`` itself is excluded."""
        return self.strict if self.strict_high is None else self.strict_high

    def _unit(self) -> str:
        return f" [{self.unit}]" if self.unit else ""

    def _bound(self, x: float) -> str:
        """A bound as written: a whole number in full for a whole-number setting."""
        return str(int(x)) if self.dtype is np.int64 else f"{x:g}"

    def stored(self, value: Any) -> float | int | bool:
        """The record's number for a checked Python ``value``."""
        if value is None:
            return self.off  # type: ignore[return-value]
        if self.choices is not None:
            return self._choice_index(value)
        return self.dtype(value).item()

    def python(self, stored: Any) -> Any:
        """The Python value of the record's number ``stored`` (inverse of :meth:`stored`)."""
        if self.off is not None and stored == self.off:
            return None
        if self.choices is not None:
            return self.choices[int(stored)]
        return self.dtype(stored).item()

    def allowed(self) -> str:
        """The allowed values in words (the generated table's column)."""
        if self.choices is not None:
            if all(isinstance(c, str) for c in self.choices):
                return ", ".join(self.choices)
            return ", ".join(shown_value(c) for c in self.choices)  # "auto" beside true
        parts = []
        if self.low is not None:
            parts.append(f"{'>' if self.strict else '>='} {self._bound(self.low)}")
        if self.high is not None:
            parts.append(f"{'<' if self._below else '<='} {self._bound(self.high)}")
        if self.nonzero:
            parts.append("≠ 0")
        text = " and ".join(parts) or ("any" if self.dtype is not np.bool_ else "true, false")
        if self.dtype is np.int64 and self.choices is None:
            text = f"whole, {text}"
        if self.off is not None:
            text += "; none: off"
        if self.infinite:
            text += "; inf allowed"
        if self.array:
            text += " (a scalar; or per entry, or a matrix)"
        return text


@dataclass(frozen=True)
class StateField:
    """One field of a component's state: ``name``, ``dtype``, ``doc``, ``shape``
    (``()`` for a scalar) and the value ``reset`` sets it to (0 by default)."""

    name: str
    dtype: Any
    doc: str
    shape: tuple[int, ...] = ()
    reset: float = 0.0


@dataclass(frozen=True)
class Component:
    """A component's declaration: ``name`` (as in the table of settings), ``settings``,
    ``state``, ``doc`` (one line), ``section`` (the docs/method.md section of its law)
    and ``error`` (the :class:`~adaptive_rfpt.errors.InputError` subclass its checks
    raise, default :class:`SettingError`)."""

    name: str
    settings: tuple[Setting, ...]
    state: tuple[StateField, ...] = ()
    doc: str = ""
    section: str = ""
    error: type = SettingError
    _by_name: Mapping[str, Setting] = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        by_name = {s.name: s for s in self.settings}
        if len(by_name) != len(self.settings):
            raise ValueError(f"component {self.name!r} declares a setting twice")
        object.__setattr__(self, "_by_name", MappingProxyType(by_name))
        for s in self.settings:
            if s.required:
                if s.default is not None:
                    raise ValueError(f"{self.name}.{s.name}: a required setting has no default")
                continue
            if s.problem(s.default) is not None:
                raise ValueError(f"{self.name}.{s.name}: the default {s.default!r} "
                                 f"{s.problem(s.default)}")

    # -- what the declaration gives -----------------------------------------------------
    @property
    def keys(self) -> tuple[str, ...]:
        """The settings' names, in declaration order."""
        return tuple(self._by_name)

    def __getitem__(self, name: str) -> Setting:
        return self._by_name[name]

    @property
    def defaults(self) -> Mapping[str, Any]:
        """Every setting's default (Python values; not the required ones), read-only."""
        return MappingProxyType({s.name: s.default for s in self.settings if not s.required})

    @property
    def required(self) -> tuple[str, ...]:
        """The settings that have no default, in declaration order."""
        return tuple(s.name for s in self.settings if s.required)

    def default(self, name: str) -> Any:
        """The default of the setting ``name``."""
        return self._by_name[name].default

    @property
    def settings_dtype(self) -> np.dtype:
        """The record dtype of the settings (one field per setting, by name)."""
        return np.dtype([(s.name, s.dtype) for s in self.settings if not s.array])

    @property
    def state_dtype(self) -> np.dtype:
        """The record dtype of the state (one field per :class:`StateField`)."""
        return np.dtype([(f.name, f.dtype, f.shape) if f.shape else (f.name, f.dtype)
                         for f in self.state])

    # -- checks -------------------------------------------------------------------------
    def unknown(self, key: str, keys: Sequence[str] | None = None) -> str:
        """The problem of an unknown key (with a did-you-mean among ``keys``, default
        :attr:`keys`)."""
        keys = list(self.keys if keys is None else keys)
        close = suggest(key, keys)
        if close is not None:
            return f"unknown setting {key!r} (did you mean {close!r}?)"
        return f"unknown setting {key!r}; the settings are {', '.join(keys)}"

    def check(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """``values`` (some of the settings) checked: the defaults with them applied.
        Raises :attr:`error` ``"<component>.<key>: <problem>"``."""
        out = dict(self.defaults)
        for key, value in values.items():
            if key not in self._by_name:
                raise self.error(f"{self.name}: {self.unknown(key)}")
            problem = self._by_name[key].problem(value)
            if problem is not None:
                raise self.error(f"{self.name}.{key}: {problem}")
            out[key] = value
        missing = [key for key in self.required if key not in out]
        if missing:
            raise self.error(f"{self.name}: {' and '.join(missing)} must be given "
                             f"({'; '.join(self[k].doc for k in missing)})")
        return out

    # -- records ------------------------------------------------------------------------
    def settings_record(self, values: Mapping[str, Any] | None = None) -> np.ndarray:
        """A record (1,) of :attr:`settings_dtype` holding :meth:`check` of ``values``."""
        checked = self.check(values or {})
        rec = np.zeros(1, dtype=self.settings_dtype)
        for name in rec.dtype.names:
            rec[0][name] = self._by_name[name].stored(checked[name])
        return rec

    def values(self, rec: np.ndarray) -> dict[str, Any]:
        """The Python values of a settings record (inverse of :meth:`settings_record`)."""
        return {name: self._by_name[name].python(rec[0][name]) for name in rec.dtype.names}

    def reset(self, state: np.ndarray) -> None:
        """Set a state record (1,) of :attr:`state_dtype` to its reset values."""
        s = state[0]
        for f in self.state:
            s[f.name] = f.reset

    def state_record(self) -> np.ndarray:
        """A new state record (1,) at its reset values."""
        rec = np.zeros(1, dtype=self.state_dtype)
        self.reset(rec)
        return rec

    # -- documentation ------------------------------------------------------------------
    def rows(self) -> list[tuple[str, str, str, str, str]]:
        """One row per setting: key, default, unit, allowed values, doc."""
        return [(s.name, "required" if s.required else shown_value(s.default), s.unit or "–",
                 s.allowed(), s.doc) for s in self.settings]


def shown_value(value: Any) -> str:
    """How a setting's value reads in the table and in comments."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):
        return f"{value:g}".replace("e+0", "e").replace("e-0", "e-").replace("e+", "e")
    return str(value)


def settings_table(components: Iterable[Component]) -> str:
    """The Markdown table of every setting of ``components``, one section each."""
    lines: list[str] = []
    seen: set[str] = set()
    for c in components:
        if c.name in seen:
            raise ValueError(f"two components are named {c.name!r}")
        seen.add(c.name)
        title = f"## {c.name}" + (f" (docs/method.md {c.section})" if c.section else "")
        lines += [title, "", c.doc, "", "| key | default | unit | allowed | meaning |",
                  "|---|---|---|---|---|"]
        lines += ["| " + " | ".join(x.replace("|", "\\|") for x in row) + " |"
                  for row in c.rows()]
        lines.append("")
    return "\n".join(lines)


__all__ = ["Component", "Setting", "SettingError", "StateField", "settings_table",
           "shown_value"]
