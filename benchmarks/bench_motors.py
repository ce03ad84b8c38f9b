"""Speed of the steering-motor model (sharewalk.models.motors), both kernel backends, with its targets.

Run from the repository root::

    .venv/bin/python benchmarks/bench_motors.py            # full run, about 25 s
    .venv/bin/python benchmarks/bench_motors.py --quick    # fewer repetitions, about 6 s
    .venv/bin/python benchmarks/bench_motors.py --json     # table on stderr, JSON on stdout
    .venv/bin/python benchmarks/bench_motors.py --check    # exit 1 if a target is missed
    .venv/bin/python -m pytest benchmarks/bench_motors.py  # the same steps under pytest-benchmark

Every figure is measured in the same run with both backends of the kernel ``motors.step``
(:mod:`sharewalk.kernels`): the numpy reference (``SHAREWALK_KERNELS=numpy``) and the
numba-compiled loop (``numba``), and the table gives their ratio (reference time /
compiled time). Without numba only the reference is timed.

The figures
-----------
1. ``motors_b1``: one :meth:`SteeringMotors.step` over the 7 ms control period (the
   default 28 drive samples: speed loops, field-oriented PI current loops with voltage
   saturation, exact R-L update, virtual-axis mechanics and Ackermann gains at every
   sample), velocity tracking, for a batch of one walker. Each call is timed on its own;
   the returned state is fed back into the next call. Reported: median and p90 [us].
   **Target (compiled): median <= 150 us**, so that the walker step below stays within
   its target with the rest of the walker on top.
2. ``motors_b1000``, ``motors_b10000``: the same step for 1,000 and 10,000 walkers, half
   in velocity and half in torque tracking. Reported: walker-steps per second = batch /
   median call time. For information; no target.
3. ``walker_b1``: one whole :meth:`FrontSteeringWalker.step` (the ``"front_steering"``
   plant: the steering command from a requested curvature, the user's hands on the
   column, the motor step, the Ackermann angles and the pose update) for one walker
   pushed at 1 m/s, fed back. Reported: median [us] and the real-time factor (7 ms /
   median). **Target (compiled): >= 30x real time** (median <= 233 us).

Timing uses ``time.perf_counter_ns`` with the garbage collector enabled; every figure is
warmed up first (which compiles the kernel, or loads it from numba's on-disk cache).
Timings depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from sharewalk import kernels
from sharewalk.contract import Command
from sharewalk.models.motors import SteeringMotors
from sharewalk.models.walkers import FrontSteeringWalker, UserIntent

DT = 0.007  # the FriWalk's control period [s]
TARGET_MOTORS_B1_US = 150.0
TARGET_WALKER_REALTIME = 30.0
REFERENCE, COMPILED = "numpy", "numba"


def backends() -> tuple[str, ...]:
    """The backends timed: the numpy reference, and the compiled kernel when numba imports."""
    return (REFERENCE, COMPILED) if kernels.numba_available() else (REFERENCE,)


def _inputs(batch: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mode (alternating velocity / torque tracking for a batch), references, user torque."""
    mode = (np.arange(batch) % 2 == 0).astype(float)
    rate = np.full(batch, 0.3)
    torque = np.full(batch, 0.5)
    user = 0.2 * np.sin(np.arange(batch))
    return mode, rate, torque, user


def _timed(step: Callable[[], None], calls: int, warmup: int) -> np.ndarray:
    for _ in range(warmup):
        step()
    clock = time.perf_counter_ns
    out = np.empty(calls, dtype=np.int64)
    for k in range(calls):
        t0 = clock()
        step()
        out[k] = clock() - t0
    return out


def time_steps(batch: int, calls: int, warmup: int) -> np.ndarray:
    """Per-call wall times [ns] of ``SteeringMotors.step`` with the current backend,
    feeding each state back in."""
    sm = SteeringMotors()
    holder = [sm.init(batch, np.linspace(-0.5, 0.5, batch))]
    mode, rate, torque, user = _inputs(batch)
    step = sm.step

    def one() -> None:
        holder[0] = step(holder[0], mode, rate, torque, user, DT)

    out = _timed(one, calls, warmup)
    if not all(np.all(np.isfinite(f)) for f in holder[0]):
        raise RuntimeError("SteeringMotors.step returned a non-finite state")
    return out


def time_walker(calls: int, warmup: int) -> np.ndarray:
    """Per-call wall times [ns] of ``FrontSteeringWalker.step`` (one walker, a requested
    curvature with authority: velocity tracking of its steering angle) with the current backend."""
    walker = FrontSteeringWalker()
    holder = [walker.init(np.zeros((1, 3)))]
    intent = UserIntent(np.ones(1), np.array([0.2]))
    command = Command(np.ones(1), np.zeros(1), curvature=np.array([0.5]))
    step = walker.step

    def one() -> None:
        holder[0], _ = step(holder[0], intent, command, DT)

    out = _timed(one, calls, warmup)
    if not np.all(np.isfinite(holder[0].phi)):
        raise RuntimeError("FrontSteeringWalker.step returned a non-finite state")
    return out


def _stats(ns: np.ndarray) -> dict[str, float]:
    us = ns.astype(float) / 1e3
    return {"n": int(us.size), "median_us": float(np.median(us)), "p90_us": float(np.percentile(us, 90)),
            "p99_us": float(np.percentile(us, 99)), "min_us": float(us.min())}


def _figure(per_backend: dict[str, dict[str, float]], batch: int) -> dict[str, Any]:
    fig: dict[str, Any] = {"batch": batch, **per_backend}
    for st in per_backend.values():
        st["walker_steps_per_s"] = batch / (st["median_us"] * 1e-6)
        st["realtime_factor"] = DT * 1e6 / st["median_us"]
    if COMPILED in per_backend:
        fig["ratio"] = per_backend[REFERENCE]["median_us"] / per_backend[COMPILED]["median_us"]
    return fig


def run_all(quick: bool) -> dict[str, dict[str, Any]]:
    # (calls, warm-up calls) per figure for the reference and the compiled backend
    plan: dict[str, tuple[int, dict[str, tuple[int, int]]]] = {
        "motors_b1": (1, {REFERENCE: (200, 20) if quick else (1_000, 50),
                          COMPILED: (2_000, 100) if quick else (10_000, 500)}),
        "motors_b1000": (1_000, {REFERENCE: (20, 2) if quick else (100, 5),
                                 COMPILED: (50, 5) if quick else (300, 20)}),
        "motors_b10000": (10_000, {REFERENCE: (5, 1) if quick else (20, 2),
                                   COMPILED: (10, 2) if quick else (50, 5)}),
        "walker_b1": (1, {REFERENCE: (200, 20) if quick else (1_000, 50),
                          COMPILED: (2_000, 100) if quick else (10_000, 500)}),
    }
    timed: dict[str, dict[str, dict[str, float]]] = {key: {} for key in plan}
    for backend in backends():
        with kernels.use(backend):
            kernels.warm_up(("motors.step",))
            for key, (batch, calls) in plan.items():
                n, warm = calls[backend]
                ns = time_walker(n, warm) if key == "walker_b1" else time_steps(batch, n, warm)
                timed[key][backend] = _stats(ns)
    results = {key: _figure(timed[key], batch) for key, (batch, _) in plan.items()}
    best = COMPILED if COMPILED in timed["motors_b1"] else REFERENCE
    motors, walker = results["motors_b1"], results["walker_b1"]
    motors.update(target_us=TARGET_MOTORS_B1_US, target_backend=best,
                  meets_target=motors[best]["median_us"] <= TARGET_MOTORS_B1_US)
    walker.update(target_realtime_factor=TARGET_WALKER_REALTIME, target_backend=best,
                  meets_target=walker[best]["realtime_factor"] >= TARGET_WALKER_REALTIME)
    return results


def _time(us: float) -> str:
    return f"{us:8.1f} us" if us < 1e4 else f"{us / 1e3:8.2f} ms"


def render(results: dict[str, dict[str, Any]], elapsed: float, out: Any) -> None:
    try:
        import numba

        numba_version = f"numba {numba.__version__}"
    except ImportError:
        numba_version = "numba not installed: numpy reference only"
    print(f"sharewalk steering-motor benchmark; Python {platform.python_version()}, numpy {np.__version__}, "
          f"{numba_version}, {platform.machine()}, {os.cpu_count()} CPUs", file=out)
    print(f"  {'':22s}  {'numpy reference':>24s}  {'compiled (numba)':>24s}  {'ratio':>6s}", file=out)
    labels = {"motors_b1": "motors step, B=1", "motors_b1000": "motors step, B=1,000",
              "motors_b10000": "motors step, B=10,000", "walker_b1": "walker step, B=1"}
    for key, label in labels.items():
        fig = results[key]
        cells = []
        for backend in (REFERENCE, COMPILED):
            st = fig.get(backend)
            if st is None:
                cells.append(f"{'-':>24s}")
            elif fig["batch"] == 1:
                cells.append(f"{_time(st['median_us'])} ({st['realtime_factor']:6.1f}x RT)")
            else:
                cells.append(f"{_time(st['median_us'])} ({st['walker_steps_per_s'] / 1e6:5.2f} M/s)")
        ratio = f"{fig['ratio']:5.1f}x" if "ratio" in fig else f"{'-':>6s}"
        note = ""
        if key == "motors_b1":
            note = f"  target <= {TARGET_MOTORS_B1_US:.0f} us: {'yes' if fig['meets_target'] else 'NO'}"
        elif key == "walker_b1":
            note = f"  target >= {TARGET_WALKER_REALTIME:.0f}x RT: {'yes' if fig['meets_target'] else 'NO'}"
        print(f"  {label:22s}: {cells[0]}  {cells[1]}  {ratio}{note}", file=out)
    print("  medians; RT = real time (7 ms / median), M/s = million walker-steps per second; "
          f"total benchmark time {elapsed:.1f} s", file=out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    parser.add_argument("--json", action="store_true", help="table on stderr, one JSON object on stdout")
    parser.add_argument("--check", action="store_true", help="exit with status 1 if a target is missed")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    results = run_all(args.quick)
    elapsed = time.perf_counter() - start
    render(results, elapsed, sys.stderr if args.json else sys.stdout)
    if args.json:
        sys.stdout.write(json.dumps({"mode": "quick" if args.quick else "full", "dt": DT,
                                     "elapsed_s": elapsed, "results": results}) + "\n")
    missed = not (results["motors_b1"]["meets_target"] and results["walker_b1"]["meets_target"])
    return 1 if (args.check and missed) else 0


# ------------------------------------------------------------------ pytest-benchmark
def _bench(benchmark: Any, backend: str, batch: int) -> None:
    if backend == COMPILED and not kernels.numba_available():
        import pytest

        pytest.skip("numba is not installed")
    with kernels.use(backend):
        kernels.warm_up(("motors.step",))
        sm = SteeringMotors()
        holder = [sm.init(batch, np.linspace(-0.5, 0.5, batch))]
        mode, rate, torque, user = _inputs(batch)

        def one() -> None:
            holder[0] = sm.step(holder[0], mode, rate, torque, user, DT)

        benchmark(one)
    assert all(np.all(np.isfinite(f)) for f in holder[0])


def test_step_b1(benchmark: Any) -> None:
    _bench(benchmark, COMPILED, 1)


def test_step_b1000(benchmark: Any) -> None:
    _bench(benchmark, COMPILED, 1000)


def test_step_b1_reference(benchmark: Any) -> None:
    _bench(benchmark, REFERENCE, 1)


def test_step_b1000_reference(benchmark: Any) -> None:
    _bench(benchmark, REFERENCE, 1000)


def test_walker_b1(benchmark: Any) -> None:
    if not kernels.numba_available():
        import pytest

        pytest.skip("numba is not installed")
    with kernels.use(COMPILED):
        kernels.warm_up(("motors.step",))
        walker = FrontSteeringWalker()
        holder = [walker.init(np.zeros((1, 3)))]
        intent = UserIntent(np.ones(1), np.array([0.2]))
        command = Command(np.ones(1), np.zeros(1), curvature=np.array([0.5]))

        def one() -> None:
            holder[0], _ = walker.step(holder[0], intent, command, DT)

        benchmark(one)
    assert np.all(np.isfinite(holder[0].phi))


if __name__ == "__main__":
    sys.exit(main())
