"""Angles: wrapping and the angle difference of thesis §2.2.5 (Listing 2.1)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

_TWO_PI = 2.0 * np.pi
# np.remainder can round up to exactly 2 pi for tiny negative arguments; capping it just
# below keeps the result strictly above -pi without a comparison and a select.
_BELOW_TWO_PI = np.nextafter(_TWO_PI, 0.0)


def wrap_angle(angle: ArrayLike) -> NDArray[np.float64]:
    """Wrap an angle [rad] into the half-open interval (-pi, pi].

    Vectorized; ``-pi`` maps to ``+pi`` so that the result is unique.
    """
    return np.pi - np.minimum(np.remainder(np.pi - np.asarray(angle, dtype=float), _TWO_PI), _BELOW_TWO_PI)


def angle_diff(beta: ArrayLike, alpha: ArrayLike) -> NDArray[np.float64]:
    """``beta - alpha`` [rad] as the shortest signed rotation, in (-pi, pi].

    This is Listing 2.1 of the thesis (no unwinding): 360 - 0 = 0, -170 - 20 = 170 and
    179 - (-179) = -2 degrees. The sign tells the direction of the actuation
    (positive: counter-clockwise).
    """
    return wrap_angle(np.asarray(beta, dtype=float) - np.asarray(alpha, dtype=float))


def deg2rad(deg: ArrayLike) -> NDArray[np.float64]:
    """Degrees to radians (degrees only appear at the edges: config keys ``*_deg``)."""
    return np.deg2rad(np.asarray(deg, dtype=float))
