"""``adaptive-rfpt paper``: run the paper's four scenarios, write Figures 1-7 and
``report.md`` (the four claims of docs/method.md §13 checked), plus an extension
section beyond the paper (friction columns in the parameter space, §15)."""

from __future__ import annotations

import contextlib
import os
import sys
import time
from pathlib import Path
from typing import Any

from ..atomic import write_atomic
from .common import (
    EXIT_FAILED,
    EXIT_OK,
    interrupted_code,
    nonnegative_float,
    positive_float,
    say,
    subparser,
    whole_number,
)
from .report import ascii_text

#: Log interval of the long runs (they only judge Θ^).
LONG_LOG_EVERY = 10
#: The figure of the extension section: Θ^ with and without friction columns.
EXTENSION_FIGURE = "figE1_parameters_friction_columns.png"


def add_parser(subs):
    paper = subparser(
        subs, "paper", "reproduce the paper: run its four scenarios, write Figures 1-7 and "
                       "report.md (the four claims checked)",
        "example:\n  adaptive-rfpt paper --out runs/paper   # about 1 min on 2 cores\n\n"
        "writes fig1_...png to fig7_...png, figE1_...png (beyond the paper: friction\n"
        "columns in the parameter space), report.md and results/*.npz into DIR")
    paper.add_argument("--out", metavar="DIR", help="output folder (default runs/paper/)")
    paper.add_argument("--duration", type=positive_float, metavar="S",
                       help="simulated time of each run [s] (default 20, as in the paper)")
    paper.add_argument("--long-duration", type=nonnegative_float, metavar="S",
                       help="simulated time of the runs that judge Fig. 4's mis-learning "
                            "[s] (default 60, or 3 x --duration; 0: skip them)")
    paper.add_argument("--jobs", type=whole_number(1, 64), default=2, metavar="N",
                       help="scenarios run in parallel processes (default 2)")
    paper.add_argument("--no-results", action="store_true",
                       help="do not keep the result files (about 65 MB each; the runs "
                            "that finished before an interruption are kept anyway)")
    paper.add_argument("--quiet", "-q", action="store_true", help="print only errors")
    paper.set_defaults(func=command)
    return paper


def paper_tasks(duration: float | None, long_duration: float) -> list:
    """The runs of ``adaptive-rfpt paper`` as sweep points (the long runs first: they
    take longest). A point's key names its run: the scenario, ``-<T>s`` for a long
    one. The scenarios are checked here (sizes too), before any process starts."""
    from ..paper_report import EXTENSION_SCENARIO, LONG_SCENARIOS, PAPER_SCENARIOS
    from ..scenarios import get_scenario
    from ..sweeps.worker import PointTask

    runs = [(name, name, duration, None) for name in PAPER_SCENARIOS]
    if long_duration > 0:  # Fig. 4's mis-learning, and beyond the paper
        runs = [(f"{name}-{long_duration:g}s", name, long_duration, LONG_LOG_EVERY)
                for name in (*LONG_SCENARIOS, EXTENSION_SCENARIO)] + runs
    tasks = []
    for index, (key, name, T, every) in enumerate(runs):
        overrides = {k: x for k, x in (("duration", T), ("log_every", every)) if x is not None}
        scenario = get_scenario(name).replace(**overrides)
        tasks.append(PointTask(index, key, scenario.to_dict(), transient=0.0,
                               keep_result=True))
    return tasks


def command(args) -> int:
    from ..checks import check_output_folder
    from ..paper_report import (
        EXTENSION_BASELINE,
        EXTENSION_SCENARIO,
        FINISHED,
        LONG_DURATION,
        LONG_SCENARIOS,
        PAPER_SCENARIOS,
        evaluate_claims,
        paper_report_markdown,
    )
    from ..plotting import plot_friction_extension, save_figure, write_paper_figures
    from ..sweeps.backends import make_backend

    out = check_output_folder(Path(args.out) if args.out else Path("runs") / "paper")
    duration = args.duration
    long_duration = args.long_duration
    if long_duration is None:  # the paper's 20 s -> 60 s; a shorter --duration scales it
        long_duration = LONG_DURATION * (duration or 20.0) / 20.0
    tasks = paper_tasks(duration, long_duration)
    long_names = (*LONG_SCENARIOS, EXTENSION_SCENARIO)
    say(args, f"running {', '.join(PAPER_SCENARIOS)} for {duration or 20:g} s each"
              + (f", and {', '.join(long_names)} for {long_duration:g} s (Fig. 4's "
                 "mis-learning, and friction in the parameter space)" if long_duration > 0
                 else "")
              + f" ({args.jobs} in parallel) ...")
    start = time.perf_counter()
    finished: dict[str, Any] = {}  # key -> result, as the runs finish
    failed = []
    backend = make_backend("local", workers=min(args.jobs, len(tasks)))
    try:
        with contextlib.closing(backend.run(tasks)) as outcomes:
            for task, outcome in outcomes:
                status, result = outcome["status"], outcome.get("result")
                wall = result.metadata.get("wall_time", float("nan")) if result else \
                    outcome.get("wall_time", float("nan"))
                # Kept before it is announced: a signal that follows the line keeps it.
                if result is not None:
                    finished[task.key] = result
                say(args, f"  {task.key}: {status} ({wall:.1f} s)")
                if status not in FINISHED:
                    failed.append((task.key, outcome))
    except KeyboardInterrupt:  # Ctrl-C, SIGTERM, SIGHUP: keep the runs that finished
        kept = [result.save(out / "results" / f"{key}.npz" if result.status in FINISHED
                            else out / f"{key}.partial.npz")
                for key, result in finished.items()]
        where = (f"; the {len(kept)} runs that finished are kept: "
                 f"{', '.join(str(p) for p in kept)}" if kept else "")
        print(f"adaptive-rfpt: interrupted; no figures were written{where}", file=sys.stderr)
        return interrupted_code()
    if failed:
        for key, outcome in failed:
            result = outcome.get("result")
            if result is None:
                print(f"adaptive-rfpt: {key} failed: {outcome['message']}", file=sys.stderr)
                continue
            path = result.save(out / f"{key}.partial.npz")
            print(f"adaptive-rfpt: {key} {result.message}; the partial result is in {path}",
                  file=sys.stderr)
        return EXIT_FAILED
    results = {name: finished[name] for name in PAPER_SCENARIOS}
    long_results = {name: finished[f"{name}-{long_duration:g}s"] for name in long_names
                    if f"{name}-{long_duration:g}s" in finished}
    written = []
    if not args.no_results:
        for name in PAPER_SCENARIOS:
            written.append(results[name].save(out / "results" / f"{name}.npz"))
        for name in long_results:
            written.append(long_results[name].save(
                out / "results" / f"{name}-{long_duration:g}s.npz"))
    figures = write_paper_figures(results, out)
    extension = None
    if EXTENSION_SCENARIO in long_results:
        extension = save_figure(plot_friction_extension(long_results[EXTENSION_BASELINE],
                                                        long_results[EXTENSION_SCENARIO]),
                                out / EXTENSION_FIGURE)
    elapsed = time.perf_counter() - start
    report = paper_report_markdown(results, {n: p.name for n, p in figures.items()},
                                   wall_time=elapsed, long_results=long_results or None,
                                   extension_figure=extension.name if extension else None)
    report_path = write_atomic(out / "report.md", report)
    for claim in evaluate_claims(results, long_results or None):
        say(args, f"claim {claim.number} holds: {claim.holds}  "
                  f"(criterion: {ascii_text(claim.criterion)})")
    say(args, f"Figures 1-7: {', '.join(str(p) for p in figures.values())}")
    if extension is not None:
        say(args, f"beyond the paper (friction columns): {extension}")
    say(args, f"report: {report_path}")
    if written:
        say(args, f"results: {out / 'results'}{os.sep} ({', '.join(p.name for p in written)})")
    say(args, f"done in {time.perf_counter() - start:.1f} s")
    return EXIT_OK
