"""``sharewalk drive``: what it runs, what it refuses (exit 2 naming the key), and its clean
stop on SIGINT and SIGTERM (the walker released, the report printed)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sharewalk.cli import main

SCENARIOS = "scenarios"


@pytest.mark.slow
def test_drive_json_report(capsys):
    assert main(["drive", f"{SCENARIOS}/variable_stiffness_section_7_5.toml", "--duration", "0.5", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["reason"] == "duration" and report["released"] and report["fault"] is None
    assert report["periods"] == 72 and report["plant_time_s"] == pytest.approx(0.5, abs=0.007)
    assert report["vehicle"] == "front_steering" and report["strategy"] == "variable_stiffness"
    assert {"jitter_median_s", "jitter_p99_s", "jitter_max_s", "deadline_misses"} <= set(report)


@pytest.mark.slow
def test_drive_table(capsys):
    assert main(["drive", f"{SCENARIOS}/demo_lab_guidance.toml", "--duration", "0.2"]) == 0
    out = capsys.readouterr().out
    assert "jitter median / p99 / max [ms]" in out and "duration" in out


@pytest.mark.parametrize("args, words", [
    (["--duration", "0"], "--duration: expected a positive number"),
    (["--speed", "2"], "--speed: only with --realtime"),
    (["--realtime", "--speed", "-1"], "--speed: expected a positive number"),
    (["--seed", "-3"], "--seed: expected an integer >= 0"),
])
def test_bad_options_exit_2(capsys, args, words):
    assert main(["drive", f"{SCENARIOS}/demo_lab_guidance.toml", *args]) == 2
    assert words in capsys.readouterr().err


def test_refused_scenarios_name_the_key(tmp_path, capsys):
    assert main(["drive", f"{SCENARIOS}/group/group_single.toml"]) == 2
    assert "group_single.toml: walkers: a group scenario" in capsys.readouterr().err
    assert main(["drive", f"{SCENARIOS}/probabilistic_open.toml"]) == 2
    assert "localization.model" in capsys.readouterr().err
    text = Path(f"{SCENARIOS}/demo_lab_guidance.toml").read_text().replace("[sim]", "[sim]\nbatch = 4", 1)
    assert "[sim]" in text
    (tmp_path / "batch.toml").write_text(text)
    assert main(["drive", str(tmp_path / "batch.toml")]) == 2
    assert "sim.batch: a walker is one walker: expected 1, got 4" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_releases_and_reports(sig):
    """The loop runs in real time; a signal ends it in the next period: the walker is
    released, the report names the signal, the exit status is 1 (interrupted)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "sharewalk.cli", "drive", f"{SCENARIOS}/demo_lab_guidance.toml",
                             "--realtime", "--duration", "30", "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stderr.readline()  # "driving ...": the loop has started
        assert line.startswith("driving braking_haptic on braked"), line
        time.sleep(0.1)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == 1, err
    report = json.loads(out)
    assert report["reason"] == f"signal {sig.name}" and report["released"] and report["fault"] is None
    assert 0.05 < report["plant_time_s"] < 5.0
