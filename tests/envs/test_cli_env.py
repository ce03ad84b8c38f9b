"""``sharewalk env``: a policy in the environment of a scenario, from the command line."""

import json

import pytest

from sharewalk.cli import main


@pytest.mark.slow
def test_env_prints_one_json_object_with_every_episode(capsys):
    assert main(["env", "scenarios/diff_drive_follow.toml", "--episodes", "3", "--batch", "2", "--json", "--check"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["policy"] == "threshold" and doc["action_kind"] == "omega"
    assert len(doc["episodes"]) == 3
    assert set(doc["mean"]) >= {"return", "mean_abs_lateral_error_m", "robot_authority_fraction", "completed"}
    assert doc["check_env_warnings"] == []


@pytest.mark.parametrize("argv, message", [
    (["env", "scenarios/variable_stiffness_section_7_5.toml"], "vehicle.model"),
    (["env", "--episodes", "0"], "--episodes"),
    (["env", "--seed", "-1"], "--seed"),
    (["env", "no_such_file.toml"], "no_such_file.toml"),
])
def test_bad_input_exits_2_naming_it(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err
