"""The result of a simulation: logged arrays, metrics, and what produced them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..geometry.path import Path
from ..metrics.core import compute_metrics

__all__ = ["Result", "compute_metrics"]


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
    metrics : dict
        Batch metrics (see :mod:`sharewalk.metrics.core`).
    per_walker : list of dict
        The same metrics for each walker.
    """

    log: dict[str, NDArray[np.float64]]
    metrics: dict[str, Any]
    per_walker: list[dict[str, Any]]
    path: Path
    world: Any = None
    settings: Any = None
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def batch(self) -> int:
        return self.log["t"].shape[1]

    def walker(self, i: int = 0) -> dict[str, NDArray[np.float64]]:
        """The log of walker ``i`` as (T,) arrays, trimmed to the steps it was active."""
        mask = self.log["active"][:, i] > 0.5
        return {k: v[mask, i] for k, v in self.log.items()}
