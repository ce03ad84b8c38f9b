"""Speed of the path planner (sharewalk.planning), with its target.

Run from the repository root::

    .venv/bin/python benchmarks/bench_planning.py            # full run, about 15 s
    .venv/bin/python benchmarks/bench_planning.py --quick    # fewer repetitions, about 8 s
    .venv/bin/python benchmarks/bench_planning.py --json     # table on stderr, JSON on stdout
    .venv/bin/python benchmarks/bench_planning.py --check    # exit 1 if the target is missed

The figures
-----------
1. ``prepare``: building what the map's :class:`~sharewalk.planning.Planner` caches
   (inflated free area, its medial-axis roadmap, the distance field, the blocked area),
   once per map: wall time [ms]. :func:`plan_path` then uses these caches (one per map
   object, :func:`~sharewalk.planning.planner_for`).
2. ``department``: :func:`sharewalk.planning.plan_path` for queries across the
   ``department`` map after :func:`prepare` (route search, waypoint selection, heading
   optimization, exact clearance check, path sampling). Each query is timed
   ``repeats`` times; reported: the median over all calls, per query and overall.
   **Target: median <= 50 ms** for the crossing query ``room_a`` -> ``hall`` (through
   the corridor crossing), and for the median over all queries.
3. ``growth``: the same queries on the department with N extra random boxes (0.4 m to
   0.8 m, chairs and trolleys) placed in the rooms at least 1.2 m from every other
   obstacle and 1 m from every place (so no passage closes), for N = 0 to 30 (about
   as many as the rooms hold); reported: the preparation time, the roadmap size, the median
   query time and the queries that succeeded. The walker starts facing along its
   route (a box may stand where the fixed headings of figure 2 point). The boxes come
   from a seeded generator (``--seed``).
4. ``open hall``: the same growth in an empty 30 m x 16 m hall with N = 0 to 75
   random boxes at least 1.2 m apart, from corner to corner (three queries): how the
   roadmap and the query time grow with the number of obstacles where no room fills.
5. ``replan``: :func:`sharewalk.planning.replan_around` around a person standing in
   the corridor 9 m ahead of the walker: median wall time [ms]. For information.

Timing uses ``time.perf_counter`` with the garbage collector enabled; every figure is
warmed up once. Timings depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from typing import Any

import numpy as np
import shapely

from sharewalk.models import WalkerGeometry
from sharewalk.planning import (
    MapData,
    PlannerParams,
    PlanningError,
    load_bundled_map,
    parse_map,
    plan_path,
    prepare,
    replan_around,
)

TARGET_MS = 50.0
INFLATION_M = WalkerGeometry().footprint_radius + PlannerParams().safety_margin
QUERIES: list[tuple[str, tuple[float, float, float], str]] = [
    ("room_a -> hall (crossing)", (3.2, 2.5, math.radians(80)), "hall"),
    ("entrance -> restrooms", (28.8, 7.3, math.pi), "restrooms"),
    ("lab -> room_c", (3.8, 11.5, -math.pi / 2), "room_c"),
    ("office -> lift", (9.8, 10.8, -math.pi / 2), "lift"),
    ("room_c -> lab", (26.0, 3.6, math.pi / 2), "lab"),
]
ROOMS = [(0.6, 0.6, 5.8, 5.3), (7.2, 0.6, 12.3, 5.3), (16.3, 0.6, 21.8, 5.3), (23.2, 0.6, 29.4, 5.3),
         (0.6, 9.3, 5.8, 15.4), (7.2, 9.3, 12.3, 15.4), (16.3, 9.3, 29.4, 15.4)]


def _median_ms(fn: Any, repeats: int) -> tuple[float, list[float]]:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1e3)
    return float(np.median(times)), times


def with_random_boxes(base: MapData, n: int, rng: np.random.Generator) -> MapData:
    """The map plus up to ``n`` random boxes in its rooms (module docstring, figure 3)."""
    data = base.to_json()
    shapes = [shapely.Polygon(p) for p in base.obstacles]
    places = [shapely.Point(v) for v in base.places.values()]
    boxes: list[list[list[float]]] = []
    tries = 0
    while len(boxes) < n and tries < 200 * (n + 1):
        tries += 1
        x0, y0, x1, y1 = ROOMS[int(rng.integers(len(ROOMS)))]
        w, h = rng.uniform(0.4, 0.8, size=2)
        cx, cy = rng.uniform(x0 + w / 2, x1 - w / 2), rng.uniform(y0 + h / 2, y1 - h / 2)
        box = shapely.box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
        if any(box.distance(s) < 1.2 for s in shapes) or any(box.distance(p) < 1.0 for p in places):
            continue
        if base.boundary is not None and shapely.Polygon(base.boundary).exterior.distance(box) < 1.2:
            continue
        shapes.append(box)
        boxes.append([list(c) for c in box.exterior.coords[:-1]])
    return parse_map({
        "name": f"{base.name}+{len(boxes)}",
        "boundary": {"polygon": data["boundary"]},
        "obstacles": [{"name": o["name"], "polygon": o["polygon"]} for o in data["obstacles"]]
        + [{"name": f"box_{k}", "polygon": b} for k, b in enumerate(boxes)],
        "places": {p["name"]: [p["x"], p["y"]] for p in data["places"]},
    })


HALL_PLACES = {"sw": [1.0, 1.0], "ne": [29.0, 15.0], "nw": [1.0, 15.0], "se": [29.0, 1.0]}
HALL_QUERIES = [("sw", "ne"), ("nw", "se"), ("sw", "se")]


def hall_with_boxes(n: int, rng: np.random.Generator) -> MapData:
    """An empty 30 m x 16 m hall with up to ``n`` random boxes (figure 4)."""
    places = [shapely.Point(v) for v in HALL_PLACES.values()]
    shapes: list[shapely.Polygon] = []
    ring = shapely.box(0, 0, 30, 16).exterior
    tries = 0
    while len(shapes) < n and tries < 200 * (n + 1):
        tries += 1
        w, h = rng.uniform(0.4, 0.8, size=2)
        cx, cy = rng.uniform(1.5, 28.5), rng.uniform(1.5, 14.5)
        box = shapely.box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
        if (ring.distance(box) < 1.2 or any(box.distance(s) < 1.2 for s in shapes)
                or any(box.distance(p) < 1.0 for p in places)):
            continue
        shapes.append(box)
    return parse_map({"name": f"hall+{len(shapes)}", "boundary": {"polygon": [[0, 0], [30, 0], [30, 16], [0, 16]]},
                      "obstacles": [{"polygon": [list(c) for c in b.exterior.coords[:-1]]} for b in shapes],
                      "places": HALL_PLACES})


def _growth_row(m: MapData, queries: list[tuple[tuple[float, float], str]], n_base: int,
                repeats: int) -> dict[str, Any]:
    t = time.perf_counter()
    planner = prepare(m)
    prep = (time.perf_counter() - t) * 1e3
    space = planner.free_space_for(INFLATION_M)
    times, ok = [], 0
    for (x, y), goal in queries:
        route = space.route((x, y), m.places[goal])
        ahead = route[np.searchsorted(np.cumsum(np.r_[0.0, np.hypot(*np.diff(route, axis=0).T)]), 1.0)]
        start = (x, y, math.atan2(ahead[1] - y, ahead[0] - x))
        try:
            med, _ = _median_ms(lambda s=start, g=goal, mm=m: plan_path(mm, s, g), repeats)
            times.append(med)
            ok += 1
        except PlanningError:
            pass
    return {"boxes": len(m.obstacles) - n_base, "obstacles": len(m.obstacles), "prepare_ms": prep,
            "roadmap_nodes": len(space.nodes), "median_ms": float(np.median(times)) if times else None,
            "succeeded": ok, "queries": len(queries)}


def run(repeats: int, growth_repeats: int, counts: list[int], seed: int) -> dict[str, Any]:
    out: dict[str, Any] = {}
    t = time.perf_counter()
    dep = load_bundled_map("department")
    out["load_ms"] = (time.perf_counter() - t) * 1e3
    t = time.perf_counter()
    prepare(dep)
    out["prepare_ms"] = (time.perf_counter() - t) * 1e3

    per_query = {}
    every: list[float] = []
    for label, start, goal in QUERIES:
        med, times = _median_ms(lambda s=start, g=goal: plan_path(dep, s, g), repeats)
        plan = plan_path(dep, start, goal)
        per_query[label] = {"median_ms": med, "length_m": plan.length_m,
                            "min_clearance_m": plan.min_clearance_m, "max_curvature_per_m": plan.max_curvature_per_m}
        every += times
    out["department"] = per_query
    out["department_median_ms"] = float(np.median(every))
    out["crossing_median_ms"] = per_query[QUERIES[0][0]]["median_ms"]

    rng = np.random.default_rng(seed)
    dep_queries = [((x, y), goal) for _, (x, y, _), goal in QUERIES]
    out["growth"] = [_growth_row(with_random_boxes(dep, n, rng), dep_queries, len(dep.obstacles), growth_repeats)
                     for n in counts]
    hall_queries = [(tuple(HALL_PLACES[a]), b) for a, b in HALL_QUERIES]
    out["hall_growth"] = [_growth_row(hall_with_boxes(n, rng), hall_queries, 0, growth_repeats)  # type: ignore[arg-type]
                          for n in (0, 20, 40, 60, 75)]

    plan = plan_path(dep, QUERIES[0][1], "entrance")
    p = plan.path.evaluate(19.0)
    a = np.linspace(0.0, 2 * math.pi, 13)[:-1]
    cx, cy = float(p.x - 0.3 * np.sin(p.theta)), float(p.y + 0.3 * np.cos(p.theta))
    person = np.column_stack([cx + 0.3 * np.cos(a), cy + 0.3 * np.sin(a)])
    out["replan_median_ms"], _ = _median_ms(lambda: replan_around(plan, person, walker_s=10.0, map=dep), repeats)
    return out


def report(out: dict[str, Any], stream: Any) -> None:
    w = stream.write
    w(f"sharewalk planning benchmark: {platform.platform()}, {platform.processor() or platform.machine()}, "
      f"Python {platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} CPUs\n\n")
    w(f"department map: load {out['load_ms']:.1f} ms, prepare (roadmap + distance field) {out['prepare_ms']:.1f} ms\n\n")
    w(f"{'query (department)':<28}{'median ms':>10}{'length m':>10}{'clear. m':>10}{'max c 1/m':>11}\n")
    for label, q in out["department"].items():
        w(f"{label:<28}{q['median_ms']:>10.1f}{q['length_m']:>10.1f}{q['min_clearance_m']:>10.3f}"
          f"{q['max_curvature_per_m']:>11.2f}\n")
    verdict = lambda v: "meets" if v <= TARGET_MS else "MISSES"  # noqa: E731
    w(f"\ncrossing query median {out['crossing_median_ms']:.1f} ms ({verdict(out['crossing_median_ms'])} "
      f"target <= {TARGET_MS:g} ms); all queries median {out['department_median_ms']:.1f} ms "
      f"({verdict(out['department_median_ms'])} target)\n\n")
    w("department with random boxes in its rooms\n")
    w(f"{'extra boxes':>11}{'obstacles':>11}{'prepare ms':>12}{'roadmap nodes':>15}{'median ms':>11}{'solved':>8}\n")
    for g in out["growth"]:
        med = "-" if g["median_ms"] is None else f"{g['median_ms']:.1f}"
        w(f"{g['boxes']:>11}{g['obstacles']:>11}{g['prepare_ms']:>12.1f}{g['roadmap_nodes']:>15}"
          f"{med:>11}{g['succeeded']:>5}/{g['queries']}\n")
    w("\nopen 30 m x 16 m hall, corner to corner\n")
    w(f"{'boxes':>11}{'obstacles':>11}{'prepare ms':>12}{'roadmap nodes':>15}{'median ms':>11}{'solved':>8}\n")
    for g in out["hall_growth"]:
        med = "-" if g["median_ms"] is None else f"{g['median_ms']:.1f}"
        w(f"{g['boxes']:>11}{g['obstacles']:>11}{g['prepare_ms']:>12.1f}{g['roadmap_nodes']:>15}"
          f"{med:>11}{g['succeeded']:>5}/{g['queries']}\n")
    w(f"\nreplan around a person in the corridor: median {out['replan_median_ms']:.1f} ms\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--json", action="store_true", help="table on stderr, one JSON object on stdout")
    ap.add_argument("--check", action="store_true", help="exit status 1 if the target is missed")
    ap.add_argument("--seed", type=int, default=1, help="seed of the random boxes")
    args = ap.parse_args(argv)
    repeats, growth_repeats = (5, 2) if args.quick else (21, 5)
    out = run(repeats, growth_repeats, [0, 10, 20, 30], args.seed)
    report(out, sys.stderr if args.json else sys.stdout)
    if args.json:
        print(json.dumps(out))
    missed = out["crossing_median_ms"] > TARGET_MS or out["department_median_ms"] > TARGET_MS
    return 1 if (args.check and missed) else 0


if __name__ == "__main__":
    raise SystemExit(main())
