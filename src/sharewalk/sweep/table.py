"""The sweep's table: Parquet parts written as rows arrive, resumed, consolidated.

Layout of an output folder::

    parts/part-00000.parquet ...   rows as they arrive (a part every FLUSH_ROWS rows or
                                   FLUSH_SECONDS seconds; written to a temporary file and
                                   renamed, so that a part is whole or absent)
    sweep.json                     the sweep's definition digest (a resume must match it)
    sweep.parquet                  every row, once, ordered by run_id (at the end)
    summary.json                   counts, failures, per-cell means (at the end)

One row per run. Columns, in this order: ``run_id``, ``cell``, ``population``, ``seed``,
``strategy``, one per swept key (named by its dotted key), ``status`` (``ok`` /
``failed``), ``error`` (null or ``"Type: message"``), ``wall_time_s``, then every metric
flattened (``mode_fractions.user``): the core metrics first
(:data:`sharewalk.metrics.core.CORE_METRIC_KEYS`), then the others alphabetically. A
metric named like one of the first columns is renamed ``metric.<name>``.

Types are decided from the values (:func:`sharewalk.sweep.spec.value_type`): bool, int64,
float64 (null where a metric is None or not finite), string; lists and tables are stored
as their JSON text. Parts may disagree (a metric that was None in one part, an int in one
and a float in another): :func:`unify_types` settles each column (a column that is null
everywhere is float64, int64 with float64 is float64, anything else mixed is string).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

from .spec import SweepSpec, value_type

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd
    import pyarrow as pa

#: The first columns and their types.
BASE_COLUMNS = {"run_id": "string", "cell": "int64", "population": "string", "seed": "int64",
                "strategy": "string"}
#: The columns of the run's outcome, after the swept keys.
OUTCOME_COLUMNS = {"status": "string", "error": "string", "wall_time_s": "float64"}
#: A part is written after this many rows...
FLUSH_ROWS = 10
#: ... or when a row arrives this long [s] after the last part.
FLUSH_SECONDS = 5.0
#: The schema metadata key holding the swept keys (JSON list).
META_KEYS = b"sharewalk.sweep.keys"
PARTS = "parts"
TABLE = "sweep.parquet"


def arrow_type(kind: str) -> pa.DataType:
    """The pyarrow type of a column type name (``json`` is stored as string)."""
    import pyarrow as pa

    return {"null": pa.null(), "bool": pa.bool_(), "int64": pa.int64(), "float64": pa.float64(),
            "string": pa.string(), "json": pa.string()}[kind]


def compose_row(params: dict[str, Any], answer: dict[str, Any]) -> dict[str, Any]:
    """A table row from a run's columns (:meth:`SweepSpec.row_params`) and the worker's
    answer (:func:`sharewalk.sweep.worker.run_one`)."""
    row = dict(params)
    row.update(status=answer["status"], error=answer["error"], wall_time_s=float(answer["wall_time_s"]))
    for key, value in answer["metrics"].items():
        row[f"metric.{key}" if key in row else key] = value
    return row


def rows_table(rows: list[dict[str, Any]], keys: Iterable[str], key_types: dict[str, str]) -> pa.Table:
    """The Arrow table of some rows: fixed types for the first columns and the swept
    keys, the metrics' types from their values."""
    import pyarrow as pa

    keys = list(keys)
    names = list(BASE_COLUMNS) + keys + list(OUTCOME_COLUMNS)
    names += list(dict.fromkeys(k for r in rows for k in r if k not in set(names)))
    kinds = {**BASE_COLUMNS, **{k: key_types[k] for k in keys}, **OUTCOME_COLUMNS}
    arrays, fields = [], []
    for name in names:
        values = [r.get(name) for r in rows]
        kind = kinds.get(name) or value_type(values)
        if kind == "json":
            values = [None if v is None else (v if isinstance(v, str) else json.dumps(v, default=str)) for v in values]
        elif kind == "float64":
            values = [None if v is None else float(v) for v in values]
        typ = arrow_type("string" if kind == "null" and name in kinds else kind)
        arrays.append(pa.array(values, type=typ))
        fields.append(pa.field(name, typ))
    schema = pa.schema(fields, metadata={META_KEYS: json.dumps(keys).encode()})
    return pa.Table.from_arrays(arrays, schema=schema)


def _write_atomic(table: pa.Table, path: FsPath) -> None:
    import pyarrow.parquet as pq

    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


class PartWriter:
    """Rows buffered and written as Parquet parts; each run_id is written once.

    Parameters
    ----------
    out : pathlib.Path
        The output folder (its ``parts/`` is created).
    spec : SweepSpec
        For the swept keys and their types.
    done : iterable of str
        run_ids already in the parts (a resumed sweep): their rows are not written again.
    flush_rows, flush_seconds : int, float
        A part is written after ``flush_rows`` rows, or at a row arriving
        ``flush_seconds`` after the last part.
    """

    def __init__(self, out: FsPath, spec: SweepSpec, done: Iterable[str] = (), *, flush_rows: int = FLUSH_ROWS,
                 flush_seconds: float = FLUSH_SECONDS) -> None:
        self.parts = FsPath(out) / PARTS
        self.parts.mkdir(parents=True, exist_ok=True)
        self.spec = spec
        self.written = set(done)
        self.flush_rows, self.flush_seconds = flush_rows, flush_seconds
        self._buffer: list[dict[str, Any]] = []
        self._last = time.monotonic()
        self._next = next_part_index(self.parts)

    def add(self, row: dict[str, Any]) -> bool:
        """Buffer a row (False, and nothing done, if its run_id was written already)."""
        if row["run_id"] in self.written:
            return False
        self.written.add(row["run_id"])
        self._buffer.append(row)
        if len(self._buffer) >= self.flush_rows or time.monotonic() - self._last >= self.flush_seconds:
            self.flush()
        return True

    def flush(self) -> None:
        """Write the buffered rows as the next part (nothing if there are none)."""
        if self._buffer:
            table = rows_table(self._buffer, self.spec.keys, self.spec.key_types)
            _write_atomic(table, self.parts / f"part-{self._next:05d}.parquet")
            self._next += 1
            self._buffer = []
        self._last = time.monotonic()


def part_files(parts: FsPath) -> list[FsPath]:
    """The part files of a ``parts/`` folder, in order."""
    return sorted(FsPath(parts).glob("part-*.parquet")) if FsPath(parts).is_dir() else []


def next_part_index(parts: FsPath) -> int:
    files = part_files(parts)
    return int(files[-1].stem.split("-")[1]) + 1 if files else 0


def done_run_ids(out: FsPath) -> set[str]:
    """The run_ids in the parts of an output folder (ok or failed)."""
    import pyarrow.parquet as pq

    ids: set[str] = set()
    for f in part_files(FsPath(out) / PARTS):
        ids.update(pq.read_table(f, columns=["run_id"]).column("run_id").to_pylist())
    return ids


def unify_types(types: Iterable[pa.DataType]) -> pa.DataType:
    """One type for a column seen with ``types`` (see the module docstring)."""
    import pyarrow as pa

    kinds = {t for t in types if t != pa.null()}
    if not kinds:
        return pa.float64()
    if len(kinds) == 1:
        return kinds.pop()
    if kinds <= {pa.int64(), pa.float64()}:
        return pa.float64()
    return pa.string()


def _column_order(names: list[str], keys: list[str]) -> list[str]:
    from ..metrics.core import CORE_METRIC_KEYS

    first = [*BASE_COLUMNS, *keys, *OUTCOME_COLUMNS]
    metrics = [n for n in names if n not in first]
    core = [k for k in CORE_METRIC_KEYS if k in metrics]
    return [n for n in first if n in names] + core + sorted(set(metrics) - set(core))


def read_parts(out: FsPath) -> pa.Table:
    """Every row of the parts of an output folder: one per run_id (the first written),
    ordered by run_id, the types unified, the columns in the documented order."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables = [pq.read_table(f) for f in part_files(FsPath(out) / PARTS)]
    if not tables:
        raise FileNotFoundError(f"{out}: no parts of a sweep (no {PARTS}/part-*.parquet)")
    raw_keys = tables[0].schema.metadata.get(META_KEYS, b"[]") if tables[0].schema.metadata else b"[]"
    keys = json.loads(raw_keys)
    seen: dict[str, list[pa.DataType]] = {}
    for t in tables:
        for f in t.schema:
            seen.setdefault(f.name, []).append(f.type)
    names = _column_order(list(seen), keys)
    schema = pa.schema([pa.field(n, unify_types(seen[n])) for n in names],
                       metadata={META_KEYS: json.dumps(keys).encode()})
    cast = []
    for t in tables:
        cols = [t.column(n).cast(f.type) if n in t.column_names else pa.nulls(len(t), f.type)
                for n, f in zip(names, schema, strict=True)]
        cast.append(pa.Table.from_arrays(cols, schema=schema))
    table = pa.concat_tables(cast)
    ids = table.column("run_id").to_pylist()
    first: dict[str, int] = {}
    for i, run_id in enumerate(ids):
        first.setdefault(run_id, i)
    order = sorted(first, key=str)
    return table.take(pa.array([first[r] for r in order], type=pa.int64()))


def consolidate(out: FsPath) -> tuple[pa.Table, FsPath]:
    """Write ``sweep.parquet`` from the parts (see :func:`read_parts`); returns the table
    and the file."""
    table = read_parts(out)
    path = FsPath(out) / TABLE
    _write_atomic(table, path)
    return table, path


def read_sweep(out_or_file: str | FsPath) -> pd.DataFrame:
    """A sweep's table as a pandas DataFrame, ordered by run_id.

    Parameters
    ----------
    out_or_file : str or pathlib.Path
        A Parquet file (``sweep.parquet``), or an output folder: its ``sweep.parquet``
        or, for a sweep that did not finish, its parts.
    """
    import pyarrow.parquet as pq

    p = FsPath(out_or_file)
    if p.is_dir():
        table = pq.read_table(p / TABLE) if (p / TABLE).is_file() else read_parts(p)
    else:
        table = pq.read_table(p)
    return table.to_pandas()
