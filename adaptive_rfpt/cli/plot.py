"""``adaptive-rfpt plot``: the figures of a saved result (all of them or none)."""

from __future__ import annotations

from pathlib import Path

from .arguments import MAX_RESULT_ROWS, subparser
from .errors import CLIError, OutputError
from .exits import EXIT_OK
from .messages import oserror_text, say


def add_parser(subs):
    plot = subparser(subs, "plot", "write the figures of a saved result",
                     "example:\n  adaptive-rfpt plot runs/paper-nominal-rfpt/result.npz "
                     "--out figures/")
    plot.add_argument("result", metavar="RESULT.npz")
    plot.add_argument("--out", metavar="DIR", help="output folder (default: the result's)")
    plot.add_argument("--quiet", "-q", action="store_true")
    plot.set_defaults(func=command)
    return plot


def command(args) -> int:
    from ..output_folder import check_output_folder
    from ..plotting import write_result_figures
    from ..simulation import SimulationResult

    result = SimulationResult.load(args.result, max_rows=MAX_RESULT_ROWS)
    if len(result.t) < 2:
        raise CLIError(f"{args.result} holds fewer than two logged rows: nothing to plot")
    out = check_output_folder(Path(args.out) if args.out else Path(args.result).parent)
    try:
        paths = write_result_figures(result, out)
    except OSError as exc:
        raise OutputError(f"could not write the figures into {out}: {oserror_text(exc)}; "
                          "none was written") from None
    for path in paths:
        say(args, path)
    return EXIT_OK
