"""``sharewalk drive SCENARIO.toml``: a scenario's strategy through the real-time runtime.

:func:`add_arguments` fills the sub-parser (importing nothing heavy); :func:`run_command`
runs it and returns the exit status: 0 the run ended by its duration, at the end of the
path or by the walker's own stop (a simulated collision); 1 the watchdog released the
walker on a fault, or SIGINT/SIGTERM stopped it (released; the report is printed all the
same); 2 invalid input (a group scenario, ``batch`` > 1, an estimator, a bad option:
the message names the key).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``sharewalk drive``."""
    parser.add_argument("scenario", help="scenario TOML file (one walker: batch 1, truth localization)")
    parser.add_argument("--realtime", action="store_true",
                        help="pace the periods in wall-clock time against the simulated walker (default: the same "
                             "loop on a simulated clock, as fast as possible: the simulator's trajectory)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S seconds of the walker's time (default: the scenario's sim.duration_s)")
    parser.add_argument("--speed", type=float, default=1.0, metavar="X",
                        help="with --realtime: deadlines every period / X of wall time (the controller still "
                             "steps with dt = period)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the simulated user and sensors "
                                                                "(default: the scenario's)")
    parser.add_argument("--json", action="store_true", help="print the report as one JSON object on stdout")


def _refuse(err_console: Any, message: str) -> int:
    err_console.print(f"error: {message}", markup=False, soft_wrap=True)
    return EXIT_INPUT


def run_command(args: argparse.Namespace, out_console: Any, err_console: Any) -> int:
    """Run ``sharewalk drive``; return the exit status (module docstring)."""
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        return _refuse(err_console, f"--duration: expected a positive number of seconds, got {args.duration:g}")
    if not (math.isfinite(args.speed) and args.speed > 0):
        return _refuse(err_console, f"--speed: expected a positive number, got {args.speed:g}")
    if args.speed != 1.0 and not args.realtime:
        return _refuse(err_console, "--speed: only with --realtime (without it the loop already runs as fast as "
                                    "possible)")
    if args.seed is not None and args.seed < 0:
        return _refuse(err_console, "--seed: expected an integer >= 0")
    from ..errors import InputError
    from ..group.scenario import is_group_scenario
    from ..sim.scenario import parse_scenario, read_scenario_file
    from .drive import drive_scenario

    data = read_scenario_file(args.scenario)
    if is_group_scenario(data):
        key = "walkers" if "walkers" in data else "group"
        raise InputError([(key, "a group scenario guides several walkers; the runtime drives one walker: expected "
                                "a single-walker scenario")], args.scenario)
    scenario = parse_scenario(data, source=args.scenario)
    started = []

    def on_tick(tick: Any) -> None:
        if not started:  # the loop runs: say so once (a supervisor may wait for it)
            started.append(True)
            sys.stderr.write(f"driving {scenario.strategy} on {scenario.walker.name} "
                             f"({'real time' if args.realtime else 'simulated clock'}); Ctrl-C releases the walker\n")
            sys.stderr.flush()

    report, _, _ = drive_scenario(scenario, seed=args.seed, realtime=args.realtime, duration_s=args.duration,
                                  speed=args.speed, on_tick=on_tick)
    out = report.to_dict()
    if args.json:
        sys.stdout.write(json.dumps(out) + "\n")
        sys.stdout.flush()
    else:
        from rich.markup import escape
        from rich.table import Table

        table = Table(title=escape(f"drive {scenario.source} ({scenario.strategy}, {scenario.walker.name}, "
                            f"{'real time' if args.realtime else 'simulated clock'})"), title_justify="left")
        table.add_column("quantity")
        table.add_column("value", justify="right")
        ms = 1e3
        rows = [("periods", str(report.periods)), ("period [ms]", f"{report.period_s * ms:g}"),
                ("speed", f"{report.speed:g}"), ("walker time [s]", f"{out['plant_time_s']:.3f}"),
                ("wall time [s]", f"{report.wall_time_s:.3f}"),
                ("jitter median / p99 / max [ms]", f"{report.jitter_median_s * ms:.3f} / "
                 f"{report.jitter_p99_s * ms:.3f} / {report.jitter_max_s * ms:.3f}"),
                ("latency median / p99 / max [ms]", f"{report.latency_median_s * ms:.3f} / "
                 f"{report.latency_p99_s * ms:.3f} / {report.latency_max_s * ms:.3f}"),
                ("deadline misses (most in a row)", f"{report.deadline_misses} ({report.max_consecutive_misses})"),
                ("progress s [m]", f"{report.s_m:.2f} of {scenario.path.length:.2f}"),
                ("released", str(report.released)), ("ended", report.reason)]
        for name, value in rows:
            table.add_row(escape(name), escape(value))
        out_console.print(table)
    return EXIT_OK if report.fault is None and not report.reason.startswith("signal") else EXIT_INTERNAL
