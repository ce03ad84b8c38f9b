"""Gymnasium: the scripted threshold policy and a random one on sharewalk/SharedControl-v0.

Run: python examples/gym_policies.py [OUT_DIR]
Runs both policies on the demo scenario (a braked walker in the lab, the agent in the place
of the guidance: brakes and bracelets), 8 walkers stepped at once by the vector
environment, and on a single environment through gym.make; prints the mean return and
metrics and writes them to OUT_DIR/policies.json.
"""

import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import sharewalk.envs as envs


def main(out: Path) -> dict:
    results = {}
    vec = gym.make_vec(envs.ENV_ID, num_envs=8)  # one numpy step for the 8 walkers
    for name in ("threshold", "random"):
        policy = envs.policy_for(name, vec.core, vec.single_action_space, seed=1)
        records = envs.run_episodes(vec, policy, episodes=8, seed=0)
        results[name] = {k: float(np.mean([r[k] for r in records]))
                         for k in ("return", "mean_abs_lateral_error_m", "robot_authority_fraction",
                                   "interventions", "collisions", "completed")}
    # the same environment, one walker, as any Gymnasium user steps it
    env = gym.make(envs.ENV_ID)
    policy = envs.ThresholdPolicy(braking=True)
    obs, info = env.reset(seed=0)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs)[0])
        total += reward
        done = terminated or truncated
    results["single threshold episode"] = {"return": total, **info["episode"]}
    out.mkdir(parents=True, exist_ok=True)
    (out / "policies.json").write_text(json.dumps(results, indent=2) + "\n")
    for name, r in results.items():
        print(f"{name:>26}: return {r['return']:8.2f}  mean |l_y| {r['mean_abs_lateral_error_m']:.3f} m  "
              f"robot share {r['robot_authority_fraction']:.2f}  collisions {r['collisions']}  completed {r['completed']}")
    return results


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/gym_policies"))
