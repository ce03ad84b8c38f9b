"""Scenario files: TOML validated against the parameter dataclasses.

A scenario has the sections ``[sim]``, ``[path]``, ``[vehicle]``, ``[user]`` (with
``[user.speed]``), ``[controller]`` and optionally ``[map]``, ``[localization]`` and
``[faults]``. Each section has its own parse function here; the keys come from the
parameter dataclasses (:mod:`sharewalk.sim.config` generates and validates them,
:mod:`sharewalk.sim.keys` lists every group), the strategies from the registry
(:mod:`sharewalk.control.registry`).

Errors name the file, the key path (``controller.kappa``) and what was expected, and
all problems of a file are reported at once.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ..control.approach import DEFAULT_APPROACH_GAIN
from ..control.registry import STRATEGIES, StrategySpec
from ..errors import InputError
from ..geometry.path import Path, PathError
from ..localization.ekf import LANDMARK_GRID_MARGIN, EkfEstimator, EkfParams
from ..localization.landmarks import LandmarkCamera, LandmarkSensorParams, grid_landmarks, landmarks_along
from ..localization.odometry import OdometryEstimator, OdometryParams
from ..models.walkers import WALKERS, Walker, WalkerGeometry
from ..users import USER_MODELS
from ..users.speed import SPEED_PROFILES
from ..users.user import SimulatedUser
from .config import (  # noqa: F401  (config_key, config_model, UNIT_SUFFIX: re-exported)
    UNIT_SUFFIX,
    Loc,
    Problems,
    build_params,
    config_key,
    config_model,
    section,
    select,
)
from .faults import FaultParams
from .keys import (  # noqa: F401  (re-exported: the documented keys)
    ESTIMATORS,
    MapOptions,
    PathOptions,
    RunOptions,
    describe_keys,
    parameter_groups,
)
from .loop import ResourceLimitError, SimSettings, simulate_walkers
from .result import Result
from .world import World


class ScenarioError(InputError):
    """Invalid scenario: ``problems`` lists ``(key path, what was expected)``."""


# ---------------------------------------------------------------- strategies
def _build_strategy(spec: StrategySpec, path: Path, data: dict[str, Any], loc: Loc, problems: list,
                    geometry: WalkerGeometry | None) -> Any:
    """The strategy of a registry record from the ``[controller]`` keys (without
    ``strategy``): its variant (``law = ...``), its parameters, the walker's geometry."""
    variant = spec.default_variant
    if spec.selector is not None:
        variant = select(data, spec.selector, dict(spec.params), loc, problems, default=spec.default_variant)
        if variant is None:
            return None
    params = build_params(spec.params[variant], data, loc, problems)
    return None if params is None else spec.build(path, params, geometry, variant)


# ---------------------------------------------------------------- scenario
@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the objects to simulate and how."""

    path: Path
    walker: Walker
    user: SimulatedUser
    controller: Any
    strategy: str
    pose: tuple[float, float, float]
    settings: SimSettings
    seed: int
    batch: int
    world: World | None
    monitor_approach_gain: float
    estimator: Any = None
    faults: FaultParams | None = None
    source: str | None = None
    raw: dict[str, Any] = dataclasses.field(default_factory=dict)
    #: ``crowd_for(batch)``: the moving people of ``[[obstacles_moving]]`` and
    #: ``[pedestrians]`` for ``batch`` walkers (walker ``i`` replays its own window), or None.
    crowd_for: Callable[[int], Any] | None = None
    #: ``[replanning]`` (re-planning around the predicted people, §3.3), or None.
    replanning: Any = None
    #: The map the path was planned on (the detours of re-planning avoid it too), or None.
    map_data: Any = None
    #: ``controller_for(path)``: the strategy built for another path as for this one.
    controller_for: Callable[[Path], Any] | None = None

    def replace(self, **changes: Any) -> Scenario:
        return dataclasses.replace(self, **changes)


_SECTIONS = ("sim", "path", "vehicle", "user", "controller", "map", "localization", "faults", "replanning",
             "obstacles_moving", "pedestrians")


# ---------------------------------------------------------------- one parse function per section
def _parse_sim(sec: dict[str, Any], problems: Problems) -> tuple[RunOptions, SimSettings]:
    """``[sim]``: the run options (seed, batch) and the simulation settings."""
    run_keys = {config_key(f) for f in dataclasses.fields(RunOptions)}
    run = build_params(RunOptions, {k: v for k, v in sec.items() if k in run_keys}, ("sim",), problems)
    settings = build_params(SimSettings, {k: v for k, v in sec.items() if k not in run_keys}, ("sim",), problems)
    return run or RunOptions(), settings or SimSettings()


def _parse_pose(raw: Any, problems: Problems) -> tuple[float, float, float]:
    """``vehicle.pose = [x_m, y_m, theta_deg]`` as ``(x, y, theta)`` [m, m, rad]."""
    if raw is None:
        problems.append(("vehicle.pose", "missing; expected [x_m, y_m, theta_deg]"))
    elif (not isinstance(raw, list) or len(raw) != 3
          or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in raw)):
        problems.append(("vehicle.pose", f"expected [x_m, y_m, theta_deg], three finite numbers, got {raw!r}"))
    else:
        return float(raw[0]), float(raw[1]), math.radians(raw[2])
    return 0.0, 0.0, 0.0


def _parse_vehicle(sec: dict[str, Any], problems: Problems
                   ) -> tuple[tuple[float, float, float], WalkerGeometry | None, Walker | None]:
    """``[vehicle]``: the pose, the geometry and the walker with its hardware keys."""
    model_name = select(sec, "model", WALKERS, ("vehicle",), problems)
    pose = _parse_pose(sec.pop("pose", None), problems)
    hardware_cls = WALKERS[model_name].hardware_params if model_name else None
    hardware = None
    if hardware_cls is not None:
        hw_keys = set(config_model(hardware_cls).model_fields)
        hardware = build_params(hardware_cls, {k: sec.pop(k) for k in list(sec) if k in hw_keys}, ("vehicle",),
                                problems)
    geometry = build_params(WalkerGeometry, sec, ("vehicle",), problems)
    walker = None
    if model_name and geometry and (hardware_cls is None or hardware is not None):
        walker = WALKERS[model_name](geometry, hardware)
    return pose, geometry, walker


@dataclass(frozen=True)
class _UserParts:
    behaviour: str | None
    steering: Any
    speed: Any
    keys: frozenset[str]


def _parse_user(sec: dict[str, Any], problems: Problems) -> _UserParts:
    """``[user]`` and ``[user.speed]``: the steering behaviour and the speed profile."""
    speed_sec = sec.pop("speed", {"profile": "constant"})
    if not isinstance(speed_sec, dict):
        problems.append(("user.speed", "expected a table"))
        speed_sec = {"profile": "constant"}
    speed_sec = dict(speed_sec)
    behaviour = select(sec, "model", USER_MODELS, ("user",), problems)
    keys = frozenset(sec)
    steering = build_params(USER_MODELS[behaviour], sec, ("user",), problems) if behaviour else None
    profile = select(speed_sec, "profile", SPEED_PROFILES, ("user", "speed"), problems, default="constant")
    speed = build_params(SPEED_PROFILES[profile], speed_sec, ("user", "speed"), problems) if profile else None
    return _UserParts(behaviour, steering, speed, keys)


def _parse_map(sec: dict[str, Any], source: str | None, problems: Problems) -> tuple[World | None, Any]:
    """``[map]``: the map (file or bundled) and the world of its and the inline obstacles."""
    if not sec:
        return None, None
    mc = build_params(MapOptions, sec, ("map",), problems)
    if mc is None:
        return None, None
    map_data = load_map_section(mc, source, problems)
    polygons = list(mc.obstacles or ())
    labels = [f"obstacle {i}" for i in range(len(polygons))]  # under the key map.obstacles
    if map_data is not None:
        known = map_data.obstacle_polygons()
        polygons = known + polygons
        labels = [f"the map's obstacle or wall {i}" for i in range(len(known))] + labels
    world = None
    if polygons:
        try:
            world = World(polygons, labels=labels)
        except ValueError as exc:
            problems.append(("map.obstacles", str(exc)))
    return world, map_data


def _parse_path(sec: dict[str, Any], map_data: Any, pose: tuple[float, float, float],
                geometry: WalkerGeometry | None, problems: Problems) -> Path | None:
    """``[path]``: waypoints, or a goal planned on the map from the pose (§3.3)."""
    pc = build_params(PathOptions, sec, ("path",), problems)
    if pc is None:
        return None
    if (pc.waypoints is None) == (pc.plan_to is None):
        problems.append(("path", "give either waypoints = [[x, y], ...] or plan_to = \"place\" (with [map])"))
    elif pc.waypoints is not None:
        try:
            return Path.from_waypoints(pc.waypoints, start_heading=pc.start_heading, spacing=pc.spacing)
        except PathError as exc:
            problems.append(("path.waypoints", str(exc)))
    elif map_data is None:
        if not any(key == "map" or key.startswith("map.") for key, _ in problems):
            problems.append(("path.plan_to", "planning needs a map: add [map] file = \"...\" or name = \"lab\""))
    elif geometry is not None:
        return _plan(map_data, pose, pc.plan_to, geometry, pc.start_heading, problems)
    return None


def _parse_localization(sec: dict[str, Any], geometry: WalkerGeometry | None, problems: Problems,
                        map_data: Any = None, path: Path | None = None) -> Any:
    """``[localization]``: the estimator whose pose the controller sees (``None``: the truth)."""
    if not sec:
        return None
    kind = select(sec, "model", ESTIMATORS, ("localization",), problems, default="truth")
    if kind == "odometry":
        params = build_params(OdometryParams, sec, ("localization",), problems)
        if params is not None and geometry is not None:
            return OdometryEstimator(geometry, params)
    elif kind == "ekf":
        return _parse_ekf(sec, geometry, map_data, problems, path)
    elif kind == "truth" and sec:
        problems.extend((f"localization.{k}", "unknown key") for k in sec)
    return None


#: Most landmarks ``landmark_grid_m`` may deploy (a bound on memory and on the camera's search).
MAX_GRID_LANDMARKS = 200_000


def _parse_ekf(sec: dict[str, Any], geometry: WalkerGeometry | None, map_data: Any, problems: Problems,
              path: Path | None = None) -> Any:
    """``[localization] model = "ekf"``: the filter's keys (:class:`EkfParams`) and the
    camera's (:class:`LandmarkSensorParams`) in one table; the landmarks are the scenario's
    ``landmarks`` and the map's ``[[landmarks]]``, and there must be some, each inside the
    map's boundary. ``initial_std = [sx_m, sy_m, stheta_deg]`` is converted to SI here."""
    loc = ("localization",)
    sensor_keys = set(config_model(LandmarkSensorParams).model_fields)
    sensor = build_params(LandmarkSensorParams, {k: v for k, v in sec.items() if k in sensor_keys}, loc, problems)
    rest = {k: v for k, v in sec.items() if k not in sensor_keys}
    if "initial_std" in rest:
        raw = rest.pop("initial_std")
        if (not isinstance(raw, list) or len(raw) != 3
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0
                           for v in raw)):
            problems.append(("localization.initial_std", f"expected [sx_m, sy_m, stheta_deg], three finite numbers "
                                                         f">= 0, got {raw!r}"))
            return None
        rest["initial_std"] = [float(raw[0]), float(raw[1]), math.radians(raw[2])]
    params = build_params(EkfParams, rest, loc, problems)
    if params is None or sensor is None:
        return None
    own = np.asarray(params.landmarks if params.landmarks is not None else np.zeros((0, 2)), dtype=float)
    n_problems = len(problems)
    if map_data is not None and map_data.boundary is not None:
        for i, (x, y) in enumerate(own):
            if not map_data.inside_boundary(float(x), float(y)):
                problems.append((f"localization.landmarks[{i}]", f"({x:g}, {y:g}) is not inside the boundary of the "
                                                                 f"map '{map_data.name}'; expected a point on its floor"))
    from_map = map_data.landmarks if map_data is not None else np.zeros((0, 2))
    along = np.zeros((0, 2))
    if params.landmark_spacing is not None and path is not None:  # deployed along the scenario's path
        along = landmarks_along(path, params.landmark_spacing)
    grid = np.zeros((0, 2))
    if params.landmark_grid is not None and path is not None:  # a grid over the path's surroundings
        xy = path.pose(np.linspace(0.0, path.length, 200))[:2]
        m = LANDMARK_GRID_MARGIN
        bounds = (xy[0].min() - m, xy[1].min() - m, xy[0].max() + m, xy[1].max() + m)
        if (bounds[2] - bounds[0]) * (bounds[3] - bounds[1]) / params.landmark_grid**2 > MAX_GRID_LANDMARKS:
            problems.append(("localization.landmark_grid_m", f"{params.landmark_grid:g} m over the path's "
                             f"surroundings would deploy more than {MAX_GRID_LANDMARKS:,} landmarks; expected a "
                             "larger spacing"))
            return None
        grid = grid_landmarks(bounds, params.landmark_grid)
    landmarks = np.vstack([from_map, own.reshape(-1, 2), along, grid])
    if not len(landmarks):
        problems.append(("localization.landmarks", 'model = "ekf" needs landmarks: give landmarks = [[x_m, y_m], ...], '
                                                   "landmark_spacing_m, landmark_grid_m or a [map] with [[landmarks]] "
                                                   "tables"))
    if len(problems) > n_problems or geometry is None:
        return None
    return EkfEstimator(geometry, params, LandmarkCamera(landmarks, sensor))


def _parse_faults(sec: dict[str, Any], problems: Problems) -> FaultParams | None:
    """``[faults]``: the sensor and actuator faults to inject (``None``: none)."""
    return build_params(FaultParams, sec, ("faults",), problems) if sec else None


def _parse_replanning(sec: dict[str, Any], problems: Problems) -> Any:
    """``[replanning]``: re-planning around the predicted people (``None`` without it)."""
    if not sec:
        return None
    from ..planning.reactive import ReplanningParams

    return build_params(ReplanningParams, sec, ("replanning",), problems)


def _parse_people(data: dict[str, Any], source: str | None, settings: SimSettings, replanning: Any, batch: int,
                  problems: Problems) -> Callable[[int], Any] | None:
    """``[[obstacles_moving]]`` and ``[pedestrians]`` (:mod:`.crowds`) as ``crowd_for(batch)``;
    re-planning needs them, and one walker."""
    from .crowds import crowd_factory, parse_moving, parse_pedestrians

    scripted = parse_moving(data.get("obstacles_moving"), problems)
    recorded = parse_pedestrians(section(data, "pedestrians", problems, required=False), source, settings.duration,
                                 None, problems)
    crowd_for = crowd_factory(scripted, recorded)
    if replanning is not None and replanning.enabled:
        if crowd_for is None:
            problems.append(("replanning.enabled", "re-planning avoids moving people: add [[obstacles_moving]] or "
                                                   "[pedestrians], or set enabled = false"))
        if batch != 1:
            problems.append(("sim.batch", f"re-planning gives each walker its own path: expected 1, got {batch} (run "
                                          "several seeds, or a sweep, instead)"))
    return crowd_for


def _parse_controller(sec: dict[str, Any], path: Path | None, geometry: WalkerGeometry | None,
                      walker: Walker | None, problems: Problems) -> tuple[str | None, Any]:
    """``[controller]``: the registered strategy, checked against the walker."""
    strategy = select(sec, "strategy", STRATEGIES, ("controller",), problems)
    controller = None
    if strategy and path is not None:
        controller = _build_strategy(STRATEGIES[strategy], path, sec, ("controller",), problems, geometry)
    if controller is not None and walker is not None:
        problems.extend(_compatibility(strategy or "", controller, walker))
    return strategy, controller


def _user_for_walker(user: _UserParts, geometry: WalkerGeometry | None, walker: Walker | None,
                     problems: Problems) -> Any:
    """The steering behaviour fitted to the walker they push: its front distance (unless
    the scenario sets the user's own), and a torque user only on a steering column."""
    steering = user.steering
    if steering is None:
        return None
    fields = {f.name for f in dataclasses.fields(steering)} if dataclasses.is_dataclass(steering) else set()
    if geometry is not None and "front_distance" in fields and "front_distance_m" not in user.keys:
        steering = dataclasses.replace(steering, front_distance=geometry.front_distance)
    if walker is not None and steering.acts_on == "torque" and not walker.has_steering_column:
        problems.append(("user.model", f"'{user.behaviour}' acts on a steering column, which vehicle.model "
                         f"'{walker.name}' does not have; expected vehicle.model = \"front_steering\""))
    return steering


def parse_scenario(data: dict[str, Any], source: str | None = None) -> Scenario:
    """Validate a scenario given as a dict (the parsed TOML) and build its objects."""
    problems: Problems = []
    if not isinstance(data, dict):
        raise ScenarioError([("", "a scenario must be a table")], source)
    for key in data:
        if key not in _SECTIONS:
            problems.append((key, f"unknown section; expected one of {list(_SECTIONS)}"))
    run, settings = _parse_sim(section(data, "sim", problems, required=False), problems)
    pose, geometry, walker = _parse_vehicle(section(data, "vehicle", problems), problems)
    user = _parse_user(section(data, "user", problems), problems)
    world, map_data = _parse_map(section(data, "map", problems, required=False), source, problems)
    path = _parse_path(section(data, "path", problems), map_data, pose, geometry, problems)
    if path is not None and walker is not None and not any(k == "vehicle.pose" for k, _ in problems):
        problems.extend(_start_problems(path, walker, world, pose, settings))
    estimator = _parse_localization(section(data, "localization", problems, required=False), geometry, problems,
                                    map_data, path)
    faults = _parse_faults(section(data, "faults", problems, required=False), problems)
    strategy, controller = _parse_controller(section(data, "controller", problems), path, geometry, walker,
                                             problems)
    _annotate_clearance(data.get("controller"), path, world, problems)
    steering = _user_for_walker(user, geometry, walker, problems)
    replanning = _parse_replanning(section(data, "replanning", problems, required=False), problems)
    crowd_for = _parse_people(data, source, settings, replanning, run.batch, problems)
    if problems:
        raise ScenarioError(problems, source)
    controller_sec = dict(data.get("controller") or {})

    def controller_for(new_path: Path) -> Any:
        """The scenario's strategy for another path (a re-planned one), built as for the first."""
        _annotate_clearance(controller_sec, new_path, world, [])
        rebuilt: Problems = []
        strategy_name = str(controller_sec.get("strategy"))
        keys = {k: v for k, v in controller_sec.items() if k != "strategy"}  # (as select() leaves them)
        ctrl = _build_strategy(STRATEGIES[strategy_name], new_path, keys, ("controller",), rebuilt, geometry)
        if rebuilt:  # pragma: no cover - the same keys built the first controller
            raise ScenarioError(rebuilt, source)
        return ctrl

    assert path is not None and walker is not None and steering is not None and user.speed is not None
    approach = DEFAULT_APPROACH_GAIN if controller.approach_gain is None else controller.approach_gain
    return Scenario(path=path, walker=walker, user=SimulatedUser(path, user.speed, steering),
                    controller=controller, strategy=strategy or "", pose=pose, settings=settings,
                    seed=run.seed, batch=run.batch, world=world, monitor_approach_gain=approach,
                    estimator=estimator, faults=faults, source=source, raw=data, crowd_for=crowd_for,
                    replanning=replanning, map_data=map_data, controller_for=controller_for)


def _annotate_clearance(sec: Any, path: Path | None, world: World | None, problems: list[tuple[str, str]]) -> None:
    """``[controller] adaptive_thresholds = true``: the thresholds adapt to the free space
    along the path (:func:`~sharewalk.control.guidance.adaptive_threshold_scale`), so the
    path gets the clearance profile of the scenario's obstacles, computed once; without
    obstacles there is nothing to adapt to, which is an input error."""
    if not (isinstance(sec, dict) and sec.get("adaptive_thresholds") is True) or path is None:
        return
    if world is None:
        problems.append(("controller.adaptive_thresholds", "adapting the thresholds to the free space needs "
                         "obstacles: add [map] name = \"lab\" (or file = ...) or map.obstacles"))
        return
    from .world import clearance_profile

    path.set_clearance(*clearance_profile(path, world))


def load_map_section(mc: Any, source: str | None, problems: list[tuple[str, str]]) -> Any:
    """The map of ``[map] file`` (relative to the scenario's folder) or ``[map] name``."""
    from ..planning import MapError, bundled_maps, load_bundled_map, load_map

    if mc.file is not None and mc.name is not None:
        problems.append(("map", "give either file or name, not both"))
        return None
    try:
        if mc.name is not None:
            if mc.name not in bundled_maps():
                problems.append(("map.name", f"expected one of the bundled maps {bundled_maps()}, got {mc.name!r}"))
                return None
            return load_bundled_map(mc.name)
        if mc.file is not None:
            file = FsPath(mc.file)
            if not file.is_absolute() and source is not None:
                file = FsPath(source).parent / file
            return load_map(file)
    except MapError as exc:
        problems.append(("map.file" if mc.file is not None else "map.name", str(exc)))
    return None


def _plan(map_data: Any, pose: tuple[float, float, float], goal: Any, geometry: WalkerGeometry,
          start_heading: float | None, problems: list[tuple[str, str]]) -> Path | None:
    """Plan the path from the vehicle pose to ``[path] plan_to`` (thesis §3.3)."""
    from ..planning import PlanningError, plan_path

    heading = pose[2] if start_heading is None else start_heading
    try:
        return plan_path(map_data, start=(pose[0], pose[1], heading),
                         goal=goal if isinstance(goal, str) else tuple(goal), geometry=geometry).path
    except (PlanningError, ValueError) as exc:
        problems.append(("path.plan_to", str(exc)))
    return None


def _start_problems(path: Path, walker: Walker, world: World | None, pose: tuple[float, float, float],
                    settings: SimSettings) -> list[tuple[str, str]]:
    """A pose from which the run could not take a single step is an input error, not a
    perfect run of zero seconds: past the end of the path, or inside an obstacle."""
    out = []
    x, y, _ = pose
    proj = path.project(np.array([x]), np.array([y]))
    if settings.stop_at_path_end and proj.s[0] >= path.length - 1e-9:
        out.append(("vehicle.pose", f"({x:g}, {y:g}) is at or past the end of the path (its closest point is "
                    f"the end, {float(proj.distance[0]):.4g} m away): the run would stop before its first step; "
                    f"expected a pose beside the path, before its end"))
    if world is not None and settings.stop_on_collision:
        state = walker.init(np.array([pose], dtype=float))
        clearance = float(world.clearance(walker.geometry, state)[0])
        if clearance <= 0.0:
            out.append(("vehicle.pose", f"({x:g}, {y:g}): the walker's footprint overlaps an obstacle by "
                        f"{-clearance:.3g} m: the run would stop before its first step; expected a pose in free space"))
    return out


def _compatibility(strategy: str, controller: Any, walker: Walker) -> list[tuple[str, str]]:
    out = []
    if controller.imposes_omega and not walker.imposes_omega:
        out.append(("controller.strategy", f"'{strategy}' imposes an angular velocity, which "
                    f"vehicle.model '{walker.name}' cannot do; expected a vehicle among "
                    f"{sorted(n for n, c in WALKERS.items() if c.imposes_omega)}"))
    missing = [a for a in controller.actuators if a not in walker.actuators]
    if missing:
        out.append(("controller.strategy", f"'{strategy}' drives {missing}, which vehicle.model "
                    f"'{walker.name}' does not have"))
    return out


def read_scenario_file(path: str | FsPath) -> dict[str, Any]:
    """The parsed TOML of a scenario file (:class:`ScenarioError` if it cannot be read)."""
    p = FsPath(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError([("", f"cannot read the file: {exc.strerror or exc}")], str(p)) from None
    except UnicodeDecodeError as exc:
        raise ScenarioError([("", f"expected UTF-8 text (TOML), got byte 0x{exc.object[exc.start]:02x} "
                                  f"at offset {exc.start}")], str(p)) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError([("", f"invalid TOML: {exc}")], str(p)) from None
    except RecursionError:
        raise ScenarioError([("", "invalid TOML: arrays or tables nested too deeply")], str(p)) from None


def load_scenario(path: str | FsPath) -> Scenario:
    """Read and validate a scenario TOML file (:class:`ScenarioError` if invalid)."""
    return parse_scenario(read_scenario_file(path), source=str(FsPath(path)))


def simulate(scenario: Scenario, *, seed: int | None = None, batch: int | None = None,
             progress: Callable[[float], None] | None = None, keep_log: bool = True,
             writers: Sequence[Any] = ()) -> Result:
    """Run a scenario; ``seed`` and ``batch`` override the file's ``[sim]`` values.

    ``keep_log=False`` keeps only what the metrics need (``Result.log`` is empty); the
    ``writers`` (:mod:`sharewalk.sim.writers`, e.g. an ``NpzWriter``) get every logged row.
    """
    b = scenario.batch if batch is None else int(batch)
    pose = np.tile(np.asarray(scenario.pose, dtype=float), (b, 1))
    crowd = scenario.crowd_for(b) if scenario.crowd_for is not None else None
    replanner = None
    if scenario.replanning is not None and scenario.replanning.enabled:
        if b != 1:
            raise ScenarioError([("sim.batch", f"re-planning gives each walker its own path: expected 1, got {b}")],
                                scenario.source)
        from ..planning.reactive import ReactiveReplanner

        replanner = ReactiveReplanner(scenario.replanning, scenario.controller_for, geometry=scenario.walker.geometry,
                                      person_radius=scenario.settings.person_radius, map=scenario.map_data)
    info = {"strategy": scenario.strategy, "vehicle": scenario.walker.name,
            "source": scenario.source}
    try:
        return simulate_walkers(scenario.path, scenario.walker, scenario.user, scenario.controller,
                                pose, scenario.settings,
                                seed=scenario.seed if seed is None else int(seed),
                                world=scenario.world, monitor_approach_gain=scenario.monitor_approach_gain,
                                estimator=scenario.estimator, progress=progress, info=info,
                                faults=scenario.faults, keep_log=keep_log, writers=list(writers) or None,
                                crowd=crowd, replanner=replanner)
    except ResourceLimitError as exc:
        key = {"batch": "sim.batch", "duration": "sim.duration_s"}[exc.key]
        raise ScenarioError([(key, str(exc))], scenario.source) from None
