"""The CLI contract: exit codes, JSON output, files, errors naming the key path."""

import json
import os
import subprocess
import sys
from pathlib import Path as FsPath

import numpy as np
import pytest

from sharewalk.cli import main
from sharewalk.metrics import CORE_METRIC_KEYS

ROOT = FsPath(__file__).resolve().parents[1]

SCENARIO = """
[sim]
dt_s = 0.007
duration_s = 3.0
seed = 1
[path]
waypoints = [[0, 0], [4, 1], [8, 0], [12, 2]]
[vehicle]
model = "unicycle"
pose = [0.0, 0.3, 5.0]
[user]
model = "drift"
[user.speed]
profile = "constant"
mean_mps = 0.8
[controller]
strategy = "{strategy}"
{extra}
"""


def write(tmp_path, strategy="path_following", extra=""):
    f = tmp_path / "s.toml"
    f.write_text(SCENARIO.format(strategy=strategy, extra=extra))
    return f


@pytest.mark.slow
@pytest.mark.parametrize("strategy", ["none", "path_following"])
def test_run_json_prints_one_object_with_core_metrics(tmp_path, capsys, strategy):
    out = tmp_path / "out"
    code = main(["run", str(write(tmp_path, strategy)), "--out", str(out), "--json"])
    assert code == 0
    captured = capsys.readouterr()
    metrics = json.loads(captured.out)
    assert set(CORE_METRIC_KEYS) <= set(metrics)
    assert sorted(p.name for p in out.iterdir()) == ["errors.png", "log.npz", "metrics.json", "run.json",
                                                 "trajectory.png"]
    assert json.loads((out / "metrics.json").read_text()) == metrics
    log = np.load(out / "log.npz")
    assert log["x"].ndim == 2 and "e_theta" in log.files


@pytest.mark.slow
def test_run_prints_a_table_without_json(tmp_path, capsys):
    assert main(["run", str(write(tmp_path)), "--out", str(tmp_path / "o")]) == 0
    assert "mean_abs_lateral_error_m" in capsys.readouterr().out


@pytest.mark.slow
def test_seed_and_batch_override(tmp_path, capsys):
    f = write(tmp_path, "none")
    main(["run", str(f), "--out", str(tmp_path / "a"), "--json", "--seed", "3"])
    a = json.loads(capsys.readouterr().out)
    main(["run", str(f), "--out", str(tmp_path / "b"), "--json", "--seed", "4", "--batch", "2"])
    b = json.loads(capsys.readouterr().out)
    assert b["walkers"] == 2 and a != b


@pytest.mark.parametrize("extra, key", [
    ("kappa = -2.0", "controller.kappa"),
    ("no_such_key = 1", "controller.no_such_key"),
    ("law = 'nonsense'", "controller.law"),
])
def test_invalid_input_exits_2_naming_the_key(tmp_path, capsys, extra, key):
    code = main(["run", str(write(tmp_path, extra=extra)), "--out", str(tmp_path / "o"), "--json"])
    captured = capsys.readouterr()
    assert code == 2 and key in captured.err and "s.toml" in captured.err
    assert captured.out == "" and "Traceback" not in captured.err


def test_unknown_strategy_names_the_strategy_key(tmp_path, capsys):
    code = main(["run", str(write(tmp_path, strategy="braking")), "--out", str(tmp_path / "o")])
    assert code == 2 and "controller.strategy" in capsys.readouterr().err


def test_missing_file_exits_2(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.toml")]) == 2
    assert "nope.toml" in capsys.readouterr().err


def test_bad_option_values_exit_2(tmp_path, capsys):
    assert main(["run", str(write(tmp_path)), "--batch", "0"]) == 2
    assert "--batch" in capsys.readouterr().err


@pytest.mark.slow
def test_demo_writes_the_four_files_and_both_strategies(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--json"]) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert set(metrics) == {"none", "braking_haptic"}
    guided, alone = metrics["braking_haptic"], metrics["none"]
    assert alone["robot_authority_fraction"] == 0.0
    assert 0.0 < guided["robot_authority_fraction"] < 0.5  # the robot takes over only now and then
    assert guided["haptic_activations"] > 0 and guided["braking_actions"] > 0
    # the guidance keeps the walker near the planned path; the drifting user alone does not
    assert guided["mean_abs_lateral_error_m"] < alone["mean_abs_lateral_error_m"]
    for name in ("metrics.json", "log.npz", "trajectory.png", "errors.png"):
        assert (out / name).stat().st_size > 0


def test_console_script_help_and_exit_codes(tmp_path):
    exe = FsPath(sys.executable).with_name("sharewalk")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "sharewalk.cli"]
    assert subprocess.run(cmd + ["--help"], capture_output=True).returncode == 0
    bad = write(tmp_path, extra="kappa = 'x'")
    p = subprocess.run(cmd + ["run", str(bad), "--out", str(tmp_path / "o")], capture_output=True, text=True,
                       env={**os.environ, "SHAREWALK_DEBUG": ""})
    assert p.returncode == 2 and "controller.kappa" in p.stderr and "Traceback" not in p.stderr


def test_params_lists_every_group_with_defaults(capsys):
    assert main(["params", "--json"]) == 0
    groups = json.loads(capsys.readouterr().out)
    keys = {(g["section"], r["key"]): r for g in reversed(groups) for r in g["keys"]}  # the first group wins
    assert keys[("sim", "dt_s")]["default"] == 0.007
    assert keys[("controller", "kappa")]["default"] == 4.0
    assert keys[("vehicle", "max_steering_deg")]["default"] == pytest.approx(60.0)
    assert keys[("user.speed", "frequency_hz")]["default"] == 0.3
    group = {(g["section"], g["selector"], r["key"]): r for g in groups for r in g["keys"]}
    assert group[("controller", 'strategy = "social_force"', "theta2_deg")]["default"] == pytest.approx(10.0)
    assert group[("group.cohesion", "", "d2_m")]["default"] == 4.0
    assert group[("forces", "", "r_obs_m")]["default"] == 0.2
    assert main(["params"]) == 0
    assert "[controller]" in capsys.readouterr().out


def test_the_progress_bar_of_a_long_run_starts(monkeypatch):
    """A run past one second shows a progress bar on stderr; with the consoles made at
    first use, rich's Progress must get the console itself (it broke every run over 1 s)."""
    from sharewalk import cli

    start = cli.time.monotonic()
    update, close = cli._progress(True)
    monkeypatch.setattr(cli, "time", type("Clock", (), {"monotonic": staticmethod(lambda: start + 2.0)}))
    update(0.5)  # past one second: the bar starts (a TypeError here before the fix)
    update(0.9)
    close()


def test_the_experiment_bar_counts_runs(monkeypatch):
    """``sharewalk experiment`` shows NAME, a bar, done/total runs and the times on stderr
    (a terminal here), from before the first total is known to the end."""
    import io

    from rich.console import Console

    from sharewalk import cli

    screen = io.StringIO()
    monkeypatch.setattr(cli.err_console, "_console", Console(file=screen, force_terminal=True, width=100))
    update, close = cli._runs_progress("demo-exp")
    update(0.0, 4.0)
    update(2.0, 4.0)
    cli.err_console.console.file.flush()
    close()
    text = screen.getvalue()
    assert "demo-exp" in text and "2/4 runs" in text
