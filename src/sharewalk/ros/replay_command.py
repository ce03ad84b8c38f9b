"""``sharewalk replay BAG --scenario SCENARIO.toml [--strategy NAME] [--out DIR] [--json]``:
the command-line wiring of :mod:`sharewalk.ros.replay`.

:func:`add_arguments` imports nothing heavy (``sharewalk --help`` stays fast);
:func:`run_command` replays the bag and returns the exit status: 0 done, 2 invalid input
(a bag without odometry, with unknown message types, truncated, with non-monotonic
stamps, an invalid pose covariance or without its planned path, a path other than the
scenario's, a walk re-planned during the run, a bad scenario or strategy: an
:class:`~sharewalk.errors.InputError` naming the file and the topic or key, printed by
the CLI; nothing is written), 1 internal error or interrupted.
"""

from __future__ import annotations

import argparse
from pathlib import Path as FsPath
from typing import Any

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``sharewalk replay``."""
    parser.add_argument("bag", metavar="BAG", help="a rosbag2 folder or an MCAP file with nav_msgs/msg/Odometry "
                                                   "(e.g. written by `sharewalk export`)")
    parser.add_argument("--scenario", required=True,
                        help="the scenario TOML file of the walk: its path, walker, period, delay and controller")
    parser.add_argument("--strategy", default=None,
                        help="run this registered strategy (its default parameters, built for the scenario's "
                             "path and walker) instead of the scenario's [controller]")
    parser.add_argument("--walker", type=int, default=None,
                        help="the walker of a batch export: its topics /walker_N/... (default: the topics "
                             "without namespace)")
    parser.add_argument("--odom-topic", dest="odom_topic", default=None,
                        help="the odometry the controller sees (default: NS/odom/estimate if the bag has it, "
                             "else NS/odom)")
    parser.add_argument("--table", choices=("parquet", "csv"), default="parquet",
                        help="the replay table's format (default: %(default)s)")
    parser.add_argument("--out", default=None, help="output folder (default: out/replay/<bag name>)")
    parser.add_argument("--json", action="store_true", help="print the metrics as one JSON object on stdout")


def run_command(args: argparse.Namespace, out_console: Any, err_console: Any) -> int:
    """Run ``sharewalk replay``; return the exit status (0 done, 1 internal or interrupted, 2 bad input)."""
    import json
    import sys

    from ..control.registry import STRATEGIES
    from ..errors import InputError
    from ..group.scenario import is_group_scenario
    from ..io.outputs import json_ready
    from ..sim.scenario import parse_scenario, read_scenario_file
    from .replay import _check_plan, read_walk, replay, write_replay

    if args.walker is not None and args.walker < 0:
        raise InputError([("--walker", "expected an integer >= 0")])
    data = read_scenario_file(args.scenario)
    source = str(FsPath(args.scenario))
    if is_group_scenario(data):
        raise InputError([("", "a group scenario (chapter 9): replay runs one walker's strategy; expected a "
                               "single-walker scenario")], source)
    if args.strategy is not None:
        if args.strategy not in STRATEGIES:
            raise InputError([("--strategy", f"unknown strategy {args.strategy!r}; expected one of "
                                             f"{sorted(STRATEGIES)}")])
        controller = data.get("controller") if isinstance(data.get("controller"), dict) else {}
        if controller.get("strategy") != args.strategy:  # the other strategy's keys do not apply
            data = {**data, "controller": {"strategy": args.strategy}}
    scenario = parse_scenario(data, source=source)
    namespace = f"/walker_{args.walker}" if args.walker is not None else ""
    walk = read_walk(args.bag, namespace, args.odom_topic)
    _check_plan(walk, scenario.path, source)
    table, metrics = replay(walk, scenario)
    metrics = {"bag": str(FsPath(args.bag)), "scenario": source, **metrics}
    out = FsPath(args.out) if args.out else FsPath("out") / "replay" / FsPath(args.bag).stem
    files = write_replay(out, table, metrics, args.table)
    if args.json:
        sys.stdout.write(json.dumps(json_ready(metrics)) + "\n")
        return EXIT_OK
    from rich.table import Table

    shown = Table(title=f"replay of {walk.source} ({walk.topic}, {metrics['messages']} messages) with "
                        f"{scenario.strategy}", title_justify="left")
    shown.add_column("metric")
    shown.add_column("value", justify="right")
    for key, value in metrics.items():
        if key in ("bag", "scenario", "strategy", "odometry_topic", "messages"):
            continue
        shown.add_row(key, f"{value:.6g}" if isinstance(value, float) else str(value))
    out_console.print(shown)
    out_console.print("wrote " + ", ".join(str(f) for f in files), markup=False)
    return EXIT_OK
