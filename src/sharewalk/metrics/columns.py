"""Per-walker metrics as columns: one array per metric over the walkers of a batch.

The metrics of a batch are computed as columns (:class:`Column`: the values of every
walker and where they exist), aggregated from the columns, and turned into the
per-walker dicts of ``Result.per_walker`` only when these are read
(:class:`WalkerMetrics`): ten thousand walkers cost a few array operations per metric,
not ten thousand dicts built and read back.

A column's dtype is the Python type of the per-walker value: ``float64`` gives floats,
``int64`` ints, ``bool`` bools; where ``valid`` is false the per-walker value is ``None``
(JSON null). The aggregation helpers (:func:`mean`, :func:`largest`, :func:`total`...)
give exactly what the same reduction over the per-walker values gives (``np.mean`` of the
values that exist, the builtins ``max``/``min``/``sum`` over them).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from typing import Any, NamedTuple, overload

import numpy as np
from numpy.typing import NDArray

__all__ = ["Column", "WalkerMetrics", "columns_from_rows", "largest", "mean", "ratio", "smallest", "total"]


class Column(NamedTuple):
    """One metric of every walker of a batch: ``values`` (B,) and ``valid`` (B,) bool,
    where the value exists (the per-walker value is ``None`` elsewhere), or ``None`` when
    it exists for every walker."""

    values: NDArray[Any]
    valid: NDArray[np.bool_] | None = None

    def tolist(self) -> list[Any]:
        """The per-walker values (Python floats, ints or bools, ``None`` where invalid)."""
        if self.valid is None:
            return self.values.tolist()
        values = self.values.astype(object)  # Python floats, ints, bools
        values[~self.valid] = None
        return values.tolist()

    def present(self) -> NDArray[Any]:
        """The values that exist, in walker order."""
        return self.values if self.valid is None else self.values[self.valid]

    def item(self, i: int) -> Any:
        """The value of walker ``i`` (a Python scalar, or ``None``)."""
        if self.valid is not None and not self.valid[i]:
            return None
        v = self.values[i]
        return v.item() if isinstance(v, np.generic) else v


def optional(values: NDArray[Any], valid: NDArray[np.bool_]) -> Column:
    """A column whose values exist where ``valid`` (``valid`` is dropped when all true)."""
    valid = np.asarray(valid, dtype=bool)
    return Column(values, None if valid.all() else valid)


def ratio(num: NDArray[Any], den: NDArray[Any], default: float = 0.0) -> NDArray[np.float64]:
    """``num / den`` where ``den`` is non-zero, else ``default`` (the per-walker
    ``num / den if den else default``), without a division by zero."""
    nonzero = den != 0
    return np.where(nonzero, np.true_divide(num, np.where(nonzero, den, 1)), default)


# ---------------------------------------------------------------- aggregation
def mean(col: Column | None) -> float | None:
    """``np.mean`` of the values that exist, ``None`` without any (or without a column)."""
    if col is None:
        return None
    v = col.present()
    return float(np.mean(v)) if len(v) else None


def largest(col: Column | None) -> float | None:
    """The largest value that exists (the builtin ``max``), ``None`` without any."""
    if col is None:
        return None
    v = col.present()
    return float(max(v.tolist())) if len(v) else None


def smallest(col: Column | None) -> float | None:
    """The smallest value that exists (the builtin ``min``), ``None`` without any."""
    if col is None:
        return None
    v = col.present()
    return float(min(v.tolist())) if len(v) else None


def total(col: Column | None) -> Any:
    """The sum of the values that exist, as the builtin ``sum`` of the per-walker values
    gives it (exact for counts; floats added one after the other); 0 without a column."""
    if col is None:
        return 0
    v = col.present()
    if v.dtype.kind in "biu":
        return int(v.sum())
    return sum(v.tolist())


# ---------------------------------------------------------------- rows <-> columns
def columns_from_rows(rows: Sequence[Mapping[str, Any]]) -> dict[str, Column]:
    """The columns of per-walker dicts (a key missing from a dict counts as ``None``)."""
    keys: dict[str, None] = {}
    for row in rows:
        keys.update(dict.fromkeys(row))
    out: dict[str, Column] = {}
    for key in keys:
        values = [row.get(key) for row in rows]
        valid = np.array([v is not None for v in values], dtype=bool)
        present = [v for v in values if v is not None]
        arr = np.array(present) if present else np.zeros(0)
        if arr.ndim != 1 or len(arr) != len(present):  # not scalars: keep the objects
            arr = np.empty(len(present), dtype=object)
            arr[:] = present
        full = np.zeros(len(values), dtype=arr.dtype)
        full[valid] = arr
        out[key] = Column(full, None if valid.all() else valid)
    return out


def rows_from_columns(columns: Mapping[str, Column], batch: int) -> list[dict[str, Any]]:
    """The per-walker dicts of ``columns`` (one ``tolist`` per column)."""
    keys = list(columns)
    lists = [col.tolist() for col in columns.values()]
    if not keys:
        return [{} for _ in range(batch)]
    return [dict(zip(keys, row)) for row in zip(*lists)]  # noqa: B905 (the columns have the same length)


class WalkerMetrics(Sequence[dict[str, Any]]):
    """The per-walker metrics of a batch (``Result.per_walker``): a sequence of dicts, one
    per walker, kept as columns (:attr:`columns`) and turned into dicts at the first read
    of an element (then kept: changes made to the dicts stay). Compares equal to a list of
    the same dicts; ``list(m)`` or :meth:`rows` is a plain list (e.g. for ``json``)."""

    def __init__(self, columns: Mapping[str, Column], batch: int, rows: list[dict[str, Any]] | None = None) -> None:
        self._columns = dict(columns)
        self._batch = int(batch)
        self._rows = rows

    @classmethod
    def from_rows(cls, rows: Sequence[Mapping[str, Any]]) -> WalkerMetrics:
        """The metrics of per-walker dicts (kept as they are)."""
        return cls(columns_from_rows(rows), len(rows), [r if isinstance(r, dict) else dict(r) for r in rows])

    @property
    def built(self) -> bool:
        """Whether the dicts were built (they may have changed since: :attr:`columns` are
        the metrics as computed)."""
        return self._rows is not None

    @property
    def columns(self) -> Mapping[str, Column]:
        """The metrics as computed, by key (changes made later to the dicts are not here)."""
        return self._columns

    def column(self, key: str) -> list[Any]:
        """The values of metric ``key`` for every walker (``None`` where it has none)."""
        if self._rows is not None:
            return [row.get(key) for row in self._rows]
        return self._columns[key].tolist()

    def add(self, columns: Mapping[str, Column | NDArray[Any]]) -> None:
        """Add (or replace) metrics given as columns or (B,) arrays, in the dicts too."""
        new = {k: v if isinstance(v, Column) else Column(np.array(v)) for k, v in columns.items()}
        for key, col in new.items():
            if len(col.values) != self._batch:
                raise ValueError(f"column {key!r} has {len(col.values)} values for {self._batch} walkers")
        self._columns.update(new)
        if self._rows is not None:
            for row, extra in zip(self._rows, rows_from_columns(new, self._batch), strict=True):
                row.update(extra)

    def rows(self) -> list[dict[str, Any]]:
        """The per-walker dicts (built once)."""
        if self._rows is None:
            self._rows = rows_from_columns(self._columns, self._batch)
        return self._rows

    def row(self, i: int) -> dict[str, Any]:
        """The dict of walker ``i`` (without building the others' when not built yet)."""
        if self._rows is not None:
            return self._rows[i]
        if not -self._batch <= i < self._batch:
            raise IndexError(i)
        return {k: col.item(i) for k, col in self._columns.items()}

    def __len__(self) -> int:
        return self._batch

    @overload
    def __getitem__(self, i: int) -> dict[str, Any]: ...

    @overload
    def __getitem__(self, i: slice) -> list[dict[str, Any]]: ...

    def __getitem__(self, i: int | slice) -> dict[str, Any] | list[dict[str, Any]]:
        return self.rows()[i]

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return iter(self.rows())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, WalkerMetrics | list | tuple):
            return self.rows() == list(other)
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"WalkerMetrics({self.rows()!r})"
