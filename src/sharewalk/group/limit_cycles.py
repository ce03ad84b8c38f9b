"""Limit cycles around moving people (thesis §9.7): circular (9.13), elliptic and oval
(9.18) vector fields, the force they exert (9.14), the direction of rotation (9.19) and
the oval's heading (9.20)-(9.21).

In the oval's frame (x axis ``h_oval``), with ``epsilon = b1 / b2``:

* the curve ``rho = 1 - (x1/b1)^2 - (x2/b2)^2 exp(nu x1) = 0``;
* ``r*(x1, x2)``, the semi-axis of the coaxial oval through the point, solves (9.17)
  ``((x1 - x_trasl(r)) / r)^2 + (x2 epsilon / r)^2 exp(nu x1) = 1`` with
  ``x_trasl(r) = x_c (1 - r / b1)``: with ``a = x1 - x_c``, ``k = x_c / b1`` and
  ``c = (x2 epsilon)^2 exp(nu x1)`` it is the quadratic ``(1 - k^2) r^2 - 2 a k r -
  (a^2 + c) = 0``, whose positive root is ``r* = (a k + sqrt(a^2 + (1 - k^2) c)) /
  (1 - k^2)`` (slip 9 of the spec index; ``|x_c| < b1``);
* (9.18): ``x1' = -sigma epsilon x2 e + alpha (x1 - x_c) rho``, ``x2' = sigma (xb1 /
  (epsilon e) + x2^2 e nu epsilon / 2) + alpha x2 rho`` with ``xb1 = x1 - x_trasl(r*)``,
  ``e = exp(nu xb1 / 2)`` (``alpha`` = 1 in (9.18), the gain of (9.13)); ``nu = x_c =
  0`` and ``b1 = b2`` give the circle (9.13). ``sigma = +1`` turns counter-clockwise
  (slip 8).

The person sits at ``[x_c, 0]`` of the oval's frame, as §9.7.4's text says ("the obstacle
is centered in position [x_c, 0]"): ``[x1, x2] = R(h_oval)^T (p - p_obs) + [x_c, 0]``.
The printed rototranslation subtracts ``[x_c, 0]``, which would put the person at
``-x_c``, off the unstable equilibrium; the text and the construction of §9.7.2 are
followed here.

The force (9.14): zero outside the curve (``rho < 0``), ``F_max - (F_max - F_min) rho``
inside, along the field. Its jump from 0 to ``F_max`` on the curve turns the total force
abruptly where a walker rides the edge of a moving oval (overtaking): ``band > 0``
(``[limit_cycle] edge_band``, beyond the thesis, default 0) fades it in over ``-band <
rho < 0`` instead (``F_max S((rho + band) / band)``). The direction of rotation (9.19): ``sigma = sign(w1 f1 + w2 f2
+ w3 f3)`` (a tie counts as +1) with ``f1 = h_+ . h_per``, ``f2 = h_+ . h``, ``f3 =
-sign(h_+ . h_obs) f4 f5``. The penalty functions exist only as Fig 9.17 (slip 10); here
``f4 = S(|v_obs| / v_bar)`` and ``f5 = S(beta / Theta)`` with ``S(u) = 3u^2 - 2u^3`` on
[0, 1] (0 below, 1 above: smooth, 0 for a person standing still and when the walker
overtakes one walking its way, ``beta`` the angle between ``h`` and ``h_obs``). The oval's
heading (9.20) points back along the route at the waypoint closest to the person
(``-d``, ``d`` the route's direction there: towards the next waypoint; at the last
waypoint the direction from the one before; with a single waypoint, from the walker to
it); (9.21) turns it to ``R(-sigma alpha_0) h_o->r`` while ``sigma h_per . h_+ < 0`` and
the walker approaches (``h . h_o->r < 0``).

:func:`limit_cycle_force` is the one definition of the force for one walker and one
person, written on floats so that the compiled step (:mod:`.step`) calls it and on numpy
arrays alike (its numpy reference); :func:`oval_rho`, :func:`r_star` and
:func:`oval_field` give the curve and the field in the oval's frame, for figures and
checks.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..kernels import jitable

FloatArray = NDArray[np.float64]

#: Guards against 0 / 0 where a walker stands on a person or a person stands still.
TINY = 1e-12


def oval_rho(x1: ArrayLike, x2: ArrayLike, b1: float, b2: float, nu: float) -> FloatArray:
    """``rho = 1 - (x1/b1)^2 - (x2/b2)^2 exp(nu x1)``: positive inside the curve."""
    x1, x2 = np.asarray(x1, dtype=float), np.asarray(x2, dtype=float)
    return 1.0 - (x1 / b1) ** 2 - (x2 / b2) ** 2 * np.exp(nu * x1)


def r_star(x1: ArrayLike, x2: ArrayLike, b1: float, b2: float, nu: float, x_c: float) -> FloatArray:
    """The semi-axis of the coaxial oval of (9.17) through ``(x1, x2)`` (module docstring)."""
    x1, x2 = np.asarray(x1, dtype=float), np.asarray(x2, dtype=float)
    a = x1 - x_c
    k = x_c / b1
    c = (x2 * b1 / b2) ** 2 * np.exp(nu * x1)
    return (a * k + np.sqrt(a * a + (1.0 - k * k) * c)) / (1.0 - k * k)


def oval_field(x1: ArrayLike, x2: ArrayLike, sigma: float, b1: float, b2: float, nu: float, x_c: float,
               gain: float = 1.0) -> tuple[FloatArray, FloatArray]:
    """``(x1', x2')`` of (9.18) in the oval's frame (the circle (9.13) when ``b1 = b2``,
    ``nu = x_c = 0``)."""
    x1, x2 = np.asarray(x1, dtype=float), np.asarray(x2, dtype=float)
    eps = b1 / b2
    r = r_star(x1, x2, b1, b2, nu, x_c)
    xb = x1 - x_c * (1.0 - r / b1)
    e = np.exp(0.5 * nu * xb)
    rho = oval_rho(x1, x2, b1, b2, nu)
    d1 = -sigma * eps * x2 * e + gain * (x1 - x_c) * rho
    d2 = sigma * (xb / (eps * e) + x2 * x2 * e * nu * eps / 2.0) + gain * x2 * rho
    return d1, d2


def smoothstep(u: Any) -> Any:
    """``3u^2 - 2u^3`` on [0, 1], 0 below, 1 above (the penalty functions' shape)."""
    u = np.minimum(np.maximum(u, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


@jitable
def limit_cycle_force(x: Any, y: Any, hx: Any, hy: Any, perx: Any, pery: Any, ox: Any, oy: Any, ovx: Any, ovy: Any,
                      rx: Any, ry: Any, b1: float, b2: float, nu: float, x_c: float, f_max: float, f_min: float,
                      gain: float, w1: float, w2: float, w3: float, v_bar: float, theta: float, alpha0: float,
                      band: float) -> tuple[Any, Any, Any, Any]:
    """``(F_lc_x, F_lc_y, sigma, rho)`` on a walker at ``(x, y)`` heading ``(hx, hy)``,
    with the permanent force's heading ``(perx, pery)``, from a person at ``(ox, oy)``
    moving at ``(ovx, ovy)``, the route's direction at the waypoint closest to the person
    being ``(rx, ry)`` (a unit vector). Floats or numpy arrays alike (module docstring;
    no branches)."""
    # the person-to-walker line and the counter-clockwise direction h_+ (Fig 9.15)
    dx = x - ox
    dy = y - oy
    dist = np.sqrt(dx * dx + dy * dy) + TINY
    orx = dx / dist
    ory = dy / dist
    px_ = -ory
    py_ = orx
    # the direction of rotation (9.19) with the penalty functions of Fig 9.17
    speed = np.sqrt(ovx * ovx + ovy * ovy)
    hox = ovx / (speed + TINY)
    hoy = ovy / (speed + TINY)
    u4 = np.minimum(np.maximum(speed / v_bar, 0.0), 1.0)
    f4 = u4 * u4 * (3.0 - 2.0 * u4)
    cosb = np.minimum(np.maximum(hx * hox + hy * hoy, -1.0), 1.0)
    u5 = np.minimum(np.maximum(np.arccos(cosb) / theta, 0.0), 1.0)
    f5 = u5 * u5 * (3.0 - 2.0 * u5)
    f1 = px_ * perx + py_ * pery
    f2 = px_ * hx + py_ * hy
    f3 = -np.sign(px_ * hox + py_ * hoy) * f4 * f5
    sigma = 1.0 - 2.0 * ((w1 * f1 + w2 * f2 + w3 * f3) < 0.0)
    # the oval's heading: back along the route (9.20), or turned off the person-to-walker
    # line when the walker approaches on the side that would push it back (9.21)
    turn = ((sigma * f1) < 0.0) * ((hx * orx + hy * ory) < 0.0)
    ang = -sigma * alpha0
    tx = np.cos(ang) * orx - np.sin(ang) * ory
    ty = np.sin(ang) * orx + np.cos(ang) * ory
    ux = turn * tx - (1.0 - turn) * rx
    uy = turn * ty - (1.0 - turn) * ry
    # the walker in the oval's frame, the person at [x_c, 0]
    x1 = ux * dx + uy * dy + x_c
    x2 = -uy * dx + ux * dy
    eps = b1 / b2
    ex = np.exp(nu * x1)
    rho = 1.0 - (x1 / b1) ** 2 - (x2 / b2) ** 2 * ex
    a = x1 - x_c
    k = x_c / b1
    r = (a * k + np.sqrt(a * a + (1.0 - k * k) * (x2 * eps) ** 2 * ex)) / (1.0 - k * k)
    xb = x1 - x_c * (1.0 - r / b1)
    e = np.exp(0.5 * nu * xb)
    d1 = -sigma * eps * x2 * e + gain * (x1 - x_c) * rho
    d2 = sigma * (xb / (eps * e) + x2 * x2 * e * nu * eps / 2.0) + gain * x2 * rho
    norm = np.sqrt(d1 * d1 + d2 * d2) + TINY
    inside = rho >= 0.0
    u = np.minimum(np.maximum((rho + band) / (band + TINY), 0.0), 1.0)
    mag = (inside * (f_max - (f_max - f_min) * rho) + (1.0 - inside) * f_max * u * u * (3.0 - 2.0 * u)) / norm
    # back to the map's frame
    fx = mag * (ux * d1 - uy * d2)
    fy = mag * (uy * d1 + ux * d2)
    return fx, fy, sigma, rho


#: The plain (numpy) form of :func:`limit_cycle_force`, kept out of the names the kernels'
#: compilation rebinds (the numpy references call it on arrays).
PLAIN = {"limit_cycle_force": limit_cycle_force}


def route_directions(waypoints: FloatArray) -> FloatArray:
    """``(K, 2)``: the route's unit direction at each waypoint (towards the next; at the
    last one, from the one before; NaN for a single waypoint: the caller uses the
    walker's direction to it)."""
    wp = np.asarray(waypoints, dtype=float)
    if len(wp) < 2:
        return np.full((len(wp), 2), np.nan)
    d = np.diff(wp, axis=0)
    d = np.vstack([d, d[-1:]])
    n = np.hypot(d[:, 0], d[:, 1])[:, None]
    return d / np.where(n > 0.0, n, 1.0)
