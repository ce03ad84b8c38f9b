"""A hardware :class:`~sharewalk.runtime.core.WalkerIO`: a FriWalk-like walker on a serial line.

The FriWalk of thesis §3.1 has encoders on the rear wheels (Figure 3.7, the odometry of
§3.2), rear motors used as brakes or to propel it (chapters 5 and 6), motorized front
steering with steering encoders (chapter 7) and two vibrating bracelets (§5.4). Here its
low-level board (a microcontroller with the drivers) speaks a small line protocol:
ASCII lines ending in ``\\n``, a verb and space-separated ``key=value`` fields, SI units.

Host to walker:

``R <n>``
    read request number ``n``; the walker answers with one state line.
``C <seq> authority=<a> omega=<rad/s> [curvature=<1/m>] <actuator>=<value> ...``
    a command, numbered ``seq`` from 1; the actuators are the vehicle's (``brake``,
    ``bracelet`` in {-1, 0, 1}; ``motor_right``, ``motor_left`` [rad/s]; ``steer_mode``,
    ``steer_rate`` [rad/s], ``steer_torque`` [N m], ``steer_current_limit`` [A]). No
    answer: the walker applies it at once and confirms it in its next state line.
``X``
    release: authority 0, brakes released, motors passive, bracelets off; the walker
    answers ``K``. The board must also release by itself when no command arrives for
    a few periods (its own watchdog: a host that dies leaves nothing engaged).

Walker to host:

``S r=<n> t=<s> ack=<seq> enc_r=<ticks> enc_l=<ticks> [phi=<rad> phi_rate=<rad/s>] [loc=<x>,<y>,<theta>]``
    the state at the walker's clock ``t`` [s]: the answer to ``R <n>``, the last command
    applied (``ack``: how dropped commands are detected, :meth:`SerialWalkerIO.acknowledged`),
    the cumulative encoder counts of the right and left rear wheels, the virtual steering
    angle and rate (front-steering walkers), and a pose from the localization [m, m, rad]
    when it has one (the EKF of §3.2 fusing the camera's landmarks).
``E <message>``
    the board's own fault: the read raises, the runtime releases the walker.

The pose is the odometry of §3.2, integrated here from the encoder counts with the RK2
step ``x += ds cos(theta + dtheta / 2)``, ``ds = r (dphi_R + dphi_L) / 2``, ``dtheta =
r (dphi_R - dphi_L) / b``, reset to ``loc`` whenever a localization pose arrives; ``v``
and ``omega`` are ``ds`` and ``dtheta`` over the walker's ``t`` step. An answer that does
not come within ``answer_timeout_s``, a malformed or out-of-sequence line (``r`` and ``ack``
must be integers), or a write that times out (``write_timeout_s``; the port is not
flushed, which would wait for the whole transmission unbounded) raises
:class:`~sharewalk.runtime.core.WalkerFault`: the runtime releases.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._params import param, validate
from ..contract import Command, Observation
from ..models.geometry import WalkerGeometry
from .core import WalkerFault

#: The device commands of each FriWalk configuration (§3.1), bracelets on all of them.
VEHICLE_ACTUATORS: dict[str, tuple[str, ...]] = {
    "braked": ("brake", "bracelet"),
    "diff_drive": ("motor_right", "motor_left", "bracelet"),
    "front_steering": ("steer_mode", "steer_rate", "steer_torque", "steer_current_limit", "bracelet"),
    "unicycle": ("bracelet",),
}


@dataclass(frozen=True, kw_only=True)
class SerialParams:
    """The serial link and the encoders of :class:`SerialWalkerIO`."""

    baudrate: int = param(921600, unit="bit/s", symbol="", source="chosen: a period's request, state line "
                          "and command (up to ~240 bytes of 10 bits, the front-steering walker's) take 2.6 ms "
                          "at 921600 bit/s, under half the 7 ms period of §3.2; 115200 bit/s (21 ms) cannot "
                          "fit it. USB serial adapters ignore it", doc="serial line speed", ge=1200,
                          le=12_000_000)
    answer_timeout_s: float = param(0.005, unit="s", symbol="", source="chosen: within the 7 ms period of §3.2",
                                    doc="longest wait for the answer to a read (or a release)", gt=0.0, le=10.0)
    write_timeout_s: float = param(0.005, unit="s", symbol="", source="chosen: within the 7 ms period of §3.2",
                                   doc="longest a command may take to leave", gt=0.0, le=10.0)
    ticks_per_rev: int = param(4096, unit="", symbol="", source="chosen: a 1024-line quadrature encoder (x4), "
                               "as the diff_drive walker's encoder noise assumes", doc="encoder counts per wheel "
                               "revolution", ge=1, le=10_000_000)

    def __post_init__(self) -> None:
        validate(self)


def format_command(seq: int, command: Command) -> bytes:
    """The ``C`` line of a batch-1 command."""
    fields = [f"C {seq}", f"authority={_f(command.authority)}", f"omega={_f(command.omega)}"]
    if command.curvature is not None:
        fields.append(f"curvature={_f(command.curvature)}")
    fields += [f"{name}={_f(value)}" for name, value in command.actuators.items()]
    return (" ".join(fields) + "\n").encode("ascii")


def parse_fields(words: list[str], line: str) -> dict[str, str]:
    """``key=value`` words as a dict (:class:`WalkerFault` for a malformed one)."""
    out = {}
    for w in words:
        key, sep, value = w.partition("=")
        if not sep or not key or not value:
            raise WalkerFault(f"malformed line from the walker: {line!r} (expected key=value, got {w!r})")
        out[key] = value
    return out


def _f(a: Any) -> str:
    return repr(float(np.asarray(a, dtype=float).reshape(-1)[0]))


def _field(fields: dict[str, str], key: str, line: str, kind: type = float) -> Any:
    """The field ``key`` of a line from the walker as ``kind`` (``int``: a request or a
    sequence number; ``float``: a measurement), else a :class:`WalkerFault`."""
    try:
        return kind(fields[key])
    except KeyError:
        raise WalkerFault(f"malformed line from the walker: {line!r} (no {key}=)") from None
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise WalkerFault(f"malformed line from the walker: {line!r} ({key}= is not {what})") from None


def _int(fields: dict[str, str], key: str, line: str) -> int:
    return _field(fields, key, line, int)


def _num(fields: dict[str, str], key: str, line: str) -> float:
    return _field(fields, key, line, float)


class SerialWalkerIO:
    """A walker on a serial line (module docstring): ``port`` is a device path
    (``/dev/ttyUSB0``, a pseudo-terminal) or an open ``serial.Serial``-like object with
    ``write``, ``read_until``, ``reset_input_buffer`` and ``close``."""

    def __init__(self, port: Any, *, vehicle: str = "diff_drive", pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 geometry: WalkerGeometry | None = None, params: SerialParams | None = None) -> None:
        if vehicle not in VEHICLE_ACTUATORS:
            raise ValueError(f"vehicle: expected one of {list(VEHICLE_ACTUATORS)}, got {vehicle!r}")
        self.params = params or SerialParams()
        self.geometry = geometry or WalkerGeometry()
        self.vehicle = vehicle
        self.actuators = VEHICLE_ACTUATORS[vehicle]
        self.has_steering_column = vehicle == "front_steering"
        if isinstance(port, str):
            import serial  # pyserial

            self.port = serial.Serial(port, baudrate=self.params.baudrate, timeout=self.params.answer_timeout_s,
                                      write_timeout=self.params.write_timeout_s)
        else:
            self.port = port
        self.x, self.y, self.theta = (float(c) for c in pose)
        self._enc: tuple[float, float] | None = None
        self._t: float | None = None
        self.v = self.omega = 0.0
        self.requests = 0
        self.seq = 0
        self.ack = 0
        self.closed = False
        # one exchange on the port at a time: a release from another thread (the runtime's
        # watchdog, a stop) waits for the read or write in progress, never interleaves
        self._lock = threading.Lock()

    # ------------------------------------------------------------ lines
    def _send(self, data: bytes) -> None:
        try:
            n = self.port.write(data)
        except Exception as exc:  # pyserial's SerialTimeoutException, OSError
            raise WalkerFault(f"serial write failed: {type(exc).__name__}: {exc}") from None
        if n is not None and n != len(data):
            raise WalkerFault(f"serial write incomplete: {n} of {len(data)} bytes")

    def _line(self) -> str:
        try:
            raw = self.port.read_until(b"\n")
        except Exception as exc:
            raise WalkerFault(f"serial read failed: {type(exc).__name__}: {exc}") from None
        if not raw.endswith(b"\n"):
            got = f" (a partial line {raw!r})" if raw else ""
            raise WalkerFault(f"the walker did not answer within {1e3 * self.params.answer_timeout_s:g} ms{got}")
        try:
            return raw.decode("ascii").strip()
        except UnicodeDecodeError:
            raise WalkerFault(f"malformed line from the walker: {raw!r} (not ASCII)") from None

    # ------------------------------------------------------------ WalkerIO
    def read(self) -> Observation:
        with self._lock:
            return self._read()

    def _read(self) -> Observation:
        if self.closed:
            raise WalkerFault("the serial walker is closed")
        self.requests += 1
        n = self.requests
        try:
            self.port.reset_input_buffer()  # a late answer to an earlier request is not this one's
        except Exception as exc:
            raise WalkerFault(f"serial port failed: {type(exc).__name__}: {exc}") from None
        self._send(f"R {n}\n".encode("ascii"))
        line = self._line()
        verb, _, rest = line.partition(" ")
        if verb == "E":
            raise WalkerFault(f"the walker reports a fault: {rest or '(no message)'}")
        if verb != "S":
            raise WalkerFault(f"malformed line from the walker: {line!r} (expected a state line S ...)")
        fields = parse_fields(rest.split(), line)
        if _int(fields, "r", line) != n:
            raise WalkerFault(f"out-of-sequence answer: {line!r} (expected r={n})")
        t = _num(fields, "t", line)
        self.ack = _int(fields, "ack", line)
        enc = (_num(fields, "enc_r", line), _num(fields, "enc_l", line))
        self._odometry(t, enc)
        if "loc" in fields:
            try:
                x, y, th = (float(v) for v in fields["loc"].split(","))
            except ValueError:
                raise WalkerFault(f"malformed line from the walker: {line!r} (loc=x,y,theta)") from None
            self.x, self.y, self.theta = x, y, th
        phi = phi_rate = None
        if self.has_steering_column:
            phi = np.array([_num(fields, "phi", line)])
            phi_rate = np.array([_num(fields, "phi_rate", line)])
        one = np.array
        return Observation(t, one([self.x]), one([self.y]), one([self.theta]), one([self.v]), one([self.omega]),
                           phi=phi, phi_rate=phi_rate)

    def _odometry(self, t: float, enc: tuple[float, float]) -> None:
        """The RK2 odometry of §3.2 from the encoder counts since the last read."""
        if self._enc is not None and self._t is not None:
            g = self.geometry
            scale = 2.0 * math.pi / self.params.ticks_per_rev
            dr, dl = (enc[0] - self._enc[0]) * scale, (enc[1] - self._enc[1]) * scale
            ds = 0.5 * g.wheel_radius * (dr + dl)
            dth = g.wheel_radius * (dr - dl) / g.axle_length
            self.x += ds * math.cos(self.theta + 0.5 * dth)
            self.y += ds * math.sin(self.theta + 0.5 * dth)
            self.theta += dth
            step = t - self._t
            if step > 0:
                self.v, self.omega = ds / step, dth / step
        self._enc, self._t = enc, t

    def write(self, command: Command) -> None:
        with self._lock:
            if self.closed:
                raise WalkerFault("the serial walker is closed")
            self.seq += 1
            self._send(format_command(self.seq, command))

    def acknowledged(self) -> int:
        """The commands the walker confirmed (the ``ack`` of its last state line)."""
        return self.ack

    def release(self) -> None:
        """Send ``X`` and wait briefly for ``K``; never raises (the board's own watchdog
        releases a walker whose host went silent)."""
        with self._lock:
            if self.closed:
                return
            try:
                self.port.reset_input_buffer()
                self._send(b"X\n")
                self._line()
            except Exception:
                pass

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            try:
                self.port.close()
            except Exception:
                pass

    @property
    def pose(self) -> tuple[float, float, float]:
        return self.x, self.y, self.theta
