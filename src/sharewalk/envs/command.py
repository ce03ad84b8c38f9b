"""``sharewalk env SCENARIO.toml``: run a policy in the Gymnasium environment of a scenario.

It checks the environment with Gymnasium's ``check_env`` (``--check``), then runs
``--episodes`` episodes of ``--policy`` (``threshold``: the hysteresis of the thesis's
guidances on the observation; ``random``) on ``--batch`` walkers at once (the vector
environment), and prints each episode's return and metrics and their means, or one JSON
object with ``--json``.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from .policies import policy_for, run_episodes
from .shared_control import SharedControlEnv, SharedControlVectorEnv, load_env_scenario


def run(args: argparse.Namespace) -> dict[str, Any]:
    """The episodes' records and their means (bad options: ``ValueError`` naming the option)."""
    for name, value in (("episodes", args.episodes), ("batch", args.batch)):
        if value < 1:
            raise ValueError(f"--{name}: expected an integer >= 1")
    if args.seed < 0:
        raise ValueError("--seed: expected an integer >= 0")
    scenario, params = load_env_scenario(args.scenario)
    checked = None
    if args.check:
        import warnings

        from gymnasium.utils.env_checker import check_env

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(SharedControlEnv(scenario, params), skip_render_check=True)
        checked = [str(w.message) for w in caught]
    env = SharedControlVectorEnv(args.batch, scenario, params)
    records = run_episodes(env, policy_for(args.policy, env.core, env.single_action_space, args.seed),
                           args.episodes, seed=args.seed)
    keys = [k for k in records[0] if k != "walker"]
    means = {k: float(np.mean([float(r[k]) for r in records])) for k in keys}
    return {"scenario": scenario.source or "(table)", "vehicle": scenario.walker.name, "policy": args.policy,
            "action_kind": env.core.kind, "episodes": records, "mean": means,
            **({"check_env_warnings": checked} if checked is not None else {})}
