"""The real-time loop: a strategy at its control period against a :class:`WalkerIO`.

One period of :meth:`Runtime.step` is, in this order:

1. ``io.read()``: the observation (batch 1) with the IO's own clock ``obs.t``;
2. the watchdog's checks of the read (:class:`RuntimeParams`): it raised, it took longer
   than ``read_timeout_s``, a value is not finite, the IO's clock stood still (or went
   back) for longer than ``stale_limit_s``, or every value stayed bit-for-bit the same for
   longer than ``frozen_limit_s`` while the walker reported moving;
3. the static Frenet frame of the pose (the simulator's tracked closest point, for the
   progress ``s``, the lateral error ``l_y`` and arrival at the end of the path);
4. ``controller.step(state, obs, period_s)``: the same controller objects as the
   simulator's, always with ``dt = period_s``;
5. the command's check: every value finite, the authority in [0, 1], each actuator within
   :data:`ACTUATOR_BOUNDS` (brakes and bracelets in {-1, 0, 1}...): a bad command never
   reaches ``write()``;
6. ``io.write(command)``, and the dropped-write check: an IO that confirms the commands
   it applied (``acknowledged()``, the count of applied writes, e.g. the sequence number
   a device echoes) must have confirmed all but ``max_unacked_writes`` of them at the
   next read.

Any failure releases the walker (``io.release()``: authority 0, brakes released, motors
passive, bracelets off) and ends the run with the reason; nothing raised by the IO, the
controller or ``on_tick`` escapes the loop with the actuators engaged. When the release
comes (the guarantee the tests check):

* in the period of the fault: a read that raises, returns a non-finite value or comes
  back later than ``read_timeout_s``; a bad command; a write that raises;
* at the next read: a dropped write (the walker's confirmation is one read behind);
* for a stale clock or frozen values, which are faults only once they have lasted
  ``stale_limit_s`` or ``frozen_limit_s``: in the first period past that limit, so within
  one period *of the limit* (e.g. 4 periods after the clock stops, at 7 ms and 21 ms);
* a read, controller step, write or ``on_tick`` that does not return at all: during
  :meth:`Runtime.run`, a watchdog thread releases the walker once the read has taken
  ``read_timeout_s`` (the rest of the period's work ``work_timeout_s``), within one of its
  polls (at most 5 ms) of that limit, and the stuck period's command is never written;
  on a simulated clock (``sleep`` not :func:`time.sleep`) this thread watches only the
  signals.

:meth:`Runtime.run` paces the periods to absolute deadlines (a sleep to just before the
deadline, then a short spin), measures the period jitter and the deadline misses (a
period whose work ends after the next deadline), and releases after
``max_consecutive_misses`` misses in a row. SIGINT and SIGTERM (handled when it runs in
the main thread) release the walker from the watchdog thread at once, even while the
loop is stuck in the IO; a second one raises :class:`KeyboardInterrupt` in the main thread.
"""

from __future__ import annotations

import math
import select
import signal
import socket
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .. import kernels
from .._params import param, validate
from ..contract import Command, Observation
from ..geometry.path import Path, Projection
from ..kernels import as_batch
from ..sim.loop import SimSettings, static_frame


class WalkerFault(RuntimeError):
    """A failure of the walker's IO (a device error, a timeout, a malformed answer)."""


class WalkerStopped(WalkerFault):
    """Raised by ``read()`` when the walker itself ended the run (a bumper's contact, a
    simulated collision): the runtime releases the walker and reports it, not as a fault."""


@runtime_checkable
class WalkerIO(Protocol):
    """What the runtime needs of a walker (simulated or hardware).

    ``vehicle`` is the plant's name (``"braked"``, ``"diff_drive"``, ``"front_steering"``,
    ``"unicycle"``), ``actuators`` the device commands ``write()`` accepts and
    ``has_steering_column`` whether ``read()`` reports the steering angle ``phi`` and its
    rate (§7.1). ``read()``
    returns the observation of batch 1 (``obs.t`` on the IO's clock [s]) or raises;
    ``write(command)`` sends the command (raising when the transport reports a failure);
    ``release()`` puts the walker in its safe state (authority 0, brakes released, motors
    passive, bracelets off) and never raises; ``close()`` frees the transport.

    ``acknowledged()`` counts the writes the walker confirmed it applied (its actuator
    feedback, e.g. the sequence number a board echoes): the runtime then detects silently
    dropped writes; ``None``: this walker confirms nothing.
    """

    vehicle: str
    actuators: tuple[str, ...]
    has_steering_column: bool

    def read(self) -> Observation: ...

    def write(self, command: Command) -> None: ...

    def acknowledged(self) -> int | None: ...

    def release(self) -> None: ...

    def close(self) -> None: ...


@runtime_checkable
class SimulatedTime(Protocol):
    """A simulated walker whose plant can run faster than the wall clock (the runtime's
    ``speed``): a real walker runs in real time and has no such method."""

    def set_time_scale(self, scale: float) -> None: ...


@runtime_checkable
class SimulatedPerson(Protocol):
    """A simulated walker whose simulated person can be given a new destination (the
    tablet's): ``set_path(path)``, the walker's state kept. A real person knows where
    they asked to go."""

    def set_path(self, path: Path) -> None: ...


#: Bounds of the actuator commands a runtime lets through: ``("levels", values)`` for
#: discrete devices, ``("abs", limit)`` for continuous ones [SI units]. Names not listed
#: need only be finite.
ACTUATOR_BOUNDS: dict[str, tuple[str, Any]] = {
    "brake": ("levels", (-1.0, 0.0, 1.0)),  # (5.1): -1 right wheel blocked, 0 free, +1 left
    "bracelet": ("levels", (-1.0, 0.0, 1.0)),  # §5.4: -1 right, 0 off, +1 left
    "steer_mode": ("levels", (0.0, 1.0)),  # (7.19): 0 torque tracking, 1 velocity tracking
}


@dataclass(frozen=True, kw_only=True)
class RuntimeParams:
    """Period and watchdog limits of the runtime (module docstring)."""

    period_s: float = param(0.007, unit="s", symbol="T_s",
                            source="§3.2: the localization gives an estimate every 7 ms, the sampling time of "
                                   "the control loop", doc="control period", ge=1e-4, le=1.0)
    max_consecutive_misses: int = param(10, unit="", symbol="N", source="chosen: 70 ms at 7 ms, below the "
                                        "100 ms actuation delay of §5.3.2",
                                        doc="deadline misses in a row that release the walker", ge=1, le=100_000)
    read_timeout_s: float = param(0.021, unit="s", symbol="", source="chosen: three 7 ms periods",
                                  doc="a read that takes longer is a fault (late data)", gt=0.0, le=60.0)
    work_timeout_s: float = param(0.07, unit="s", symbol="", source="chosen: max_consecutive_misses periods "
                                  "(70 ms at 7 ms)", doc="a controller step, write or on_tick still running after "
                                  "this long (from the period's start) is stuck: the watchdog thread releases",
                                  gt=0.0, le=60.0)
    stale_limit_s: float = param(0.021, unit="s", symbol="", source="chosen: three 7 ms periods",
                                 doc="longest time the IO's clock may stand still (or go back)", gt=0.0, le=60.0)
    frozen_limit_s: float = param(0.05, unit="s", symbol="", source="chosen: about seven 7 ms periods",
                                  doc="longest time every read value may stay bit-for-bit the same while the "
                                      "walker reports moving (|v| or |omega| > 0)", gt=0.0, le=60.0)
    max_unacked_writes: int = param(0, unit="", symbol="", source="chosen: a synchronous device confirms each "
                                    "command by the next read", doc="writes the IO may leave unconfirmed at a "
                                    "read before they count as dropped (IOs with acknowledged())", ge=0, le=1000)
    max_omega: float = param(10.0, unit="rad/s", symbol="", source="chosen: far above a walker's turning",
                             doc="largest |omega| a command may request", gt=0.0, le=1e3)
    max_wheel_speed: float = param(30.0, unit="rad/s", symbol="", source="chosen: 3 m/s at the rim of the 0.1 m "
                                   "wheel of (2.2)", doc="largest |motor_right|, |motor_left|", gt=0.0, le=1e3)
    max_steer_rate: float = param(50.0, unit="rad/s", symbol="", source="chosen: above the 15 rad/s the "
                                  "variable-stiffness law of §7.5 asks", doc="largest |steer_rate|", gt=0.0, le=1e4)
    max_steer_torque: float = param(20.0, unit="N m", symbol="", source="chosen", doc="largest |steer_torque|",
                                    gt=0.0, le=1e4)
    max_current: float = param(10.0, unit="A", symbol="", source="§7.6.2 (the velocity-mode current limit)",
                               doc="largest steer_current_limit", gt=0.0, le=1e3)
    goal_tolerance: float = param(SimSettings().goal_tolerance, unit="m", symbol="",
                                  source="the simulator's sim.goal_tolerance_m",
                                  doc="distance to the path end that counts as arrival", gt=0.0, le=100.0)
    global_projection_every: int = param(SimSettings().global_projection_every, unit="", symbol="",
                                         source="the simulator's", doc="periods between global closest-point "
                                         "searches of the static frame", ge=1, le=1_000_000)

    def __post_init__(self) -> None:
        validate(self)

    @classmethod
    def for_scenario(cls, scenario: Any, **overrides: Any) -> RuntimeParams:
        """The parameters of a scenario's run: its control period (``[sim] dt_s``) and
        arrival tolerance (``[sim] goal_tolerance_m``), the other defaults, ``overrides``
        on top (``sharewalk drive`` and the tablet page both start from here)."""
        st = scenario.settings
        return cls(**{"period_s": float(st.dt), "goal_tolerance": float(st.goal_tolerance), **overrides})

    def bounds(self, name: str) -> tuple[str, Any] | None:
        """How the actuator command ``name`` is checked, or ``None`` (finite only)."""
        if name in ACTUATOR_BOUNDS:
            return ACTUATOR_BOUNDS[name]
        return {"motor_right": ("abs", self.max_wheel_speed), "motor_left": ("abs", self.max_wheel_speed),
                "steer_rate": ("abs", self.max_steer_rate), "steer_torque": ("abs", self.max_steer_torque),
                "steer_current_limit": ("range", (0.0, self.max_current))}.get(name)


@dataclass
class Tick:
    """One period: the observation, the command written (zeros once released), the
    strategy's signals, the static frame, and whether the walker arrived or was released."""

    t_s: float
    x: float
    y: float
    theta: float
    v: float
    omega: float
    authority: float
    actuators: dict[str, float]
    signals: dict[str, float]
    s_m: float
    l_y_m: float
    arrived: bool
    period: int = 0
    released: bool = False
    reason: str | None = None


@dataclass
class RuntimeReport:
    """The run: periods, jitter of the period [s] (``|period - nominal|``: median, p99,
    max), wake-up latency after each deadline [s], deadline misses, and why it ended.
    Medians and p99 are over the last :data:`STATS_WINDOW` periods, maxima over the run."""

    periods: int
    period_s: float
    jitter_median_s: float
    jitter_p99_s: float
    jitter_max_s: float
    latency_median_s: float
    latency_p99_s: float
    latency_max_s: float
    deadline_misses: int
    max_consecutive_misses: int
    released: bool
    reason: str
    fault: str | None
    speed: float = 1.0
    wall_time_s: float = 0.0
    arrived: bool = False
    s_m: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out.update(out.pop("extra"))
        return out


#: Periods whose timing the report's median and p99 cover (the last ones: 15 min at
#: 7 ms, 1 MB per figure); the maximum covers the whole run.
STATS_WINDOW = 131_072


class Samples:
    """A bounded record of one figure per period [s]: the last ``size`` values (a numpy
    ring) and the count, minimum and maximum over the whole run. Iterating gives the
    kept values, oldest first."""

    def __init__(self, size: int | None = None) -> None:
        self._a = np.empty(int(STATS_WINDOW if size is None else size))
        self.count = 0
        self.min = math.inf
        self.max = -math.inf

    def append(self, value: float) -> None:
        self._a[self.count % self._a.size] = value
        self.count += 1
        if value > self.max:
            self.max = value
        if value < self.min:
            self.min = value

    def values(self) -> np.ndarray:
        n, size = self.count, self._a.size
        if n <= size:
            return self._a[:n].copy()
        k = n % size
        return np.concatenate([self._a[k:], self._a[:k]])

    def __len__(self) -> int:
        return min(self.count, self._a.size)

    def __iter__(self) -> Any:
        return iter(self.values().tolist())


def _stats(a: np.ndarray, largest: float) -> tuple[float, float, float]:
    if a.size == 0:
        return 0.0, 0.0, 0.0
    return float(np.median(a)), float(np.percentile(a, 99)), float(largest)


def _first(a: Any) -> float:
    return float(np.asarray(a, dtype=float).reshape(-1)[0])


class _Stop(Exception):
    """The loop ends (the reason is already recorded)."""


class Runtime:
    """A controller run against a :class:`WalkerIO` at its period (module docstring).

    ``clock`` and ``sleep`` (default :func:`time.monotonic`, :func:`time.sleep`) pace
    :meth:`run`; a simulated clock (:class:`~sharewalk.runtime.simulated.SimClock`) runs
    the same loop as fast as possible. One Runtime is one run: once released, build a new
    one (the tablet builds one per destination).
    """

    def __init__(self, controller: Any, io: WalkerIO, path: Path, params: RuntimeParams = RuntimeParams(), *,
                 clock: Callable[[], float] | None = None, sleep: Callable[[float], None] | None = None) -> None:
        names = (*tuple(controller.actuators), *tuple(controller.cues))
        missing = [n for n in names if n not in io.actuators]
        if missing:
            raise ValueError(f"the strategy drives {missing}, which this {io.vehicle!r} walker's IO does not accept "
                             f"(it accepts {list(io.actuators)})")
        if controller.imposes_omega and io.vehicle == "braked":
            raise ValueError("the strategy imposes an angular velocity, which a braked walker cannot do")
        self.controller, self.io, self.path, self.params = controller, io, path, params
        kernels.activate()  # many periods: the compiled kernels (backend auto), as the simulator
        self.clock = clock or time.monotonic
        self.sleep = sleep or time.sleep
        self.names = names
        # each actuator's check, once: (name, kind, a, b) with scalar bounds
        self._rules: dict[str, tuple[str, float, float, tuple[float, ...]]] = {}
        for name in io.actuators:
            rule = params.bounds(name)
            if rule is None:
                self._rules[name] = ("finite", -math.inf, math.inf, ())
            elif rule[0] == "levels":
                self._rules[name] = ("levels", -math.inf, math.inf, tuple(float(v) for v in rule[1]))
            elif rule[0] == "abs":
                self._rules[name] = ("abs", -float(rule[1]), float(rule[1]), ())
            else:
                self._rules[name] = ("range", float(rule[1][0]), float(rule[1][1]), ())
        self.released = False
        self.reason: str | None = None
        self.fault: str | None = None
        self.arrived = False
        self._k = 0
        self._state: Any = None
        self._proj: Projection | None = None
        self._last_t: float | None = None
        self._t_since: float = 0.0  # runtime clock when obs.t last advanced
        self._last_values: tuple[float, ...] | None = None
        self._frozen_since: float = 0.0
        self._writes = 0
        self._last: Tick | None = None
        self.latencies = Samples()  # wake-up after each deadline [s]
        self.periods_s = Samples()  # start to start [s]
        self.misses = 0
        self._run_misses = 0
        self._lock = threading.Lock()  # one period at a time
        # a release against a write: once released, no command is written any more
        self._io_lock = threading.RLock()
        self._busy: tuple[str, float] | None = None  # (what the loop is doing, since [clock s])
        self._period_start = 0.0

    # ------------------------------------------------------------ release
    def release(self, reason: str, fault: bool = True) -> None:
        """Release the walker (once) and record why; ``fault`` marks the reason a fault.
        Safe from any thread: no command is written after it (a write in progress is
        waited for up to ``read_timeout_s``, then the IO is released all the same)."""
        locked = self._io_lock.acquire(timeout=self.params.read_timeout_s)
        try:
            if not self.released:
                self.reason = reason
                if fault:
                    self.fault = reason
                self.released = True
            try:
                self.io.release()
            except Exception as exc:  # release never raises by contract; record a broken one
                self.fault = self.fault or reason
                self.reason = f"{self.reason}; release raised {type(exc).__name__}: {exc}"
        finally:
            if locked:
                self._io_lock.release()

    def _fail(self, reason: str) -> None:
        self.release(reason)
        raise _Stop

    # ------------------------------------------------------------ one period
    def _read(self) -> Observation:
        t0 = self.clock()
        self._busy = ("read", self._period_start)
        try:
            obs = self.io.read()
        except WalkerStopped as exc:
            self.release(f"walker stopped: {exc}", fault=False)
            raise _Stop from None
        except Exception as exc:
            self._fail(f"read failed: {type(exc).__name__}: {exc}")
        if self.released:  # the watchdog thread released the walker while the read hung
            raise _Stop
        now = self.clock()
        if now - t0 > self.params.read_timeout_s:
            self._fail(f"late read: {1e3 * (now - t0):.1f} ms > read_timeout_s {1e3 * self.params.read_timeout_s:g} ms")
        try:
            fields = {name: np.asarray(getattr(obs, name), dtype=float) for name in
                      ("x", "y", "theta", "v", "omega")}
            t = float(obs.t)
        except Exception as exc:
            self._fail(f"read failed: malformed observation ({type(exc).__name__}: {exc})")
        for name in ("phi", "phi_rate", "actuated", "covariance"):
            val = getattr(obs, name)
            if val is not None:
                fields[name] = np.asarray(val, dtype=float)
        if any(a.size < 1 for a in fields.values()):
            self._fail("read failed: an empty observation")
        bad = [n for n, a in fields.items() if not np.all(np.isfinite(a))]
        if not math.isfinite(t):
            bad.insert(0, "t")
        if bad:
            self._fail(f"non-finite read: {', '.join(bad)}")
        # the IO's clock must advance; values may not stay frozen while the walker moves
        if self._last_t is None or t > self._last_t:
            self._last_t, self._t_since = t, now
        elif now - self._t_since > self.params.stale_limit_s:
            self._fail(f"stale read: the IO's clock stayed at {t:.6g} s for {1e3 * (now - self._t_since):.1f} ms "
                       f"(stale_limit_s {1e3 * self.params.stale_limit_s:g} ms)")
        values = tuple(float(v) for a in fields.values() for v in a.reshape(-1))
        if values != self._last_values:
            self._last_values, self._frozen_since = values, now
        elif (now - self._frozen_since > self.params.frozen_limit_s
              and (abs(_first(fields["v"])) > 0.0 or abs(_first(fields["omega"])) > 0.0)):
            self._fail(f"frozen read: every value unchanged for {1e3 * (now - self._frozen_since):.1f} ms while "
                       f"the walker reports moving (frozen_limit_s {1e3 * self.params.frozen_limit_s:g} ms)")
        return obs

    def _scalar(self, name: str, a: Any) -> float:
        """The one value of a batch-1 command entry, finite (else the walker is released)."""
        try:
            v = a if type(a) is float else np.asarray(a, dtype=float).item()
        except (TypeError, ValueError):
            self._fail(f"invalid command: {name} is not one number (batch 1)")
        if not math.isfinite(v):
            self._fail(f"invalid command: {name} is not finite ({v})")
        return v

    def _check(self, command: Command) -> None:
        p = self.params
        a = self._scalar("authority", command.authority)
        if not 0.0 <= a <= 1.0:
            self._fail(f"invalid command: authority {a:g} outside [0, 1]")
        om = self._scalar("omega", command.omega)
        if abs(om) > p.max_omega:
            self._fail(f"invalid command: |omega| {abs(om):g} rad/s > max_omega {p.max_omega:g}")
        if command.curvature is not None:
            self._scalar("curvature", command.curvature)
        rules = self._rules
        for name, value in command.actuators.items():
            v = self._scalar(f"actuator {name}", value)
            rule = rules.get(name)
            if rule is None:
                self._fail(f"invalid command: actuator {name!r} is not one of the walker's {list(self.io.actuators)}")
            kind, lo, hi, levels = rule
            if kind == "levels":
                if v not in levels:
                    self._fail(f"invalid command: {name} = {v:g}, expected one of {list(levels)}")
            elif not lo <= v <= hi:
                if kind == "abs":
                    self._fail(f"invalid command: |{name}| = {abs(v):g} > {hi:g}")
                self._fail(f"invalid command: {name} = {v:g} outside [{lo:g}, {hi:g}]")

    def _frame(self, obs: Observation) -> Projection:
        x, y, th = (np.asarray(getattr(obs, n), dtype=float).reshape(-1)[:1] for n in ("x", "y", "theta"))
        path = self.path
        if self._proj is None:
            self._proj = path.project(x, y)
        p = self._proj
        *rows, _tt, _e = static_frame(*path.arrays, *as_batch(x, y, th, p.s, p.x_d, p.y_d, p.theta_d, p.curvature),
                                      1.0)
        proj = Projection(*rows)
        if self._k % self.params.global_projection_every == 0:
            glob = path.project(x, y)
            if glob.distance[0] < proj.distance[0] - SimSettings.JUMP_MARGIN:
                proj = glob
        self._proj = proj
        return proj

    def _tick(self, obs: Observation | None, proj: Projection | None, command: Command | None) -> Tick:
        last = self._last
        if obs is not None:
            vals = [_first(getattr(obs, n)) for n in ("t", "x", "y", "theta", "v", "omega")]
        elif last is not None:
            vals = [last.t_s, last.x, last.y, last.theta, last.v, last.omega]
        else:
            vals = [math.nan] * 6
        s = _first(proj.s) if proj is not None else (last.s_m if last else math.nan)
        ly = _first(proj.l_y) if proj is not None else (last.l_y_m if last else math.nan)
        engaged = command is not None and not self.released
        acts = {n: _first(command.actuators[n]) if engaged and n in command.actuators else 0.0 for n in self.names}
        signals = {}
        for key, value in ({} if command is None else command.signals).items():
            try:
                signals[key] = _first(value)
            except (TypeError, ValueError, IndexError):  # a signal that is not a number is not shown
                pass
        tick = Tick(*vals, authority=_first(command.authority) if engaged else 0.0, actuators=acts, signals=signals,
                    s_m=s, l_y_m=ly, arrived=self.arrived, period=self._k, released=self.released,
                    reason=self.reason)
        self._last = tick
        return tick

    def step(self) -> Tick:
        """One period's work (read, checks, controller step, write), without sleeping.
        A fault releases the walker: the tick then has ``released`` and the ``reason``."""
        with self._lock:
            if self.released:
                raise RuntimeError(f"the walker was released ({self.reason}): start a new Runtime")
            self._period_start = self.clock()
            try:
                return self._step()
            finally:
                self._busy = None

    def _step(self) -> Tick:
        obs = proj = command = None
        try:
            obs = self._read()
            try:
                confirmed = self.io.acknowledged()
            except Exception as exc:
                self._fail(f"write feedback failed: {type(exc).__name__}: {exc}")
            if confirmed is not None:
                if self._writes - int(confirmed) > self.params.max_unacked_writes:
                    self._fail(f"dropped writes: the walker confirmed {confirmed} of {self._writes} commands")
            self._busy = ("controller step", self._period_start)
            proj = self._frame(obs)
            if _first(proj.s) >= self.path.length - 1e-9:
                self.arrived = True
                far = _first(proj.distance)
                self.release("arrived" if far <= self.params.goal_tolerance
                             else f"end of the path, {far:.2f} m from it", fault=False)
                raise _Stop
            try:
                if self._state is None:
                    self._state = self.controller.init(1, obs)
                self._state, command = self.controller.step(self._state, obs, self.params.period_s)
            except Exception as exc:
                self._fail(f"controller failed: {type(exc).__name__}: {exc}")
            self._check(command)
            self._busy = ("write", self._period_start)
            try:
                with self._io_lock:
                    if self.released:  # released meanwhile (the watchdog thread, a stop): not written
                        raise _Stop
                    self.io.write(command)
            except _Stop:
                raise
            except Exception as exc:
                self._fail(f"write failed: {type(exc).__name__}: {exc}")
            self._writes += 1
        except _Stop:
            pass
        except BaseException as exc:  # (KeyboardInterrupt mid-step, a bug here): never engaged
            self.release(f"interrupted: {type(exc).__name__}")
            raise
        tick = self._tick(obs, proj, command)
        self._k += 1
        return tick

    # ------------------------------------------------------------ the paced loop
    def run(self, duration_s: float | None = None, *, stop: threading.Event | None = None,
            on_tick: Callable[[Tick], None] | None = None, speed: float = 1.0) -> RuntimeReport:
        """Run periods at their deadlines until ``duration_s`` (of the IO's time), arrival,
        ``stop`` set, a fault, or SIGINT/SIGTERM (handlers installed only in the main
        thread); the walker is always released at the end.

        A watchdog thread runs alongside (module docstring): it releases the walker when
        the loop is stuck in the IO, the controller or ``on_tick``, when a signal arrives
        or ``stop`` is set, without waiting for the loop. A second signal raises
        :class:`KeyboardInterrupt` in the main thread (the walker is already released).

        ``on_tick(tick)`` runs in this thread after each period's write: it shares the
        period's budget, so it must be short (push the tick to a queue); a slow one causes
        deadline misses, one that raises releases the walker (reason ``on_tick failed``).
        ``speed`` > 1 (a simulated IO only): deadlines every ``period_s / speed`` of wall
        time, the controller still stepped with ``dt = period_s``.
        """
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed: expected a positive number, got {speed!r}")
        if isinstance(self.io, SimulatedTime):  # (re-based on the wall clock now: a released simulated
            self.io.set_time_scale(speed)        # walker stood still since its last run)
        elif speed != 1.0:
            raise ValueError("speed != 1 needs a simulated walker (a real one runs in real time)")
        period = self.params.period_s / speed
        received: list[str] = []
        previous: dict[int, Any] = {}
        wake: tuple[socket.socket, socket.socket] | None = None
        old_wakeup = -1
        if threading.current_thread() is threading.main_thread():
            def handler(signum: int, frame: Any) -> None:
                received.append(signal.Signals(signum).name)
                if len(received) > 1:  # the walker is released already: stop waiting for the IO
                    raise KeyboardInterrupt(f"second signal {received[-1]}")
            for sig in (signal.SIGINT, signal.SIGTERM):
                previous[sig] = signal.signal(sig, handler)
            # the C-level handler writes the signal's number here at once, even while
            # the main thread is stuck in the IO: the watchdog thread reads it
            wake = socket.socketpair()
            for end in wake:
                end.setblocking(False)
            old_wakeup = signal.set_wakeup_fd(wake[1].fileno(), warn_on_full_buffer=False)
        done = threading.Event()
        watchdog = threading.Thread(target=self._watch, args=(done, None if wake is None else wake[0], stop, period),
                                    name="sharewalk-runtime-watchdog", daemon=True)
        wall0 = time.monotonic()
        n_max = None if duration_s is None else max(1, int(math.ceil(duration_s / self.params.period_s - 1e-9)))
        last_start = None
        in_row = 0
        k = 0
        try:
            self.warm_up()
            watchdog.start()
            start = self.clock()
            while not self.released:
                if received:
                    self.release(f"signal {received[0]}", fault=False)
                    break
                if stop is not None and stop.is_set():
                    self.release("stopped", fault=False)
                    break
                if n_max is not None and k >= n_max:
                    self.release("duration", fault=False)
                    break
                deadline = start + k * period
                self._wait(deadline)
                if received or (stop is not None and stop.is_set()) or self.released:
                    continue  # (checked again after the wait: nothing more is written after a stop)
                began = self.clock()
                self.latencies.append(began - deadline)
                if last_start is not None:
                    self.periods_s.append(began - last_start)
                last_start = began
                with self._lock:
                    if self.released:
                        break
                    self._period_start = began
                    try:
                        tick = self._step()
                        if on_tick is not None:  # (also the last tick, released)
                            self._busy = ("on_tick", began)
                            try:
                                on_tick(tick)
                            except Exception as exc:
                                if not self.released:
                                    self.release(f"on_tick failed: {type(exc).__name__}: {exc}")
                                else:
                                    self.reason = f"{self.reason}; on_tick then raised {type(exc).__name__}: {exc}"
                                break
                    finally:
                        self._busy = None
                k += 1
                ended = self.clock()
                if ended > start + k * period:  # the work overran the next deadline
                    self.misses += 1
                    in_row += 1
                    self._run_misses = max(self._run_misses, in_row)
                    behind = int((ended - start) / period) - k
                    if behind > 0:  # skip the deadlines already gone (the IO's time went on)
                        k += behind
                    if in_row >= self.params.max_consecutive_misses and not self.released:
                        self.release(f"deadline misses: {in_row} in a row")
                        break
                else:
                    in_row = 0
        except BaseException:
            if not self.released:
                self.release("interrupted")
            raise
        finally:
            if not self.released:
                self.release("interrupted")
            done.set()
            if watchdog.is_alive():
                watchdog.join(1.0)
            if wake is not None:
                signal.set_wakeup_fd(old_wakeup)
                for end in wake:
                    end.close()
            for sig, old in previous.items():
                signal.signal(sig, old)
        return self.report(speed=speed, wall_time_s=time.monotonic() - wall0)

    def _watch(self, done: threading.Event, wake: socket.socket | None, stop: threading.Event | None,
               period: float) -> None:
        """The watchdog thread of :meth:`run`: signals, ``stop``, and a loop stuck in a
        period's work (measured on the runtime's clock; a simulated clock is not watched)."""
        poll = max(0.001, min(0.005, period / 2))
        watch_work = self.sleep is time.sleep
        p = self.params
        while not done.is_set() and not self.released:
            if wake is not None:
                try:
                    ready = select.select([wake], [], [], poll)[0]
                    data = wake.recv(64) if ready else b""
                except (BlockingIOError, InterruptedError):
                    data = b""
                except OSError:  # the socket closed: the run is over
                    return
                for number in data:
                    if number in (signal.SIGINT, signal.SIGTERM):
                        self.release(f"signal {signal.Signals(number).name}", fault=False)
                        return
            else:
                done.wait(poll)
            if not watch_work:
                continue
            if stop is not None and stop.is_set():
                self.release("stopped", fault=False)
                return
            busy = self._busy
            if busy is None:
                continue
            what, since = busy
            took = self.clock() - since
            if what == "read" and took > p.read_timeout_s:
                self.release(f"late read: no answer after {1e3 * took:.1f} ms (read_timeout_s "
                             f"{1e3 * p.read_timeout_s:g} ms), released by the watchdog thread")
                return
            if what != "read" and took > p.work_timeout_s:
                self.release(f"stuck {what}: still running after {1e3 * took:.1f} ms (work_timeout_s "
                             f"{1e3 * p.work_timeout_s:g} ms), released by the watchdog thread")
                return

    def warm_up(self) -> None:
        """Run the controller and the static frame once on a made-up observation at the
        path's start, without the IO: compiled kernels load (or compile) here, not in the
        first period. Controllers are pure functions of their state, so nothing is kept."""
        x0, y0, th0 = (np.asarray(a, dtype=float).reshape(-1)[:1] for a in self.path.pose(np.zeros(1)))
        z = np.zeros(1)
        steering = bool(self.io.has_steering_column)
        obs = Observation(0.0, x0, y0, th0, z + 0.5, z, phi=z if steering else None,
                          phi_rate=z if steering else None, actuated=z)
        try:
            state = self.controller.init(1, obs)
            self.controller.step(state, obs, self.params.period_s)
            p = self.path.project(x0, y0)
            static_frame(*self.path.arrays, *as_batch(x0, y0, th0, p.s, p.x_d, p.y_d, p.theta_d, p.curvature), 1.0)
        except Exception:  # the first real period reports what is wrong
            pass

    def _wait(self, deadline: float) -> None:
        """Sleep to about 1 ms before ``deadline``, then spin to it (a plain sleep
        overshoots by the scheduler's wake-up latency)."""
        while True:
            left = deadline - self.clock()
            if left <= 0.0:
                return
            if left > 0.0012:
                self.sleep(left - 0.001)
            elif self.sleep is not time.sleep:  # a simulated clock: jump to the deadline
                self.sleep(left)
            else:
                time.sleep(0)  # yield while spinning

    def report(self, speed: float = 1.0, wall_time_s: float = 0.0) -> RuntimeReport:
        """The report of the run so far."""
        nominal = self.params.period_s / speed
        periods, lat = self.periods_s, self.latencies
        largest = max(abs(periods.max - nominal), abs(periods.min - nominal)) if periods.count else 0.0
        jm, jp, jx = _stats(np.abs(periods.values() - nominal), largest)
        lm, lp, lx = _stats(lat.values(), lat.max)
        last = self._last
        return RuntimeReport(periods=self._k, period_s=self.params.period_s, jitter_median_s=jm, jitter_p99_s=jp,
                             jitter_max_s=jx, latency_median_s=lm, latency_p99_s=lp, latency_max_s=lx,
                             deadline_misses=self.misses, max_consecutive_misses=self._run_misses,
                             released=self.released, reason=self.reason or "running", fault=self.fault,
                             speed=speed, wall_time_s=wall_time_s, arrived=self.arrived,
                             s_m=last.s_m if last is not None else 0.0)


def command_values(command: Command) -> Mapping[str, float]:
    """The scalar values of a batch-1 command: ``authority``, ``omega`` and each actuator."""
    out = {"authority": _first(command.authority), "omega": _first(command.omega)}
    out.update({k: _first(v) for k, v in command.actuators.items()})
    return out
