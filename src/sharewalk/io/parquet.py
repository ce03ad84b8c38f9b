"""Parquet files (pyarrow, the optional extra ``data``): run logs in long format and
experiment tables with their units.

``log.parquet`` holds one row per logged step and walker, row-major over (row, walker):
the columns ``row`` (logged row index), ``walker`` (0..B-1), then every column of the
log (``t``, ``x``, ``y``..., ``ctrl.*``, ``act.*``), as :meth:`Result.to_frame
<sharewalk.sim.result.Result.to_frame>` gives it. Any Parquet reader opens it, e.g.
``duckdb.sql("select walker, max(distance) from 'log.parquet' group by walker")``;
:func:`read_log` turns it back into the ``(T, B)`` arrays of ``result.log``.

``table.parquet`` (:func:`write_table`) holds an experiment's table with typed columns,
the unit of each in its Arrow field's metadata under ``unit``.

pyarrow is imported when a function here is called, never at import: without it
:func:`require_pyarrow` raises an ``ImportError`` naming the extra to install.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path as FsPath
from typing import Any

import numpy as np

#: How to install what this module needs.
INSTALL_HINT = 'pip install "sharewalk[data]"'
#: The two index columns of a log in long format, before the log's own columns.
INDEX_COLUMNS = ("row", "walker")


def have_pyarrow() -> bool:
    """Whether pyarrow can be imported."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def require_pyarrow(what: str = "Parquet files") -> Any:
    """The ``pyarrow`` module, or an ``ImportError`` saying how to install it."""
    try:
        import pyarrow
    except ImportError as exc:
        raise ImportError(f"{what} need pyarrow, from the optional extra 'data': {INSTALL_HINT}") from exc
    return pyarrow


def long_columns(log: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The ``(T, B)`` arrays of ``log`` as flat columns in long format: ``row``,
    ``walker`` (int64), then each log column raveled row-major (its dtype kept)."""
    if "t" not in log:
        raise ValueError("the log has no 't' column: nothing to write (a run with keep_log=False keeps no log)")
    rows, walkers = np.shape(log["t"])
    out = {"row": np.repeat(np.arange(rows, dtype=np.int64), walkers),
           "walker": np.tile(np.arange(walkers, dtype=np.int64), rows)}
    for name, values in log.items():
        if name in INDEX_COLUMNS:
            raise ValueError(f"log column {name!r} clashes with an index column of the long format")
        a = np.asarray(values)
        if a.shape != (rows, walkers):
            raise ValueError(f"log column {name!r} has the shape {a.shape}, expected (T, B) = {(rows, walkers)}")
        out[name] = a.reshape(-1)
    return out


def write_log(path: str | FsPath, log: Mapping[str, np.ndarray]) -> FsPath:
    """Write the ``(T, B)`` log of a run to ``path`` as Parquet in long format (module
    docstring); returns the path."""
    pa = require_pyarrow("Parquet logs")
    import pyarrow.parquet as pq

    columns = long_columns(log)
    table = pa.table({name: pa.array(values) for name, values in columns.items()})
    path = FsPath(path)
    pq.write_table(table, path)
    return path


def read_log(path: str | FsPath) -> dict[str, np.ndarray]:
    """Read a ``log.parquet`` of :func:`write_log` back into ``(T, B)`` arrays."""
    require_pyarrow("Parquet logs")
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    names = table.column_names
    if tuple(names[:2]) != INDEX_COLUMNS:
        raise ValueError(f"{path}: not a sharewalk log in long format (its first columns are {names[:2]}, "
                         f"expected {list(INDEX_COLUMNS)})")
    row = table.column("row").to_numpy()
    walker = table.column("walker").to_numpy()
    rows = int(row.max()) + 1 if len(row) else 0
    walkers = int(walker.max()) + 1 if len(walker) else 0
    if len(row) != rows * walkers or not (np.array_equal(row, np.repeat(np.arange(rows), walkers))
                                          and np.array_equal(walker, np.tile(np.arange(walkers), rows))):
        raise ValueError(f"{path}: the rows are not one per logged step and walker, row-major over (row, walker)")
    return {name: table.column(name).to_numpy().reshape(rows, walkers) for name in names[2:]}


def write_table(path: str | FsPath, rows: Sequence[Mapping[str, Any]], columns: Sequence[str],
                units: Mapping[str, str]) -> FsPath:
    """Write the table ``rows`` (``columns`` of it, in order) to ``path`` as Parquet: a
    typed column each (a column of mixed kinds, such as numbers and text, as text), the
    unit of each in its field's metadata under ``unit``; returns the path."""
    pa = require_pyarrow("Parquet tables")
    import pyarrow.parquet as pq

    arrays, fields = [], []
    for name in columns:
        values = [r.get(name) for r in rows]
        try:
            array = pa.array(values)
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            array = pa.array([None if v is None else str(v) for v in values], type=pa.string())
        arrays.append(array)
        fields.append(pa.field(name, array.type, metadata={"unit": units.get(name, "")}))
    table = pa.Table.from_arrays(arrays, schema=pa.schema(fields))
    path = FsPath(path)
    pq.write_table(table, path)
    return path
