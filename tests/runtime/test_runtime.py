"""The runtime's loop and watchdog: the simulator's trajectory on a simulated clock, and
every injected fault ending in a released walker (issue 17): in the fault's period for a
read that raises, is non-finite or late, a bad command or a failed write; at the next
read for a dropped write; within one period of the limit for a stale or frozen read
(those are faults only once they last stale_limit_s or frozen_limit_s); and, from the
watchdog thread, within its poll of read_timeout_s for a read that never returns."""

import dataclasses
import os
import signal
import threading
import time

import numpy as np
import pytest

from sharewalk.contract import Command
from sharewalk.runtime import (
    FaultyWalkerIO,
    Runtime,
    RuntimeParams,
    SimClock,
    SimulatedWalkerIO,
    drive_scenario,
)
from sharewalk.sim.scenario import load_scenario, simulate

SCENARIOS = "scenarios"


@pytest.fixture(scope="module")
def demo():
    return load_scenario(f"{SCENARIOS}/demo_lab_guidance.toml")  # braking + haptic, 100 ms actuation delay


@pytest.fixture(scope="module")
def stiffness():
    return load_scenario(f"{SCENARIOS}/variable_stiffness_section_7_5.toml")


@pytest.fixture(scope="module")
def passivity():
    return load_scenario(f"{SCENARIOS}/simulated_passivity_lab.toml")


def short(scenario, seconds):
    return scenario.replace(settings=dataclasses.replace(scenario.settings, duration=seconds))


def simulated(scenario, **kw):
    clock = SimClock()
    io = SimulatedWalkerIO.from_scenario(scenario, clock=clock)
    return clock, io


def runtime(scenario, io, clock, **params):
    p = RuntimeParams(period_s=scenario.settings.dt, **params)
    return Runtime(scenario.controller, io, scenario.path, p, clock=clock, sleep=clock.sleep)


def faulty_step(scenario, fault, at=5, **kw):
    """Steps by hand on a simulated clock (one period each) with a fault from read ``at``;
    returns the ticks up to and including the release."""
    clock, inner = simulated(scenario)
    io = FaultyWalkerIO(inner, fault, at=at, sleep=clock.sleep, **kw)
    rt = runtime(scenario, io, clock)
    ticks = []
    for _ in range(at + 10):
        ticks.append(rt.step())
        if rt.released:
            break
        clock.advance(scenario.settings.dt)
    return rt, inner, ticks


# ---------------------------------------------------------------- the simulator's trajectory
@pytest.mark.slow
@pytest.mark.parametrize("name, seconds", [("demo", 8.0), ("stiffness", 6.0), ("passivity", 60.0)])
def test_simulated_clock_gives_the_simulators_trajectory(request, name, seconds):
    """The same controller object, plant and user stepped by the runtime on a simulated
    clock give `simulate`'s trajectory (batch 1, same seed) to 1e-9: braking with the
    100 ms actuation delay of §5.3.2 and the bracelets' 55 ms lag (§3.1), variable
    stiffness (§7.5) and simulated passivity (Table 6.2, which ends on a table's edge:
    the simulated walker's collision ends the run at the simulator's step)."""
    sc = short(request.getfixturevalue(name), seconds)
    res = simulate(sc, batch=1)
    report, ticks, _ = drive_scenario(sc)
    moving = [t for t in ticks if not t.released]
    assert len(moving) == len(res.log["t"])
    for key in ("x", "y", "theta"):
        assert np.max(np.abs(np.array([getattr(t, key) for t in moving]) - res.log[key][:, 0])) <= 1e-9
    # the log's authority is the applied one: the commands' after the plant's actuation delay
    d = sc.settings.delay_steps
    sent = np.array([t.authority for t in moving])
    applied = np.concatenate([np.zeros(d), sent[:len(sent) - d]])
    assert np.max(np.abs(applied - res.log["authority"][:, 0])) <= 1e-9 and sent.max() == 1.0
    assert np.max(np.abs(np.array([t.l_y_m for t in moving]) - res.log["l_y"][:, 0])) <= 1e-9
    if name == "passivity":
        assert report.reason.startswith("walker stopped: the walker touched an obstacle") and report.fault is None
        assert not res.metrics["completed"]
    else:
        assert report.reason == "duration"
    assert report.released


def test_delay_belongs_to_the_simulated_plant(demo):
    """The runtime writes each command at once; the simulated walker holds it for the
    scenario's 14-step actuation delay (100 ms at 7 ms, §5.3.2) before its brakes act."""
    clock, io = simulated(demo)
    assert io.delay_steps == 14
    brake = Command(authority=np.ones(1), omega=np.zeros(1), actuators={"brake": np.ones(1)})
    io.read()
    io.write(brake)
    turn = []
    for _ in range(16):
        clock.advance(demo.settings.dt)
        io.read()
        turn.append(float(io.motion.omega[0]) * demo.walker.geometry.semi_axle / float(io.motion.v[0]))
    assert turn[13] != pytest.approx(1.0)
    assert turn[14] == pytest.approx(1.0) and turn[15] == pytest.approx(1.0)  # (5.1): about the blocked left wheel


def test_release_frees_the_simulated_walker(demo):
    clock, io = simulated(demo)
    io.read()
    io.write(Command(authority=np.ones(1), omega=np.zeros(1), actuators={"brake": np.ones(1), "bracelet": -np.ones(1)}))
    for _ in range(20):  # past the delay and the bracelets' lag: engaged
        clock.advance(demo.settings.dt)
        io.read()
    assert float(io.devices["bracelet"].state[0]) == -1.0 and float(io.devices["brake"].state[0]) == 1.0
    io.release()
    clock.advance(demo.settings.dt)
    io.read()
    assert float(io.devices["brake"].state[0]) == 0.0  # at once: the commands in flight are dropped
    for _ in range(8):  # the bracelets stop after their lag (55 ms, §3.1)
        clock.advance(demo.settings.dt)
        io.read()
    assert float(io.devices["bracelet"].state[0]) == 0.0
    assert float(io.motion.omega[0]) != pytest.approx(float(io.motion.v[0]) / demo.walker.geometry.semi_axle)


def test_set_path_keeps_the_walker(demo, passivity):
    clock, io = simulated(demo)
    for _ in range(50):
        io.read()
        clock.advance(demo.settings.dt)
    before = io.pose
    io.set_path(passivity.path)
    assert io.pose == before and io.user.path is passivity.path
    clock.advance(demo.settings.dt)
    io.read()
    assert io.pose != before


# ---------------------------------------------------------------- the watchdog
@pytest.mark.parametrize("fault, words", [
    ("exception", "read failed: InjectedFault"),
    ("nan", "non-finite read: x"),
    ("inf", "non-finite read: x"),
    ("write_error", "write failed: InjectedFault"),
])
def test_instant_faults_release_in_their_period(demo, fault, words):
    rt, inner, ticks = faulty_step(demo, fault, at=5)
    assert len(ticks) == 6 and ticks[-1].released and not any(t.released for t in ticks[:-1])
    assert rt.fault.startswith(words) and inner.released
    assert ticks[-1].authority == 0.0 and set(ticks[-1].actuators.values()) == {0.0}


def test_late_read_releases_in_its_period(demo):
    rt, inner, ticks = faulty_step(demo, "late", at=5, late_s=0.03)  # > read_timeout_s = 21 ms
    assert len(ticks) == 6 and ticks[-1].released and rt.fault.startswith("late read: 30.0 ms")
    rt2, _, ticks2 = faulty_step(demo, "late", at=5, late_s=0.01)  # late, within the limit
    assert not rt2.released and len(ticks2) == 15


def test_dropped_write_is_seen_at_the_next_read(demo):
    rt, inner, ticks = faulty_step(demo, "drop", at=5)
    # the sixth write is dropped; the seventh read finds it unconfirmed and releases
    assert len(ticks) == 7 and ticks[-1].released
    assert rt.fault == "dropped writes: the walker confirmed 5 of 6 commands"


def test_frozen_clock_releases_within_one_period_of_the_stale_limit(demo):
    """The read repeats itself (clock too) from read 5: the IO's clock last advanced at
    read 4 (t = 28 ms); the release comes at the first read past stale_limit_s (21 ms =
    3 periods): read 8, 4 periods after the fault, 1 period past the limit."""
    rt, inner, ticks = faulty_step(demo, "frozen", at=5)
    assert rt.fault.startswith("stale read: the IO's clock stayed at 0.028 s for 28.0 ms")
    assert len(ticks) == 9 and inner.released  # reads 5-7 within 21 ms, read 8 past it
    dt, limit = demo.settings.dt, rt.params.stale_limit_s
    stale_for = (len(ticks) - 5) * dt  # since read 4, the last that advanced
    assert limit < stale_for <= limit + dt + 1e-12


def test_frozen_values_with_a_running_clock_release_within_one_period_of_the_limit(demo):
    rt, inner, ticks = faulty_step(demo, "frozen", at=5, freeze_clock=False)
    assert rt.fault.startswith("frozen read: every value unchanged for 56.0 ms")
    assert len(ticks) == 5 + 8 + 1 - 1 and inner.released  # 8 periods = 56 ms > 50 ms
    dt, limit = demo.settings.dt, rt.params.frozen_limit_s
    assert limit < 8 * dt <= limit + dt


def test_a_still_walker_is_not_frozen(demo):
    """A walker standing still reports the same values for ever: not a fault."""
    from sharewalk.users.speed import ConstantSpeed
    from sharewalk.users.user import SimulatedUser

    still = demo.replace(user=SimulatedUser(demo.path, ConstantSpeed(mean=0.0), demo.user.steering))
    clock, io = simulated(still)
    rt = runtime(still, io, clock)
    for _ in range(30):
        rt.step()
        clock.advance(still.settings.dt)
    assert not rt.released


class BadController:
    """The scenario's strategy with its command spoiled from step ``at`` on."""

    def __init__(self, inner, at, spoil):
        self.inner, self.at, self.spoil, self.k = inner, at, spoil, 0

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def init(self, batch, observation=None):
        return self.inner.init(batch, observation)

    def step(self, state, obs, dt):
        state, cmd = self.inner.step(state, obs, dt)
        self.k += 1
        return state, (self.spoil(cmd) if self.k > self.at else cmd)


class Recorder(SimulatedWalkerIO):
    def write(self, command):
        self.seen = [*getattr(self, "seen", []), command]
        super().write(command)


@pytest.mark.parametrize("spoil, words", [
    (lambda c: dataclasses.replace(c, authority=np.full(1, np.nan)), "authority is not finite"),
    (lambda c: dataclasses.replace(c, authority=np.full(1, 1.5)), "authority 1.5 outside [0, 1]"),
    (lambda c: dataclasses.replace(c, actuators={**c.actuators, "brake": np.full(1, 0.5)}), "brake = 0.5, expected"),
    (lambda c: dataclasses.replace(c, actuators={**c.actuators, "bracelet": np.full(1, np.inf)}),
     "actuator bracelet is not finite"),
    (lambda c: dataclasses.replace(c, omega=np.full(1, 50.0)), "|omega| 50 rad/s > max_omega"),
])
def test_bad_commands_never_reach_write(demo, spoil, words):
    clock = SimClock()
    io = Recorder(demo.walker, demo.user, demo.pose, dt=demo.settings.dt, seed=demo.seed, clock=clock)
    rt = Runtime(BadController(demo.controller, 3, spoil), io, demo.path, RuntimeParams(), clock=clock,
                 sleep=clock.sleep)
    for _ in range(6):
        tick = rt.step()
        if rt.released:
            break
        clock.advance(0.007)
    assert tick.released and tick.period == 3 and words in rt.fault
    assert len(io.seen) == 3 and io.released  # the spoiled fourth command was not written


def test_controller_exception_releases(demo):
    def boom(c):
        raise ZeroDivisionError("spoiled")
    clock, io = simulated(demo)
    rt = Runtime(BadController(demo.controller, 2, boom), io, demo.path, clock=clock, sleep=clock.sleep)
    ticks = [rt.step() for _ in range(3)]
    assert ticks[-1].released and rt.fault == "controller failed: ZeroDivisionError: spoiled" and io.released


def test_deadline_misses_in_a_row_release():
    """A controller that takes three periods per step on a simulated clock: every period
    misses its deadline; the N-th in a row (RuntimeParams.max_consecutive_misses) releases."""
    sc = load_scenario(f"{SCENARIOS}/demo_lab_guidance.toml")
    clock, io = simulated(sc)

    def slow(c):
        clock.advance(3 * 0.007)
        return c
    rt = Runtime(BadController(sc.controller, 0, slow), io, sc.path, RuntimeParams(max_consecutive_misses=4,
                 read_timeout_s=1.0, stale_limit_s=1.0), clock=clock, sleep=clock.sleep)
    report = rt.run(10.0)
    assert report.reason == "deadline misses: 4 in a row" and report.deadline_misses == 4 and io.released
    assert report.periods == 4


def test_on_tick_exception_releases_and_is_reported(demo):
    clock, io = simulated(demo)
    rt = runtime(demo, io, clock)
    calls = []

    def on_tick(tick):
        calls.append(tick)
        if len(calls) == 3:
            raise KeyError("display")
    report = rt.run(5.0, on_tick=on_tick)
    assert report.fault == "on_tick failed: KeyError: 'display'" and report.released and io.released
    assert report.periods == 3


@pytest.mark.slow
def test_run_ends_on_stop_event_and_arrival(demo):
    clock, io = simulated(demo)
    rt = runtime(demo, io, clock)
    stop = threading.Event()

    def on_tick(tick):
        if tick.period == 9:
            stop.set()
    report = rt.run(None, stop=stop, on_tick=on_tick)
    assert report.reason == "stopped" and report.periods == 10 and report.fault is None and io.released
    report, ticks, _ = drive_scenario(demo)  # 60 s: the walker reaches the end of the path first
    assert report.reason == "arrived" and report.arrived and ticks[-1].arrived
    assert ticks[-1].s_m >= demo.path.length - 1e-9


@pytest.mark.slow
def test_realtime_pacing_and_speed(demo):
    """0.3 s of walker time in real time at speed 2 (0.15 s of wall time): the periods come
    every 3.5 ms and the walker's time is the wall time times 2."""
    report, _, io = drive_scenario(demo, realtime=True, duration_s=0.3, speed=2.0)
    assert report.reason == "duration" and report.periods == 43
    assert 0.13 < report.wall_time_s < 0.6
    assert io.t == pytest.approx(0.3, abs=0.03)
    assert report.jitter_median_s < 0.0035


def test_speed_needs_a_simulated_walker(demo):
    class Plain:
        vehicle, actuators, has_steering_column = "braked", ("brake", "bracelet"), False

        def read(self):
            raise AssertionError

        def acknowledged(self):
            return None

        def write(self, c):
            pass

        def release(self):
            pass

        def close(self):
            pass
    rt = Runtime(demo.controller, Plain(), demo.path)
    with pytest.raises(ValueError, match="needs a simulated walker"):
        rt.run(1.0, speed=2.0)


def test_a_walker_lacking_the_strategys_devices_is_refused(demo, passivity):
    clock, io = simulated(passivity)  # diff_drive: no brakes
    with pytest.raises(ValueError, match=r"drives \['brake'\]"):
        Runtime(demo.controller, io, demo.path)


def test_the_ios_are_walker_ios(demo):
    from sharewalk.runtime import WalkerIO
    from sharewalk.runtime.serial import SerialWalkerIO

    clock, io = simulated(demo)
    assert isinstance(io, WalkerIO) and isinstance(FaultyWalkerIO(io, "nan"), WalkerIO)
    assert isinstance(SerialWalkerIO(object(), vehicle="braked"), WalkerIO)
    assert io.vehicle == "braked" and io.actuators == ("brake", "bracelet")


def test_realtime_late_read_releases_in_that_period(demo):
    """In wall-clock time: read 10 comes 30 ms late (> read_timeout_s, 21 ms); the tenth
    period releases the walker, the report names it."""
    io = FaultyWalkerIO(SimulatedWalkerIO.from_scenario(demo), "late", at=10, count=1, late_s=0.03)
    rt = Runtime(demo.controller, io, demo.path)
    report = rt.run(1.0)
    assert report.fault.startswith("late read: ") and report.periods == 11 and io.io.released
    assert report.released and report.reason == report.fault


# ---------------------------------------------------------------- the watchdog thread (issue 17 review, item 1)
class Blocking:
    """A sleep for FaultyWalkerIO("late"): blocks up to its time, until ``unblock`` is set;
    records when the block began."""

    def __init__(self):
        self.unblock, self.began = threading.Event(), []

    def __call__(self, seconds):
        self.began.append(time.monotonic())
        self.unblock.wait(seconds)


class ReleaseClock(SimulatedWalkerIO):
    """A simulated walker that records when it was released (wall clock)."""

    def release(self):
        self.released_at = getattr(self, "released_at", time.monotonic())
        super().release()


def blocking_run(demo, block_s=2.0, at=5):
    sleep = Blocking()
    inner = ReleaseClock.from_scenario(demo)
    io = FaultyWalkerIO(inner, "late", at=at, count=1, late_s=block_s, sleep=sleep)
    return Runtime(demo.controller, io, demo.path, RuntimeParams.for_scenario(demo)), io, inner, sleep


def wait_until(predicate, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.002)
    return predicate()


def test_a_read_that_hangs_is_released_by_the_watchdog_thread(demo):
    """Read 5 blocks (2 s): the watchdog thread releases the walker once it has lasted
    read_timeout_s (21 ms), within its poll; the hung period's command is never written."""
    rt, io, inner, sleep = blocking_run(demo)
    reports = []
    loop = threading.Thread(target=lambda: reports.append(rt.run(5.0)))
    loop.start()
    try:
        assert wait_until(lambda: sleep.began and getattr(inner, "released_at", None), 1.0)
        after = inner.released_at - sleep.began[0]
        assert rt.params.read_timeout_s < after < rt.params.read_timeout_s + demo.settings.dt + 0.03, after
        writes = io.forwarded
    finally:
        sleep.unblock.set()
        loop.join(5.0)
    assert reports[0].fault.startswith("late read: no answer after") and "watchdog thread" in reports[0].fault
    assert io.forwarded == writes == 5  # reads 0-4 wrote; the late read's period wrote nothing


def test_a_signal_during_a_hung_read_releases_at_once_and_is_the_reason(demo):
    """In the main thread: SIGINT while read 5 blocks releases the walker at once (the
    watchdog thread hears it through the wakeup fd), and the report names the signal."""
    rt, io, inner, sleep = blocking_run(demo, at=2)
    rt.params = RuntimeParams.for_scenario(demo, read_timeout_s=5.0)  # only the signal may release
    sent = []

    def interrupt():
        assert wait_until(lambda: sleep.began, 2.0)
        time.sleep(0.05)
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)
        wait_until(lambda: getattr(inner, "released_at", None), 1.0)
        sleep.unblock.set()

    helper = threading.Thread(target=interrupt)
    helper.start()
    try:
        report = rt.run(5.0)
    finally:
        sleep.unblock.set()
        helper.join(5.0)
    assert report.reason == "signal SIGINT" and report.fault is None and report.released
    assert 0.0 <= inner.released_at - sent[0] < 0.03
    assert io.forwarded == 2


def test_a_second_signal_raises_keyboard_interrupt(demo):
    rt, io, inner, sleep = blocking_run(demo, at=2)
    rt.params = RuntimeParams.for_scenario(demo, read_timeout_s=5.0)

    def interrupt():
        assert wait_until(lambda: sleep.began, 2.0)
        os.kill(os.getpid(), signal.SIGTERM)
        wait_until(lambda: getattr(inner, "released_at", None), 1.0)
        os.kill(os.getpid(), signal.SIGINT)

    helper = threading.Thread(target=interrupt)
    helper.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            rt.run(5.0)
    finally:
        sleep.unblock.set()
        helper.join(5.0)
    assert rt.released and rt.reason == "signal SIGTERM" and inner.released and io.forwarded == 2
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handlers restored


def test_a_stop_during_the_wait_writes_nothing_more(demo):
    """The stop event set while the loop waits for the next deadline: that period is not
    run (no further command is written)."""
    clock = SimClock()
    io = SimulatedWalkerIO.from_scenario(demo, clock=clock)
    stop = threading.Event()

    def sleep(dt):
        clock.sleep(dt)
        if rt._k == 3:  # while waiting for period 3, after three periods
            stop.set()
    rt = Runtime(demo.controller, io, demo.path, RuntimeParams.for_scenario(demo), clock=clock, sleep=sleep)
    report = rt.run(5.0, stop=stop)
    assert report.reason == "stopped" and io.writes == 3 and report.periods == 3


def test_a_release_from_another_thread_waits_for_the_plant_step(demo):
    """SimulatedWalkerIO.release from another thread during a plant step (between the
    actuation delay queue's length check and its pop): it waits for the step, which
    then ends without an error (an IndexError if release cleared the queue mid-step)."""
    from collections import deque

    clock, io = simulated(demo)
    in_step = threading.Event()

    class SlowQueue(deque):
        def popleft(self):
            in_step.set()
            time.sleep(0.05)  # after the length check: the window a release from another thread would hit
            return super().popleft()

    io.read()  # (the plant's clock starts at its first read)
    io._delay = SlowQueue([io.passive] * io.delay_steps)  # full: this step pops one
    clock.advance(demo.settings.dt)
    errors = []

    def read():
        try:
            io.read()
        except Exception as exc:
            errors.append(exc)
    reader = threading.Thread(target=read)
    reader.start()
    assert in_step.wait(2.0)
    io.release()
    reader.join(2.0)
    assert errors == [] and io.released and len(io._delay) == 0


# ---------------------------------------------------------------- review items 2, 6, 7, 13
def test_params_follow_the_scenarios_period(demo):
    slow = demo.replace(settings=dataclasses.replace(demo.settings, dt=0.02))
    p = RuntimeParams.for_scenario(slow)
    assert p.period_s == 0.02 and p.goal_tolerance == demo.settings.goal_tolerance
    assert RuntimeParams.for_scenario(slow, max_consecutive_misses=3).max_consecutive_misses == 3
    report, ticks, _ = drive_scenario(short(slow, 0.2))
    assert report.period_s == 0.02 and len(ticks) == 10


class PlainIO:
    """A walker IO with nothing simulated (no time scale, no person, no pose)."""

    vehicle, actuators, has_steering_column = "braked", ("brake", "bracelet"), False

    def __init__(self, inner):
        self.inner = inner

    def read(self):
        return self.inner.read()

    def write(self, command):
        self.inner.write(command)

    def acknowledged(self):
        return None

    def release(self):
        self.inner.release()

    def close(self):
        pass


def test_faulty_io_offers_only_what_the_inner_io_offers(demo):
    from sharewalk.runtime import SimulatedPerson, SimulatedTime

    plain = FaultyWalkerIO(PlainIO(SimulatedWalkerIO.from_scenario(demo)), "nan", at=1000)
    assert not isinstance(plain, SimulatedTime) and not isinstance(plain, SimulatedPerson)
    assert not hasattr(plain, "set_path")
    with pytest.raises(AttributeError):
        plain.pose  # noqa: B018
    rt = Runtime(demo.controller, plain, demo.path, RuntimeParams.for_scenario(demo))
    report = rt.run(0.05)  # a real walker's IO wrapped: runs (set_time_scale is not called)
    assert report.reason == "duration" and report.periods == 8
    clock, io = simulated(demo)
    sim = FaultyWalkerIO(io, "nan", at=1000)
    assert isinstance(sim, SimulatedTime) and isinstance(sim, SimulatedPerson) and isinstance(sim, FaultyWalkerIO)
    assert sim.pose == io.pose and sim.has_steering_column is False
    sim.set_time_scale(2.0)
    assert io.time_scale == 2.0


def test_frozen_from_the_first_read_counts_only_what_it_injects(demo):
    clock, io = simulated(demo)
    faulty = FaultyWalkerIO(io, "frozen", at=0, count=2)
    first = faulty.read()
    assert faulty.injected == 0  # nothing to repeat yet: a good read
    clock.advance(demo.settings.dt)
    assert faulty.read() is first and faulty.injected == 1
    faulty.read()
    clock.advance(demo.settings.dt)
    assert faulty.injected == 2 and faulty.read() is not first


def test_timing_records_are_bounded():
    from sharewalk.runtime.core import Samples

    s = Samples(size=4)
    for v in [5.0, 1.0, 2.0, 3.0, 4.0, 0.5]:
        s.append(v)
    assert len(s) == 4 and s.count == 6 and list(s) == [2.0, 3.0, 4.0, 0.5]
    assert s.max == 5.0 and s.min == 0.5  # over the whole run


def test_report_maxima_cover_the_whole_run(demo, monkeypatch):
    import sharewalk.runtime.core as core

    monkeypatch.setattr(core, "STATS_WINDOW", 8)
    clock, io = simulated(demo)
    rt = runtime(demo, io, clock)
    assert rt.periods_s._a.size == 8
    rt.latencies.append(0.004)  # an early late wake-up, then ten on time
    for _ in range(10):
        rt.latencies.append(0.0)
    report = rt.report()
    assert report.latency_max_s == 0.004 and report.latency_p99_s == 0.0


@pytest.mark.parametrize("change, words", [
    ({"steer_current_limit": 20.0}, "steer_current_limit = 20 outside [0, 10]"),
    ({"steer_current_limit": -0.5}, "steer_current_limit = -0.5 outside [0, 10]"),
    ({"steer_rate": -100.0}, "|steer_rate| = 100 > 50"),
    ({"steer_mode": 0.5}, "steer_mode = 0.5, expected one of [0.0, 1.0]"),
    ({"steer_torque": [1.0, 2.0]}, "actuator steer_torque is not one number"),
])
def test_the_precomputed_command_rules(stiffness, change, words):
    """Each actuator's bound (ACTUATOR_BOUNDS, RuntimeParams' limits) checked on scalars."""
    clock, io = simulated(stiffness)
    rt = runtime(stiffness, io, clock)
    ok = {"steer_mode": 1.0, "steer_rate": 1.0, "steer_torque": 0.5, "steer_current_limit": 2.0, "bracelet": 0.0}
    good = Command(authority=np.ones(1), omega=np.zeros(1), actuators={k: np.full(1, v) for k, v in ok.items()})
    rt._check(good)
    bad = dataclasses.replace(good, actuators={**good.actuators, **{k: np.atleast_1d(np.asarray(v, dtype=float))
                                                                   for k, v in change.items()}})
    from sharewalk.runtime.core import _Stop

    with pytest.raises(_Stop):
        rt._check(bad)
    assert words in rt.fault and io.released
