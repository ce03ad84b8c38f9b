"""Wall time of ``strategy-comparison`` (issue 20: target <= 2 minutes) and its walker-steps per second.

Run from the repository root::

    .venv/bin/python benchmarks/bench_comparison.py           # the full experiment, about 5 minutes in all
    .venv/bin/python benchmarks/bench_comparison.py --quick   # lab only, 10 people
    .venv/bin/python benchmarks/bench_comparison.py --json    # table on stderr, one JSON object on stdout

Rows (one repetition each: a row is itself minutes of simulation):

``cli``
    ``sharewalk experiment strategy-comparison --out TMP`` in a subprocess: the wall time
    a user sees (start-up, planning, every simulation, the plain-walker baselines, the
    table, the figure and the files). The target is this row.
``experiment``
    :func:`~sharewalk.experiments.run_experiment` in this process (no files, no figure),
    after a tiny warm-up run (the compiled kernels, the lazy imports).
``plain_simulations``
    the reference of the same work without the experiment's bookkeeping: the same
    strategies, routes and people, each batch a direct :func:`~sharewalk.sim.simulate_walkers`
    with the default log interval, no log kept, no comfort writer, no progress, no
    aggregation.
``with_comfort_writer``
    the same direct calls with the comfort writer (every step logged to it): the cost of
    the comfort metric itself.

walker-steps: the 7 ms steps every walker simulated (sum over the walkers of their
simulated time over dt, the strategies', the plain walkers' and the probes' batches: the
experiment's own count, ``summary["walker_steps"]``), the same in every row.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path as FsPath

import numpy as np

ROOT = FsPath(__file__).resolve().parents[1]


def _settings(quick: bool) -> tuple[dict, int]:
    if quick:
        return {"comparison": {"maps": ["lab"]}}, 10
    return {}, 30


def _cli_args(settings: dict, users: int, out: str) -> list[str]:
    args = [str(ROOT / ".venv" / "bin" / "sharewalk"), "experiment", "strategy-comparison", "--out", out,
            "--runs", str(users), "--json"]
    for option, table in settings.items():
        for key, value in table.items():
            args += ["--set", f"{option}.{key}={json.dumps(value)}"]
    return args


def measure_cli(settings: dict, users: int) -> float:
    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        subprocess.run(_cli_args(settings, users, out), check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, env={**os.environ, "MPLBACKEND": "Agg"})
        return time.perf_counter() - t


def measure_experiment(settings: dict, users: int) -> tuple[float, dict]:
    from sharewalk.experiments import run_experiment

    t = time.perf_counter()
    result = run_experiment("strategy-comparison", runs=users, seed=0, settings=settings)
    return time.perf_counter() - t, result.summary


def measure_plain(summary: dict, users: int, with_writer: bool) -> float:
    """The experiment's simulations called directly (module docstring)."""
    from sharewalk.experiments.comparison import plan_routes, strategy_setups
    from sharewalk.metrics.comfort import ComfortWriter
    from sharewalk.models.walkers import WALKERS
    from sharewalk.sim.loop import SimSettings, simulate_walkers
    from sharewalk.users.population import PopulationParams, PopulationUser

    routes = plan_routes(summary["maps"])
    setups = strategy_setups()
    people = PopulationParams()
    batches = [(setups[s], r, people) for s in summary["strategies"] for r in routes]
    extra = [v for v in summary["plain_walker_baselines"] if not (v == "braked" and "none" in summary["strategies"])]
    batches += [(type(setups["none"])(v, setups["none"].controller_for, 0.0, ()), r, people)
                for v in extra for r in routes]
    probe = summary.get("probes", {}).get("variable_stiffness_soft_grip")
    if probe is not None:  # the grip hypothesis's rerun (summary["probes"])
        soft = PopulationParams(hand_stiffness=probe["hand_stiffness_nm_per_rad"])
        batches += [(setups["variable_stiffness"], r, soft) for r in routes]
    t = time.perf_counter()
    for setup, route, params in batches:
        walker = WALKERS[setup.vehicle]()
        path = route["path"]
        user = PopulationUser(path, params, plant=walker.name, geometry=walker.geometry)
        kw = dict(log_every=1) if with_writer else {}
        writers = [ComfortWriter(0.007)] if with_writer else []
        simulate_walkers(path, walker, user, setup.controller_for(path), np.tile(route["pose"], (users, 1)),
                         SimSettings(duration=60.0, actuation_delay=setup.delay, stop_on_collision=False, **kw),
                         seed=0, world=route["world"], keep_log=False, writers=writers)
    return time.perf_counter() - t


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="lab only, 10 people")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout, the table on stderr")
    args = ap.parse_args()
    settings, users = _settings(args.quick)
    out = sys.stderr if args.json else sys.stdout
    print(f"strategy-comparison, {users} people, {settings or 'lab and department'}; "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores", file=out)
    # warm-up: the compiled kernels and the lazy imports, so that no row pays them
    measure_experiment({"comparison": {"maps": ["lab"], "routes_per_map": 1, "duration_s": 2.0}}, 2)
    t_exp, summary = measure_experiment(settings, users)
    steps_all = float(sum(summary["walker_steps"].values()))  # the strategies', plain walkers' and probes' batches
    rows = {"cli": measure_cli(settings, users), "experiment": t_exp,
            "plain_simulations": measure_plain(summary, users, with_writer=False),
            "with_comfort_writer": measure_plain(summary, users, with_writer=True)}
    ref = rows["plain_simulations"]
    print(f"\n{'row':<22}{'wall [s]':>10}{'walker-steps/s':>16}{'vs plain':>10}", file=out)
    for name, wall in rows.items():
        print(f"{name:<22}{wall:>10.1f}{steps_all / wall:>16,.0f}{wall / ref:>10.2f}", file=out)
    print(f"\nwalker-steps: {steps_all:,.0f}; target: cli <= 120 s "
          f"({'met' if rows['cli'] <= 120.0 else 'NOT met'})", file=out)
    if args.json:
        print(json.dumps({"users": users, "settings": settings, "wall_s": rows, "walker_steps": steps_all,
                          "walker_steps_per_s": {k: steps_all / v for k, v in rows.items()},
                          "target_met": rows["cli"] <= 120.0}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
