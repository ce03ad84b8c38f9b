"""``sharewalk sweep SWEEP.toml``: the command-line wiring of :mod:`sharewalk.sweep`.

:func:`add_arguments` fills the ``sweep`` sub-parser (it imports nothing heavy:
``sharewalk --help`` stays fast); :func:`run_command` runs the command and returns the
exit status: 0 done (failed runs are rows of the table, not an error), 2 invalid input
(an invalid sweep file raises :class:`~sharewalk.errors.InputError`, which the CLI
prints; a bad option, an output folder holding another sweep, a missing ``distributed``
or an unreachable scheduler are printed here), 1 interrupted or a dead pool process
(the rows that arrived are saved: run again with ``--resume``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path as FsPath
from typing import Any

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``sharewalk sweep``."""
    parser.add_argument("sweep", help="sweep TOML file (a grid or list of cells over a scenario's keys, seeds, "
                                      "user populations)")
    parser.add_argument("--out", default=None, help="output folder (default: out/sweeps/<sweep file name>)")
    parser.add_argument("--engine", choices=("process", "serial", "dask"), default="process",
                        help="process: a local process pool (default); serial: in this process; dask: a Dask "
                             "cluster (--scheduler, or a local one)")
    parser.add_argument("--workers", type=int, default=None,
                        help="processes of the pool or of the local Dask cluster (default: the CPU count)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="a Dask scheduler's address, e.g. tcp://10.0.0.5:8786 (with --engine dask)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the sweep in --out: run only the runs missing from its table")
    parser.add_argument("--no-plots", dest="no_plots", action="store_true", help="draw no summary figures")
    parser.add_argument("--json", action="store_true", help="print the outcome as one JSON object on stdout")


def _bar(err_console: Any) -> tuple[Any, Any]:
    """A rich progress bar on stderr (done/total runs, failures, elapsed, ETA) and its
    callback."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("runs"),
                   TextColumn("{task.fields[failed]} failed"), TimeElapsedColumn(), TextColumn("eta"),
                   TimeRemainingColumn(), console=err_console, transient=True)
    task = bar.add_task("sweep", total=None, failed=0)

    def update(done: int, total: int, failed: int) -> None:
        bar.update(task, completed=done, total=total, failed=failed)

    return bar, update


def _print_summary(result: Any, summary: dict[str, Any], out_console: Any) -> None:
    from rich.markup import escape
    from rich.table import Table

    table = Table(title=f"sweep {escape(FsPath(summary['sweep']).name)}", title_justify="left")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for name, value in (("runs", result.total), ("ok", result.ok), ("failed", result.failed),
                        ("ran now", result.ran), ("already done", result.skipped), ("engine", result.engine),
                        ("wall time [s]", f"{result.wall_time_s:.1f}")):
        table.add_row(name, str(value))
    out_console.print(table)
    for failure in summary["failures"][:5]:
        out_console.print(f"failed {failure['run_id']}: {failure['error']}", markup=False)
    if result.failed > 5:
        out_console.print(f"... {result.failed - 5} more failures in {result.summary}", markup=False)
    files = [result.table, result.summary] + ([result.plots[0].parent] if result.plots else [])
    figures = f" ({len(result.plots)} figure{'s' if len(result.plots) > 1 else ''})" if result.plots else ""
    out_console.print("wrote " + ", ".join(str(f) for f in files) + figures, markup=False)


def run_command(args: argparse.Namespace, out_console: Any, err_console: Any) -> int:
    """Run ``sharewalk sweep`` with parsed ``args``; the consoles are rich ``Console``
    objects (stdout, stderr). Returns the exit status."""
    from ..errors import InputError
    from .engine import SweepAborted, default_out, import_distributed, run_sweep
    from .spec import load_sweep

    def refuse(message: str) -> int:
        err_console.print(f"error: {message}", markup=False, soft_wrap=True)  # (a long path is not broken)
        return EXIT_INPUT

    if args.workers is not None and args.workers < 1:
        return refuse("--workers: expected an integer >= 1")
    if args.scheduler is not None and args.engine != "dask":
        return refuse("--scheduler: only with --engine dask")
    if args.engine == "dask":
        try:
            import_distributed()
        except ModuleNotFoundError as exc:
            return refuse(str(exc))
    spec = load_sweep(args.sweep)  # an invalid sweep: InputError, printed by the CLI (exit 2)
    out = FsPath(args.out) if args.out else default_out(spec)
    bar, update = _bar(err_console)
    start = time.monotonic()
    bar.start()
    try:
        result = run_sweep(spec, out, engine=args.engine, workers=args.workers, scheduler=args.scheduler,
                           resume=args.resume, progress=update, plots=not args.no_plots)
    except InputError as exc:
        if exc.source == str(out):  # the output folder, not the sweep file
            return refuse(str(exc))
        raise
    except (OSError, TimeoutError) as exc:
        if args.scheduler is not None:
            return refuse(f"--scheduler {args.scheduler}: cannot run there ({type(exc).__name__}: {exc})")
        return refuse(f"--out {out}: cannot write there ({exc})")
    except KeyboardInterrupt:
        err_console.print(f"interrupted after {time.monotonic() - start:.0f} s; the rows that arrived are in "
                          f"{out}: continue with sharewalk sweep {args.sweep} --out {out} --resume", markup=False)
        return EXIT_INTERNAL
    except SweepAborted as exc:
        err_console.print(f"error: {exc}", markup=False)
        return EXIT_INTERNAL
    finally:
        bar.stop()
    summary = json.loads(result.summary.read_text(encoding="utf-8"))
    if args.json:
        sys.stdout.write(json.dumps({**result.to_json(), "failures": summary["failures"]}) + "\n")
    else:
        _print_summary(result, summary, out_console)
    return EXIT_OK
