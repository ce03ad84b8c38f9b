"""Command-line interface: ``sharewalk demo``, ``sharewalk run SCENARIO.toml``.

Exit status: 0 on success, 2 on invalid input (the message names the file, the key path
and what was expected), 1 on an internal error.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path as FsPath
from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from . import __version__
from .metrics.core import CORE_METRIC_KEYS
from .sim.result import Result
from .sim.scenario import Scenario, ScenarioError, load_scenario, parse_scenario, simulate

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2

err_console = Console(stderr=True, highlight=False)
out_console = Console(highlight=False)


class InputError(Exception):
    """Bad command-line input (exit 2)."""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sharewalk",
        description="Authority-sharing control of assistive robotic walkers: simulate "
                    "guidance strategies on walker models with simulated users.")
    p.add_argument("--version", action="version", version=f"sharewalk {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    demo = sub.add_parser("demo", help="run the user alone and the robot in control on the same "
                                       "path and user, side by side")
    demo.add_argument("--out", default="sharewalk-demo", help="output folder (default: %(default)s)")
    demo.add_argument("--seed", type=int, default=None, help="override the demo seed")
    demo.add_argument("--json", action="store_true", help="print the metrics as one JSON object")

    run = sub.add_parser("run", help="simulate a scenario file")
    run.add_argument("scenario", help="scenario TOML file")
    run.add_argument("--out", default=None, help="output folder (default: out/<scenario name>)")
    run.add_argument("--seed", type=int, default=None, help="override [sim] seed")
    run.add_argument("--batch", type=int, default=None, help="override [sim] batch (walkers)")
    run.add_argument("--json", action="store_true",
                     help="print only the metrics, as one JSON object, on stdout")
    exp = sub.add_parser("experiment", help="run a named experiment reproducing a table or figure of the "
                                            "thesis (--list to list them)")
    exp.add_argument("name", nargs="?", help="experiment name")
    exp.add_argument("--list", action="store_true", help="list the experiments")
    exp.add_argument("--out", default=None, help="output folder (default: out/experiments/<name>)")
    exp.add_argument("--runs", type=int, default=None, help="simulated users or seeds per configuration")
    exp.add_argument("--seed", type=int, default=0, help="root seed (default: %(default)s)")
    exp.add_argument("--json", action="store_true", help="print the summary as one JSON object")

    params = sub.add_parser("params", help="list every scenario key with its default, unit and "
                                           "thesis source")
    params.add_argument("--json", action="store_true", help="print the list as one JSON object")
    return p


def cmd_experiment(args: argparse.Namespace) -> int:
    from .experiments import EXPERIMENTS, run_experiment, write_experiment
    from .experiments.base import markdown_table
    from .io.outputs import json_ready

    if args.list or not args.name:
        table = Table(title="experiments", title_justify="left")
        for col in ("name", "reproduces", "default runs", "description"):
            table.add_column(col)
        for e in EXPERIMENTS.values():
            table.add_row(e.name, e.reproduces, str(e.default_runs), e.title)
        (err_console if args.json else out_console).print(table)
        if args.json:
            sys.stdout.write(json.dumps({n: {"reproduces": e.reproduces, "title": e.title}
                                         for n, e in EXPERIMENTS.items()}) + "\n")
        return EXIT_OK
    if args.name not in EXPERIMENTS:
        raise InputError(f"unknown experiment {args.name!r}; expected one of {sorted(EXPERIMENTS)}")
    if args.runs is not None and args.runs < 1:
        raise InputError("--runs: expected an integer >= 1")
    if args.seed < 0:
        raise InputError("--seed: expected an integer >= 0")
    with err_console.status(f"running {args.name}", spinner="line"):
        result = run_experiment(args.name, runs=args.runs, seed=args.seed)
    out = FsPath(args.out) if args.out else FsPath("out") / "experiments" / args.name
    files = write_experiment(result, out)
    if args.json:
        sys.stdout.write(json.dumps(json_ready({"experiment": result.name, "rows": result.rows,
                                                **result.summary})) + "\n")
    else:
        sys.stdout.write(markdown_table(result.rows, result.columns))
        sys.stdout.write("wrote " + ", ".join(str(f) for f in files) + "\n")
    return EXIT_OK


def cmd_params(args: argparse.Namespace) -> int:
    from .io.outputs import json_ready
    from .sim.scenario import describe_keys, parameter_groups

    groups = [(section, selector, describe_keys(cls)) for section, selector, cls in parameter_groups()]
    if args.json:
        sys.stdout.write(json.dumps(json_ready([{"section": s, "selector": sel, "keys": rows}
                                                for s, sel, rows in groups])) + "\n")
        return EXIT_OK
    for section, selector, rows in groups:
        table = Table(title=escape(f"[{section}] {selector}".strip()), title_justify="left")
        table.add_column("key", no_wrap=True)
        table.add_column("default", no_wrap=True)
        table.add_column("unit", no_wrap=True)
        table.add_column("symbol / source")
        table.add_column("description")
        for r in rows:
            d = r["default"]
            source = " ".join(x for x in (r["symbol"], r["source"]) if x)
            table.add_row(r["key"], f"{d:g}" if isinstance(d, float) else escape(str(d)), r["unit"],
                          escape(source), escape(r["doc"]))
        out_console.print(table)
    return EXIT_OK


def _progress(enabled: bool) -> tuple[Callable[[float], None] | None, Callable[[], None]]:
    """A progress callback that shows a bar on stderr once a run passes one second."""
    if not enabled:
        return None, lambda: None
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    start = time.monotonic()
    state: dict[str, Any] = {}

    def update(fraction: float) -> None:
        if "bar" not in state:
            if time.monotonic() - start < 1.0:
                return
            bar = Progress(TextColumn("simulating"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                           TimeRemainingColumn(), console=err_console, transient=True)
            bar.start()
            state["bar"], state["task"] = bar, bar.add_task("sim", total=1.0)
        state["bar"].update(state["task"], completed=fraction)

    def close() -> None:
        if "bar" in state:
            state["bar"].stop()

    return update, close


def _run_scenario(scenario: Scenario, *, seed: int | None, batch: int | None,
                  show_progress: bool) -> Result:
    update, close = _progress(show_progress)
    try:
        return simulate(scenario, seed=seed, batch=batch, progress=update)
    finally:
        close()


def _metrics_table(runs: dict[str, Result]) -> Table:
    table = Table(title="metrics")
    table.add_column("metric")
    for name in runs:
        table.add_column(name, justify="right")
    keys = list(CORE_METRIC_KEYS) + sorted({k for r in runs.values() for k in r.metrics}
                                           - set(CORE_METRIC_KEYS))
    for key in keys:
        cells = []
        for r in runs.values():
            v = r.metrics.get(key)
            cells.append("-" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v)))
        table.add_row(key, *cells)
    return table


def _finish(runs: dict[str, Result], out: FsPath, as_json: bool) -> None:
    from .io.outputs import json_ready, write_outputs

    files = write_outputs(out, runs)
    if as_json:
        metrics = next(iter(runs.values())).metrics if len(runs) == 1 else {
            n: r.metrics for n, r in runs.items()}
        sys.stdout.write(json.dumps(json_ready(metrics)) + "\n")
    else:
        out_console.print(_metrics_table(runs))
        out_console.print("wrote " + ", ".join(str(f) for f in files.values()))


def cmd_run(args: argparse.Namespace) -> int:
    if args.batch is not None and args.batch < 1:
        raise InputError("--batch: expected an integer >= 1")
    if args.seed is not None and args.seed < 0:
        raise InputError("--seed: expected an integer >= 0")
    scenario = load_scenario(args.scenario)
    out = FsPath(args.out) if args.out else FsPath("out") / FsPath(args.scenario).stem
    result = _run_scenario(scenario, seed=args.seed, batch=args.batch, show_progress=True)
    _finish({scenario.strategy: result}, out, args.json)
    return EXIT_OK


def demo_scenario() -> dict[str, Any]:
    """The bundled demo scenario (a drifting, oscillating-speed user on a clothoid path)."""
    import tomllib

    text = resources.files("sharewalk").joinpath("data/scenarios/demo.toml").read_text("utf-8")
    return tomllib.loads(text)


def cmd_demo(args: argparse.Namespace) -> int:
    if args.seed is not None and args.seed < 0:
        raise InputError("--seed: expected an integer >= 0")
    base = demo_scenario()
    runs: dict[str, Result] = {}
    for strategy in ("none", "path_following"):
        data = json.loads(json.dumps(base))
        data["controller"] = {"strategy": strategy}
        scenario = parse_scenario(data, source="demo.toml")
        runs[strategy] = _run_scenario(scenario, seed=args.seed, batch=None, show_progress=True)
    _finish(runs, FsPath(args.out), args.json)
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_OK
    try:
        commands = {"run": cmd_run, "demo": cmd_demo, "params": cmd_params, "experiment": cmd_experiment}
        return commands[args.command](args)
    except ScenarioError as exc:
        err_console.print(f"error: invalid scenario\n{exc}", markup=False)
        return EXIT_INPUT
    except InputError as exc:
        err_console.print(f"error: {exc}", markup=False)
        return EXIT_INPUT
    except KeyboardInterrupt:
        err_console.print("interrupted", markup=False)
        return EXIT_INTERNAL
    except Exception as exc:  # an internal error: report it briefly, traceback on request
        if os.environ.get("SHAREWALK_DEBUG"):
            raise
        err_console.print(f"internal error: {type(exc).__name__}: {exc} "
                          "(set SHAREWALK_DEBUG=1 for the traceback)", markup=False)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
