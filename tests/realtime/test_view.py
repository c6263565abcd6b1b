"""The live view of a paced run: the state block the cycle writes, the frames a
viewer shows from it, its failures (the run goes on) and its shutdown."""

import multiprocessing
import os
import signal
import threading
import tracemalloc

import numpy as np
import pytest

from adaptive_rfpt.realtime import RealtimeLoop
from adaptive_rfpt.realtime.mujoco_robot import MuJoCoRobot
from adaptive_rfpt.realtime.state_buffer import StateBuffer, publish_state
from adaptive_rfpt.realtime.view import LiveView, push_frames
from adaptive_rfpt.simulation.plant import effort_limits

T = 1e-3


class Sink:
    """A test double of the viewer: keeps every frame; fails at frame ``fail_at``."""

    url = "test://sink"

    def __init__(self, fail_at=None):
        self.frames, self.fail_at, self.closed = [], fail_at, 0

    def display(self, q, qN):
        if len(self.frames) + 1 == self.fail_at:
            raise RuntimeError("the viewer went away")
        self.frames.append((q.copy(), qN.copy()))

    def close(self):
        self.closed += 1


class Passing:
    """A MuJoCo robot behind a double that calls ``hook(reads)`` before each read."""

    def __init__(self, built, clock, hook):
        self.inner, self.hook, self.reads = _mujoco(built, clock), hook, 0
        self.joint_names = self.inner.joint_names

    def start(self):
        self.inner.start()

    def read(self, q, dq):
        self.reads += 1
        self.hook(self.reads)
        return self.inner.read(q, dq)

    def send(self, tau):
        self.inner.send(tau)

    def stop(self):
        self.inner.stop()


def _mujoco(built, clock):
    robot = MuJoCoRobot(built.robot, T, clock=clock)
    qN, dqN, _ = built.trajectory(0.0)
    robot.reset(qN, dqN)
    return robot


def _loop(built, clock, view, robot=None):
    robot = _mujoco(built, clock) if robot is None else robot
    return RealtimeLoop(robot, built.controller, built.trajectory, period=T,
                        torque_limit=effort_limits(built.robot), clock=clock,
                        sleep=clock.sleep, view=view)


def _no_view_left():
    return not [t for t in threading.enumerate() if t.name == "live-view"] and \
        not multiprocessing.active_children()


def test_the_block_holds_the_last_complete_write():
    buffer = StateBuffer(3)
    q, qN = np.zeros(3), np.zeros(3)
    assert buffer.snapshot(q, qN) is None  # nothing written yet
    publish_state(buffer.block, 0.25, np.array([1.0, 2.0, 3.0]), np.array([4.0, 5.0, 6.0]))
    buffer.publish(0.5, np.array([7.0, 8.0, 9.0]), np.array([0.1, 0.2, 0.3]))
    seq, t = buffer.snapshot(q, qN)
    assert buffer.writes == 2 and seq == 4 and t == 0.5
    np.testing.assert_array_equal(q, [7.0, 8.0, 9.0])
    np.testing.assert_array_equal(qN, [0.1, 0.2, 0.3])
    # A process mapping the same shared array sees the same block.
    np.testing.assert_array_equal(StateBuffer(3, buffer.shared).block, buffer.block)
    buffer.block[0] += 1.0  # a write under way: no state is whole
    assert buffer.snapshot(q, qN, tries=5) is None


def test_push_frames_shows_each_new_state_once_at_its_rate():
    buffer, sink = StateBuffer(2), Sink()
    ticks = iter(range(4))

    def wait(seconds):  # four frame periods; a new state in the first two
        k = next(ticks)
        if k < 2:
            buffer.publish(k, np.full(2, float(k)), np.zeros(2))
        return k == 3

    frames, error = push_frames(buffer, sink.display, 50.0, wait)
    assert error is None and frames == 2  # the third and fourth frame: nothing new
    np.testing.assert_array_equal([q for q, _ in sink.frames], [[0.0, 0.0], [1.0, 1.0]])


def test_the_viewer_shows_the_cycles_states(ur5_built, virtual_clock):
    sink = Sink()
    view = LiveView(lambda: sink, 6, rate=2000.0, thread=True)
    run = _loop(ur5_built, virtual_clock, view).run(0.5)
    report = run.result.metadata["view"]
    assert report == {"host": "thread", "rate_hz": 2000.0, "url": "test://sink",
                      "frames": len(sink.frames), "error": None}
    assert len(sink.frames) >= 3 and sink.closed == 1
    r = run.result
    for q, qN in sink.frames[1:]:  # after the warm-up's frame: a logged row, q and qN
        row = np.flatnonzero(np.all(r.q == q, axis=1))
        assert row.size == 1, q
        np.testing.assert_array_equal(r.qN[row[0]], qN)
    assert _no_view_left()


def test_a_viewer_that_fails_is_reported_and_the_run_goes_on(ur5_built, virtual_clock):
    sink = Sink(fail_at=3)
    view = LiveView(lambda: sink, 6, rate=2000.0, thread=True)
    run = _loop(ur5_built, virtual_clock, view).run(0.3)
    assert run.result.status == "completed" and len(run.result.t) == 300
    report = run.result.metadata["view"]
    assert report["frames"] == 2 and report["error"] == "RuntimeError: the viewer went away"
    assert sink.closed == 1


def test_a_viewer_that_cannot_start_is_reported(ur5_built, virtual_clock):
    def no_server():
        raise OSError("port 7000 is taken")

    run = _loop(ur5_built, virtual_clock, LiveView(no_server, 6, thread=True)).run(0.1)
    assert run.result.status == "completed" and len(run.result.t) == 100
    assert run.result.metadata["view"]["error"] == "OSError: port 7000 is taken"
    assert run.result.metadata["view"]["frames"] == 0


def test_ctrl_c_stops_the_loop_and_the_viewer(ur5_built, virtual_clock):
    sink = Sink()
    view = LiveView(lambda: sink, 6, rate=2000.0, thread=True)

    def interrupt(reads):
        if reads == 152:
            raise KeyboardInterrupt

    robot = Passing(ur5_built, virtual_clock, interrupt)
    run = _loop(ur5_built, virtual_clock, view, robot=robot).run(1.0)
    assert run.interrupted and len(run.result.t) == 148
    assert sink.closed == 1 and run.result.metadata["view"]["error"] is None
    assert _no_view_left()


def test_bad_views_are_refused(ur5_built):
    with pytest.raises(ValueError, match="rate"):
        LiveView(Sink, 6, rate=0.0)
    robot = MuJoCoRobot(ur5_built.robot, T)
    with pytest.raises(ValueError, match="view shows 7 joints"):
        RealtimeLoop(robot, ur5_built.controller, ur5_built.trajectory, period=T,
                     view=LiveView(Sink, 7))


@pytest.mark.slow  # the viewer process imports Pinocchio and Meshcat, starts a server
def test_meshcat_view_process_frames_arrive_and_the_cycle_allocates_nothing(ur5_built,
                                                                            virtual_clock):
    """The viewer process on a Meshcat server of its own on 127.0.0.1: every frame
    it counts was acknowledged by the server; a Ctrl-C that reaches it does not
    end it (the loop does); the loop's process keeps no memory per cycle with the
    view on (the viewer allocates in its own process); both processes are gone
    after the run."""
    framing = np.array([ur5_built.trajectory(t)[0] for t in np.linspace(0.0, 1.0, 5)])
    urls = []

    def ctrl_c_reaches_the_viewer(url):  # the terminal sends it to the process group
        urls.append(url)
        os.kill(view.pid, signal.SIGINT)

    view = LiveView.meshcat(ur5_built.robot, framing, rate=200.0,
                            on_url=ctrl_c_reaches_the_viewer)
    marks = [300, 500, 700, 900, 1100]
    current = np.zeros(len(marks), dtype=np.int64)

    def probe(reads):
        if reads in marks:
            current[marks.index(reads)] = tracemalloc.get_traced_memory()[0]

    loop = _loop(ur5_built, virtual_clock, view, robot=Passing(ur5_built, virtual_clock, probe))
    tracemalloc.start()
    try:
        run = loop.run(1.2)
    finally:
        tracemalloc.stop()
    report = run.result.metadata["view"]
    assert report["host"] == "process" and report["error"] is None, report
    assert report["frames"] >= 1 and urls == [report["url"]]
    assert report["url"].startswith("http://127.0.0.1:")
    growth = np.diff(current)  # as in test_paced_runner: no object kept per cycle
    assert np.all(current > 0)
    assert np.all(growth < 1600), growth
    assert np.count_nonzero(np.abs(growth) >= 16) <= 1, growth
    assert _no_view_left()
