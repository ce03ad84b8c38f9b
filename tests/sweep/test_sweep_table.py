"""The sweep's Parquet parts: types decided from the values, unified across parts."""

import pandas  # noqa: F401  (pyarrow imports it at its first conversion: at collection, not in a test)
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from sharewalk.metrics.core import CORE_METRIC_KEYS
from sharewalk.sweep.table import read_parts, rows_table, unify_types


def row(run_id, **metrics):
    return {"run_id": run_id, "cell": 0, "population": "base", "seed": 0, "strategy": "none", "k.x": 1.5,
            "status": "ok", "error": None, "wall_time_s": 0.1, **metrics}


def test_parts_disagreeing_on_types_are_unified(tmp_path):
    parts = tmp_path / "parts"
    parts.mkdir()
    first = rows_table([row("c001-base-s0000", m=1, n=None, b=True, x=3, pose=[0, 1]),
                        row("c000-base-s0000", m=2, n=None, b=False, x=4, pose=None)], ["k.x"], {"k.x": "float64"})
    assert first.schema.field("n").type == pa.null() and first.schema.field("pose").type == pa.string()
    second = rows_table([row("c002-base-s0000", m=2.5, b=True, x="three", extra={"a": 1}),
                         row("c001-base-s0000", m=99, b=True, x=5)], ["k.x"], {"k.x": "float64"})  # a duplicate
    pq.write_table(first, parts / "part-00000.parquet")
    pq.write_table(second, parts / "part-00001.parquet")
    table = read_parts(tmp_path)
    types = {f.name: f.type for f in table.schema}
    assert types["m"] == pa.float64() and types["n"] == pa.float64() and types["b"] == pa.bool_()
    assert types["x"] == pa.string() and types["cell"] == pa.int64() and types["error"] == pa.string()
    assert table.column("run_id").to_pylist() == ["c000-base-s0000", "c001-base-s0000", "c002-base-s0000"]
    assert table.column("m").to_pylist() == [2.0, 1.0, 2.5]  # the first row written of c001 is kept
    assert table.column("x").to_pylist() == ["4", "3", "three"]
    assert table.column("pose").to_pylist() == [None, "[0, 1]", None]
    assert table.column_names[:9] == ["run_id", "cell", "population", "seed", "strategy", "k.x", "status", "error",
                                      "wall_time_s"]
    assert "m" in table.column_names and not set(table.column_names) & set(CORE_METRIC_KEYS)


def test_unify_types():
    assert unify_types([pa.null(), pa.null()]) == pa.float64()
    assert unify_types([pa.int64(), pa.null(), pa.float64()]) == pa.float64()
    assert unify_types([pa.bool_(), pa.int64()]) == pa.string()


def test_no_parts_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="no parts"):
        read_parts(tmp_path)
