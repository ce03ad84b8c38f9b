"""``sharewalk/SharedControl-v0``: one walker (:class:`SharedControlEnv`) or a batch of
them stepped by one numpy step (:class:`SharedControlVectorEnv`), the agent in the place
of the guidance strategy. What it commands, sees and is rewarded for is in
:mod:`sharewalk.envs.core`.

The scenario (a file, a table as read from TOML, or a parsed
:class:`~sharewalk.sim.scenario.Scenario`; by default the demo: a braked walker and a
drifting person who feels bracelets, in the lab of §5.4) gives the walker, the user, the
path, the map, ``[sim] dt_s`` (the control period), ``duration_s`` (the episode's
length: then it is truncated), ``goal_tolerance_m``, ``stop_on_collision``; its
``[controller]`` is ignored (the agent controls). Its ``[env]`` table, or ``params``,
holds :class:`~sharewalk.envs.core.EnvParams` (``frame_skip``, ``omega_max_radps``,
``clearance_cap_m`` and ``[env.reward]``).

Seeding follows Gymnasium: ``reset(seed=s)`` seeds the environment's generator, which
draws the root seed of each episode's random streams (the user's drift and reactions, the
encoders' noise); the vector environment seeds walker ``i`` with ``s + i``, as
``SyncVectorEnv`` does its sub-environments, so the two give the same episodes.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path as FsPath
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..errors import InputError
from ..sim.config import build_params
from ..sim.scenario import Scenario, parse_scenario, read_scenario_file
from .core import BRAKE_ACTIONS, EnvConfigError, EnvParams, SharedControlCore, observation_bounds

#: Largest episode seed drawn from the environment's generator.
_SEED_LIMIT = 2**31 - 1


def default_scenario() -> dict[str, Any]:
    """The bundled demo scenario (chapter 5's combined guidance in the lab), as a table."""
    text = resources.files("sharewalk").joinpath("data/scenarios/demo.toml").read_text("utf-8")
    return tomllib.loads(text)


def load_env_scenario(scenario: str | FsPath | Mapping[str, Any] | Scenario | None = None,
                      params: EnvParams | Mapping[str, Any] | None = None) -> tuple[Scenario, EnvParams]:
    """The scenario and environment settings of an environment: ``scenario`` a file, a table
    (with an optional ``[env]``) or a parsed scenario; ``params`` an :class:`EnvParams`
    or a table of its keys (over the file's ``[env]``). Bad input is an
    :class:`~sharewalk.errors.InputError` naming the source and the key."""
    source = None
    env_table: dict[str, Any] = {}
    if isinstance(scenario, Scenario):
        parsed = scenario
    else:
        if scenario is None:
            data, source = default_scenario(), "demo.toml"
        elif isinstance(scenario, Mapping):
            data = dict(scenario)
        else:
            source = str(FsPath(scenario))
            data = read_scenario_file(scenario)
        env_table = dict(data.pop("env", None) or {})
        parsed = parse_scenario(data, source=source)
        source = parsed.source
    if isinstance(params, EnvParams):
        built = params
    else:
        problems: list[tuple[str, str]] = []
        table = {**env_table, **dict(params or {})}
        built = build_params(EnvParams, table, ("env",), problems)
        if problems:
            raise InputError(problems, source)
    try:
        SharedControlCore(parsed, 1, built)
    except EnvConfigError as exc:
        raise InputError([(exc.key, str(exc).partition(": ")[2])], source) from None
    return parsed, built


def _spaces(core: SharedControlCore) -> tuple[spaces.Box, spaces.Space]:
    low, high = (np.array(b, dtype=np.float32) for b in observation_bounds(core.params.clearance_cap))
    obs = spaces.Box(low, high, dtype=np.float32)
    if core.kind == BRAKE_ACTIONS:
        return obs, spaces.MultiDiscrete([3, 3])
    return obs, spaces.Box(np.array([0.0, -1.0], dtype=np.float32), np.array([1.0, 1.0], dtype=np.float32),
                           dtype=np.float32)


def _scalar_info(info: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {k: v[0].item() for k, v in info.items() if k not in ("episode", "ended")}
    if info["ended"][0]:
        out["episode"] = {k: v[0].item() for k, v in info["episode"].items()}
    return out


class SharedControlEnv(gym.Env):
    """One walker, the agent in the place of the strategy (module docstring).

    Parameters
    ----------
    scenario : path, table, Scenario or None
        The scenario (default: the bundled demo).
    params : EnvParams or table, optional
        The environment's settings (over the scenario's ``[env]``).
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: str | FsPath | Mapping[str, Any] | Scenario | None = None,
                 params: EnvParams | Mapping[str, Any] | None = None) -> None:
        parsed, built = load_env_scenario(scenario, params)
        self.core = SharedControlCore(parsed, 1, built)
        self.observation_space, self.action_space = _spaces(self.core)
        self.scenario, self.params = parsed, built

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.core.reset(None, [int(self.np_random.integers(_SEED_LIMIT))])
        return self.core.observation()[0], _scalar_info(self.core.info(np.zeros(1, bool), np.zeros(1, bool)))

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.core.step(np.asarray(action).reshape(1, 2))
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), _scalar_info(info)


class SharedControlVectorEnv(VectorEnv):
    """``num_envs`` walkers in one batch: one numpy step advances them all (module
    docstring). Autoreset is Gymnasium's default, next-step: the step after a walker's
    episode ends resets it (its action is ignored, its reward 0) and returns its first
    observation. ``info`` holds ``(num_envs,)`` arrays; ``info["episode"]`` the metrics of
    the episodes that ended in the step, with the mask ``info["_episode"]``."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, scenario: str | FsPath | Mapping[str, Any] | Scenario | None = None,
                 params: EnvParams | Mapping[str, Any] | None = None) -> None:
        parsed, built = load_env_scenario(scenario, params)
        self.num_envs = int(num_envs)
        self.core = SharedControlCore(parsed, self.num_envs, built)
        self.single_observation_space, self.single_action_space = _spaces(self.core)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.scenario, self.params = parsed, built
        self._generators: list[np.random.Generator] = []
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for {self.num_envs} environments")
        self._generators = [np.random.default_rng(s) for s in seeds]
        self.core.reset(None, self._episode_seeds(range(self.num_envs)))
        self._autoreset[:] = False
        ended = np.zeros(self.num_envs, dtype=bool)
        return self.core.observation(), self._info(self.core.info(ended, ended), ended)

    def _episode_seeds(self, rows: Any) -> list[int]:
        return [int(self._generators[i].integers(_SEED_LIMIT)) for i in rows]

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._generators:
            raise RuntimeError("reset the environment before stepping it")
        restart = np.flatnonzero(self._autoreset)
        if len(restart):
            self.core.reset(restart, self._episode_seeds(restart))
        # the walkers just reset do not move in this step: they return their first observation
        obs, reward, terminated, truncated, info = self.core.step(
            np.asarray(actions, dtype=float).reshape(self.num_envs, 2), hold=self._autoreset)
        self._autoreset = terminated | truncated
        return obs, reward, terminated, truncated, self._info(info, self._autoreset)

    @staticmethod
    def _info(info: Mapping[str, Any], ended: np.ndarray) -> dict[str, Any]:
        out = {k: v for k, v in info.items() if k not in ("episode", "ended")}
        if ended.any():
            out["episode"] = info["episode"]
            out["_episode"] = ended.copy()
        return out
