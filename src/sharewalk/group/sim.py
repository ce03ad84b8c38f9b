"""The group loop: walkers of chapter 9 with their users and the social-force
automaton, stepped together; groups stacked on the batch axis for Monte Carlo.

Each step: the controller sees every walker's pose and speed, computes the forces and
its command (:class:`~sharewalk.group.controller.SocialForceController`); each user reads
the tablet's arrow (the cue ``heading_ref``) and pushes and steers
(:class:`~sharewalk.group.users.GroupUsers`); the plant applies the working mode
(:class:`~sharewalk.models.acceleration.AccelerationWalker`). A walker stops when it
arrives (within ``goal_radius`` of the last waypoint: it leaves the group) or collides
(its footprint disc touches an obstacle or another walker's disc) with
``stop_on_collision``; a stopped walker takes no part in the others' forces.

The result is a :class:`~sharewalk.sim.result.Result` like a single-walker run's: the
``(T, B)`` log (``x``, ``y``, ``theta``, ``v``, ``omega``, ``authority``, ``active``,
the route frame ``s``, ``l_y``, ``distance``, ``e_theta`` = the angle from ``h_U`` to the
heading, the plant's ``a``, ``brake``, ``steer`` and the controller's signals as
``ctrl.<name>``: the mode, every force, the centroid), the core metrics of
:func:`sharewalk.metrics.core.compute_metrics` over the route, and the group metrics of
:func:`group_metrics`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._params import ParameterError, param, validate
from ..contract import Observation
from ..geometry.path import Path
from ..metrics.core import compute_metrics
from ..models.acceleration import AccelerationWalker, AccelState
from ..sim.result import Result
from . import consensus
from .controller import MODE_ROLES, SocialForceController
from .users import GroupUsers

FloatArray = NDArray[np.float64]

#: Walker-rows of the in-memory log beyond which ``log_every`` is raised (as the
#: single-walker loop's :data:`~sharewalk.sim.loop.AUTO_LOG_ROWS`).
AUTO_LOG_ROWS = 1_000_000
MAX_STEPS = 2_000_000


@dataclass(frozen=True, kw_only=True)
class GroupSimSettings:
    """``[sim]`` of a group scenario: rates and stopping rules."""

    dt: float = param(0.007, unit="s", symbol="T_s", source="§3.2 (the FriWalk's 7 ms control period)",
                      doc="control and integration step", ge=1e-4, le=0.1)
    duration: float = param(120.0, unit="s", symbol="", source="chosen", doc="maximum simulated time",
                            gt=0.0, le=86_400.0)
    log_every: int | None = param(None, unit="", symbol="", source="chosen",
                                  doc=f"log one step in this many (metrics of the group count every step); unset: 1, "
                                      f"or the fewest that keep the log within {AUTO_LOG_ROWS:,} walker-rows",
                                  ge=1, le=MAX_STEPS)
    stop_on_collision: bool = param(True, unit="", doc="stop a walker when its footprint touches an obstacle "
                                                       "or another walker's")

    def __post_init__(self) -> None:
        validate(self)
        if self.steps > MAX_STEPS:
            raise ParameterError("duration", f"{self.duration:g} s at dt = {self.dt:g} s is {self.steps:,} steps; "
                                 f"at most {MAX_STEPS:,} are simulated")

    @property
    def steps(self) -> int:
        return max(1, int(round(self.duration / self.dt)))

    def log_interval(self, batch: int) -> int:
        if self.log_every is not None:
            return self.log_every
        return max(1, math.ceil(batch * (self.steps + 1) / AUTO_LOG_ROWS))


class _Accumulators:
    """The group metrics counted at every step (not only the logged ones)."""

    def __init__(self, batch: int) -> None:
        self.min_clearance = np.full(batch, np.inf)
        self.min_walker = np.full(batch, np.inf)
        self.collided = np.zeros(batch, dtype=bool)
        self.arrival = np.full(batch, np.nan)
        self.roles = {role: np.zeros(batch, dtype=np.int64) for role in ("user", "robot", "braking")}
        self.steps = np.zeros(batch, dtype=np.int64)
        self.max_spread = np.zeros(batch)


def simulate_group(controller: SocialForceController, users: GroupUsers, pose: ArrayLike,
                   settings: GroupSimSettings | None = None, *, walker: AccelerationWalker | None = None,
                   speed: ArrayLike = 0.0, route: Path | None = None, world: Any = None,
                   progress: Callable[[float], None] | None = None, info: dict[str, Any] | None = None) -> Result:
    """Simulate the walkers at ``pose`` (``(B, 3)``: ``[x, y, theta]``, ``B`` a multiple of
    the controller's group size) from ``speed`` [m/s].

    ``route`` is the reference the log's frame columns (``s``, ``l_y``, ``distance``) and
    the core metrics measure against (default: the line through the waypoints); ``world``
    (a :class:`~sharewalk.sim.world.World`) is drawn by the figures.
    """
    settings = settings or GroupSimSettings()
    walker = walker or AccelerationWalker(controller.geometry)
    p0 = np.asarray(pose, dtype=float).reshape(-1, 3)
    b = len(p0)
    if len(users.models) != b:
        raise ValueError(f"expected one user per walker ({b}), got {len(users.models)}")
    if route is None:
        route = _route(controller.waypoints, p0)
    dt = settings.dt
    steps = settings.steps
    every = settings.log_interval(b)
    radius = controller.geometry.footprint_radius
    state = walker.init(p0, speed)
    active = np.ones(b, dtype=bool)
    omega = np.zeros(b)
    obs = walker.observe(state, 0.0, omega)
    cstate = controller.init(b, obs)
    acc = _Accumulators(b)
    log = _Log(steps // every + 1, b)
    proj = route.project(state.x, state.y)
    t = 0.0
    for k in range(steps):
        t = k * dt
        nan = np.where(active, 0.0, np.nan)
        obs = Observation(t=t, x=state.x + nan, y=state.y + nan, theta=state.theta + nan, v=state.v, omega=omega)
        cstate, cmd = controller.step(cstate, obs, dt)
        sig = cmd.signals
        _count(acc, active, sig, radius, controller.group_size, state)
        if settings.stop_on_collision:
            active &= ~acc.collided
        arrived = controller.arrived(cstate) & active
        acc.arrival[arrived & np.isnan(acc.arrival)] = t
        active &= ~arrived
        cues = {name: cmd.actuators[name] for name in controller.cues}
        intent = users.step(obs, cues)
        new, motion = walker.step(state, intent, cmd, dt)
        if k % every == 0:
            proj = route.project(state.x, state.y) if k % (25 * every) == 0 else route.track(state.x, state.y, proj)
            log.write(t, state, omega, active, cmd, motion, proj)
        keep = active
        state = AccelState(*(np.where(keep, n, o) for n, o in zip(new, state, strict=True)))
        state = state._replace(v=np.where(keep, state.v, 0.0))
        omega = np.where(keep, motion.omega, 0.0)
        if progress is not None and k % 2000 == 0:
            progress(k / steps)
        if not active.any():
            break
    columns = log.columns()
    completed = ~np.isnan(acc.arrival)
    metrics, per = compute_metrics(columns, path_length=route.length, dt=every * dt, completed=completed,
                                   collided=acc.collided,
                                   min_clearance=None if world is None and controller.field is None else acc.min_clearance,
                                   steps=acc.steps, step_dt=dt)
    metrics.update(group_metrics(acc, controller.group_size))
    result_info = {"strategy": "social_force", "vehicle": walker.name, "group_size": controller.group_size,
                   "groups": b // controller.group_size, "waypoints": controller.waypoints.tolist(),
                   "plots": ("group",), "thresholds": dict(controller.plot_thresholds)}
    result_info.update(info or {})
    if progress is not None:
        progress(1.0)
    return Result(log=columns, metrics=metrics, per_walker=per, path=route, world=world, settings=settings,
                  info=result_info)


def _route(waypoints: FloatArray, pose: FloatArray) -> Path:
    """The line of the group's start and its waypoints: a G1 spline through the start's
    centroid and the waypoints (the reference of ``l_y``)."""
    start = pose[:, :2].mean(axis=0)
    pts = np.vstack([start, waypoints])
    keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-6])
    pts = pts[keep]
    if len(pts) < 2:
        pts = np.vstack([pts, pts[-1] + [1.0, 0.0]])
    return Path.from_waypoints(pts)


def _count(acc: _Accumulators, active: NDArray[np.bool_], sig: dict[str, FloatArray], radius: float, n: int,
           state: AccelState) -> None:
    clearance = np.asarray(sig["obstacle_distance"]) - radius
    nearest = np.asarray(sig["nearest_walker"])
    clearance = np.where(active, clearance, np.inf)
    gap = np.where(active, nearest - 2.0 * radius, np.inf)
    acc.min_clearance = np.fmin(acc.min_clearance, clearance)
    acc.min_walker = np.fmin(acc.min_walker, np.where(active, nearest, np.inf))
    acc.collided |= active & ((clearance < 0.0) | (gap < 0.0))
    mode = np.asarray(sig["mode"]).astype(int)
    for m, role in MODE_ROLES.items():
        acc.roles[role] += active & (mode == m)
    acc.steps += active
    fx = np.asarray(sig["force_x"])
    fy = np.asarray(sig["force_y"])
    cx, cy = consensus.exact_centroid(fx, fy, active, n)
    spread = np.where(active, np.hypot(fx - cx, fy - cy), 0.0)
    acc.max_spread = np.maximum(acc.max_spread, np.nan_to_num(spread))


def group_metrics(acc: _Accumulators, group_size: int) -> dict[str, Any]:
    """The metrics over the group(s): ``collisions`` (walkers whose footprint touched an
    obstacle or another walker), ``min_clearance_m`` (footprint to the obstacles),
    ``min_walker_distance_m`` (between footprint centres), ``goal_reached_fraction``,
    ``time_to_goal_s`` (the mean arrival time of the walkers that arrived),
    ``group_time_to_goal_s`` (the last arrival, ``None`` unless every walker arrived),
    ``mode_fractions`` (user, robot, braking: shares of the walker-steps),
    ``max_group_spread_m`` (the largest distance of a walker from its group's centroid)."""
    arrived = ~np.isnan(acc.arrival)
    total = max(int(acc.steps.sum()), 1)
    finite = np.isfinite(acc.min_walker)
    clear = np.isfinite(acc.min_clearance)
    return {
        "collisions": int(acc.collided.sum()),
        "min_clearance_m": float(acc.min_clearance[clear].min()) if clear.any() else None,
        "min_walker_distance_m": float(acc.min_walker[finite].min()) if finite.any() else None,
        "goal_reached_fraction": float(arrived.mean()),
        "time_to_goal_s": float(acc.arrival[arrived].mean()) if arrived.any() else None,
        "group_time_to_goal_s": float(acc.arrival.max()) if arrived.all() else None,
        "mode_fractions": {role: float(c.sum()) / total for role, c in acc.roles.items()},
        "max_group_spread_m": float(acc.max_spread.max()),
        "group_size": group_size,
        "groups": len(acc.steps) // group_size,
    }


class _Log:
    """The preallocated ``(T, B)`` columns of the logged rows."""

    def __init__(self, rows: int, batch: int) -> None:
        self.rows, self.batch, self.n = rows, batch, 0
        self.cols: dict[str, FloatArray] = {}

    def _put(self, name: str, value: Any) -> None:
        col = self.cols.get(name)
        if col is None:
            col = self.cols[name] = np.full((self.rows, self.batch), np.nan)
        col[self.n] = value

    def write(self, t: float, state: AccelState, omega: FloatArray, active: NDArray[np.bool_], cmd: Any, motion: Any,
              proj: Any) -> None:
        if self.n >= self.rows:
            return
        for name, value in (("t", t), ("x", state.x), ("y", state.y), ("theta", state.theta), ("v", state.v),
                            ("omega", omega), ("active", active.astype(float)), ("authority", cmd.authority),
                            ("s", proj.s), ("l_y", proj.l_y), ("distance", proj.distance),
                            ("e_theta", cmd.signals["e_theta"]), ("a", motion.a),
                            ("brake", motion.braking.astype(float)), ("steer", motion.steering.astype(float)),
                            ("mode", cmd.signals["mode"])):
            self._put(name, value)
        for name, value in cmd.signals.items():
            self._put("ctrl." + name, value)
        self.n += 1

    def columns(self) -> dict[str, FloatArray]:
        return {k: v[: self.n] for k, v in self.cols.items()}
