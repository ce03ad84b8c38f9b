"""Two policies for the environments, batched like them, and a runner of episodes.

* :class:`ThresholdPolicy`: the hysteresis of the thesis's hybrid guidances written on the
  observation: the robot acts when ``|e_theta|`` passes ``theta_on`` and releases below
  ``theta_off`` (the dead zone and hysteresis of (5.2)-(5.4)); on a braked walker it
  brakes the wheel on the side to turn to and vibrates that bracelet (§5.4), on the
  others it takes the authority and turns at ``-gain e_theta``.
* :class:`RandomPolicy`: uniform actions from the action space.

Both take ``(B, n)`` observations and give ``(B, 2)`` actions; ``reset(rows)`` forgets the
hysteresis of walkers starting a new episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from .core import OBSERVATION_FIELDS

_E_THETA = OBSERVATION_FIELDS.index("e_theta")


@dataclass
class ThresholdPolicy:
    """Act while ``|e_theta|`` is beyond the hysteresis (module docstring).

    ``theta_on`` / ``theta_off`` [rad] (30 and 10 deg: in the range of Table 5.1's
    ``theta_q2`` and ``theta_q1``); ``gain`` [1/s] of the turning rate; ``braking``: the
    braked walker's actions (brake and bracelet) instead of ``[a, u]``;
    ``omega_max`` [rad/s]: the environment's, by which ``u`` is scaled.
    """

    braking: bool
    theta_on: float = math.radians(30.0)
    theta_off: float = math.radians(10.0)
    gain: float = 2.0
    omega_max: float = 1.5

    def __post_init__(self) -> None:
        if not 0.0 <= self.theta_off < self.theta_on:
            raise ValueError("ThresholdPolicy: expected 0 <= theta_off < theta_on")
        self._acting: np.ndarray | None = None

    def reset(self, rows: Any = None) -> None:
        if rows is None or self._acting is None:
            self._acting = None
        else:
            self._acting[rows] = False

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.atleast_2d(obs)
        e = obs[:, _E_THETA].astype(float)
        if self._acting is None or len(self._acting) != len(e):
            self._acting = np.zeros(len(e), dtype=bool)
        self._acting = np.where(self._acting, np.abs(e) > self.theta_off, np.abs(e) > self.theta_on)
        side = -np.sign(e)  # e_theta > 0: the walker points left of its approach: turn right (-1)
        if self.braking:
            cue = np.where(self._acting, side, 0.0)
            return np.stack([cue + 1.0, cue + 1.0], axis=1).astype(np.int64)
        u = np.clip(-self.gain * e / self.omega_max, -1.0, 1.0)  # the turning rate over omega_max
        return np.stack([self._acting.astype(float), np.where(self._acting, u, 0.0)], axis=1).astype(np.float32)


@dataclass
class RandomPolicy:
    """Uniform actions from ``space`` (the single-walker action space), seeded."""

    space: spaces.Space
    seed: int = 0

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)

    def reset(self, rows: Any = None) -> None:
        return None

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        n = len(np.atleast_2d(obs))
        if isinstance(self.space, spaces.MultiDiscrete):
            return self._rng.integers(0, self.space.nvec, size=(n, len(self.space.nvec)))
        low, high = self.space.low, self.space.high
        return self._rng.uniform(low, high, size=(n, len(low))).astype(self.space.dtype)


def policy_for(name: str, core: Any, action_space: spaces.Space, seed: int = 0) -> Any:
    """``"threshold"`` or ``"random"`` for the walkers of ``core`` (a
    :class:`~sharewalk.envs.core.SharedControlCore`) and their single action space."""
    from .core import BRAKE_ACTIONS

    if name == "threshold":
        return ThresholdPolicy(braking=core.kind == BRAKE_ACTIONS, omega_max=core.params.omega_max)
    if name == "random":
        return RandomPolicy(action_space, seed)
    raise ValueError(f"unknown policy {name!r}; expected 'threshold' or 'random'")


def run_episodes(env: Any, policy: Any, episodes: int, seed: int = 0) -> list[dict[str, Any]]:
    """Run ``episodes`` episodes of a vector environment with ``policy``; one record per
    episode, in the order they end: ``return`` (the sum of rewards) and the metrics of
    ``info["episode"]``."""
    obs, _ = env.reset(seed=seed)
    policy.reset()
    n = env.num_envs
    returns = np.zeros(n)
    out: list[dict[str, Any]] = []
    restarting = np.zeros(n, dtype=bool)
    while len(out) < episodes:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        returns += np.where(restarting, 0.0, reward)
        if restarting.any():
            policy.reset(np.flatnonzero(restarting))
        ended = terminated | truncated
        for i in np.flatnonzero(ended):
            record = {"walker": int(i), "return": float(returns[i])}
            record.update({k: v[i].item() for k, v in info["episode"].items()})
            out.append(record)
            returns[i] = 0.0
        restarting = ended
    return out[:episodes]
