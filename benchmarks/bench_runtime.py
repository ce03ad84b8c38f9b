"""Period jitter of the real-time runtime (sharewalk.runtime) at 7 ms, against a bare loop
paced by ``time.sleep`` doing the same controller steps, in the same run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_runtime.py            # 60 s per scenario and loop: about 4 min
    .venv/bin/python benchmarks/bench_runtime.py --quick    # 3 s each
    .venv/bin/python benchmarks/bench_runtime.py --json     # table on stderr, one JSON object on stdout

What is measured
----------------
Two strategies on their scenario's simulated walker (:class:`SimulatedWalkerIO`, wall-clock
time): ``simulated_passivity`` (diff_drive, ``scenarios/simulated_passivity_lab.toml``) and
``variable_stiffness`` (front_steering, ``scenarios/variable_stiffness_section_7_5.toml``,
its 28 motor samples per step). A run that ends (the passivity walker touches a table at
5.7 s, the steering one arrives at 31 s) is followed by a fresh one until the time is up;
the statistics pool every period.

``runtime``
    :meth:`Runtime.run`: absolute deadlines, a sleep to 1 ms before each then a short
    spin, the watchdog's checks, the static frame, the command's check.
``sleep``
    the reference: ``io.read()``, ``controller.step``, ``io.write()`` in a bare loop,
    ``time.sleep`` to the next absolute deadline, nothing else.

Then the command's check alone (per period, on the scenario's first command): the
runtime's (rules precomputed per actuator, scalar compares) against a plain numpy
reference doing the same checks with arrays, ``np.isin`` and ``bounds()`` per call.

Per loop: the period's jitter ``|period - 7 ms|`` (median, p99, max), the wake-up latency
after the deadline (median, p99, max), the work of a period (median: read to write) and
the deadline misses (a period whose work ends after the next deadline). The machine is
not a real-time one: the tails measure its scheduler and load. It reports; it does not
assert.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import sys
import time

import numpy as np

import sharewalk
from sharewalk.runtime import Runtime, RuntimeParams, SimulatedWalkerIO
from sharewalk.sim.scenario import load_scenario

SCENARIOS = {"simulated_passivity": "scenarios/simulated_passivity_lab.toml",
             "variable_stiffness": "scenarios/variable_stiffness_section_7_5.toml"}


def stats(name: str, periods: list[float], latencies: list[float], work: list[float], misses: int,
          nominal: float) -> dict:
    jit = np.abs(np.asarray(periods) - nominal)
    lat = np.asarray(latencies)
    ms = 1e3
    return {"loop": name, "periods": len(latencies), "deadline_misses": misses,
            "jitter_median_ms": float(np.median(jit) * ms), "jitter_p99_ms": float(np.percentile(jit, 99) * ms),
            "jitter_max_ms": float(jit.max() * ms), "latency_median_ms": float(np.median(lat) * ms),
            "latency_p99_ms": float(np.percentile(lat, 99) * ms), "latency_max_ms": float(lat.max() * ms),
            "work_median_ms": float(np.median(work) * ms) if work else float("nan")}


def run_runtime(scenario, seconds: float) -> dict:
    periods, latencies, misses, reasons = [], [], 0, []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        io = SimulatedWalkerIO.from_scenario(scenario)
        rt = Runtime(scenario.controller, io, scenario.path, RuntimeParams.for_scenario(scenario))
        report = rt.run(max(scenario.settings.dt, end - time.monotonic()))
        periods += rt.periods_s
        latencies += rt.latencies
        misses += report.deadline_misses
        reasons.append(report.reason)
    out = stats("runtime", periods, latencies, [], misses, scenario.settings.dt)
    out["ended"] = sorted(set(reasons))
    return out


def run_sleep(scenario, seconds: float) -> dict:
    dt = scenario.settings.dt
    periods, latencies, work, misses = [], [], [], 0
    end = time.monotonic() + seconds
    ctrl = scenario.controller
    while time.monotonic() < end:
        io = SimulatedWalkerIO.from_scenario(scenario)
        state = None
        start = time.monotonic()
        last = None
        for k in range(int(round(scenario.settings.duration / dt))):
            deadline = start + k * dt
            left = deadline - time.monotonic()
            if left > 0:
                time.sleep(left)
            began = time.monotonic()
            latencies.append(began - deadline)
            if last is not None:
                periods.append(began - last)
            last = began
            try:
                obs = io.read()
            except Exception:  # the walker touched a table: a new run
                break
            if state is None:
                state = ctrl.init(1, obs)
            state, command = ctrl.step(state, obs, dt)
            io.write(command)
            done = time.monotonic()
            work.append(done - began)
            if done > start + (k + 1) * dt:
                misses += 1
            if done > end:
                break
            if k % 50 == 0:  # (now and then, outside the timed work) the end of the path: a new run
                x, y, _ = io.pose
                if scenario.path.project(np.array([x]), np.array([y])).s[0] >= scenario.path.length - 1e-9:
                    break
    return stats("sleep", periods, latencies, work, misses, dt)


def runtime_work(scenario, periods: int = 400) -> float:
    """The median work of one runtime period [s] (read to write, on a simulated clock)."""
    from sharewalk.runtime import SimClock

    clock = SimClock()
    io = SimulatedWalkerIO.from_scenario(scenario, clock=clock)
    rt = Runtime(scenario.controller, io, scenario.path, RuntimeParams.for_scenario(scenario), clock=clock,
                 sleep=clock.sleep)
    out = []
    for _ in range(periods):
        t0 = time.perf_counter()
        rt.step()
        out.append(time.perf_counter() - t0)
        if rt.released:
            break
        clock.advance(scenario.settings.dt)
    return float(np.median(out))


def _reference_check(params, actuators, command) -> None:
    """The plain numpy reference of the command's check: per call, arrays for every
    value, ``np.isin``/``np.any`` on them, the actuator's bound looked up with ``bounds()``."""
    def finite(a):
        arr = np.asarray(a, dtype=float)
        if arr.size < 1 or not np.all(np.isfinite(arr)):
            raise ValueError("not finite")
        return arr
    a = finite(command.authority)
    if np.any(a < 0.0) or np.any(a > 1.0):
        raise ValueError("authority")
    if np.any(np.abs(finite(command.omega)) > params.max_omega):
        raise ValueError("omega")
    for name, value in command.actuators.items():
        arr = finite(value)
        if name not in actuators:
            raise ValueError(name)
        rule = params.bounds(name)
        if rule is None:
            continue
        kind, lim = rule
        if kind == "levels" and not np.all(np.isin(arr, lim)):
            raise ValueError(name)
        if kind == "abs" and np.any(np.abs(arr) > lim):
            raise ValueError(name)
        if kind == "range" and (np.any(arr < lim[0]) or np.any(arr > lim[1])):
            raise ValueError(name)


def check_cost(scenario, calls: int = 20_000) -> tuple[float, float]:
    """Per call [s]: the runtime's command check (rules precomputed, scalar compares) and
    the plain numpy reference, on the scenario's first command."""
    from sharewalk.runtime import SimClock

    clock = SimClock()
    io = SimulatedWalkerIO.from_scenario(scenario, clock=clock)
    rt = Runtime(scenario.controller, io, scenario.path, RuntimeParams.for_scenario(scenario), clock=clock,
                 sleep=clock.sleep)
    obs = io.read()
    _, command = scenario.controller.step(scenario.controller.init(1, obs), obs, scenario.settings.dt)
    out = []
    for fn in (lambda: rt._check(command), lambda: _reference_check(rt.params, io.actuators, command)):
        fn()
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        out.append((time.perf_counter() - t0) / calls)
    return out[0], out[1]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="3 s per scenario and loop instead of 60 s")
    p.add_argument("--seconds", type=float, default=None, help="seconds per scenario and loop")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout, the table on stderr")
    args = p.parse_args(argv)
    seconds = args.seconds or (3.0 if args.quick else 60.0)
    out = sys.stderr if args.json else sys.stdout
    print(f"sharewalk {sharewalk.__version__}, Python {platform.python_version()}, numpy {np.__version__}; "
          f"{seconds:g} s per scenario and loop, 7 ms period", file=out)
    head = (f"{'strategy':<20} {'loop':<8} {'periods':>8} {'jitter med/p99/max [ms]':>24} "
            f"{'latency med/p99/max [ms]':>25} {'work [ms]':>9} {'misses':>7}")
    print(head, file=out)
    rows = []
    for name, file in SCENARIOS.items():
        sc = load_scenario(file)
        sc = sc.replace(settings=dataclasses.replace(sc.settings, duration=max(seconds, sc.settings.duration)))
        for loop in (run_runtime, run_sleep):
            r = loop(sc, seconds)
            if loop is run_runtime:
                r["work_median_ms"] = runtime_work(sc) * 1e3
            r["strategy"] = name
            rows.append(r)
            print(f"{name:<20} {r['loop']:<8} {r['periods']:>8} "
                  f"{r['jitter_median_ms']:>8.3f}/{r['jitter_p99_ms']:.3f}/{r['jitter_max_ms']:.3f}"
                  f"{'':>1} {r['latency_median_ms']:>9.3f}/{r['latency_p99_ms']:.3f}/{r['latency_max_ms']:.3f} "
                  f"{r['work_median_ms']:>9.3f} {r['deadline_misses']:>7}", file=out, flush=True)
    print(f"\n{'strategy':<20} {'command check [us/period]':>26} {'numpy reference [us]':>21} {'speed-up':>9}",
          file=out)
    checks = []
    for name, file in SCENARIOS.items():
        ours, ref = check_cost(load_scenario(file))
        checks.append({"strategy": name, "check_us": ours * 1e6, "reference_us": ref * 1e6})
        print(f"{name:<20} {ours * 1e6:>26.2f} {ref * 1e6:>21.2f} {ref / ours:>8.1f}x", file=out, flush=True)
    if args.json:
        print(json.dumps({"seconds": seconds, "rows": rows, "checks": checks}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
