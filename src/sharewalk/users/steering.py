"""Steering behaviours of simulated users: the angular velocity they apply while they
hold the authority. ``init(batch, path, noise, observation)`` / ``step(state,
observation, dt, noise, cues) -> (state, omega)``; ``cues`` maps device names (e.g. a
bracelet) to what they signal, for behaviours that respond to them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._params import param, validate
from ..control.approach import DEFAULT_APPROACH_GAIN
from ..control.base import Observation
from ..control.laws import AttitudeLaw, AttitudeLawParams
from ..geometry.path import Path
from ..noise import RandomStream

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class StraightSteering:
    """``"straight"``: the user never turns (``omega = 0``)."""

    acts_on = "omega"  # steers the turning rate (not a column torque)

    def init(self, batch: int, path: Path, noise: RandomStream, obs: Observation | None) -> None:
        return None

    def step(self, state: None, obs: Observation, dt: float, noise: RandomStream,
             cues: Mapping[str, Any] | None = None) -> tuple[None, FloatArray]:
        return None, np.zeros_like(obs.x)


@dataclass(frozen=True, kw_only=True)
class DriftSteering:
    """``"drift"``: low-pass filtered white noise on ``omega`` (§5.3.2), a random walk of
    the heading.

    ``omega`` is an Ornstein-Uhlenbeck process with mean ``bias``, stationary standard
    deviation ``sigma`` and correlation time ``tau`` (white noise through a first-order
    low-pass filter), discretized exactly:
    ``omega+ = bias + a (omega - bias) + sigma sqrt(1 - a^2) n`` with ``a = exp(-dt/tau)``.
    The thesis gives no values (slip 11): ``sigma = 0.25 rad/s`` and ``tau = 0.5 s`` make
    the heading wander by about 30 degrees within 3 s, a clearly drifting walker that a
    braking guidance with 5/40 degree thresholds has to correct every few seconds.
    """

    acts_on = "omega"  # steers the turning rate (not a column torque)

    sigma: float = param(0.25, unit="rad/s", symbol="sigma_omega", source="chosen (§5.3.2); plausible range chosen",
                         doc="stationary std of the angular velocity", ge=0.0, le=5.0)
    tau: float = param(0.5, unit="s", symbol="tau", source="chosen (§5.3.2); plausible range chosen",
                       doc="correlation time of the low-pass filter", gt=0.0, le=60.0)
    bias: float = param(0.0, unit="rad/s", symbol="", source="chosen (value and plausible range)",
                        doc="mean angular velocity (a user who keeps veering)", ge=-5.0, le=5.0)

    def __post_init__(self) -> None:
        validate(self)

    def init(self, batch: int, path: Path, noise: RandomStream, obs: Observation | None) -> FloatArray:
        return np.full(batch, self.bias)

    def step(self, state: FloatArray, obs: Observation, dt: float, noise: RandomStream,
             cues: Mapping[str, Any] | None = None) -> tuple[FloatArray, FloatArray]:
        a = math.exp(-dt / self.tau)
        omega = self.bias + a * (state - self.bias) + self.sigma * math.sqrt(1.0 - a * a) * noise.next()
        return omega, omega


@dataclass(frozen=True, kw_only=True)
class FollowSteering:
    """``"follow"``: the user steers as the attitude law (6.2) would, with their own gains
    (a person corrects more gently than the robot: ``kappa = 1`` by default)."""

    acts_on = "omega"  # steers the turning rate (not a column torque)

    kappa: float = param(1.0, unit="1/m", symbol="kappa", source="(6.2); plausible range chosen",
                         doc="user's attitude gain", gt=0.0, le=100.0)
    kappa_x: float = param(1.0, unit="1/m", symbol="kappa_x", source="(4.7); plausible range chosen",
                           doc="frame gain", gt=0.0, le=100.0)
    approach_gain: float = param(DEFAULT_APPROACH_GAIN, unit="1/m", symbol="k", source="(4.10); plausible range chosen",
                                 doc="user's approach gain", gt=0.0, le=100.0)

    def __post_init__(self) -> None:
        validate(self)

    def _law(self, path: Path) -> AttitudeLaw:
        return AttitudeLaw(path, AttitudeLawParams(kappa=self.kappa, kappa_x=self.kappa_x,
                                                   approach_gain=self.approach_gain))

    def init(self, batch: int, path: Path, noise: RandomStream, obs: Observation | None) -> Any:
        law = self._law(path)
        return (law, law.init(batch, obs))

    def step(self, state: Any, obs: Observation, dt: float, noise: RandomStream,
             cues: Mapping[str, Any] | None = None) -> tuple[Any, FloatArray]:
        law, law_state = state
        law_state, cmd = law.step(law_state, obs, dt)
        return (law, law_state), cmd.omega


@dataclass(frozen=True, kw_only=True)
class PersistentSteering:
    """``"persistent"``: the user keeps turning as the walker last turned, the user of
    the simulations of §6.6 ("omega_user is assumed equal to the last angular velocity
    omega*", observed in the experiments). The user adopts the walker's measured angular
    velocity through a first-order lag of time constant ``tau`` (a person's reaction;
    it also keeps encoder noise from building up a random walk in the user's turning)."""

    acts_on = "omega"  # steers the turning rate (not a column torque)

    tau: float = param(0.2, unit="s", symbol="", source="chosen (§6.6); plausible range chosen",
                       doc="time the user takes to adopt the walker's turning rate", gt=0.0, le=60.0)

    def __post_init__(self) -> None:
        validate(self)

    def init(self, batch: int, path: Path, noise: RandomStream, obs: Observation | None) -> FloatArray:
        return np.zeros(batch)

    def step(self, state: FloatArray, obs: Observation, dt: float, noise: RandomStream,
             cues: Mapping[str, Any] | None = None) -> tuple[FloatArray, FloatArray]:
        a = 1.0 - math.exp(-dt / self.tau)
        omega = state + a * (np.where(np.isfinite(obs.omega), obs.omega, state) - state)
        return omega, omega


STEERING_BEHAVIOURS = {"straight": StraightSteering, "drift": DriftSteering, "follow": FollowSteering,
                       "persistent": PersistentSteering}
