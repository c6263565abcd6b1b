"""Sweep files: axes, points, keys and validation messages. No runs."""

from __future__ import annotations

import pytest

from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.sweeps import SweepFileError, load_sweep, loads_sweep, point_key

BASE = '[sweep]\nbase = "paper-nominal-rfpt"\n'


def sweep(text: str, **kwargs):
    return loads_sweep(BASE + text, source="my-sweep.toml", **kwargs)


def error(text: str, *, base: str = BASE) -> str:
    with pytest.raises(SweepFileError) as info:
        loads_sweep(base + text, source="my-sweep.toml")
    message = str(info.value)
    assert message.startswith("my-sweep.toml"), message  # names the file
    return message


def test_grid_is_a_cartesian_product_last_axis_fastest():
    spec = sweep('[sweep.grid]\n"gains.Lambda" = [5.0, 10.0]\n'
                 '"gains.K_c" = { start = -1e7, stop = -1e5, num = 3, scale = "log" }\n')
    assert [axis.path for axis in spec.grid] == ["gains.Lambda", "gains.K_c"]
    assert spec.grid[1].values == (-1e7, -1e6, -1e5) and spec.grid[1].log
    assert [tuple(p.params.values()) for p in spec.points] == [
        (5.0, -1e7), (5.0, -1e6), (5.0, -1e5), (10.0, -1e7), (10.0, -1e6), (10.0, -1e5)]
    assert [p.index for p in spec.points] == list(range(6))
    p = spec.points[4]
    assert p.scenario["gains"]["Lambda"] == 10.0 and p.scenario["gains"]["K_c"] == -1e6
    # the rest of the scenario is the base's
    base = get_scenario("paper-nominal-rfpt").to_dict()
    assert {k: v for k, v in p.scenario.items() if k != "gains"} == \
        {k: v for k, v in base.items() if k != "gains"}
    assert p.scenario["gains"]["K_D"] == base["gains"]["K_D"]


def test_ranges_lists_tables_and_steps():
    spec = sweep('[sweep.grid]\nlog_every = { start = 1, stop = 10, step = 3 }\n'
                 '[sweep.grid.gains]\nLambda = { start = 5.0, stop = 20.0, num = 4 }\n')
    assert spec.grid[0].values == (1, 4, 7, 10)
    assert all(isinstance(v, int) for v in spec.grid[0].values)
    assert spec.grid[1].path == "gains.Lambda"  # a TOML sub-table reads as a dotted path
    assert spec.grid[1].values == (5.0, 10.0, 15.0, 20.0)
    assert len(spec.points) == 16


def test_random_samples_are_seeded_and_shared_by_every_grid_point():
    text = ('seed = 7\n[sweep.grid]\n"gains.Lambda" = [5.0, 10.0]\n[sweep.random]\nsamples = 3\n'
            '"model.mass_scale" = { distribution = "uniform", low = 0.5, high = 2.0 }\n'
            '"gains.A_c" = { distribution = "log-uniform", low = 1e-9, high = 1e-7 }\n')
    spec = sweep(text)
    assert len(spec.points) == 6
    draws = [(p.params["model.mass_scale"], p.params["gains.A_c"]) for p in spec.points]
    assert draws[:3] == draws[3:]  # the same draws for each grid point
    assert all(0.5 <= m <= 2.0 and 1e-9 <= a <= 1e-7 for m, a in draws)
    assert len(set(draws[:3])) == 3
    again = sweep(text)
    assert [p.key for p in again.points] == [p.key for p in spec.points]
    other = sweep(text.replace("seed = 7", "seed = 8"))
    assert [p.params for p in other.points] != [p.params for p in spec.points]


def test_set_model_kinds_and_list_indices():
    spec = sweep('transient = 0.5\n[sweep.set]\nduration = 1.0\n"gains.K_D" = 50.0\n'
                 '[[sweep.set.disturbances]]\ntype = "lugre"\njoints = ["cart"]\n'
                 '[sweep.grid]\n"model.mass_scale" = [0.8, 1.2]\n'
                 '"disturbances.0.Fc" = [10.0, 20.0]\n')
    p = spec.points[3]
    assert p.scenario["duration"] == 1.0 and p.scenario["gains"]["K_D"] == 50.0
    # model.mass_scale replaces the base's model.parameters (one kind of model)
    assert p.scenario["model"] == {"mass_scale": 1.2}
    assert p.scenario["disturbances"] == [{"type": "lugre", "joints": ["cart"], "Fc": 20.0}]


def test_initial_state_paths_turn_reference_into_a_table():
    spec = sweep('[sweep.set]\ninitial_state = "reference"\n'
                 '[sweep.grid]\n"initial_state.q" = [[0.0, 0.1, 0.0], [0.0, 0.2, 0.0]]\n')
    assert [p.scenario["initial_state"] for p in spec.points] == [
        {"q": [0.0, 0.1, 0.0]}, {"q": [0.0, 0.2, 0.0]}]


def test_keys_depend_on_the_run_not_on_names():
    a = get_scenario("paper-nominal").to_dict()
    b = dict(a, name="other", description="renamed")
    assert point_key(a, 2.0) == point_key(b, 2.0)
    assert point_key(a, 2.0) != point_key(a, 1.0)
    assert point_key(a, 2.0) != point_key(dict(a, duration=5.0), 2.0)
    assert len(point_key(a, 2.0)) == 16


def test_duplicate_points_are_run_once():
    spec = sweep('[sweep.grid]\n"gains.Lambda" = [5.0, 5.0, 10.0]\n')
    assert len(spec.points) == 2 and spec.duplicates == 1


def test_no_axes_is_the_base_alone():
    spec = sweep("")
    assert len(spec.points) == 1 and spec.points[0].params == {}
    assert spec.metrics[0] == "max_abs_error" and spec.objective == "max_abs_error"


def test_base_file_and_inline_scenario(tmp_path):
    (tmp_path / "scen").mkdir()
    (tmp_path / "scen" / "base.toml").write_text(
        'name = "short"\nduration = 0.5\n[robot]\nname = "cart_beam_hamper"\n')
    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text('[sweep]\nbase = "scen/base.toml"\ntransient = 0.1\n'
                          '[sweep.grid]\n"gains.Lambda" = [5.0]\n')
    spec = load_sweep(sweep_file)
    assert spec.name == "s" and spec.base.name == "short" and spec.base.duration == 0.5
    inline = loads_sweep('[sweep]\ntransient = 0.1\n[scenario]\nname = "inline"\n'
                         'duration = 0.5\n', source="x.toml")
    assert inline.base.name == "inline" and len(inline.points) == 1


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("transiant = 1.0\n", "sweep.transiant: unknown key (did you mean 'sweep.transient'?)"),
        ('[sweep.grid]\n"gains.Lambda" = { start = 1.0, stop = 2.0, nun = 3 }\n',
         "(did you mean 'sweep.grid.\"gains.Lambda\".num'?)"),
        ('[sweep.random]\nsampels = 2\n',
         "sweep.random.sampels: unknown key (did you mean 'sweep.random.samples'?)"),
        ('metrics = ["max_abs_eror"]\n', "(did you mean 'max_abs_error'?)"),
    ],
)
def test_unknown_keys_with_did_you_mean(text, expected):
    assert expected in error(text)


def test_unknown_top_level_table():
    message = error("", base='[swep]\nbase = "paper-nominal"\n')
    assert "swep: unknown key (did you mean 'sweep'?)" in message


@pytest.mark.parametrize(
    ("grid", "expected"),
    [
        ('{ start = 1.0, stop = 2.0, num = 0 }', "num: must be >= 1, got 0"),
        ('{ start = 1.0, stop = 2.0 }', "needs exactly one of num"),
        ('{ start = 1.0, num = 3 }', "stop: is missing"),
        ('{ start = 1.0, stop = 2.0, num = 3, step = 0.5 }', "needs exactly one of num"),
        ('{ start = 1.0, stop = 2.0, step = -0.5 }', "never gets from 1.0 to 2.0"),
        ('{ start = -1.0, stop = 2.0, num = 3, scale = "log" }', "of the same sign"),
        ('{ start = 1.0, stop = 2.0, num = 3, scale = "exp" }', "choose 'linear' or 'log'"),
        ('{ start = "a", stop = 2.0, num = 3 }', "start: must be a number"),
        ('[]', "is an empty array"),
        ('5.0', "must be an array of values or a range table"),
    ],
)
def test_bad_ranges(grid, expected):
    message = error(f'[sweep.grid]\n"gains.Lambda" = {grid}\n')
    assert expected in message and "gains.Lambda" in message


@pytest.mark.parametrize(
    ("axis", "expected"),
    [
        ('{ distribution = "unifrom", low = 1.0, high = 2.0 }', "(did you mean 'uniform'?)"),
        ('{ distribution = "uniform", low = 2.0, high = 1.0 }', "needs low < high"),
        ('{ distribution = "normal", mean = 1.0, std = 0.0 }', "std: must be > 0"),
        ('{ distribution = "normal", mean = 1.0 }', "std: is missing"),
        ('{ low = 1.0, high = 2.0 }', "distribution: is missing"),
        ('{ distribution = "choice", values = [] }', "must be a non-empty array"),
    ],
)
def test_bad_distributions(axis, expected):
    assert expected in error(f'[sweep.random]\nsamples = 2\n"gains.Lambda" = {axis}\n')


def test_unknown_dotted_paths():
    message = error('[sweep.grid]\n"gain.Lambda" = [5.0]\n')
    assert "'gain.Lambda'" in message and "(did you mean 'gains'?)" in message
    message = error('[sweep.grid]\n"gains.Lamda" = [5.0]\n')  # caught by the scenario check
    assert "gains.Lamda: unknown key (did you mean 'gains.Lambda'?)" in message
    assert "sweep point 0" in message
    message = error('[sweep.grid]\n"disturbances.0.Fc" = [5.0]\n')  # no disturbance there
    assert "disturbances has 0 entries" in message
    message = error('[sweep.grid]\n"duration.x" = [5.0]\n')
    assert "'duration.x'" in message and "not a table" in message
    assert "does not change the run" in error('[sweep.grid]\nname = ["a", "b"]\n')


def test_bad_values_are_caught_before_any_run():
    message = error('[sweep.grid]\n"gains.Lambda" = [5.0, -1.0]\n')
    assert "sweep point 1: gains.Lambda = -1.0" in message
    assert "gains.Lambda: must be > 0 [1/s], got -1.0" in message
    assert "controller" in error('[sweep.grid]\ncontroller = ["modified-slotine-lee"]\n')
    assert "not shorter than the duration" in error(
        'transient = 2.0\n[sweep.grid]\nduration = [1.0, 5.0]\n')


def test_other_mistakes():
    assert "sweep.base: is 'paper-nominall' (did you mean 'paper-nominal'?)" in error(
        "", base='[sweep]\nbase = "paper-nominall"\n')
    assert "sweep.base: is missing" in error("", base="[sweep]\n")
    assert "both given" in error("[scenario]\nname = 'x'\n")
    assert "samples: is missing" in error(
        '[sweep.random]\n"gains.Lambda" = { distribution = "uniform", low = 1.0, high = 2.0 }\n')
    assert "is also the axis 'gains.Lambda' of [sweep.grid]" in error(
        '[sweep.grid]\n"gains.Lambda" = [1.0]\n[sweep.random]\nsamples = 2\n'
        '"gains.Lambda" = { distribution = "uniform", low = 1.0, high = 2.0 }\n')
    assert "overlaps" in error('[sweep.grid]\ngains = [{}]\n"gains.Lambda" = [1.0]\n')
    assert "is both in [sweep.set] and [sweep.grid]" in error(
        '[sweep.set]\n"gains.Lambda" = 2.0\n[sweep.grid]\n"gains.Lambda" = [1.0]\n')
    assert "not among sweep.metrics" in error('metrics = ["rms_error"]\n')
    assert "invalid TOML" in error("[sweep.grid\n")
    with pytest.raises(SweepFileError, match="sweep file not found"):
        load_sweep("/nonexistent/sweep.toml")


def test_the_example_sweep_file_is_valid():
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "sweep_gains.toml"
    spec = load_sweep(path)
    assert len(spec.points) == 18 and spec.base.name == "paper-lugre-rfpt"
    assert all(p.scenario["duration"] == 5.0 for p in spec.points)


def test_progress_on_a_terminal_and_elsewhere():
    import io

    from adaptive_rfpt.sweeps.sweep_progress import SweepProgress, format_duration

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    tty = Terminal()
    progress = SweepProgress(10, 4, 6, stream=tty, label="s", resumed_diverged=1)
    progress.update("completed")
    progress.update("failed")
    assert "\rs: 6/10 points, 4 resumed, 1 diverged, 1 failed, about " in tty.getvalue()
    progress.close()
    assert tty.getvalue().endswith(
        "s: 6/10 points done (4 resumed, 2 run), 1 diverged, 1 failed in "
        f"{format_duration(progress.elapsed)}\n")
    log = io.StringIO()
    quiet = SweepProgress(3, 0, 3, stream=log, label="s")
    quiet.update("diverged")
    assert log.getvalue() == ""  # not a terminal: only the final line
    quiet.close("1 points left")
    assert log.getvalue().startswith("s: 1/3 points done (0 resumed, 1 run), 1 diverged")
    assert log.getvalue().count("\n") == 1
    assert format_duration(5) == "5.0 s" and format_duration(125) == "2 min 05 s"
    assert format_duration(7300) == "2 h 01 min" and format_duration(float("nan")) == "?"
