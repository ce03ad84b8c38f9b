"""Sensor and actuator faults injected into the simulation loop (``[faults]``).

A walker in a home or a hospital meets glitches: an encoder that drops out or spikes, a
localization that jumps, a command channel that stalls, a brake that sticks. The loop
can inject each of them, so that tests and users check what the controllers' guards do
(:func:`sharewalk.control.base.sanitize`: an invalid observation releases the walker, no
NaN reaches an actuator) and what a fault costs.

Faults, all off by default:

* **encoder dropout**: with probability ``encoder_dropout_probability`` per step and
  walker, the measured ``v`` and ``omega`` the controller sees are NaN (a lost reading);
* **encoder spike**: with probability ``encoder_spike_probability``, ``encoder_spike``
  [m/s] is added to the measured ``v`` (above :data:`~sharewalk.control.base.MAX_SPEED`
  a reading is impossible and the controller must release the walker);
* **localization jump**: from ``localization_jump_at`` [s] on, the pose the controller sees
  is displaced by ``localization_jump`` [m] (in a random direction per walker), as after
  a wrong landmark association;
* **actuation stall**: from ``stall_at`` [s] for ``stall_duration`` [s], the walker keeps
  applying the command of the stall's first step (a stalled command channel: the
  actuation delay spikes);
* **stuck brake**: from ``stuck_brake_at`` [s] for ``stuck_brake_duration`` [s], the brake
  keeps the state it had (a jammed brake cable).

The random draws come from each walker's own stream (a spawn-key branch of its own), so
a batch of N still equals N single runs. The counts are reported as metrics:
``faults_injected`` (steps with any fault), ``faulty_observations`` (steps whose
observation was invalid: NaN or impossible), ``fault_releases`` (of those, the steps in
which the robot released the walker: no authority, every device command at 0; limits
such as ``steer_current_limit`` do not actuate) and
``nonfinite_commands`` (steps where a NaN or infinity reached an actuator: always 0 for a
sound controller).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._params import param, validate
from ..control.base import Command, Observation, sanitize
from ..noise import RandomStream, walker_seeds

FloatArray = NDArray[np.float64]

#: Spawn-key branch of the fault draws, apart from the users' and the sensors'.
_FAULT_BRANCH = 0xFA17


@dataclass(frozen=True, kw_only=True)
class FaultParams:
    """``[faults]``: sensor and actuator faults injected by the loop (all off by default)."""

    encoder_dropout_probability: float = param(0.0, unit="", source="chosen",
                                               doc="probability per step that the encoder reading is lost (NaN)",
                                               ge=0.0, le=1.0)
    encoder_spike_probability: float = param(0.0, unit="", source="chosen",
                                             doc="probability per step of a spike on the measured speed",
                                             ge=0.0, le=1.0)
    encoder_spike: float = param(20.0, unit="m/s", source="chosen",
                                 doc="spike added to the measured forward speed (above 10 m/s: impossible)",
                                 ge=-1000.0, le=1000.0)
    localization_jump_at: float | None = param(None, unit="s", source="chosen",
                                               doc="time of a jump of the pose the controller sees", ge=0.0,
                                               le=86_400.0)
    localization_jump: float = param(1.0, unit="m", source="chosen (a wrong landmark association, §3.2)",
                                     doc="size of the localization jump", ge=0.0, le=1000.0)
    stall_at: float | None = param(None, unit="s", source="chosen",
                                   doc="start of an actuation stall (the command of its first step is kept)",
                                   ge=0.0, le=86_400.0)
    stall_duration: float = param(0.5, unit="s", source="chosen", doc="length of the actuation stall",
                                  gt=0.0, le=600.0)
    stuck_brake_at: float | None = param(None, unit="s", source="chosen",
                                         doc="start of a stuck brake (it keeps its state)", ge=0.0, le=86_400.0)
    stuck_brake_duration: float = param(1.0, unit="s", source="chosen", doc="how long the brake stays stuck",
                                        gt=0.0, le=600.0)

    def __post_init__(self) -> None:
        validate(self)

    @property
    def any(self) -> bool:
        return bool(self.encoder_dropout_probability or self.encoder_spike_probability
                    or self.localization_jump_at is not None or self.stall_at is not None
                    or self.stuck_brake_at is not None)


def _within(t: float, start: float | None, duration: float, dt: float) -> bool:
    return start is not None and start - 0.5 * dt <= t < start + duration - 0.5 * dt


class FaultInjector:
    """Applies :class:`FaultParams` to the observations and commands of a batch and counts."""

    def __init__(self, params: FaultParams, batch: int, seed: int | np.random.SeedSequence = 0,
                 walker_offset: int = 0) -> None:
        self.params = params
        root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        branch = np.random.SeedSequence(root.entropy, spawn_key=root.spawn_key + (_FAULT_BRANCH,))
        self._draws = RandomStream(walker_seeds(branch, batch, walker_offset), block=256)
        angle = self._draws.uniform(-np.pi, np.pi) if params.localization_jump_at is not None else np.zeros(batch)
        self._jump = params.localization_jump * np.stack([np.cos(angle), np.sin(angle)])
        self._held: Command | None = None
        self._brake: FloatArray | None = None
        self._faulty = np.zeros(batch, dtype=bool)
        self.injected = np.zeros(batch, dtype=np.int64)
        self.faulty_observations = np.zeros(batch, dtype=np.int64)
        self.releases = np.zeros(batch, dtype=np.int64)
        self.nonfinite = np.zeros(batch, dtype=np.int64)

    def observe(self, t: float, obs: Observation, active: NDArray[np.bool_], dt: float) -> Observation:
        """The observation the controller gets at time ``t`` [s]."""
        p = self.params
        hit = np.zeros(len(active), dtype=bool)
        if p.encoder_dropout_probability:
            drop = self._draws.uniform_next() < p.encoder_dropout_probability
            obs = obs._replace(v=np.where(drop, np.nan, obs.v), omega=np.where(drop, np.nan, obs.omega))
            hit |= drop
        if p.encoder_spike_probability:
            spike = self._draws.next() < _normal_quantile(p.encoder_spike_probability)
            obs = obs._replace(v=np.where(spike, obs.v + p.encoder_spike, obs.v))
            hit |= spike
        if p.localization_jump_at is not None and t >= p.localization_jump_at - 0.5 * dt:
            obs = obs._replace(x=obs.x + self._jump[0], y=obs.y + self._jump[1])
            hit |= True
        if _within(t, p.stall_at, p.stall_duration, dt) or _within(t, p.stuck_brake_at, p.stuck_brake_duration, dt):
            hit |= True
        _, valid = sanitize(obs)
        self._faulty = active & ~(np.ones(len(active), dtype=bool) if valid is None else valid)
        self.injected += active & hit
        self.faulty_observations += self._faulty
        return obs

    def actuate(self, t: float, command: Command, applied: Command, active: NDArray[np.bool_], dt: float) -> Command:
        """The command the walker applies at time ``t``, given the controller's ``command``
        and what would be applied without faults; counts releases and non-finite values."""
        p = self.params
        released = (command.authority == 0.0)
        for name, value in command.actuators.items():
            if not name.endswith("_limit"):  # a limit (steer_current_limit) is not an actuation
                released = released & (value == 0.0)
        self.releases += self._faulty & released
        if _within(t, p.stall_at, p.stall_duration, dt):
            if self._held is None:
                self._held = applied
            applied = self._held
        else:
            self._held = None
        if "brake" in applied.actuators:
            if _within(t, p.stuck_brake_at, p.stuck_brake_duration, dt):
                if self._brake is None:
                    self._brake = np.asarray(applied.actuators["brake"], dtype=float).copy()
                applied = dataclasses.replace(applied, actuators={**applied.actuators, "brake": self._brake})
            else:
                self._brake = None
        finite = np.isfinite(applied.authority) & np.isfinite(applied.omega)
        for value in applied.actuators.values():
            finite = finite & np.isfinite(value)
        self.nonfinite += active & ~finite
        return applied

    def walker_metrics(self, i: int) -> dict[str, Any]:
        return {"faults_injected": int(self.injected[i]), "faulty_observations": int(self.faulty_observations[i]),
                "fault_releases": int(self.releases[i]), "nonfinite_commands": int(self.nonfinite[i])}

    def metrics(self) -> dict[str, Any]:
        return {"faults_injected": int(self.injected.sum()), "faulty_observations": int(self.faulty_observations.sum()),
                "fault_releases": int(self.releases.sum()), "nonfinite_commands": int(self.nonfinite.sum())}


def _normal_quantile(p: float) -> float:
    """``x`` with ``P(N(0, 1) < x) = p`` (a spike is a standard normal draw below it)."""
    from statistics import NormalDist

    if p >= 1.0:
        return np.inf
    return NormalDist().inv_cdf(p) if p > 0.0 else -np.inf
