"""Log writers: where the rows of a simulation's per-step log go.

:func:`~sharewalk.sim.simulate_walkers` builds one row every ``log_every`` steps, a dict
of ``(B,)`` float arrays by column name (``t``, ``x``, ``y``... see
:data:`LOG_COLUMNS` and :class:`~sharewalk.sim.result.Result`), and hands it to each of
its writers (``writers=[...]``), as JuPedSim hands its frames to a trajectory writer. A
writer is any object with the three methods of :class:`LogWriter`:

``begin(batch, capacity_rows, every)``
    once, before the first step: ``batch`` walkers, at most ``capacity_rows`` rows to
    come, one row every ``every`` simulation steps;
``write(row)``
    with each logged row. The arrays belong to the loop: copy what you keep. A column
    may first appear in a later row (a signal a part emits only from some step on):
    the earlier rows have no value for it (NaN in the built-in writers);
``end()``
    once, after the last row of a run that finished. A run that raises (an interrupt, an
    invalid part) does not call it: a writer never turns a partial run into output that
    looks complete.

Built-ins: :class:`MemoryWriter` keeps the log in memory as ``(T, B)`` arrays (it gives
``Result.log``), :class:`NpzWriter` streams it to an ``.npz`` file on disk with bounded
memory. ``sharewalk.metrics.core.LogStatistics`` is a writer too: it accumulates, row by
row, the statistics the core metrics need (the run with ``keep_log=False``).
"""

from __future__ import annotations

import os
import weakref
from collections.abc import Callable, Mapping
from pathlib import Path as FsPath
from typing import BinaryIO, Protocol, runtime_checkable

import numpy as np
from numpy.lib.format import write_array_header_1_0
from numpy.typing import DTypeLike, NDArray

FloatArray = NDArray[np.float64]

__all__ = ["LOG_COLUMNS", "LogWriter", "MemoryWriter", "NpzWriter"]

#: Columns every log has, even a run that stopped before its first step (then with zero
#: rows); see :class:`~sharewalk.sim.result.Result`.
LOG_COLUMNS = ("t", "x", "y", "theta", "v", "omega", "s", "l_y", "distance", "theta_tilde", "e_theta",
               "authority", "active", "v_user", "omega_user")


@runtime_checkable
class LogWriter(Protocol):
    """Receives the rows of a run's log (see the module docstring)."""

    def begin(self, batch: int, capacity_rows: int, every: int) -> None:
        """Before the first step: ``batch`` walkers, at most ``capacity_rows`` rows, one
        row every ``every`` steps."""

    def write(self, row: Mapping[str, FloatArray]) -> None:
        """One logged row: ``(B,)`` arrays by column (the loop's own: copy to keep)."""

    def end(self) -> None:
        """After the last row of a run that finished."""


class MemoryWriter:
    """The whole log in memory: preallocated ``(capacity_rows, B)`` float columns filled
    row by row (NaN where a row had no value), trimmed to the rows written by
    :meth:`arrays`. The default writer of :func:`~sharewalk.sim.simulate_walkers`, whose
    :meth:`arrays` is ``Result.log``; memory ``8 * capacity_rows * B`` bytes per column
    (4 with ``float32``).

    ``dtype`` is that of the stored float columns: ``float64`` (the default, what the
    loop computes) or ``float32`` (half the memory, for a log kept only to draw figures:
    about 7 significant digits, e.g. ``t`` to 2 us at 30 s; the metrics never come from
    it). A column whose values come as integers or bools stays ``float64`` whatever
    ``dtype``, so that every count below 2**53 stays exact.
    """

    #: The float dtypes a MemoryWriter stores.
    DTYPES = (np.dtype(np.float64), np.dtype(np.float32))

    def __init__(self, dtype: DTypeLike = np.float64) -> None:
        self.dtype = np.dtype(dtype)
        if self.dtype not in self.DTYPES:
            raise ValueError(f"MemoryWriter dtype {self.dtype}: expected float64 or float32")
        self.batch = 0
        self.capacity = 0
        self.every = 1
        self.cols: dict[str, NDArray[np.floating]] = {}
        self.n = 0

    def begin(self, batch: int, capacity_rows: int, every: int) -> None:
        self.batch, self.capacity, self.every = int(batch), int(capacity_rows), int(every)
        self.cols = {}
        self.n = 0

    def _column_dtype(self, val: object) -> np.dtype:
        if self.dtype == np.float64:
            return self.dtype
        kind = val.dtype.kind if isinstance(val, np.ndarray | np.generic) else np.asarray(val).dtype.kind
        return self.dtype if kind in "fc" else np.dtype(np.float64)  # integer or bool values: exact in float64

    def write(self, row: Mapping[str, FloatArray]) -> None:
        for key, val in row.items():
            col = self.cols.get(key)
            if col is None:
                col = self.cols[key] = np.full((self.capacity, self.batch), np.nan, dtype=self._column_dtype(val))
            col[self.n] = val
        self.n += 1

    def end(self) -> None:
        pass

    def arrays(self) -> dict[str, NDArray[np.floating]]:
        """The log: ``(T, B)`` arrays (views of the columns) for the ``T`` rows written;
        the :data:`LOG_COLUMNS` are there (empty) even when no row was."""
        out = {k: np.empty((0, self.batch), dtype=self.dtype) for k in LOG_COLUMNS}  # an empty run still has its columns
        out.update({k: v[: self.n] for k, v in self.cols.items()})
        return out


class NpzWriter:
    """Streams the log to ``path``, an ``.npz`` file that plain ``numpy.load`` reads:
    ``np.load(path)["x"]`` is the ``(T, B)`` column ``x``, as ``Result.log["x"]``.

    During the run each column is a raw little-endian float64 file in a folder
    ``<name>.*.parts`` next to ``path``, to which each row is appended (``B`` values), so
    the writer holds no more than a file buffer per column whatever the run's length: the
    rows go through the operating system's page cache to disk, and the process's memory
    (resident set included, unlike a memory map of the columns) does not grow. At
    :meth:`end` each column becomes one ``<column>.npy`` member of the ``.npz`` (a ``.npy``
    header for its ``(T, B)`` shape, then its file copied in 16 MiB chunks; deflated
    when ``compress``, as :func:`numpy.savez_compressed`, else stored as
    :func:`numpy.savez`), the file is moved into place at once and the parts are removed:
    the disk briefly holds the log twice. A run that fails leaves no ``.npz`` (its parts
    are removed when the writer is garbage-collected, or at exit).
    """

    #: Bytes copied at once when the columns are packed.
    CHUNK = 16 * 1024**2

    def __init__(self, path: str | os.PathLike[str], *, compress: bool = False) -> None:
        self.path = FsPath(path)
        self.compress = bool(compress)
        self.batch = 0
        self.capacity = 0
        self.every = 1
        self.n = 0
        self._cols: dict[str, BinaryIO] = {}
        self._dir: FsPath | None = None
        self._cleanup: weakref.finalize | None = None

    def begin(self, batch: int, capacity_rows: int, every: int) -> None:
        import shutil  # here, not at import: sharewalk.sim stays light (and so do tempfile, zipfile)
        import tempfile

        self._discard()
        self.batch, self.capacity, self.every = int(batch), int(capacity_rows), int(every)
        self.n = 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._dir = FsPath(tempfile.mkdtemp(prefix=f"{self.path.name}.", suffix=".parts", dir=self.path.parent))
        self._cols = {}
        self._cleanup = weakref.finalize(self, _remove_parts, self._cols, str(self._dir), shutil.rmtree)
        self._nan_row = np.full(self.batch, np.nan, dtype="<f8").tobytes()

    def write(self, row: Mapping[str, FloatArray]) -> None:
        if self._dir is None:
            raise RuntimeError("NpzWriter.write before begin")
        for key, val in row.items():
            fh = self._cols.get(key)
            if fh is None:
                fh = self._new_column(key)
            fh.write(np.broadcast_to(np.asarray(val, dtype="<f8"), (self.batch,)).tobytes())
        if len(row) < len(self._cols):  # a column this row does not have
            for key in self._cols.keys() - row.keys():
                self._cols[key].write(self._nan_row)
        self.n += 1

    def end(self) -> None:
        import shutil
        import zipfile

        if self._dir is None:
            raise RuntimeError("NpzWriter.end before begin")
        tmp = self._dir / "log.npz"
        method = zipfile.ZIP_DEFLATED if self.compress else zipfile.ZIP_STORED
        with zipfile.ZipFile(tmp, "w", compression=method, allowZip64=True) as zf:
            for key in LOG_COLUMNS:  # an empty run still has its columns (no rows), as MemoryWriter.arrays
                if key not in self._cols:
                    with zf.open(key + ".npy", "w", force_zip64=True) as member:
                        write_array_header_1_0(member, self._header(0))
            for key, fh in self._cols.items():
                fh.flush()
                with zf.open(key + ".npy", "w", force_zip64=True) as member, open(fh.name, "rb") as raw:
                    write_array_header_1_0(member, self._header(self.n))
                    shutil.copyfileobj(raw, member, self.CHUNK)
        os.replace(tmp, self.path)
        self._discard()

    def _header(self, rows: int) -> dict[str, object]:
        return {"descr": "<f8", "fortran_order": False, "shape": (rows, self.batch)}

    def _new_column(self, key: str) -> BinaryIO:
        assert self._dir is not None
        fh = self._cols[key] = open(self._dir / f"col{len(self._cols)}.f8", "wb")  # closed in _discard
        for _ in range(self.n):  # rows written before the column appeared
            fh.write(self._nan_row)
        return fh

    def _discard(self) -> None:
        if self._cleanup is not None:
            self._cleanup()  # closes the column files and removes the parts folder
        self._cols = {}
        self._dir, self._cleanup = None, None


def _remove_parts(files: dict[str, BinaryIO], folder: str, rmtree: Callable[..., None]) -> None:
    """Close the column files of an :class:`NpzWriter` and remove its parts folder (at
    :meth:`~NpzWriter.end`, or when a writer whose run failed is garbage-collected)."""
    for fh in files.values():
        fh.close()
    rmtree(folder, ignore_errors=True)
