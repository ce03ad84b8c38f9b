"""The social-force predictor (Helbing & Molnar 1995; the forms of thesis §9.4).

Each person ``i`` is a particle accelerated by

* the **driving force** ``(v0_i e_i - v_i) / tau`` towards their goal ``g_i``
  (``e_i = (g_i - p_i) / |g_i - p_i|``) at their recent speed ``v0_i``; the goal is
  ``context.goals`` where known, else the *apparent goal*: the point ``goal_distance``
  ahead of the person along their recent velocity;
* the **repulsion of every other person** ``j``: ``w(phi) A exp(-d_ij / B) n_ij``,
  ``d_ij`` the distance of the centres, ``n_ij`` the unit vector from ``j`` to ``i``
  (the gradient of the potential ``A B exp(-d / B)`` of §9.4 with ``U_0 = A B``,
  ``R = B``), weighted by the field-of-view factor
  ``w(phi) = lambda + (1 - lambda) (1 + cos phi) / 2`` (``phi`` the angle between
  ``e_i`` and the direction to ``j``: someone behind pushes ``lambda`` times as hard as
  someone ahead; Helbing, Farkas & Vicsek 2000's continuous form of Helbing & Molnar's
  field of view);
* the **repulsion of the walls**: ``A_w exp(-d / B_w)`` away from the closest point of
  each segment (isotropic);
* the **repulsion of the walkers** of ``context.robots``, moved at constant velocity:
  the people's form with ``A_r``, ``B_r`` and the same field-of-view weight.

The speed is capped at ``max_speed_factor`` times the desired speed (Helbing & Molnar's
``1.3 v0``), but never below ``min_speed_cap`` so that a standing person can step aside.
Integrated with semi-implicit Euler (velocity first, then position with the new velocity)
at ``dt / substeps``; the positions at every ``dt`` are returned.

Missing observations: the initial state is that of
:func:`~sharewalk.prediction.base.current_state` (the velocity fitted on the last
``fit_steps`` valid observations, the position extrapolated from the last one to the
last instant); a person seen once starts standing (desired speed 0: they only move when
pushed); people never seen get NaN rows and exert no force.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._params import ParameterError, param, validate
from .base import FloatArray, SceneContext, check_inputs, current_state

_HM95 = "Helbing & Molnar 1995, Phys. Rev. E 51:4282"


@dataclass(frozen=True, kw_only=True)
class SocialForceParams:
    """Parameters of :class:`SocialForcePredictor`.

    The repulsions are Helbing & Molnar 1995's (``V0 = 2.1 m^2/s^2``, ``sigma = 0.3 m``
    between people; ``U0 = 10 m^2/s^2``, ``R = 0.2 m`` for walls), written as the
    force ``(V0 / sigma) exp(-d / sigma)`` of a circular potential (they used an
    elliptical one), so ``A = 7 m/s^2`` and ``A_w = 50 m/s^2``.
    """

    tau: float = param(0.5, unit="s", symbol="tau", source=_HM95,
                       doc="relaxation time of the driving force", gt=0.0, le=100.0)
    people_strength: float = param(7.0, unit="m/s^2", symbol="A", source=_HM95 + " (V0 / sigma = 2.1 / 0.3)",
                            doc="repulsion between two people at contact distance 0", ge=0.0, le=1e4)
    people_range: float = param(0.3, unit="m", symbol="B", source=_HM95 + " (sigma)",
                         doc="range of the repulsion between people", gt=0.0, le=100.0)
    fov_weight: float = param(0.5, unit="", symbol="lambda", source=_HM95 + " (c = 0.5 outside the field of view)",
                              doc="weight of the repulsion of someone behind (1: isotropic)", ge=0.0, le=1.0)
    wall_strength: float = param(50.0, unit="m/s^2", symbol="A_w", source=_HM95 + " (U0 / R = 10 / 0.2)",
                                 doc="repulsion of a wall at distance 0", ge=0.0, le=1e5)
    wall_range: float = param(0.2, unit="m", symbol="B_w", source=_HM95 + " (R)",
                              doc="range of the repulsion of a wall", gt=0.0, le=100.0)
    robot_strength: float = param(7.0, unit="m/s^2", symbol="A_r", source="chosen (as a person)",
                                  doc="repulsion of a walker at distance 0", ge=0.0, le=1e4)
    robot_range: float = param(0.3, unit="m", symbol="B_r", source="chosen (as a person)",
                               doc="range of the repulsion of a walker", gt=0.0, le=100.0)
    max_speed_factor: float = param(1.3, unit="", symbol="v_max / v0", source=_HM95,
                                    doc="speed cap as a multiple of the desired speed", ge=1.0, le=10.0)
    min_speed_cap: float = param(0.5, unit="m/s", symbol="", source="chosen",
                                 doc="the speed cap is never below this (a standing person can be pushed aside)",
                                 ge=0.0, le=10.0)
    goal_distance: float = param(20.0, unit="m", symbol="", source="chosen (far ahead: 4 s at 5 m/s)",
                                 doc="the apparent goal lies this far ahead along the recent velocity", gt=0.0,
                                 le=1e4)
    goal_radius: float = param(0.2, unit="m", symbol="", source="chosen",
                               doc="a person this close to their goal no longer drives towards it", ge=0.0,
                               le=100.0)
    fit_steps: int = param(2, unit="", symbol="", source="as the constant-velocity baseline",
                           doc="observations the initial velocity is fitted on (least squares)", ge=2, le=1000)
    substeps: int = param(4, unit="", symbol="", source="chosen (0.1 s at dt = 0.4 s)",
                          doc="integration steps per prediction step", ge=1, le=1000)

    def __post_init__(self) -> None:
        validate(self)
        for name in ("fit_steps", "substeps"):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value:
                raise ParameterError(name, f"expected an integer, got {value!r}")


def _repulsion(px: FloatArray, py: FloatArray, ox: FloatArray, oy: FloatArray, ex: FloatArray, ey: FloatArray,
               strength: float, rng: float, lam: float, self_mask: FloatArray | None) -> tuple[FloatArray, FloatArray]:
    """Sum of ``w(phi) A exp(-d / B) n`` on each of the n points ``(px, py)`` from the m
    points ``(ox, oy)``, ``n`` the unit vector from the other to the point (0 when they
    coincide), ``w`` the field-of-view weight of the headings ``(ex, ey)`` (0 rows: no
    heading, ``w = (1 + lambda) / 2``). ``self_mask`` (n, n): ``inf`` on the diagonal
    when the others are the points themselves."""
    dx = px[:, None] - ox[None, :]
    dy = py[:, None] - oy[None, :]
    d2 = dx * dx + dy * dy
    if self_mask is not None:
        d2 = d2 + self_mask
    dist = np.sqrt(d2)
    inv = 1.0 / np.maximum(dist, 1e-12)
    nx, ny = dx * inv, dy * inv
    cos_phi = -(ex[:, None] * nx + ey[:, None] * ny)              # heading . direction to the other
    mag = (strength * np.exp(-dist / rng)) * (lam + (1.0 - lam) * 0.5 * (1.0 + cos_phi))
    return (mag * nx).sum(axis=1), (mag * ny).sum(axis=1)


def _wall_repulsion(px: FloatArray, py: FloatArray, walls: FloatArray, strength: float,
                    rng: float) -> tuple[FloatArray, FloatArray]:
    """Sum over the segments of ``A_w exp(-d / B_w)`` away from each closest point."""
    ax, ay = walls[:, 0], walls[:, 1]
    abx, aby = walls[:, 2] - ax, walls[:, 3] - ay
    length2 = abx * abx + aby * aby
    inv_len2 = np.where(length2 > 0.0, 1.0 / np.where(length2 > 0.0, length2, 1.0), 0.0)
    apx = px[:, None] - ax[None, :]
    apy = py[:, None] - ay[None, :]
    s = np.clip((apx * abx + apy * aby) * inv_len2, 0.0, 1.0)
    dx, dy = apx - s * abx, apy - s * aby
    dist = np.sqrt(dx * dx + dy * dy)
    mag = strength * np.exp(-dist / rng) / np.maximum(dist, 1e-12)
    return (mag * dx).sum(axis=1), (mag * dy).sum(axis=1)


@dataclass(frozen=True)
class SocialForcePredictor:
    """People walk towards their (apparent) goal and avoid each other, the walls and the
    walkers; see the module docstring for the model and the handling of missing
    observations."""

    params: SocialForceParams = SocialForceParams()

    def predict(self, history: ArrayLike, horizon_steps: int, dt: float, *,
                context: SceneContext | None = None) -> FloatArray:
        """``(N, horizon_steps, 2)`` predicted positions [m]; see :class:`~sharewalk.prediction.base.Predictor`."""
        pr = self.params
        h = check_inputs(history, horizon_steps, dt, context)
        n_people = h.shape[0]
        out = np.full((n_people, horizon_steps, 2), np.nan)
        position, velocity, seen = current_state(h, dt, pr.fit_steps)
        idx = np.flatnonzero(seen)
        if idx.size == 0:
            return out
        px, py = position[idx, 0].copy(), position[idx, 1].copy()
        vx, vy = velocity[idx, 0].copy(), velocity[idx, 1].copy()
        speed0 = np.sqrt(vx * vx + vy * vy)
        inv0 = 1.0 / np.maximum(speed0, 1e-300)
        gx, gy = px + vx * inv0 * pr.goal_distance, py + vy * inv0 * pr.goal_distance
        if context is not None and context.goals is not None:
            known = context.goals[idx]
            ok = np.isfinite(known).all(axis=1)
            gx[ok], gy[ok] = known[ok, 0], known[ok, 1]
        cap = np.maximum(pr.max_speed_factor * speed0, pr.min_speed_cap)
        walls = context.walls if context is not None else np.zeros((0, 4))
        robots = context.robots if context is not None else np.zeros((0, 4))
        n = idx.size
        self_mask = np.diag(np.full(n, np.inf)) if n > 1 and pr.people_strength > 0.0 else None
        step = dt / pr.substeps
        inv_tau = 1.0 / pr.tau
        for k in range(horizon_steps):
            for s in range(pr.substeps):
                t = (k * pr.substeps + s) * step                  # time since the last instant
                tx, ty = gx - px, gy - py
                d_goal = np.sqrt(tx * tx + ty * ty)
                scale = np.where(d_goal > pr.goal_radius, 1.0 / np.maximum(d_goal, 1e-300), 0.0)
                ex, ey = tx * scale, ty * scale
                ax = (speed0 * ex - vx) * inv_tau
                ay = (speed0 * ey - vy) * inv_tau
                if self_mask is not None:
                    fx, fy = _repulsion(px, py, px, py, ex, ey, pr.people_strength, pr.people_range, pr.fov_weight,
                                        self_mask)
                    ax, ay = ax + fx, ay + fy
                if walls.shape[0] and pr.wall_strength > 0.0:
                    fx, fy = _wall_repulsion(px, py, walls, pr.wall_strength, pr.wall_range)
                    ax, ay = ax + fx, ay + fy
                if robots.shape[0] and pr.robot_strength > 0.0:
                    fx, fy = _repulsion(px, py, robots[:, 0] + robots[:, 2] * t, robots[:, 1] + robots[:, 3] * t,
                                        ex, ey, pr.robot_strength, pr.robot_range, pr.fov_weight, None)
                    ax, ay = ax + fx, ay + fy
                vx, vy = vx + step * ax, vy + step * ay
                sp = np.sqrt(vx * vx + vy * vy)
                limit = np.minimum(1.0, cap / np.maximum(sp, 1e-300))
                vx, vy = vx * limit, vy * limit
                px, py = px + step * vx, py + step * vy
            out[idx, k, 0] = px
            out[idx, k, 1] = py
        return out
