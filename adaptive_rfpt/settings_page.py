"""The generated page of every declared setting (docs/settings.md).

``python -m adaptive_rfpt.settings_page`` rewrites the page from the
components' declarations (:mod:`adaptive_rfpt.declarations`); a test checks
that the committed page is up to date.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .controllers.adaptive import DECLARATIONS
from .declarations import Component, settings_table
from .scenarios.specs import GAIN_NAMES, MONITOR_KEYS

#: The page, relative to the repository's root.
PAGE = Path("docs") / "settings.md"
#: The components on the page, in its order.
COMPONENTS: tuple[Component, ...] = DECLARATIONS


def scenario_key(key: str) -> str:
    """Where the setting ``key`` sits in a scenario file (``gains.K_D``), ``–``: nowhere."""
    if key in GAIN_NAMES:
        return f"gains.{key}"
    if key in MONITOR_KEYS:
        return f"rfpt_monitor.{key}"
    return "–"


def page() -> str:
    """The Markdown text of docs/settings.md."""
    head = [
        "# Settings",
        "",
        "Generated from the components' declarations by `python -m "
        "adaptive_rfpt.settings_page`; do not edit by hand. Each component declares its",
        "settings (name, dtype, unit, default, allowed range, one line of doc) apart from "
        "its state; the defaults below are the only place a default is written.",
        "",
        "Scenario keys: " + "; ".join(
            f"`{c.name}`: " + ", ".join(f"`{scenario_key(k)}`" for k in c.keys
                                        if scenario_key(k) != "–")
            for c in COMPONENTS) + ".",
        "",
    ]
    return "\n".join(head) + "\n" + settings_table(COMPONENTS)


def main(argv: list[str] | None = None) -> int:
    """Write the page below the root given as the only argument (default: here)."""
    args = sys.argv[1:] if argv is None else argv
    root = Path(args[0]) if args else Path.cwd()
    (root / PAGE).write_text(page(), encoding="utf-8")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
