"""The pedestrian predictor interface, the scene it may use, and the shared helpers.

A predictor turns the observed past of N people into their positions at the next
``horizon_steps`` instants. The re-planner of thesis §3.3 (the ACANTO reactive planner
"is reliable because it predicts where people will walk") calls it about every 0.5 s.

Array conventions (SI units throughout):

``history``
    ``(N, K, 2)`` positions [m] of N people at K past instants spaced ``dt`` [s],
    oldest first: ``history[:, -1]`` is the last instant, "now". A person not seen at
    an instant has a NaN row there (any non-finite coordinate makes the row missing).
result
    ``(N, H, 2)`` positions [m] at the instants ``now + dt, ..., now + H dt``
    (``H = horizon_steps``); rows of NaN for people with no valid observation at all.

Every predictor is deterministic and batched over the people (numpy arrays, no Python
loop per person).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def _empty(cols: int) -> FloatArray:
    return np.zeros((0, cols))


@dataclass(frozen=True)
class SceneContext:
    """What a predictor may know of the scene beyond the people's histories.

    Attributes
    ----------
    walls : (E, 4) array
        Wall segments ``x0, y0, x1, y1`` [m]; may be empty.
    robots : (R, 4) array
        The walkers ``x, y, vx, vy`` [m, m/s] at the last instant (people avoid them);
        may be empty. Predictors that use them move them at constant velocity.
    goals : (N, 2) array or None
        Known goals [m] of the N people of the history (rows of NaN: unknown), or None.
    """

    walls: FloatArray = field(default_factory=lambda: _empty(4))
    robots: FloatArray = field(default_factory=lambda: _empty(4))
    goals: FloatArray | None = None

    def __post_init__(self) -> None:
        for name, cols in (("walls", 4), ("robots", 4)):
            value = np.array(getattr(self, name), dtype=float)
            if value.size == 0:
                value = _empty(cols)
            elif value.ndim != 2 or value.shape[1] != cols:
                raise ValueError(f"{name}: expected an (n, {cols}) array, got shape {value.shape}")
            if not np.isfinite(value).all():
                raise ValueError(f"{name}: expected finite values")
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        if self.goals is not None:
            goals = np.array(self.goals, dtype=float)
            if goals.ndim != 2 or goals.shape[1] != 2:
                raise ValueError("goals: expected an (N, 2) array")
            goals.setflags(write=False)
            object.__setattr__(self, "goals", goals)


class Predictor(Protocol):
    """Predicts where people will walk.

    ``predict(history, horizon_steps, dt, *, context=None)`` returns the ``(N, H, 2)``
    positions [m] of the N people of ``history`` (``(N, K, 2)``, oldest first, spaced
    ``dt`` [s], NaN rows for instants a person was not seen) at the next
    ``H = horizon_steps`` instants ``dt, 2 dt, ...`` after the last one. ``context`` (a
    :class:`SceneContext`) gives the walls, the walkers and known goals; a predictor may
    ignore it. Each implementation documents how it treats missing observations; people
    never observed get NaN rows. Calls are deterministic and batched over people.
    """

    def predict(self, history: ArrayLike, horizon_steps: int, dt: float, *,
                context: SceneContext | None = None) -> FloatArray:
        ...


def check_inputs(history: ArrayLike, horizon_steps: int, dt: float,
                 context: SceneContext | None = None) -> FloatArray:
    """``history`` as a float ``(N, K, 2)`` array, after checking the arguments.

    Raises ``ValueError`` for a wrong shape, ``horizon_steps < 1``, a ``dt`` that is
    not positive and finite, or ``context.goals`` whose row count is not N."""
    h = np.asarray(history, dtype=float)
    if h.ndim != 3 or h.shape[2] != 2 or h.shape[1] < 1:
        raise ValueError(f"history: expected an (N, K, 2) array with K >= 1, got shape {h.shape}")
    if isinstance(horizon_steps, bool) or int(horizon_steps) != horizon_steps or horizon_steps < 1:
        raise ValueError(f"horizon_steps: expected an integer >= 1, got {horizon_steps!r}")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt: expected a positive finite number, got {dt!r}")
    if context is not None and context.goals is not None and context.goals.shape[0] != h.shape[0]:
        raise ValueError(f"context.goals: expected {h.shape[0]} rows (one per person), got {context.goals.shape[0]}")
    return h


def valid_rows(history: FloatArray) -> BoolArray:
    """``(N, K)``: whether each observation is there (both coordinates finite)."""
    return np.isfinite(history).all(axis=2)


def current_state(history: FloatArray, dt: float, fit_steps: int) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Positions and velocities of the people at the last instant of ``history``.

    The velocity is the least-squares slope of position against time over each person's
    last ``fit_steps`` valid observations (wherever they are in the history: their true
    instants are used, so a missed instant only widens the baseline); with
    ``fit_steps = 2`` it is the difference of the last two valid observations divided
    by the time between them. A person with a single valid observation has velocity 0.
    The position "now" is the last valid observation moved at that velocity over the
    time since it was made (itself when the person was seen at the last instant).

    Returns
    -------
    position, velocity : (N, 2) arrays [m], [m/s]
        NaN rows for people with no valid observation.
    seen : (N,) bool array
        Whether each person has at least one valid observation.
    """
    n, k, _ = history.shape
    valid = valid_rows(history)
    seen = valid.any(axis=1)
    rank = np.cumsum(valid[:, ::-1], axis=1)[:, ::-1]        # valid observations at or after each instant
    use = valid & (rank <= fit_steps)
    w = use.astype(float)
    count = w.sum(axis=1)
    tk = np.arange(k, dtype=float) * dt
    p = np.where(use[..., None], history, 0.0)
    safe = np.maximum(count, 1.0)
    t_mean = (w * tk).sum(axis=1) / safe
    p_mean = p.sum(axis=1) / safe[:, None]
    dtk = (tk[None, :] - t_mean[:, None]) * w
    sxx = (dtk * dtk).sum(axis=1)
    sxy = (dtk[..., None] * (p - p_mean[:, None, :]) * w[..., None]).sum(axis=1)
    fit = count >= 2
    velocity = np.zeros((n, 2))
    velocity[fit] = sxy[fit] / sxx[fit, None]
    last = k - 1 - np.argmax(valid[:, ::-1], axis=1)
    anchor = history[np.arange(n), last]
    position = anchor + velocity * ((k - 1 - last) * dt)[:, None]
    position[~seen] = np.nan
    velocity[~seen] = np.nan
    return position, velocity, seen
