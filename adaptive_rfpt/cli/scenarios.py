"""``adaptive-rfpt scenarios``: the built-in scenarios, or one as TOML."""

from __future__ import annotations

import sys

from .arguments import subparser
from .exits import EXIT_OK
from .messages import show
from .overrides import resolve_scenario, scenario_of_result


def add_parser(subs):
    scen = subparser(subs, "scenarios", "list the built-in scenarios, or print one as TOML",
                     "examples:\n  adaptive-rfpt scenarios\n"
                     "  adaptive-rfpt scenarios --show paper-lugre-rfpt > my.toml\n"
                     "  adaptive-rfpt run my.toml")
    scen.add_argument("--show", metavar="NAME", help="print this scenario (a name, a .toml "
                                                     "file, or the scenario a RESULT.npz "
                                                     "stored) as TOML")
    scen.set_defaults(func=command)
    return scen


def command(args) -> int:
    from ..scenarios import BUILTIN_SCENARIOS, scenario_to_toml

    if args.show is not None:
        if args.show.lower().endswith(".npz"):  # the scenario a result stored
            scenario, _, warned = scenario_of_result(args.show)
            for line in warned:
                print(line, file=sys.stderr)
        else:
            scenario, _ = resolve_scenario(args.show)
        show(scenario_to_toml(scenario), end="")
        return EXIT_OK
    width = max(len(name) for name in BUILTIN_SCENARIOS)
    for name, s in BUILTIN_SCENARIOS.items():
        show(f"{name:<{width}}  {s.description}")
    show("\nRun one with: adaptive-rfpt run NAME; write one out as TOML with: "
          "adaptive-rfpt scenarios --show NAME > my.toml")
    return EXIT_OK
