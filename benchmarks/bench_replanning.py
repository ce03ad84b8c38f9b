"""Cost of re-planning around predicted people (sharewalk.planning.reactive, issue 21).

Run from the repository root::

    .venv/bin/python benchmarks/bench_replanning.py           # about 30 s
    .venv/bin/python benchmarks/bench_replanning.py --quick   # fewer repetitions
    .venv/bin/python benchmarks/bench_replanning.py --json    # table on stderr, one JSON object on stdout

What is measured (median and p90 over the repetitions, after a warm-up):

``check_*``
    one check of :class:`~sharewalk.planning.reactive.ReactiveReplanner` that finds no
    conflict: the prediction of the people (constant velocity, or the social force with
    the map's walls and the walker as context) over 4.8 s and the conflict test along
    the path, for 10 and 50 people seen over 8 observations; the department map's path
    from room_a to the entrance (29 m).
``detour_map``, ``detour_open``
    one :func:`~sharewalk.planning.replan.replan_around` around a person standing on
    that path 9 m ahead of the walker (its predicted discs' hull), with the department
    map (the detour must avoid its walls) and without a map (the same path, open space).
    Target: <= 20 ms per detour.
``replanning_run``
    a whole single-walker run with re-planning (the scenario
    ``scenarios/replanning_crossing.toml``): wall time, and the same run with
    ``enabled = false`` as the reference of the same work without re-planning.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import sys
import time
from pathlib import Path as FsPath

import numpy as np

ROOT = FsPath(__file__).resolve().parents[1]


def _stats(samples: list[float]) -> dict[str, float]:
    s = sorted(samples)
    return {"median_ms": 1e3 * statistics.median(s), "p90_ms": 1e3 * s[int(0.9 * (len(s) - 1))], "n": len(s)}


def _timed(fn, repeat: int) -> dict[str, float]:
    fn()
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return _stats(out)


def _department():
    from sharewalk.planning import load_bundled_map, plan_path

    m = load_bundled_map("department")
    return m, plan_path(m, (3.2, 2.5, math.radians(80)), "entrance").path


def _history(path, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` people walking 3-6 m beside the path, observed 8 times 0.4 s apart: (K, P, 2)."""
    s = rng.uniform(5.0, path.length - 2.0, n)
    x, y, th = path.pose(s)
    side = rng.choice([-1.0, 1.0], n) * rng.uniform(3.0, 6.0, n)
    px, py = x - side * np.sin(th), y + side * np.cos(th)
    v = rng.uniform(0.8, 1.4, n)
    k = np.arange(8)[:, None] * 0.4
    return np.stack([px + v * np.cos(th) * k, py + v * np.sin(th) * k], axis=-1)


def measure_checks(repeat: int) -> dict[str, dict[str, float]]:
    from sharewalk.control import AttitudeLaw
    from sharewalk.models import WalkerGeometry
    from sharewalk.planning.reactive import ReactiveReplanner, ReplanningParams

    m, path = _department()
    rng = np.random.default_rng(0)
    out = {}
    for predictor in ("constant_velocity", "social_force"):
        rp = ReactiveReplanner(ReplanningParams(enabled=True, predictor=predictor), AttitudeLaw,
                               geometry=WalkerGeometry(), map=m)
        for n in (10, 50):
            hist = _history(path, n, rng)
            pose = (*path.pose(np.array([1.0]))[:2], path.pose(np.array([1.0]))[2])
            pose = (float(pose[0][0]), float(pose[1][0]), float(pose[2][0]))

            def check(hist=hist, rp=rp, pose=pose) -> None:
                predicted, taus = rp.predict(hist, pose, 1.0)
                rp.conflicts(predicted, taus, path, 1.0, 1.0)

            out[f"check_{predictor}_n{n}"] = _timed(check, repeat)
    return out


def measure_detours(repeat: int) -> dict[str, dict[str, float]]:
    import shapely

    from sharewalk.planning import replan_around

    m, path = _department()
    p = path.evaluate(19.0)
    centre = (float(p.x - 0.3 * np.sin(p.theta)), float(p.y + 0.3 * np.cos(p.theta)))
    person = shapely.Point(centre).buffer(0.3, quad_segs=4)  # a person standing 0.3 m left of the path
    return {"detour_map": _timed(lambda: replan_around(path, person, walker_s=10.0, map=m), repeat),
            "detour_open": _timed(lambda: replan_around(path, person, walker_s=10.0, map=None), repeat)}


def measure_run() -> dict[str, float]:
    import sharewalk
    from sharewalk.sim.scenario import read_scenario_file

    data = read_scenario_file(ROOT / "scenarios" / "replanning_crossing.toml")
    out = {}
    for enabled in (True, False):
        data["replanning"]["enabled"] = enabled
        sc = sharewalk.parse_scenario(data, source="replanning_crossing.toml")
        sharewalk.simulate(sc, keep_log=False)  # warm-up
        t = time.perf_counter()
        r = sharewalk.simulate(sc, keep_log=False)
        out["on" if enabled else "off"] = {"wall_s": time.perf_counter() - t, "simulated_s": r.metrics["duration_s"],
                                           "replans": r.metrics.get("replans"),
                                           "pedestrian_collisions": r.metrics["pedestrian_collisions"]}
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    repeat = 5 if args.quick else 30
    figures = {**measure_checks(repeat), **measure_detours(max(3, repeat // 3))}
    run = measure_run()
    out = sys.stderr if args.json else sys.stdout
    print(f"Python {platform.python_version()}, numpy {np.__version__}", file=out)
    print(f"{'figure':<34} {'median ms':>10} {'p90 ms':>8}", file=out)
    for name, f in figures.items():
        note = ""
        if name.startswith("detour"):
            note = "  (target <= 20 ms: " + ("met" if f["median_ms"] <= 20.0 else "MISSED") + ")"
        print(f"{name:<34} {f['median_ms']:>10.2f} {f['p90_ms']:>8.2f}{note}", file=out)
    for mode, r in run.items():
        print(f"replanning_crossing.toml, re-planning {mode}: {r['wall_s']:.2f} s for {r['simulated_s']:.1f} s "
              f"simulated, replans {r['replans']}, contacts {r['pedestrian_collisions']}", file=out)
    if args.json:
        sys.stdout.write(json.dumps({"figures": figures, "run": run}) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
