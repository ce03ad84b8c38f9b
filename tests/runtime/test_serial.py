"""SerialWalkerIO against a pseudo-terminal pair whose far end plays the FriWalk's board
(thesis §3.1: rear-wheel encoders, brakes, bracelets, motors; the odometry of §3.2)."""

import numpy as np
import pytest
from runtime_serial_device import DeviceEmulator

from sharewalk.runtime import Runtime, RuntimeParams, SerialParams, SerialWalkerIO
from sharewalk.runtime.serial import format_command, parse_fields
from sharewalk.sim.scenario import load_scenario

SCENARIOS = "scenarios"
# generous limits: the emulator is a Python thread on a shared machine
LOOSE = RuntimeParams(read_timeout_s=1.0, stale_limit_s=1.0)


@pytest.fixture(scope="module")
def braked():
    return load_scenario(f"{SCENARIOS}/demo_lab_guidance.toml")


@pytest.fixture(scope="module")
def diff_drive():
    return load_scenario(f"{SCENARIOS}/simulated_passivity_lab.toml")


def start(scenario, timeout=0.5, **kw):
    dev = DeviceEmulator(scenario, **kw)
    dev.start()
    io = SerialWalkerIO(dev.port_name, vehicle=scenario.walker.name, pose=scenario.pose,
                        geometry=scenario.walker.geometry,
                        params=SerialParams(answer_timeout_s=timeout, write_timeout_s=0.5))
    return dev, io


def test_command_line_round_trip():
    from sharewalk.contract import Command

    cmd = Command(authority=np.array([1.0]), omega=np.array([0.25]), actuators={"brake": np.array([-1.0])})
    line = format_command(7, cmd).decode()
    assert line == "C 7 authority=1.0 omega=0.25 brake=-1.0\n"
    assert parse_fields(line.split()[2:], line) == {"authority": "1.0", "omega": "0.25", "brake": "-1.0"}


@pytest.mark.slow
def test_braked_walker_over_serial_follows_the_plant(braked):
    """A braking-haptic run through the serial line: the odometry pose tracks the plant's
    true pose (encoder quantization only), the commands reach the board, and the runtime's
    release reaches it too."""
    dev, io = start(braked)
    try:
        rt = Runtime(braked.controller, io, braked.path, LOOSE)
        ticks = [rt.step() for _ in range(200)]
        assert not rt.released, rt.reason
        truth = dev.io.pose
        assert abs(ticks[-1].x - truth[0]) < 0.01 and abs(ticks[-1].y - truth[1]) < 0.01
        assert ticks[-1].x > ticks[0].x + 0.5  # the walker moved (about 1 m/s for 1 s)
        assert io.acknowledged() == 199  # the 200th is confirmed by the next read
        rt.release("done", fault=False)  # (waits for the board's K: every line before was handled)
        assert dev.releases == 1 and dev.io.released
        assert len(dev.commands) == 200 and set(dev.commands[-1].actuators) == {"brake", "bracelet"}
        assert any(c.actuators["brake"][0] != 0 or c.actuators["bracelet"][0] != 0 for c in dev.commands)
    finally:
        io.close()
        dev.stop()


def test_localization_line_resets_the_pose(diff_drive):
    dev, io = start(diff_drive, loc_every=1)
    try:
        rt = Runtime(diff_drive.controller, io, diff_drive.path, LOOSE)
        for _ in range(20):
            tick = rt.step()
        assert not rt.released, rt.reason
        assert (tick.x, tick.y, tick.theta) == pytest.approx(dev.io.pose, abs=1e-12)
        assert tick.v > 0.5  # the odometry's speed over the board's clock
    finally:
        io.close()
        dev.stop()


@pytest.mark.parametrize("mode, timeout, words", [
    ("silent", 0.05, "did not answer within 50 ms"),
    ("partial", 0.05, "partial line"),
    ("garbage", 0.5, "malformed line"),
    ("error", 0.5, "overcurrent on the right rear motor"),
    ("sequence", 0.5, "out-of-sequence"),
    ("drop", 0.5, "dropped writes"),
])
def test_device_faults_release_the_walker(braked, mode, timeout, words):
    """From read 6 on the board misbehaves: the runtime releases in that very period (the
    sixth step), names the fault, and the release line reaches the board."""
    dev, io = start(braked, timeout=timeout, mode=mode, after=5)
    try:
        rt = Runtime(braked.controller, io, braked.path, LOOSE)
        ticks = [rt.step() for _ in range(5)]
        assert not rt.released and not any(t.released for t in ticks)
        last = rt.step()
        if mode == "drop":  # the sixth write is dropped: seen at the seventh read
            assert not last.released
            last = rt.step()
        assert last.released and rt.fault is not None and words in rt.fault
        assert last.authority == 0.0 and all(v == 0.0 for v in last.actuators.values())
        assert dev.releases == 1  # the release line reached the board (a silent one still listens)
    finally:
        io.close()
        dev.stop()
