"""How a value a user wrote reads in an error message, and which known name a
misspelt one probably meant (layer 0: imports nothing of the package).

The scenario checks (:mod:`adaptive_rfpt.scenarios.value_checks`) and the
components' declarations (:mod:`adaptive_rfpt.declarations`) word their
messages with these, so a wrong value reads the same wherever it is caught.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from typing import Any

#: The most characters of a value a message quotes.
QUOTE_LIMIT = 60


def quoted(text: str, limit: int = QUOTE_LIMIT) -> str:
    """``repr(text)``, its middle left out beyond ``limit`` characters."""
    if len(text) <= limit:
        return repr(text)
    half = limit // 2
    return f"{text[:half]!r}...{text[-half:]!r} ({len(text)} characters)"


def describe_value(value: Any) -> str:
    """How a value reads in a message: "the string 'x'", "a table", ..."""
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the string {quoted(value)}"
    if isinstance(value, int) and abs(value) > 10**30:
        return f"the number {value:.3e}"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, (list, tuple)):
        return "an array"
    if isinstance(value, Mapping):
        return "a table"
    return type(value).__name__


def suggest(word: str, candidates: Iterable[str]) -> str | None:
    """The candidate ``word`` was probably meant to be: a case-insensitive match,
    else the closest by :func:`difflib.get_close_matches` (None: no close one)."""
    lower = {str(c).lower(): str(c) for c in candidates}
    if str(word).lower() in lower:
        return lower[str(word).lower()]
    close = difflib.get_close_matches(str(word).lower(), list(lower), n=1, cutoff=0.6)
    return lower[close[0]] if close else None


__all__ = ["QUOTE_LIMIT", "describe_value", "quoted", "suggest"]
