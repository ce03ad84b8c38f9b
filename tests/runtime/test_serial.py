"""SerialWalkerIO against a pseudo-terminal pair whose far end plays the FriWalk's board
(thesis §3.1: rear-wheel encoders, brakes, bracelets, motors; the odometry of §3.2)."""

import numpy as np
import pytest
from runtime_serial_device import DeviceEmulator

from sharewalk.contract import Command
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


class FakePort:
    """A serial.Serial-like port answering each request with the next of ``answers``
    (``{n}`` is the request number); records what was written."""

    def __init__(self, answers, block=None):
        self.answers, self.written, self.block = list(answers), [], block
        self.requests = 0

    def write(self, data):
        self.written.append(data)
        if data.startswith(b"R "):
            self.requests = int(data.split()[1])
        return len(data)

    def flush(self):  # (tcdrain: waits for the whole transmission, unbounded)
        raise AssertionError("flush() must not be called")

    def read_until(self, end):
        if self.block is not None:
            self.block.wait(2.0)
        if not self.answers:
            return b""
        return self.answers.pop(0).format(n=self.requests).encode("ascii") + b"\n"

    def reset_input_buffer(self):
        pass

    def close(self):
        pass


@pytest.mark.parametrize("ack, words", [("nan", "ack= is not an integer"), ("inf", "ack= is not an integer"),
                                        ("1.5", "ack= is not an integer"), ("x", "ack= is not an integer")])
def test_a_malformed_sequence_number_is_a_walker_fault(ack, words):
    from sharewalk.runtime import WalkerFault

    io = SerialWalkerIO(FakePort([f"S r={{n}} t=0.1 ack={ack} enc_r=0 enc_l=0"]), vehicle="braked")
    with pytest.raises(WalkerFault, match=words):
        io.read()


def test_commands_are_not_flushed_and_the_default_link_fits_the_period():
    """A write is bounded by write_timeout_s (no flush, which waits unbounded for the
    transmission); at the default speed a period's request, ~80-byte state line and
    command take under half the 7 ms period (§3.2), which 115200 bit/s cannot do."""
    port = FakePort(["S r={n} t=0.1 ack=0 enc_r=0 enc_l=0"])
    io = SerialWalkerIO(port, vehicle="front_steering")
    cmd = Command(authority=np.full(1, 0.123456789), omega=np.full(1, -0.123456789), actuators={
        "steer_mode": np.ones(1), "steer_rate": np.full(1, 1.23456789), "steer_torque": np.full(1, 0.5),
        "steer_current_limit": np.full(1, 2.5), "bracelet": np.ones(1)})
    io.write(cmd)  # FakePort.flush would raise
    state = b"S r=123456 t=1234.567 ack=123456 enc_r=-1234567 enc_l=-1234567 phi=-0.123456 phi_rate=-1.234567\n"
    per_period = len(b"R 123456\n") + len(state) + len(port.written[-1])
    baud = SerialParams().baudrate
    assert 10 * per_period / baud < 0.0035
    assert 10 * per_period / 115200 > 0.007


def test_a_release_from_another_thread_waits_for_the_exchange_in_progress():
    """The runtime's watchdog releasing while the loop thread waits for an answer: the
    X line goes out after the read's answer, never in the middle of the exchange."""
    import threading
    import time

    block = threading.Event()
    port = FakePort(["S r={n} t=0.1 ack=0 enc_r=0 enc_l=0", "K"], block=block)
    io = SerialWalkerIO(port, vehicle="braked", params=SerialParams(answer_timeout_s=2.0))
    reader = threading.Thread(target=io.read)
    reader.start()
    time.sleep(0.05)
    releaser = threading.Thread(target=io.release)
    releaser.start()
    time.sleep(0.05)
    assert port.written == [b"R 1\n"]  # the release waits
    block.set()
    reader.join(2.0)
    releaser.join(2.0)
    assert port.written == [b"R 1\n", b"X\n"]
