"""``sharewalk run`` on group scenarios (chapter 9): the single run's contract (exit codes,
one JSON object, metrics.json, log.npz, --no-log, errors naming file and key)."""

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
    assert files == ["metrics.json"]
    assert json.loads(__import__("pathlib").Path("out/crowd/metrics.json").read_text())["groups"] == 2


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
