"""A simulated walker behind the :class:`~sharewalk.runtime.core.WalkerIO` interface.

:class:`SimulatedWalkerIO` holds a scenario's plant, its simulated user (batch 1) and its
devices, and steps them as :func:`sharewalk.sim.simulate_walkers` does around a
controller: at each plant step of ``dt`` the user perceives the true pose and the cues
the devices gave in the previous step, the last written command goes through the
scenario's actuation delay (the walker's: brakes, motors) and the devices (the
bracelets' lag of §3.1), and the plant integrates. The plant runs on the IO's clock: a
``read()`` first advances it by the whole steps of ``dt`` elapsed on ``clock`` since it
started (rounded to the nearest step, so a read a little early or late sees the step of
its deadline), holding the last command, as a real walker holds it between writes.

:class:`SimClock` is a clock that only moves when told: the runtime's pacing "sleeps" by
moving it to the deadline, so the same loop runs as fast as the computer allows and
gives the simulator's trajectory.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np

from ..contract import Command, Observation
from ..devices import simulated_devices
from ..geometry.path import Path
from ..users.user import SimulatedUser, UserState
from .core import WalkerFault, WalkerStopped


class SimClock:
    """A simulated monotonic clock [s]: ``clock()`` reads it, ``sleep(dt)`` moves it."""

    def __init__(self, t: float = 0.0) -> None:
        self.t = float(t)

    def __call__(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        if dt > 0:
            self.t += dt

    def advance(self, dt: float) -> None:
        self.sleep(dt)


class WalkerCollision(WalkerStopped):
    """The simulated walker's footprint touched an obstacle (a real walker's bumper)."""


class SimulatedWalkerIO:
    """A scenario's plant and user in wall-clock time (module docstring)."""

    def __init__(self, walker: Any, user: SimulatedUser, pose: Any, *, dt: float = 0.007, seed: int = 0,
                 delay_steps: int = 0, clock: Callable[[], float] | None = None, world: Any = None,
                 stop_on_collision: bool = True) -> None:
        import time

        self.walker, self.user, self.dt = walker, user, float(dt)
        self.vehicle = walker.name
        self.has_steering_column = bool(walker.has_steering_column)
        # the walker's own devices, and bracelets (they strap onto any walker's user, §3.1)
        self.actuators = tuple(dict.fromkeys((*walker.actuators, "bracelet")))
        self.clock = clock or time.monotonic
        self.world, self.stop_on_collision = world, stop_on_collision
        self.delay_steps = int(delay_steps)
        self.time_scale = 1.0
        pose = np.asarray(pose, dtype=float).reshape(1, 3)
        self.state = walker.init(pose, seed=seed, walker_offset=0)
        zeros = np.zeros(1)
        self._v, self._omega = zeros.copy(), zeros.copy()
        self._actuated: Any = None
        self.user_state: UserState = user.init(1, seed, walker.observe(self.state, 0.0, zeros, zeros), walker_offset=0)
        self.devices = simulated_devices(tuple(n for n in self.actuators if n not in walker.motor_commands), 1)
        self.passive = Command.passive(1, self.actuators)
        self._command = self.passive
        self._delay: deque[Command] = deque()
        self._cues: dict[str, Any] = {}
        self._active = np.ones(1, dtype=bool)
        self.steps = 0  # plant steps so far: the IO's time is steps * dt
        self._t0: float | None = None
        self._base = 0.0  # IO time at the last change of time scale
        self.writes = 0
        self.applied = 0
        self.released = False
        self.closed = False
        self.motion: Any = None
        self._lock = threading.Lock()

    @classmethod
    def from_scenario(cls, scenario: Any, *, seed: int | None = None,
                      clock: Callable[[], float] | None = None) -> SimulatedWalkerIO:
        """The scenario's plant and simulated user (batch 1) at its pose, seeded with
        ``seed`` (default the scenario's), stepped at its ``dt`` in the time of ``clock``
        (default :func:`time.monotonic`); its actuation delay is the plant's."""
        st = scenario.settings
        return cls(scenario.walker, scenario.user, scenario.pose, dt=st.dt,
                   seed=scenario.seed if seed is None else int(seed), delay_steps=st.delay_steps, clock=clock,
                   world=scenario.world, stop_on_collision=st.stop_on_collision)

    # ------------------------------------------------------------ the clock
    @property
    def t(self) -> float:
        return self.steps * self.dt

    def set_time_scale(self, scale: float) -> None:
        """Run the plant ``scale`` times faster than ``clock`` (the runtime's ``speed``)."""
        if self._t0 is not None:
            self._base, self._t0 = self.steps * self.dt, self.clock()
        self.time_scale = float(scale)

    def _due_steps(self) -> int:
        now = self.clock()
        if self._t0 is None:
            self._t0 = now
        return int(math.floor(((now - self._t0) * self.time_scale + self._base) / self.dt + 0.5))

    # ------------------------------------------------------------ WalkerIO
    def read(self) -> Observation:
        if self.closed:
            raise WalkerFault("the simulated walker is closed")
        with self._lock:
            for _ in range(max(0, self._due_steps() - self.steps)):
                self._plant_step()
            return self.walker.observe(self.state, self.t, self._v, self._omega, self._actuated)

    def write(self, command: Command) -> None:
        if self.closed:
            raise WalkerFault("the simulated walker is closed")
        with self._lock:  # (against a release from another thread: one or the other, whole)
            self._command = command
            self.writes += 1
            self.applied = self.writes

    def acknowledged(self) -> int:
        """Commands the plant holds (all of them: the simulated drives never lose one)."""
        return self.applied

    def release(self) -> None:
        """Passive from now on (safe from any thread: it waits for a plant step in progress)."""
        with self._lock:
            self._command = self.passive
            self._delay.clear()  # nothing in flight reaches the wheels any more
            self.released = True
            for device in self.devices.values():
                try:
                    device.command(0.0, self.t)
                except Exception:  # pragma: no cover - simulated devices do not fail
                    pass

    def close(self) -> None:
        self.closed = True

    # ------------------------------------------------------------ the person's destination
    def set_path(self, path: Path) -> None:
        """The simulated person heads along ``path`` from now on (a new destination); the
        walker's state, the person's pace and noise are kept."""
        with self._lock:  # (called from another thread, e.g. the tablet's: between two plant steps)
            self.user = SimulatedUser(path, self.user.speed, self.user.steering)
            obs = self.walker.observe(self.state, self.t, self._v, self._omega, self._actuated)
            st = self.user_state
            self.user_state = UserState(st.speed, self.user.steering.init(1, path, st.noise, obs), st.noise)

    @property
    def pose(self) -> tuple[float, float, float]:
        """The true pose ``(x, y, theta)`` [m, m, rad]."""
        return float(self.state.x[0]), float(self.state.y[0]), float(self.state.theta[0])

    # ------------------------------------------------------------ one plant step (as the simulator's loop)
    def _plant_step(self) -> None:
        t, dt = self.t, self.dt
        obs_true = self.walker.observe(self.state, t, self._v, self._omega, self._actuated)
        self.user_state, intent = self.user.step(self.user_state, obs_true, dt, self._cues)
        intent = intent.masked(self._active)
        command = self._command
        applied = command
        if self.delay_steps:
            self._delay.append(command)
            applied = self._delay.popleft() if len(self._delay) > self.delay_steps else self.passive
            cues = tuple(n for n in command.actuators if n in self.devices and n not in self.walker.actuators)
            if cues:  # the delay is the walker's; cues have their device lag
                applied = dataclasses.replace(applied, actuators={**applied.actuators,
                                                                  **{n: command.actuators[n] for n in cues}})
        if self.devices:
            for name, device in self.devices.items():
                device.command(applied.actuators.get(name, 0.0), t)
            applied = dataclasses.replace(applied, actuators={**applied.actuators,
                                                              **{n: d.state for n, d in self.devices.items()}})
        new_state, motion = self.walker.step(self.state, intent, applied, dt)
        self._cues = applied.actuators
        self.state, self.motion = new_state, motion
        self._actuated = motion.actuated
        self._v = motion.v if motion.v_meas is None else motion.v_meas
        self._omega = motion.omega if motion.omega_meas is None else motion.omega_meas
        self.steps += 1
        if self.world is not None and self.stop_on_collision:
            clearance = float(self.world.clearance(self.walker.geometry, self.state)[0])
            if clearance <= 0.0:
                raise WalkerCollision(f"the walker touched an obstacle at t = {self.t:.3f} s "
                                      f"(overlap {-clearance:.3f} m)")
