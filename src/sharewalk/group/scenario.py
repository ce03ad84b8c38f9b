"""Group scenario files (thesis chapter 9): several people, each on a robotic walker,
guided to the same waypoints by the social forces of :mod:`sharewalk.group`.

A scenario is a group scenario when it has a ``[[walkers]]`` array or a ``[group]``
table (:func:`is_group_scenario`). Its sections:

* ``[sim]``: :class:`~sharewalk.group.sim.GroupSimSettings` keys, ``seed`` and ``batch``
  (the number of stacked copies of the whole group);
* ``[map]`` (optional): ``name``, ``file`` and/or ``obstacles``, as in single-walker
  scenarios;
* ``[group]``: ``waypoints = [[x, y], ...]`` or ``plan_to`` (a place of the map or
  ``[x, y]``), the table ``cohesion`` (:class:`~sharewalk.group.params.CohesionParams`)
  and the :class:`~sharewalk.group.params.GroupOptions` keys;
* ``[[walkers]]``: one table per walker, ``pose = [x_m, y_m, theta_deg]``, ``user``
  (:data:`~sharewalk.group.users.GROUP_USERS`) and ``speed_mps`` (default 1.0);
* ``[user]`` (optional): :class:`~sharewalk.group.params.GroupUserParams` keys;
* ``[controller]`` (optional): ``strategy = "social_force"`` and the
  :class:`~sharewalk.group.params.SocialForceParams` keys;
* ``[forces]`` (optional): :class:`~sharewalk.group.params.ForceParams` keys;
* ``[limit_cycle]`` (optional): :class:`~sharewalk.group.params.LimitCycleParams` keys
  (the avoidance of moving people, §9.7);
* ``[[obstacles_moving]]`` (optional): scripted people
  (:class:`~sharewalk.group.people.ScriptedPerson`), ``start = [x_m, y_m]``,
  ``velocity_mps = [vx, vy]``, ``mode = "constant" | "back_and_forth" | "crossing"``
  (default ``"constant"``) with ``period_s`` (``back_and_forth``, required) or
  ``t_start_s`` / ``t_end_s`` (``crossing``, default 0 and never leaving);
* ``[pedestrians]`` (optional): a recording of real pedestrians
  (:func:`~sharewalk.group.people.load_recording`) replayed among the walkers
  (:class:`~sharewalk.group.people.ReplayedPeople`), or its people at the window start
  made reactive (:class:`~sharewalk.group.people.ReactivePeople`): see
  :func:`~sharewalk.sim.crowds.parse_pedestrians`.

``[[obstacles_moving]]`` and ``[pedestrians]`` may both be given: the people of both move
among the walkers (:class:`CombinedCrowd`; they do not see each other).

As for single-walker scenarios, errors name the file, the key path (``walkers[1].pose``)
and what was expected, all problems of a file at once (:class:`ScenarioError`). The run
is deterministic; ``seed`` is accepted (and recorded in the result's ``info``) so that the
command line's contract is the same as for single-walker runs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ..geometry.path import Path
from ..models.geometry import WalkerGeometry
from ..sim.config import Problems, build_params, config_key, section, select
from ..sim.crowds import (  # noqa: F401  (CombinedCrowd re-exported)
    MAX_USER_SPEED,
    CombinedCrowd,
    crowd_factory,
    finite_number,
    parse_moving,
    parse_pedestrians,
)
from ..sim.keys import MapOptions, RunOptions
from ..sim.result import Result
from ..sim.scenario import ScenarioError, load_map_section, read_scenario_file  # noqa: F401 (re-exported)
from ..sim.world import World
from .controller import SocialForceController
from .field import ObstacleField
from .params import CohesionParams, ForceParams, GroupOptions, GroupUserParams, LimitCycleParams, SocialForceParams
from .sim import AUTO_LOG_ROWS, GroupSimSettings, _route, simulate_group
from .users import GROUP_USERS, GroupUsers

__all__ = ["GROUP_STRATEGIES", "CombinedCrowd", "GroupScenario", "ScenarioError", "is_group_scenario", "load_group_scenario",
           "parse_group_scenario", "read_scenario_file", "simulate_group_scenario"]

#: ``[controller] strategy`` of a group scenario: the only group strategy, and its keys.
GROUP_STRATEGIES: dict[str, type] = {"social_force": SocialForceParams}

#: Sections of a group scenario.
_SECTIONS = ("sim", "map", "group", "walkers", "user", "controller", "forces", "limit_cycle", "obstacles_moving",
             "pedestrians")
#: Sections of single-walker scenarios only.
_SINGLE_SECTIONS = ("vehicle", "path", "localization", "faults")
#: Keys of a ``[[walkers]]`` table.
_WALKER_KEYS = ("pose", "user", "speed_mps")
#: Most walkers simulated at once (batch x group size), a bound on memory.
MAX_WALKERS = 100_000
#: Most walker-rows of the in-memory log (``log_every`` set by hand; unset, the loop
#: keeps at most :data:`~sharewalk.group.sim.AUTO_LOG_ROWS`).
MAX_LOG_ROWS = 4 * AUTO_LOG_ROWS


@dataclass(frozen=True)
class GroupScenario:
    """A validated group scenario: the objects to simulate and how.

    ``users`` and ``poses`` (``(batch * group_size, 3)``: ``[x, y, theta]`` [m, m, rad])
    are tiled over the ``batch`` stacked copies of the group; ``route`` is the reference of
    the log's frame columns and of the core metrics (the planned path with ``plan_to``,
    else the line through the group's start and its waypoints)."""

    controller: SocialForceController
    users: GroupUsers
    poses: np.ndarray
    settings: GroupSimSettings
    seed: int
    batch: int
    world: World | None
    route: Path
    map_data: Any = None
    source: str | None = None
    raw: dict[str, Any] = dataclasses.field(default_factory=dict)
    #: The moving people (:class:`~sharewalk.group.people.Crowd`) of ``batch`` groups, or None.
    crowd: Any = None
    #: ``crowd_for(batch)``: the people of another number of groups (the replayed windows
    #: depend on it); None without people.
    crowd_for: Callable[[int], Any] | None = dataclasses.field(default=None, repr=False, compare=False)

    @property
    def group_size(self) -> int:
        return self.controller.group_size

    @property
    def strategy(self) -> str:
        return "social_force"

    def replace(self, **changes: Any) -> GroupScenario:
        return dataclasses.replace(self, **changes)


def group_parameter_groups() -> list[tuple[str, str, type]]:
    """``(section, selector, parameter class)`` for every group of keys of a group
    scenario (for ``sharewalk params``; the route keys ``[group] waypoints`` / ``plan_to``
    and ``[[walkers]] pose``, ``user``, ``speed_mps`` are documented in the README)."""
    groups: list[tuple[str, str, type]] = [("sim", "group scenario", RunOptions),
                                           ("sim", "group scenario", GroupSimSettings),
                                           ("group", "", GroupOptions), ("group.cohesion", "", CohesionParams),
                                           ("user", "group scenario", GroupUserParams), ("forces", "", ForceParams),
                                           ("limit_cycle", "", LimitCycleParams)]
    groups += [("controller", f'strategy = "{name}"', cls) for name, cls in GROUP_STRATEGIES.items()]
    return groups


def is_group_scenario(data: Any) -> bool:
    """Whether the parsed TOML is a group scenario: it has ``[[walkers]]`` or ``[group]``."""
    return isinstance(data, dict) and ("walkers" in data or "group" in data)


# ---------------------------------------------------------------- sections
def _parse_sim(sec: dict[str, Any], problems: Problems) -> tuple[RunOptions, GroupSimSettings]:
    """``[sim]``: the run options (seed, batch) and the group loop's settings."""
    run_keys = {config_key(f) for f in dataclasses.fields(RunOptions)}
    run = build_params(RunOptions, {k: v for k, v in sec.items() if k in run_keys}, ("sim",), problems)
    settings = build_params(GroupSimSettings, {k: v for k, v in sec.items() if k not in run_keys}, ("sim",),
                            problems)
    return run or RunOptions(), settings or GroupSimSettings()


def _parse_map(sec: dict[str, Any], source: str | None, problems: Problems
               ) -> tuple[Any, list[Any], list[str]]:
    """``[map]``: the map and the obstacle polygons (the map's obstacles and walls, then
    the inline ones) with their labels."""
    if not sec:
        return None, [], []
    mc = build_params(MapOptions, sec, ("map",), problems)
    if mc is None:
        return None, [], []
    map_data = load_map_section(mc, source, problems)
    polygons = list(mc.obstacles or ())
    labels = [f"obstacle {i}" for i in range(len(polygons))]
    if map_data is not None:
        known = map_data.obstacle_polygons()
        polygons = known + polygons
        labels = [f"the map's obstacle or wall {i}" for i in range(len(known))] + labels
    return map_data, polygons, labels


def _obstacles(polygons: list[Any], labels: list[str], forces: ForceParams | None, problems: Problems
               ) -> tuple[World | None, ObstacleField | None]:
    """The world (drawn by the figures) and the controller's obstacle field of the polygons."""
    if not polygons:
        return None, None
    try:
        world = World(polygons, labels=labels)
        field = ObstacleField([np.asarray(p, dtype=float) for p in polygons],
                              range_m=(forces or ForceParams()).obstacle_range)
    except ValueError as exc:
        problems.append(("map.obstacles", str(exc)))
        return None, None
    return world, field


def _parse_pose(raw: Any, key: str, problems: Problems) -> tuple[float, float, float] | None:
    """``pose = [x_m, y_m, theta_deg]`` as ``(x, y, theta)`` [m, m, rad]."""
    if raw is None:
        problems.append((key, "missing; expected [x_m, y_m, theta_deg]"))
    elif not isinstance(raw, list) or len(raw) != 3 or not all(finite_number(v) for v in raw):
        problems.append((key, f"expected [x_m, y_m, theta_deg], three finite numbers, got {raw!r}"))
    else:
        return float(raw[0]), float(raw[1]), math.radians(raw[2])
    return None


@dataclass(frozen=True)
class _Walker:
    pose: tuple[float, float, float] | None
    user: str | None
    speed: float | None


def _parse_walkers(raw: Any, problems: Problems) -> list[_Walker]:
    """``[[walkers]]``: a pose, a user model and a speed per walker."""
    if raw is None:
        problems.append(("walkers", "missing; expected [[walkers]] tables with pose = [x_m, y_m, theta_deg] "
                                    "and user = \"cooperative\" or \"uncooperative\""))
        return []
    if not isinstance(raw, list) or not all(isinstance(w, dict) for w in raw):
        problems.append(("walkers", "expected an array of tables ([[walkers]] pose = ..., user = ...)"))
        return []
    if not raw:
        problems.append(("walkers", "expected at least one walker"))
    out = []
    for i, sec in enumerate(raw):
        loc = f"walkers[{i}]"
        problems.extend((f"{loc}.{k}", f"unknown key; expected one of {list(_WALKER_KEYS)}")
                        for k in sec if k not in _WALKER_KEYS)
        pose = _parse_pose(sec.get("pose"), f"{loc}.pose", problems)
        user = select(dict(sec), "user", dict.fromkeys(GROUP_USERS), (loc,), problems)
        speed = sec.get("speed_mps", 1.0)
        if not finite_number(speed) or not 0.0 <= speed <= MAX_USER_SPEED:
            problems.append((f"{loc}.speed_mps", f"expected a finite number in [0, {MAX_USER_SPEED:g}] m/s "
                                                 f"(the speed the user keeps), got {speed!r}"))
            speed = None
        out.append(_Walker(pose, user, None if speed is None else float(speed)))
    return out


def _parse_waypoints(raw: Any, problems: Problems) -> np.ndarray | None:
    """``group.waypoints = [[x, y], ...]``: a finite ``(K, 2)`` array, ``K >= 1``."""
    if (not isinstance(raw, list) or not raw
            or not all(isinstance(p, list) and len(p) == 2 and all(finite_number(v) for v in p) for p in raw)):
        problems.append(("group.waypoints", f"expected [[x_m, y_m], ...], at least one point of two finite "
                                            f"numbers, got {raw!r}"))
        return None
    return np.asarray(raw, dtype=float)


def _parse_group(sec: dict[str, Any], problems: Problems) -> tuple[Any, Any, CohesionParams | None,
                                                                   GroupOptions | None]:
    """``[group]``: the route (``waypoints`` or ``plan_to``, raw), the cohesion and the options."""
    waypoints = sec.pop("waypoints", None)
    plan_to = sec.pop("plan_to", None)
    cohesion_raw = sec.pop("cohesion", {})
    if (waypoints is None) == (plan_to is None):
        problems.append(("group", "give either waypoints = [[x_m, y_m], ...] or plan_to = \"place\" or [x_m, y_m] "
                                  "(with [map])"))
    wp = _parse_waypoints(waypoints, problems) if waypoints is not None else None
    if plan_to is not None and not (isinstance(plan_to, str) or (
            isinstance(plan_to, list) and len(plan_to) == 2 and all(finite_number(v) for v in plan_to))):
        problems.append(("group.plan_to", f"expected a place of the map (a string) or [x_m, y_m], got {plan_to!r}"))
        plan_to = None
    cohesion = None
    if not isinstance(cohesion_raw, dict):
        problems.append(("group.cohesion", "expected a table, e.g. cohesion = { d1_m = 1.5, d2_m = 4.0, "
                                           "f_max = 1.5 }"))
    else:
        cohesion = build_params(CohesionParams, dict(cohesion_raw), ("group", "cohesion"), problems)
    options = build_params(GroupOptions, sec, ("group",), problems)
    return wp, plan_to, cohesion, options


def _parse_user(sec: dict[str, Any], problems: Problems) -> GroupUserParams | None:
    """``[user]``: the simulated users' gains (every walker's user model is its own)."""
    if "model" in sec:
        sec.pop("model")
        problems.append(("user.model", "unknown key in a group scenario: each walker's user is [[walkers]] "
                                       f"user = one of {list(GROUP_USERS)}"))
    return build_params(GroupUserParams, sec, ("user",), problems)


def _parse_controller(sec: dict[str, Any], problems: Problems) -> SocialForceParams | None:
    """``[controller]``: ``strategy = "social_force"`` (the default) and its keys."""
    strategy = select(sec, "strategy", GROUP_STRATEGIES, ("controller",), problems, default="social_force")
    if strategy is None:
        return None
    return build_params(GROUP_STRATEGIES[strategy], sec, ("controller",), problems)


def _plan(map_data: Any, walkers: list[_Walker], goal: Any, geometry: WalkerGeometry, problems: Problems
          ) -> tuple[np.ndarray | None, Path | None]:
    """``group.plan_to``: plan from the walkers' centroid with the first walker's heading;
    the controller's waypoints are the plan's joints after its start, the route its path."""
    from ..planning import MapError, PlanningError, plan_path

    poses = np.array([w.pose for w in walkers], dtype=float)
    x, y = poses[:, :2].mean(axis=0)
    try:
        plan = plan_path(map_data, start=(float(x), float(y), float(poses[0, 2])),
                         goal=goal if isinstance(goal, str) else (float(goal[0]), float(goal[1])), geometry=geometry)
    except (PlanningError, MapError, ValueError) as exc:
        problems.append(("group.plan_to", str(exc)))
        return None, None
    waypoints = np.asarray(plan.waypoints, dtype=float)[1:]
    if not len(waypoints):
        problems.append(("group.plan_to", "the plan has no waypoint after its start; expected a goal away from "
                                          "the walkers"))
        return None, None
    return waypoints, plan.path


def _pose_problems(walkers: list[_Walker], map_data: Any, field: ObstacleField | None,
                   geometry: WalkerGeometry) -> Problems:
    """Poses inside the map's boundary, footprints clear of the obstacles and of each other."""
    out: Problems = []
    radius = geometry.footprint_radius
    off = geometry.footprint_offset
    centres: list[tuple[int, float, float]] = []
    for i, w in enumerate(walkers):
        if w.pose is None:
            continue
        x, y, th = w.pose
        key = f"walkers[{i}].pose"
        if map_data is not None and not map_data.inside_boundary(x, y):
            out.append((key, f"({x:g}, {y:g}) is not inside the boundary of the map '{map_data.name}'; expected a "
                             "point on its floor"))
            continue
        cx, cy = x + off * math.cos(th), y + off * math.sin(th)
        if field is not None:
            clearance = float(field.distance(np.array([cx]), np.array([cy]))[0]) - radius
            if clearance < 0.0:
                out.append((key, f"({x:g}, {y:g}): the walker's footprint overlaps an obstacle by {-clearance:.3g} m; "
                                 "expected a pose in free space"))
                continue
        for j, ox, oy in centres:
            gap = math.hypot(cx - ox, cy - oy) - 2.0 * radius
            if gap < 0.0:
                out.append((key, f"({x:g}, {y:g}): the walker's footprint overlaps walkers[{j}]'s by {-gap:.3g} m; "
                                 f"expected footprint centres at least {2 * radius:g} m apart"))
                break
        centres.append((i, cx, cy))
    return out


def _size_problems(walkers: int, settings: GroupSimSettings) -> Problems:
    """A run too large for memory is refused before it starts."""
    if walkers > MAX_WALKERS:
        return [("sim.batch", f"{walkers:,} walkers (batch x the group's size) are too many; at most "
                              f"{MAX_WALKERS:,} are simulated at once")]
    if settings.log_every is not None:
        rows = (settings.steps // settings.log_every + 1) * walkers
        if rows > MAX_LOG_ROWS:
            return [("sim.log_every", f"{settings.log_every} keeps {rows:,} walker-rows of log; at most "
                                      f"{MAX_LOG_ROWS:,}: expected a larger log_every, or leave it unset")]
    return []


# ---------------------------------------------------------------- parse, load, simulate
def parse_group_scenario(data: dict[str, Any], source: str | None = None) -> GroupScenario:
    """Validate a group scenario given as a dict (the parsed TOML) and build its objects."""
    problems: Problems = []
    if not isinstance(data, dict):
        raise ScenarioError([("", "a scenario must be a table")], source)
    for key in data:
        if key in _SINGLE_SECTIONS:
            problems.append((key, "a single-walker section in a group scenario ([[walkers]], [group]); expected "
                                  f"only {list(_SECTIONS)}: the walkers' poses are [[walkers]] pose, the route "
                                  "[group] waypoints or plan_to"))
        elif key not in _SECTIONS:
            problems.append((key, f"unknown section; expected one of {list(_SECTIONS)}"))
    run, settings = _parse_sim(section(data, "sim", problems, required=False), problems)
    forces = build_params(ForceParams, section(data, "forces", problems, required=False), ("forces",), problems)
    map_data, polygons, labels = _parse_map(section(data, "map", problems, required=False), source, problems)
    world, field = _obstacles(polygons, labels, forces, problems)
    waypoints, plan_to, cohesion, options = _parse_group(section(data, "group", problems), problems)
    walkers = _parse_walkers(data.get("walkers"), problems)
    user_params = _parse_user(section(data, "user", problems, required=False), problems)
    params = _parse_controller(section(data, "controller", problems, required=False), problems)
    limit_cycle = build_params(LimitCycleParams, section(data, "limit_cycle", problems, required=False),
                               ("limit_cycle",), problems)
    scripted = parse_moving(data.get("obstacles_moving"), problems)
    recorded = parse_pedestrians(section(data, "pedestrians", problems, required=False), source,
                                  settings.duration if settings is not None else None, forces, problems)
    geometry = WalkerGeometry()
    problems.extend(_pose_problems(walkers, map_data, field, geometry))
    poses_ok = bool(walkers) and all(w.pose is not None for w in walkers)
    route = None
    if plan_to is not None:
        if map_data is None:
            if not any(key == "map" or key.startswith("map.") for key, _ in problems):
                problems.append(("group.plan_to", "planning needs a map: add [map] file = \"...\" or "
                                                  "name = \"department\""))
        elif poses_ok:
            waypoints, route = _plan(map_data, walkers, plan_to, geometry, problems)
    problems.extend(_size_problems(len(walkers) * run.batch, settings))
    if problems:
        raise ScenarioError(problems, source)
    assert waypoints is not None and user_params is not None and params is not None and limit_cycle is not None
    poses = np.array([w.pose for w in walkers], dtype=float)
    users = GroupUsers([w.user for w in walkers], [w.speed for w in walkers], user_params)
    controller = SocialForceController(waypoints, len(walkers), params=params, forces=forces, cohesion=cohesion,
                                       options=options, field=field, geometry=geometry, limit_cycle=limit_cycle)
    crowd_for = crowd_factory(scripted, recorded)
    if route is None:
        route = _route(controller.waypoints, poses)
    return GroupScenario(controller=controller, users=users.tiled(run.batch),
                         poses=np.tile(poses, (run.batch, 1)), settings=settings, seed=run.seed, batch=run.batch,
                         world=world, route=route, map_data=map_data, source=source, raw=data,
                         crowd=None if crowd_for is None else crowd_for(run.batch), crowd_for=crowd_for)


def load_group_scenario(path: str | FsPath) -> GroupScenario:
    """Read and validate a group scenario TOML file (:class:`ScenarioError` if invalid)."""
    return parse_group_scenario(read_scenario_file(path), source=str(FsPath(path)))


def simulate_group_scenario(scenario: GroupScenario, *, batch: int | None = None, seed: int | None = None,
                            progress: Callable[[float], None] | None = None) -> Result:
    """Run a group scenario; ``batch`` (stacked copies of the group) and ``seed`` override
    the file's ``[sim]`` values. The run is deterministic: the seed is only recorded in
    the result's ``info``. The scenario's moving people (``crowd``) move among the
    walkers; with another ``batch``, the replayed windows are rebuilt for it
    (``crowd_for``)."""
    n = scenario.group_size
    b = scenario.batch if batch is None else int(batch)
    if b < 1:
        raise ScenarioError([("sim.batch", f"expected an integer >= 1, got {b}")], scenario.source)
    problems = _size_problems(n * b, scenario.settings)
    if problems:
        raise ScenarioError(problems, scenario.source)
    users, poses = scenario.users, scenario.poses
    if b != scenario.batch:
        base = scenario.users
        users = GroupUsers(base.models[:n], base.speeds[:n], base.params).tiled(b)
        poses = np.tile(scenario.poses[:n], (b, 1))
    crowd = scenario.crowd
    if b != scenario.batch and scenario.crowd_for is not None:
        crowd = scenario.crowd_for(b)
    info = {"source": scenario.source, "seed": scenario.seed if seed is None else int(seed), "batch": b,
            "map": None if scenario.map_data is None else scenario.map_data.name}
    return simulate_group(scenario.controller, users, poses, scenario.settings, route=scenario.route,
                          world=scenario.world, progress=progress, info=info, crowd=crowd)

