"""Export throughput of ``sharewalk export`` (sharewalk.ros.export): messages per second
for a 60 s run, as MCAP and as rosbag2, against plain references of the same work in the
same run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_export.py            # 3 repetitions (best kept); about 10 s
    .venv/bin/python benchmarks/bench_export.py --quick    # 1 repetition, a 20 s run
    .venv/bin/python benchmarks/bench_export.py --json     # table on stderr, one JSON object on stdout

What is measured
----------------
One walker over 60 s at the 7 ms period (8,572 logged steps): the braked walker with the
braking and haptic guidance of chapter 5 and the 100 ms actuation delay, a drifting user
at 0.8 m/s on a 60 m path; simulated once, not timed. Its bag has 26 topics: 23 with one
message per step (odometry, tf, the two twists, the authority, two devices, the brake
state, the controller's ten signals, five errors) and 3 written once (the path, the map's
markers, the static transform), 197,159 messages in all. Rows:

``build + serialize``
    the plain reference: every message of the bag built (``rosbags`` dataclasses) and
    CDR-serialized, nothing written (``bag_messages`` + ``serialize_cdr``);
``mcap``
    :func:`~sharewalk.ros.export.write_bag` to one ``.mcap`` file (rosbags' MCAP storage,
    then renamed): the reference's work plus the writing;
``rosbag2``
    the same to a rosbag2 folder (``metadata.yaml`` + MCAP);
``log.npz``
    the run folder's own log write (``np.savez_compressed`` of the same log), for scale.

Each time is the best of the repetitions (wall clock, ``time.perf_counter``); messages per
second = bag messages / time (for ``log.npz``: the same message count over its time, so
the columns compare). It reports; it does not assert.
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from sharewalk.ros import export
from sharewalk.ros.messages import Builder
from sharewalk.sim.scenario import parse_scenario, simulate

SCENARIO = {
    "sim": {"dt_s": 0.007, "duration_s": 60.0, "seed": 1, "actuation_delay_s": 0.1},
    "path": {"waypoints": [[0, 0], [10, 2], [20, 0], [30, 2], [40, 0], [50, 2], [60, 0]]},
    "vehicle": {"model": "braked", "pose": [0.0, 0.3, 5.0]},
    "user": {"model": "drift", "speed": {"profile": "constant", "mean_mps": 0.8}},
    "controller": {"strategy": "braking_haptic"},
}


def best(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="1 repetition of a 20 s run")
    ap.add_argument("--json", action="store_true", help="table on stderr, one JSON object on stdout")
    args = ap.parse_args()
    repeats = 1 if args.quick else 3
    data = json.loads(json.dumps(SCENARIO))
    if args.quick:
        data["sim"]["duration_s"] = 20.0
    scenario = parse_scenario(data, source="bench_export")
    result = simulate(scenario)
    log = result.log
    desc = export.describe_result(result, scenario)
    rows = int(log["t"].shape[0])
    tmp = Path(tempfile.mkdtemp(prefix="bench_export-"))
    try:
        def serialize_only() -> int:
            b = Builder()
            return sum(len(b.serialize(msg)) for _, _, _, msg in export.bag_messages(log, desc, b))

        summary: dict[str, object] = {}

        def to_mcap() -> None:
            summary.update(export.write_bag(log, desc, tmp / "run.mcap", "mcap"))

        def to_rosbag2() -> None:
            export.write_bag(log, desc, tmp / "run_bag", "rosbag2")

        def to_npz() -> None:
            np.savez_compressed(tmp / "log.npz", **log)

        timings = {"build + serialize": best(serialize_only, repeats), "mcap": best(to_mcap, repeats),
                   "rosbag2": best(to_rosbag2, repeats), "log.npz": best(to_npz, repeats)}
        messages = int(summary["messages"])
        sizes = {"build + serialize": serialize_only(), "mcap": (tmp / "run.mcap").stat().st_size,
                 "rosbag2": sum(f.stat().st_size for f in (tmp / "run_bag").iterdir()),
                 "log.npz": (tmp / "log.npz").stat().st_size}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    out = sys.stderr if args.json else sys.stdout
    print(f"export of a {rows * scenario.settings.dt:.0f} s run ({rows:,} steps, {messages:,} messages on "
          f"{len(summary['topics'])} topics), best of {repeats}; {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}", file=out)
    print(f"{'work':<20}{'time [s]':>10}{'messages/s':>14}{'MB':>9}{'x reference':>13}", file=out)
    ref = timings["build + serialize"]
    for name, sec in timings.items():
        print(f"{name:<20}{sec:>10.3f}{messages / sec:>14,.0f}{sizes[name] / 1e6:>9.2f}{sec / ref:>13.2f}", file=out)
    if args.json:
        sys.stdout.write(json.dumps({"run_s": rows * scenario.settings.dt, "steps": rows, "messages": messages,
                                     "repeats": repeats,
                                     "rows": {n: {"time_s": s, "messages_per_s": messages / s, "bytes": sizes[n]}
                                              for n, s in timings.items()}}) + "\n")


if __name__ == "__main__":
    main()
