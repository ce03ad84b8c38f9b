"""Gymnasium environments of shared control (the ``rl`` extra: ``pip install "sharewalk[rl]"``).

``import sharewalk.envs`` registers ``sharewalk/SharedControl-v0``::

    import gymnasium as gym
    import sharewalk.envs  # noqa: F401  (or gym.make("sharewalk.envs:sharewalk/SharedControl-v0"))

    env = gym.make("sharewalk/SharedControl-v0", scenario="scenarios/demo_lab_guidance.toml")
    envs = gym.make_vec("sharewalk/SharedControl-v0", num_envs=1000)  # one numpy step for 1000 walkers

The agent commands the walker in the place of the guidance strategy; the observation,
actions and reward are documented in :mod:`sharewalk.envs.core`, seeding and autoreset in
:mod:`sharewalk.envs.shared_control`; :mod:`sharewalk.envs.policies` holds a scripted
policy (the hysteresis of the thesis's guidances on the observation) and a random one.
"""

from __future__ import annotations

try:
    import gymnasium as gym
except ImportError as exc:  # pragma: no cover - depends on the installation
    raise ImportError('sharewalk.envs needs Gymnasium: pip install "sharewalk[rl]"') from exc

from .core import OBSERVATION_FIELDS, EnvConfigError, EnvParams, RewardParams, SharedControlCore
from .policies import RandomPolicy, ThresholdPolicy, policy_for, run_episodes
from .shared_control import SharedControlEnv, SharedControlVectorEnv, load_env_scenario

ENV_ID = "sharewalk/SharedControl-v0"

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="sharewalk.envs.shared_control:SharedControlEnv",
                 vector_entry_point="sharewalk.envs.shared_control:SharedControlVectorEnv")

__all__ = ["ENV_ID", "OBSERVATION_FIELDS", "EnvConfigError", "EnvParams", "RewardParams", "SharedControlCore",
           "SharedControlEnv", "SharedControlVectorEnv", "load_env_scenario", "ThresholdPolicy", "RandomPolicy",
           "run_episodes", "policy_for"]
