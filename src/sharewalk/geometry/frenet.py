"""Static and dynamic Frenet frames (thesis §2.2.2): the one implementation of the frame
quantities every controller uses.

The *static* frame sits at the closest point of the path (:meth:`Path.project`):
coordinates ``(s, l, theta~)`` with dynamics (2.8), singular at the curvature centre.

The *dynamic* frame sits at an arbitrary path point whose abscissa ``s`` is a state,
integrated from a designed velocity ``s_dot`` (for example (4.7) ``s_dot = v xi_dot``,
``xi_dot = cos theta~ + kappa_x l_x``): coordinates ``(l_x, l_y, theta~)`` with dynamics
(2.10) and no singularity. Here the coordinates are computed geometrically from the pose
and ``s`` at every step (which is exactly what (2.10) integrates), so only ``s`` is
integrated.

* :func:`frame_coordinates`: the pose in the frame at ``s`` (and ``c(s)``, ``dc/ds``), and
  :func:`frame_coordinates_of` the same from the path point;
* :func:`dynamic_frame_rates` (2.10), with its ``l_y`` row :func:`lateral_rate`;
* :func:`frame_velocity`: ``xi_dot`` of (4.7), and :func:`frame_velocity_rate` its time
  derivative ``xi_ddot`` (7.11);
* :func:`static_frame_rates` (2.8) and :func:`advance_abscissa`.

The path curvature is ``c(s)`` in the thesis; arguments here call it ``curvature`` (the
public fields ``kappa``/``dkappa`` mirror :class:`~sharewalk.geometry.path.PathPoint`),
never ``kappa``, which the laws use for gains.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .angles import wrap_angle
from .path import Path, PathPoint

FloatArray = NDArray[np.float64]


class FrameCoordinates(NamedTuple):
    """Walker coordinates in a Frenet frame placed at abscissa ``s``.

    ``l_x``, ``l_y`` [m]: position of the walker reference point in the frame (``l_y > 0``
    on the left of the path); ``theta_tilde`` [rad] = ``theta - theta_d(s)`` wrapped to
    (-pi, pi]; ``kappa`` = the curvature c(s) [1/m]; ``dkappa`` = dc/ds [1/m^2] (the names
    of :class:`~sharewalk.geometry.path.PathPoint`).
    """

    l_x: FloatArray
    l_y: FloatArray
    theta_tilde: FloatArray
    kappa: FloatArray
    dkappa: FloatArray


def frame_coordinates(path: Path, s: FloatArray, x: FloatArray, y: FloatArray, theta: FloatArray, *,
                      in_range: bool = False) -> FrameCoordinates:
    """Coordinates of the poses ``(x, y, theta)`` in the frame at abscissae ``s``.

    ``s`` is clamped to [0, L]; ``in_range=True`` skips the clamp for abscissae known to
    lie there (the controllers', kept there by :func:`advance_abscissa`: the control-loop
    fast path, :meth:`Path.evaluate_clamped`).
    """
    return frame_coordinates_of(path.evaluate_clamped(s) if in_range else path.evaluate(s), x, y, theta)


def frame_coordinates_of(p: PathPoint, x: FloatArray, y: FloatArray, theta: FloatArray) -> FrameCoordinates:
    """:func:`frame_coordinates` from the path quantities ``p`` at the frame's abscissae."""
    c = np.cos(p.theta)
    sn = np.sin(p.theta)
    ex = x - p.x
    ey = y - p.y
    return FrameCoordinates(ex * c + ey * sn, ey * c - ex * sn, wrap_angle(theta - p.theta),
                            p.curvature, p.curvature_rate)


def advance_abscissa(path: Path, s: FloatArray, s_dot: FloatArray, dt: float) -> FloatArray:
    """Integrate the frame abscissa ``s`` [m] by ``s_dot * dt`` (forward Euler), clamped
    to [0, L]; a non-finite rate leaves ``s`` where it was."""
    s_next = np.minimum(np.maximum(s + s_dot * dt, 0.0), path.length)
    return np.where(np.isfinite(s_next), s_next, s)


def static_frame_rates(curvature: FloatArray, l: FloatArray, theta_tilde: FloatArray,
                       v: FloatArray, omega: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Right-hand side of (2.8): ``(s_dot, l_dot, theta~_dot)``.

    Singular where ``1 - c(s) l = 0`` (the walker at the curvature centre); there the
    returned ``s_dot`` is infinite, as the thesis warns.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        s_dot = v * np.cos(theta_tilde) / (1.0 - curvature * l)
    return s_dot, v * np.sin(theta_tilde), omega - curvature * s_dot


def frame_velocity(theta_tilde: FloatArray, l_x: FloatArray, kappa_x: float) -> FloatArray:
    """``xi_dot = cos(theta~) + kappa_x l_x`` [-] of (4.7) (and (5.3), (6.2), (7.11)): the
    frame moves with ``s_dot = v xi_dot``."""
    return np.cos(theta_tilde) + kappa_x * l_x


def frame_velocity_rate(theta_tilde: FloatArray, theta_tilde_dot: FloatArray, l_x_dot: FloatArray,
                        kappa_x: float) -> FloatArray:
    """``xi_ddot = -sin(theta~) theta~_dot + kappa_x l_x_dot`` [1/s], the time derivative of
    :func:`frame_velocity` (slip 5 of the spec index: ``kappa_x`` multiplies all of
    ``l_x_dot``)."""
    return -np.sin(theta_tilde) * theta_tilde_dot + kappa_x * l_x_dot


def lateral_rate(curvature: FloatArray, l_x: FloatArray, theta_tilde: FloatArray, v: FloatArray,
                 s_dot: FloatArray) -> FloatArray:
    """``l_y_dot = -c(s) s_dot l_x + v sin(theta~)``, the second row of (2.10).

    For the frame velocity (4.7) it is ``v`` times ``lateral_rate(c, l_x, theta~, 1,
    xi_dot)``, the rate per unit speed that the attitude laws' ``gamma`` (5.6), (7.11) use.
    """
    return -curvature * s_dot * l_x + v * np.sin(theta_tilde)


def dynamic_frame_rates(curvature: FloatArray, l_x: FloatArray, l_y: FloatArray,
                        theta_tilde: FloatArray, v: FloatArray, omega: FloatArray,
                        s_dot: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Right-hand side of (2.10): ``(l_x_dot, l_y_dot, theta~_dot)`` for a given ``s_dot``."""
    return (-s_dot * (1.0 - curvature * l_y) + v * np.cos(theta_tilde),
            lateral_rate(curvature, l_x, theta_tilde, v, s_dot),
            omega - curvature * s_dot)
