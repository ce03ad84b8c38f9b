"""Speed of the Gymnasium environments (sharewalk.envs): the batched vector env against
Gymnasium's SyncVectorEnv over the single env, the same work in the same run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_envs.py            # B = 1, 100, 10,000; about 1 min
    .venv/bin/python benchmarks/bench_envs.py --quick    # fewer steps
    .venv/bin/python benchmarks/bench_envs.py --json     # table on stderr, one JSON object on stdout

What is measured
----------------
The demo scenario (a braked walker and a drifting person who feels bracelets, in the lab;
7 ms steps, ``frame_skip`` 1), the actions drawn once from the action space (the same for
both), after ``reset(seed=0)`` and a warm-up of 20 steps. For each batch size ``B``:

``vector``
    :class:`~sharewalk.envs.SharedControlVectorEnv` of ``B`` walkers (one numpy step for
    all), ``steps`` vector steps: walker-steps per second = ``B * steps / wall time``.
``sync``
    ``gymnasium.vector.SyncVectorEnv`` of ``B`` :class:`~sharewalk.envs.SharedControlEnv`
    (one Python step per walker), the same number of vector steps (fewer at B = 10,000,
    where it is slow: the count is reported). Both autoreset (next step) the same way;
    their results are equal (``tests/envs``), so the work is the same.

The ratio ``vector / sync`` is the speed-up of the batch axis. It reports; it does not
assert.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time

import numpy as np
from gymnasium.vector import SyncVectorEnv

import sharewalk
from sharewalk.envs import SharedControlEnv, SharedControlVectorEnv
from sharewalk.envs.shared_control import load_env_scenario


def _time(env, actions: np.ndarray, steps: int) -> float:
    env.reset(seed=0)
    for k in range(20):
        env.step(actions[k % len(actions)])
    start = time.perf_counter()
    for k in range(steps):
        env.step(actions[k % len(actions)])
    return time.perf_counter() - start


def measure(batch: int, steps: int, sync_steps: int) -> dict:
    scenario, params = load_env_scenario(None)
    vec = SharedControlVectorEnv(batch, scenario, params)
    rng = np.random.default_rng(0)
    actions = np.stack([rng.integers(0, 3, size=(batch, 2)) for _ in range(50)])
    wall = _time(vec, actions, steps)
    t0 = time.perf_counter()
    sync = SyncVectorEnv([lambda: SharedControlEnv(scenario, params) for _ in range(batch)])
    build = time.perf_counter() - t0
    sync_wall = _time(sync, actions, sync_steps)
    v_rate, s_rate = batch * steps / wall, batch * sync_steps / sync_wall
    return {"batch": batch, "vector_steps": steps, "vector_wall_s": wall, "vector_walker_steps_per_s": v_rate,
            "vector_steps_per_s": steps / wall, "sync_steps": sync_steps, "sync_wall_s": sync_wall,
            "sync_build_s": build, "sync_walker_steps_per_s": s_rate, "ratio_vector_over_sync": v_rate / s_rate}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer steps")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout, the table on stderr")
    args = p.parse_args(argv)
    plan = [(1, 2000, 2000), (100, 500, 100), (10_000, 50, 3)] if not args.quick else \
        [(1, 300, 300), (100, 100, 20), (10_000, 10, 2)]
    rows = [measure(*cfg) for cfg in plan]
    out = sys.stderr if args.json else sys.stdout
    print(f"sharewalk {sharewalk.__version__}, Python {platform.python_version()}, numpy {np.__version__}", file=out)
    print(f"{'B':>7} {'vector ws/s':>13} {'env steps/s':>12} {'sync ws/s':>11} {'vector/sync':>12}", file=out)
    for r in rows:
        print(f"{r['batch']:>7} {r['vector_walker_steps_per_s']:>13,.0f} {r['vector_steps_per_s']:>12,.0f} "
              f"{r['sync_walker_steps_per_s']:>11,.0f} {r['ratio_vector_over_sync']:>11.1f}x", file=out)
    if args.json:
        sys.stdout.write(json.dumps({"figures": rows}) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
