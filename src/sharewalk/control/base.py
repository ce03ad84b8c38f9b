"""The controller contract shared by every strategy, and its guards.

A controller is a small object built from a path and a frozen parameter dataclass. It
has no I/O and no globals; all its memory is the explicit ``state`` it returns:

* ``init(batch, observation=None) -> state``
* ``step(state, observation, dt) -> (state, command)``

Arrays have a leading batch axis of length ``B``, so the same code steps one walker in a
7 ms real-time loop or ten thousand Monte Carlo walkers at once. The data types and the
:class:`Controller` protocol live in :mod:`sharewalk.contract` (re-exported here); this
module holds the guards every strategy applies (:func:`sanitize`, :func:`guarded`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from ..contract import Command, Controller, ControllerBase, Observation
from ..models.geometry import WalkerGeometry

__all__ = ["Command", "Controller", "ControllerBase", "Observation", "guarded", "sanitize", "walker_geometry"]


def walker_geometry(geometry: WalkerGeometry | None, **overrides: float | None) -> WalkerGeometry:
    """The walker geometry a controller is built for (every controller takes
    ``(path, params=None, geometry=None)``): ``geometry`` (default
    :class:`~sharewalk.models.WalkerGeometry`), with the fields given in ``overrides``
    (``front_distance=0.6``...) replaced where they are not ``None``."""
    if geometry is None:
        geometry = WalkerGeometry()
    elif not isinstance(geometry, WalkerGeometry):
        raise TypeError(f"geometry must be a WalkerGeometry, got {type(geometry).__name__} {geometry!r} (pass a "
                        "single dimension by keyword, e.g. front_distance=0.6)")
    changes = {k: v for k, v in overrides.items() if v is not None}
    return dataclasses.replace(geometry, **changes) if changes else geometry

FloatArray = NDArray[np.float64]


#: Largest |x|, |y| [m] and |v| [m/s] an observation may report; beyond, it is a glitch.
MAX_COORDINATE = 1e6
MAX_SPEED = 10.0
#: Largest |omega| [rad/s] kept; a larger or non-finite reading is replaced by 0.
MAX_ANGULAR_SPEED = 100.0
#: Limits of |x|, |y|, |v|, |theta| (any finite yaw) and |omega|, as a column for one test.
_LIMITS = np.array([[MAX_COORDINATE], [MAX_COORDINATE], [MAX_SPEED], [np.finfo(float).max], [MAX_ANGULAR_SPEED]])


def sanitize(obs: Observation) -> tuple[Observation, NDArray[np.bool_] | None]:
    """Replace non-finite or impossible entries of an observation (an estimator failure, a
    sensor glitch: see :data:`MAX_COORDINATE`, :data:`MAX_SPEED`) by zeros so that no NaN
    propagates; return the mask of valid walkers, or ``None`` when all are valid (the fast
    path of the control loop)."""
    # one comparison covers NaN, infinity and impossible values (NaN fails every comparison)
    try:
        within = np.abs(np.stack((obs.x, obs.y, obs.v, obs.theta, obs.omega))) <= _LIMITS
    except ValueError:  # mixed shapes: broadcast first
        within = np.abs(np.stack(np.broadcast_arrays(obs.x, obs.y, obs.v, obs.theta, obs.omega))) <= _LIMITS
    if within.all():
        return obs, None
    ok = within[:4].all(axis=0)
    omega = np.where(within[4], obs.omega, 0.0)
    if ok.all():
        return obs._replace(omega=omega), None
    z = lambda a: np.where(ok, a, 0.0)  # noqa: E731
    return obs._replace(x=z(obs.x), y=z(obs.y), theta=z(obs.theta), v=z(obs.v), omega=omega), ok


def guarded(omega: FloatArray, authority: FloatArray, valid: NDArray[np.bool_] | None,
            curvature: FloatArray | None = None) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """Keep NaN and infinity away from the actuators.

    Where the observation was invalid (``valid`` from :func:`sanitize`) or a request is not
    finite, the robot releases the walker: authority 0 and omega 0 (the walker stays
    passive, the safe state of every strategy in the thesis).
    """
    ok = np.isfinite(omega)
    if curvature is not None:
        ok &= np.isfinite(curvature)
    if valid is not None:
        ok &= valid
    if ok.all():
        return omega, authority, curvature
    if curvature is not None:
        curvature = np.where(ok, curvature, 0.0)
    return np.where(ok, omega, 0.0), np.where(ok, authority, 0.0), curvature
