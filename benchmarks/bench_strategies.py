"""Speed of the chapter 6-7 strategies and their plants, one control step at a time.

Run from the repository root::

    .venv/bin/python benchmarks/bench_strategies.py [--quick] [--json]

Figures (each call timed on its own with ``time.perf_counter_ns``, after a warm-up; the
returned state is fed back into the next call):

* ``<name>_b1``: median and p90 [us] of one controller ``step`` for one walker. The
  FriWalk's control period is 7 ms; a step should take a small share of it (target:
  median <= 50 us, as in run_all.py).
* ``<name>_b10k``: walker-steps per second of the same step for 10,000 walkers.
* ``diff_drive_plant_b1`` / ``_b10k``: one step of the diff-drive plant (motor lag and
  encoder noise included).

Each figure is timed twice in the same run, one right after the other: with the compiled
kernels (``kernels.use("numba")``, when numba is installed) and with their numpy
references (``kernels.use("numpy")``); the table shows both and their ratio. In the JSON,
each figure's ``median_us``, ``p90_us`` and ``walker_steps_per_s`` are the compiled ones
(the numpy ones without numba), ``numpy`` holds the numpy ones and ``numpy_over_compiled``
the ratio of the medians.

The observation is fixed: a walker at (0.5, 0.3) m, heading 0.4 rad, v = 1 m/s, on the
clothoid spline through (0,0), (4,1), (8,0), (12,2), (20,0).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from sharewalk import kernels
from sharewalk.control import Command, Observation, PassivityParams, SimulatedPassivity
from sharewalk.geometry import Path
from sharewalk.models import DiffDriveWalker, UserIntent

try:  # imported before the kernels compile (kernels.warm_up), so that its scalar helpers compile too
    from sharewalk.control.stiffness import RigidSteering, StiffnessParams, VariableStiffness
except ImportError:  # chapter 7 not installed in this checkout
    VariableStiffness = None  # type: ignore[assignment,misc]

WAYPOINTS = [[0.0, 0.0], [4.0, 1.0], [8.0, 0.0], [12.0, 2.0], [20.0, 0.0]]
DT = 0.007


def observation(batch: int) -> Observation:
    full = lambda v: np.full(batch, v)  # noqa: E731
    return Observation(0.0, full(0.5), full(0.3), full(0.4), full(1.0), full(0.1), phi=full(0.05),
                       phi_rate=full(0.0))


def time_calls(step: Callable[[Any], Any], state: Any, calls: int, warmup: int) -> tuple[np.ndarray, Any]:
    for _ in range(warmup):
        state = step(state)
    out = np.empty(calls)
    for k in range(calls):
        t0 = time.perf_counter_ns()
        state = step(state)
        out[k] = (time.perf_counter_ns() - t0) / 1e3
    return out, state


def controllers(path: Path) -> dict[str, Any]:
    """The strategies to time, by figure name."""
    out: dict[str, Any] = {"simulated_passivity": SimulatedPassivity(path, PassivityParams())}
    if VariableStiffness is None:
        return out
    out["variable_stiffness"] = VariableStiffness(path, StiffnessParams(), front_distance=0.6)
    out["rigid_steering"] = RigidSteering(path, StiffnessParams(), front_distance=0.6)
    return out


def _stats(times: np.ndarray, batch: int) -> dict[str, float]:
    median = float(np.median(times))
    return {"median_us": median, "p90_us": float(np.percentile(times, 90)),
            "walker_steps_per_s": batch / (median * 1e-6)}


def _time(us: float) -> str:
    return f"{us:8.1f} us" if us < 1e4 else f"{us / 1e3:8.2f} ms"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    calls_1, calls_big = (2000, 30) if args.quick else (20000, 200)
    backends = ("numba", "numpy") if kernels.numba_available() else ("numpy",)
    if "numba" in backends:
        with kernels.use("numba"):
            kernels.warm_up()
    path = Path.from_waypoints(WAYPOINTS)
    walker = DiffDriveWalker()
    figures: list[tuple[str, int, Callable[[], tuple[Callable[[Any], Any], Any]]]] = []
    for name, ctrl in controllers(path).items():
        for batch in (1, 10_000):
            def setup(c: Any = ctrl, b: int = batch) -> tuple[Callable[[Any], Any], Any]:
                obs = observation(b)
                return (lambda s: c.step(s, obs, DT)[0]), c.init(b, obs)
            figures.append((f"{name}_b{1 if batch == 1 else '10k'}", batch, setup))
    for batch in (1, 10_000):
        def plant(b: int = batch) -> tuple[Callable[[Any], Any], Any]:
            intent = UserIntent(np.full(b, 0.8), np.full(b, 0.1))
            cmd = Command(authority=np.ones(b), omega=np.zeros(b),
                          actuators={"motor_right": np.full(b, 8.0), "motor_left": np.full(b, 7.0)})
            return (lambda s: walker.step(s, intent, cmd, DT)[0]), walker.init(np.zeros((b, 3)))
        figures.append((f"diff_drive_plant_b{1 if batch == 1 else '10k'}", batch, plant))

    results: dict[str, dict[str, Any]] = {}
    for key, batch, setup in figures:
        calls = calls_1 if batch == 1 else calls_big
        timed: dict[str, dict[str, float]] = {}
        for backend in backends:  # the same figure on both backends, one right after the other
            with kernels.use(backend):
                step, state = setup()
                times, _ = time_calls(step, state, calls, max(10, calls // 10))
            timed[backend] = _stats(times, batch)
        best = timed[backends[0]]
        results[key] = {**best, "backend": backends[0], "numpy": timed["numpy"],
                        "numpy_over_compiled": timed["numpy"]["median_us"] / best["median_us"]}
    out = sys.stderr if args.json else sys.stdout
    print(f"{'':26s}  {'compiled (numba) median':>23s}  {'p90':>11s}  {'numpy median':>12s}  {'p90':>11s}  "
          f"{'numpy/compiled':>14s}  {'walker-steps/s':>8s}", file=out)
    for key, r in results.items():
        n = r["numpy"]
        compiled = (f"{_time(r['median_us']):>23s}  {_time(r['p90_us']):>11s}" if r["backend"] == "numba"
                    else f"{'-':>23s}  {'-':>11s}")
        print(f"{key:26s}  {compiled}  {_time(n['median_us']):>12s}  {_time(n['p90_us']):>11s}  "
              f"{r['numpy_over_compiled']:13.1f}x  {r['walker_steps_per_s'] / 1e6:8.2f} M",
              file=out)
    if args.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
