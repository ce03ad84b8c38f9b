"""Named experiments: batches of simulations that reproduce a table or figure of the thesis.

An experiment is a function ``run(runs, seed) -> ExperimentResult`` registered under a
name. Its result holds a table (rows of plain values), a JSON summary (with the thesis's
reference values where there are some) and figure builders; :func:`write_experiment`
writes ``table.csv``, ``table.md``, ``summary.json`` and the figures as PNG.

An experiment may expose **options**: named parameter dataclasses (for example its
simulated user), each with the default instance the experiment uses. They are changed
with ``settings``, the scenario file's keys (``turn_rate_dps``, nested tables as dicts),
checked like a scenario file's (:func:`build_options`); on the command line,
``sharewalk experiment NAME --set user.haptic.turn_rate_dps=30``. The experiment receives
them as keyword arguments of ``run`` and reports what it used in its summary
(``options``).
"""

from __future__ import annotations

import csv
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

from matplotlib.figure import Figure

from ..errors import InputError


@dataclass
class ExperimentResult:
    """Outcome of an experiment: ``rows`` (the table), ``columns`` (their order),
    ``summary`` (JSON-ready), ``figures`` (name -> callable building a Figure),
    ``animations`` (name -> callable writing an animation to the path it is given, without
    suffix, and returning the file it wrote: MP4 or GIF) and ``runs`` (the simulation
    results behind the table, by name, for whoever draws or checks more)."""

    name: str
    title: str
    rows: list[dict[str, Any]]
    columns: list[str]
    summary: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, Callable[[], Figure]] = field(default_factory=dict)
    animations: dict[str, Callable[[FsPath], FsPath]] = field(default_factory=dict)
    runs: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Experiment:
    name: str
    title: str
    reproduces: str
    run: Callable[..., ExperimentResult]
    default_runs: int
    #: option name -> factory of the default parameter dataclass instance (module docstring)
    options: dict[str, Callable[[], Any]] = field(default_factory=dict)

    def defaults(self) -> dict[str, Any]:
        """The default instance of every option."""
        return {name: make() for name, make in self.options.items()}


EXPERIMENTS: dict[str, Experiment] = {}


def register(name: str, title: str, reproduces: str, default_runs: int,
             options: dict[str, Callable[[], Any]] | None = None):
    """Decorator registering ``run(runs, seed, **options)`` as the experiment ``name``."""
    def wrap(fn: Callable[..., ExperimentResult]) -> Callable[..., ExperimentResult]:
        EXPERIMENTS[name] = Experiment(name, title, reproduces, fn, default_runs, dict(options or {}))
        return fn
    return wrap


#: Where the problems of experiment settings are said to come from.
SETTINGS_SOURCE = "--set"


def build_options(exp: Experiment, settings: dict[str, Any] | None) -> dict[str, Any]:
    """The options of ``exp`` with ``settings`` (option name -> config keys) applied to
    their defaults; every problem at once, as an :class:`~sharewalk.errors.InputError`
    whose keys are the dotted ``--set`` keys."""
    from ..sim.config import build_params, config_values, merged

    options = exp.defaults()
    problems: list[tuple[str, str]] = []
    for name, changes in (settings or {}).items():
        if name not in options:
            accepted = sorted(options) if options else "none (this experiment has no options)"
            problems.append((name, f"unknown option of experiment {exp.name!r}; expected one of {accepted}"))
        elif not isinstance(changes, dict):
            problems.append((name, "expected a table of keys (e.g. --set user.sigma_radps=0.2)"))
        else:
            default = options[name]
            built = build_params(type(default), merged(config_values(default), changes), (name,), problems)
            if built is not None:
                options[name] = built
    if problems:
        raise InputError(problems, SETTINGS_SOURCE)
    return options


def run_experiment(name: str, runs: int | None = None, seed: int = 0,
                   settings: dict[str, Any] | None = None) -> ExperimentResult:
    """Run a registered experiment (``runs`` simulated users or seeds per configuration),
    its options changed by ``settings`` (:func:`build_options`)."""
    exp = EXPERIMENTS[name]
    options = build_options(exp, settings)
    start = time.perf_counter()
    result = exp.run(runs=exp.default_runs if runs is None else runs, seed=seed, **options)
    if options:
        from ..sim.config import config_values

        result.summary.setdefault("options", {k: config_values(v) for k, v in options.items()})
    result.summary.setdefault("wall_time_s", time.perf_counter() - start)
    result.summary.setdefault("runs", exp.default_runs if runs is None else runs)
    result.summary.setdefault("seed", seed)
    return result


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def markdown_table(rows: list[dict[str, Any]], columns: list[str]) -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_fmt(r.get(c, "")) for c in columns) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def write_experiment(result: ExperimentResult, out_dir: str | FsPath) -> list[FsPath]:
    """Write table.csv, table.md, summary.json, one PNG per figure and each animation."""
    from ..io.outputs import json_ready
    from ..viz.plots import save

    out = FsPath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "table.csv", out / "table.md", out / "summary.json"]
    with open(files[0], "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=result.columns, extrasaction="ignore")
        w.writeheader()
        w.writerows(result.rows)
    files[1].write_text(f"# {result.title}\n\n" + markdown_table(result.rows, result.columns), encoding="utf-8")
    summary = {"experiment": result.name, "title": result.title, "rows": result.rows, **result.summary}
    files[2].write_text(json.dumps(json_ready(summary), indent=2) + "\n", encoding="utf-8")
    for name, build in result.figures.items():
        path = out / f"{name}.png"
        save(build(), str(path))
        files.append(path)
    for name, write in result.animations.items():
        files.append(write(out / name))
    return files
