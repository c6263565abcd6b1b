"""``adaptive-rfpt paper``: run the paper's four scenarios, write Figures 1-7 and
``report.md`` (the four claims of docs/method.md §13 checked), plus an extension
section beyond the paper (friction columns in the parameter space, §15)."""

from __future__ import annotations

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
                       help="do not keep the four result files (about 65 MB each)")
    paper.add_argument("--quiet", "-q", action="store_true", help="print only errors")
    paper.set_defaults(func=command)
    return paper


def paper_worker(name: str, duration: float | None, log_every: int | None = None):
    """Run one paper scenario (in a worker process): ``(status, result)``."""
    from ..scenarios import run_scenario
    from ..simulation import DivergenceError, SimulationInterrupted

    overrides: dict[str, Any] = {} if duration is None else {"duration": duration}
    if log_every is not None:
        overrides["log_every"] = log_every
    try:
        result = run_scenario(name, **overrides)
        return result.status, result
    except DivergenceError as exc:
        return "diverged", exc.result
    except SimulationInterrupted as exc:
        return "interrupted", exc.result


def command(args) -> int:
    from concurrent.futures import ProcessPoolExecutor, as_completed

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
    from ..scenarios import get_scenario

    out = check_output_folder(Path(args.out) if args.out else Path("runs") / "paper")
    duration = args.duration
    long_duration = args.long_duration
    if long_duration is None:  # the paper's 20 s -> 60 s; a shorter --duration scales it
        long_duration = LONG_DURATION * (duration or 20.0) / 20.0
    jobs = [(name, duration, None, False) for name in PAPER_SCENARIOS]
    long_names = (*LONG_SCENARIOS, EXTENSION_SCENARIO)  # Fig. 4, and beyond the paper
    if long_duration > 0:  # the long runs first: they take longest
        jobs = [(name, long_duration, LONG_LOG_EVERY, True) for name in long_names] + jobs
    for name, T, every, _ in jobs:  # check the sizes here, before any process starts
        overrides = {k: x for k, x in (("duration", T), ("log_every", every)) if x is not None}
        get_scenario(name).replace(**overrides)
    say(args, f"running {', '.join(PAPER_SCENARIOS)} for {duration or 20:g} s each"
              + (f", and {', '.join(long_names)} for {long_duration:g} s (Fig. 4's "
                 "mis-learning, and friction in the parameter space)" if long_duration > 0
                 else "")
              + f" ({args.jobs} in parallel) ...")
    start = time.perf_counter()
    results, long_results = {}, {}
    failed = []
    pool = ProcessPoolExecutor(max_workers=args.jobs)
    try:
        futures = {pool.submit(paper_worker, name, T, every): (name, long)
                   for name, T, every, long in jobs}
        for future in as_completed(futures):
            name, long = futures[future]
            status, result = future.result()
            (long_results if long else results)[name] = result
            wall = result.metadata.get("wall_time", float("nan"))
            label = f"{name} ({long_duration:g} s)" if long else name
            say(args, f"  {label}: {status} ({wall:.1f} s)")
            if status not in FINISHED:
                failed.append((f"{name}-{long_duration:g}s" if long else name, status, result))
    except KeyboardInterrupt:
        pool.shutdown(wait=False, cancel_futures=True)
        for process in list((getattr(pool, "_processes", None) or {}).values()):
            process.terminate()
        print("adaptive-rfpt: interrupted; no figures were written", file=sys.stderr)
        return interrupted_code()
    pool.shutdown()
    if failed:
        for name, _, result in failed:
            path = result.save(out / f"{name}.partial.npz")
            print(f"adaptive-rfpt: {name} {result.message}; the partial result is in {path}",
                  file=sys.stderr)
        if any(status == "interrupted" for _, status, _ in failed):
            return interrupted_code()
        return EXIT_FAILED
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
