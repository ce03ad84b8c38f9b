"""Static and dynamic Frenet frames (thesis §2.2.2).

The *static* frame sits at the closest point of the path (:meth:`Path.project`):
coordinates ``(s, l, theta~)`` with dynamics (2.8), singular at the curvature centre.

The *dynamic* frame sits at an arbitrary path point whose abscissa ``s`` is a state,
integrated from a designed velocity ``s_dot`` (for example (4.7) ``s_dot = v (cos theta~
+ kappa_x l_x)``): coordinates ``(l_x, l_y, theta~)`` with dynamics (2.10) and no
singularity. Here the coordinates are computed geometrically from the pose and ``s`` at
every step (which is exactly what (2.10) integrates), so only ``s`` is integrated.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .angles import wrap_angle
from .path import Path

FloatArray = NDArray[np.float64]


class FrameCoordinates(NamedTuple):
    """Walker coordinates in a Frenet frame placed at abscissa ``s``.

    ``l_x``, ``l_y`` [m]: position of the walker reference point in the frame (``l_y > 0``
    on the left of the path); ``theta_tilde`` [rad] = ``theta - theta_d(s)`` wrapped to
    (-pi, pi]; ``kappa`` = c(s) [1/m]; ``dkappa`` = dc/ds [1/m^2].
    """

    l_x: FloatArray
    l_y: FloatArray
    theta_tilde: FloatArray
    kappa: FloatArray
    dkappa: FloatArray


def frame_coordinates(path: Path, s: FloatArray, x: FloatArray, y: FloatArray,
                      theta: FloatArray) -> FrameCoordinates:
    """Coordinates of the poses ``(x, y, theta)`` in the frame at abscissae ``s``."""
    p = path.evaluate(s)
    c = np.cos(p.theta)
    sn = np.sin(p.theta)
    ex = x - p.x
    ey = y - p.y
    return FrameCoordinates(ex * c + ey * sn, ey * c - ex * sn, wrap_angle(theta - p.theta),
                            p.kappa, p.dkappa)


def advance_abscissa(path: Path, s: FloatArray, s_dot: FloatArray, dt: float) -> FloatArray:
    """Integrate the frame abscissa ``s`` [m] by ``s_dot * dt`` (forward Euler), clamped
    to [0, L]; a non-finite rate leaves ``s`` where it was."""
    s_next = np.minimum(np.maximum(s + s_dot * dt, 0.0), path.length)
    return np.where(np.isfinite(s_next), s_next, s)


def static_frame_rates(kappa: FloatArray, l: FloatArray, theta_tilde: FloatArray,
                       v: FloatArray, omega: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Right-hand side of (2.8): ``(s_dot, l_dot, theta~_dot)``.

    Singular where ``1 - c(s) l = 0`` (the walker at the curvature centre); there the
    returned ``s_dot`` is infinite, as the thesis warns.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        s_dot = v * np.cos(theta_tilde) / (1.0 - kappa * l)
    return s_dot, v * np.sin(theta_tilde), omega - kappa * s_dot


def dynamic_frame_rates(kappa: FloatArray, l_x: FloatArray, l_y: FloatArray,
                        theta_tilde: FloatArray, v: FloatArray, omega: FloatArray,
                        s_dot: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Right-hand side of (2.10): ``(l_x_dot, l_y_dot, theta~_dot)`` for a given ``s_dot``."""
    return (-s_dot * (1.0 - kappa * l_y) + v * np.cos(theta_tilde),
            -kappa * s_dot * l_x + v * np.sin(theta_tilde),
            omega - kappa * s_dot)
