"""Device interfaces: the rear brakes and the vibrating bracelets of chapter 5.

Controllers never talk to hardware: they return a :class:`~sharewalk.control.Command`
whose ``actuators`` hold the device commands by name (``"brake"``: -1 block the right
wheel, 0 release, +1 block the left wheel; ``"bracelet"``: +1 left, "turn left", -1
right, 0 off). Devices turn those commands into the physical state:

* in simulation, :class:`SimulatedBrakes` and :class:`SimulatedBracelets` (the loop of
  :func:`~sharewalk.sim.simulate_walkers` feeds the walker and the user with their
  state, not with the raw commands);
* on a robot, a driver with the same :class:`Brakes` / :class:`Bracelets` interface
  (``command(values, t)`` plus the named actions) is dropped in; nothing else changes.

Devices are the only stateful, imperative objects of the package, as real drivers are.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: Values of the brake command (5.1): which rear wheel is blocked.
BLOCK_RIGHT, RELEASE, BLOCK_LEFT = -1, 0, 1
#: Values of the bracelet cue (§5.4): which bracelet vibrates.
VIBRATE_RIGHT, OFF, VIBRATE_LEFT = -1, 0, 1


@runtime_checkable
class Device(Protocol):
    """A batch of identical devices (one per walker; a robot has a batch of one)."""

    name: str

    def command(self, values: ArrayLike, t: float) -> None:
        """Send the command values (shape (B,)) at time ``t`` [s]."""

    @property
    def state(self) -> FloatArray:
        """What the devices physically do now, shape (B,)."""


class Brakes(Device, Protocol):
    """Two on/off rear brakes: ``block_left``, ``block_right``, ``release``."""

    def block_left(self, t: float) -> None: ...

    def block_right(self, t: float) -> None: ...

    def release(self, t: float) -> None: ...


class Bracelets(Device, Protocol):
    """Two vibrating bracelets: ``left``, ``right``, ``off``."""

    def left(self, t: float) -> None: ...

    def right(self, t: float) -> None: ...

    def off(self, t: float) -> None: ...


class _SimulatedDevice:
    """Common part: a command takes effect ``lag`` seconds after it is sent; every change
    of the physical state is recorded in ``events`` as ``(t, walker, value)``."""

    name = ""

    def __init__(self, batch: int = 1, lag: float = 0.0, record_events: bool = True) -> None:
        if lag < 0:
            raise ValueError("a device lag must be >= 0 s")
        self.lag = float(lag)
        self._state = np.zeros(batch)
        self._pending: list[tuple[float, FloatArray]] = []
        self.record_events = record_events
        self.events: list[tuple[float, int, float]] = []
        self.commands_sent = 0

    @property
    def state(self) -> FloatArray:
        return self._state

    def command(self, values: ArrayLike, t: float) -> None:
        v = np.sign(np.asarray(values, dtype=float)) * np.ones_like(self._state)
        self.commands_sent += 1
        if self.lag == 0.0:
            self._set(v, t)
            return
        self._pending.append((t + self.lag, v))
        while self._pending and self._pending[0][0] <= t + 1e-12:
            due, value = self._pending.pop(0)
            self._set(value, due)

    def _set(self, value: FloatArray, t: float) -> None:
        if self.record_events:
            for i in np.flatnonzero(value != self._state):
                self.events.append((t, int(i), float(value[i])))
        self._state = value


class SimulatedBrakes(_SimulatedDevice):
    """Ideal electromechanical brakes: a wheel is blocked or free, nothing in between
    (the thesis's hardware limitation, §5.2). Their engagement time is part of the
    actuation delay of the loop (``[sim] actuation_delay_s``), so ``lag`` defaults to 0."""

    name = "brake"

    def block_left(self, t: float) -> None:
        self.command(BLOCK_LEFT, t)

    def block_right(self, t: float) -> None:
        self.command(BLOCK_RIGHT, t)

    def release(self, t: float) -> None:
        self.command(RELEASE, t)


#: Time from a bracelet command to the vibration felt [s]: the motor's lag of about 20 ms
#: plus its 35 ms rise time (thesis §3.1).
BRACELET_LAG_S = 0.055


class SimulatedBracelets(_SimulatedDevice):
    """Vibrating bracelets with the motor lag of §3.1: about 20 ms of lag plus a 35 ms
    rise time, so a cue is felt 55 ms after it is sent (``lag``, :data:`BRACELET_LAG_S`)."""

    name = "bracelet"

    def __init__(self, batch: int = 1, lag: float = BRACELET_LAG_S, record_events: bool = True) -> None:
        super().__init__(batch, lag, record_events)

    def left(self, t: float) -> None:
        self.command(VIBRATE_LEFT, t)

    def right(self, t: float) -> None:
        self.command(VIBRATE_RIGHT, t)

    def off(self, t: float) -> None:
        self.command(OFF, t)


@dataclass(frozen=True)
class DeviceMetricNames:
    """Metric keys of a device's applied command (counted by the loop at every step):
    ``onsets`` (times it engaged or switched side), ``on_time`` [s], ``mean_on_time`` [s]
    (``on_time / onsets``) and ``on_fraction`` (of the simulated steps); ``None`` leaves a
    metric out."""

    onsets: str
    on_fraction: str
    on_time: str | None = None
    mean_on_time: str | None = None

    @classmethod
    def generic(cls, name: str) -> DeviceMetricNames:
        """Names for a device without its own: ``<name>_onsets``, ``<name>_time_s``..."""
        return cls(f"{name}_onsets", f"{name}_time_fraction", f"{name}_time_s", f"mean_{name}_time_s")


#: Metric keys of each device command (Table 5.1's braking actions and times, §5.4's
#: haptic activations); devices not listed get :meth:`DeviceMetricNames.generic` names.
DEVICE_METRICS: dict[str, DeviceMetricNames] = {
    "brake": DeviceMetricNames(onsets="braking_actions", on_fraction="brake_time_fraction",
                               on_time="braking_time_s", mean_on_time="mean_braking_time_s"),
    "bracelet": DeviceMetricNames(onsets="haptic_activations", on_fraction="haptic_time_fraction"),
}


def device_metric_names(name: str) -> DeviceMetricNames:
    """The metric keys of the device command ``name``."""
    return DEVICE_METRICS.get(name) or DeviceMetricNames.generic(name)


#: Simulated implementation of each device command name.
SIMULATED_DEVICES: dict[str, type[_SimulatedDevice]] = {"brake": SimulatedBrakes, "bracelet": SimulatedBracelets}


def simulated_devices(names: tuple[str, ...], batch: int, record_events: bool = True) -> dict[str, Device]:
    """Fresh simulated devices for the command names a controller emits."""
    unknown = [n for n in names if n not in SIMULATED_DEVICES]
    if unknown:
        raise ValueError(f"no simulated device for {unknown}")
    return {n: SIMULATED_DEVICES[n](batch, record_events=record_events) for n in names}
