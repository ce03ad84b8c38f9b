"""Named experiments: batches of simulations that reproduce a table or figure of the thesis.

An experiment is a function ``run(runs, seed) -> ExperimentResult`` registered under a
name. Its result holds a table (rows of plain values), a JSON summary (with the thesis's
reference values where there are some) and figure builders; :func:`write_experiment`
writes ``table.csv``, ``table.md``, ``summary.json`` and the figures as PNG.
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


@dataclass
class ExperimentResult:
    """Outcome of an experiment: ``rows`` (the table), ``columns`` (their order),
    ``summary`` (JSON-ready), ``figures`` (name -> callable building a Figure)."""

    name: str
    title: str
    rows: list[dict[str, Any]]
    columns: list[str]
    summary: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, Callable[[], Figure]] = field(default_factory=dict)


@dataclass(frozen=True)
class Experiment:
    name: str
    title: str
    reproduces: str
    run: Callable[..., ExperimentResult]
    default_runs: int


EXPERIMENTS: dict[str, Experiment] = {}


def register(name: str, title: str, reproduces: str, default_runs: int):
    """Decorator registering ``run(runs, seed)`` as the experiment ``name``."""
    def wrap(fn: Callable[..., ExperimentResult]) -> Callable[..., ExperimentResult]:
        EXPERIMENTS[name] = Experiment(name, title, reproduces, fn, default_runs)
        return fn
    return wrap


def run_experiment(name: str, runs: int | None = None, seed: int = 0) -> ExperimentResult:
    """Run a registered experiment (``runs`` simulated users or seeds per configuration)."""
    exp = EXPERIMENTS[name]
    start = time.perf_counter()
    result = exp.run(runs=exp.default_runs if runs is None else runs, seed=seed)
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
    """Write table.csv, table.md, summary.json and one PNG per figure."""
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
    return files
