"""Snapshot the metrics of every example scenario and every experiment at reduced size.

    python tools/metrics_snapshot.py OUT.json            # write a snapshot
    python tools/metrics_snapshot.py OUT.json --compare BEFORE.json [--tol 1e-12]

Used to check that a refactor or a speed-up leaves results unchanged: take a snapshot
before, one after, and compare (exit 1 and a list of differences if any differ by more
than ``--tol``, relative to the larger magnitude).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def snapshot(experiments: bool) -> dict:
    import sharewalk
    from sharewalk.experiments import EXPERIMENTS
    from sharewalk.io.outputs import json_ready

    out: dict = {"scenarios": {}, "experiments": {}}
    for f in sorted((ROOT / "scenarios").glob("*.toml")):
        sc = sharewalk.load_scenario(f)
        out["scenarios"][f.stem] = json_ready(sharewalk.simulate(sc).metrics)
        print("scenario", f.stem, file=sys.stderr)
    if experiments:
        for name, exp in EXPERIMENTS.items():
            res = exp.run(runs=1, seed=0)
            summary = {k: v for k, v in res.summary.items() if k != "wall_time_s"}
            out["experiments"][name] = json_ready({"rows": res.rows, "summary": summary})
            print("experiment", name, file=sys.stderr)
    return out


def differences(a, b, tol: float, where: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in {'after' if k not in a else 'before'}")
            else:
                out += differences(a[k], b[k], tol, f"{where}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True)) for d in differences(x, y, tol, f"{where}[{i}]")]
    if isinstance(a, float) or isinstance(b, float):
        if a is None or b is None:
            return [] if a is b else [f"{where}: {a!r} != {b!r}"]
        x, y = float(a), float(b)
        if math.isnan(x) and math.isnan(y):
            return []
        if abs(x - y) > tol * max(1.0, abs(x), abs(y)):
            return [f"{where}: {x!r} != {y!r}"]
        return []
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--compare", default=None)
    ap.add_argument("--tol", type=float, default=1e-12)
    ap.add_argument("--no-experiments", action="store_true")
    args = ap.parse_args()
    snap = snapshot(not args.no_experiments)
    Path(args.out).write_text(json.dumps(snap, indent=1, sort_keys=True) + "\n")
    if args.compare:
        before = json.loads(Path(args.compare).read_text())
        diffs = differences(before, snap, args.tol)
        for d in diffs:
            print(d)
        print(f"{len(diffs)} differences (tol {args.tol:g})")
        return 1 if diffs else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
