"""The social forces of thesis §9.4-9.5 on every walker of a batch of groups.

* attraction to the current waypoint, ``F_a = -grad(kappa_a d_wp)``: magnitude
  ``kappa_a``, towards the waypoint;
* repulsion from the closest point of each obstacle and its vortex field
  (:class:`~sharewalk.group.field.ObstacleField`, prepared once from the map);
* repulsion from the other walkers of the group, ``F_h = -grad(U_0^h exp(-d_h / R_h))``;
* cohesion towards the group's centroid, piecewise linear between ``d_1`` and ``d_2``.

``F_per = F_a + sum(F_obs + F_vortex)`` is the permanent force (it depends only on the
map and the waypoints), ``F_tot = F_per + F_c + sum F_h`` the total (§9.5.3, §9.6).

Every pairwise term is vectorized: walkers against walkers as (G, n, n) arrays (groups
laid out in consecutive blocks of ``n``), walkers against obstacles in one compiled
kernel. Walkers that are not ``present`` (arrived, or with a broken position) exert no
force and get none.

:func:`potential` is the scalar field whose negative gradient is the attraction plus the
obstacles' repulsion (without the vortex, which is not a gradient): the ``U`` of
Theorem 10, for the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .field import ObstacleField
from .params import CohesionParams, ForceParams

FloatArray = NDArray[np.float64]

#: The force components :func:`social_forces` returns, in this order (x and y each).
COMPONENTS = ("a", "obs", "vortex", "h", "c")


@dataclass(frozen=True)
class Forces:
    """Every force on every walker, (B,) arrays of x and y components;
    ``obstacle_distance``: the signed distance [m] from the force point to the nearest
    obstacle (``inf`` without obstacles, negative inside one); ``nearest_walker``: the
    distance [m] to the nearest other present walker of the group (``inf`` alone)."""

    a: tuple[FloatArray, FloatArray]
    obs: tuple[FloatArray, FloatArray]
    vortex: tuple[FloatArray, FloatArray]
    h: tuple[FloatArray, FloatArray]
    c: tuple[FloatArray, FloatArray]
    obstacle_distance: FloatArray
    nearest_walker: FloatArray

    @property
    def permanent(self) -> tuple[FloatArray, FloatArray]:
        """``F_per = F_a + sum (F_obs + F_vortex)`` (§9.6)."""
        return (self.a[0] + self.obs[0] + self.vortex[0], self.a[1] + self.obs[1] + self.vortex[1])

    @property
    def total(self) -> tuple[FloatArray, FloatArray]:
        """``F_tot = F_a + F_c + sum (F_obs + F_vortex) + sum F_h`` (§9.6)."""
        px, py = self.permanent
        return (px + self.c[0] + self.h[0], py + self.c[1] + self.h[1])


def attraction(px: FloatArray, py: FloatArray, wx: FloatArray, wy: FloatArray,
               kappa_a: float) -> tuple[FloatArray, FloatArray]:
    """``F_a = kappa_a (w - p) / |w - p|`` (0 at the waypoint itself)."""
    dx, dy = wx - px, wy - py
    d = np.hypot(dx, dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(d > 0.0, kappa_a / d, 0.0)
    return k * dx, k * dy


def walker_repulsion(px: FloatArray, py: FloatArray, present: NDArray[np.bool_], group_size: int,
                     u0: float, r: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Sum over the other present walkers of the group of
    ``(u0 / r) exp(-d / r) (p_i - p_j) / d``, and the distance to the nearest one (``inf``
    alone). Coincident walkers (d = 0) push each other in no defined direction: no force."""
    n = group_size
    x = np.where(present, px, np.nan).reshape(-1, n)
    y = np.where(present, py, np.nan).reshape(-1, n)
    dx = x[:, :, None] - x[:, None, :]
    dy = y[:, :, None] - y[:, None, :]
    d = np.hypot(dx, dy)
    pair = np.isfinite(d) & ~np.eye(n, dtype=bool)[None]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        k = np.where(pair & (d > 0.0), (u0 / r) * np.exp(-d / r) / d, 0.0)
        fx = (k * np.where(pair, dx, 0.0)).sum(axis=2).reshape(-1)
        fy = (k * np.where(pair, dy, 0.0)).sum(axis=2).reshape(-1)
    nearest = np.where(pair, d, np.inf).min(axis=2).reshape(-1)
    return fx, fy, nearest


def cohesion(px: FloatArray, py: FloatArray, cx: FloatArray, cy: FloatArray,
             params: CohesionParams) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``F_c`` towards the centroid estimate ``(cx, cy)``: 0 within ``d_1``,
    ``F_max (d_c - d_1) / (d_2 - d_1)`` between, ``F_max`` beyond (§9.4); and ``d_c``."""
    dx, dy = cx - px, cy - py
    d = np.hypot(dx, dy)
    mag = params.f_max * np.clip((d - params.d1) / (params.d2 - params.d1), 0.0, 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(d > params.d1, mag / d, 0.0)
    return k * dx, k * dy, d


def social_forces(px: FloatArray, py: FloatArray, wx: FloatArray, wy: FloatArray, cx: FloatArray, cy: FloatArray,
                  present: NDArray[np.bool_], group_size: int, field: ObstacleField | None,
                  forces: ForceParams, cohesion_params: CohesionParams) -> Forces:
    """Every force of §9.4-9.5 on the walkers at ``(px, py)`` (their footprint centres),
    each attracted by its waypoint ``(wx, wy)`` and held to its centroid estimate
    ``(cx, cy)``."""
    zero = np.zeros_like(px)
    gone = ~present
    pxs, pys = np.where(present, px, 0.0), np.where(present, py, 0.0)
    fa = attraction(pxs, pys, wx, wy, forces.kappa_a)
    if field is None:
        fobs, fvor, dist = (zero, zero), (zero, zero), np.full_like(px, np.inf)
    else:
        ox, oy, vx, vy, dist = field.forces(pxs, pys, wx, wy, forces.u0_obs, forces.r_obs, forces.vortex)
        fobs, fvor = (ox, oy), (vx, vy)
        dist = np.where(present, dist, np.nan)
    hx, hy, nearest = walker_repulsion(px, py, present, group_size, forces.u0_h, forces.r_h)
    ccx, ccy, _ = cohesion(pxs, pys, np.where(present, cx, 0.0), np.where(present, cy, 0.0), cohesion_params)

    def keep(f: tuple[FloatArray, FloatArray]) -> tuple[FloatArray, FloatArray]:
        return (np.where(gone, 0.0, f[0]), np.where(gone, 0.0, f[1]))

    return Forces(a=keep(fa), obs=keep(fobs), vortex=keep(fvor), h=keep((hx, hy)), c=keep((ccx, ccy)),
                  obstacle_distance=dist, nearest_walker=np.where(present, nearest, np.inf))


def potential(px: FloatArray, py: FloatArray, wx: FloatArray, wy: FloatArray, field: ObstacleField | None,
              forces: ForceParams) -> FloatArray:
    """``U = kappa_a d_wp + sum_i U_0^obs exp(-d_obs,i / R_obs)`` (§9.4) over the obstacles
    within the field's range: the potential whose negative gradient is ``F_a + sum F_obs``
    (Theorem 10's ``U``)."""
    u = forces.kappa_a * np.hypot(px - wx, py - wy)
    if field is not None:
        u = u + forces.u0_obs * field.potential_sum(px, py, forces.r_obs)
    return u


def heading_of(fx: FloatArray, fy: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Unit vector and magnitude of a force ((0, 0) where it vanishes)."""
    mag = np.hypot(fx, fy)
    with np.errstate(invalid="ignore", divide="ignore"):
        ux = np.where(mag > 0.0, fx / mag, 0.0)
        uy = np.where(mag > 0.0, fy / mag, 0.0)
    return ux, uy, mag
