"""Parameter sweeps: ``sharewalk sweep SWEEP.toml`` and its Python API (issue 18).

A sweep file (:mod:`sharewalk.sweep.spec`) names a scenario and a grid or a list of cells
over its dotted keys, seeds and user populations; every run (cell, population, seed) is
simulated on a process pool, serially or on a Dask cluster (:mod:`sharewalk.sweep.engine`),
and its row (parameters, status, every metric) goes to one Parquet table written as rows
arrive, so that an interrupted sweep resumes where it stopped (:mod:`sharewalk.sweep.table`),
with summary figures (:mod:`sharewalk.sweep.plots`).

>>> spec = load_sweep("scenarios/sweeps/braking_thresholds.toml")   # doctest: +SKIP
>>> result = run_sweep(spec, "out/sweeps/braking", engine="process")  # doctest: +SKIP
>>> frame = read_sweep(result.out)                                     # doctest: +SKIP

Importing this package loads the standard library only: pyarrow, the simulator and
matplotlib are imported when used.
"""

from .engine import ENGINES, SweepAborted, SweepResult, run_sweep
from .spec import Cell, Run, SweepSpec, load_sweep, parse_sweep
from .table import read_sweep

__all__ = ["ENGINES", "Cell", "Run", "SweepAborted", "SweepResult", "SweepSpec", "load_sweep", "parse_sweep",
           "read_sweep", "run_sweep"]
