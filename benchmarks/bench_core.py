"""Speed benchmarks of the sharewalk core, with the targets they are held to.

Run from the repository root::

    .venv/bin/python benchmarks/bench_core.py            # full run, about 30 s
    .venv/bin/python benchmarks/bench_core.py --quick    # fewer repetitions, < 30 s
    .venv/bin/python benchmarks/bench_core.py --json     # table on stderr, JSON on stdout
    .venv/bin/python benchmarks/bench_core.py --check    # exit 1 if a target is missed

All timing uses ``time.perf_counter_ns`` (or ``time.perf_counter`` for whole runs) and
numpy statistics; nothing beyond the project's own dependencies is needed. Every
benchmark warms up before it measures. The garbage collector stays enabled, as in a
real control loop, so the upper percentiles include its occasional pauses.

The figures
-----------
1. ``attitude_b1``: one step of the attitude law (6.2) (:class:`AttitudeLaw`), which
   includes the update of its dynamic Frenet frame (4.7) and the path evaluation at the
   frame's abscissa, for a batch of one walker. Each call is timed on its own; the
   returned state is fed back into the next call. Reported: median and p90 [us].
   **Target: median <= 50 us** (a small share of the FriWalk's 7 ms control period,
   leaving the rest for estimation, I/O and the authority-sharing logic).
2. ``attitude_b10k``: the same step for a batch of 10,000 walkers, timed per call.
   Reported: walker-steps per second = 10,000 / median call time.
   **Target: >= 5 million walker-steps/s** (Monte Carlo studies of thousands of walkers
   over minutes of simulated walking).
3. ``soetanto_b1`` and ``soetanto_b10k``: the same two measurements for the law of
   Theorem 1 (2.12) (:class:`SoetantoLaw`). For information; no target.
4. ``sim_b1`` and ``sim_b1000``: the whole simulation loop
   (:func:`sharewalk.sim.simulate_walkers`) with a unicycle walker, a constant-speed
   drifting user and the attitude law, for 1 and 1,000 walkers. Each call is timed as a
   whole (user seeding, closest-point projection of every walker at every step, logging
   and the final metrics included). Reported: simulated steps per second and
   walker-steps per second; the real-time factor (simulated time / wall time) is in the
   details. For information; no target.
5. ``sim_memory_b1000``: the peak memory (``tracemalloc``) of the ``sim_b1000`` run,
   once keeping its log in memory (the default) and once with ``keep_log=False`` (the
   metrics from running statistics: ``sharewalk run --no-log``). Reported: the peak of
   the metrics-only run [MiB]; the full-log peak and their ratio are in the details. For
   information; no target.
6. ``demo``: ``sharewalk demo --out <tmpdir>`` end to end as a subprocess (interpreter
   start-up, imports, two 1-walker simulations, metrics, ``log.npz`` and two PNG
   figures). Reported: median wall time [s]. **Target: <= 10 s.**

The controller benchmarks use a fixed observation (a walker at (0.5, 0.3) m, heading
0.1 rad, v = 1 m/s) on the clothoid spline through (0,0), (4,1), (8,0), (12,2), (20,0);
because the frame velocity (4.7) pulls ``s`` towards the walker, the frame settles near
the walker's closest point instead of running off the path.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from sharewalk import __version__ as sharewalk_version
from sharewalk.control import AttitudeLaw, Observation, SoetantoLaw
from sharewalk.geometry import Path
from sharewalk.models import UnicycleWalker
from sharewalk.sim import SimSettings, simulate_walkers
from sharewalk.users import ConstantSpeed, DriftSteering, SimulatedUser

WAYPOINTS = [[0.0, 0.0], [4.0, 1.0], [8.0, 0.0], [12.0, 2.0], [20.0, 0.0]]
DT = 0.007  # the FriWalk's control period [s] (SimSettings default)

TARGET_STEP_MEDIAN_US = 50.0
TARGET_BATCH_RATE = 5e6
TARGET_DEMO_S = 10.0


@dataclass(frozen=True)
class Config:
    """Repetition counts of one benchmark run."""

    step_calls_b1: int
    step_warmup_b1: int
    step_calls_batch: int
    step_warmup_batch: int
    batch: int
    sim_duration_b1: float  # simulated seconds
    sim_repeats_b1: int
    sim_duration_b1000: float
    sim_repeats_b1000: int
    demo_repeats: int


FULL = Config(step_calls_b1=20_000, step_warmup_b1=2_000, step_calls_batch=200,
              step_warmup_batch=20, batch=10_000, sim_duration_b1=10.0, sim_repeats_b1=3,
              sim_duration_b1000=10.0, sim_repeats_b1000=3, demo_repeats=3)
QUICK = Config(step_calls_b1=5_000, step_warmup_b1=500, step_calls_batch=50,
               step_warmup_batch=5, batch=10_000, sim_duration_b1=5.0, sim_repeats_b1=1,
               sim_duration_b1000=2.0, sim_repeats_b1000=1, demo_repeats=1)


@dataclass
class Figure:
    """One reported figure: a headline value, its target (if any) and details."""

    key: str
    label: str
    value: float
    unit: str
    target: float | None = None
    #: "max" if the value must not exceed the target, "min" if it must reach it.
    sense: str | None = None
    detail: str = ""
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def meets_target(self) -> bool | None:
        if self.target is None:
            return None
        return self.value <= self.target if self.sense == "max" else self.value >= self.target

    def target_text(self) -> str:
        if self.target is None:
            return "-"
        return f"{'<=' if self.sense == 'max' else '>='} {_fmt(self.target)} {self.unit}"

    def as_json(self) -> dict[str, Any]:
        return {"label": self.label, "value": self.value, "unit": self.unit,
                "target": self.target, "target_sense": self.sense,
                "meets_target": self.meets_target, **self.stats}


# --------------------------------------------------------------------------- helpers
def _fmt(x: float) -> str:
    """Compact human formatting: 5e6 -> '5.00 M', 46.4 -> '46.4'."""
    if abs(x) >= 1e6:
        return f"{x / 1e6:.2f} M"
    if abs(x) >= 1e4:
        return f"{x / 1e3:.1f} k"
    if abs(x) >= 100:
        return f"{x:.0f}"
    if abs(x) >= 10:
        return f"{x:.1f}"
    return f"{x:.2f}"


def _ns_stats(ns: np.ndarray) -> dict[str, float]:
    """Summary of per-call times given in nanoseconds, returned in microseconds."""
    us = ns.astype(float) / 1e3
    return {"n": int(us.size), "median_us": float(np.median(us)),
            "p90_us": float(np.percentile(us, 90)), "p99_us": float(np.percentile(us, 99)),
            "mean_us": float(us.mean()), "min_us": float(us.min()), "max_us": float(us.max())}


def timer_overhead_ns(n: int = 20_000) -> float:
    """Median cost of one back-to-back pair of ``perf_counter_ns`` calls [ns]."""
    clock = time.perf_counter_ns
    d = np.empty(n, dtype=np.int64)
    for k in range(n):
        t0 = clock()
        d[k] = clock() - t0
    return float(np.median(d))


def cpu_model() -> str:
    """CPU model name (from /proc/cpuinfo on Linux, else ``platform.processor()``)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_info() -> dict[str, Any]:
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": cpu_model(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "sharewalk": sharewalk_version,
        "cpu_count": os.cpu_count(),
        "cpu_affinity": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
    }


def make_path() -> Path:
    return Path.from_waypoints(WAYPOINTS)


def fixed_observation(batch: int) -> Observation:
    """The observation of the controller benchmarks (see the module docstring)."""
    return Observation(0.0, np.full(batch, 0.5), np.full(batch, 0.3), np.full(batch, 0.1),
                       np.ones(batch), np.zeros(batch))


# ---------------------------------------------------------------------- benchmarks
def time_law_steps(law: Any, batch: int, calls: int, warmup: int) -> np.ndarray:
    """Per-call wall times [ns] of ``law.step``, feeding each returned state back in."""
    obs = fixed_observation(batch)
    state = law.init(batch, obs)
    step = law.step
    clock = time.perf_counter_ns
    for _ in range(warmup):
        state, _cmd = step(state, obs, DT)
    out = np.empty(calls, dtype=np.int64)
    for k in range(calls):
        t0 = clock()
        state, _cmd = step(state, obs, DT)
        out[k] = clock() - t0
    if not np.all(np.isfinite(_cmd.omega)):
        raise RuntimeError(f"{type(law).__name__} returned a non-finite command")
    return out


def bench_law_single(key: str, label: str, law: Any, cfg: Config,
                     target: float | None) -> Figure:
    st = _ns_stats(time_law_steps(law, 1, cfg.step_calls_b1, cfg.step_warmup_b1))
    return Figure(key, label, st["median_us"], "us", target, "max" if target else None,
                  detail=f"p90 {st['p90_us']:.1f} us, p99 {st['p99_us']:.1f} us; "
                         f"{st['n']} steps",
                  stats=st)


def bench_law_batch(key: str, label: str, law: Any, cfg: Config,
                    target: float | None) -> Figure:
    st = _ns_stats(time_law_steps(law, cfg.batch, cfg.step_calls_batch, cfg.step_warmup_batch))
    rate = cfg.batch / (st["median_us"] * 1e-6)
    st.update(batch=cfg.batch, walker_steps_per_s=rate)
    return Figure(key, label, rate, "walker-steps/s", target, "min" if target else None,
                  detail=f"call median {st['median_us'] / 1e3:.3f} ms, "
                         f"p90 {st['p90_us'] / 1e3:.3f} ms; {st['n']} calls",
                  stats=st)


def bench_sim(key: str, label: str, path: Path, batch: int, duration: float,
              repeats: int) -> Figure:
    """Whole ``simulate_walkers`` calls; the median wall time gives the rates."""
    walker = UnicycleWalker()
    user = SimulatedUser(path, ConstantSpeed(mean=1.0), DriftSteering())
    law = AttitudeLaw(path)
    pose = np.tile([0.0, 0.3, 0.0], (batch, 1))

    def run(seconds: float) -> tuple[float, int]:
        t0 = time.perf_counter()
        res = simulate_walkers(path, walker, user, law, pose, SimSettings(duration=seconds), seed=1)
        wall = time.perf_counter() - t0
        return wall, int(res.log["t"].shape[0])  # log_every = 1: one row per step

    run(0.1)  # warm-up: imports, caches
    walls, steps = [], 0
    for _ in range(repeats):
        wall, steps = run(duration)
        walls.append(wall)
    wall = float(np.median(walls))
    steps_per_s = steps / wall
    st = {"batch": batch, "steps": steps, "simulated_s": steps * DT, "repeats": repeats,
          "wall_s": walls, "median_wall_s": wall, "steps_per_s": steps_per_s,
          "walker_steps_per_s": steps_per_s * batch, "realtime_factor": steps * DT / wall}
    return Figure(key, label, steps_per_s, "steps/s",
                  detail=f"{_fmt(steps_per_s * batch)} walker-steps/s, "
                         f"{st['realtime_factor']:.1f}x real time; {steps} steps in "
                         f"{wall:.2f} s (median of {repeats})",
                  stats=st)


def bench_sim_memory(key: str, label: str, path: Path, batch: int, duration: float) -> Figure:
    """Peak traced memory of one ``simulate_walkers`` call with and without its log."""
    import tracemalloc

    walker = UnicycleWalker()
    user = SimulatedUser(path, ConstantSpeed(mean=1.0), DriftSteering())
    law = AttitudeLaw(path)
    pose = np.tile([0.0, 0.3, 0.0], (batch, 1))
    simulate_walkers(path, walker, user, law, pose[:2], SimSettings(duration=0.1), seed=1)  # warm-up
    peaks = {}
    for keep in (True, False):
        tracemalloc.start()
        try:
            simulate_walkers(path, walker, user, law, pose, SimSettings(duration=duration), seed=1, keep_log=keep)
            peaks[keep] = tracemalloc.get_traced_memory()[1] / 2**20
        finally:
            tracemalloc.stop()
    st = {"batch": batch, "simulated_s": duration, "full_log_peak_mib": peaks[True],
          "metrics_only_peak_mib": peaks[False], "ratio": peaks[True] / peaks[False]}
    return Figure(key, label, peaks[False], "MiB",
                  detail=f"full log {peaks[True]:.1f} MiB ({st['ratio']:.0f}x); "
                         f"{duration:g} s simulated",
                  stats=st)


def sharewalk_command() -> list[str]:
    """The ``sharewalk`` console script next to this interpreter, else on PATH, else
    ``python -m sharewalk.cli``."""
    here = FsPath(sys.executable).with_name("sharewalk")
    if here.exists():
        return [str(here)]
    found = shutil.which("sharewalk")
    return [found] if found else [sys.executable, "-m", "sharewalk.cli"]


def bench_demo(repeats: int) -> Figure:
    cmd = sharewalk_command()
    walls = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory(prefix="sharewalk-bench-") as tmp:
            out = FsPath(tmp) / "demo"
            t0 = time.perf_counter()
            proc = subprocess.run([*cmd, "demo", "--out", str(out)], capture_output=True, text=True)
            walls.append(time.perf_counter() - t0)
            if proc.returncode != 0:
                raise RuntimeError(f"sharewalk demo exited with {proc.returncode}:\n{proc.stderr}")
            missing = [f for f in ("metrics.json", "log.npz", "trajectory.png", "errors.png")
                       if not (out / f).exists()]
            if missing:
                raise RuntimeError(f"sharewalk demo did not write {missing}")
    wall = float(np.median(walls))
    return Figure("demo", "sharewalk demo (subprocess, median)", wall, "s",
                  TARGET_DEMO_S, "max",
                  detail="runs " + ", ".join(f"{w:.2f}" for w in walls) + " s",
                  stats={"command": " ".join(cmd) + " demo --out <tmp>", "repeats": repeats,
                         "wall_s": walls, "median_wall_s": wall})


def run_all(cfg: Config, status: Callable[[str], None]) -> list[Figure]:
    path = make_path()
    b = f"{cfg.batch:,}"
    figures: list[Figure] = []
    steps: list[tuple[str, Callable[[], Figure]]] = [
        ("attitude law, batch 1", lambda: bench_law_single(
            "attitude_b1", "attitude law (6.2), B=1 (median)", AttitudeLaw(path), cfg,
            TARGET_STEP_MEDIAN_US)),
        (f"attitude law, batch {b}", lambda: bench_law_batch(
            "attitude_b10k", f"attitude law (6.2), B={b}", AttitudeLaw(path), cfg,
            TARGET_BATCH_RATE)),
        ("Soetanto law, batch 1", lambda: bench_law_single(
            "soetanto_b1", "Soetanto law (2.12), B=1 (median)", SoetantoLaw(path), cfg,
            None)),
        (f"Soetanto law, batch {b}", lambda: bench_law_batch(
            "soetanto_b10k", f"Soetanto law (2.12), B={b}", SoetantoLaw(path),
            cfg, None)),
        ("simulation loop, batch 1", lambda: bench_sim(
            "sim_b1", "simulate_walkers, B=1", path, 1, cfg.sim_duration_b1,
            cfg.sim_repeats_b1)),
        ("simulation loop, batch 1,000", lambda: bench_sim(
            "sim_b1000", "simulate_walkers, B=1,000", path, 1000, cfg.sim_duration_b1000,
            cfg.sim_repeats_b1000)),
        ("simulation memory, batch 1,000", lambda: bench_sim_memory(
            "sim_memory_b1000", "simulate_walkers, B=1,000, keep_log=False (peak)", path, 1000,
            cfg.sim_duration_b1000)),
        ("sharewalk demo", lambda: bench_demo(cfg.demo_repeats)),
    ]
    for what, bench in steps:
        status(what)
        figures.append(bench())
    return figures


# ------------------------------------------------------------------------- output
def render(figures: list[Figure], info: dict[str, Any], mode: str, overhead_ns: float,
           elapsed: float, to_stderr: bool) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(stderr=to_stderr, highlight=False)
    if not console.is_terminal:  # piped or redirected: do not wrap at rich's 80 columns
        console.width = 160
    console.print(f"[bold]sharewalk {info['sharewalk']} core benchmarks[/] ({mode})")
    console.print(f"platform {info['platform']} ({info['machine']}, {info['processor']})\n"
                  f"Python {info['python']}, "
                  f"numpy {info['numpy']}, {info['cpu_count']} CPUs "
                  f"({info['cpu_affinity']} usable); perf_counter_ns overhead "
                  f"{overhead_ns:.0f} ns")
    table = Table(show_lines=False)
    table.add_column("figure")
    table.add_column("value", justify="right")
    table.add_column("unit")
    table.add_column("target", justify="right")
    table.add_column("ok", justify="center")
    table.add_column("details")
    for f in figures:
        ok = f.meets_target
        mark = "-" if ok is None else ("[green]yes[/]" if ok else "[red]NO[/]")
        table.add_row(f.label, _fmt(f.value), f.unit, f.target_text(), mark, f.detail)
    console.print(table)
    console.print(f"total benchmark time {elapsed:.1f} s")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     epilog="See the module docstring for what each figure "
                                            "measures and why its target is set.")
    parser.add_argument("--quick", action="store_true",
                        help="fewer repetitions (the whole run takes < 30 s)")
    parser.add_argument("--json", action="store_true",
                        help="print the results as one JSON object on stdout (table on stderr)")
    parser.add_argument("--check", action="store_true",
                        help="exit with status 1 if any target is missed")
    args = parser.parse_args(argv)
    from sharewalk import kernels

    kernels.warm_up()  # the compiled kernels, compiled now (backend auto: a run would select them too)
    cfg = QUICK if args.quick else FULL
    mode = "quick" if args.quick else "full"

    from rich.console import Console

    err = Console(stderr=True, highlight=False)
    start = time.perf_counter()
    info = machine_info()
    overhead = timer_overhead_ns()
    # Plain progress lines, not an animated spinner: a refresh thread would take the GIL
    # in the middle of the microsecond timings.
    figures = run_all(cfg, lambda what: err.print(f"[dim]benchmarking {what}...[/]"))
    elapsed = time.perf_counter() - start

    render(figures, info, mode, overhead, elapsed, to_stderr=args.json)
    if args.json:
        doc = {"mode": mode, "machine": info, "timer_overhead_ns": overhead,
               "elapsed_s": elapsed, "config": asdict(cfg),
               "results": {f.key: f.as_json() for f in figures}}
        sys.stdout.write(json.dumps(doc) + "\n")
    missed = [f.key for f in figures if f.meets_target is False]
    return 1 if (args.check and missed) else 0


if __name__ == "__main__":
    sys.exit(main())
