"""Import time of the control core and of the whole package (issue 11: a walker's computer
restarts its controller; target: ``import sharewalk.control`` under 0.3 s).

    .venv/bin/python benchmarks/bench_import.py [--runs 7]

Each figure is the median over fresh interpreters of ``python -X importtime -c "import M"``
(the cumulative time of the module, as Python reports it), next to ``import numpy`` alone,
the floor of any numpy code, measured in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys


def import_time(module: str) -> float:
    p = subprocess.run([sys.executable, "-X", "importtime", "-c", f"import {module}"], capture_output=True,
                       text=True, check=True)
    last = [line for line in p.stderr.splitlines() if line.rstrip().endswith(f"| {module}")][-1]
    return int(last.split("|")[1]) / 1e6


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    print(f"{'module':<22} {'median [s]':>10} {'min [s]':>8}")
    for module in ("numpy", "sharewalk.contract", "sharewalk.control", "sharewalk", "sharewalk.sim.scenario",
                   "sharewalk.cli"):
        times = [import_time(module) for _ in range(args.runs)]
        print(f"{module:<22} {statistics.median(times):>10.3f} {min(times):>8.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
