"""Results as data (issue 11, item 5): the log streams to writers; a run may keep none."""

import dataclasses
import json
import math
import tracemalloc
from pathlib import Path as FsPath

import numpy as np
import pytest

import sharewalk
from helpers import to_toml
from sharewalk.cli import main
from sharewalk.io.outputs import write_outputs
from sharewalk.sim import LogWriter, MemoryWriter, NpzWriter, SimSettings, simulate_walkers
from sharewalk.sim.loop import estimate_run_bytes
from sharewalk.sim.scenario import parse_scenario
from sharewalk.sim.writers import LOG_COLUMNS

ROOT = FsPath(__file__).resolve().parents[2]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
BASE = {
    "sim": {"duration_s": 3.0, "seed": 1},
    "path": {"waypoints": [[0, 0], [4, 1], [8, 0], [12, 2]]},
    "vehicle": {"model": "braked", "pose": [0.0, 0.3, 5.0]},
    "user": {"model": "drift"},
    "controller": {"strategy": "braking_haptic"},
}


def run(sc, batch=3, poses=None, settings=None, **kw):
    pose = np.tile(sc.pose, (batch, 1)) if poses is None else np.asarray(poses, dtype=float)
    return simulate_walkers(sc.path, sc.walker, sc.user, sc.controller, pose, settings or sc.settings,
                            seed=sc.seed, world=sc.world, monitor_approach_gain=sc.monitor_approach_gain,
                            estimator=sc.estimator, faults=sc.faults, **kw)


class Rows:
    """A custom writer: copies of every row, and the calls it received."""

    def __init__(self):
        self.calls, self.rows = [], []

    def begin(self, batch, capacity_rows, every):
        self.calls.append(("begin", batch, capacity_rows, every))

    def write(self, row):
        self.rows.append({k: np.array(v, copy=True) for k, v in row.items()})

    def end(self):
        self.calls.append(("end",))


def assert_same_log(a, b):
    assert sorted(a) == sorted(b)
    for k in a:
        assert a[k].shape == b[k].shape and np.array_equal(a[k], b[k], equal_nan=True), k


def close(a, b, tol=1e-12):
    """Same metrics: equal keys, equal non-floats, floats within ``tol`` relative."""
    assert sorted(a) == sorted(b)
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, float) and isinstance(y, float) and not (math.isinf(x) and x == y):
            assert abs(x - y) <= tol * max(1.0, abs(x), abs(y)), (k, x, y)
        else:
            assert x == y, (k, x, y)


def test_writers_follow_the_protocol():
    for w in (MemoryWriter(), NpzWriter("unused.npz"), Rows()):
        assert isinstance(w, LogWriter)


@pytest.mark.parametrize("every", [1, 7])
def test_the_memory_writer_is_the_log_row_by_row(every):
    """``Result.log`` (the default MemoryWriter) is the rows the loop logged, stacked, and
    a MemoryWriter passed in gets the same arrays; one walker stops early (capacity left)."""
    sc = parse_scenario(BASE)
    settings = dataclasses.replace(sc.settings, log_every=every)
    rows, mem = Rows(), MemoryWriter()
    r = run(sc, poses=[[0, 0.3, 0.1], [11.5, 2.0, 0.4], [0, -0.4, 0.0]], settings=settings, writers=[rows, mem])
    assert rows.calls == [("begin", 3, settings.steps // every + 1, every), ("end",)]
    stacked = {k: np.stack([row[k] for row in rows.rows]) for k in rows.rows[0]}
    assert_same_log(r.log, stacked)
    assert_same_log(r.log, mem.arrays())
    assert set(LOG_COLUMNS) <= set(r.log) and "act.brake" in r.log and "ctrl.e_theta" in r.log
    assert len(r.log["t"]) == len(rows.rows) and np.allclose(np.diff(r.log["t"][:, 0]), every * settings.dt)


def test_a_custom_writer_receives_every_logged_row_even_without_a_log():
    sc = parse_scenario(BASE)
    full, rows = run(sc), Rows()
    light = run(sc, keep_log=False, writers=[rows])
    assert light.log == {} and not light.has_log and light.batch == 3
    assert len(rows.rows) == len(full.log["t"])
    assert_same_log(full.log, {k: np.stack([row[k] for row in rows.rows]) for k in rows.rows[0]})


def test_a_run_that_fails_does_not_end_its_writers(tmp_path):
    class Boom(Rows):
        def write(self, row):
            if len(self.rows) == 5:
                raise RuntimeError("disk full")
            super().write(row)

    sc = parse_scenario(BASE)
    first, boom, npz = Rows(), Boom(), NpzWriter(tmp_path / "log.npz")
    with pytest.raises(RuntimeError, match="disk full"):
        run(sc, writers=[first, npz, boom])
    assert first.calls[-1][0] == "begin" and len(first.rows) == 6  # the row that failed reached it
    assert not (tmp_path / "log.npz").exists()  # no partial file that looks complete
    del npz
    import gc

    gc.collect()
    assert list(tmp_path.iterdir()) == []  # its parts are gone with it


@pytest.mark.parametrize("compress", [False, True])
def test_the_npz_writer_file_loads_with_plain_numpy_and_equals_the_log(tmp_path, compress):
    sc = parse_scenario(BASE)
    settings = dataclasses.replace(sc.settings, log_every=3)
    target = tmp_path / "runs" / "log.npz"
    r = run(sc, poses=[[0, 0.3, 0.1], [11.5, 2.0, 0.4]], settings=settings,
            writers=[NpzWriter(target, compress=compress)])
    with np.load(target, allow_pickle=False) as data:  # numpy only: no sharewalk code reads it
        loaded = {k: data[k] for k in data.files}
    assert_same_log(r.log, loaded)
    assert [p.name for p in target.parent.iterdir()] == ["log.npz"]  # the parts are removed


def test_writers_agree_on_columns_that_come_late_or_skip_a_row(tmp_path):
    """Driven directly: ``late`` first appears in row 1, ``gap`` is missing from row 2."""
    rows = [{"t": np.zeros(2), "gap": np.ones(2)}, {"t": np.ones(2), "late": np.array([3.0, 4.0]), "gap": np.ones(2)},
            {"t": np.full(2, 2.0), "late": np.array([5.0, 6.0])}]
    mem, npz = MemoryWriter(), NpzWriter(tmp_path / "w.npz")
    for w in (mem, npz):
        w.begin(2, 5, 1)
        for row in rows:
            w.write(row)
        w.end()
    log = mem.arrays()
    assert np.array_equal(log["late"], [[np.nan, np.nan], [3, 4], [5, 6]], equal_nan=True)
    assert np.array_equal(log["gap"], [[1, 1], [1, 1], [np.nan, np.nan]], equal_nan=True)
    with np.load(tmp_path / "w.npz") as data:
        assert_same_log(log, {k: data[k] for k in data.files})


def test_an_empty_run_has_its_columns_in_every_writer(tmp_path):
    """A walker that starts past the end of the path: no row, the columns still there."""
    sc = parse_scenario(BASE)
    r = run(sc, poses=[[12.5, 2.0, 0.0]], writers=[NpzWriter(tmp_path / "e.npz")])
    with np.load(tmp_path / "e.npz") as data:
        loaded = {k: data[k] for k in data.files}
    assert_same_log(r.log, loaded)
    assert all(r.log[k].shape == (0, 1) for k in LOG_COLUMNS)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", SCENARIOS, ids=[f.stem for f in SCENARIOS])
def test_metrics_without_a_log_are_those_of_the_full_log(scenario):
    """Every example scenario (every strategy and vehicle, 8 s at most), logging one step
    in seven, three walkers: from the scenario's pose, one that reaches the end of the
    path and one past its end that never starts: the same metrics from the running
    statistics as from the full log."""
    sc = sharewalk.load_scenario(scenario)
    near_end = [float(c[0]) for c in sc.path.pose([sc.path.length - 1.0])]
    x, y, heading = (float(c[0]) for c in sc.path.pose([sc.path.length]))
    poses = [sc.pose, near_end, [x + 0.5 * math.cos(heading), y + 0.5 * math.sin(heading), heading]]
    settings = dataclasses.replace(sc.settings, log_every=7, duration=min(sc.settings.duration, 8.0))
    full = run(sc, poses=poses, settings=settings)
    light = run(sc, poses=poses, settings=settings, keep_log=False)
    assert full.per_walker[0]["started"] and full.per_walker[1]["completed"] and not full.per_walker[2]["started"]
    assert light.log == {}
    close(full.metrics, light.metrics)
    for a, b in zip(full.per_walker, light.per_walker, strict=True):
        close(a, b)


@pytest.mark.slow
def test_the_memory_estimate_counts_the_log_only_when_it_is_kept():
    sc = parse_scenario(BASE)
    pose = np.tile(sc.pose, (1000, 1))
    kept = estimate_run_bytes(sc.path, sc.walker, sc.user, sc.controller, pose, sc.settings)
    light = estimate_run_bytes(sc.path, sc.walker, sc.user, sc.controller, pose, sc.settings, keep_log=False)
    assert kept.log == sc.settings.log_bytes(1000, kept.columns) > 0 and kept.columns >= len(LOG_COLUMNS)
    assert light.log == 0 and light.columns == 0 and light.total == light.work
    # a budget that holds the working arrays but not the log: refused with it, run without it
    settings = SimSettings(duration=60.0, log_every=1)  # every step: a log of 8,572 rows x 1,000 walkers
    budget = int(2 * light.work + 0.5 * settings.log_bytes(1000, kept.columns))
    with pytest.raises(sharewalk.sim.loop.ResourceLimitError) as info:
        run(sc, batch=1000, settings=settings, memory_budget=budget)
    assert info.value.key == "duration"


@pytest.mark.slow
def test_a_run_without_a_log_needs_far_less_memory(tmp_path, capsys):
    """2,000 walkers over 20 s (2,858 steps): the peak traced memory of the full log, of
    the metrics-only run and of the metrics-only run streaming its log to an NpzWriter,
    with the same metrics (and, in the file, the same log)."""
    sc = parse_scenario({**BASE, "sim": {"duration_s": 20.0, "seed": 1, "log_every": 1},
                         "path": {"waypoints": [[0, 0], [40, 0]]}, "vehicle": {"model": "unicycle",
                                                                            "pose": [0.0, 0.3, 0.0]},
                         "controller": {"strategy": "path_following"}})
    peaks, results = {}, {}
    for mode in ("full log", "metrics only", "metrics only + NpzWriter"):
        tracemalloc.start()
        try:
            writers = [NpzWriter(tmp_path / "log.npz")] if "Npz" in mode else []
            results[mode] = run(sc, batch=2000, keep_log=mode == "full log", writers=writers)
            peaks[mode] = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
    full = results["full log"]
    for mode in ("metrics only", "metrics only + NpzWriter"):
        close(full.metrics, results[mode].metrics)
    with capsys.disabled():
        print("\npeak traced memory, 2,000 walkers x 20 s: "
              + ", ".join(f"{mode} {peak / 2**20:.1f} MiB" for mode, peak in peaks.items()))
    assert peaks["metrics only"] < peaks["full log"] / 20
    assert peaks["metrics only + NpzWriter"] < peaks["full log"] / 10
    with np.load(tmp_path / "log.npz") as data:
        assert sorted(data.files) == sorted(full.log)
        for k in data.files:  # one column at a time
            assert np.array_equal(data[k], full.log[k], equal_nan=True), k


@pytest.mark.slow
def test_plot_returns_a_figure_and_needs_the_log():
    from matplotlib.figure import Figure

    sc = parse_scenario(BASE)
    r = run(sc, batch=2)
    for kind in ("trajectory", "errors"):
        assert isinstance(r.plot(kind), Figure)
    assert isinstance(r.plot("errors", walker=1), Figure)
    with pytest.raises(ValueError, match="expected one of"):
        r.plot("histogram")
    light = run(sc, batch=2, keep_log=False)
    with pytest.raises(ValueError, match="keep_log=False"):
        light.plot("trajectory")
    with pytest.raises(ValueError, match="keep_log=False"):
        light.walker(0)


def test_plot_draws_the_front_steering_figures():
    from matplotlib.figure import Figure

    sc = sharewalk.load_scenario(ROOT / "scenarios" / "front_steering_stop.toml")
    r = run(sc, batch=1, settings=dataclasses.replace(sc.settings, duration=1.0))
    assert isinstance(r.plot("steering"), Figure) and isinstance(r.plot("currents"), Figure)


def test_write_outputs_says_what_a_run_without_a_log_skips(tmp_path):
    sc = parse_scenario(BASE)
    files = write_outputs(tmp_path, {"braking_haptic": run(sc, keep_log=False)})
    assert dict(files) == {"metrics": tmp_path / "metrics.json", "run": tmp_path / "run.json"}
    assert sorted(files.skipped) == ["errors", "log", "trajectory"] and "keep_log=False" in files.skipped["log"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json", "run.json"]


@pytest.mark.slow
@pytest.mark.parametrize("as_json", [True, False])
def test_cli_run_no_log_writes_the_metrics_only(tmp_path, capsys, as_json):
    f = tmp_path / "s.toml"
    f.write_text(to_toml(BASE))
    assert main(["run", str(f), "--out", str(tmp_path / "full"), "--json"]) == 0
    full = json.loads(capsys.readouterr().out)
    out = tmp_path / "light"
    assert main(["run", str(f), "--out", str(out), "--no-log", *(["--json"] if as_json else [])]) == 0
    captured = capsys.readouterr()
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "run.json"]
    light = json.loads((out / "metrics.json").read_text())
    close(full, light)
    if as_json:
        assert json.loads(captured.out) == light
    else:
        text = " ".join(captured.out.split())
        assert "mean_abs_lateral_error_m" in text and "skipped log, trajectory, errors" in text
