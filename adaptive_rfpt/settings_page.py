"""The generated page of every declared setting (docs/settings.md).

``python -m adaptive_rfpt.settings_page`` rewrites the page from the
components' declarations (:mod:`adaptive_rfpt.declarations`); a test checks
that the committed page is up to date.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .controllers.acceleration_estimate import DECLARATION as ESTIMATE
from .controllers.adaptive import DECLARATIONS
from .controllers.safeguard import DECLARATION as SAFEGUARD
from .declarations import Component, settings_table
from .scenarios.specs import GAIN_NAMES, MONITOR_KEYS
from .simulation.events import PAYLOAD
from .simulation.loop_settings import LOG, LOOP
from .simulation.plant import SATURATION
from .simulation.sensors import DECLARATION as SENSOR
from .simulation.sensors import FAULT_DECLARATION as FAULT

#: The page, relative to the repository's root.
PAGE = Path("docs") / "settings.md"
#: The components on the page, in its order.
COMPONENTS: tuple[Component, ...] = (*DECLARATIONS, SAFEGUARD, SENSOR, ESTIMATE, FAULT,
                                     PAYLOAD, SATURATION, LOOP, LOG)
#: Where the settings of a component sit in a scenario file, by component name
#: (the table; empty: at the top level). The controllers' are in ``gains`` and
#: ``rfpt_monitor`` (:func:`scenario_key`).
TABLES = {SAFEGUARD.name: "safeguard", SENSOR.name: "sensor", ESTIMATE.name: "sensor",
          FAULT.name: "sensor.faults[i]", PAYLOAD.name: "events[i]", SATURATION.name: "",
          LOOP.name: "", LOG.name: ""}
#: Settings with no scenario key (the Python API's only).
NO_KEY = {(LOOP.name, "divergence_bound")}


def scenario_key(key: str, component: Component | None = None) -> str:
    """Where the setting ``key`` (of ``component``) sits in a scenario file
    (``gains.K_D``), ``–``: nowhere."""
    if component is not None and component.name in TABLES:
        if (component.name, key) in NO_KEY:
            return "–"
        table = TABLES[component.name]
        return f"{table}.{key}" if table else key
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
            f"`{c.name}`: " + ", ".join(f"`{scenario_key(k, c)}`" for k in c.keys
                                        if scenario_key(k, c) != "–")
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
