"""``sharewalk run --log-format parquet`` and ``sharewalk.io.parquet`` (issue 18 item 4):
the log in long format, read back by an independent Parquet reader (duckdb) and by
``load_log``."""

import os
import subprocess
import sys

import duckdb
import numpy as np
import pytest

from helpers import SMALL_SCENARIO
from sharewalk.cli import main
from sharewalk.io.outputs import load_log
from sharewalk.io.parquet import read_log, write_log

#: The shared small scenario, three walkers.
SCENARIO = SMALL_SCENARIO.format(localization="").replace("batch = 2", "batch = 3")


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    """The same run written as log.npz and as log.parquet (to the default folders, out/<name>:
    with --json and no --out no figure is drawn)."""
    root = tmp_path_factory.mktemp("runs")
    here = os.getcwd()
    os.chdir(root)
    try:
        for fmt in ("npz", "parquet"):
            scenario = root / f"{fmt}.toml"
            scenario.write_text(SCENARIO)
            assert main(["run", str(scenario), "--json", "--log-format", fmt]) == 0
    finally:
        os.chdir(here)
    return root / "out"


@pytest.mark.slow
def test_parquet_log_read_by_duckdb(both, capsys):
    path = both / "parquet" / "log.parquet"
    assert sorted(p.name for p in (both / "parquet").iterdir()) == ["log.parquet", "metrics.json", "run.json"]
    npz = np.load(both / "npz" / "log.npz")
    rows, walkers = npz["t"].shape
    assert walkers == 3
    rel = duckdb.sql(f"select * from read_parquet('{path}')")
    assert rel.columns == ["row", "walker", *npz.files]
    assert duckdb.sql(f"select count(*) from read_parquet('{path}')").fetchall() == [(rows * walkers,)]
    data = duckdb.sql(f"select * from read_parquet('{path}') order by row, walker").fetchnumpy()
    np.testing.assert_array_equal(data["row"], np.repeat(np.arange(rows), walkers))
    np.testing.assert_array_equal(data["walker"], np.tile(np.arange(walkers), rows))
    for name in npz.files:
        np.testing.assert_array_equal(np.asarray(data[name], dtype=npz[name].dtype), npz[name].reshape(-1),
                                      err_msg=name)
    last = duckdb.sql(f"select x from read_parquet('{path}') where row = {rows - 1} and walker = 2").fetchall()
    assert last == [(npz["x"][rows - 1, 2],)]


@pytest.mark.slow
def test_load_log_reads_both_formats(both):
    a, b = load_log(both / "npz" / "log.npz"), load_log(both / "parquet" / "log.parquet")
    assert list(a) == list(b)
    for name in a:
        assert a[name].shape == b[name].shape and a[name].dtype == b[name].dtype, name
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_write_and_read_a_log(tmp_path):
    log = {"t": np.arange(6.0).reshape(3, 2), "x": np.full((3, 2), np.nan), "est.q": np.ones((3, 2), np.float32)}
    back = read_log(write_log(tmp_path / "log.parquet", log))
    assert list(back) == list(log)
    for name in log:
        assert back[name].dtype == log[name].dtype
        np.testing.assert_array_equal(back[name], log[name])
    with pytest.raises(ValueError, match="shape"):
        write_log(tmp_path / "bad.parquet", {"t": np.zeros((3, 2)), "x": np.zeros(3)})
    with pytest.raises(ValueError, match="keep_log"):
        write_log(tmp_path / "none.parquet", {})


def test_parquet_without_pyarrow_exits_2_naming_the_extra(tmp_path, capsys, monkeypatch):
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO)
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow fails
    assert main(["run", str(scenario), "--out", str(tmp_path / "o"), "--log-format", "parquet"]) == 2
    err = " ".join(capsys.readouterr().err.split())  # the console wraps long lines
    assert "--log-format parquet" in err and 'pip install "sharewalk[data]"' in err
    assert not (tmp_path / "o").exists()  # refused before the run


def test_unknown_log_format_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", str(tmp_path / "s.toml"), "--log-format", "csv"])
    assert exc.value.code == 2 and "--log-format" in capsys.readouterr().err


@pytest.mark.slow
def test_no_pyarrow_nor_pandas_at_import_time():
    code = ("import sys\n"
            "import sharewalk, sharewalk.sim, sharewalk.sim.result, sharewalk.io, sharewalk.io.parquet, sharewalk.cli\n"
            "import sharewalk.experiments\n"
            "assert not {'pyarrow', 'pandas'} & set(sys.modules), sorted({'pyarrow', 'pandas'} & set(sys.modules))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
