"""Progress of the experiments over their walker-runs (issue 18 item 4): what each
declares before the work, what each simulation reports, and the CLI's bar that keeps
stdout to one JSON object."""

import json

import numpy as np
import pandas  # noqa: F401  (imported at collection, as pyarrow, which loads pandas to build table.parquet:
import pyarrow.parquet  # noqa: F401  the fast tests below then cost their own work only)
import pytest
import rich.progress  # noqa: F401

import sharewalk.sim.config  # noqa: F401
from sharewalk.cli import main
from sharewalk.experiments import EXPERIMENTS, ExperimentResult, run_experiment
from sharewalk.experiments.base import NO_PROGRESS, Experiment, Progress


def recorder():
    calls = []
    return calls, lambda done, total: calls.append((done, total))


def check(calls):
    """Totals declared before done reaches them, done non-decreasing, done == total at the end."""
    assert calls, "no progress reported"
    done = [d for d, _ in calls]
    assert all(d <= t + 1e-9 for d, t in calls), [c for c in calls if c[0] > c[1] + 1e-9][:3]
    assert all(b >= a for a, b in zip(done, done[1:], strict=False))
    assert calls[-1][0] == calls[-1][1] > 0


def test_progress_counts_walker_runs():
    calls, report = recorder()
    p = Progress(report)
    p.expect(5)
    first = p.simulation(2)
    first(0.0)
    first(0.5)
    first(0.25)  # never backwards
    first(1.0)
    assert p.done == 2.0
    second = p.simulation(3)
    second(1.0)
    second(1.0)  # once is enough
    assert calls == [(0.0, 5.0), (1.0, 5.0), (2.0, 5.0), (5.0, 5.0)]
    p.expect(4)
    p.cancel(4)
    assert calls[-1] == (5.0, 5.0)


def test_the_no_op_progress_costs_nothing():
    assert NO_PROGRESS.simulation(10) is None  # the simulation gets no callback
    NO_PROGRESS.expect(3)
    assert NO_PROGRESS.total == 0.0 and NO_PROGRESS.done == 0.0


def _fake(runs, seed, progress=NO_PROGRESS):
    progress.expect(runs)
    for _ in range(runs):
        update = progress.simulation(1)
        if update is not None:
            for f in np.linspace(0.0, 1.0, 5):
                update(f)
    return ExperimentResult("fake", "Fake", [{"n_runs": runs}], ["n_runs"])


def test_run_experiment_passes_progress(monkeypatch):
    monkeypatch.setitem(EXPERIMENTS, "fake", Experiment("fake", "Fake", "-", _fake, 3, columns=("n_runs",)))
    calls, report = recorder()
    assert run_experiment("fake", runs=2, progress=report).rows == [{"n_runs": 2}]
    check(calls)
    assert calls[-1] == (2.0, 2.0)
    assert run_experiment("fake").rows == [{"n_runs": 3}]  # progress=None: a no-op


def test_run_experiment_refuses_unregistered_columns(monkeypatch):
    monkeypatch.setitem(EXPERIMENTS, "fake", Experiment("fake", "Fake", "-", _fake, 1, columns=("runs",)))
    with pytest.raises(RuntimeError, match="registered"):
        run_experiment("fake")


def test_cli_json_with_the_bar_is_one_object(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(EXPERIMENTS, "fake", Experiment("fake", "Fake", "-", _fake, 3, columns=("n_runs",)))
    assert main(["experiment", "fake", "--runs", "4", "--json", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert json.loads(out)["rows"] == [{"n_runs": 4}]  # the whole of stdout is the one object
    assert out.count("\n") == 1


@pytest.mark.slow
@pytest.mark.parametrize("name, runs", [("reliability-distribution", 1), ("passivity-controllers", 1),
                                        ("cohesion-wait", 1), ("limit-cycle-shapes", 1)])
def test_experiments_report_progress(name, runs):
    """Single-walker batches (chapters 6, 8) and groups of walkers (chapter 9)."""
    calls, report = recorder()
    run_experiment(name, runs=runs, progress=report)
    check(calls)
    assert len(calls) > 2  # more than the declaration and the end


@pytest.mark.slow
def test_cli_experiment_json_stays_one_object(capsys, tmp_path):
    assert main(["experiment", "reliability-distribution", "--runs", "1", "--json", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["experiment"] == "reliability-distribution" and summary["rows"]
    assert {"table.csv", "table.md", "summary.json", "table.parquet"} <= {p.name for p in tmp_path.iterdir()}
