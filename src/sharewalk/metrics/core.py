"""Metrics of a simulation: pure functions of the logged arrays.

Keys and units (the contract of ``metrics.json``): ``duration_s`` (simulated time),
``path_length_m``, ``started`` (``False`` for a walker that never took a step: then the
error and authority statistics are ``None``), ``completed``, ``mean_abs_lateral_error_m``, ``std_abs_lateral_error_m``,
``max_abs_lateral_error_m`` (over all logged steps of the distance to the path's
closest point), ``mean_abs_attitude_error_deg`` (static-frame ``e_theta``),
``robot_authority_fraction`` (share of time the robot holds any authority),
``mean_robot_authority`` (time mean of the robot's share of the authority, which tells
gradual allocations such as variable stiffness apart from sharp ones),
``interventions`` (user-to-robot hand-overs, counting one at t = 0 if the robot starts
in control), ``collisions`` (walkers that hit an obstacle) and ``min_clearance_m``
(``None`` without obstacles).

They are computed either from a full log (a dict of ``(T, B)`` arrays) or, for a run that
keeps no log (``simulate_walkers(..., keep_log=False)``), from :class:`LogStatistics`,
which accumulates the same statistics row by row in ``O(B)`` memory and gives the same
values to rounding (about 1e-15 relative).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def walker_metrics(log: dict[str, FloatArray] | LogStatistics, i: int, *, path_length: float, dt: float,
                   completed: bool, collided: bool, min_clearance: float | None,
                   devices: dict[str, DeviceCounter] | None = None, steps: int = 0,
                   step_dt: float | None = None, step_metrics: list[Any] | None = None) -> dict[str, Any]:
    """Metrics of walker ``i`` of a batch log (arrays of shape (T, B)), or of the
    :class:`LogStatistics` of a run that kept no log.

    ``min_clearance`` is the smallest clearance the loop checked (including the check
    that stopped the walker), or ``None`` without obstacles. ``steps`` is the number of
    steps the walker was simulated and ``step_dt`` the simulation step: with both,
    ``duration_s`` is ``steps * step_dt`` whatever the logging rate. A walker that never
    took a step (it started past the path end or inside an obstacle) has
    ``started = False`` and ``None`` for every error and authority statistic, never a
    perfect score.
    """
    n, core = log.walker(i) if isinstance(log, LogStatistics) else _log_statistics(log, i)
    started = n > 0

    def stat(key: str) -> Any:
        return core[key] if started else None  # a walker that never moved has no errors

    # the simulated time comes from the steps simulated, not from the (possibly sparse) log
    duration = steps * step_dt if step_dt is not None else n * dt
    out: dict[str, Any] = {
        "duration_s": float(duration),
        "path_length_m": float(path_length),
        "started": started,
        "completed": bool(completed),
        "mean_abs_lateral_error_m": stat("mean_abs_lateral_error_m"),
        "std_abs_lateral_error_m": stat("std_abs_lateral_error_m"),
        "max_abs_lateral_error_m": stat("max_abs_lateral_error_m"),
        "mean_abs_attitude_error_deg": stat("mean_abs_attitude_error_deg"),
        "robot_authority_fraction": stat("robot_authority_fraction"),
        "mean_robot_authority": stat("mean_robot_authority"),
        "interventions": int(core["interventions"]) if started else 0,
        "collisions": int(bool(collided)),
        "min_clearance_m": None if min_clearance is None else _finite(min_clearance),
    }
    if devices:
        out.update(device_metrics(devices, i, steps, dt if step_dt is None else step_dt))
    for acc in step_metrics or ():
        out.update(acc.walker_metrics(i, steps, dt if step_dt is None else step_dt))
    return out


def _log_statistics(log: dict[str, FloatArray], i: int) -> tuple[int, dict[str, Any]]:
    """The logged steps of walker ``i`` and the statistics of the core metrics, from a
    full log (those of :meth:`LogStatistics.walker`)."""
    mask = log["active"][:, i] > 0.5 if "active" in log else np.zeros(0, dtype=bool)
    n = int(mask.sum())
    if not n:
        return 0, {"interventions": 0}
    dist = log["distance"][mask, i]
    e = np.abs(log["e_theta"][mask, i])
    share = log["authority"][mask, i]
    auth = share > 0.0
    return n, {
        "mean_abs_lateral_error_m": float(np.mean(dist)),
        "std_abs_lateral_error_m": float(np.std(dist)),
        "max_abs_lateral_error_m": float(np.max(dist)),
        "mean_abs_attitude_error_deg": float(np.degrees(e.mean())),
        "robot_authority_fraction": float(np.mean(auth)),
        "mean_robot_authority": float(np.mean(share)),
        "interventions": int(np.count_nonzero(auth[1:] & ~auth[:-1])) + int(auth[0]),
    }


class _CompensatedSum:
    """Per-walker running sums with Neumaier's compensation (the error of a sum of ``n``
    terms stays near one rounding, whatever ``n``)."""

    def __init__(self, batch: int) -> None:
        self.s = np.zeros(batch)
        self.c = np.zeros(batch)

    def add(self, x: FloatArray, mask: NDArray[np.bool_]) -> None:
        x = np.where(mask, x, 0.0)
        t = self.s + x
        self.c += np.where(np.abs(self.s) >= np.abs(x), (self.s - t) + x, (x - t) + self.s)
        self.s = t

    @property
    def value(self) -> FloatArray:
        return self.s + self.c


class LogStatistics:
    """The statistics of the core metrics, accumulated row by row over the logged steps
    in ``O(B)`` memory: a log writer (``begin``/``write``/``end``, see
    :mod:`sharewalk.sim.writers`) that reads the ``active``, ``distance``, ``e_theta`` and
    ``authority`` columns of each row, for the runs that keep no log.

    For each walker, over its logged active steps: their number; compensated sums of the
    distance to the path and of its square, both shifted by the walker's first distance
    (so the variance does not cancel), and its maximum; the compensated sum of
    ``|e_theta|``; the compensated sum of the robot's share of the authority, the count of
    steps with a share and of its rises from zero (the hand-overs; one at the first step
    when the robot starts in control). :func:`walker_metrics` gives the same metrics from
    these as from the full log, to about 1e-15 relative.
    """

    columns = ("active", "distance", "e_theta", "authority")

    def __init__(self, batch: int = 0) -> None:
        self.begin(batch, 0, 1)

    def begin(self, batch: int, capacity_rows: int, every: int) -> None:
        self.batch = int(batch)
        self.n = np.zeros(batch, dtype=np.int64)
        self.shift = np.zeros(batch)
        self.dist = _CompensatedSum(batch)
        self.dist_sq = _CompensatedSum(batch)
        self.dist_max = np.full(batch, -np.inf)
        self.abs_e = _CompensatedSum(batch)
        self.share = _CompensatedSum(batch)
        self.auth_steps = np.zeros(batch, dtype=np.int64)
        self.rises = np.zeros(batch, dtype=np.int64)
        self.prev_auth = np.zeros(batch, dtype=bool)

    def write(self, row: Any) -> None:
        m = np.asarray(row["active"]) > 0.5
        first = m & (self.n == 0)
        self.shift = np.where(first, row["distance"], self.shift)
        self.n += m
        d = np.asarray(row["distance"]) - self.shift
        self.dist.add(d, m)
        self.dist_sq.add(d * d, m)
        self.dist_max = np.where(m, np.maximum(self.dist_max, row["distance"]), self.dist_max)
        self.abs_e.add(np.abs(row["e_theta"]), m)
        share = np.asarray(row["authority"])
        self.share.add(share, m)
        auth = m & (share > 0.0)
        self.auth_steps += auth
        self.rises += auth & ~self.prev_auth
        self.prev_auth = np.where(m, auth, self.prev_auth)

    def end(self) -> None:
        pass

    def walker(self, i: int) -> tuple[int, dict[str, Any]]:
        """The logged active steps of walker ``i`` and its statistics (as from a full log)."""
        n = int(self.n[i])
        if not n:
            return 0, {"interventions": 0}
        d_mean = float(self.dist.value[i]) / n
        var = max(float(self.dist_sq.value[i]) / n - d_mean * d_mean, 0.0)
        return n, {
            "mean_abs_lateral_error_m": float(self.shift[i]) + d_mean,
            "std_abs_lateral_error_m": float(np.sqrt(var)),
            "max_abs_lateral_error_m": float(self.dist_max[i]),
            "mean_abs_attitude_error_deg": float(np.degrees(float(self.abs_e.value[i]) / n)),
            "robot_authority_fraction": float(self.auth_steps[i] / n),
            "mean_robot_authority": float(self.share.value[i]) / n,
            "interventions": int(self.rises[i]),
        }


def step_metric_classes() -> dict[str, type]:
    """Per-step metric accumulators by the name a controller lists in ``step_metrics``."""
    from .passivity import PassivityMetrics
    from .steering import SteeringMetrics

    return {"passivity": PassivityMetrics, "steering": SteeringMetrics}


class DeviceCounter:
    """Counts, at every simulation step (whatever the logging rate), how a device's
    applied command changes: ``onsets`` (changes to a non-zero value: a brake engaging or
    switching wheel, a bracelet starting or switching side), ``switches`` (every change,
    the chattering measure of Fig 5.2) and ``on_steps`` (steps with a non-zero value).
    Counting starts from the released state and stops when a walker stops. ``names`` are
    the metric keys the device declares (:class:`sharewalk.devices.DeviceMetricNames`)."""

    def __init__(self, batch: int, names: Any) -> None:
        self.names = names
        self.prev = np.zeros(batch)
        self.onsets = np.zeros(batch, dtype=np.int64)
        self.switches = np.zeros(batch, dtype=np.int64)
        self.on_steps = np.zeros(batch, dtype=np.int64)

    def update(self, value: FloatArray, active: NDArray[np.bool_]) -> None:
        changed = active & (value != self.prev)
        self.switches += changed
        self.onsets += changed & (value != 0)
        self.on_steps += active & (value != 0)
        self.prev = np.where(active, value, self.prev)


def device_metrics(counters: dict[str, DeviceCounter], i: int, steps: int, dt: float) -> dict[str, Any]:
    """Metrics of the applied device commands of walker ``i`` (chapter 5), under the keys
    each device declares: for the brakes ``braking_actions`` (times a brake engaged or
    switched wheel), ``braking_time_s``, ``mean_braking_time_s`` (their ratio, Table 5.1),
    ``brake_time_fraction``; for the bracelets ``haptic_activations`` (times a bracelet
    started or switched side) and ``haptic_time_fraction``; and ``actuator_switches``
    (every change of any device command: the chattering measure of Fig 5.2). ``steps`` is
    the number of simulated steps of the walker."""
    out: dict[str, Any] = {}
    for c in counters.values():
        n = c.names
        actions = int(c.onsets[i])
        time = float(c.on_steps[i] * dt)
        out[n.onsets] = actions
        if n.on_time is not None:
            out[n.on_time] = time
        if n.mean_on_time is not None:
            out[n.mean_on_time] = time / actions if actions else 0.0
        out[n.on_fraction] = float(c.on_steps[i] / steps) if steps else 0.0
    if counters:
        out["actuator_switches"] = int(sum(int(c.switches[i]) for c in counters.values()))
    return out


def aggregate(per_walker: list[dict[str, Any]], step_metrics: list[Any] | None = None,
              devices: dict[str, DeviceCounter] | None = None) -> dict[str, Any]:
    """Metrics of a batch: one walker's own, or for several walkers the means of the
    per-walker statistics (including the mean of their standard deviations), the maxima of
    the maxima, *totals* of the counts and durations (interventions, collisions, braking
    actions and time, activations, switches), ``completed`` when all walkers completed
    (with ``completed_fraction``) and ``walkers``."""
    if len(per_walker) == 1:
        return dict(per_walker[0])
    extra_steps: dict[str, Any] = {}
    for acc in step_metrics or ():
        extra_steps.update(acc.aggregate(per_walker))

    def mean(key: str) -> float | None:
        values = [m[key] for m in per_walker if m[key] is not None]  # walkers that started
        return float(np.mean(values)) if values else None

    def largest(key: str) -> float | None:
        values = [m[key] for m in per_walker if m[key] is not None]
        return float(max(values)) if values else None
    clear = [m["min_clearance_m"] for m in per_walker if m["min_clearance_m"] is not None]
    extra: dict[str, Any] = {}
    for c in (devices or {}).values():
        n = c.names
        extra[n.onsets] = int(sum(m[n.onsets] for m in per_walker))
        if n.on_time is not None:
            extra[n.on_time] = float(sum(m[n.on_time] for m in per_walker))
            if n.mean_on_time is not None:
                extra[n.mean_on_time] = extra[n.on_time] / extra[n.onsets] if extra[n.onsets] else 0.0
        extra[n.on_fraction] = mean(n.on_fraction)
    if devices:
        extra["actuator_switches"] = int(sum(m["actuator_switches"] for m in per_walker))
    return extra | extra_steps | {
        "duration_s": float(max(m["duration_s"] for m in per_walker)),
        "path_length_m": per_walker[0]["path_length_m"],
        "started": all(m["started"] for m in per_walker),
        "started_fraction": mean("started"),
        "completed": all(m["completed"] for m in per_walker),
        "completed_fraction": mean("completed"),
        "mean_abs_lateral_error_m": mean("mean_abs_lateral_error_m"),
        "std_abs_lateral_error_m": mean("std_abs_lateral_error_m"),
        "max_abs_lateral_error_m": largest("max_abs_lateral_error_m"),
        "mean_abs_attitude_error_deg": mean("mean_abs_attitude_error_deg"),
        "robot_authority_fraction": mean("robot_authority_fraction"),
        "mean_robot_authority": mean("mean_robot_authority"),
        "interventions": int(sum(m["interventions"] for m in per_walker)),
        "collisions": int(sum(m["collisions"] for m in per_walker)),
        "min_clearance_m": float(min(clear)) if clear else None,
        "walkers": len(per_walker),
    }


def compute_metrics(log: dict[str, FloatArray] | LogStatistics, *, path_length: float, dt: float,
                    completed: NDArray[np.bool_], collided: NDArray[np.bool_],
                    min_clearance: NDArray[np.float64] | None = None,
                    devices: dict[str, DeviceCounter] | None = None,
                    steps: NDArray[np.int64] | None = None, step_dt: float | None = None,
                    step_metrics: list[Any] | None = None,
                    ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Batch metrics and the per-walker metrics they aggregate, from a full log or from
    the :class:`LogStatistics` of a run that kept none. ``devices`` are the per-step
    device counters of the loop, ``steps`` each walker's simulated steps and ``step_dt``
    the simulation step (``dt`` is the logging interval)."""
    batch = len(completed)
    per = [walker_metrics(log, i, path_length=path_length, dt=dt, completed=bool(completed[i]),
                          collided=bool(collided[i]),
                          min_clearance=None if min_clearance is None else float(min_clearance[i]),
                          devices=devices, steps=0 if steps is None else int(steps[i]), step_dt=step_dt,
                          step_metrics=step_metrics)
           for i in range(batch)]
    return aggregate(per, step_metrics, devices), per


CORE_METRIC_KEYS = (
    "duration_s", "path_length_m", "started", "completed", "mean_abs_lateral_error_m",
    "std_abs_lateral_error_m", "max_abs_lateral_error_m", "mean_abs_attitude_error_deg",
    "robot_authority_fraction", "interventions", "collisions", "min_clearance_m",
)
