"""Dotted paths into a scenario's plain data (:meth:`Scenario.to_dict`).

``"gains.Lambda"`` names ``data["gains"]["Lambda"]``; integer components index
lists: ``"disturbances.0.Fc"`` is ``data["disturbances"][0]["Fc"]``. The first
component is a :class:`~adaptive_rfpt.scenarios.Scenario` field. A missing key
inside a table is created (the scenario's validation then rejects keys that do
not exist, with a did-you-mean); a list index must exist.

The controller's model takes one kind of model (``parameters``, ``urdf``,
``mass_scale``, ...): setting ``model.<kind>`` removes the other kinds, so a sweep
over ``model.mass_scale`` works from a base scenario whose model is given by
``parameters``. Likewise ``initial_state.q`` turns an ``initial_state =
"reference"`` into a table (whose ``dq`` is then 0), and
``parameter_space.armature`` a ``parameter_space = "base"`` into
``{kind = "base", armature = ...}``.

The same paths serve the axes of a sweep file and ``adaptive-rfpt run --set
PATH=VALUE`` (:func:`parse_setting`: ``VALUE`` is a TOML value), so a wrong
path gets the same message in both.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Mapping
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from ..errors import InputError
from ..value_words import quoted, suggest
from .scenario import FIELDS
from .specs import MODEL_KINDS

#: Fields that do not change a run (they are left out of a point's key).
COSMETIC_FIELDS = ("name", "description")


class PathError(InputError):
    """A dotted path does not fit the scenario data; the message names it."""


def split_path(path: str) -> list[str | int]:
    """Components of a dotted path; all-digit components become list indices."""
    if not isinstance(path, str) or not path:
        raise PathError(f"a dotted path must be a non-empty string, got {path!r}")
    parts: list[str | int] = []
    for part in path.split("."):
        if not part:
            raise PathError(f"'{path}' has an empty component (two dots or a dot at an end)")
        parts.append(int(part) if part.isdigit() else part)
    return parts


def check_root(path: str, *, cosmetic: bool = False) -> None:
    """The path's first component is a Scenario field (one that changes the run,
    unless ``cosmetic``)."""
    root = split_path(path)[0]
    if root not in FIELDS:
        close = suggest(str(root), FIELDS)
        hint = f" (did you mean '{close}'?)" if close else f"; they are {', '.join(FIELDS)}"
        raise PathError(f"'{path}' does not start with a scenario field: "
                        f"'{root}' is unknown{hint}")
    if root in COSMETIC_FIELDS and not cosmetic:
        raise PathError(f"'{path}' does not change the run; sweep over settings that do")


def get_path(data: Mapping[str, Any], path: str) -> Any:
    """The value at ``path`` (``KeyError``/``IndexError`` when absent)."""
    node: Any = data
    for part in split_path(path):
        node = node[part]
    return node


def set_path(data: dict[str, Any], path: str, value: Any, *, cosmetic: bool = False) -> None:
    """Set ``path`` in ``data`` (in place); raises :class:`PathError` when it cannot
    (``cosmetic``: ``name`` and ``description`` may be set too)."""
    parts = split_path(path)
    check_root(path, cosmetic=cosmetic)
    if parts[0] == "initial_state" and len(parts) > 1 and not isinstance(
            data.get("initial_state"), dict):
        data["initial_state"] = {}  # from "reference" to a table of its own
    if parts[0] == "parameter_space" and len(parts) > 1 and isinstance(
            data.get("parameter_space"), str):
        data["parameter_space"] = {"kind": data["parameter_space"]}  # a name to a table
    if parts[0] == "model" and len(parts) > 1 and parts[1] in MODEL_KINDS:
        model = data.get("model")
        if isinstance(model, dict):
            for kind in MODEL_KINDS:
                if kind != parts[1]:
                    model.pop(kind, None)
    node: Any = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        where = ".".join(str(p) for p in parts[:depth]) or "the scenario"
        if isinstance(node, list):
            if not isinstance(part, int):
                raise PathError(f"'{path}': {where} is an array; index it with a number, "
                                f"not '{part}'")
            if part >= len(node):
                raise PathError(f"'{path}': {where} has {len(node)} entries, so no entry {part} "
                                "(give the entries in the base scenario or in [sweep.set])")
        elif isinstance(node, dict):
            if isinstance(part, int):
                part = str(part)
            if not last and part not in node:
                node[part] = {}
        else:
            raise PathError(f"'{path}': {where} is {_describe(node)}, not a table or an array")
        if last:
            node[part] = value
        else:
            node = node[part]


def _describe(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value!r}"
    return type(value).__name__


_BARE_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_.+/~-]*")


def parse_setting(text: str) -> tuple[str, Any]:
    """``(path, value)`` of ``PATH=VALUE``; ``VALUE`` is read as a TOML value
    (``5``, ``1e-4``, ``true``, ``[0, 0.1, 0]``, ``{ relative = 200 }``,
    ``"text"``), a bare word as a string (``controller=slotine-li``)."""
    if "=" not in text:
        raise PathError(f"{text!r} is not PATH=VALUE (e.g. gains.Lambda=5 or "
                        "'initial_state.q=[0, 0.1, 0]')")
    path, raw = (part.strip() for part in text.split("=", 1))
    split_path(path)
    check_root(path, cosmetic=True)
    try:
        parsed = tomllib.loads(f"value = {raw}")
    except (tomllib.TOMLDecodeError, RecursionError):
        if not _BARE_WORD.fullmatch(raw):
            raise PathError(f"the value of {path} in {quoted(text)} is not a TOML value "
                            "(numbers, true/false, \"strings\", [arrays], { tables })"
                            ) from None
        return path, raw
    if list(parsed) != ["value"]:  # more lines after the value: keys or tables of their own
        raise PathError(f"the value of {path} in {quoted(text)} is more than one TOML value "
                        "(it goes on after a line break): give one value per --set")
    return path, parsed["value"]
