"""The components' declarations: records, defaults, checks and the generated page."""

import inspect
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.controllers import CONTROLLERS, GainError, RFPTDeformation
from adaptive_rfpt.controllers.adaptive import DECLARATIONS, TUNING_DECLARATIONS
from adaptive_rfpt.controllers.rfpt import DECLARATION as RFPT_DECLARATION
from adaptive_rfpt.controllers.rfpt import RFPT, RFPT_STATE
from adaptive_rfpt.declarations import Component, Setting, SettingError, StateField
from adaptive_rfpt.errors import InputError
from adaptive_rfpt.scenarios import PAPER_GAINS, Scenario, ScenarioError
from adaptive_rfpt.settings_page import PAGE, page

ROOT = Path(__file__).resolve().parents[1]

TOY = Component(
    "toy",
    settings=(
        Setting("rate", np.float64, 2.0, "a rate", unit="1/s", low=0.0, strict=True),
        Setting("count", np.int64, 3, "a count", low=1, high=9, off=-1),
        Setting("mode", np.int64, "b", "a mode", choices=("a", "b")),
        Setting("on", np.bool_, True, "a switch"),
    ),
    state=(StateField("x", np.float64, "a value", reset=np.inf),
           StateField("v", np.int64, "a vector", shape=(4,))),
)


def test_records_follow_the_declaration():
    assert TOY.settings_dtype.names == ("rate", "count", "mode", "on")
    rec = TOY.settings_record({"rate": 0.5, "count": None, "mode": "a"})
    assert rec[0]["rate"] == 0.5 and rec[0]["count"] == -1 and rec[0]["mode"] == 0
    assert TOY.values(rec) == {"rate": 0.5, "count": None, "mode": "a", "on": True}
    state = TOY.state_record()
    assert state[0]["x"] == np.inf and state.dtype["v"].shape == (4,)
    state[0]["x"], state[0]["v"] = 1.0, 7
    TOY.reset(state)
    assert state[0]["x"] == np.inf and not state[0]["v"].any()


@pytest.mark.parametrize("values, match", [
    ({"rate": 0.0}, r"toy\.rate: must be > 0 \[1/s\], got 0\.0"),
    ({"rate": "x"}, r"toy\.rate: must be a number \[1/s\], got the string 'x'"),
    ({"count": 10}, r"toy\.count: must be <= 9, got 10"),
    ({"count": 2.5}, r"toy\.count: must be a whole number, got 2\.5"),
    ({"mode": "B"}, r"toy\.mode: is 'B' \(did you mean 'b'\?\): choose one of a, b"),
    ({"on": 1}, r"toy\.on: must be true or false, got the number 1"),
    ({"rte": 1.0}, r"toy: unknown setting 'rte' \(did you mean 'rate'\?\)"),
    ({"zzz": 1.0}, r"the settings are rate, count, mode, on"),
])
def test_a_check_names_the_key_and_the_problem(values, match):
    with pytest.raises(SettingError, match=match) as info:
        TOY.check(values)
    assert isinstance(info.value, InputError)


def test_a_default_outside_its_range_is_refused_when_declared():
    with pytest.raises(ValueError, match="the default 0"):
        Component("bad", settings=(Setting("x", np.float64, 0.0, "x", low=0.0, strict=True),))


def test_the_rfpt_records_are_its_declarations():
    assert RFPT == RFPT_DECLARATION.settings_dtype
    assert RFPT_STATE == RFPT_DECLARATION.state_dtype
    assert not set(RFPT.names) & set(RFPT_STATE.names)  # settings apart from state
    rfpt = RFPTDeformation()
    assert {k: rfpt.setting(k) for k in RFPT_DECLARATION.keys} == dict(
        RFPT_DECLARATION.defaults)
    with pytest.raises(GainError, match=r"rfpt\.growth: must be > 1"):
        rfpt.with_monitor(growth=1.0)
    other = rfpt.with_monitor(window=None, growth=50.0)
    assert (other.window, other.growth, other.K_c) == (None, 50.0, rfpt.K_c)
    assert rfpt.growth == RFPT_DECLARATION.default("growth")  # frozen: a new one is made
    assert rfpt.window == RFPT_DECLARATION.default("window")


def test_every_factory_default_is_its_declarations():
    defaults = {k: c.default(k) for c in DECLARATIONS for k in c.keys}
    seen = set()
    for controller, factory in CONTROLLERS.items():
        law = TUNING_DECLARATIONS.get(controller)  # a key two laws declare: its law's
        for name, p in inspect.signature(factory).parameters.items():
            if p.default is not inspect.Parameter.empty:
                expected = law.default(name) if law is not None and name in law.keys \
                    else defaults[name]
                assert p.default == expected, (factory.__name__, name)
                seen.add(name)
    assert seen == {"Lambda", "K_D", "alpha", "epsilon", "scaling", "Gamma", "gamma", "K_c",
                    "B_c", "A_c", "bandwidth", "forgetting", "gain_start", "gain_shape",
                    "gain_bound", "gain_floor", "gain_check", "history", "select_every",
                    "tracking", "friction_min_speed"}
    for key in ("K_c", "B_c", "A_c"):
        assert PAPER_GAINS[key] == RFPT_DECLARATION.default(key)


@pytest.mark.parametrize("gains, match", [
    ({"A_c": -1e-8}, r"gains\.A_c: must be > 0"),
    ({"K_c": 0}, r"gains\.K_c: must not be 0"),
    ({"K_c": [1.0, 2.0]}, r"gains\.K_c: must be a number"),
    ({"scaling": 1}, r"gains\.scaling: must be true or false"),
    ({"alpha": -1.0}, r"gains\.alpha: must be > 0 \[1/s\]"),
])
def test_scenario_gains_are_checked_by_the_declarations(gains, match):
    with pytest.raises(ScenarioError, match=match):
        Scenario.from_dict({"name": "x", "gains": {**PAPER_GAINS, **gains}})


def test_scenario_monitor_is_checked_by_the_rfpt_declaration():
    with pytest.raises(ScenarioError, match=r"rfpt_monitor\.fallback: is 'of' \(did you mean "
                                            r"'off'\?\)"):
        Scenario.from_dict({"name": "x", "rfpt_monitor": {"fallback": "of"}})
    with pytest.raises(ScenarioError, match=r"rfpt_monitor\.window: must be >= 2"):
        Scenario.from_dict({"name": "x", "rfpt_monitor": {"window": 1}})


def test_the_committed_settings_page_is_up_to_date():
    committed = (ROOT / PAGE).read_text(encoding="utf-8")
    assert committed == page(), "regenerate it: python -m adaptive_rfpt.settings_page"
    for c in DECLARATIONS:
        for key in c.keys:
            assert f"| {key} | " in committed


def test_a_written_scenario_comments_its_settings_and_reads_back():
    from adaptive_rfpt.scenarios import get_scenario
    from adaptive_rfpt.scenarios.toml_io import loads_scenario, scenario_to_toml

    scenario = get_scenario("paper-lugre-rfpt").replace(rfpt_monitor={"window": 20})
    text = scenario_to_toml(scenario)
    k_c = RFPT_DECLARATION["K_c"]
    assert f"K_c = -10000000.0  # {k_c.doc} [{k_c.unit}]; default -1e7" in text
    assert "window = 20  # the monitor's window" in text and "; default 15" in text
    assert loads_scenario(text) == scenario


def test_required_infinite_and_half_open_settings():
    c = Component("part", settings=(
        Setting("at", np.float64, None, "when", unit="s", low=0.0, required=True),
        Setting("cut", np.float64, 5.0, "a cut-off", low=0.0, strict=True, infinite=True),
        Setting("share", np.float64, 0.5, "a share", low=0.0, high=1.0, strict_high=True),
        Setting("big", np.int64, 1, "a count", low=1, high=10**9),
    ))
    assert c.required == ("at",) and "at" not in c.defaults
    assert c.check({"at": 1.0, "cut": np.inf})["cut"] == np.inf
    with pytest.raises(SettingError, match=r"part: at must be given \(when\)"):
        c.check({})
    with pytest.raises(SettingError, match=r"part\.cut: must be finite, got nan"):
        c.check({"at": 0.0, "cut": np.nan})
    assert c.check({"at": 0.0, "share": 0.0})["share"] == 0.0  # the low bound is allowed
    with pytest.raises(SettingError, match=r"part\.share: must be < 1, got 1\.0"):
        c.check({"at": 0.0, "share": 1.0})
    with pytest.raises(SettingError, match=r"part\.big: must be <= 1000000000, got 1000000001"):
        c.check({"at": 0.0, "big": 10**9 + 1})
    rows = {row[0]: row for row in c.rows()}
    assert rows["at"][1] == "required" and rows["cut"][3] == "> 0; inf allowed"
    assert rows["share"][3] == ">= 0 and < 1" and rows["big"][3] == "whole, >= 1 and <= 1000000000"
    with pytest.raises(ValueError, match="a required setting has no default"):
        Component("bad", settings=(Setting("x", np.float64, 1.0, "x", required=True),))


def test_the_plant_side_records_and_defaults_are_their_declarations():
    from adaptive_rfpt.controllers.acceleration_estimate import DECLARATION as ESTIMATE
    from adaptive_rfpt.controllers.acceleration_estimate import AccelerationEstimator
    from adaptive_rfpt.controllers.safeguard import DECLARATION as SAFEGUARD
    from adaptive_rfpt.controllers.safeguard import SAFEGUARD as SAFEGUARD_RECORD
    from adaptive_rfpt.controllers.safeguard import InertiaSafeguard
    from adaptive_rfpt.simulation import simulate
    from adaptive_rfpt.simulation.loop_settings import LOG, LOOP
    from adaptive_rfpt.simulation.sensors import DECLARATION as SENSOR
    from adaptive_rfpt.simulation.sensors import SensorModel

    # the safeguard's one record: its settings' fields, then its state's
    assert SAFEGUARD_RECORD.names == SAFEGUARD.settings_dtype.names + SAFEGUARD.state_dtype.names
    guard = InertiaSafeguard()
    assert {k: getattr(guard, k) for k in SAFEGUARD.keys} == {
        **SAFEGUARD.defaults, "mu": 0.0}  # mu: none, stored as 0 (off)
    sensor = SensorModel()
    assert {k: getattr(sensor, k) for k in SENSOR.keys} == dict(SENSOR.defaults)
    assert sensor.cutoff == AccelerationEstimator().cutoff == ESTIMATE.default("cutoff")
    # the sensor's and the estimate's settings records (the declared settings, then a
    # run's dt...) apart from their declared state, which reset sets back
    sensor = SensorModel(q_noise=1e-3, delay=2, faults=[{"type": "nan", "start": 0.0}])
    estimator = sensor.estimator
    for part, declaration, run_keys in ((sensor, SENSOR, ("dt", "has_faults")),
                                        (estimator, ESTIMATE, ("dt", "beta"))):
        assert part.settings.dtype.names == declaration.settings_dtype.names + run_keys
        assert part.state.dtype == declaration.state_dtype
        assert not set(part.settings.dtype.names) & set(part.state.dtype.names)
    sensor.reset(1e-3, np.zeros(2), np.zeros(2))
    for _ in range(3):
        sensor.measure(np.ones(2), np.ones(2))
    assert sensor.state[0]["cycle"] == 3 and sensor.state[0]["first"] == 0
    assert sensor.settings[0]["q_noise"] == 1e-3 and sensor.settings[0]["delay"] == 2
    sensor.reset(1e-3, np.zeros(2), np.zeros(2))
    assert sensor.state[0]["cycle"] == 0 and sensor.state[0]["first"] == -1
    assert estimator.state[0]["started"] == False  # noqa: E712 (a NumPy bool)
    scenario = Scenario(name="x")
    for key in ("duration", "dt", "integrator"):
        assert getattr(scenario, key) == LOOP.default(key), key
    assert scenario.log_every == LOG.default("log_every")
    assert scenario.safeguard == {k: SAFEGUARD.default(k) for k in ("relative", "every")}
    signature = inspect.signature(simulate).parameters
    for key in ("dt", "integrator", "divergence_bound"):
        assert signature[key].default == LOOP.default(key), key
    assert signature["log_every"].default == LOG.default("log_every")


@pytest.mark.parametrize("data, match", [
    ({"safeguard": {"relative": 1.0}}, r"safeguard\.relative: must be < 1, got 1\.0"),
    ({"safeguard": {"every": 0}}, r"safeguard\.every: must be >= 1, got 0"),
    ({"sensor": {"cutoff": 0.0}}, r"sensor\.cutoff: must be > 0 \[Hz\], got 0\.0"),
    ({"sensor": {"q_noise": -1.0}}, r"sensor\.q_noise: must be >= 0 \[rad or m\], got -1\.0"),
    ({"sensor": {"faults": [{"type": "nan", "start": -1.0}]}},
     r"sensor\.faults\[0\]\.start: must be >= 0 \[s\], got -1\.0"),
    ({"sensor": {"faults": [{"type": "nan"}]}}, r"sensor\.faults\[0\]\.start: is missing"),
    ({"events": [{"type": "payload", "time": -1.0, "mass": 1.0}]},
     r"events\[0\]\.time: must be >= 0 \[s\], got -1\.0"),
    ({"events": [{"type": "payload", "time": 1.0, "mass": 1.0, "inertia": [1.0, 2.0]}]},
     r"events\[0\]\.inertia: must be 3 principal moments or a 3 x 3 matrix"),
    ({"integrator": "rk5"}, r"integrator: is 'rk5' \(did you mean 'rk4'\?\)"),
    ({"log_every": 0}, r"log_every: must be >= 1, got 0"),
])
def test_scenario_plant_keys_are_checked_by_the_declarations(data, match):
    with pytest.raises(ScenarioError, match=match):
        Scenario.from_dict({"name": "x", **data})


def test_the_domain_objects_check_with_the_same_declarations():
    from adaptive_rfpt.controllers.safeguard import InertiaSafeguard
    from adaptive_rfpt.simulation.events import PayloadChange
    from adaptive_rfpt.simulation.sensors import SensorModel

    with pytest.raises(GainError, match=r"safeguard\.relative: must be < 1, got 1\.0"):
        InertiaSafeguard(relative=1.0)
    with pytest.raises(GainError, match="needs mu > 0 or relative > 0"):
        InertiaSafeguard(relative=None)
    with pytest.raises(SettingError, match=r"sensor\.delay: must be a whole number, got 1\.5"):
        SensorModel(delay=1.5)
    with pytest.raises(ValueError, match=r"sensor fault 0 needs start"):
        SensorModel(faults=[{"type": "nan"}])
    with pytest.raises(ValueError, match=r"payload event inertia must be 3 principal moments"):
        PayloadChange(time=0.0, mass=1.0, inertia=[1.0, 2.0])
