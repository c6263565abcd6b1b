"""Checks of plain scenario data, each naming where the value sits.

A :class:`Where` is a place in the data: the source (a file, ``command line``,
``scenario 'NAME'``) and the key path (``gains.K_D``, ``disturbances[0].Fc``).
Every check returns the value as given (an integer stays an integer, so a
scenario written back is identical) or raises :class:`ScenarioError` with the
message ``SOURCE: PATH: PROBLEM``, e.g. ``my.toml: gains.K_D: must be > 0, got -1``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..budget import RunBudget, RunBudgetError, check_run_budget
from ..errors import InputError

# The words of the checks' messages (also used as v.describe_value, v.suggest, ...).
from ..value_words import QUOTE_LIMIT, describe_value, quoted, suggest  # noqa: F401

#: Numbers of a scenario beyond this magnitude are refused: the control law's
#: products (Λ³ ξ, K_c h, a payload's inertia) would overflow or lose every digit.
MAX_MAGNITUDE = 1e12


class ScenarioError(InputError):
    """Invalid scenario data; the message names the source and the key path."""

    def __init__(self, message: str, *, source: str = "", path: str = ""):
        super().__init__(message)
        self.source = source
        self.path = path


#: The former name (files and data raise the same error).
ScenarioFileError = ScenarioError


@dataclass(frozen=True)
class Where:
    """A place in scenario data: ``source`` and the key ``path``; relative file
    names in it are taken against ``base_dir`` (default: the working directory)."""

    source: str = "scenario"
    path: str = ""
    base_dir: Path | None = field(default=None, compare=False)
    #: The error raised (a subclass of :class:`ScenarioError`, e.g. for sweep files).
    kind: type = field(default=None, compare=False)  # type: ignore[assignment]

    def at(self, key: str | int) -> Where:
        """The place of ``key`` (an index for a list entry) inside this one."""
        if isinstance(key, int):
            path = f"{self.path}[{key}]"
        else:
            path = f"{self.path}.{key}" if self.path else str(key)
        return Where(self.source, path, self.base_dir, self.kind)

    def folder(self) -> Path:
        return self.base_dir if self.base_dir is not None else Path.cwd()

    def error(self, problem: str) -> ScenarioError:
        """The error ``SOURCE: PATH: problem``."""
        parts = [p for p in (self.source, self.path) if p]
        kind = self.kind or ScenarioError
        return kind(": ".join([*parts, problem]), source=self.source, path=self.path)


def budget_at(where: Where, duration: float, dt: float, log_every: int,
              n_joints: int | None = None, n_parameters: int | None = None) -> RunBudget:
    """:func:`~adaptive_rfpt.budget.check_run_budget`, its error reported at the key
    it names (``duration`` or ``log_every`` inside ``where``)."""
    try:
        return check_run_budget(duration, dt, log_every, n_joints, n_parameters)
    except RunBudgetError as exc:
        raise where.at(exc.setting).error(str(exc)) from None


def unknown_key(where: Where, key: str, allowed: Iterable[str]) -> ScenarioError:
    """The error for ``key`` that is none of ``allowed`` (with a did-you-mean)."""
    allowed = list(allowed)
    here = where.at(key)
    close = suggest(key, allowed)
    if close is not None:
        return here.error(f"unknown key (did you mean '{where.at(close).path}'?)")
    owner = f" of {where.path}" if where.path else ""
    return here.error(f"unknown key; the keys{owner} are {', '.join(allowed)}")


def table(value: Any, where: Where, keys: Iterable[str] | None = None) -> dict[str, Any]:
    """A table (mapping) whose keys are among ``keys`` (None: any key)."""
    if not isinstance(value, Mapping):
        raise where.error(f"must be a table, got {describe_value(value)}")
    if keys is not None:
        allowed = list(keys)
        for key in value:
            if key not in allowed:
                raise unknown_key(where, str(key), allowed)
    return dict(value)


def require(data: Mapping[str, Any], key: str, where: Where, what: str) -> Any:
    """``data[key]``, or an error saying it is missing and ``what`` it is."""
    if key not in data:
        raise where.at(key).error(f"is missing: {what}")
    return data[key]


def string(value: Any, where: Where, *, nonempty: bool = True) -> str:
    if not isinstance(value, str):
        raise where.error(f"must be a string, got {describe_value(value)}")
    if nonempty and not value.strip():
        raise where.error("must not be empty")
    return value


def boolean(value: Any, where: Where) -> bool:
    if not isinstance(value, bool):
        raise where.error(f"must be true or false, got {describe_value(value)}")
    return value


def choice(value: Any, where: Where, choices: Iterable[str]) -> str:
    """One of ``choices`` (a did-you-mean otherwise)."""
    choices = list(choices)
    value = string(value, where, nonempty=False)
    if value not in choices:
        close = suggest(value, choices)
        hint = f" (did you mean {close!r}?)" if close else ""
        raise where.error(f"is {value!r}{hint}: choose one of {', '.join(choices)}")
    return value


def required_choice(data: Mapping[str, Any], key: str, where: Where,
                    choices: Iterable[str]) -> str:
    """``data[key]``, which must be present and one of ``choices`` (a table's kind)."""
    choices = list(choices)
    return choice(require(data, key, where, f"one of {', '.join(choices)}"), where.at(key),
                  choices)


def number(value: Any, where: Where, *, positive: bool = False, nonnegative: bool = False,
           nonzero: bool = False, unit: str = "", limit: float = MAX_MAGNITUDE) -> int | float:
    """A finite number (as given) of magnitude at most ``limit``; ``unit``
    (e.g. ``" [s]"``) is shown in the messages."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise where.error(f"must be a number{unit}, got {describe_value(value)}")
    x = float(value) if not isinstance(value, int) or abs(value) < 2**1023 else math.inf
    if not math.isfinite(x):
        raise where.error(f"must be finite, got {value!r}")
    if positive and x <= 0.0:
        raise where.error(f"must be > 0{unit}, got {value!r}")
    if nonnegative and x < 0.0:
        raise where.error(f"must be >= 0{unit}, got {value!r}")
    if nonzero and x == 0.0:
        raise where.error(f"must not be 0{unit}")
    if abs(x) > limit:
        raise where.error(f"must be at most {limit:g} in magnitude{unit}, got {value!r}")
    return value


#: The largest whole number a key takes without a limit of its own (it must fit
#: a 64-bit integer wherever it goes).
INTEGER_LIMIT = 2**62


def integer(value: Any, where: Where, minimum: int, maximum: int | None = None) -> int:
    """A whole number in ``[minimum, maximum]`` (``maximum`` at most
    :data:`INTEGER_LIMIT`)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise where.error(f"must be a whole number >= {minimum}, got {describe_value(value)}")
    if maximum is None and value > INTEGER_LIMIT:
        raise where.error(f"must be <= 2**62 (a 64-bit integer), got {describe_value(value)}")
    if value < minimum:
        raise where.error(f"must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise where.error(f"must be <= {maximum}, got {value}")
    return value


def vector(value: Any, where: Where, *, length: int | None = None, **limits) -> list:
    """An array of numbers (each checked by :func:`number` with ``limits``)."""
    if not isinstance(value, (list, tuple)):
        raise where.error(f"must be an array of numbers, got {describe_value(value)}")
    if length is not None and len(value) != length:
        raise where.error(f"must be {length} numbers, got {len(value)}")
    return [number(x, where.at(i), **limits) for i, x in enumerate(value)]


def matrix(value: Any, where: Where, **limits) -> list:
    """An array of numbers, or an array of arrays of numbers of one length (a matrix)."""
    if not isinstance(value, (list, tuple)):
        raise where.error(f"must be an array of numbers, got {describe_value(value)}")
    if not any(isinstance(row, (list, tuple)) for row in value):
        return vector(value, where, **limits)
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, (list, tuple)):
            raise where.at(i).error(f"must be an array (a matrix row) like the other rows, "
                                    f"got {describe_value(row)}")
        rows.append(vector(row, where.at(i), **limits))
    widths = sorted({len(row) for row in rows})
    if len(widths) > 1:
        raise where.error(f"is ragged: its rows have {', '.join(map(str, widths))} entries; "
                          "every row needs the same number (pad with zeros)")
    return rows


def shape_of(value: list) -> tuple[int, ...]:
    """The shape of a vector or matrix returned by :func:`matrix`."""
    if value and isinstance(value[0], list):
        return (len(value), len(value[0]))
    return (len(value),)


def settings(value: Any, where: Where, keys: Iterable[str], **limits) -> dict[str, Any]:
    """A table of numerical settings (numbers or arrays of numbers) with known keys."""
    data = table(value, where, keys)
    for name, item in data.items():
        if isinstance(item, (list, tuple)):
            matrix(item, where.at(name), **limits)
        else:
            number(item, where.at(name), **limits)
    return data
