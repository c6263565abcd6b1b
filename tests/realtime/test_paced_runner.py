"""The paced loop on a MuJoCo ur5, on a virtual clock (deterministic: no sleep,
no deadline depends on the machine's load)."""

import ast
import gc
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.controllers import AccelerationEstimator
from adaptive_rfpt.realtime import RealtimeLoop, RobotInterface
from adaptive_rfpt.realtime.adapters import DriverUnavailableError, FrankaRobot, URRobot
from adaptive_rfpt.realtime.mujoco_robot import MuJoCoRobot
from adaptive_rfpt.simulation.plant import effort_limits

T = 1e-3


def _robot(built, clock):
    robot = MuJoCoRobot(built.robot, T, clock=clock)
    qN, dqN, _ = built.trajectory(0.0)
    robot.reset(qN, dqN)
    return robot


def _loop(built, robot, clock):
    return RealtimeLoop(robot, built.controller, built.trajectory, period=T,
                        torque_limit=effort_limits(built.robot), clock=clock,
                        sleep=clock.sleep)


class Wrapped:
    """A robot that passes everything on and can misbehave at one read."""

    def __init__(self, inner, at=None, fault=None):
        self.inner, self.at, self.fault = inner, at, fault
        self.joint_names = inner.joint_names
        self.reads = 0
        self.stopped = 0

    def start(self):
        self.inner.start()

    def read(self, q, dq):
        self.reads += 1
        stamp = self.inner.read(q, dq)
        if self.reads == self.at:
            self.fault(q)
        return stamp

    def send(self, tau):
        self.inner.send(tau)

    def stop(self):
        self.stopped += 1
        self.inner.stop()


def test_a_run_logs_every_cycle_and_its_timing(ur5_built, virtual_clock):
    robot = _robot(ur5_built, virtual_clock)
    assert isinstance(robot, RobotInterface)
    run = _loop(ur5_built, robot, virtual_clock).run(0.2)
    r = run.result
    assert r.status == "completed"
    assert len(r.t) == 200
    np.testing.assert_allclose(r.t, np.arange(200) * T, rtol=0, atol=1e-15)
    np.testing.assert_allclose(r.e, r.qN - r.q, rtol=0, atol=1e-15)
    limit = effort_limits(ur5_built.robot)
    assert np.all(np.abs(r.tau) <= limit)
    assert np.all(np.isfinite(r.theta_hat)) and r.theta_hat.shape == (200, r.theta_hat.shape[1])
    # The reference is the scenario's trajectory at k T.
    qN, dqN, ddqN = ur5_built.trajectory(0.1)
    np.testing.assert_allclose(r.qN[100], qN, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.ddqN[100], ddqN, rtol=0, atol=1e-9)
    timing = run.timing()
    assert timing["cycles"] == 200 and timing["deadline_misses"] == 0
    assert set(timing["latency_us"]) == {"p50", "p99", "p999", "max"}
    assert np.all(run.latency > 0) and np.all(run.latency < T)
    # Reads on the grid: every period is T to within the clock readings' ticks.
    np.testing.assert_allclose(run.period, T, rtol=0, atol=20 * virtual_clock.tick)
    assert np.all(run.sent <= run.deadline)
    np.testing.assert_allclose(run.stamp, np.arange(200) * T, rtol=0, atol=1e-12)
    assert r.metadata["timing"] == timing
    assert gc.isenabled()  # switched off during the run only


def test_the_logged_acceleration_is_the_estimate_from_the_logged_velocities(ur5_built,
                                                                             virtual_clock):
    run = _loop(ur5_built, _robot(ur5_built, virtual_clock), virtual_clock).run(0.1)
    r = run.result
    estimator = AccelerationEstimator()
    estimator.reset(T, r.dq[0], first_sample=True)
    offline = np.array([estimator.update(dq) for dq in r.dq[1:]])
    np.testing.assert_allclose(r.ddq[:-1], offline, rtol=1e-12, atol=1e-9)
    assert np.all(np.isfinite(r.ddq[-1]))  # the last response: the read after the last cycle


def test_tracking_as_in_the_simulation(ur5_scenario, ur5_built, virtual_clock):
    """The same controller on MuJoCo with the estimated acceleration tracks to the
    same order as the simulation of 'run' (Pinocchio plant, exact acceleration):
    within a few mrad, at most ten times the simulation's error (about five
    times measured: the estimate lags by ~1 ms)."""
    run = _loop(ur5_built, _robot(ur5_built, virtual_clock), virtual_clock).run(0.5)
    paced = np.max(np.abs(run.result.e[100:]), axis=0)
    simulated = ur5_scenario.replace(duration=0.5, log_every=1).build().run()
    reference = np.max(np.abs(simulated.e[100:]), axis=0)
    assert np.all(paced < 10.0 * reference + 1e-4), (paced, reference)
    assert paced.max() < 2e-3


def test_the_cycle_allocates_nothing_after_warm_up(ur5_built, virtual_clock):
    marks = [100, 300, 500, 700, 900, 1100]
    current = np.zeros(len(marks), dtype=np.int64)  # kept outside the traced growth

    class Probe(Wrapped):
        def read(self, q, dq):
            self.reads += 1
            if self.reads in marks:
                current[marks.index(self.reads)] = tracemalloc.get_traced_memory()[0]
            return self.inner.read(q, dq)

    robot = Probe(_robot(ur5_built, virtual_clock))
    loop = _loop(ur5_built, robot, virtual_clock)
    tracemalloc.start()
    try:
        loop.run(1.2)
    finally:
        tracemalloc.stop()
    assert np.all(current > 0)
    growth = np.diff(current)  # bytes kept over 200 cycles each
    # A kept object of any size adds >= 16 bytes per cycle, >= 3200 bytes per block:
    # every block stays under half of that. One kept every 10 cycles (a safeguard
    # check) would add >= 320 bytes to every block: most blocks grow by exactly 0.
    # The one-off allocations of a first use (a few hundred bytes, seen up to 358 on
    # a loaded machine with a cold cache) may fall into one or two blocks; below one
    # object's 16 bytes, tracemalloc's own bookkeeping jitters by a few bytes either
    # way (seen: [128, 0, 0, 4, -4]).
    assert np.all(growth < 1600), growth
    assert np.count_nonzero(np.abs(growth) >= 16) <= 2, growth


def test_ctrl_c_stops_the_robot_and_keeps_the_rows_so_far(ur5_built, virtual_clock):
    def interrupt(q):
        raise KeyboardInterrupt

    robot = Wrapped(_robot(ur5_built, virtual_clock), at=52, fault=interrupt)
    run = _loop(ur5_built, robot, virtual_clock).run(0.2)
    # Reads 1-2 are before the clock starts; read 52 is cycle 49's, which would have
    # brought row 48's response: rows 0-47 are kept.
    assert run.interrupted and run.result.status == "interrupted"
    assert len(run.result.t) == 48 and np.all(np.isfinite(run.result.ddq))
    assert robot.stopped == 1
    assert run.timing()["cycles"] == 48


def test_a_torque_that_is_not_finite_stops_the_robot(ur5_built, virtual_clock):
    def corrupt(q):
        q[0] = np.nan

    robot = Wrapped(_robot(ur5_built, virtual_clock), at=33, fault=corrupt)
    run = _loop(ur5_built, robot, virtual_clock).run(0.2)
    assert run.result.status == "diverged" and "not finite" in run.result.message
    assert len(run.result.t) == 30 and np.all(np.isfinite(run.result.tau))
    assert robot.stopped == 1


def test_a_late_read_finds_the_robot_moved_on(ur5_built, virtual_clock):
    robot = _robot(ur5_built, virtual_clock)
    q, dq = np.zeros(6), np.zeros(6)
    robot.start()
    t0 = robot.read(q, dq)
    virtual_clock.now += 5.5 * T
    assert robot.read(q, dq) - t0 == pytest.approx(5 * T)
    assert robot.periods == 5


def test_bad_robots_are_refused(ur5_built):
    with pytest.raises(TypeError, match="RobotInterface"):
        RealtimeLoop(object(), ur5_built.controller, ur5_built.trajectory, period=T)
    robot = _robot(ur5_built, lambda: 0.0)
    robot.joint_names = robot.joint_names[:5]
    with pytest.raises(ValueError, match="5 joints"):
        RealtimeLoop(robot, ur5_built.controller, ur5_built.trajectory, period=T)


@pytest.mark.parametrize("adapter, modules, package", [
    (URRobot, ("rtde_control", "rtde_receive"), "ur-rtde"),
    (FrankaRobot, ("pylibfranka",), "pylibfranka")])
def test_a_missing_driver_names_the_package(adapter, modules, package, monkeypatch):
    for module in modules:
        monkeypatch.setitem(sys.modules, module, None)  # import fails
    with pytest.raises(DriverUnavailableError, match=f"pip install {package}"):
        adapter("192.168.1.2", [f"j{i}" for i in range(6)])


def test_only_the_cli_imports_the_realtime_package():
    package = Path(__file__).resolve().parents[2] / "adaptive_rfpt"
    for path in package.rglob("*.py"):
        rel = path.relative_to(package).parts
        if rel[0] in ("realtime", "cli"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any("realtime" in name for name in names), path


def test_a_log_too_large_is_refused_before_the_robot_starts(ur5_built, virtual_clock):
    from adaptive_rfpt.budget import RunBudgetError

    robot = Wrapped(_robot(ur5_built, virtual_clock))
    with pytest.raises(RunBudgetError, match="cycles"):
        _loop(ur5_built, robot, virtual_clock).run(1e9)
    assert robot.reads == 0 and robot.stopped == 0
