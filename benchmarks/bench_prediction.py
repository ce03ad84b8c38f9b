"""Accuracy and cost of the pedestrian predictors (sharewalk.prediction).

Run from the repository root::

    .venv/bin/python benchmarks/bench_prediction.py            # full run, about 30 s
    .venv/bin/python benchmarks/bench_prediction.py --quick    # ETH only, fewer timing repeats
    .venv/bin/python benchmarks/bench_prediction.py --json     # table on stderr, one JSON object on stdout
    .venv/bin/python benchmarks/bench_prediction.py --data DIR # the recordings' folder

The figures
-----------
``accuracy``
    ADE and FDE [m] of :class:`ConstantVelocity` (``fit_steps = 2``) and
    :class:`SocialForcePredictor` (default parameters: Helbing & Molnar 1995's constants,
    nothing fitted on these data) under the standard protocol of
    :mod:`sharewalk.prediction.evaluate`: observe 8 annotations (3.2 s), predict 12
    (4.8 s), windows at stride 1 annotation, every pedestrian present at the 8 observed
    instants a neighbour; no walls (the scenes' maps are not used). On ETH
    (``eth/obsmat.txt``), zara01 (``ucy/zara01/obsmat.txt``) and univ
    (``ucy/univ/students003.txt``), with the number of windows, evaluated pedestrians
    and scenes (prediction calls). The data folder: ``--data``, else
    ``$SHAREWALK_PEDESTRIANS``, else ``/work/shared/data/pedestrians``; a missing file's
    row is skipped with the reason. Published for reference: constant velocity on ETH
    about 0.5-0.6 / 1.0-1.3 m (Schöller et al. 2020, depending on the protocol variant);
    social force about 0.8-1.0 / 1.5-2.1 m (Alahi et al. 2016, Social LSTM, tables).
``cost``
    milliseconds per ``predict`` call (median and p90 of the repeats) for N = 10 and 50
    people (random positions in a 15 m square, random velocities, 8 observations),
    horizon 12 steps of 0.4 s; the social-force predictor also with a scene context of
    20 walls and 3 walkers. The re-planner calls it every 0.5 s: **target: social force
    under 20 ms for 50 people**.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from sharewalk.people import load_recording
from sharewalk.prediction import ConstantVelocity, SceneContext, SocialForcePredictor, evaluate, windows_from_tracks

DEFAULT_DATA = "/work/shared/data/pedestrians"
RECORDINGS = {"eth": "eth/obsmat.txt", "zara01": "ucy/zara01/obsmat.txt", "univ": "ucy/univ/students003.txt"}
PUBLISHED = {"constant_velocity": {"eth": "0.5-0.6 / 1.0-1.3 (Schöller et al. 2020)"},
             "social_force": {"eth": "0.8-1.0 / 1.5-2.1 (Alahi et al. 2016)"}}
TARGET_MS = 20.0


def predictors() -> dict[str, object]:
    return {"constant_velocity": ConstantVelocity(), "social_force": SocialForcePredictor()}


def accuracy(data: Path, names: list[str]) -> dict[str, object]:
    out: dict[str, object] = {}
    for name in names:
        path = data / RECORDINGS[name]
        if not path.is_file():
            out[name] = {"skipped": f"{path} not found"}
            continue
        rec = load_recording(path)
        windows = windows_from_tracks(rec)
        row: dict[str, object] = {"windows": windows.windows, "people": windows.people, "scenes": len(windows.scenes),
                                  "mean_neighbours": round(windows.neighbours, 2)}
        for key, predictor in predictors().items():
            t0 = time.perf_counter()
            s = evaluate(predictor, windows)  # type: ignore[arg-type]
            row[key] = {"ade_m": s.ade, "fde_m": s.fde, "seconds": time.perf_counter() - t0}
        out[name] = row
    return out


def _history(n: int, rng: np.random.Generator) -> np.ndarray:
    p0 = rng.uniform(0.0, 15.0, (n, 2))
    v = rng.normal(0.0, 0.8, (n, 2))
    return p0[:, None, :] + v[:, None, :] * (np.arange(8) * 0.4)[None, :, None]


def cost(repeats: int) -> dict[str, object]:
    rng = np.random.default_rng(0)
    walls = np.column_stack([rng.uniform(0, 15, (20, 2)), rng.uniform(0, 15, (20, 2))])
    ctx = SceneContext(walls=walls, robots=np.array([[2.0, 2.0, 1.0, 0.0], [8.0, 8.0, 0.0, 1.0], [12.0, 3.0, -1, 0]]))
    out: dict[str, object] = {}
    for n in (10, 50):
        hist = _history(n, rng)
        cases = [(k, p, None) for k, p in predictors().items()] + [("social_force_context", SocialForcePredictor(), ctx)]
        for key, predictor, context in cases:
            predictor.predict(hist, 12, 0.4, context=context)  # type: ignore[attr-defined]
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                predictor.predict(hist, 12, 0.4, context=context)  # type: ignore[attr-defined]
                times.append(time.perf_counter() - t0)
            ms = 1e3 * np.array(times)
            row = {"median_ms": float(np.median(ms)), "p90_ms": float(np.percentile(ms, 90))}
            if key.startswith("social_force") and n == 50:
                row["target_ms"] = TARGET_MS
                row["meets_target"] = bool(row["median_ms"] < TARGET_MS)
            out[f"{key}_n{n}"] = row
    return out


def run(quick: bool, data: Path) -> dict[str, object]:
    names = ["eth"] if quick else list(RECORDINGS)
    return {"data": str(data), "protocol": "observe 8, predict 12 (0.4 s), stride 1",
            "accuracy": accuracy(data, names), "cost": cost(10 if quick else 50), "published": PUBLISHED}


def render(results: dict[str, object], seconds: float, stream) -> None:
    w = stream.write
    w(f"pedestrian prediction ({results['protocol']}), data {results['data']}\n")
    w(f"{'recording':<10} {'windows':>8} {'people':>7} {'scenes':>7}   {'CV ADE/FDE [m]':>15}   {'SF ADE/FDE [m]':>15}\n")
    for name, row in results["accuracy"].items():  # type: ignore[union-attr]
        if "skipped" in row:
            w(f"{name:<10} skipped: {row['skipped']}\n")
            continue
        cv, sf = row["constant_velocity"], row["social_force"]
        w(f"{name:<10} {row['windows']:>8} {row['people']:>7} {row['scenes']:>7}   "
          f"{cv['ade_m']:>7.3f}/{cv['fde_m']:<7.3f}   {sf['ade_m']:>7.3f}/{sf['fde_m']:<7.3f}\n")
    w("published (ETH): CV 0.5-0.6 / 1.0-1.3 (Schöller et al. 2020); SF 0.8-1.0 / 1.5-2.1 (Alahi et al. 2016)\n")
    w(f"\n{'cost per call (horizon 12)':<32} {'median ms':>10} {'p90 ms':>8}\n")
    for key, row in results["cost"].items():  # type: ignore[union-attr]
        mark = "" if "meets_target" not in row else ("  (target < 20 ms: met)" if row["meets_target"] else
                                                     "  (target < 20 ms: MISSED)")
        w(f"{key:<32} {row['median_ms']:>10.2f} {row['p90_ms']:>8.2f}{mark}\n")
    w(f"\n({seconds:.1f} s)\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="ETH only, fewer timing repeats (well under a minute)")
    ap.add_argument("--json", action="store_true", help="table on stderr, one JSON object on stdout")
    ap.add_argument("--check", action="store_true", help="exit status 1 if a target is missed")
    ap.add_argument("--data", type=Path, default=None,
                    help=f"folder of the recordings (default: $SHAREWALK_PEDESTRIANS, else {DEFAULT_DATA})")
    args = ap.parse_args(argv)
    data = args.data or Path(os.environ.get("SHAREWALK_PEDESTRIANS") or DEFAULT_DATA)
    t0 = time.perf_counter()
    results = run(args.quick, data)
    render(results, time.perf_counter() - t0, sys.stderr if args.json else sys.stdout)
    if args.json:
        sys.stdout.write(json.dumps(results) + "\n")
    missed = [k for k, v in results["cost"].items() if v.get("meets_target") is False]  # type: ignore[union-attr]
    return 1 if args.check and missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
