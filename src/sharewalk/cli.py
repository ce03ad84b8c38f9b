"""Command-line interface: ``sharewalk demo``, ``sharewalk run SCENARIO.toml``.

Exit status: 0 on success, 2 on invalid input (the message names the file, the key path
and what was expected), 1 on an internal error.

With ``--json``, ``run`` and ``plan`` draw no figures (matplotlib is not even imported)
unless ``--figures`` or an explicit ``--out DIR`` asks for them; their data files
(``metrics.json`` and ``log.npz``, ``plan.json``) are written as without ``--json``, to
the default folder when ``--out`` is not given. Without ``--json`` nothing changes: the
figures are drawn. See :func:`_wants_figures`.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

from . import __version__
from .errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from rich.table import Table

    from .sim.result import Result
    from .sim.scenario import Scenario

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2

class _LazyConsole:
    """A rich console made at its first use: ``sharewalk --help`` imports neither rich
    nor the simulator (the commands import what they need)."""

    def __init__(self, **options: Any) -> None:
        self._options = options
        self._console: Any = None

    @property
    def console(self) -> Any:
        """The rich ``Console`` itself (for rich objects that take one, such as ``Progress``)."""
        if self._console is None:
            from rich.console import Console

            self._console = Console(**self._options)
        return self._console

    def __getattr__(self, name: str) -> Any:
        return getattr(self.console, name)


err_console = _LazyConsole(stderr=True, highlight=False)
out_console = _LazyConsole(highlight=False)


def Table(*args: Any, **kwargs: Any) -> Any:  # noqa: N802 (rich's class, imported on use)
    from rich.table import Table as RichTable

    return RichTable(*args, **kwargs)


def escape(text: str) -> str:
    from rich.markup import escape as rich_escape

    return rich_escape(text)


class CommandLineError(Exception):
    """Bad command-line input (exit 2)."""


FIGURES_HELP = ("draw the figures even with --json (with --json and no --out they are skipped, "
                "and matplotlib is not loaded)")


def _wants_figures(args: argparse.Namespace) -> bool:
    """Whether ``run`` or ``plan`` draws its figures: always without ``--json``; with
    ``--json`` only when asked, by ``--figures`` or by an explicit ``--out DIR``."""
    return bool(args.figures or not args.json or args.out is not None)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sharewalk",
        description="Authority-sharing control of assistive robotic walkers: simulate "
                    "guidance strategies on walker models with simulated users.")
    p.add_argument("--version", action="version", version=f"sharewalk {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    demo = sub.add_parser("demo", help="the combined braking and haptic guidance in the lab arena, "
                                       "side by side with the user alone")
    demo.add_argument("--out", default="sharewalk-demo", help="output folder (default: %(default)s)")
    demo.add_argument("--seed", type=int, default=None, help="override the demo seed")
    demo.add_argument("--json", action="store_true", help="print the metrics as one JSON object")

    run = sub.add_parser("run", help="simulate a scenario file")
    run.add_argument("scenario", help="scenario TOML file")
    run.add_argument("--out", default=None, help="output folder (default: out/<scenario name>)")
    run.add_argument("--seed", type=int, default=None, help="override [sim] seed")
    run.add_argument("--batch", type=int, default=None, help="override [sim] batch (walkers)")
    run.add_argument("--json", action="store_true",
                     help="print only the metrics, as one JSON object, on stdout; metrics.json and "
                          "the log are still written, the figures only with --out or --figures")
    run.add_argument("--figures", action="store_true", help=FIGURES_HELP)
    run.add_argument("--no-log", dest="no_log", action="store_true",
                     help="keep no per-step log: metrics only (metrics.json; no log file and no figures, "
                          "which draw the log), in memory that does not grow with the duration")
    run.add_argument("--log-format", dest="log_format", choices=("npz", "parquet"), default="npz",
                     help="the per-step log as log.npz, (T, B) arrays (default), or log.parquet, one row per "
                          "logged step and walker (needs pyarrow: pip install \"sharewalk[data]\")")
    run.add_argument("--export", choices=EXPORT_FORMATS, default=None,
                     help="also write the run as a ROS 2 bag of standard messages in the output folder: one MCAP "
                          "file, or a rosbag2 folder (needs the extra ros: pip install \"sharewalk[ros]\")")
    run.add_argument("--live", action="store_true",
                     help="serve the run over the Foxglove WebSocket protocol on 127.0.0.1 (open "
                          "ws://127.0.0.1:PORT in Foxglove), paced by --speed (needs the extra ros)")
    run.add_argument("--port", type=int, default=8765, help="the --live server's port (default: %(default)s)")
    run.add_argument("--speed", type=float, default=1.0,
                     help="--live: simulated seconds per wall-clock second (default: %(default)s, real time)")
    exp = sub.add_parser("experiment", help="run a named experiment reproducing a table or figure of the "
                                            "thesis (--list to list them)")
    exp.add_argument("name", nargs="?", help="experiment name")
    exp.add_argument("--list", action="store_true", help="list the experiments")
    exp.add_argument("--out", default=None, help="output folder (default: out/experiments/<name>)")
    exp.add_argument("--runs", type=int, default=None, help="simulated users or seeds per configuration")
    exp.add_argument("--seed", type=int, default=0, help="root seed (default: %(default)s)")
    exp.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    exp.add_argument("--set", dest="settings", action="append", default=[], metavar="OPTION.KEY=VALUE",
                     help="change an option of the experiment, with the keys of a scenario file "
                          "(e.g. user.haptic.turn_rate_dps=30; VALUE is a TOML value); repeatable; "
                          "--list shows each experiment's options")
    exp.add_argument("--export", choices=EXPORT_FORMATS, default=None,
                     help="also write the experiment's recorded runs as ROS 2 bags (the extra ros)")

    plan = sub.add_parser("plan", help="plan a safe, comfortable clothoid path on a map (thesis §3.3)")
    plan.add_argument("map", help="a map TOML file or the name of a bundled map (see `sharewalk maps`)")
    plan.add_argument("--from", dest="start", required=True, metavar="X,Y,THETA_DEG",
                      help="the walker's pose: x [m], y [m], heading [deg]")
    plan.add_argument("--to", dest="goal", required=True, metavar="PLACE|X,Y", help="a place name or a point [m]")
    plan.add_argument("--out", default=None, help="output folder (default: out/plan)")
    plan.add_argument("--json", action="store_true",
                      help="print the plan as one JSON object on stdout; plan.json is still written, "
                           "plan.png only with --out or --figures")
    plan.add_argument("--figures", action="store_true", help=FIGURES_HELP)

    maps = sub.add_parser("maps", help="list the bundled maps")
    maps.add_argument("--json", action="store_true", help="print the maps as one JSON list")

    params = sub.add_parser("params", help="list every scenario key with its default, unit and "
                                           "thesis source")
    params.add_argument("--json", action="store_true", help="print the list as one JSON object")
    from .sweep.command import add_arguments as sweep_arguments

    sweep_arguments(sub.add_parser("sweep", help="run a parameter sweep (a grid or list over scenario keys x seeds "
                                                 "x user populations) on a process pool or a Dask cluster, into one "
                                                 "Parquet table"))
    env = sub.add_parser("env", help="run a policy in the Gymnasium environment of a scenario "
                                     "(sharewalk/SharedControl-v0; the extra rl)")
    _env_arguments(env)
    for name, (module, help_text) in PACKAGE_COMMANDS.items():
        _package_command(module).add_arguments(sub.add_parser(name, help=help_text))
    return p


#: Sub-commands whose options and work live in their own package: each module has
#: ``add_arguments(parser)`` (importing nothing heavy, so that ``--help`` stays fast) and
#: ``run_command(args, out_console, err_console) -> exit status``.
PACKAGE_COMMANDS: dict[str, tuple[str, str]] = {
    "drive": ("runtime.command", "run a scenario's strategy at its control period against a WalkerIO (the "
                                 "simulated walker in wall-clock time, or hardware), with a watchdog; prints "
                                 "the period jitter"),
    "export": ("ros.export_command", "write a run folder as a ROS 2 bag of standard messages (MCAP or rosbag2; "
                                     "the extra ros)"),
    "replay": ("ros.replay_command", "run a strategy offline over a recorded walk (a rosbag2 or MCAP with "
                                     "odometry): what it would have commanded, and the metrics"),
    "serve": ("tablet.command", "serve the tablet page on 127.0.0.1: choose a destination on the map and "
                                "watch the walker guide you (ACANTO, thesis §1)"),
}

#: The bag formats of ``--export`` and ``sharewalk export --format``.
EXPORT_FORMATS = ("mcap", "rosbag2")


def _package_command(module: str) -> Any:
    import importlib

    return importlib.import_module(f"{__package__}.{module}")


def _env_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``sharewalk env`` (those of :mod:`sharewalk.envs.command`, declared
    here so that ``--help`` does not import Gymnasium)."""
    p.add_argument("scenario", nargs="?", default=None,
                   help="scenario TOML file (its [controller] is ignored; an [env] table sets the environment); "
                        "default: the demo")
    p.add_argument("--policy", choices=("threshold", "random"), default="threshold", help="the agent (default threshold)")
    p.add_argument("--episodes", type=int, default=8, help="episodes to run (default 8)")
    p.add_argument("--batch", type=int, default=4, help="walkers stepped at once by the vector env (default 4)")
    p.add_argument("--seed", type=int, default=0, help="reset seed (walker i: seed + i)")
    p.add_argument("--check", action="store_true", help="run gymnasium's check_env on the environment first")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def cmd_experiment(args: argparse.Namespace) -> int:
    from .experiments import EXPERIMENTS, run_experiment, write_experiment
    from .experiments.base import build_options, column_unit, markdown_table
    from .io.outputs import json_ready

    if args.list or not args.name:
        table = Table(title="experiments", title_justify="left")
        table.add_column("name", no_wrap=True)
        for col in ("reproduces", "default runs", "options (--set)", "description"):
            table.add_column(col)
        for e in EXPERIMENTS.values():
            table.add_row(e.name, e.reproduces, str(e.default_runs), ", ".join(e.options) or "-", e.title)
        (err_console if args.json else out_console).print(table)
        if args.json:
            from .sim.config import config_values

            sys.stdout.write(json.dumps(json_ready({n: {"reproduces": e.reproduces, "title": e.title,
                                                        "options": {k: config_values(v)
                                                                    for k, v in e.defaults().items()},
                                                        "columns": {c: column_unit(c) for c in e.columns}}
                                                    for n, e in EXPERIMENTS.items()})) + "\n")
        return EXIT_OK
    if args.name not in EXPERIMENTS:
        raise CommandLineError(f"unknown experiment {args.name!r}; expected one of {sorted(EXPERIMENTS)}")
    if args.runs is not None and args.runs < 1:
        raise CommandLineError("--runs: expected an integer >= 1")
    if args.seed < 0:
        raise CommandLineError("--seed: expected an integer >= 0")
    settings = parse_settings(args.settings)
    build_options(EXPERIMENTS[args.name], settings)  # bad settings exit 2 before the run
    update, close = _runs_progress(args.name)
    try:
        result = run_experiment(args.name, runs=args.runs, seed=args.seed, settings=settings, progress=update)
    finally:
        close()
    out = FsPath(args.out) if args.out else FsPath("out") / "experiments" / args.name
    files = _writing(out, lambda: write_experiment(result, out))
    if args.export:
        from .ros.export import export_experiment

        files = [*files, *export_experiment(result, out, args.export)]
    if args.json:
        sys.stdout.write(json.dumps(json_ready({"experiment": result.name, "rows": result.rows, "units": result.units,
                                                **result.summary})) + "\n")
    else:
        sys.stdout.write(markdown_table(result.rows, result.columns, result.units))
        sys.stdout.write("wrote " + ", ".join(str(f) for f in files) + "\n")
    return EXIT_OK


def parse_settings(items: list[str]) -> dict[str, Any]:
    """``--set OPTION.KEY=VALUE`` items as nested tables (``{"user": {"haptic": {...}}}``);
    VALUE is read as a TOML value (``30``, ``true``, ``[1, 2]``), or else as a string."""
    import tomllib

    settings: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        parts = key.strip().split(".")
        if not sep or len(parts) < 2 or not all(p.strip() for p in parts):
            raise CommandLineError(f"--set {item!r}: expected OPTION.KEY=VALUE, e.g. user.haptic.turn_rate_dps=30")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        table = settings
        for part in parts[:-1]:
            sub = table.setdefault(part.strip(), {})
            if not isinstance(sub, dict):
                raise CommandLineError(f"--set {item!r}: {part!r} was set to a value and cannot also be a table")
            table = sub
        table[parts[-1].strip()] = value
    return settings


def _writing(out: FsPath, write: Callable[[], Any]) -> Any:
    """Run ``write``; a folder that cannot be written is an input error (exit 2)."""
    try:
        return write()
    except OSError as exc:
        raise CommandLineError(f"--out {out}: cannot write there ({exc.strerror or exc})") from None


def _numbers(text: str, n: int, option: str) -> list[float]:
    import math

    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise CommandLineError(f"{option}: expected {n} comma-separated numbers, got {text!r}")
    return values


def _open_map(name_or_file: str):
    from .planning import bundled_maps, load_bundled_map, load_map

    if name_or_file in bundled_maps():
        return load_bundled_map(name_or_file)
    if not FsPath(name_or_file).exists():
        raise CommandLineError(f"map {name_or_file!r}: no such file, and not a bundled map {bundled_maps()}")
    return load_map(name_or_file)


def cmd_plan(args: argparse.Namespace) -> int:
    import math

    from .io.outputs import json_ready
    from .planning import MapError, PlanningError, plan_path

    x, y, theta_deg = _numbers(args.start, 3, "--from")
    goal: Any = args.goal
    if "," in goal:
        goal = tuple(_numbers(goal, 2, "--to"))
    try:
        m = _open_map(args.map)
        plan = plan_path(m, start=(x, y, math.radians(theta_deg)), goal=goal)
    except (MapError, PlanningError) as exc:
        raise CommandLineError(str(exc)) from None
    out = FsPath(args.out) if args.out else FsPath("out") / "plan"
    data = json_ready(plan.to_json())
    figures = _wants_figures(args)

    def write() -> None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "plan.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        if figures:  # matplotlib is loaded only to draw
            from .viz.plans import plot_plan
            from .viz.plots import save

            save(plot_plan(m, plan), str(out / "plan.png"))

    _writing(out, write)
    if args.json:
        sys.stdout.write(json.dumps(data) + "\n")
    else:
        table = Table(title=f"plan on {m.name}", title_justify="left")
        table.add_column("quantity")
        table.add_column("value", justify="right")
        for key in ("length_m", "max_curvature_per_m", "min_clearance_m", "planning_time_s"):
            table.add_row(key, f"{data[key]:.4g}")
        table.add_row("waypoints", str(len(data["waypoints"])))
        out_console.print(table)
        written = [out / "plan.json"] + ([out / "plan.png"] if figures else [])
        out_console.print("wrote " + ", ".join(str(f) for f in written), markup=False)
    return EXIT_OK


def cmd_maps(args: argparse.Namespace) -> int:
    from .io.outputs import json_ready
    from .planning import bundled_maps, load_bundled_map

    maps = [load_bundled_map(n) for n in bundled_maps()]
    if args.json:
        sys.stdout.write(json.dumps(json_ready([m.to_json() for m in maps])) + "\n")
        return EXIT_OK
    table = Table(title="bundled maps", title_justify="left")
    for col in ("name", "places", "obstacles", "description"):
        table.add_column(col)
    for m in maps:
        table.add_row(m.name, ", ".join(m.places), str(len(m.obstacles)), getattr(m, "description", ""))
    out_console.print(table)
    return EXIT_OK


def cmd_params(args: argparse.Namespace) -> int:
    """Every scenario key with its default, unit, accepted range, source and description.

    The range is an interval in config units, ``(`` / ``)`` excluding the bound and ``[`` /
    ``]`` including it (``-`` for a key that is not a number). With ``--json`` each key's
    row carries ``"range": {"low", "low_inclusive", "high", "high_inclusive", "text"}``
    (``null`` bounds: unbounded; ``null`` range: not a number), see
    :func:`sharewalk.sim.scenario.describe_keys`.
    """
    from .group.scenario import group_parameter_groups
    from .io.outputs import json_ready
    from .sim.scenario import describe_keys, parameter_groups

    groups = [(section, selector, describe_keys(cls))
              for section, selector, cls in parameter_groups() + group_parameter_groups()]
    if args.json:
        sys.stdout.write(json.dumps(json_ready([{"section": s, "selector": sel, "keys": rows}
                                                for s, sel, rows in groups])) + "\n")
        return EXIT_OK
    for section, selector, rows in groups:
        table = Table(title=escape(f"[{section}] {selector}".strip()), title_justify="left")
        table.add_column("key", no_wrap=True)
        table.add_column("default", no_wrap=True)
        table.add_column("unit", no_wrap=True)
        table.add_column("range", no_wrap=True)
        table.add_column("symbol / source")
        table.add_column("description")
        for r in rows:
            d = r["default"]
            source = " ".join(x for x in (r["symbol"], r["source"]) if x)
            bounds = r["range"]["text"] if r.get("range") else "-"
            table.add_row(r["key"], f"{d:g}" if isinstance(d, float) else escape(str(d)), r["unit"],
                          escape(bounds), escape(source), escape(r["doc"]))
        out_console.print(table)
    return EXIT_OK


def _progress(enabled: bool) -> tuple[Callable[[float], None] | None, Callable[[], None]]:
    """A progress callback that shows a bar on stderr once a run passes one second (rich
    is imported then: a shorter run never loads it)."""
    if not enabled:
        return None, lambda: None
    start = time.monotonic()
    state: dict[str, Any] = {}

    def update(fraction: float) -> None:
        if "bar" not in state:
            if time.monotonic() - start < 1.0:
                return
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            bar = Progress(TextColumn("simulating"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                           TimeRemainingColumn(), console=err_console.console, transient=True)
            bar.start()
            state["bar"], state["task"] = bar, bar.add_task("sim", total=1.0)
        state["bar"].update(state["task"], completed=fraction)

    def close() -> None:
        if "bar" in state:
            state["bar"].stop()

    return update, close


def _runs_progress(name: str) -> tuple[Callable[[float, float], None], Callable[[], None]]:
    """The ``progress(done, total)`` of an experiment: a transient bar on stderr with the
    walker-runs done and expected, the elapsed time and an estimate of the time left."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    bar = Progress(TextColumn(escape(name)), BarColumn(),
                   TextColumn("{task.completed:.0f}/{task.total:.0f} runs"), TimeElapsedColumn(),
                   TimeRemainingColumn(), console=err_console.console, transient=True)
    task = bar.add_task(name, total=0.0)  # the experiment declares its walker-runs as it learns them
    bar.start()

    def update(done: float, total: float) -> None:
        bar.update(task, completed=done, total=total)

    return update, bar.stop


def _run_scenario(scenario: Scenario, *, seed: int | None, batch: int | None,
                  show_progress: bool, keep_log: bool = True) -> Result:
    from .sim.scenario import simulate

    update, close = _progress(show_progress)
    try:
        return simulate(scenario, seed=seed, batch=batch, progress=update, keep_log=keep_log)
    finally:
        close()


def _metrics_table(runs: dict[str, Result]) -> Table:
    from .metrics.core import CORE_METRIC_KEYS

    table = Table(title="metrics")
    table.add_column("metric")
    for name in runs:
        table.add_column(name, justify="right")
    flat = [_flat(r.metrics) for r in runs.values()]  # nested tables as dotted keys (mode_fractions.user)
    keys = list(CORE_METRIC_KEYS) + sorted({k for m in flat for k in m} - set(CORE_METRIC_KEYS))
    for key in keys:
        cells = []
        for m in flat:
            v = m.get(key)
            cells.append("-" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v)))
        table.add_row(key, *cells)
    return table


def _flat(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """The metrics with nested tables flattened to dotted keys, for the printed table."""
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[prefix + key] = value
    return out


def _finish(runs: dict[str, Result], out: FsPath, as_json: bool, figures: bool = True,
            log_format: str = "npz", scenario: Any = None) -> None:
    from .io.outputs import json_ready, write_outputs

    files = _writing(out, lambda: write_outputs(out, runs, figures=figures, log_format=log_format,
                                                scenario=scenario))
    if as_json:
        metrics = next(iter(runs.values())).metrics if len(runs) == 1 else {
            n: r.metrics for n, r in runs.items()}
        sys.stdout.write(json.dumps(json_ready(metrics)) + "\n")
    else:
        out_console.print(_metrics_table(runs))
        out_console.print("wrote " + ", ".join(str(f) for f in files.values()), markup=False)
        for reason in dict.fromkeys(files.skipped.values()):  # each reason once, with its files
            skipped = [name for name, why in files.skipped.items() if why == reason]
            out_console.print(f"skipped {', '.join(skipped)}: {reason}", markup=False)


def cmd_run(args: argparse.Namespace) -> int:
    if args.batch is not None and args.batch < 1:
        raise CommandLineError("--batch: expected an integer >= 1")
    if args.seed is not None and args.seed < 0:
        raise CommandLineError("--seed: expected an integer >= 0")
    if args.log_format == "parquet":  # refused before the run, not after it
        from .io.parquet import INSTALL_HINT, have_pyarrow

        if not have_pyarrow():
            raise CommandLineError(f"--log-format parquet: needs pyarrow, from the optional extra 'data' "
                                   f"({INSTALL_HINT})")
    from .group.scenario import is_group_scenario
    from .sim.scenario import parse_scenario, read_scenario_file

    _check_after_run(args)
    data = read_scenario_file(args.scenario)
    out = FsPath(args.out) if args.out else FsPath("out") / FsPath(args.scenario).stem
    if is_group_scenario(data):  # several walkers guided together (chapter 9)
        return _run_group(data, args, out)
    scenario = parse_scenario(data, source=str(FsPath(args.scenario)))
    result = _run_scenario(scenario, seed=args.seed, batch=args.batch, show_progress=True, keep_log=not args.no_log)
    _finish({scenario.strategy: result}, out, args.json, figures=_wants_figures(args), log_format=args.log_format,
            scenario=scenario)
    return _after_run(args, out, scenario, result)


def _check_after_run(args: argparse.Namespace) -> None:
    """``--export`` and ``--live`` are refused before the run when they cannot work."""
    if (args.export or args.live) and args.no_log:
        raise CommandLineError(f"{'--export' if args.export else '--live'}: needs the per-step log; drop --no-log")
    if args.live and not 0 < args.port < 65536:
        raise CommandLineError("--port: expected an integer in 1..65535")
    if args.live and not (math.isfinite(args.speed) and args.speed > 0):
        raise CommandLineError("--speed: expected a finite number > 0")


def _after_run(args: argparse.Namespace, out: FsPath, scenario: Any, result: Result) -> int:
    """What ``run`` does once its outputs are written: the bag (``--export``) and the live
    Foxglove view (``--live``)."""
    if args.export:
        from .ros.export import export_run

        bag = export_run(out, args.export, result=result, scenario=scenario)
        (err_console if args.json else out_console).print(f"wrote {bag}", markup=False)
    if args.live:
        from .live.command import serve_run

        return serve_run(scenario, result, port=args.port, speed=args.speed, console=err_console)
    return EXIT_OK


def _run_group(data: dict[str, Any], args: argparse.Namespace, out: FsPath) -> int:
    """``sharewalk run`` on a group scenario: the same flags and outputs as a single run.
    The group loop always keeps its log; with ``--no-log`` it is dropped before writing,
    so that ``log.npz`` and the figures are skipped as for a single run without a log."""
    import dataclasses

    from .group.scenario import parse_group_scenario, simulate_group_scenario

    scenario = parse_group_scenario(data, source=str(FsPath(args.scenario)))
    update, close = _progress(True)
    try:
        result = simulate_group_scenario(scenario, batch=args.batch, seed=args.seed, progress=update)
    finally:
        close()
    if args.no_log:
        result = dataclasses.replace(result, log={})
    _finish({scenario.strategy: result}, out, args.json, figures=_wants_figures(args), log_format=args.log_format,
            scenario=scenario)
    return _after_run(args, out, scenario, result)


def demo_scenario() -> dict[str, Any]:
    """The bundled demo scenario (combined guidance in the lab arena, chapter 5)."""
    import tomllib

    text = resources.files("sharewalk").joinpath("data/scenarios/demo.toml").read_text("utf-8")
    return tomllib.loads(text)


def cmd_demo(args: argparse.Namespace) -> int:
    if args.seed is not None and args.seed < 0:
        raise CommandLineError("--seed: expected an integer >= 0")
    base = demo_scenario()
    runs: dict[str, Result] = {}
    for strategy in ("none", base["controller"]["strategy"]):
        data = json.loads(json.dumps(base))
        if strategy == "none":
            data["controller"] = {"strategy": "none"}
        from .sim.scenario import parse_scenario

        scenario = parse_scenario(data, source="demo.toml")
        runs[strategy] = _run_scenario(scenario, seed=args.seed, batch=None, show_progress=True)
    _finish(runs, FsPath(args.out), args.json)
    return EXIT_OK


def cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep.command import run_command

    return run_command(args, out_console.console, err_console.console)


def cmd_env(args: argparse.Namespace) -> int:
    try:
        from .envs.command import run
    except ImportError as exc:
        raise CommandLineError(str(exc)) from None
    from .io.outputs import json_ready

    try:
        report = run(args)
    except ValueError as exc:
        if isinstance(exc, InputError):
            raise
        raise CommandLineError(str(exc)) from None
    if args.json:
        sys.stdout.write(json.dumps(json_ready(report)) + "\n")
        return EXIT_OK
    table = Table(title=f"{report['policy']} policy on {report['scenario']} ({report['vehicle']}, "
                        f"{report['action_kind']} actions)", title_justify="left")
    keys = ["return", "duration_s", "mean_abs_lateral_error_m", "robot_authority_fraction", "interventions",
            "collisions", "completed"]
    table.add_column("walker", justify="right")
    for k in keys:
        table.add_column(k, justify="right")
    for r in [*report["episodes"], {"walker": "mean", **report["mean"]}]:
        table.add_row(str(r["walker"]), *(f"{r[k]:.4g}" if isinstance(r[k], float) else str(r[k]) for k in keys))
    out_console.print(table)
    for warning in report.get("check_env_warnings") or ():
        out_console.print(f"check_env: {warning}", markup=False)
    if "check_env_warnings" in report:
        out_console.print("check_env: passed", markup=False)
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_OK
    try:
        from . import kernels

        try:  # the environment is input too: a bad backend name is refused before any work
            kernels.backend()
        except ValueError as exc:
            raise CommandLineError(str(exc)) from None
        commands = {"run": cmd_run, "demo": cmd_demo, "params": cmd_params, "experiment": cmd_experiment,
                    "plan": cmd_plan, "maps": cmd_maps, "sweep": cmd_sweep, "env": cmd_env}
        if args.command in PACKAGE_COMMANDS:
            return _package_command(PACKAGE_COMMANDS[args.command][0]).run_command(
                args, out_console.console, err_console.console)
        return commands[args.command](args)
    except InputError as exc:  # a scenario (ScenarioError) or a map file (MapError)
        from .sim.scenario import ScenarioError

        kind = "invalid scenario" if isinstance(exc, ScenarioError) else "invalid input"
        err_console.print(f"error: {kind}\n{exc}", markup=False, soft_wrap=True)
        return EXIT_INPUT
    except CommandLineError as exc:
        err_console.print(f"error: {exc}", markup=False, soft_wrap=True)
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
