"""The group loop: walkers of chapter 9 with their users and the social-force
automaton, stepped together; groups stacked on the batch axis for Monte Carlo.

Each step: the controller sees every walker's pose and speed, computes the forces and
its command (a :class:`~sharewalk.contract.GroupController` such as
:class:`~sharewalk.group.controller.SocialForceController`); each user reads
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

from .. import kernels
from .._params import ParameterError, param, validate
from ..contract import GroupController, Observation
from ..geometry.angles import wrap_angle
from ..geometry.path import Path
from ..kernels import kernel
from ..metrics.core import compute_metrics
from ..models.acceleration import AccelerationWalker, AccelState
from ..people import ENCOUNTER_M, PERSON_RADIUS_M  # noqa: F401  (ENCOUNTER_M re-exported)
from ..sim.loop import pedestrian_pair_metrics
from ..sim.result import Result
from . import consensus
from .controller import MODE_BRAKING, MODE_ROBOT, MODE_ROBOT_MINIMUM, MODE_USER, StepSignals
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
    person_radius: float = param(PERSON_RADIUS_M, unit="m", symbol="", source="chosen (a person's body disc)",
                                 doc="a walker's footprint within this of a person's centre is a contact "
                                     "(pedestrian_collisions)", gt=0.0, le=2.0)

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


#: Rows of the per-step group statistics (:func:`step_statistics`), counted at every step.
#: ``stop``: the walkers that stop at this step (they arrived, or collided with
#: ``stop_on_collision``).
STAT_ROWS = ("min_clearance", "min_walker", "collided", "steps", "user", "robot", "braking", "max_spread", "stop")


def initial_statistics(batch: int) -> FloatArray:
    acc = np.zeros((len(STAT_ROWS), batch))
    acc[0:2] = np.inf
    return acc


def step_statistics_reference(acc: FloatArray, active: FloatArray, obstacle_distance: FloatArray,
                              nearest: FloatArray, mode: FloatArray, fx: FloatArray, fy: FloatArray,
                              arrived: FloatArray, radius: float, group_size: int, stop_on_collision: bool
                              ) -> FloatArray:
    """The statistics ``acc`` (rows :data:`STAT_ROWS`) updated with one step of the
    ``active`` walkers: the footprint's clearance from the obstacles and the distance
    between footprint centres (a contact: clearance < 0 or two discs overlapping), the
    steps in each role (:data:`~sharewalk.group.controller.MODE_ROLES`), the largest
    distance of a walker from its group's centroid (of the active walkers); ``stop``: the
    active walkers that arrived, or collided with ``stop_on_collision``."""
    on = active > 0.5
    out = acc.copy()
    clearance = np.where(on, obstacle_distance - radius, np.inf)
    near = np.where(on, nearest, np.inf)
    out[0] = np.fmin(acc[0], clearance)
    out[1] = np.fmin(acc[1], near)
    out[2] = np.where(on & ((clearance < 0.0) | (near < 2.0 * radius)), 1.0, acc[2])
    out[3] = acc[3] + on
    out[4] = acc[4] + (on & (mode == MODE_USER))
    out[5] = acc[5] + (on & ((mode == MODE_ROBOT) | (mode == MODE_ROBOT_MINIMUM)))
    out[6] = acc[6] + (on & (mode == MODE_BRAKING))
    cx, cy = consensus.exact_centroid(fx, fy, on, group_size)
    spread = np.where(on, np.hypot(fx - cx, fy - cy), 0.0)
    out[7] = np.maximum(acc[7], spread)
    out[8] = on & ((arrived > 0.5) | ((out[2] > 0.5) & stop_on_collision))
    return out


def _statistics_example() -> tuple[object, ...]:
    acc = initial_statistics(6)
    acc[2, 1] = 1.0
    acc[7, 0] = 0.5
    active = np.array([1.0, 1.0, 0.0, 1.0, 1.0, 1.0])
    dist = np.array([0.3, 0.5, np.nan, 0.41, 2.0, np.inf])
    near = np.array([1.0, 0.7, np.inf, 2.0, 3.0, np.inf])
    mode = np.array([4.0, 3.0, 0.0, 2.0, 1.0, 4.0])
    fx = np.array([0.0, 1.0, 5.0, 2.0, 0.0, -1.0])
    fy = np.array([0.0, 0.0, 5.0, 1.0, 3.0, 0.0])
    arrived = np.array([0.0, 1.0, 0.0, 0.0, 0.0, 1.0])
    return (acc, active, dist, near, mode, fx, fy, arrived, 0.4, 3, True)


@kernel("group.step_statistics", step_statistics_reference, example=_statistics_example)
def step_statistics(acc: FloatArray, active: FloatArray, obstacle_distance: FloatArray, nearest: FloatArray,
                    mode: FloatArray, fx: FloatArray, fy: FloatArray, arrived: FloatArray, radius: float,
                    group_size: int, stop_on_collision: bool) -> FloatArray:
    b = len(active)
    out = acc.copy()
    n = group_size
    for g in range(b // n):
        sx = 0.0
        sy = 0.0
        cnt = 0
        for i in range(g * n, g * n + n):
            if active[i] > 0.5:
                sx += fx[i]
                sy += fy[i]
                cnt += 1
        for i in range(g * n, g * n + n):
            out[8, i] = 0.0
            if not active[i] > 0.5:
                continue
            clearance = obstacle_distance[i] - radius
            if clearance < out[0, i]:
                out[0, i] = clearance
            if nearest[i] < out[1, i]:
                out[1, i] = nearest[i]
            if clearance < 0.0 or nearest[i] < 2.0 * radius:
                out[2, i] = 1.0
            out[3, i] += 1.0
            m = mode[i]
            if m == 4.0:
                out[4, i] += 1.0
            elif m == 3.0 or m == 1.0:
                out[5, i] += 1.0
            elif m == 2.0:
                out[6, i] += 1.0
            spread = math.hypot(fx[i] - sx / cnt, fy[i] - sy / cnt)
            if spread > out[7, i]:
                out[7, i] = spread
            if arrived[i] > 0.5 or (stop_on_collision and out[2, i] > 0.5):
                out[8, i] = 1.0
    return out


def simulate_group(controller: GroupController, users: GroupUsers, pose: ArrayLike,
                   settings: GroupSimSettings | None = None, *, walker: AccelerationWalker | None = None,
                   speed: ArrayLike = 0.0, route: Path | None = None, world: Any = None,
                   progress: Callable[[float], None] | None = None, info: dict[str, Any] | None = None,
                   crowd: Any = None) -> Result:
    """Simulate the walkers at ``pose`` (``(B, 3)``: ``[x, y, theta]``, ``B`` a multiple of
    the controller's group size) from ``speed`` [m/s].

    ``route`` is the reference the log's frame columns (``s``, ``l_y``, ``distance``) and
    the core metrics measure against (default: the line through the waypoints); ``world``
    (a :class:`~sharewalk.sim.world.World`) is drawn by the figures. ``crowd`` (a
    :class:`~sharewalk.group.people.Crowd`: scripted, replayed or reacting people) moves
    among the walkers: each group perceives its own people (``Observation.people``), the
    log keeps them (``people_x``, ``people_y``, ``people_vx``, ``people_vy``: ``(T, G,
    P)`` arrays in ``Result.info["people"]``) and the metrics count the encounters.
    """
    kernels.activate()  # the compiled kernels, as the single-walker loop (sharewalk.kernels)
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
    active_f = np.ones(b)
    omega = np.zeros(b)
    obs = walker.observe(state, 0.0, omega)
    cstate = controller.init(b, obs)
    acc = initial_statistics(b)
    arrival = np.full(b, np.nan)
    n = controller.group_size
    log = _Log(steps // every + 1, b)
    proj = route.project(state.x, state.y)
    t = 0.0
    groups = b // n
    people_state = None if crowd is None else crowd.init(groups)
    people = None if crowd is None else crowd.observe(people_state)
    pairs = None if crowd is None else np.full((3, b, people.shape[1]), np.inf)  # min distance, side, t at min
    if pairs is not None:
        pairs[1:] = np.nan
    people_log = None if crowd is None else np.full((steps // every + 1, groups, people.shape[1], 4), np.nan)
    person_radius = settings.person_radius
    walkers_xy = np.empty((b, 2))  # where the walkers are, for the people who react to them
    everyone = True  # every walker active: the observation is the state itself
    stop_on_collision = settings.stop_on_collision
    cues = controller.cues
    for k in range(steps):
        t = k * dt
        if everyone:
            obs = Observation(t, state.x, state.y, state.theta, state.v, omega, people=people)
        else:
            nan = np.where(active, 0.0, np.nan)
            obs = Observation(t, state.x + nan, state.y + nan, state.theta + nan, state.v, omega, people=people)
        cstate, cmd = controller.step(cstate, obs, dt)
        sig = cmd.signals
        acc = step_statistics(acc, active_f, sig["obstacle_distance"], sig["nearest_walker"], sig["mode"],
                              sig["force_x"], sig["force_y"], sig["arrived"], radius, n, stop_on_collision)
        if acc[8].any():
            stopped = acc[8] > 0.5
            arrival[stopped & controller.arrived(cstate)] = t
            active &= ~stopped
            active_f = active.astype(float)
            everyone = bool(active.all())
        actuators = cmd.actuators
        intent = users.step(obs, {name: actuators[name] for name in cues})
        new, motion = walker.step(state, intent, cmd, dt)
        if crowd is not None:
            pairs = encounters(pairs, sig["force_x"], sig["force_y"], active_f, people, n, t)
            if k % every == 0 and log.n < len(people_log):
                people_log[log.n] = people
            walkers_xy[:, 0], walkers_xy[:, 1] = sig["force_x"], sig["force_y"]
            people_state = crowd.step(people_state, t, dt, walkers_xy, n)
            people = crowd.observe(people_state)
        if k % every == 0:
            # tracked locally between logged rows a step apart, searched globally otherwise
            proj = (route.track(state.x, state.y, proj) if every == 1 and k % 25
                    else route.project(state.x, state.y))
            log.write(t, state, omega, active, cmd, motion, proj)
        if everyone:
            state, omega = new, motion.omega
        else:
            state = AccelState(np.where(active, new.x, state.x), np.where(active, new.y, state.y),
                               np.where(active, new.theta, state.theta), np.where(active, new.v, 0.0))
            omega = np.where(active, motion.omega, 0.0)
            if not active.any():
                break
        if progress is not None and k % 2000 == 0:
            progress(k / steps)
    columns = log.columns()
    completed = ~np.isnan(arrival)
    stats = dict(zip(STAT_ROWS, acc, strict=True))
    obstacles = world is not None or bool(np.isfinite(acc[0]).any())  # a clearance was measured
    metrics, per = compute_metrics(columns, path_length=route.length, dt=every * dt, completed=completed,
                                   collided=stats["collided"] > 0.5,
                                   min_clearance=stats["min_clearance"] if obstacles else None,
                                   steps=stats["steps"].astype(np.int64), step_dt=dt)
    metrics.update(group_metrics(stats, arrival, n, obstacles))
    if crowd is not None:
        metrics.update(pedestrian_metrics(pairs, radius + person_radius))
    result_info = {"strategy": "social_force", "vehicle": walker.name, "group_size": controller.group_size,
                   "groups": b // controller.group_size, "waypoints": controller.waypoints.tolist(),
                   "plots": ("group",), "thresholds": dict(controller.plot_thresholds)}
    if crowd is not None:
        kept = people_log[: log.n]
        result_info["people"] = {"x": kept[..., 0], "y": kept[..., 1], "vx": kept[..., 2], "vy": kept[..., 3],
                                 "radius_m": person_radius}
    result_info.update(info or {})
    if progress is not None:
        progress(1.0)
    return Result(log=columns, metrics=metrics, per_walker=per, path=route, world=world, settings=settings,
                  info=result_info)


#: Radius [m] of the arcs that round the corners of the default route (:func:`polyline_route`).
ROUTE_CORNER_RADIUS_M = 0.3


def polyline_route(points: ArrayLike, radius: float = ROUTE_CORNER_RADIUS_M) -> Path:
    """The polyline through ``points`` with its corners rounded by arcs of ``radius``
    (smaller where the segments are too short): the reference the group's lateral error
    ``l_y`` is measured against (the social force, not a path, guides the walkers). A
    U-turn corner (within a milliradian of pi) is rounded as a half circle."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-6])
    pts = pts[keep]
    if len(pts) < 2:
        pts = np.vstack([pts, pts[-1] + [1.0, 0.0]])
    seg = np.diff(pts, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    headings = np.arctan2(seg[:, 1], seg[:, 0])
    turns = np.array([wrap_angle(headings[i] - headings[i - 1]) for i in range(1, len(headings))])
    turns = np.clip(turns, -math.pi + 1e-3, math.pi - 1e-3)
    tangent = np.zeros(len(pts))
    radii = np.zeros(len(pts))
    for i, phi in enumerate(turns, start=1):
        if abs(phi) < 1e-9:
            continue
        t = math.tan(abs(phi) / 2.0)
        r = min(radius, 0.5 * min(lengths[i - 1], lengths[i]) / t)
        radii[i], tangent[i] = r, r * t
    pieces: list[tuple[float, float, float]] = []
    for i, length in enumerate(lengths):
        straight = length - tangent[i] - tangent[i + 1]
        if straight > 1e-9:
            pieces.append((straight, 0.0, 0.0))
        if i + 1 < len(lengths) and radii[i + 1] > 0.0:
            phi = turns[i]
            pieces.append((radii[i + 1] * abs(phi), math.copysign(1.0 / radii[i + 1], phi), 0.0))
    return Path.from_pieces(pts[0, 0], pts[0, 1], headings[0], pieces)


def _route(waypoints: FloatArray, pose: FloatArray) -> Path:
    """The default route: from the group's start (the centroid of the poses) through the
    waypoints, corners rounded (:func:`polyline_route`)."""
    return polyline_route(np.vstack([pose[:, :2].mean(axis=0), waypoints]))


#: A person slower than this [m/s] at the closest approach has no "behind".
MOVING_MPS = 0.2


def encounters_reference(pairs: FloatArray, fx: FloatArray, fy: FloatArray, active: FloatArray, people: FloatArray,
                         n: int, t: float) -> FloatArray:
    """``pairs`` (rows: distance, side, time; (3, B, P)) updated with one step: per walker
    and person, the closest approach so far and on which side of the person's motion the
    walker was then (1: behind, ``(p_walker - p_person) . v_person < 0``; 0: in front;
    NaN: the person was not walking, slower than :data:`MOVING_MPS`)."""
    out = pairs.copy()
    crowd = np.repeat(people, n, axis=0)
    dx, dy = fx[:, None] - crowd[..., 0], fy[:, None] - crowd[..., 1]
    d = np.where(active[:, None] > 0.5, np.hypot(dx, dy), np.nan)
    closer = d < pairs[0]
    moving = np.hypot(crowd[..., 2], crowd[..., 3]) >= MOVING_MPS
    behind = np.where(moving, ((dx * crowd[..., 2] + dy * crowd[..., 3]) < 0.0).astype(float), np.nan)
    out[0] = np.where(closer, d, pairs[0])
    out[1] = np.where(closer, behind, pairs[1])
    out[2] = np.where(closer, t, pairs[2])
    return out


def _encounters_example() -> tuple[object, ...]:
    pairs = np.full((3, 4, 2), np.inf)
    pairs[1:] = np.nan
    pairs[0, 1, 0] = 0.5
    people = np.array([[[1.0, 0.0, 1.0, 0.0], [0.0, 2.0, 0.0, 0.1]],
                       [[np.nan, np.nan, np.nan, np.nan], [3.0, 3.0, -1.0, -1.0]]])
    return (pairs, np.array([0.0, 1.5, 2.0, 3.5]), np.array([0.0, 0.2, 1.0, 2.0]), np.array([1.0, 1.0, 0.0, 1.0]),
            people, 2, 0.7)


@kernel("group.encounters", encounters_reference, example=_encounters_example)
def encounters(pairs: FloatArray, fx: FloatArray, fy: FloatArray, active: FloatArray, people: FloatArray, n: int,
               t: float) -> FloatArray:
    out = pairs.copy()
    b = len(fx)
    for i in range(b):
        if not active[i] > 0.5:
            continue
        g = i // n
        for p in range(people.shape[1]):
            dx = fx[i] - people[g, p, 0]
            dy = fy[i] - people[g, p, 1]
            d = math.hypot(dx, dy)
            if d < pairs[0, i, p]:
                vx = people[g, p, 2]
                vy = people[g, p, 3]
                out[0, i, p] = d
                if math.hypot(vx, vy) >= MOVING_MPS:
                    out[1, i, p] = 1.0 if dx * vx + dy * vy < 0.0 else 0.0
                else:
                    out[1, i, p] = math.nan
                out[2, i, p] = t
    return out


def pedestrian_metrics(pairs: FloatArray, contact_m: float) -> dict[str, Any]:
    """``min_pedestrian_distance_m`` (footprint centre to a person's centre),
    ``pedestrian_collisions`` (walker-person pairs that came closer than the footprint
    radius plus the person's), ``passed_behind_fraction`` (of the encounters, closest
    approach within :data:`ENCOUNTER_M`, with a person walking then, those where the walker
    was behind the person; ``None`` without any), ``pedestrian_encounters``."""
    d = pairs[0]
    seen = np.isfinite(d)
    sided = seen & (d < ENCOUNTER_M) & np.isfinite(pairs[1])
    return {**pedestrian_pair_metrics(np.where(seen, d, np.inf), contact_m),  # the single-walker loop's three
            "passed_behind_fraction": float(np.mean(pairs[1][sided] > 0.5)) if sided.any() else None}


def group_metrics(stats: dict[str, FloatArray], arrival: FloatArray, group_size: int, obstacles: bool = True
                  ) -> dict[str, Any]:
    """The metrics over the group(s), from the :func:`step_statistics` by row name and
    the arrival times (NaN: not arrived): ``collisions`` (walkers whose footprint touched an
    obstacle or another walker), ``min_clearance_m`` (footprint to the obstacles),
    ``min_walker_distance_m`` (between footprint centres), ``goal_reached_fraction``,
    ``time_to_goal_s`` (the mean arrival time of the walkers that arrived),
    ``group_time_to_goal_s`` (the last arrival, ``None`` unless every walker arrived),
    ``mode_fractions`` (user, robot, braking: shares of the walker-steps),
    ``max_group_spread_m`` (the largest distance of a walker from its group's centroid)."""
    arrived = ~np.isnan(arrival)
    steps = stats["steps"]
    total = max(float(steps.sum()), 1.0)
    near = stats["min_walker"]
    clear = stats["min_clearance"]
    return {
        "collisions": int((stats["collided"] > 0.5).sum()),
        "min_clearance_m": float(clear[np.isfinite(clear)].min()) if obstacles and np.isfinite(clear).any() else None,
        "min_walker_distance_m": float(near[np.isfinite(near)].min()) if np.isfinite(near).any() else None,
        "goal_reached_fraction": float(arrived.mean()),
        "time_to_goal_s": float(arrival[arrived].mean()) if arrived.any() else None,
        "group_time_to_goal_s": float(arrival.max()) if arrived.all() else None,
        "mode_fractions": {role: float(stats[role].sum()) / total for role in ("user", "robot", "braking")},
        "max_group_spread_m": float(stats["max_spread"].max()),
        "group_size": group_size,
        "groups": len(steps) // group_size,
    }


#: The loop's own columns of the log, in their order in :class:`_Log`'s block.
LOG_COLUMNS = ("t", "x", "y", "theta", "v", "omega", "active", "authority", "s", "l_y", "distance", "e_theta", "a",
               "brake", "steer", "mode")


class _Log:
    """The preallocated ``(T, B)`` columns of the logged rows: the loop's columns in one
    ``(T, C, B)`` block, the controller's signals in another (a whole
    :class:`~sharewalk.group.controller.StepSignals` block copied at once, other signal
    mappings key by key); :meth:`columns` gives them as ``(T, B)`` views."""

    def __init__(self, rows: int, batch: int) -> None:
        self.rows, self.batch, self.n = rows, batch, 0
        self.base = np.full((rows, len(LOG_COLUMNS), batch), np.nan)
        self.signals: FloatArray | None = None
        self.signal_index: dict[str, int] = {}

    def write(self, t: float, state: AccelState, omega: FloatArray, active: NDArray[np.bool_], cmd: Any, motion: Any,
              proj: Any) -> None:
        if self.n >= self.rows:
            return
        sig = cmd.signals
        row = self.base[self.n]
        row[0] = t
        row[1], row[2], row[3], row[4], row[5] = state.x, state.y, state.theta, state.v, omega
        row[6], row[7] = active, cmd.authority
        row[8], row[9], row[10] = proj.s, proj.l_y, proj.distance
        row[11], row[12], row[13], row[14], row[15] = sig["e_theta"], motion.a, motion.braking, motion.steering, \
            sig["mode"]
        if self.signals is None:
            names = list(sig)
            block = sig.rows if isinstance(sig, StepSignals) else None
            self.signal_index = dict(sig.INDEX) if block is not None else {k: i for i, k in enumerate(names)}
            width = len(block) if block is not None else len(names)
            self.signals = np.full((self.rows, width, self.batch), np.nan)
        if isinstance(sig, StepSignals):
            self.signals[self.n] = sig.rows
        else:
            for name, i in self.signal_index.items():
                self.signals[self.n, i] = sig[name]
        self.n += 1

    def columns(self) -> dict[str, FloatArray]:
        out = {name: self.base[: self.n, i] for i, name in enumerate(LOG_COLUMNS)}
        if self.signals is not None:
            out.update({"ctrl." + name: self.signals[: self.n, i] for name, i in self.signal_index.items()})
        return out
