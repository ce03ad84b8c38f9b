"""The runtime's loop and watchdog: the simulator's trajectory on a simulated clock, and
every injected fault ending in a released walker within one period."""

import dataclasses
import threading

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


def test_frozen_clock_releases_at_the_stale_limit(demo):
    """The read repeats itself (clock too) from read 5: the IO's clock last advanced at
    read 4; the release comes at the first read past stale_limit_s (21 ms = 3 periods)."""
    rt, inner, ticks = faulty_step(demo, "frozen", at=5)
    assert rt.fault.startswith("stale read: the IO's clock stayed at 0.028 s")
    assert len(ticks) == 9 and inner.released  # reads 5-7 within 21 ms, read 8 past it


def test_frozen_values_with_a_running_clock_release(demo):
    rt, inner, ticks = faulty_step(demo, "frozen", at=5, freeze_clock=False)
    assert rt.fault.startswith("frozen read: every value unchanged for 56.0 ms")
    assert len(ticks) == 5 + 8 + 1 - 1 and inner.released  # 8 periods = 56 ms > 50 ms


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


def test_runtime_set_path_restarts_the_strategy_on_the_new_path(demo, passivity):
    """A new destination (the tablet's): the strategy built for the new path by the
    scenario's controller_for takes over from the next period, the walker kept."""
    clock, io = simulated(demo)
    rt = runtime(demo, io, clock)
    for _ in range(20):
        rt.step()
        clock.advance(demo.settings.dt)
    new_path = passivity.path
    io.set_path(new_path)
    rt.set_path(new_path, demo.controller_for(new_path))
    tick = rt.step()
    assert not rt.released and rt.path is new_path
    proj = new_path.project(np.array([tick.x]), np.array([tick.y]))
    assert tick.l_y_m == pytest.approx(float(proj.l_y[0]), abs=1e-6)


def test_realtime_late_read_releases_in_that_period(demo):
    """In wall-clock time: read 10 comes 30 ms late (> read_timeout_s, 21 ms); the tenth
    period releases the walker, the report names it."""
    io = FaultyWalkerIO(SimulatedWalkerIO.from_scenario(demo), "late", at=10, count=1, late_s=0.03)
    rt = Runtime(demo.controller, io, demo.path)
    report = rt.run(1.0)
    assert report.fault.startswith("late read: ") and report.periods == 11 and io.io.released
    assert report.released and report.reason == report.fault
