"""``sharewalk run`` on group scenarios (chapter 9): the single run's contract (exit codes,
one JSON object, metrics.json, log.npz or log.parquet, --no-log, errors naming file and key)."""

import json

import pytest

from sharewalk.cli import main
from sharewalk.metrics.core import CORE_METRIC_KEYS

GROUP_METRICS = ("collisions", "min_clearance_m", "min_walker_distance_m", "goal_reached_fraction", "time_to_goal_s",
                 "mode_fractions", "max_group_spread_m")

ONE = """
[sim]
dt_s = 0.05
duration_s = 2.0
seed = 1
[map]
obstacles = [[[3.0, 0.6], [4.0, 0.6], [4.0, 1.5], [3.0, 1.5]]]
[group]
waypoints = [[5.0, 0.0]]
[[walkers]]
pose = [0.0, 0.0, 0.0]
user = "cooperative"
{extra}
"""


@pytest.fixture
def scenario(tmp_path, monkeypatch):
    """Write a group scenario in ``tmp_path`` (the working folder, so that the default
    output folder ``out/<name>`` is there too)."""
    monkeypatch.chdir(tmp_path)

    def write(text=None, name="crowd.toml"):
        (tmp_path / name).write_text(ONE.format(extra="") if text is None else text)
        return name

    return write


def test_one_walker_json_is_one_object_with_every_metric(scenario, capsys):
    f = scenario()
    assert main(["run", f, "--json"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    metrics = json.loads(out)
    assert set(CORE_METRIC_KEYS) <= set(metrics)
    assert set(GROUP_METRICS) <= set(metrics)
    assert set(metrics["mode_fractions"]) == {"user", "robot", "braking"}
    folder = __import__("pathlib").Path("out/crowd")
    assert json.loads((folder / "metrics.json").read_text()) == metrics
    assert (folder / "log.npz").exists()
    assert not list(folder.glob("*.png"))  # --json without --out: no figures


def test_no_log_writes_the_metrics_only_and_the_table_is_flat(scenario, capsys):
    f = scenario()
    assert main(["run", f, "--no-log", "--batch", "2", "--seed", "4"]) == 0
    out = capsys.readouterr().out
    assert "mode_fractions.user" in out and "skipped" in out
    files = sorted(p.name for p in __import__("pathlib").Path("out/crowd").iterdir())
    assert files == ["metrics.json", "run.json"]
    assert json.loads(__import__("pathlib").Path("out/crowd/metrics.json").read_text())["groups"] == 2


@pytest.mark.slow
def test_a_group_log_as_parquet(scenario, capsys):
    """``--log-format parquet``: log.parquet, one row per logged step and walker, instead of log.npz."""
    import numpy as np

    from sharewalk.io.outputs import load_log

    two = ONE.format(extra='[[walkers]]\npose = [0.0, -1.2, 0.0]\nuser = "uncooperative"\n')
    f = scenario(two)
    assert main(["run", f, "--json", "--log-format", "parquet"]) == 0
    json.loads(capsys.readouterr().out)
    folder = __import__("pathlib").Path("out/crowd")
    assert sorted(p.name for p in folder.iterdir()) == ["log.parquet", "metrics.json", "run.json"]
    log = load_log(folder / "log.parquet")
    rows = len(log["t"])
    assert log["x"].shape == (rows, 2) and "ctrl.force_x" in log and np.all(np.diff(log["t"][:, 0]) > 0)


@pytest.mark.slow
def test_figures_are_drawn_for_a_group(scenario, tmp_path, capsys):
    two = ONE.format(extra='[[walkers]]\npose = [0.0, -1.2, 0.0]\nuser = "uncooperative"\n')
    f = scenario(two)
    assert main(["run", f, "--out", str(tmp_path / "o"), "--json"]) == 0
    assert {p.name for p in (tmp_path / "o").iterdir()} >= {"metrics.json", "log.npz", "trajectory.png",
                                                             "errors.png"}


@pytest.mark.parametrize(("text", "key"), [
    (ONE.format(extra="[vehicle]\nmodel = \"braked\""), "vehicle"),
    (ONE.format(extra="[[walkers]]\npose = [0.1, 0.1, 0.0]\nuser = \"cooperative\""), "walkers[1].pose"),
    (ONE.format(extra="[controller]\nstrategy = \"haptic\""), "controller.strategy"),
    (ONE.format(extra="").replace("waypoints = [[5.0, 0.0]]", "waypoints = [[5.0]]"), "group.waypoints"),
    (ONE.format(extra="").replace("dt_s = 0.05", "dt_s = 5.0"), "sim.dt_s"),
])
def test_bad_input_exits_2_naming_file_and_key(scenario, capsys, text, key):
    f = scenario(text)
    assert main(["run", f, "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "crowd.toml" in captured.err and key in captured.err and "Traceback" not in captured.err


@pytest.mark.parametrize("flags", [["--batch", "0"], ["--seed", "-1"]])
def test_bad_flags_exit_2(scenario, capsys, flags):
    assert main(["run", scenario(), *flags]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_an_internal_error_exits_1(scenario, capsys, monkeypatch):
    import sharewalk.group.scenario as gs

    def boom(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(gs, "simulate_group_scenario", boom)
    assert main(["run", scenario()]) == 1
    err = capsys.readouterr().err
    assert "internal error" in err and "Traceback" not in err


# ---------------------------------------------------------------- moving people
PEOPLE_METRICS = ("min_pedestrian_distance_m", "pedestrian_collisions", "pedestrian_encounters",
                  "passed_behind_fraction")
SCRIPTED = """
[[obstacles_moving]]
start = [5.0, 0.2]
velocity_mps = [-1.0, 0.0]
[[obstacles_moving]]
start = [2.0, -2.0]
velocity_mps = [0.0, 1.0]
mode = "back_and_forth"
period_s = 2.0
[limit_cycle]
shape = "circle"
b1_m = 2.0
"""


def test_a_scripted_people_run_has_the_pedestrian_metrics(scenario, capsys):
    f = scenario(ONE.format(extra=SCRIPTED))
    assert main(["run", f, "--json"]) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert set(PEOPLE_METRICS) <= set(metrics)
    assert metrics["pedestrian_encounters"] >= 1 and metrics["min_pedestrian_distance_m"] < 5.0


@pytest.mark.slow
def test_the_replay_example_runs(tmp_path, capsys):
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "scenarios" / "group" / "group_pedestrians_replay.toml"
    assert main(["run", str(example), "--json", "--no-log", "--out", str(tmp_path / "o")]) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert set(PEOPLE_METRICS) <= set(metrics) and metrics["pedestrian_encounters"] >= 1
    assert metrics["goal_reached_fraction"] == 1.0


@pytest.mark.parametrize(("rows", "line"), [
    ("0 1 3.0 -4.0\n6 1 3.0\n", "line 2"),                      # a missing column
    ("0 1 3.0 -4.0\n6 1 NaN -3.5\n", "line 2"),                 # NaN
    ("6 1 3.0 -3.5\n0 1 3.0 -4.0\n6 1 3.1 -3.4\n", "line 3"),   # frames out of order, one twice
    ("0 1 3.0 -4.0 1.0\n", "line 1"),                           # neither 4 nor 8 columns
])
def test_a_malformed_pedestrian_file_exits_2_naming_file_and_line(scenario, tmp_path, capsys, rows, line):
    (tmp_path / "walkers_people.txt").write_text(rows)
    f = scenario(ONE.format(extra='[pedestrians]\nfile = "walkers_people.txt"\n'))
    assert main(["run", f, "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    err = captured.err
    assert "crowd.toml" in err and "pedestrians.file" in err and "walkers_people.txt" in err and line in err
    assert "Traceback" not in err


def test_an_unknown_pedestrian_format_exits_2(scenario, tmp_path, capsys):
    (tmp_path / "p.txt").write_text("0 1 3.0 -4.0\n")
    f = scenario(ONE.format(extra='[pedestrians]\nfile = "p.txt"\nformat = "csv"\n'))
    assert main(["run", f]) == 2
    err = capsys.readouterr().err
    assert "pedestrians.format" in err and "Traceback" not in err
