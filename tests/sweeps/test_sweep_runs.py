"""Running sweeps: the same metrics on every executor and as single
runs, divergence recorded, resuming, the table, the figure and the command."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.cli import main
from adaptive_rfpt.controllers.model_inertia import min_eig_model_inertia
from adaptive_rfpt.scenarios import Scenario
from adaptive_rfpt.simulation import DivergenceError
from adaptive_rfpt.simulation.result import SimulationResult
from adaptive_rfpt.sweeps import SweepError, load_sweep, run_sweep
from adaptive_rfpt.sweeps import backends as sweep_backends


def sweep_main(argv):
    return main(["sweep", *argv])

TRANSIENT = 0.1
#: 8 points of 0.3 s: two controllers (with and without RFPT) x two Lambda x two
#: random model mass scales; started on the nominal motion (short runs, no transient
#: from rest).
SMALL = f"""
[sweep]
base = "paper-nominal-rfpt"
transient = {TRANSIENT}
seed = 3
[sweep.set]
duration = 0.3
initial_state = "reference"
[sweep.grid]
controller = ["modified-slotine-li", "modified-slotine-li-rfpt"]
"gains.Lambda" = [5.0, 20.0]
[sweep.random]
samples = 2
"model.mass_scale" = {{ distribution = "uniform", low = 0.7, high = 1.5 }}
"""
#: Columns that differ between runs of the same point.
TIMING = ("wall_time", "finished_at")


def write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def metrics_of(rows):
    return [{k: v for k, v in row.items() if k not in TIMING} for row in rows]


def same(a, b) -> bool:
    """Equal rows, NaN equal to NaN."""
    if a.keys() != b.keys():
        return False
    for key in a:
        x, y = a[key], b[key]
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            continue
        if x != y:
            return False
    return True


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The small sweep, run in this process (workers=1)."""
    root = tmp_path_factory.mktemp("small")
    path = write(root, SMALL)
    result = run_sweep(path, root / "serial", workers=1, progress=False)
    return path, result


def test_serial_sweep_equals_single_runs(small):
    path, result = small
    spec = load_sweep(path)
    assert result.total == 8 and len(result.rows) == 8 and result.complete
    assert [row["point"] for row in result.rows] == list(range(8))
    for point, row in zip(spec.points, result.rows, strict=True):
        assert row["key"] == point.key and row["status"] == "completed"
        built = Scenario.from_dict(point.scenario).build()
        single = built.run()
        summary = single.summary(TRANSIENT)
        names = single.joint_names
        for metric in ("max_abs_error", "rms_error"):
            per_joint = summary[metric]
            assert [row[f"{metric}[{n}]"] for n in names] == per_joint  # exactly
            assert row[metric] == max(per_joint)
        assert row["parameter_error_final"] == summary["parameter_error_final"]
        assert row["simulated_time"] == summary["simulated_time"]
        assert row["diverged"] is False
        q, theta = single.q[-1], single.theta_hat[-1]
        assert row["min_eig_H_hat"] == min_eig_model_inertia(built.controller.space, q, theta)
        # H^ of the paper space, in closed form (docs/method.md §2), paper order q1 q2 q3
        t1, t2, t3, t4 = theta[:4]
        c = math.cos(q[single.joint("beam")])
        H = np.array([[t2, t3, t1 * c], [t3, t3, 0.0], [t1 * c, 0.0, t4]])
        assert row["min_eig_H_hat"] == pytest.approx(np.linalg.eigvalsh(H)[0], rel=1e-9)
        assert row["wall_time"] > 0
    # the table on disk reads back exactly
    disk = read_csv(result.table_path)
    assert list(disk[0]) == result.columns
    assert [float(r["max_abs_error"]) for r in disk] == result.column("max_abs_error")
    assert [r["gains.Lambda"] for r in disk] == [repr(v) for v in result.column("gains.Lambda")]
    # the structured array
    array = result.to_array()
    assert array.shape == (8,) and array["max_abs_error"].dtype == np.float64
    assert array["diverged"].dtype == bool and array["controller"].dtype.kind == "U"
    # the RFPT tracks far more precisely (claim 1, docs/method.md §13), also in a sweep
    by_controller = {c: [r["max_abs_error"] for r in result.rows if r["controller"] == c]
                     for c in ("modified-slotine-li", "modified-slotine-li-rfpt")}
    assert max(by_controller["modified-slotine-li-rfpt"]) < \
        min(by_controller["modified-slotine-li"])
    assert result.best["controller"] == "modified-slotine-li-rfpt"
    assert result.figure_path.is_file() and result.figure_path.stat().st_size > 10_000
    assert (result.out_dir / "sweep.json").is_file()


def test_two_local_workers_give_the_same_metrics(small, tmp_path):
    path, serial = small
    result = run_sweep(path, tmp_path / "two", workers=2, progress=False)
    assert len(result.rows) == 8
    for a, b in zip(metrics_of(serial.rows), metrics_of(result.rows), strict=True):
        assert same(a, b), (a, b)


def test_dask_cluster_gives_the_same_metrics(small, tmp_path):
    distributed = pytest.importorskip("distributed")
    path, serial = small
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        result = run_sweep(path, tmp_path / "dask", executor="dask",
                           scheduler=cluster.scheduler_address, progress=False)
    assert len(result.rows) == 8 and result.complete
    for a, b in zip(metrics_of(serial.rows), metrics_of(result.rows), strict=True):
        assert same(a, b), (a, b)


def counting(monkeypatch) -> list[int]:
    """Count the points the in-process backend runs."""
    calls: list[int] = []
    real = sweep_backends.run_point

    def run_point(task):
        calls.append(task.index)
        return real(task)

    monkeypatch.setattr(sweep_backends, "run_point", run_point)
    return calls


RESUME = """
[sweep]
base = "paper-nominal-rfpt"
transient = 0.05
[sweep.set]
duration = 0.1
[sweep.grid]
"gains.Lambda" = [5.0, 10.0, 15.0]
"gains.alpha" = [0.5, 1.0]
"""


def test_an_interrupted_sweep_resumes_without_recomputing(tmp_path, monkeypatch):
    path = write(tmp_path, RESUME)
    out = tmp_path / "out"
    calls = counting(monkeypatch)
    first = run_sweep(path, out, workers=1, max_points=2, progress=False)
    assert calls == [0, 1] and len(first.rows) == 2 and first.remaining == 4
    assert not first.complete
    stamps = {r["key"]: r["finished_at"] for r in read_csv(out / "results.csv")}
    # a point cut while its row was written: a torn last line is not a finished point
    with open(out / "results.csv", "a") as handle:
        handle.write("2,deadbeefdeadbeef,15.0,0.5,0.1")
    calls.clear()
    second = run_sweep(path, out, workers=1, progress=False)
    assert calls == [2, 3, 4, 5]  # only the points not done
    assert second.resumed == 2 and second.run == 4 and second.complete
    rows = read_csv(out / "results.csv")
    assert [int(r["point"]) for r in rows] == list(range(6))
    assert {r["key"]: r["finished_at"] for r in rows if r["key"] in stamps} == stamps
    for a, b in zip(metrics_of(first.rows), metrics_of(second.rows[:2]), strict=True):
        assert same(a, b)
    # lose one row (as if the sweep had died before writing it): only it is run again
    lost = rows.pop(4)
    with open(out / "results.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(lost), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    calls.clear()
    third = run_sweep(path, out, workers=1, progress=False)
    assert calls == [4] and third.resumed == 5
    assert same(metrics_of([third.rows[4]])[0], metrics_of([second.rows[4]])[0])
    # nothing left: nothing runs
    calls.clear()
    assert run_sweep(path, out, workers=1, progress=False).run == 0 and calls == []


def test_another_sweep_in_a_used_folder_is_refused_unless_overwrite(tmp_path, monkeypatch,
                                                                     capsys):
    """Rows are never dropped silently: a sweep that does not contain the folder's
    rows is refused (exit 2, naming the folder and --overwrite); with --overwrite it
    reuses the common points and keeps every earlier table in its own file."""
    out = tmp_path / "out"
    run_sweep(write(tmp_path, RESUME), out, workers=1, progress=False, figure=False)
    table = (out / "results.csv").read_text()
    changed = write(tmp_path, RESUME.replace("[5.0, 10.0, 15.0]", "[10.0, 20.0]"), "changed.toml")
    with pytest.raises(SweepError, match=f"{out} holds the results of another sweep .*--overwrite"):
        run_sweep(changed, out, workers=1, progress=False, figure=False)
    assert (out / "results.csv").read_text() == table  # untouched
    assert sweep_main([str(changed), "--out", str(out), "--workers", "1", "--no-figure"]) == 2
    assert "--overwrite" in capsys.readouterr().err
    calls = counting(monkeypatch)
    result = run_sweep(changed, out, workers=1, progress=False, figure=False, overwrite=True)
    assert sorted(calls) == [2, 3]  # Lambda = 20; Lambda = 10 was done
    assert [r["gains.Lambda"] for r in result.rows] == [10.0, 10.0, 20.0, 20.0]
    assert len(read_csv(out / "results.csv")) == 4
    assert (out / "results.previous.csv").read_text() == table  # the dropped rows are kept
    # a third sweep keeps the second table too, never overwriting the first
    third = write(tmp_path, RESUME.replace("[5.0, 10.0, 15.0]", "[30.0]"), "third.toml")
    assert sweep_main([str(third), "--out", str(out), "--workers", "1", "--no-figure",
                       "--overwrite", "-q"]) == 0
    assert "results.previous.2.csv" in capsys.readouterr().err
    assert (out / "results.previous.csv").read_text() == table
    assert len(read_csv(out / "results.previous.2.csv")) == 4
    # an extended sweep (every old row is one of its points) just resumes
    calls.clear()
    extended = write(tmp_path, RESUME.replace("[5.0, 10.0, 15.0]", "[30.0, 40.0]"), "ext.toml")
    assert run_sweep(extended, out, workers=1, progress=False, figure=False).resumed == 2
    assert not (out / "results.previous.3.csv").exists()


def test_rewritten_table_has_the_umask_mode(tmp_path):
    """results.csv after a resume (rewritten atomically) is 0644 under umask 022."""
    import os
    import stat

    old = os.umask(0o022)
    try:
        path = write(tmp_path, RESUME)
        out = tmp_path / "out"
        run_sweep(path, out, workers=1, max_points=2, progress=False, figure=False)
        run_sweep(path, out, workers=1, max_points=1, progress=False, figure=False)
        for name in ("results.csv", "sweep.json"):
            assert stat.S_IMODE((out / name).stat().st_mode) == 0o644, name
    finally:
        os.umask(old)


def test_parquet_table(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    path = write(tmp_path, RESUME.replace('"gains.alpha" = [0.5, 1.0]', ""))
    result = run_sweep(path, tmp_path / "out", workers=1, progress=False, figure=False,
                       parquet=True)
    assert result.parquet_path == tmp_path / "out" / "results.parquet"
    table = pq.read_table(result.parquet_path).to_pydict()
    assert table["key"] == [r["key"] for r in result.rows]
    assert table["max_abs_error"] == [r["max_abs_error"] for r in result.rows]
    assert table["gains.Lambda"] == [5.0, 10.0, 15.0]
    # without parquet=True nothing depends on whether pyarrow is installed
    again = run_sweep(path, tmp_path / "plain", workers=1, progress=False, figure=False)
    assert again.parquet_path is None and not (tmp_path / "plain" / "results.parquet").exists()


DIVERGING = """
[sweep]
base = "paper-nominal-rfpt"
transient = 0.05
[sweep.set]
duration = 0.2
initial_state = "reference"
[sweep.grid]
"gains.K_c" = [-1e7, 1e7, -1e6]
"""


def test_a_diverging_point_is_recorded_and_the_others_are_intact(tmp_path):
    path = write(tmp_path, DIVERGING)
    result = run_sweep(path, tmp_path / "out", workers=2, progress=False, keep_results=True)
    assert [r["status"] for r in result.rows] == ["completed", "diverged", "completed"]
    bad = result.rows[1]
    assert bad["diverged"] is True and bad["message"].startswith("diverged at t = ")
    assert bad["simulated_time"] < 0.05 and math.isnan(bad["max_abs_error"])
    assert result.best["gains.K_c"] == -1e7
    assert result.complete  # a divergence is a result, not a failure
    spec = load_sweep(path)
    for point, row in zip(spec.points, result.rows, strict=True):
        saved = SimulationResult.load(result.out_dir / row["result_file"])
        assert saved.status == row["status"]
        try:
            single = point.build_scenario().run()
        except DivergenceError as exc:
            single = exc.result
        np.testing.assert_array_equal(saved.e, single.e)
        if row["status"] == "completed":
            assert row["max_abs_error"] == max(single.summary(0.05)["max_abs_error"])
    disk = read_csv(result.table_path)
    assert [r["diverged"] for r in disk] == ["false", "true", "false"]
    # kept results are part of being done: a missing one is computed again
    (result.out_dir / result.rows[2]["result_file"]).unlink()
    again = run_sweep(path, tmp_path / "out", workers=1, progress=False, keep_results=True)
    assert again.run == 1 and again.resumed == 2


def test_a_failing_point_is_recorded_and_run_again_on_resume(tmp_path, monkeypatch):
    path = write(tmp_path, RESUME.replace('"gains.alpha" = [0.5, 1.0]', ""))
    real = sweep_backends.run_point

    def flaky(task):  # as run_point reports an exception of the point
        if task.index == 1:
            return {"status": "failed", "message": "RuntimeError: boom", "joint_names": []}
        return real(task)

    monkeypatch.setattr(sweep_backends, "run_point", flaky)
    result = run_sweep(path, tmp_path / "out", workers=1, progress=False)
    assert [r["status"] for r in result.rows] == ["completed", "failed", "completed"]
    assert result.rows[1]["message"] == "RuntimeError: boom" and not result.complete
    assert math.isnan(result.rows[1]["max_abs_error"]) and result.rows[1]["diverged"] is False
    monkeypatch.undo()
    calls = counting(monkeypatch)
    again = run_sweep(path, tmp_path / "out", workers=1, progress=False)
    assert calls == [1] and again.complete


def test_a_point_that_cannot_be_built_fails_alone(tmp_path):
    # a wrong-sized explicit model is only found when building: that point fails
    text = RESUME.replace('"gains.alpha" = [0.5, 1.0]',
                          '"model.theta" = [[50.0, 175.0, 50.0, 80.0, 400.0], [1.0, 2.0]]')
    result = run_sweep(write(tmp_path, text), tmp_path / "out", workers=1, progress=False,
                       figure=False)
    statuses = [r["status"] for r in result.rows]
    assert statuses == ["completed", "failed"] * 3
    assert "needs 5" in result.rows[1]["message"]


def test_command_line(tmp_path, capsys):
    path = write(tmp_path, RESUME)
    out = tmp_path / "cli"
    assert sweep_main([str(path), "--out", str(out), "--workers", "1", "--max-points", "4"]) == 0
    captured = capsys.readouterr()
    assert "6 points of 'paper-nominal-rfpt' over gains.Lambda, gains.alpha" in captured.out
    assert "2 of 6 points not run yet" in captured.out
    assert "4/6 points done" in captured.err  # the final progress line
    assert sweep_main([str(path), "--out", str(out), "--workers", "1"]) == 0
    captured = capsys.readouterr()
    assert "6/6 points done (4 resumed, 2 run)" in captured.err
    assert "best (lowest max_abs_error after 0.05 s among non-diverged points): point" \
        in captured.out
    assert "gains.Lambda = " in captured.out
    assert sweep_main([str(path), "--out", str(out), "--dry-run"]) == 0
    assert capsys.readouterr().out.count("  point ") == 6
    bad = write(tmp_path, RESUME.replace("transient", "transiant"), "bad.toml")
    assert sweep_main([str(bad), "--out", str(out)]) == 2
    assert "did you mean 'sweep.transient'?" in capsys.readouterr().err
    assert sweep_main([str(path), "--out", str(out), "--executor", "local",
                       "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert sweep_main([str(path)]) == 2  # --out is required


def test_the_adaptive_rfpt_command_has_sweep(tmp_path, capsys):
    from adaptive_rfpt.cli import main

    path = write(tmp_path, RESUME)
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--dry-run"]) == 0
    assert "6 points" in capsys.readouterr().out
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "1",
                 "--max-points", "1", "--no-figure", "-q"]) == 0
    assert len(read_csv(tmp_path / "o" / "results.csv")) == 1
