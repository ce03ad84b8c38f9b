"""Sweep files: expansion into runs and validation before anything runs."""

import argparse

import pytest

from sharewalk.errors import InputError
from sharewalk.sweep import load_sweep
from sharewalk.sweep.command import add_arguments, run_command
from sharewalk.sweep.spec import value_type


@pytest.mark.slow  # parses 14 scenarios (the first parse builds the key models: about 1 s)
def test_grid_cells_populations_and_seeds_expand_to_runs(write_sweep):
    path = write_sweep("""
        seeds = { start = 5, count = 2 }
        [grid]
        "controller.theta_q1_deg" = [10.0, 20.0]
        controller.theta_q2_deg = [40.0, 50.0, 60.0]   # unquoted: a nested table, read the same way
        [[cells]]
        "controller.strategy" = "braking_haptic"
        "controller.theta_q1_deg" = 20.0
        [populations.drifting]
        user = { model = "drift" }
        [populations.straight]
        user = { model = "straight" }
    """)
    spec = load_sweep(path)
    runs = spec.runs()
    assert len(spec.cells) == 2 * 3 + 1 and len(runs) == 7 * 2 * 2
    assert [r.run_id for r in runs[:3]] == ["c000-drifting-s0005", "c000-drifting-s0006", "c000-straight-s0005"]
    assert runs[-1].run_id == "c006-straight-s0006"
    assert len({r.run_id for r in runs}) == len(runs) and sorted(r.run_id for r in runs) == [r.run_id for r in runs]
    assert spec.cells[1].values == {"controller.theta_q1_deg": 10.0, "controller.theta_q2_deg": 50.0}  # last fastest
    assert spec.cells[6].values == {"controller.strategy": "braking_haptic", "controller.theta_q1_deg": 20.0}
    assert spec.cells[6].origin == "cells[0]"
    assert spec.keys == ("controller.theta_q1_deg", "controller.theta_q2_deg", "controller.strategy")
    assert spec.key_types == {"controller.theta_q1_deg": "float64", "controller.theta_q2_deg": "float64",
                              "controller.strategy": "string"}
    assert spec.strategies[(6, "straight")] == "braking_haptic" and spec.strategies[(0, "drifting")] == "braking"
    # the cell wins over the population, which wins over the scenario
    data = spec.scenario(1, "straight")
    assert data["controller"]["theta_q2_deg"] == 50.0 and data["user"]["model"] == "straight"
    assert data["user"]["speed"]["profile"] == "oscillating"  # merged, not replaced
    task = spec.tasks(runs[:1])[0]
    assert set(task) == {"run_id", "scenario", "source", "seed", "group"} and task["seed"] == 5


@pytest.mark.slow  # parses the scenario
def test_no_grid_is_one_cell_and_the_base_population(write_sweep):
    spec = load_sweep(write_sweep("seeds = [3]\nbatch = 2\n"))
    assert [r.run_id for r in spec.runs()] == ["c000-base-s0003"]
    assert spec.scenario(0, "base")["sim"]["batch"] == 2 and spec.keys == ()


def test_every_problem_of_the_file_at_once_before_anything_runs(write_sweep, tmp_path):
    path = write_sweep("""
        seeds = [0, -1]
        batch = 0
        metrics = [1]
        colour = "red"
        [grid]
        "controller.theta_q2_deg" = []
        "sim.seed" = [1, 2]
        "nodot" = [1]
    """)
    with pytest.raises(InputError) as info:
        load_sweep(path)
    keys = {k for k, _ in info.value.problems}
    assert keys == {"colour", "seeds", "batch", "metrics", 'grid."controller.theta_q2_deg"', 'grid."sim.seed"',
                    'grid."nodot"'}
    assert info.value.source == str(path)
    assert f'{path}: grid."controller.theta_q2_deg": empty list' in str(info.value)
    # the command refuses it too (the CLI prints the InputError, exit 2) and creates no output folder
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args([str(path), "--out", str(tmp_path / "out"), "--engine", "serial"])
    with pytest.raises(InputError):
        run_command(args, None, None)
    assert not (tmp_path / "out").exists()


def test_empty_grid_missing_scenario_and_wrong_types(write_sweep):
    with pytest.raises(InputError, match=r"grid: empty table"):
        load_sweep(write_sweep("[grid]\n", name="a.toml"))
    with pytest.raises(InputError) as info:
        load_sweep(write_sweep('scenario = "nowhere.toml"\nseeds = { start = 0, count = 0, step = 2 }\n', name="b.toml"))
    assert {k for k, _ in info.value.problems} == {"scenario", "seeds.count", "seeds.step"}
    assert "no such file" in str(info.value)
    with pytest.raises(InputError, match=r"seeds: duplicate seeds \[1\]"):
        load_sweep(write_sweep("seeds = [1, 1]\n", name="c.toml"))
    with pytest.raises(InputError, match=r"populations.a-b: a population name"):
        load_sweep(write_sweep("[populations.a-b]\nuser = {}\n", name="d.toml"))


@pytest.mark.slow  # parses the scenarios
def test_bad_scenario_keys_of_cells_are_named_with_their_sweep_key(write_sweep):
    path = write_sweep("""
        [grid]
        "controller.theta_q2_deg" = [40.0, 200.0]
        [[cells]]
        "controller.kapa" = 1.0
        [populations.odd]
        user = { model = "telepathic" }
    """)
    with pytest.raises(InputError) as info:
        load_sweep(path)
    text = str(info.value)
    keys = [k for k, _ in info.value.problems]
    assert 'grid."controller.theta_q2_deg"' in keys and "(cell 1 (controller.theta_q2_deg = 200.0)" in text
    assert 'cells[0]."controller.kapa"' in keys and "unknown key" in text
    assert "populations.odd.user.model" in keys and "telepathic" in text
    assert keys.count("populations.odd.user.model") == 1  # the same problem of 3 cells, once


def test_value_types():
    assert value_type([None, None]) == "null"
    assert value_type([1, None, 2]) == "int64"
    assert value_type([1, 2.5]) == "float64"
    assert value_type([True, False]) == "bool"
    assert value_type(["a"]) == "string"
    assert value_type([[0, 0, 0]]) == "json" and value_type(["a", 1]) == "json"
