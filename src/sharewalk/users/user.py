"""A simulated user: a speed profile plus a steering behaviour, seeded per walker."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from ..control.base import Observation
from ..geometry.path import Path
from ..models.walkers import UserIntent
from ..noise import RandomStream, walker_seeds


class UserState(NamedTuple):
    """A simulated user's state. **Not a pure value**: ``noise`` is their random stream
    (:class:`~sharewalk.noise.RandomStream`), advanced by every step."""

    speed: Any
    steering: Any
    noise: RandomStream


class SimulatedUser:
    """``init(batch, seed, observation)`` / ``step(state, observation, dt) -> (state,
    UserIntent)``. The observation is the true pose (what the person perceives)."""

    def __init__(self, path: Path, speed: Any, steering: Any) -> None:
        self.path = path
        self.speed = speed
        self.steering = steering

    def init(self, batch: int, seed: int | np.random.SeedSequence = 0,
             observation: Observation | None = None, walker_offset: int = 0) -> UserState:
        noise = RandomStream(walker_seeds(seed, batch, walker_offset))
        return UserState(self.speed.init(batch),
                         self.steering.init(batch, self.path, noise, observation), noise)

    @property
    def acts_on(self) -> str:
        """``"omega"`` or ``"torque"``: what the person acts on (their steering behaviour's)."""
        return self.steering.acts_on

    def step(self, state: UserState, obs: Observation, dt: float,
             cues: Mapping[str, Any] | None = None) -> tuple[UserState, UserIntent]:
        """One decision. ``cues`` are the device commands the person feels (keyed by
        actuator name, e.g. a bracelet), passed on to the steering behaviour."""
        batch = len(obs.x)
        speed_state, v = self.speed.step(state.speed, obs.t, dt, batch)
        # the behaviour's action: a turning rate omega [rad/s], or a column torque [N m] (§7.5)
        steer_state, action = self.steering.step(state.steering, obs, dt, state.noise, cues or {})
        if self.steering.acts_on == "torque":
            return UserState(speed_state, steer_state, state.noise), UserIntent(v, np.zeros(batch), torque=action)
        return UserState(speed_state, steer_state, state.noise), UserIntent(v, action)
