"""Metrics of a simulation: pure functions of the logged arrays.

Keys and units (the contract of ``metrics.json``): ``duration_s``, ``path_length_m``,
``completed``, ``mean_abs_lateral_error_m``, ``std_abs_lateral_error_m``,
``max_abs_lateral_error_m`` (over all logged steps of the distance to the path's
closest point), ``mean_abs_attitude_error_deg`` (static-frame ``e_theta``),
``robot_authority_fraction`` (share of time the robot holds any authority),
``interventions`` (user-to-robot hand-overs, counting one at t = 0 if the robot starts
in control), ``collisions`` (walkers that hit an obstacle) and ``min_clearance_m``
(``None`` without obstacles).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def walker_metrics(log: dict[str, FloatArray], i: int, *, path_length: float, dt: float,
                   completed: bool, collided: bool, min_clearance: float | None) -> dict[str, Any]:
    """Metrics of walker ``i`` of a batch log (arrays of shape (T, B)).

    ``min_clearance`` is the smallest clearance the loop checked (including the check
    that stopped the walker), or ``None`` without obstacles.
    """
    mask = log["active"][:, i] > 0.5 if "active" in log else np.ones(len(log["t"]), dtype=bool)
    n = int(mask.sum())
    dist = log["distance"][mask, i]
    e = np.abs(log["e_theta"][mask, i])
    auth = log["authority"][mask, i] > 0.0
    rising = int(np.count_nonzero(auth[1:] & ~auth[:-1])) + (int(auth[0]) if n else 0)
    out: dict[str, Any] = {
        "duration_s": n * dt,
        "path_length_m": float(path_length),
        "completed": bool(completed),
        "mean_abs_lateral_error_m": float(dist.mean()) if n else 0.0,
        "std_abs_lateral_error_m": float(dist.std()) if n else 0.0,
        "max_abs_lateral_error_m": float(dist.max()) if n else 0.0,
        "mean_abs_attitude_error_deg": float(np.degrees(e.mean())) if n else 0.0,
        "robot_authority_fraction": float(auth.mean()) if n else 0.0,
        "interventions": rising,
        "collisions": int(bool(collided)),
        "min_clearance_m": None if min_clearance is None else _finite(min_clearance),
    }
    return out


def aggregate(per_walker: list[dict[str, Any]]) -> dict[str, Any]:
    """Metrics of a batch: one walker's own, or for several walkers the means of the
    statistics, the maxima of the maxima, totals of the counts, ``completed`` when all
    walkers completed (with ``completed_fraction``) and ``walkers``."""
    if len(per_walker) == 1:
        return dict(per_walker[0])
    def mean(key: str) -> float:
        return float(np.mean([m[key] for m in per_walker]))
    clear = [m["min_clearance_m"] for m in per_walker if m["min_clearance_m"] is not None]
    return {
        "duration_s": float(max(m["duration_s"] for m in per_walker)),
        "path_length_m": per_walker[0]["path_length_m"],
        "completed": all(m["completed"] for m in per_walker),
        "completed_fraction": mean("completed"),
        "mean_abs_lateral_error_m": mean("mean_abs_lateral_error_m"),
        "std_abs_lateral_error_m": mean("std_abs_lateral_error_m"),
        "max_abs_lateral_error_m": float(max(m["max_abs_lateral_error_m"] for m in per_walker)),
        "mean_abs_attitude_error_deg": mean("mean_abs_attitude_error_deg"),
        "robot_authority_fraction": mean("robot_authority_fraction"),
        "interventions": int(sum(m["interventions"] for m in per_walker)),
        "collisions": int(sum(m["collisions"] for m in per_walker)),
        "min_clearance_m": float(min(clear)) if clear else None,
        "walkers": len(per_walker),
    }


def compute_metrics(log: dict[str, FloatArray], *, path_length: float, dt: float,
                    completed: NDArray[np.bool_], collided: NDArray[np.bool_],
                    min_clearance: NDArray[np.float64] | None = None,
                    ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Batch metrics and the per-walker metrics they aggregate."""
    batch = len(completed)
    per = [walker_metrics(log, i, path_length=path_length, dt=dt, completed=bool(completed[i]),
                          collided=bool(collided[i]),
                          min_clearance=None if min_clearance is None else float(min_clearance[i]))
           for i in range(batch)]
    return aggregate(per), per


CORE_METRIC_KEYS = (
    "duration_s", "path_length_m", "completed", "mean_abs_lateral_error_m",
    "std_abs_lateral_error_m", "max_abs_lateral_error_m", "mean_abs_attitude_error_deg",
    "robot_authority_fraction", "interventions", "collisions", "min_clearance_m",
)
