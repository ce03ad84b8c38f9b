"""Import time of the control core and of the whole package (issue 11: a walker's computer
restarts its controller; target: ``import sharewalk.control`` under 0.3 s), and start-up of
the command line (issue 12: ``sharewalk --help`` <= 0.25 s, ``sharewalk plan ... --json``
<= 0.5 s).

    .venv/bin/python benchmarks/bench_import.py [--runs 7] [--scenario FILE]

Each module figure is the median over fresh interpreters of ``python -X importtime -c
"import M"`` (the cumulative time of the module, as Python reports it), next to ``import
numpy`` alone, the floor of any numpy code, measured in the same run.

Each command figure is the wall time of the whole ``sharewalk ...`` process (the console
script next to this interpreter), median and best over ``--runs`` runs, from a temporary
folder (the default output folders ``out/...`` go there):

* ``sharewalk --help``;
* ``sharewalk plan department --from 1,1,0 --to restrooms --json`` (plans, prints the
  plan, writes ``out/plan/plan.json``, no figure);
* ``sharewalk run SMALL.toml --json --no-log``: a 2 s walk along a spline (or
  ``--scenario FILE``), so that start-up, not simulation, dominates.

Timings depend on the machine and its load: compare runs made on the same machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: The small scenario ``run`` is timed on (start-up dominates its 2 simulated seconds).
SMALL_SCENARIO = """\
[sim]
dt_s = 0.007
duration_s = 2.0
seed = 1
[path]
waypoints = [[0, 0], [4, 1], [8, 0], [12, 2]]
[vehicle]
model = "unicycle"
pose = [0.0, 0.3, 5.0]
[user]
model = "drift"
[controller]
strategy = "path_following"
"""


def import_time(module: str) -> float:
    p = subprocess.run([sys.executable, "-X", "importtime", "-c", f"import {module}"], capture_output=True,
                       text=True, check=True)
    last = [line for line in p.stderr.splitlines() if line.rstrip().endswith(f"| {module}")][-1]
    return int(last.split("|")[1]) / 1e6


def sharewalk_command() -> list[str]:
    """The ``sharewalk`` console script of this interpreter's environment, else ``python -m
    sharewalk.cli``."""
    script = Path(sys.executable).parent / "sharewalk"
    return [str(script)] if script.exists() else [sys.executable, "-m", "sharewalk.cli"]


class CommandFailed(Exception):
    """A timed command exited with a non-zero status."""


def process_time(argv: list[str], cwd: str) -> float:
    """Wall time [s] of one run of ``argv`` as a fresh process (:class:`CommandFailed` if
    it fails)."""
    start = time.perf_counter()
    p = subprocess.run(argv, cwd=cwd, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if p.returncode != 0:
        raise CommandFailed(f"exited {p.returncode}: {p.stderr.strip().splitlines()[0] if p.stderr.strip() else ''}")
    return elapsed


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--scenario", default=None, help="scenario for the `run` figure (default: a 2 s walk)")
    args = ap.parse_args()
    print(f"{'module':<22} {'median [s]':>10} {'min [s]':>8}")
    for module in ("numpy", "sharewalk.contract", "sharewalk.control", "sharewalk", "sharewalk.sim.scenario",
                   "sharewalk.cli"):
        times = [import_time(module) for _ in range(args.runs)]
        print(f"{module:<22} {statistics.median(times):>10.3f} {min(times):>8.3f}")

    sw = sharewalk_command()
    with tempfile.TemporaryDirectory(prefix="bench-import-") as tmp:
        scenario = os.path.abspath(args.scenario) if args.scenario else os.path.join(tmp, "small.toml")
        if not args.scenario:
            Path(scenario).write_text(SMALL_SCENARIO, encoding="utf-8")
        commands = [
            ("sharewalk --help", [*sw, "--help"], 0.25),
            ("sharewalk plan --json", [*sw, "plan", "department", "--from", "1,1,0", "--to", "restrooms", "--json"],
             0.5),
            ("sharewalk run --json", [*sw, "run", scenario, "--json", "--no-log"], None),
        ]
        print()
        print(f"{'command (process)':<22} {'median [s]':>10} {'min [s]':>8} {'target [s]':>10}")
        failed = False
        for label, argv, target in commands:
            goal = "-" if target is None else f"<= {target:g}"
            try:
                process_time(argv, tmp)  # warm the file cache (and numba's on-disk cache) first
                times = [process_time(argv, tmp) for _ in range(args.runs)]
            except CommandFailed as exc:
                print(f"{label:<22} {'failed':>10} {'':>8} {goal:>10}  {exc}")
                failed = True
                continue
            print(f"{label:<22} {statistics.median(times):>10.3f} {min(times):>8.3f} {goal:>10}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
