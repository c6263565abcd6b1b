"""``adaptive-rfpt sweep``: a scenario over grid and random axes (see
:mod:`adaptive_rfpt.sweeps`)."""

from __future__ import annotations

import math
import sys
from typing import Any

from .arguments import subparser, whole_number
from .exits import EXIT_FAILED, EXIT_OK
from .messages import say, warn
from .signals import interrupted_code

#: Points a dry run lists (it counts them all).
DRY_RUN_POINTS = 50

DESCRIPTION = """\
run a sweep: a scenario over grid and random axes of its settings (gains,
model errors, disturbances, ...), every point on all cores or a Dask cluster"""

EPILOG = """\
examples:
  adaptive-rfpt sweep gains.toml --out sweeps/gains
  adaptive-rfpt sweep gains.toml --out sweeps/gains --workers 8 --keep-results
  adaptive-rfpt sweep gains.toml --out sweeps/gains --executor dask --scheduler tcp://host:8786
  adaptive-rfpt sweep gains.toml --out sweeps/gains --dry-run

a sweep file:
  [sweep]
  base = "paper-nominal-rfpt"     # built-in name, scenario TOML path, or a [scenario] table
  transient = 1.0                 # [s] errors are measured after it
  [sweep.set]                     # fixed changes to the base
  duration = 5.0
  [sweep.grid]                    # cartesian product over dotted scenario paths
  "gains.Lambda" = [5.0, 10.0, 20.0]
  "gains.K_c" = { start = -1e7, stop = -1e6, num = 3, scale = "log" }
  [sweep.random]                  # seeded draws (sweep.seed), combined with the grid
  samples = 4
  "model.mass_scale" = { distribution = "uniform", low = 0.5, high = 2.0 }

writes into DIR: results.csv (one row per point: its values, max/RMS error per
joint after the transient, final parameter error, min eigenvalue of the model
inertia H^, diverged, lost tracking, wall time, status), sweep.json, summary.png, and with
--keep-results points/KEY.npz, with --parquet results.parquet. Re-running the
same command resumes: finished points are not run again; a different sweep in
the folder is refused unless --overwrite (its rows go to results.previous.csv).
Exit codes: 0 every point done (diverged and lost-tracking ones included), 1 some point
failed,
2 bad sweep file or usage, 130 interrupted (143 SIGTERM)."""


def add_parser(subs):
    from ..sweeps.backends import EXECUTORS

    parser = subparser(subs, "sweep", "run a sweep of a scenario over gains, model errors, "
                       "disturbances", EPILOG, description=DESCRIPTION)
    parser.add_argument("file", metavar="FILE.toml", help="the sweep file")
    parser.add_argument("--out", metavar="DIR", required=True,
                        help="output folder (re-use it to resume the sweep)")
    parser.add_argument("--workers", type=whole_number(1), metavar="N",
                        help="worker processes (default: one per core; 1 runs the points "
                             "in this process); with --scheduler the cluster's workers count")
    parser.add_argument("--executor", choices=EXECUTORS,
                        help="local processes (default) or a Dask cluster (needs the "
                             "dask extra: pip install 'adaptive_rfpt[dask]')")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 (implies "
                             "--executor dask; without it dask starts a local cluster)")
    parser.add_argument("--keep-results", action="store_true",
                        help="also save each point's result as DIR/points/KEY.npz")
    parser.add_argument("--max-points", type=whole_number(0), metavar="N",
                        help="run at most N new points, then stop (re-run to continue)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace another sweep's table in DIR (its rows are kept in "
                             "results.previous*.csv)")
    parser.add_argument("--parquet", action="store_true",
                        help="also write results.parquet (needs pyarrow: pip install "
                             "'adaptive_rfpt[parquet]')")
    parser.add_argument("--dry-run", action="store_true",
                        help="check the file, count the points and list the first ones "
                             "without running them")
    parser.add_argument("--no-figure", action="store_true", help="write no summary.png")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress line (it is off anyway when stderr is not a "
                             "terminal, except the final line)")
    parser.add_argument("--quiet", "-q", action="store_true",
                        help="print nothing but warnings and errors")
    parser.set_defaults(func=command)
    return parser


def command(args) -> int:
    """Run ``adaptive-rfpt sweep``; returns the exit code."""
    from ..sweeps import SweepError, SweepInterrupted, load_sweep, run_sweep

    executor = args.executor or ("dask" if args.scheduler else "local")
    if args.scheduler and executor != "dask":
        raise SweepError("--scheduler needs --executor dask")
    spec = load_sweep(args.file)
    if args.dry_run:
        _print_points(spec, print)
        return EXIT_OK
    say(args, _headline(spec, executor, args))
    try:
        result = run_sweep(spec, args.out, workers=args.workers, executor=executor,
                           scheduler=args.scheduler, keep_results=args.keep_results,
                           max_points=args.max_points,
                           progress=False if args.no_progress or args.quiet else None,
                           figure=not args.no_figure, overwrite=args.overwrite,
                           parquet=args.parquet)
    except SweepInterrupted as exc:
        print(f"adaptive-rfpt: {exc}", file=sys.stderr)
        return interrupted_code()
    previous = result.extra.get("previous")
    if previous is not None:
        print(f"adaptive-rfpt: the rows of the sweep that was in {args.out} are kept in "
              f"{previous}", file=sys.stderr)
    for line in report_lines(result):
        say(args, line)
    if "figure_error" in result.extra:
        warn(f"no summary.png: {result.extra['figure_error']}")
    for row in result.rows:
        if row["status"] == "failed":
            print(f"adaptive-rfpt: point {row['point']} failed: {row['message']}",
                  file=sys.stderr)
    return EXIT_FAILED if result.count("failed") else EXIT_OK


def _headline(spec, executor: str, args) -> str:
    from ..sweeps.backends import make_backend

    where = make_backend(executor, workers=args.workers, scheduler=args.scheduler).describe()
    axes = ", ".join(spec.axis_paths) or "no axes"
    return (f"sweep {spec.name!r}: {spec.count} points of {spec.base.name!r} over "
            f"{axes}, on {where}")


def report_lines(result) -> list[str]:
    """What the command prints after a sweep: counts, files, the best point."""
    lines = []
    files = [result.table_path, result.figure_path, result.parquet_path]
    lines.append("wrote " + ", ".join(str(p) for p in files if p is not None))
    if result.remaining:
        lines.append(f"{result.remaining} of {result.total} points not run yet: "
                     "re-run the same command to continue")
    best = result.best
    objective = result.spec.objective
    if best is None:
        lines.append(f"no best point: no completed point has a finite {objective}")
        return lines
    lines.append(f"best (lowest {objective} after {result.spec.transient:g} s among "
                 f"non-diverged points): point {best['point']}")
    for path in result.spec.axis_paths:
        lines.append(f"  {path} = {best[path]!r}")
    per_joint = [c for c in result.columns if c.startswith(f"{objective}[")]
    detail = ", ".join(f"{c[len(objective) + 1:-1]} {_g(best[c])}" for c in per_joint)
    lines.append(f"  {objective} = {_g(best[objective])}" + (f" ({detail})" if detail else ""))
    for metric in ("rms_error", "parameter_error_final", "min_eig_H_hat", "wall_time"):
        if metric != objective and metric in best:
            lines.append(f"  {metric} = {_g(best[metric])}")
    return lines


def _print_points(spec, say) -> None:
    say(f"{spec.source}: sweep {spec.name!r} of {spec.base.name!r}, {spec.count} points")
    for axis in spec.grid:
        say(f"  grid   {axis.path}: {len(axis.values)} values {_values(axis.values)}")
    for axis in spec.random:
        say(f"  random {axis.path}: {axis.distribution} {axis.parameters!r}, "
            f"{spec.samples} samples (seed {spec.seed})")
    shown = min(spec.count, DRY_RUN_POINTS)
    for index in range(shown):
        point = spec.point(index)
        values = ", ".join(f"{k} = {_g(v)}" for k, v in point.params.items()) or "the base"
        say(f"  point {point.index:>4}  {point.key}  {values}")
    if spec.count > shown:
        say(f"  ... and {spec.count - shown} more points (each is checked when the sweep runs)")


def _values(values) -> str:
    """The values of an axis, the middle of a long one left out."""
    if len(values) <= 8:
        return repr(list(values))
    return "[" + ", ".join([*(_g(x) for x in values[:3]), "...",
                            *(_g(x) for x in values[-2:])]) + "]"


def _g(value: Any) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.4g}"
    return repr(value)
