"""The result of a simulation: logged arrays, metrics, and what produced them."""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..geometry.path import Path
from ..metrics.core import compute_metrics

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["PLOT_KINDS", "Result", "compute_metrics"]

#: The figures :meth:`Result.plot` draws, with the function of :mod:`sharewalk.viz` that
#: draws each (module, name, whether it takes the result itself or a walker's log).
PLOT_KINDS: dict[str, tuple[str, str, str]] = {
    "trajectory": ("sharewalk.viz.plots", "plot_trajectory", "result"),
    "errors": ("sharewalk.viz.plots", "plot_errors", "result"),
    "wheels": ("sharewalk.viz.plots", "plot_wheel_speeds", "result"),
    "steering": ("sharewalk.viz.steering", "plot_steering", "walker"),
    "currents": ("sharewalk.viz.steering", "plot_currents", "walker"),
    "group": ("sharewalk.viz.group", "plot_group", "result"),
    "group_modes": ("sharewalk.viz.group", "plot_group_modes", "result"),
}


@dataclass
class Result:
    """Outcome of :func:`~sharewalk.simulate` / :func:`~sharewalk.sim.simulate_walkers`.

    Attributes
    ----------
    log : dict of (T, B) arrays
        Per-step columns: ``t`` [s], ``x``, ``y`` [m], ``theta`` [rad], ``v`` [m/s],
        ``omega`` [rad/s], ``s`` [m] (static closest point), ``l_y`` [m] (signed lateral
        error, static frame), ``distance`` [m], ``theta_tilde``, ``e_theta`` [rad],
        ``authority`` (robot's share, 0..1), ``active`` (1 while the walker runs),
        ``v_user``, ``omega_user`` (what the user did), hardware columns (``brake``,
        ``wheel_right``, ``phi``...), strategy signals ``ctrl.<name>`` (its dynamic-frame
        ``e_theta``, ``l_y``, hybrid states) and applied device commands ``act.<name>``.
        Empty (``{}``) for a run with ``keep_log=False`` (see :attr:`has_log`).
    metrics : dict
        Batch metrics (see :mod:`sharewalk.metrics.core`).
    per_walker : sequence of dict
        The same metrics for each walker: a
        :class:`~sharewalk.metrics.columns.WalkerMetrics` (kept as columns, one array
        per metric in ``per_walker.columns``; the dicts are built at the first read of
        one), or a list of dicts. Index it, iterate over it, ``len`` it as a list;
        ``list(result.per_walker)`` is a plain list (for ``json``).
    """

    log: dict[str, NDArray[np.float64]]
    metrics: dict[str, Any]
    per_walker: Sequence[dict[str, Any]]
    path: Path
    world: Any = None
    settings: Any = None
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def batch(self) -> int:
        """Number of walkers."""
        return self.log["t"].shape[1] if self.has_log else len(self.per_walker)

    @property
    def has_log(self) -> bool:
        """Whether the run kept its per-step log (false with ``keep_log=False``)."""
        return "t" in self.log

    def _need_log(self, what: str) -> None:
        if not self.has_log:
            raise ValueError(f"{what} needs the per-step log, which this run did not keep (keep_log=False); "
                             "simulate with keep_log=True, or pass a writer (sharewalk.sim.writers)")

    def walker(self, i: int = 0) -> dict[str, NDArray[np.float64]]:
        """The log of walker ``i`` as (T,) arrays, trimmed to the steps it was active."""
        self._need_log("Result.walker")
        mask = self.log["active"][:, i] > 0.5
        return {k: v[mask, i] for k, v in self.log.items()}

    def to_frame(self) -> Any:
        """The log as a pandas ``DataFrame`` in long format: one row per logged step and
        walker, row-major over (row, walker); the columns ``row`` (logged row index),
        ``walker`` (0..B-1), then every log column by its name (``t``, ``x``, ``y``...,
        ``ctrl.*``, ``act.*``), its dtype kept. The same table as ``log.parquet``
        (``sharewalk run --log-format parquet``).

        Needs pandas (the extra ``data``), imported here: ``ImportError`` without it. A
        run with ``keep_log=False`` has no log (``ValueError``).
        """
        self._need_log("Result.to_frame")
        try:
            import pandas as pd
        except ImportError as exc:
            raise ImportError('Result.to_frame needs pandas, from the optional extra \'data\': '
                              'pip install "sharewalk[data]"') from exc
        rows, walkers = self.log["t"].shape
        columns: dict[str, Any] = {"row": np.repeat(np.arange(rows, dtype=np.int64), walkers),
                                   "walker": np.tile(np.arange(walkers, dtype=np.int64), rows)}
        for name, values in self.log.items():
            if name in ("row", "walker"):
                raise ValueError(f"log column {name!r} clashes with an index column of the long format")
            a = np.asarray(values)
            if a.shape != (rows, walkers):
                raise ValueError(f"log column {name!r} has the shape {a.shape}, expected (T, B) = {(rows, walkers)}")
            columns[name] = a.reshape(-1)
        return pd.DataFrame(columns)

    def plot(self, kind: str = "trajectory", **kwargs: Any) -> Figure:
        """A matplotlib ``Figure`` of the run (without pyplot: display it in Jupyter or
        ``fig.savefig(...)``). ``kind``: ``"trajectory"`` (path, obstacles, trajectories
        coloured by who holds the authority), ``"errors"`` (``e_theta`` and ``l_y``
        against time, with the thresholds), ``"wheels"`` (rear wheel speeds, diff-drive
        walkers), ``"steering"`` and ``"currents"`` (front-steering walkers, of walker
        ``walker=0``), ``"group"`` and ``"group_modes"`` (group runs of chapter 9: the
        walkers coloured by mode with the centroid and the forces, the modes and speeds
        against time). ``kwargs`` go to the function of :mod:`sharewalk.viz` that draws it
        (:data:`PLOT_KINDS`), e.g. ``walkers=5`` or ``walker=2``.

        Needs matplotlib, imported here and not before: the simulation core never loads
        it. A run with ``keep_log=False`` has nothing to draw (``ValueError``).
        """
        if kind not in PLOT_KINDS:
            raise ValueError(f"unknown plot kind {kind!r}; expected one of {sorted(PLOT_KINDS)}")
        self._need_log(f"Result.plot({kind!r})")
        module, name, takes = PLOT_KINDS[kind]
        # the one reference of the core to the outer layer: by name and only when asked,
        # so that importing sharewalk.sim never imports sharewalk.viz nor matplotlib
        draw = getattr(importlib.import_module(module), name)
        if takes == "walker":
            i = int(kwargs.pop("walker", 0))
            label = self.info.get("strategy", "run")
            return draw({label: self.walker(i)}, **kwargs)
        return draw(self, **kwargs)
