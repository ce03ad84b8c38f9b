"""Writing run outputs: ``metrics.json``, ``log.npz``, ``trajectory.png``, ``errors.png``
(and ``wheels.png`` for walkers with motorized rear wheels, ``steering.png`` and
``currents.png`` for the motorized front steering, ``group.png`` and ``group_modes.png``
for a group of walkers, chapter 9).

``log.npz`` is columnar and loads in one call: ``np.load("log.npz")`` gives a mapping of
``(T, B)`` arrays (for several runs, keys are prefixed ``<run>/``). With
``log_format="parquet"`` (``sharewalk run --log-format parquet``; pyarrow, the extra
``data``) the log of a single run is ``log.parquet`` instead, one row per logged step and
walker (:mod:`sharewalk.io.parquet`). :func:`load_log` reads either back into the
``(T, B)`` arrays.

A run that kept no log (``keep_log=False``, ``sharewalk run --no-log``) has only its
metrics: ``log.npz`` and every figure (they all draw the per-step log) are skipped, and
the returned :class:`OutputFiles` says so in ``skipped``. With ``figures=False``
(``sharewalk run --json`` without ``--out`` nor ``--figures``) the figures are skipped
too, and matplotlib is never imported.

Importing this module loads numpy only: the simulator (for :class:`Result`, a type here)
and the figures (matplotlib) are imported when used, so that :func:`json_ready` costs
nothing to the commands that only print JSON.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.result import Result


def json_ready(value: Any) -> Any:
    """Plain JSON types; non-finite floats become ``None`` (JSON has no NaN)."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    return value


class OutputFiles(dict[str, FsPath]):
    """The files :func:`write_outputs` wrote, by name (``"metrics"``, ``"log"``,
    ``"trajectory"``...), and in ``skipped`` those it did not write, by name, with the
    reason (``{"log": "...", "trajectory": "..."}`` for a run without a log)."""

    def __init__(self, files: Mapping[str, FsPath] | None = None, skipped: Mapping[str, str] | None = None) -> None:
        super().__init__(files or {})
        self.skipped: dict[str, str] = dict(skipped or {})


#: Why :func:`write_outputs` skips the log and the figures of a run without a log.
NO_LOG = "the run kept no per-step log (keep_log=False, sharewalk run --no-log)"
#: Why :func:`write_outputs` skips the figures when called with ``figures=False``.
NO_FIGURES = "figures not requested (figures=False: sharewalk run --json without --out or --figures)"


#: The formats of the log :func:`write_outputs` writes: ``log.npz`` or ``log.parquet``.
LOG_FORMATS = ("npz", "parquet")


def write_outputs(out_dir: str | FsPath, runs: Mapping[str, Result], *, figures: bool = True,
                  log_format: str = "npz", scenario: Any = None) -> OutputFiles:
    """Write the output files for one run (``runs`` of length 1) or several runs shown
    side by side (metrics keyed by run name): ``metrics.json``, ``log.npz`` and the
    figures. When a run kept no log, only ``metrics.json``: the log and the figures, which
    all draw the log, are listed in the result's ``skipped``. With ``figures=False``,
    ``metrics.json`` and ``log.npz`` only: the figures are listed in ``skipped``
    (:data:`NO_FIGURES`) and matplotlib is not imported.

    ``log_format="parquet"`` writes ``log.parquet`` instead of ``log.npz`` (one run only;
    pyarrow, else an ``ImportError`` naming the extra ``data``).

    One run also gets ``run.json`` (:mod:`sharewalk.io.run_description`: its planned
    path, the map of ``scenario`` when given, what produced it), which ``sharewalk
    export RUN_DIR`` needs to write the run as a ROS 2 bag."""
    if log_format not in LOG_FORMATS:
        raise ValueError(f"log_format: expected one of {list(LOG_FORMATS)}, got {log_format!r}")
    if log_format == "parquet" and len(runs) != 1:
        raise ValueError(f"log_format='parquet' writes the log of one run, got {len(runs)} runs")
    out = FsPath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = list(runs)
    results = [runs[n] for n in names]
    single = len(results) == 1
    metrics = results[0].metrics if single else {n: runs[n].metrics for n in names}
    wheels = all("wheels" in r.info.get("plots", ()) for r in results)  # motorized rear wheels (Fig 6.8)
    steering = single and "steering" in results[0].info.get("plots", ())  # steering motors (Figs 7.14, 7.21)
    group = single and "group" in results[0].info.get("plots", ())  # a group of walkers (chapter 9)
    names_of_figures = ("trajectory", "errors") + (("wheels",) if wheels else ()) + (
        ("steering", "currents") if steering else ()) + (("group", "group_modes") if group else ())
    files = OutputFiles({"metrics": out / "metrics.json"})
    files["metrics"].write_text(json.dumps(json_ready(metrics), indent=2) + "\n", encoding="utf-8")
    if single:
        from .run_description import describe_result, write_description

        files["run"] = write_description(out, json_ready(describe_result(results[0], scenario)))
    if not all(r.has_log for r in results):
        files.skipped.update(dict.fromkeys(("log", *names_of_figures), NO_LOG))
        return files
    if log_format == "parquet":
        from .parquet import write_log

        files["log"] = write_log(out / "log.parquet", results[0].log)
    else:
        files["log"] = out / "log.npz"
        arrays: dict[str, np.ndarray] = {}
        for n, r in runs.items():
            prefix = "" if single else f"{n}/"
            for k, v in r.log.items():
                arrays[prefix + k] = v
        np.savez_compressed(files["log"], **arrays)
    if not figures:
        files.skipped.update(dict.fromkeys(names_of_figures, NO_FIGURES))
        return files
    from ..viz.plots import plot_errors, plot_trajectory, plot_wheel_speeds, save

    files.update({f: out / f"{f}.png" for f in names_of_figures})
    save(plot_trajectory(results, names), str(files["trajectory"]))
    save(plot_errors(results, names), str(files["errors"]))
    if wheels:
        save(plot_wheel_speeds(results, names), str(files["wheels"]))
    if steering:
        from ..viz.steering import plot_currents, plot_steering

        w = results[0].walker(0)
        save(plot_steering({names[0]: w}), str(files["steering"]))
        save(plot_currents({names[0]: w}), str(files["currents"]))
    if group:
        from ..viz.group import plot_group, plot_group_modes

        save(plot_group(results[0]), str(files["group"]))
        save(plot_group_modes(results[0]), str(files["group_modes"]))
    return files


def load_log(path: str | FsPath) -> dict[str, np.ndarray]:
    """Load a ``log.npz`` or a ``log.parquet`` (by its suffix) into a dict of ``(T, B)``
    arrays, as ``result.log``."""
    if FsPath(path).suffix == ".parquet":
        from .parquet import read_log

        return read_log(path)
    with np.load(path) as data:
        return {k: data[k] for k in data.files}
