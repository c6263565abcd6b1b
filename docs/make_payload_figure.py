"""Make docs/payload_change.png: a sudden payload on the ur5 and on the paper plant.

Run from the repository root (about 2 minutes):  python docs/make_payload_figure.py

Four runs, each with the plant's end link gaining a payload part-way:

- ur5, controller model = the plant's own (converged before the event),
  5 kg (the UR5's rated payload) at the flange link's centre of mass at
  t = 2 s, 8 s in all; modified Slotine-Li with and without RFPT;
- the paper plant (paper-nominal and paper-nominal-rfpt: the paper's wrong
  initial model), 5 kg on the hamper's axle with inertia (5, 10, 5) kg m² at
  t = 10 s of 20 s (m: 10 -> 15 kg, θ: 20 -> 30 kg m²).

It prints, per run, the error spike and the re-convergence figures of
:func:`adaptive_rfpt.simulation.events.payload_response` (README section
"Faults, bad input and long runs" quotes them).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from adaptive_rfpt.plotting import (
    parameter_error_to_current_plant,
    plot_event_response,
    save_figure,
)
from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation.events import payload_response

OUT = Path(__file__).resolve().parent / "payload_change.png"

UR5_EVENT = {"type": "payload", "time": 2.0, "mass": 5.0}
PAPER_EVENT = {"type": "payload", "time": 10.0, "mass": 5.0, "inertia": [5.0, 10.0, 5.0]}


def paper(name: str):
    return get_scenario(name).replace(log_every=10, events=[PAPER_EVENT]).run()


def runs() -> dict[str, dict]:
    ur5 = get_scenario("ur5").replace(model={}, duration=8.0, events=[UR5_EVENT])
    return {
        "ur5: 5 kg payload at t = 2 s": {
            "modified Slotine-Li": ur5.replace(controller="modified-slotine-li").run(),
            "+ RFPT": ur5.replace(controller="modified-slotine-li-rfpt").run(),
        },
        "paper plant: +5 kg on the hamper at t = 10 s": {
            "modified Slotine-Li": paper("paper-nominal"),
            "+ RFPT": paper("paper-nominal-rfpt"),
        },
    }


def report(panels) -> list[str]:
    lines = []
    for title, results in panels.items():
        for label, result in results.items():
            event = result.metadata["events"][0]
            r = payload_response(result, event["applied_at"])
            perr = parameter_error_to_current_plant(result)
            at = int(np.searchsorted(result.t, event["applied_at"]))
            settle = r["reconvergence_time"]
            lines.append(
                f"{title} | {label}: max|e| {max(r['level']):.2g} before -> "
                f"{max(r['spike']):.2g} after (x{r['spike_ratio']:.0f}, {r['worst_joint']}, "
                f"peak at t = {r['time_of_spike']:.2f} s); excess decays by 90 % in "
                + ("-" if r["recovery_time"] is None else f"{r['recovery_time']:.2f} s")
                + "; back within 2x the earlier level: "
                + ("not within the run" if settle is None else f"after {settle:.2f} s")
                + f"; parameter error vs the new plant {100 * perr[at]:.1f} % -> "
                  f"{100 * perr[-1]:.1f} % at the end")
    return lines


def main() -> int:
    panels = runs()
    save_figure(plot_event_response(panels), OUT)
    for line in report(panels):
        print(line)
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
