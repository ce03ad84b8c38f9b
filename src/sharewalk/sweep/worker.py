"""The function a sweep worker runs: one run from plain data to a plain row.

:func:`run_one` is module-level so that a process pool or a Dask worker imports it by
name. Its task and its answer are plain data (dicts of numbers, strings, lists): the
scenario objects (paths, maps, strategies) are built inside the worker, never sent
between processes.
"""

from __future__ import annotations

import time
from typing import Any


def flat_metrics(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """The metrics as plain values, nested tables flattened to dotted keys
    (``mode_fractions.user``); non-finite floats become None (see
    :func:`sharewalk.io.outputs.json_ready`)."""
    from ..io.outputs import json_ready

    out: dict[str, Any] = {}
    for key, value in metrics.items():
        if isinstance(value, dict):
            out.update(flat_metrics(value, f"{prefix}{key}."))
        else:
            out[prefix + str(key)] = json_ready(value)
    return out


def simulate_task(task: dict[str, Any]) -> dict[str, Any]:
    """Parse the task's scenario and simulate it with its seed: the run's metrics.

    Raises whatever the parse or the simulation raises."""
    if task["group"]:
        from ..group.scenario import parse_group_scenario, simulate_group_scenario

        scenario = parse_group_scenario(task["scenario"], source=task["source"])
        return simulate_group_scenario(scenario, seed=task["seed"]).metrics
    from ..sim.scenario import parse_scenario, simulate

    single = parse_scenario(task["scenario"], source=task["source"])
    return simulate(single, seed=task["seed"], keep_log=False).metrics


def run_one(task: dict[str, Any]) -> dict[str, Any]:
    """Run one task of :meth:`SweepSpec.tasks <sharewalk.sweep.spec.SweepSpec.tasks>`.

    Parameters
    ----------
    task : dict
        ``run_id``, ``scenario`` (the merged scenario tables), ``source`` (the scenario
        file, for its relative paths), ``seed`` and ``group`` (a group scenario).

    Returns
    -------
    dict
        ``run_id``, ``status`` (``"ok"`` or ``"failed"``), ``error`` (None or
        ``"Type: message"``), ``wall_time_s`` and ``metrics`` (flat: see
        :func:`flat_metrics`; empty for a failed run). An exception of the run is caught
        and becomes a failed row: the sweep goes on.
    """
    start = time.perf_counter()
    try:
        metrics = flat_metrics(simulate_task(task))
        status, error = "ok", None
    except Exception as exc:  # a failed run is a row of the table, not the end of the sweep
        metrics, status, error = {}, "failed", f"{type(exc).__name__}: {exc}"
    return {"run_id": task["run_id"], "status": status, "error": error,
            "wall_time_s": time.perf_counter() - start, "metrics": metrics}
