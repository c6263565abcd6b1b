"""Scheduling settings of the paced loop: checked, applied, refused with the fix,
undone. The operating system's calls are replaced by a recording double (the
tests need neither root nor a real-time kernel, and change nothing)."""

import errno
import os
import re

import pytest

from adaptive_rfpt.realtime import RealtimeLoop
from adaptive_rfpt.realtime import scheduling as scheduling_module
from adaptive_rfpt.realtime.mujoco_robot import MuJoCoRobot
from adaptive_rfpt.realtime.scheduling import Scheduling, SchedulingError

T = 1e-3
CPUS = sorted(os.sched_getaffinity(0))


class FakeOS:
    """The thread's policy, priority, CPUs and locked memory, as the calls leave them."""

    def __init__(self, refuse_priority=False, refuse_lock=False):
        self.policy, self.priority, self.cpus, self.locked = os.SCHED_OTHER, 0, set(CPUS), False
        self.refuse_priority, self.refuse_lock = refuse_priority, refuse_lock

    def install(self, monkeypatch):
        fake = self

        class Libc:
            def mlockall(self, flags):
                assert flags == scheduling_module.MCL_CURRENT | scheduling_module.MCL_FUTURE
                if fake.refuse_lock:
                    return -1
                fake.locked = True
                return 0

            def munlockall(self):
                fake.locked = False
                return 0

        monkeypatch.setattr(os, "sched_getscheduler", lambda pid: self.policy)
        monkeypatch.setattr(os, "sched_getparam", lambda pid: os.sched_param(self.priority))
        monkeypatch.setattr(os, "sched_setscheduler", self.set_scheduler)
        monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(self.cpus))
        monkeypatch.setattr(os, "sched_setaffinity", self.set_affinity)
        monkeypatch.setattr(scheduling_module, "_libc", Libc)
        monkeypatch.setattr(scheduling_module.ctypes, "get_errno", lambda: errno.ENOMEM)

    def set_scheduler(self, pid, policy, param):
        if self.refuse_priority and policy == os.SCHED_FIFO:
            raise PermissionError(errno.EPERM, "Operation not permitted")
        self.policy, self.priority = policy, param.sched_priority

    def set_affinity(self, pid, cpus):
        self.cpus = set(cpus)

    @property
    def state(self):
        return self.policy, self.priority, tuple(sorted(self.cpus)), self.locked


@pytest.mark.parametrize("priority", [0, 100, True, 2.5])
def test_a_priority_outside_sched_fifo_is_refused(priority):
    with pytest.raises(SchedulingError, match="priority"):
        Scheduling(priority=priority)


def test_a_cpu_not_allowed_is_refused_naming_the_allowed_ones():
    with pytest.raises(SchedulingError, match=re.escape(f"choose one of {CPUS}")):
        Scheduling(cpu=max(CPUS) + 1000)


def test_apply_sets_everything_and_undo_restores_it(monkeypatch):
    fake = FakeOS()
    fake.install(monkeypatch)
    before = fake.state
    settings = Scheduling(priority=80, cpu=CPUS[-1])
    assert settings.locks_memory  # by default with a priority
    applied, undo = settings.apply()
    assert applied == {"policy": "SCHED_FIFO", "priority": 80, "cpus": [CPUS[-1]],
                       "memory_locked": True}
    assert fake.state == (os.SCHED_FIFO, 80, (CPUS[-1],), True)
    undo()
    assert fake.state == before
    undo()  # twice is harmless
    assert fake.state == before


def test_a_refused_priority_names_the_capability_and_the_fix_and_leaves_nothing(monkeypatch):
    fake = FakeOS(refuse_priority=True)
    fake.install(monkeypatch)
    before = fake.state
    with pytest.raises(SchedulingError) as caught:
        Scheduling(priority=50, cpu=CPUS[0]).apply()
    message = str(caught.value)
    assert "SCHED_FIFO priority 50 was refused (Operation not permitted)" in message
    for fix in ("CAP_SYS_NICE", "setcap cap_sys_nice+ep", "rtprio"):
        assert fix in message
    assert fake.state == before  # the CPU and the memory lock were undone
    with pytest.raises(SchedulingError, match="CAP_SYS_NICE"):
        Scheduling(priority=50).check()


def test_refused_memory_locking_is_reported_and_the_rest_applied(monkeypatch):
    fake = FakeOS(refuse_lock=True)
    fake.install(monkeypatch)
    applied, undo = Scheduling(priority=10).apply()
    assert applied["policy"] == "SCHED_FIFO" and applied["memory_locked"] is False
    assert "mlockall refused" in applied["memory_lock_error"]
    assert "RLIMIT_MEMLOCK" in applied["memory_lock_error"]
    undo()
    assert fake.policy == os.SCHED_OTHER


def test_check_locks_no_memory(monkeypatch):
    fake = FakeOS()
    fake.install(monkeypatch)
    locks = []
    monkeypatch.setattr(Scheduling, "_lock_memory", staticmethod(lambda: locks.append(1)))
    Scheduling(priority=10).check()
    assert locks == [] and fake.state[0] == os.SCHED_OTHER


def test_the_loop_applies_the_settings_for_its_cycles_only(ur5_built, virtual_clock,
                                                          monkeypatch):
    fake = FakeOS()
    fake.install(monkeypatch)
    during = []
    robot = MuJoCoRobot(ur5_built.robot, T, clock=virtual_clock)
    qN, dqN, _ = ur5_built.trajectory(0.0)
    robot.reset(qN, dqN)
    send = robot.send

    def recording_send(tau):
        during.append(fake.state)
        send(tau)

    robot.send = recording_send
    loop = RealtimeLoop(robot, ur5_built.controller, ur5_built.trajectory, period=T,
                        clock=virtual_clock, sleep=virtual_clock.sleep,
                        scheduling=Scheduling(priority=70, cpu=CPUS[0]))
    run = loop.run(0.05)
    assert set(during) == {(os.SCHED_FIFO, 70, (CPUS[0],), True)} and len(during) == 50
    assert fake.state == (os.SCHED_OTHER, 0, tuple(CPUS), False)
    assert run.result.metadata["scheduling"]["policy"] == "SCHED_FIFO"
    assert run.result.metadata["pacing"] == {"spin_us": 200.0, "spin_only": False}


def test_a_refused_priority_stops_the_loop_before_the_robot_starts(ur5_built, monkeypatch):
    FakeOS(refuse_priority=True).install(monkeypatch)
    started = []
    robot = MuJoCoRobot(ur5_built.robot, T)
    robot.start = lambda: started.append(1)
    loop = RealtimeLoop(robot, ur5_built.controller, ur5_built.trajectory, period=T,
                        scheduling=Scheduling(priority=70))
    with pytest.raises(SchedulingError, match="CAP_SYS_NICE"):
        loop.run(0.05)
    assert started == []
