"""``sharewalk sweep`` through the command line's own entry point: bad sweep files exit 2
naming the key before anything runs (no output folder), a small sweep writes its table."""

import json

import pyarrow.parquet as pq
import pytest

from sharewalk.cli import main


@pytest.mark.parametrize("body, key", [
    ('seeds = [0]\nbogus = 1\n[grid]\n"controller.theta_q2_deg" = [30.0]\n', "bogus"),
    ('seeds = [0]\n[grid]\n"controller.theta_q2_deg" = []\n', "controller.theta_q2_deg"),
    ('seeds = ["zero"]\n[grid]\n"controller.theta_q2_deg" = [30.0]\n', "seeds"),
    ('seeds = [0]\n[grid]\n"controller.kapa" = [1.0]\n', "controller.kapa"),
])
def test_bad_sweep_files_exit_2_naming_the_key(write_sweep, tmp_path, capsys, body, key):
    out = tmp_path / "out"
    assert main(["sweep", str(write_sweep(body)), "--out", str(out), "--engine", "serial"]) == 2
    err = capsys.readouterr().err
    assert key in err and "sweep.toml" in err
    assert not out.exists()


@pytest.mark.slow
def test_a_sweep_from_the_command_line_writes_one_row_per_run(tiny, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", str(tiny), "--out", str(out), "--engine", "serial", "--json", "--no-plots"]) == 0
    doc = json.loads(capsys.readouterr().out)
    table = pq.read_table(out / "sweep.parquet")
    assert table.num_rows == 16 == len(set(table.column("run_id").to_pylist()))
    assert set(table.column("status").to_pylist()) == {"ok"}
    assert doc
