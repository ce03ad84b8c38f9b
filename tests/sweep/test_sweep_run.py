"""Running sweeps: engines, failed runs, interruption and resume, the Parquet table."""

import argparse
import io
import json
import os
import signal

import pytest

from sharewalk.errors import InputError
from sharewalk.sweep import load_sweep, read_sweep, run_sweep
from sharewalk.sweep.command import add_arguments, run_command

#: Columns that differ between two runs of the same sweep.
TIMING = ["wall_time_s"]


def metrics_of(frame):
    return frame.drop(columns=TIMING).reset_index(drop=True)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The tiny sweep run serially, uninterrupted: (spec, out folder, table)."""
    from sweep_data import SCENARIOS, TINY

    folder = tmp_path_factory.mktemp("reference")
    path = folder / "tiny.toml"
    path.write_text(f'scenario = "{SCENARIOS / "braking_section_5_3_2.toml"}"\n' + TINY, encoding="utf-8")
    spec = load_sweep(path)
    result = run_sweep(spec, folder / "out", engine="serial", plots=False)
    return spec, result, read_sweep(result.out)


@pytest.mark.slow
def test_serial_table_is_one_typed_row_per_run_read_by_duckdb(reference):
    import duckdb

    spec, result, frame = reference
    assert (result.total, result.ran, result.ok, result.failed) == (16, 16, 16, 0)
    assert list(frame["run_id"]) == sorted(r.run_id for r in spec.runs())
    assert len(list((result.out / "parts").glob("part-*.parquet"))) == 2  # flushed every 10 rows
    where = str(result.table).replace("'", "''")
    count, distinct = duckdb.sql(f"select count(*), count(distinct run_id) from read_parquet('{where}')").fetchall()[0]
    assert count == distinct == 16
    types = dict(duckdb.sql(f"select column_name, column_type from (describe select * from read_parquet('{where}'))")
                 .fetchall())
    assert types["run_id"] == types["controller.strategy"] == types["status"] == types["error"] == "VARCHAR"
    assert types["cell"] == types["seed"] == types["interventions"] == types["braking_actions"] == "BIGINT"
    assert types["controller.theta_q2_deg"] == types["mean_abs_lateral_error_m"] == types["wall_time_s"] == "DOUBLE"
    assert types["started"] == "BOOLEAN"
    assert types["min_clearance_m"] == "DOUBLE"  # None in every run (no obstacles): a null float column
    strategies = duckdb.sql(f"select distinct strategy from read_parquet('{where}') order by 1").fetchall()
    assert strategies == [("braking",), ("braking_haptic",)]
    # the seeds matter (a drifting user), the table says which run is which
    drifting = frame[(frame.population == "drifting") & (frame.cell == 0)]
    assert drifting["mean_abs_lateral_error_m"].nunique() == 2
    summary = json.loads(result.summary.read_text())
    assert summary["ok"] == 16 and len(summary["cells"]) == 4 and summary["cells"][1]["runs"] == 4
    assert summary["cells"][1]["values"]["controller.theta_q2_deg"] == 50.0


@pytest.mark.slow
def test_the_process_pool_gives_the_serial_table(reference, tmp_path):
    spec, _, frame = reference
    result = run_sweep(spec, tmp_path / "out", engine="process", workers=2, plots=False)
    assert result.ok == 16
    assert metrics_of(read_sweep(result.table)).equals(metrics_of(frame))


@pytest.mark.slow
def test_interrupted_sweep_resumes_each_run_once_with_the_same_metrics(reference, tmp_path):
    spec, _, frame = reference
    out = tmp_path / "out"
    seen = []

    def stop(done, total, failed):
        seen.append((done, total, failed))
        if done == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, engine="serial", progress=stop, plots=False)
    assert seen[-1] == (5, 16, 0) and not (out / "sweep.parquet").exists()
    assert len(read_sweep(out)) == 5  # the rows that arrived, saved from the buffer
    with pytest.raises(InputError, match="--resume"):
        run_sweep(spec, out, engine="serial", plots=False)
    seen.clear()
    result = run_sweep(spec, out, engine="serial", resume=True, plots=False,
                       progress=lambda done, total, failed: seen.append((done, total, failed)))
    assert (result.ran, result.skipped, result.ok) == (11, 5, 16) and seen[-1] == (11, 11, 0)
    table = read_sweep(out)
    assert table["run_id"].is_unique and len(table) == 16
    assert metrics_of(table).equals(metrics_of(frame))
    again = run_sweep(spec, out, engine="serial", resume=True, plots=False)
    assert (again.ran, again.skipped) == (0, 16)
    assert metrics_of(read_sweep(out)).equals(metrics_of(frame))


@pytest.mark.slow
def test_resuming_another_sweep_into_the_folder_is_refused(reference, write_sweep):
    from sweep_data import TINY

    _, result, _ = reference
    other = load_sweep(write_sweep(TINY.replace("seeds = [0, 1]", "seeds = [0, 1, 2]")))
    with pytest.raises(InputError, match="the runs differ"):
        run_sweep(other, result.out, engine="serial", resume=True)


@pytest.mark.slow
def test_a_failing_run_is_a_failed_row_and_the_sweep_goes_on(write_sweep, tmp_path, monkeypatch):
    import pandas as pd

    from sharewalk.sweep import worker

    # a simulation that raises at run time for seed 1 (the scenarios are valid up front)
    simulate_task = worker.simulate_task

    def flaky(task):
        if task["seed"] == 1:
            raise RuntimeError("the walker fell over")
        return simulate_task(task)

    monkeypatch.setattr(worker, "simulate_task", flaky)
    spec = load_sweep(write_sweep("""
        seeds = [1, 2]
        [grid]
        "sim.duration_s" = [0.5]
    """))
    result = run_sweep(spec, tmp_path / "out", engine="serial", plots=False)
    assert (result.ok, result.failed) == (1, 1)
    frame = read_sweep(result.out)
    failed, ok = frame.iloc[0], frame.iloc[1]
    assert failed["run_id"] == "c000-base-s0001" and failed["status"] == "failed"
    assert failed["error"] == "RuntimeError: the walker fell over"
    assert pd.isna(failed["mean_abs_lateral_error_m"])
    assert ok["status"] == "ok" and pd.isna(ok["error"]) and ok["mean_abs_lateral_error_m"] > 0
    summary = json.loads(result.summary.read_text())
    assert summary["failures"] == [{"run_id": "c000-base-s0001", "error": "RuntimeError: the walker fell over"}]
    assert summary["cells"][0]["ok"] == 1 and summary["cells"][0]["means"]["mean_abs_lateral_error_m"] > 0


@pytest.mark.slow
def test_command_prints_json_draws_the_plots_and_refuses_a_used_folder(tiny, tmp_path, capsys):
    from rich.console import Console

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    out = tmp_path / "out"
    args = parser.parse_args([str(tiny), "--out", str(out), "--engine", "serial", "--json"])
    console = Console(file=io.StringIO())
    assert run_command(args, console, console) == 0
    outcome = json.loads(capsys.readouterr().out)
    assert outcome["runs"] == outcome["ok"] == 16 and outcome["failures"] == []
    names = sorted(p.name for p in (out / "plots").glob("*.png"))
    assert names == ["brake_time_fraction__vs__controller.theta_q2_deg.png",
                     "mean_abs_lateral_error_m__vs__controller.theta_q2_deg.png"]
    assert run_command(args, console, console) == 2
    assert "--resume" in console.file.getvalue()
    assert run_command(parser.parse_args([str(tiny), "--workers", "0"]), console, console) == 2


@pytest.mark.slow
def test_dask_sweep_survives_a_killed_worker(tiny, tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = load_sweep(tiny)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        assert len(pids) == 2
        killed = []

        def kill_one(done, total, failed):
            if done == 3 and not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        result = run_sweep(spec, tmp_path / "out", engine="dask", scheduler=cluster.scheduler_address,
                           progress=kill_one, plots=False)
    assert killed and result.total == 16
    frame = read_sweep(result.out)
    assert frame["run_id"].is_unique and sorted(frame["run_id"]) == sorted(r.run_id for r in spec.runs())
    assert set(frame["cell"]) == {0, 1, 2, 3} and (frame.groupby("cell").size() == 4).all()
    assert (frame["status"] == "ok").sum() == result.ok and result.ok + result.failed == 16
