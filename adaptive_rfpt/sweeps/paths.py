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
"reference"`` into a table (whose ``dq`` is then 0).
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Mapping
from typing import Any

from ..errors import InputError
from ..scenarios import MODEL_KINDS, Scenario

#: The Scenario fields a path may start with.
FIELDS = tuple(f.name for f in dataclasses.fields(Scenario))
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


def check_root(path: str) -> None:
    """The path's first component is a Scenario field that changes the run."""
    root = split_path(path)[0]
    if root not in FIELDS:
        close = difflib.get_close_matches(str(root), FIELDS, n=1, cutoff=0.6)
        hint = f" (did you mean '{close[0]}'?)" if close else f"; they are {', '.join(FIELDS)}"
        raise PathError(f"'{path}' does not start with a scenario field: "
                        f"'{root}' is unknown{hint}")
    if root in COSMETIC_FIELDS:
        raise PathError(f"'{path}' does not change the run; sweep over settings that do")


def get_path(data: Mapping[str, Any], path: str) -> Any:
    """The value at ``path`` (``KeyError``/``IndexError`` when absent)."""
    node: Any = data
    for part in split_path(path):
        node = node[part]
    return node


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Set ``path`` in ``data`` (in place); raises :class:`PathError` when it cannot."""
    parts = split_path(path)
    check_root(path)
    if parts[0] == "initial_state" and len(parts) > 1 and not isinstance(
            data.get("initial_state"), dict):
        data["initial_state"] = {}  # from "reference" to a table of its own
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
