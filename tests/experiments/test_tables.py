"""The experiments' tables: snake_case column names ending in their unit, units in every
output file, Markdown whose pipes are escaped (issue 18 item 3). No experiment is run:
the columns are registered with each experiment."""

import csv
import json
import re
import sys

import duckdb
import pandas as pd
import pytest
import rich.table  # noqa: F401  (imported at collection, as sharewalk.sim.config: the CLI's list then costs its work only)

import sharewalk.sim.config  # noqa: F401
from sharewalk.experiments import EXPERIMENTS, ExperimentResult, write_experiment
from sharewalk.experiments.base import UNIT_SUFFIXES, column_unit, markdown_table, std_column

NAME = re.compile(r"^[a-z][a-z0-9_]*$")


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_registered_columns_are_snake_case(name):
    columns = EXPERIMENTS[name].columns
    assert columns, f"{name} registers no columns"
    assert len(set(columns)) == len(columns), f"{name}: a column twice"
    bad = [c for c in columns if not NAME.match(c)]
    assert not bad, f"{name}: not snake_case: {bad}"


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_no_unit_left_in_words(name):
    """A standard deviation puts the unit last: ``..._std_s``, never ``..._s_std``
    (``std_abs_l_y_m`` is Table 5.3's own name, "std |l_y|")."""
    for c in EXPERIMENTS[name].columns:
        parts = c.split("_")
        if "std" in parts[1:-1]:  # a std column: only its unit may follow it
            assert parts.index("std", 1) == len(parts) - 2 and column_unit(c), c
        if parts[-1] == "std":
            assert not column_unit("_".join(parts[:-1])), c


def test_units_from_the_suffix():
    assert column_unit("braking_time_std_s") == "s"
    assert column_unit("theta_q2_deg") == "deg"
    assert column_unit("mean_abs_l_y_m") == "m"
    assert column_unit("v_user_estimate_rmse_mps") == "m/s"
    assert column_unit("omega_radps") == "rad/s"
    assert column_unit("frequency_hz") == "Hz"
    assert column_unit("robot_percent") == "%"
    assert column_unit("i_c_a2") == "A^-2"
    assert column_unit("braking_actions") == column_unit("braking_actions_std") == ""
    assert column_unit("m") == column_unit("s") == ""  # a bare name is no suffix
    assert set(UNIT_SUFFIXES.values()) >= {"m", "s", "deg", "m/s", "rad/s", "Hz", "%"}
    assert std_column("braking_time_s") == "braking_time_std_s"
    assert std_column("braking_actions") == "braking_actions_std"
    assert std_column("brakes_active_percent") == "brakes_active_std_percent"


def test_result_units_default_to_the_suffix_and_can_be_overridden():
    res = ExperimentResult("x", "X", [], ["t_s", "count", "v_dot_mean"], units={"v_dot_mean": "m^2/s"})
    assert res.units == {"t_s": "s", "count": "", "v_dot_mean": "m^2/s"}


def split_cells(line: str) -> list[str]:
    """The cells of a Markdown table line: split on the pipes that are not escaped."""
    inner = line.strip()[1:-1]
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", inner)]


def test_markdown_escapes_pipes_in_header_and_body():
    rows = [{"case": "a|b", "width_m": 1.5, "note": "x | y | z"}]
    text = markdown_table(rows, ["case", "width_m", "note"], {"note": "a|u"})
    header, rule, body = text.splitlines()
    assert split_cells(header) == ["case", "width_m [m]", "note [a|u]"]
    assert split_cells(body) == ["a|b", "1.5", "x | y | z"]
    assert rule == "|---|---|---|"
    assert "a\\|b" in body


@pytest.fixture()
def table():
    rows = [{"case": "ideal", "delay_s": 0.0, "braking_actions": 3, "mean_abs_l_m": 0.12, "side": None,
             "extra": "not a column"},
            {"case": "a|b", "delay_s": 0.1, "braking_actions": 5, "mean_abs_l_m": 0.25, "side": "left"}]
    return ExperimentResult("demo-table", "A table", rows, ["case", "delay_s", "braking_actions", "mean_abs_l_m", "side"],
                            {"claim": True}, units={"side": "-"})


def test_write_experiment_units_in_every_file(table, tmp_path):
    files = write_experiment(table, tmp_path)
    assert [f.name for f in files] == ["table.csv", "table.md", "summary.json", "table.parquet"]
    with open(tmp_path / "table.csv", newline="", encoding="utf-8") as f:
        lines = list(csv.reader(f))
    assert lines[0] == table.columns
    assert lines[1] == ["", "s", "", "m", "-"]  # the second header row: the units
    assert lines[3][0] == "a|b"
    frame = pd.read_csv(tmp_path / "table.csv", header=[0, 1])
    assert [name for name, _ in frame.columns] == table.columns
    assert frame[("delay_s", "s")].tolist() == [0.0, 0.1]
    md = (tmp_path / "table.md").read_text(encoding="utf-8").splitlines()
    assert split_cells(md[2]) == ["case", "delay_s [s]", "braking_actions", "mean_abs_l_m [m]", "side [-]"]
    assert split_cells(md[5])[0] == "a|b" and len(split_cells(md[5])) == 5
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["units"] == {"case": "", "delay_s": "s", "braking_actions": "", "mean_abs_l_m": "m", "side": "-"}
    assert summary["rows"][1]["braking_actions"] == 5 and summary["claim"] is True


def test_table_parquet_is_typed_with_units(table, tmp_path):
    import pyarrow.parquet as pq

    write_experiment(table, tmp_path)
    schema = pq.read_schema(tmp_path / "table.parquet")
    assert schema.names == table.columns
    assert {f.name: f.metadata[b"unit"].decode() for f in schema} == table.units
    assert str(schema.field("delay_s").type) == "double" and str(schema.field("braking_actions").type) == "int64"
    path = tmp_path / "table.parquet"  # "case" is an SQL keyword: quoted
    rows = duckdb.sql(f"""select "case", braking_actions, side from read_parquet('{path}')""").fetchall()
    assert rows == [("ideal", 3, None), ("a|b", 5, "left")]


def test_no_parquet_table_without_pyarrow(table, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow fails
    files = write_experiment(table, tmp_path)
    assert [f.name for f in files] == ["table.csv", "table.md", "summary.json"]
    assert not (tmp_path / "table.parquet").exists()


def test_the_list_gives_each_experiments_columns_and_units(capsys):
    from sharewalk.cli import main

    assert main(["experiment", "--list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert set(listed) == set(EXPERIMENTS)
    for name, exp in EXPERIMENTS.items():
        assert listed[name]["columns"] == {c: column_unit(c) for c in exp.columns}
    assert listed["braking-thresholds"]["columns"]["braking_time_std_s"] == "s"


def test_an_experiments_documents_are_written_beside_its_table(tmp_path):
    result = ExperimentResult("docs", "t", [{"a_m": 1.0}], ["a_m"], documents={"table10_1.md": "| a |\n"})
    files = write_experiment(result, tmp_path)
    assert tmp_path / "table10_1.md" in files and (tmp_path / "table10_1.md").read_text() == "| a |\n"
    bad = ExperimentResult("docs", "t", [{"a_m": 1.0}], ["a_m"], documents={"../escape.md": "x"})
    with pytest.raises(ValueError, match="plain file name"):
        write_experiment(bad, tmp_path / "bad")
    assert not (tmp_path / "escape.md").exists()
