"""Cost of the sweep machinery (sharewalk.sweep): the same runs by hand and through each engine.

Run from the repository root::

    .venv/bin/python benchmarks/bench_sweep.py            # 40 runs of 2 s simulated, about 1 min
    .venv/bin/python benchmarks/bench_sweep.py --quick    # 16 runs of 1 s, about 30 s
    .venv/bin/python benchmarks/bench_sweep.py --json     # table on stderr, one JSON object on stdout

The figures
-----------
The runs: the braking guidance of §5.3.2 (``scenarios/braking_section_5_3_2.toml``, one
walker) for two thresholds ``theta_q2_deg`` in {40, 50} x ``N / 2`` seeds, each ``--duration``
seconds simulated (``N`` = ``--runs``: 40, ``--quick`` 16 of 1 s).

``plain_loop``
    The reference: one process, a plain loop calling the simulator directly
    (``parse_scenario`` once per threshold, ``simulate(seed=..., keep_log=False)`` per run),
    no table, no files. The simulator's kernels are warmed up before timing (one short run),
    as for every row below.
``sweep_serial``
    ``run_sweep(engine="serial")``: the same runs in this process through the sweep (the
    task dicts, the worker's parse of each run's scenario, the Parquet parts, the
    consolidation and ``summary.json``; no plots).
``sweep_process``
    ``run_sweep(engine="process", workers=W)``: a spawn process pool of ``W`` workers
    (``--workers``, 2), its start (each worker imports sharewalk and loads the compiled
    kernels) included.
``sweep_dask``
    ``run_sweep(engine="dask", workers=W)``: a ``distributed.LocalCluster`` of ``W``
    single-threaded worker processes on 127.0.0.1, started and closed inside the call
    (included). Skipped, with the reason, without the ``distributed`` package.

Columns: wall time [s]; runs per second; **overhead per run** = (wall - plain loop) / N
[ms] (negative: the parallel engine is faster than the plain loop); speedup = plain loop /
wall. Every engine's table is checked against the plain loop's metrics
(``mean_abs_lateral_error_m`` of each run; ``max_diff`` in the JSON).

Timings depend on the machine and its load (the parallel rows need free cores); compare
runs made on the same machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "braking_section_5_3_2.toml"
THRESHOLDS = (40.0, 50.0)
METRIC = "mean_abs_lateral_error_m"


def sweep_file(folder: Path, runs: int, duration: float) -> Path:
    """The benchmark's sweep: 2 thresholds x runs / 2 seeds."""
    path = folder / "bench.toml"
    path.write_text(f'scenario = "{SCENARIO}"\nseeds = {{ start = 0, count = {runs // 2} }}\n'
                    f'metrics = ["{METRIC}"]\n[grid]\n"sim.duration_s" = [{duration}]\n'
                    f'"controller.theta_q2_deg" = {list(THRESHOLDS)}\n', encoding="utf-8")
    return path


def plain_loop(runs: int, duration: float) -> tuple[float, dict[tuple[float, int], float]]:
    """Wall time of the runs by hand, and their metric by (threshold, seed)."""
    from sharewalk.sim.config import merged
    from sharewalk.sim.scenario import parse_scenario, read_scenario_file, simulate

    base = read_scenario_file(SCENARIO)
    warm = parse_scenario(merged(base, {"sim": {"duration_s": 0.1}}), source=str(SCENARIO))
    simulate(warm, seed=0, keep_log=False)
    out = {}
    start = time.perf_counter()
    for q2 in THRESHOLDS:
        sc = parse_scenario(merged(base, {"sim": {"duration_s": duration}, "controller": {"theta_q2_deg": q2}}),
                            source=str(SCENARIO))
        for seed in range(runs // 2):
            out[(q2, seed)] = simulate(sc, seed=seed, keep_log=False).metrics[METRIC]
    return time.perf_counter() - start, out


def time_engine(engine: str, sweep: Path, folder: Path, workers: int, reference: dict[tuple[float, int], float]
                ) -> dict[str, Any]:
    from sharewalk.sweep import load_sweep, read_sweep, run_sweep

    spec = load_sweep(sweep)
    start = time.perf_counter()
    result = run_sweep(spec, folder / engine, engine=engine, workers=workers, plots=False)
    wall = time.perf_counter() - start
    frame = read_sweep(result.table)
    diffs = [abs(row[METRIC] - reference[(row["controller.theta_q2_deg"], row["seed"])]) for _, row in frame.iterrows()]
    return {"wall_s": wall, "ok": result.ok, "failed": result.failed, "max_diff": max(diffs)}


def run(runs: int, duration: float, workers: int) -> dict[str, Any]:
    import numpy as np

    plain, reference = plain_loop(runs, duration)
    rows: dict[str, Any] = {"plain_loop": {"wall_s": plain, "ok": runs, "failed": 0, "max_diff": 0.0}}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        sweep = sweep_file(folder, runs, duration)
        for engine in ("serial", "process", "dask"):
            name = f"sweep_{engine}"
            if engine == "dask":
                try:
                    import distributed  # noqa: F401
                except ImportError:
                    rows[name] = {"skipped": 'distributed is not installed (pip install "sharewalk[dask]")'}
                    continue
            rows[name] = time_engine(engine, sweep, folder, workers, reference)
    for row in rows.values():
        if "wall_s" in row:
            row["runs_per_s"] = runs / row["wall_s"]
            row["overhead_per_run_ms"] = 1e3 * (row["wall_s"] - plain) / runs
            row["speedup"] = plain / row["wall_s"]
    return {"runs": runs, "duration_s": duration, "workers": workers, "rows": rows,
            "machine": {"python": platform.python_version(), "numpy": np.__version__, "cpus": os.cpu_count(),
                        "platform": platform.platform()}}


def render(results: dict[str, Any], elapsed: float, out: Any) -> None:
    m = results["machine"]
    print(f"sharewalk sweep benchmark: {results['runs']} runs of {results['duration_s']:g} s simulated, "
          f"{results['workers']} workers; Python {m['python']}, numpy {m['numpy']}, {m['cpus']} CPUs", file=out)
    table = [("engine", "wall [s]", "runs/s", "overhead/run [ms]", "speedup", "ok", "max |diff|")]
    for name, r in results["rows"].items():
        if "skipped" in r:
            table.append((name, "-", "-", "-", "-", "-", f"skipped: {r['skipped']}"))
            continue
        table.append((name, f"{r['wall_s']:.2f}", f"{r['runs_per_s']:.1f}", f"{r['overhead_per_run_ms']:+.1f}",
                      f"{r['speedup']:.2f}x", str(r["ok"]), f"{r['max_diff']:.1e}"))
    widths = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
    for row in table:
        print("  " + "  ".join(cell.ljust(widths[i]) for i, cell in enumerate(row)).rstrip(), file=out)
    print(f"total {elapsed:.1f} s", file=out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="16 runs of 1 s simulated")
    ap.add_argument("--runs", type=int, default=None, help="runs (even; default 40, --quick 16)")
    ap.add_argument("--duration", type=float, default=None, help="simulated seconds per run (default 2, --quick 1)")
    ap.add_argument("--workers", type=int, default=2, help="processes of the pool and of the Dask cluster (default 2)")
    ap.add_argument("--json", action="store_true", help="table on stderr, one JSON object on stdout")
    args = ap.parse_args(argv)
    runs = args.runs or (16 if args.quick else 40)
    duration = args.duration or (1.0 if args.quick else 2.0)
    if runs < 2 or runs % 2 or duration <= 0 or args.workers < 1:
        ap.error("--runs: an even number >= 2; --duration > 0; --workers >= 1")
    t0 = time.perf_counter()
    results = run(runs, duration, args.workers)
    render(results, time.perf_counter() - t0, sys.stderr if args.json else sys.stdout)
    if args.json:
        sys.stdout.write(json.dumps(results) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
