"""Every speed figure of issue 12 in one table, each next to a calibration run in the same process.

Run from the repository root::

    .venv/bin/python benchmarks/run_all.py                 # full run (several minutes: the two experiments)
    .venv/bin/python benchmarks/run_all.py --quick         # fewer repetitions, under about 60 s
    .venv/bin/python benchmarks/run_all.py --json          # table on stderr, one JSON object on stdout
    .venv/bin/python benchmarks/run_all.py --only law,help # some figures only (names: --list)

It reports; it does not assert: the exit status is 0 whatever the figures (2 only for a
command line it does not understand). A figure whose measurement fails is reported as an
error in its row and the run goes on.

Calibration
-----------
Wall times depend on the machine, so every figure is also given as a ratio to a
calibration measured in the same process: a plain-numpy straight-line unicycle following
law (6.2) (:func:`calibration_step`: path along x, ``l_y = y``, ``theta~ = theta``,
``delta = -pi/2 tanh(k l_y)``, ``e_theta = theta - delta``, ``omega = v (gamma - kappa
e_theta)`` with ``gamma = delta'(l_y) sin(theta~)``, then one RK2 unicycle step), about
twenty numpy calls a step, timed per step for 1 and for 10,000 walkers. The ratio is the
figure's cost per walker-step divided by the calibration's at the same batch size (1 or
10,000): "the law step costs 9 calibration steps". Whole processes are divided by the
1-walker calibration step; memory has no ratio. The calibration always runs (every ratio
needs it), whatever ``--only`` says.

Kernel backends
---------------
``sharewalk.kernels`` runs either compiled kernels (numba) or their numpy references.
Every figure that runs simulation code is measured twice in the same run: with the
current backend (``sharewalk.kernels.backend()``, after ``kernels.warm_up()``) and
inside ``sharewalk.kernels.use("numpy")`` (child processes get ``SHAREWALK_KERNELS=numpy``);
the column ``numpy/compiled`` is the numpy cost divided by the compiled cost (above 1:
the compiled kernels are faster). When the current backend is already numpy the column is
empty.

The figures (``--only`` names)
------------------------------
``law``
    one ``AttitudeLaw.step`` (law (6.2) with its dynamic Frenet frame (4.7)) for one
    walker on the clothoid path through (0,0), (4,1), (8,0), (12,2), each call timed on its
    own with the returned state fed back (``bench_core.time_law_steps``). Two rows:
    median (target <= 20 us) and p99 (target <= 60 us).
``passivity``, ``stiffness``
    one controller step of ``SimulatedPassivity`` and ``VariableStiffness``, one walker
    (the set-up and timer of ``bench_strategies``). Target: median <= 50 us each.
``loop_b1``
    ``simulate_walkers``: unicycle, constant-speed drifting user, attitude law, one
    walker, default log; wall time of whole calls / steps. Target <= 40 us per step.
``loop_b10k``
    the same loop with 10,000 walkers spread along the path (random abscissae, lateral
    offsets within +-0.3 m, headings within +-0.2 rad of the path's), ``keep_log=False``,
    for a duration short enough that none reaches the path end. Target >= 5 M
    walker-steps/s (walkers x steps / wall time).
``front_steering``
    the front-steering walker with its PMSM steering motors (``models.walkers`` +
    ``models.motors``) under ``VariableStiffness`` with the cooperative torque user of
    §7.5 (the set-up of ``experiments.chapter7``), one walker, default log; real-time
    factor = simulated time / wall time. Target >= 30x.
``memory``
    peak resident memory (``ru_maxrss``) of a fresh child process that runs 10,000
    walkers with ``keep_log=False`` at 7 ms: the attitude law on the unicycle, and
    variable stiffness on the front-steering walker, walkers spread along the path and
    ``stop_at_path_end`` off (every step runs). The target run is 30 s; the child
    simulates as much of it as fits its wall-time budget (the details say how much; the
    memory of a ``keep_log=False`` run does not grow with the duration, which the details
    show: the peak after a 12-step probe next to the peak after the run). The peak
    includes the interpreter, numpy and numba. Target < 2 GB (2e9 bytes).
``help``, ``plan``
    ``sharewalk --help`` and ``sharewalk plan department --from 1,1,0 --to restrooms
    --json`` as processes (the console script next to this interpreter), one unmeasured
    run first, then the median of several; ``plan`` runs in a temporary working folder
    (its default output folder is relative to it). Targets <= 0.25 s and <= 0.5 s.
``experiments``
    ``sharewalk experiment cooperation-index --json --out TMP`` and the same for
    ``stiffness-users``, default size, one run each. Target <= 20 s each. Full mode only:
    ``--quick`` lists them as skipped.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

if os.path.dirname(os.path.abspath(__file__)) not in sys.path:  # the sibling benchmarks, when imported
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bench_core  # noqa: E402
import bench_strategies  # noqa: E402

from sharewalk import kernels  # noqa: E402
from sharewalk.control import AttitudeLaw  # noqa: E402
from sharewalk.control.stiffness import StiffnessParams, VariableStiffness  # noqa: E402
from sharewalk.experiments.chapter7 import (  # noqa: E402
    FIG_7_7_POSE,
    FIG_7_7_WAYPOINTS,
    SECTION_7_5_SPEED,
    section_7_5_users,
)
from sharewalk.geometry import Path  # noqa: E402
from sharewalk.models import FrontSteeringWalker, UnicycleWalker  # noqa: E402
from sharewalk.sim import SimSettings, simulate_walkers  # noqa: E402
from sharewalk.users import ConstantSpeed, DriftSteering, SimulatedUser  # noqa: E402

WAYPOINTS = [[0.0, 0.0], [4.0, 1.0], [8.0, 0.0], [12.0, 2.0]]
DT = bench_core.DT  # 7 ms, the FriWalk's control period
BIG = 10_000  # the batch of the batch figures
MEMORY_DURATION_S = 30.0  # the simulated time of the memory target
GB = 1e9


# --------------------------------------------------------------------------- configuration
@dataclass(frozen=True)
class Config:
    """Repetition counts and durations of one run."""

    calib_calls_b1: int
    calib_calls_big: int
    law_calls: int
    ctrl_calls: int
    loop_b1_s: float  # simulated seconds
    loop_b1_repeats: int
    loop_big_s: float
    loop_big_repeats: int
    front_s: float
    front_repeats: int
    memory_budget_s: float  # wall seconds the main run of one memory child may take
    cli_repeats: int
    experiments: bool


FULL = Config(calib_calls_b1=20_000, calib_calls_big=300, law_calls=20_000, ctrl_calls=20_000, loop_b1_s=10.0,
              loop_b1_repeats=3, loop_big_s=2.0, loop_big_repeats=3, front_s=10.0, front_repeats=2,
              memory_budget_s=40.0, cli_repeats=5, experiments=True)
QUICK = Config(calib_calls_b1=5_000, calib_calls_big=60, law_calls=3_000, ctrl_calls=2_000, loop_b1_s=3.0,
               loop_b1_repeats=1, loop_big_s=0.5, loop_big_repeats=1, front_s=3.0, front_repeats=1,
               memory_budget_s=1.5, cli_repeats=2, experiments=False)


# --------------------------------------------------------------------------- rows
@dataclass
class Row(bench_core.Figure):
    """One row of the table: :class:`bench_core.Figure` plus what this report adds.

    ``cost`` is what the ratios divide: seconds per walker-step (or per process) for the
    timings, bytes for memory; ``calib_batch`` the calibration batch it is divided by
    (``None``: no calibration ratio)."""

    group: str = ""
    cost: float | None = None
    calib_batch: int | None = 1
    ratio: float | None = None
    numpy_ratio: float | None = None
    status: str = "ok"  # "ok", "skipped" or "error"

    @property
    def meets_target(self) -> bool | None:
        if self.target is None or self.status != "ok" or self.value is None or not math.isfinite(self.value):
            return None
        return self.value <= self.target if self.sense == "max" else self.value >= self.target

    def as_json(self) -> dict[str, Any]:
        return _json_safe({"key": self.key, "group": self.group, "label": self.label, "status": self.status,
                           "value": self.value, "unit": self.unit, "target": self.target,
                           "target_sense": self.sense, "met": self.meets_target,
                           "ratio_to_calibration": self.ratio, "calibration_batch": self.calib_batch,
                           "numpy_over_compiled": self.numpy_ratio, "details": self.detail,
                           "stats": self.stats})


def _json_safe(x: Any) -> Any:
    """``x`` with NaN and infinities as ``None`` and numpy scalars as Python numbers."""
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _us_stats(us: np.ndarray) -> dict[str, float]:
    return bench_core._ns_stats(np.asarray(us, dtype=float) * 1e3)


# --------------------------------------------------------------------------- machine
def numba_version() -> str | None:
    try:
        import numba
    except ImportError:
        return None
    return str(numba.__version__)


def machine_info() -> dict[str, Any]:
    info = bench_core.machine_info()
    info["numba"] = numba_version()
    info["kernel_backend"] = kernels.backend()
    return info


# --------------------------------------------------------------------------- calibration
def calibration_step(x: np.ndarray, y: np.ndarray, theta: np.ndarray, v: np.ndarray, dt: float,
                     k: float = 0.5, kappa: float = 4.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One step of law (6.2) on the straight path along x, written directly in numpy, and
    the unicycle's RK2 step: ``l_y = y``, ``theta~ = theta``, ``delta = -pi/2 tanh(k l_y)``,
    ``e_theta = wrap(theta - delta)``, ``gamma = delta'(l_y) sin(theta~)`` (zero curvature),
    ``omega = v (gamma - kappa e_theta)``."""
    th = np.tanh(k * y)
    delta = -0.5 * np.pi * th
    ddelta = -0.5 * np.pi * k * (1.0 - th * th)
    e = np.remainder(theta - delta + np.pi, 2.0 * np.pi) - np.pi
    gamma = ddelta * np.sin(theta)
    omega = v * (gamma - kappa * e)
    mid = theta + 0.5 * omega * dt
    ds = v * dt
    return x + ds * np.cos(mid), y + ds * np.sin(mid), theta + omega * dt


def time_calibration(batch: int, calls: int) -> np.ndarray:
    """Per-step wall times [ns] of :func:`calibration_step`, the state fed back."""
    rng = np.random.default_rng(0)
    x = np.zeros(batch)
    y = np.full(batch, 0.3) if batch == 1 else rng.uniform(-0.3, 0.3, batch)
    th = np.full(batch, 0.1) if batch == 1 else rng.uniform(-0.2, 0.2, batch)
    v = np.ones(batch)
    clock = time.perf_counter_ns
    for _ in range(max(10, calls // 10)):
        x, y, th = calibration_step(x, y, th, v, DT)
    out = np.empty(calls, dtype=np.int64)
    for i in range(calls):
        t0 = clock()
        x, y, th = calibration_step(x, y, th, v, DT)
        out[i] = clock() - t0
    if not np.all(np.isfinite(th)):
        raise RuntimeError("the calibration diverged")
    return out


def bench_calibration(cfg: Config) -> list[Row]:
    st1 = bench_core._ns_stats(time_calibration(1, cfg.calib_calls_b1))
    stb = bench_core._ns_stats(time_calibration(BIG, cfg.calib_calls_big))
    rate = BIG / (stb["median_us"] * 1e-6)
    return [
        Row("calibration_b1", "calibration: numpy law (6.2) + unicycle, B=1", st1["median_us"], "us",
            detail=f"per step, median of {st1['n']}; p99 {st1['p99_us']:.1f} us", stats=st1, group="calibration",
            cost=st1["median_us"] * 1e-6, calib_batch=1),
        Row("calibration_b10k", f"calibration: the same, B={BIG:,}", stb["median_us"] / 1e3, "ms",
            detail=f"per step, median of {stb['n']}; {bench_core._fmt(rate)} walker-steps/s",
            stats={**stb, "walker_steps_per_s": rate}, group="calibration", cost=stb["median_us"] * 1e-6 / BIG,
            calib_batch=BIG),
    ]


# --------------------------------------------------------------------------- set-ups
def make_path() -> Path:
    return Path.from_waypoints(WAYPOINTS)


def spread_poses(path: Path, batch: int, s_max: float, seed: int = 1) -> np.ndarray:
    """``(batch, 3)`` poses at random abscissae in [0, s_max] of ``path``, with lateral
    offsets within +-0.3 m and headings within +-0.2 rad of the path's."""
    rng = np.random.default_rng(seed)
    p = path.evaluate(rng.uniform(0.0, max(0.0, s_max), batch))
    lat = rng.uniform(-0.3, 0.3, batch)
    return np.column_stack([p.x - lat * np.sin(p.theta), p.y + lat * np.cos(p.theta),
                            p.theta + rng.uniform(-0.2, 0.2, batch)])


def unicycle_setup(path: Path) -> tuple[Any, Any, Any]:
    """Walker, user and controller of the unicycle loops (those of ``bench_core``)."""
    return UnicycleWalker(), SimulatedUser(path, ConstantSpeed(mean=1.0), DriftSteering()), AttitudeLaw(path)


def front_steering_setup() -> tuple[Path, Any, Any, Any]:
    """Path, walker, user and controller of the front-steering figures: §7.5's cooperative
    torque user under variable stiffness (``experiments.chapter7``)."""
    path = Path.from_waypoints(FIG_7_7_WAYPOINTS)
    walker = FrontSteeringWalker()
    steering, _strategy = section_7_5_users()["cooperative"]
    ctrl = VariableStiffness(path, StiffnessParams(), front_distance=walker.geometry.front_distance)
    return path, walker, SimulatedUser(path, SECTION_7_5_SPEED, steering), ctrl


def steps_run(result: Any, planned: int) -> tuple[int, float]:
    """The steps a run took (the longest walker's active time / dt: the loop logs a batch
    run only every few steps, so its log does not count them) and the share of the
    walker-steps in which walkers were active (``planned`` where the metrics lack it)."""
    durations = [m.get("duration_s") for m in result.per_walker]
    if not durations or any(d is None for d in durations):
        return planned, 1.0
    steps = int(round(max(durations) / result.settings.dt))
    return steps, float(np.mean(durations)) / max(max(durations), 1e-12)


def time_loop(path: Path, walker: Any, user: Any, ctrl: Any, pose: np.ndarray, duration: float, repeats: int,
              keep_log: bool = True, **settings: Any) -> dict[str, Any]:
    """Median wall time of whole ``simulate_walkers`` calls and the steps they ran."""
    simulate_walkers(path, walker, user, ctrl, pose[:2], SimSettings(duration=0.05), seed=1)  # imports, caches
    walls = []
    sim = SimSettings(duration=duration, **settings)
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = simulate_walkers(path, walker, user, ctrl, pose, sim, seed=1, keep_log=keep_log)
        walls.append(time.perf_counter() - t0)
    wall = float(np.median(walls))
    steps, active = steps_run(res, sim.steps)
    batch = len(pose)
    return {"batch": batch, "steps": steps, "simulated_s": steps * DT, "repeats": repeats, "wall_s": walls,
            "median_wall_s": wall, "s_per_step": wall / max(steps, 1),
            "walker_steps_per_s": steps * batch / wall, "active_fraction": active,
            "realtime_factor": steps * DT / wall, "keep_log": keep_log}


# --------------------------------------------------------------------------- in-process figures
def bench_law(cfg: Config) -> list[Row]:
    st = bench_core._ns_stats(bench_core.time_law_steps(AttitudeLaw(make_path()), 1, cfg.law_calls,
                                                        max(100, cfg.law_calls // 10)))
    common = f"{st['n']} steps, clothoid through {WAYPOINTS}"
    return [
        Row("law_b1_median", "law (6.2) step, B=1, median", st["median_us"], "us", 20.0, "max",
            detail=f"{common}; p90 {st['p90_us']:.1f} us", stats=dict(st), group="law", cost=st["median_us"] * 1e-6),
        Row("law_b1_p99", "law (6.2) step, B=1, p99", st["p99_us"], "us", 60.0, "max",
            detail=f"max {st['max_us']:.0f} us (GC enabled)", stats=dict(st), group="law", cost=st["p99_us"] * 1e-6),
    ]


def _bench_controller(name: str, key: str, label: str, cfg: Config) -> list[Row]:
    ctrl = bench_strategies.controllers(make_path())[name]
    obs = bench_strategies.observation(1)
    times, _ = bench_strategies.time_calls(lambda s: ctrl.step(s, obs, DT)[0], ctrl.init(1, obs), cfg.ctrl_calls,
                                           max(100, cfg.ctrl_calls // 10))
    st = _us_stats(times)
    return [Row(key, label, st["median_us"], "us", 50.0, "max",
                detail=f"median of {st['n']} steps (bench_strategies set-up); p99 {st['p99_us']:.1f} us",
                stats=st, group=key.rsplit("_", 1)[0], cost=st["median_us"] * 1e-6)]


def bench_passivity(cfg: Config) -> list[Row]:
    return _bench_controller("simulated_passivity", "passivity_b1", "simulated passivity step, B=1", cfg)


def bench_stiffness(cfg: Config) -> list[Row]:
    return _bench_controller("variable_stiffness", "stiffness_b1", "variable stiffness step, B=1", cfg)


def bench_loop_b1(cfg: Config) -> list[Row]:
    path = make_path()
    walker, user, ctrl = unicycle_setup(path)
    pose = np.array([[0.0, 0.3, 0.0]])
    st = time_loop(path, walker, user, ctrl, pose, cfg.loop_b1_s, cfg.loop_b1_repeats)
    nolog = time_loop(path, walker, user, ctrl, pose, cfg.loop_b1_s, 1, keep_log=False)
    st["keep_log_false_s_per_step"] = nolog["s_per_step"]
    us = st["s_per_step"] * 1e6
    return [Row("loop_b1", "simulate_walkers, B=1, per step", us, "us", 40.0, "max",
                detail=f"{st['steps']} steps, median of {st['repeats']}, default log; "
                       f"keep_log=False {nolog['s_per_step'] * 1e6:.0f} us", stats=st, group="loop_b1",
                cost=st["s_per_step"])]


def bench_loop_big(cfg: Config) -> list[Row]:
    path = make_path()
    walker, user, ctrl = unicycle_setup(path)
    margin = 1.5 * 1.0 * cfg.loop_big_s + 0.5  # none of them reaches the end at 1 m/s
    pose = spread_poses(path, BIG, path.length - margin)
    st = time_loop(path, walker, user, ctrl, pose, cfg.loop_big_s, cfg.loop_big_repeats, keep_log=False)
    rate = st["walker_steps_per_s"]
    return [Row("loop_b10k", f"simulate_walkers, B={BIG:,}, keep_log=False", rate, "walker-steps/s", 5e6, "min",
                detail=f"{st['steps']} steps, median of {st['repeats']}; {st['median_wall_s'] * 1e3 / st['steps']:.1f}"
                       f" ms/step; spread over s in [0, {path.length - margin:.1f}] m, "
                       f"{100 * st['active_fraction']:.0f}% active", stats=st, group="loop_b10k",
                cost=1.0 / rate, calib_batch=BIG)]


def bench_front_steering(cfg: Config) -> list[Row]:
    path, walker, user, ctrl = front_steering_setup()
    st = time_loop(path, walker, user, ctrl, np.array([FIG_7_7_POSE]), cfg.front_s, cfg.front_repeats)
    rtf = st["realtime_factor"]
    return [Row("front_steering_rtf", "front steering + PMSM motors, B=1, real-time factor", rtf, "x", 30.0, "min",
                detail=f"variable stiffness, cooperative user of §7.5; {st['simulated_s']:.1f} s simulated, "
                       f"median of {st['repeats']}; {st['s_per_step'] * 1e6:.0f} us/step", stats=st,
                group="front_steering", cost=st["s_per_step"])]


# --------------------------------------------------------------------------- memory (child processes)
def _status_bytes(field: str) -> int | None:
    """A ``kB`` field of ``/proc/self/status`` (``VmRSS``, ``VmHWM``) in bytes (``None``
    where it cannot be read)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _peak_rss_bytes() -> int:
    """The peak resident memory of this process since its start or the last
    :func:`_reset_peak` (``VmHWM``; ``ru_maxrss`` where there is no ``/proc``, which
    also counts the parent's memory at the fork)."""
    hwm = _status_bytes("VmHWM")
    if hwm is not None:
        return hwm
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)  # bytes on macOS, KiB on Linux


def _reset_peak() -> bool:
    """Set the peak resident memory to the current one (Linux: ``5`` to ``clear_refs``)."""
    try:
        with open("/proc/self/clear_refs", "w", encoding="ascii") as fh:
            fh.write("5")
    except OSError:
        return False
    return True


def memory_child(kind: str, budget_s: float) -> dict[str, Any]:
    """In a fresh process: 10,000 walkers with ``keep_log=False`` for as much of
    :data:`MEMORY_DURATION_S` as ``budget_s`` of wall time allows; the peak RSS of the
    runs (counted from just before them: the resident interpreter, numpy, numba and the
    compiled kernels included, the transient peaks of imports and compilation not), the
    peak of the whole process and the ``tracemalloc`` peak of a short run."""
    import tracemalloc

    warm = kernels.warm_up()
    if kind == "attitude":
        path = make_path()
        walker, user, ctrl = unicycle_setup(path)
    else:
        path, walker, user, ctrl = front_steering_setup()
    pose = spread_poses(path, BIG, path.length)

    def run(steps: int) -> float:
        t0 = time.perf_counter()
        res = simulate_walkers(path, walker, user, ctrl, pose, SimSettings(duration=steps * DT,
                                                                           stop_at_path_end=False),
                               seed=1, keep_log=False)
        done.append(steps_run(res, steps)[0])
        return time.perf_counter() - t0

    done: list[int] = []  # the steps each run took

    simulate_walkers(path, walker, user, ctrl, pose[:16], SimSettings(duration=0.05), seed=1, keep_log=False)
    peak_start = _peak_rss_bytes()  # imports, kernel loading or compilation
    rss_before = _status_bytes("VmRSS") or 0
    reset = _reset_peak()
    walls = [run(4), run(12)]  # two probes: their difference removes the fixed cost of a call
    per_step = max((walls[1] - walls[0]) / 8, walls[1] / 12 / 4, 1e-6)
    peak_probe = _peak_rss_bytes()
    fixed = max(0.0, walls[0] - 4 * per_step)
    steps = int(min(round(MEMORY_DURATION_S / DT), max(12, (budget_s - fixed) // per_step)))
    wall = run(steps)
    steps = done[-1]
    peak_run = _peak_rss_bytes()
    tracemalloc.start()
    try:
        run(12)
        traced = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return {"kind": kind, "backend": kernels.backend(), "batch": BIG, "dt": DT, "steps": steps,
            "simulated_s": steps * DT, "target_s": MEMORY_DURATION_S, "wall_s": wall,
            "walker_steps_per_s": steps * BIG / wall, "kernel_warm_up_s": warm,
            "peak_reset": reset, "rss_before_bytes": rss_before, "peak_before_bytes": peak_start,
            "peak_after_probe_bytes": peak_probe, "peak_rss_bytes": peak_run,
            "process_peak_bytes": max(peak_start, peak_run) if reset else peak_run,
            "tracemalloc_peak_12_steps_bytes": traced}


def child_env() -> dict[str, str]:
    """The environment of a child process: the current kernel backend's."""
    env = dict(os.environ)
    if kernels.backend() == "numpy":
        env[kernels.ENV_VAR] = "numpy"
    return env


def bench_memory(cfg: Config) -> list[Row]:
    rows = []
    labels = {"attitude": "attitude law on unicycle", "stiffness": "variable stiffness on front_steering"}
    for kind, label in labels.items():
        proc = subprocess.run([sys.executable, os.path.abspath(__file__), "--memory-child", kind,
                               "--budget", str(cfg.memory_budget_s)], capture_output=True, text=True, env=child_env())
        if proc.returncode != 0:
            raise RuntimeError(f"memory child {kind} exited with {proc.returncode}: {proc.stderr.strip()[-300:]}")
        st = json.loads(proc.stdout.strip().splitlines()[-1])
        peak = st["peak_rss_bytes"]
        part = ("the whole 30 s" if st["simulated_s"] >= MEMORY_DURATION_S - 1e-9 else
                f"{st['simulated_s']:.2f} s of the 30 s ({100 * st['simulated_s'] / MEMORY_DURATION_S:.0f}%, "
                f"{cfg.memory_budget_s:g} s wall budget)")
        rows.append(Row(f"memory_{kind}", f"memory, B={BIG:,}, keep_log=False, {label}", peak / 1e6, "MB",
                        2 * GB / 1e6, "max",
                        detail=f"peak RSS of a child during the runs{'' if st['peak_reset'] else ' (whole process)'}; "
                               f"simulated {part}; peak after a 12-step probe {st['peak_after_probe_bytes'] / 1e6:.0f}"
                               f" MB, RSS before {st['rss_before_bytes'] / 1e6:.0f} MB, process peak (imports, "
                               f"kernels) {st['process_peak_bytes'] / 1e6:.0f} MB, tracemalloc peak of 12 steps "
                               f"{st['tracemalloc_peak_12_steps_bytes'] / 1e6:.0f} MB; "
                               f"{bench_core._fmt(st['walker_steps_per_s'])} walker-steps/s",
                        stats=st, group="memory", cost=float(peak), calib_batch=None))
    return rows


# --------------------------------------------------------------------------- processes
def time_process(argv: list[str], repeats: int, cwd: str | None = None, warmup: bool = True) -> dict[str, Any]:
    """Median wall time of ``argv`` run as a process (after one unmeasured run)."""
    walls = []
    for i in range(repeats + (1 if warmup else 0)):
        t0 = time.perf_counter()
        proc = subprocess.run(argv, capture_output=True, text=True, cwd=cwd, env=child_env())
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(argv[-6:])} exited with {proc.returncode}: {proc.stderr.strip()[-300:]}")
        if i or not warmup:
            walls.append(wall)
    return {"command": " ".join(argv), "repeats": repeats, "wall_s": walls, "median_wall_s": float(np.median(walls)),
            "stdout": proc.stdout}


def bench_help(cfg: Config) -> list[Row]:
    st = time_process([*bench_core.sharewalk_command(), "--help"], cfg.cli_repeats)
    if "usage" not in st.pop("stdout"):
        raise RuntimeError("sharewalk --help printed no usage")
    return [Row("help", "sharewalk --help (process)", st["median_wall_s"], "s", 0.25, "max",
                detail=f"median of {st['repeats']} after one unmeasured run", stats=st, group="help",
                cost=st["median_wall_s"])]


def bench_plan(cfg: Config) -> list[Row]:
    argv = [*bench_core.sharewalk_command(), "plan", "department", "--from", "1,1,0", "--to", "restrooms", "--json"]
    with tempfile.TemporaryDirectory(prefix="sharewalk-bench-") as tmp:
        st = time_process(argv, cfg.cli_repeats, cwd=tmp)
    json.loads(st.pop("stdout"))  # it printed its plan
    return [Row("plan", "sharewalk plan department ... --json (process)", st["median_wall_s"], "s", 0.5, "max",
                detail=f"median of {st['repeats']} after one unmeasured run; writes out/plan/plan.json in a "
                       "temporary working folder", stats=st, group="plan", cost=st["median_wall_s"])]


EXPERIMENTS = ("cooperation-index", "stiffness-users")


def bench_experiments(cfg: Config) -> list[Row]:
    rows = []
    for name in EXPERIMENTS:
        with tempfile.TemporaryDirectory(prefix="sharewalk-bench-") as tmp:
            st = time_process([*bench_core.sharewalk_command(), "experiment", name, "--json", "--out", tmp], 1,
                              warmup=False)
        json.loads(st.pop("stdout"))  # it printed its summary
        rows.append(Row(f"experiment_{name}", f"sharewalk experiment {name} --json (process)", st["median_wall_s"],
                        "s", 20.0, "max", detail="one run, default size (--runs default), figures written",
                        stats=st, group="experiments", cost=st["median_wall_s"]))
    return rows


def skipped_experiments(cfg: Config) -> list[Row]:
    return [Row(f"experiment_{name}", f"sharewalk experiment {name} --json (process)", None, "s", 20.0, "max",
                detail="skipped in --quick (a full run measures it)", group="experiments", status="skipped")
            for name in EXPERIMENTS]


# --------------------------------------------------------------------------- the run
@dataclass(frozen=True)
class Group:
    name: str
    run: Callable[[Config], list[Row]]
    kernel_backed: bool  # also measured under kernels.use("numpy")


GROUPS = (
    Group("calibration", bench_calibration, False),
    Group("law", bench_law, True),
    Group("passivity", bench_passivity, True),
    Group("stiffness", bench_stiffness, True),
    Group("loop_b1", bench_loop_b1, True),
    Group("loop_b10k", bench_loop_big, True),
    Group("front_steering", bench_front_steering, True),
    Group("memory", bench_memory, True),
    Group("help", bench_help, False),
    Group("plan", bench_plan, True),
    Group("experiments", bench_experiments, True),
)
GROUP_NAMES = tuple(g.name for g in GROUPS)


@dataclass
class Report:
    mode: str
    info: dict[str, Any]
    warm_up_s: float
    rows: list[Row] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    group_seconds: dict[str, float] = field(default_factory=dict)  # wall time of each group, both backends
    elapsed_s: float = 0.0


def _error_rows(group: str, exc: BaseException) -> list[Row]:
    return [Row(group, group, None, "", detail=f"error: {type(exc).__name__}: {str(exc)[:300]}", group=group,
                status="error")]


def run_groups(cfg: Config, only: tuple[str, ...], status: Callable[[str], None]) -> Report:
    start = time.perf_counter()
    warm = kernels.warm_up()  # first: it selects the compiled kernels (backend auto) the header reports
    report = Report("quick" if cfg is QUICK else "full", machine_info(), warm)
    compare = kernels.backend() != "numpy"
    if not compare:
        report.notes.append("the kernel backend is numpy: numpy/compiled not measured")
    calib: dict[int, float] = {}
    for group in GROUPS:
        if group.name not in only and group.name != "calibration":
            continue
        if group.name == "experiments" and not cfg.experiments:
            report.rows.extend(skipped_experiments(cfg))
            report.notes.append("experiments skipped in --quick")
            continue
        status(group.name)
        t_group = time.perf_counter()
        try:
            rows = group.run(cfg)
        except Exception as exc:  # report it and go on
            report.rows.extend(_error_rows(group.name, exc))
            continue
        if group.name == "calibration":
            calib = {r.calib_batch: r.cost for r in rows if r.calib_batch is not None and r.cost}
        if group.kernel_backed and compare:
            status(f"{group.name} (numpy backend)")
            try:
                with kernels.use("numpy"):
                    ref = {r.key: r for r in group.run(cfg)}
            except Exception as exc:
                report.notes.append(f"{group.name} under the numpy backend failed: {type(exc).__name__}: {exc}")
                ref = {}
            for r in rows:
                n = ref.get(r.key)
                if n is not None and n.cost and r.cost:
                    r.numpy_ratio = n.cost / r.cost
                    r.stats["numpy_value"] = n.value
        report.group_seconds[group.name] = time.perf_counter() - t_group
        for r in rows:
            if r.cost and r.calib_batch in calib:
                r.ratio = r.cost / calib[r.calib_batch]
        report.rows.extend(rows)
    report.elapsed_s = time.perf_counter() - start
    return report


# --------------------------------------------------------------------------- output
def _value_text(r: Row) -> str:
    if r.status == "skipped":
        return "skipped"
    if r.status == "error" or r.value is None:
        return "error"
    return f"{bench_core._fmt(r.value)} {r.unit}"


def render(report: Report, out: Any) -> None:
    info = report.info
    calib = {r.key: r for r in report.rows if r.group == "calibration"}
    print(f"sharewalk {info['sharewalk']} benchmarks, run_all.py ({report.mode})", file=out)
    print(f"platform {info['platform']} ({info['machine']}), CPU {info['processor']}, "
          f"{info['cpu_count']} CPUs ({info['cpu_affinity']} usable)", file=out)
    print(f"Python {info['python']}, numpy {info['numpy']}, numba {info['numba'] or 'not importable'}; "
          f"kernel backend {info['kernel_backend']} ({len(kernels.KERNELS)} kernels registered, "
          f"warm-up {report.warm_up_s:.2f} s)", file=out)
    if "calibration_b1" in calib and "calibration_b10k" in calib:
        c1, cb = calib["calibration_b1"], calib["calibration_b10k"]
        if c1.value is not None and cb.value is not None:
            print(f"calibration (plain-numpy law (6.2) + unicycle step): {c1.value:.1f} us/step at B=1, "
                  f"{cb.value:.2f} ms/step at B={BIG:,}", file=out)
    header = ("figure", "now", "target", "ratio to calib", "met?", "numpy/compiled", "details")
    table = []
    for r in report.rows:
        met = r.meets_target
        table.append((r.label, _value_text(r), r.target_text(),
                      "-" if r.ratio is None else f"{bench_core._fmt(r.ratio)}x",
                      "-" if met is None else ("yes" if met else "no"),
                      "-" if r.numpy_ratio is None else f"{r.numpy_ratio:.2f}", r.detail))
    widths = [max(len(h), *(len(t[i]) for t in table)) if table else len(h) for i, h in enumerate(header)]
    right = {1, 2, 3, 5}

    def line(cells: tuple[str, ...]) -> str:
        return "  ".join(c.rjust(w) if i in right else c.ljust(w)
                         for i, (c, w) in enumerate(zip(cells, widths, strict=True)))

    print(line(header).rstrip(), file=out)
    print("  ".join("-" * w for w in widths), file=out)
    for t in table:
        print(line(t).rstrip(), file=out)
    for note in report.notes:
        print(f"note: {note}", file=out)
    print(f"total benchmark time {report.elapsed_s:.1f} s", file=out)


def as_json(report: Report, cfg: Config, only: tuple[str, ...]) -> dict[str, Any]:
    calib = {r.key: r.cost for r in report.rows if r.group == "calibration"}
    return _json_safe({
        "mode": report.mode, "machine": report.info, "kernel_backend": report.info["kernel_backend"],
        "kernel_warm_up_s": report.warm_up_s, "only": list(only),
        "calibration": {"b1_s_per_step": calib.get("calibration_b1"),
                        "b10k_s_per_walker_step": calib.get("calibration_b10k"), "batch": BIG},
        "config": cfg.__dict__, "figures": [r.as_json() for r in report.rows], "notes": report.notes,
        "group_seconds": report.group_seconds, "elapsed_s": report.elapsed_s,
    })


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     epilog="See the module docstring for what each figure measures.")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (the whole run under about 60 s)")
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout, the table on stderr")
    parser.add_argument("--only", metavar="NAME,...", help=f"only these figures, of: {', '.join(GROUP_NAMES)} "
                        "(the calibration always runs)")
    parser.add_argument("--list", action="store_true", help="list the figure names and exit")
    parser.add_argument("--memory-child", choices=("attitude", "stiffness"), help=argparse.SUPPRESS)
    parser.add_argument("--budget", type=float, default=QUICK.memory_budget_s, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.memory_child:
        sys.stdout.write(json.dumps(memory_child(args.memory_child, args.budget)) + "\n")
        return 0
    if args.list:
        print("\n".join(GROUP_NAMES))
        return 0
    only = GROUP_NAMES
    if args.only:
        only = tuple(n.strip() for n in args.only.split(",") if n.strip())
        unknown = [n for n in only if n not in GROUP_NAMES]
        if unknown:
            parser.error(f"unknown figure name(s) {', '.join(unknown)}; expected some of {', '.join(GROUP_NAMES)}")
    cfg = QUICK if args.quick else FULL
    # plain progress lines on stderr, nothing animated: no thread takes the GIL during a timing
    report = run_groups(cfg, only, lambda what: print(f"benchmarking {what}...", file=sys.stderr, flush=True))
    render(report, sys.stderr if args.json else sys.stdout)
    if args.json:
        sys.stdout.write(json.dumps(as_json(report, cfg, only), allow_nan=False) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
