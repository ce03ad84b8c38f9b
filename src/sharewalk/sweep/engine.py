"""Running a sweep: serially, on a local process pool, or on a Dask cluster.

:func:`run_sweep` expands the sweep into runs, skips those already in the parts of a
resumed sweep, hands the others to an engine as plain-data tasks
(:meth:`SweepSpec.tasks <sharewalk.sweep.spec.SweepSpec.tasks>`), writes each answer as a
row as it arrives (:class:`~sharewalk.sweep.table.PartWriter`: every run_id once, even when
Dask runs a task twice after losing a worker), and at the end consolidates the table,
writes ``summary.json`` and draws the plots.

Engines
-------
``process`` (default)
    :class:`concurrent.futures.ProcessPoolExecutor` with the ``spawn`` start method (the
    compiled kernels and threads do not survive ``fork`` well); each worker imports
    sharewalk and loads the compiled kernels once (about 1-2 s). A worker that dies
    (killed, out of memory) breaks the pool: the rows that arrived are saved and
    :class:`SweepAborted` says to resume.
``serial``
    In this process, one run after another (debugging; the benchmark's baseline).
``dask``
    A Dask distributed cluster: ``scheduler`` is its address (the workers need sharewalk
    installed, and the scenario's relative files at the same paths), or without it a
    ``LocalCluster`` of ``workers`` single-threaded processes on 127.0.0.1 (no
    dashboard). The client connects before anything is written (an unreachable scheduler
    leaves no output folder). Dask reruns the tasks of a worker that dies; a task whose
    workers died too often (``KilledWorker``) is a failed row.

An interruption (Ctrl-C, or an exception of the ``progress`` callback) writes the rows
that arrived, cancels the rest and propagates; ``resume=True`` then runs only the missing
run_ids.
"""

from __future__ import annotations

import copy
import json
import os
import time
import uuid
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

from ..errors import InputError
from . import worker
from .spec import Run, SweepSpec, finite, is_number_type
from .table import PARTS, PartWriter, compose_row, consolidate, done_run_ids, part_files

ENGINES = ("process", "serial", "dask")
#: The message of a missing Dask.
DASK_MISSING = 'the dask engine needs the distributed package: pip install "sharewalk[dask]"'
MANIFEST = "sweep.json"
SUMMARY = "summary.json"
#: The failures listed in ``summary.json`` (all are in the table).
MAX_LISTED_FAILURES = 100

Progress = Callable[[int, int, int], None]
Answer = Callable[[dict[str, Any]], None]


class SweepAborted(RuntimeError):
    """The sweep stopped before its end (a process of the pool died): the rows that
    arrived are saved; resume it."""


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    out : pathlib.Path
        The output folder.
    table : pathlib.Path
        ``sweep.parquet``: every row.
    summary : pathlib.Path
        ``summary.json``.
    plots : list of pathlib.Path
        The summary figures.
    total, ran, skipped : int
        Runs in the sweep, run by this call, found done in the parts (resume).
    ok, failed : int
        Rows of the table by status (the whole sweep).
    engine : str
    wall_time_s : float
        This call's wall time.
    """

    out: FsPath
    table: FsPath
    summary: FsPath
    plots: list[FsPath] = field(default_factory=list)
    total: int = 0
    ran: int = 0
    skipped: int = 0
    ok: int = 0
    failed: int = 0
    engine: str = "process"
    wall_time_s: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """Plain data (paths as strings)."""
        return {"out": str(self.out), "table": str(self.table), "summary": str(self.summary),
                "plots": [str(p) for p in self.plots], "runs": self.total, "ran": self.ran,
                "skipped": self.skipped, "ok": self.ok, "failed": self.failed, "engine": self.engine,
                "wall_time_s": self.wall_time_s}


def default_out(spec: SweepSpec) -> FsPath:
    """``out/sweeps/<sweep file stem>``."""
    return FsPath("out") / "sweeps" / spec.stem


def default_workers() -> int:
    """The CPU count (the default number of workers)."""
    return os.cpu_count() or 1


def import_distributed() -> Any:
    """The ``distributed`` module (:class:`ModuleNotFoundError` naming the extra to install)."""
    try:
        import distributed
    except ImportError:
        raise ModuleNotFoundError(DASK_MISSING, name="distributed") from None
    return distributed


# ---------------------------------------------------------------- engines
def run_serial(tasks: list[dict[str, Any]], answer: Answer) -> None:
    """Every task in this process, in order (each a copy, as a pool's worker gets one)."""
    for task in tasks:
        answer(worker.run_one(copy.deepcopy(task)))


def _failed(task: dict[str, Any], exc: BaseException) -> dict[str, Any]:
    return {"run_id": task["run_id"], "status": "failed", "error": f"{type(exc).__name__}: {exc}",
            "wall_time_s": 0.0, "metrics": {}}


def run_process_pool(tasks: list[dict[str, Any]], answer: Answer, workers: int) -> None:
    """The tasks on a spawn process pool of ``workers`` processes, answered as they finish."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    if not tasks:
        return
    pool = ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=multiprocessing.get_context("spawn"))
    try:
        pending = {pool.submit(worker.run_one, t): t for t in tasks}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                task = pending.pop(fut)
                try:
                    result = fut.result()
                except BrokenProcessPool as exc:
                    raise SweepAborted(f"a worker process died ({exc}); the rows that arrived are saved: "
                                       "run the sweep again with --resume") from None
                except Exception as exc:  # the task could not be sent or its answer received
                    result = _failed(task, exc)
                answer(result)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def open_dask(scheduler: str | None, workers: int) -> tuple[Any, Any]:
    """A Dask client: connected to ``scheduler``, or to a new LocalCluster of ``workers``
    single-threaded processes on 127.0.0.1 (no dashboard). Returns ``(client, cluster)``
    (``cluster`` None for a scheduler's); an unreachable scheduler raises OSError."""
    distributed = import_distributed()
    if scheduler is not None:
        return distributed.Client(scheduler, timeout="10s"), None
    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None)
    try:
        return distributed.Client(cluster), cluster
    except BaseException:
        cluster.close()
        raise


def run_dask(tasks: list[dict[str, Any]], answer: Answer, client: Any) -> None:
    """The tasks on the cluster of a Dask ``client``, answered as they finish."""
    distributed = import_distributed()
    futures: list[Any] = []
    try:
        token = uuid.uuid4().hex[:12]
        futures = [client.submit(worker.run_one, t, key=f"sweep-{token}-{t['run_id']}", pure=False) for t in tasks]
        by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        for fut in distributed.as_completed(futures):
            try:
                result = fut.result()
            except Exception as exc:  # KilledWorker (its workers died too often), or a lost connection
                result = _failed(by_key[fut.key], exc)
            answer(result)
    finally:
        if futures:
            client.cancel(futures)


# ---------------------------------------------------------------- the sweep
def _check_out(out: FsPath, spec: SweepSpec, fingerprint: str, resume: bool) -> None:
    parts = part_files(out / PARTS)
    if parts and not resume:
        raise InputError([("", f"holds a sweep already ({len(parts)} part files in {out / PARTS}): continue it with "
                               "--resume (resume=True) or choose another --out")], str(out))
    manifest = out / MANIFEST
    if resume and manifest.is_file():
        try:
            old = json.loads(manifest.read_text(encoding="utf-8")).get("fingerprint")
        except (OSError, ValueError):
            old = None
        if old is not None and old != fingerprint:
            raise InputError([("", f"its sweep was not this one ({spec.source}: the runs differ, the sweep or its "
                                   "scenario changed): choose another --out")], str(out))


def _run(spec: SweepSpec, out: FsPath, engine: str, workers: int, client: Any, todo: list[Run], done: set[str],
         fingerprint: str, total: int, progress: Progress | None) -> dict[str, int]:
    """Run ``todo`` on an engine, writing the rows as they arrive; the counts of rows
    written and failed."""
    out.mkdir(parents=True, exist_ok=True)
    (out / MANIFEST).write_text(json.dumps({"sweep": spec.source, "scenario": str(spec.scenario_path),
                                            "runs": total, "fingerprint": fingerprint}, indent=2) + "\n",
                                encoding="utf-8")
    params = {r.run_id: spec.row_params(r) for r in todo}
    writer = PartWriter(out, spec, done)
    counts = {"done": 0, "failed": 0}

    def answer(result: dict[str, Any]) -> None:
        if not writer.add(compose_row(params[result["run_id"]], result)):
            return  # a run_id answered twice (a task Dask reran): written once
        counts["done"] += 1
        counts["failed"] += result["status"] != "ok"
        if progress is not None:
            progress(counts["done"], len(todo), counts["failed"])

    tasks = spec.tasks(todo)
    try:
        if engine == "serial":
            run_serial(tasks, answer)
        elif engine == "process":
            run_process_pool(tasks, answer, workers)
        elif tasks:
            run_dask(tasks, answer, client)
    finally:
        writer.flush()
    return counts


def run_sweep(spec: SweepSpec, out: str | FsPath | None = None, *, engine: str = "process", workers: int | None = None,
              scheduler: str | None = None, resume: bool = False, progress: Progress | None = None,
              plots: bool = True) -> SweepResult:
    """Run a sweep and write its table, summary and plots.

    Parameters
    ----------
    spec : SweepSpec
        From :func:`~sharewalk.sweep.spec.load_sweep`.
    out : str or pathlib.Path, optional
        The output folder (default ``out/sweeps/<sweep file stem>``).
    engine : {"process", "serial", "dask"}
    workers : int, optional
        Processes of the pool or of the LocalCluster (default: the CPUs).
    scheduler : str, optional
        A Dask scheduler's address (``engine="dask"`` only).
    resume : bool
        Continue the sweep in ``out``: skip the run_ids already in its parts. Without it,
        an ``out`` holding parts is refused.
    progress : callable, optional
        ``progress(done, total, failed)`` after each row: rows written by this call, runs
        to do in this call, failed rows among them. An exception it raises (such as
        KeyboardInterrupt) stops the sweep after saving the rows that arrived.
    plots : bool
        Draw the summary figures (matplotlib).

    Returns
    -------
    SweepResult

    Raises
    ------
    InputError
        ``out`` holds another sweep, or holds one and ``resume`` is false.
    ModuleNotFoundError
        ``engine="dask"`` without the distributed package.
    SweepAborted
        A process of the pool died.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine: expected one of {list(ENGINES)}, got {engine!r}")
    if scheduler is not None and engine != "dask":
        raise ValueError("scheduler: only with engine='dask'")
    n_workers = default_workers() if workers is None else int(workers)
    if n_workers < 1:
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    if engine == "dask":
        import_distributed()
    start = time.perf_counter()
    out = default_out(spec) if out is None else FsPath(out)
    fingerprint = spec.fingerprint()
    _check_out(out, spec, fingerprint, resume)
    runs = spec.runs()
    done = done_run_ids(out) if resume else set()
    todo: list[Run] = [r for r in runs if r.run_id not in done]
    client = cluster = None
    if engine == "dask" and todo:  # connect before writing anything: an unreachable scheduler leaves no folder
        client, cluster = open_dask(scheduler, min(n_workers, len(todo)))
    try:
        counts = _run(spec, out, engine, n_workers, client, todo, done, fingerprint, len(runs), progress)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    table, table_path = consolidate(out)
    summary = summarize(table, spec)
    statuses = table.column("status").to_pylist()
    ok, failed = statuses.count("ok"), statuses.count("failed")
    summary.update(ran=counts["done"], skipped=len(runs) - len(todo), engine=engine)
    from ..io.outputs import json_ready

    (out / SUMMARY).write_text(json.dumps(json_ready(summary), indent=2) + "\n", encoding="utf-8")
    figures: list[FsPath] = []
    if plots:
        from .plots import plot_summary

        figures = plot_summary(table, spec, out / "plots")
    return SweepResult(out=out, table=table_path, summary=out / SUMMARY, plots=figures, total=len(runs),
                       ran=counts["done"], skipped=len(runs) - len(todo), ok=ok, failed=failed, engine=engine,
                       wall_time_s=time.perf_counter() - start)


def numeric_metrics(table: Any, spec: SweepSpec) -> list[str]:
    """The table's number columns that are metrics (not the run's columns)."""
    import pyarrow as pa

    fixed = {"run_id", "cell", "population", "seed", "strategy", "status", "error", "wall_time_s", *spec.keys}
    return [f.name for f in table.schema if f.name not in fixed
            and (pa.types.is_integer(f.type) or pa.types.is_floating(f.type))]


def _mean(values: list[Any]) -> float | None:
    xs = [float(v) for v in values if finite(v)]
    return sum(xs) / len(xs) if xs else None


def summarize(table: Any, spec: SweepSpec) -> dict[str, Any]:
    """``summary.json``: counts, the failures, and per cell its values, strategy, counts
    and the mean of every number metric over its ok runs (seeds and populations)."""
    rows = table.to_pylist()
    metrics = numeric_metrics(table, spec)
    failures = [{"run_id": r["run_id"], "error": r["error"]} for r in rows if r["status"] != "ok"]
    cells = []
    for cell in spec.cells:
        mine = [r for r in rows if r["cell"] == cell.index]
        good = [r for r in mine if r["status"] == "ok"]
        strategies = sorted({spec.strategies[(cell.index, p)] for p in spec.populations})
        cells.append({"cell": cell.index, "values": cell.values,
                      "strategy": strategies[0] if len(strategies) == 1 else strategies,
                      "runs": len(mine), "ok": len(good), "failed": len(mine) - len(good),
                      "means": {m: _mean([r[m] for r in good]) for m in metrics}})
    numbers = [k for k in spec.keys if is_number_type(spec.key_types[k])]
    return {"sweep": spec.source, "scenario": str(spec.scenario_path), "description": spec.description,
            "runs": len(spec.cells) * len(spec.populations) * len(spec.seeds), "rows": len(rows),
            "ok": len(rows) - len(failures), "failed": len(failures),
            "keys": list(spec.keys), "number_keys": numbers, "populations": list(spec.populations),
            "seeds": list(spec.seeds), "plotted_metrics": list(spec.metrics),
            "failures": failures[:MAX_LISTED_FAILURES], "cells": cells}
