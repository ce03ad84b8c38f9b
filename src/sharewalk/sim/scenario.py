"""Scenario files: TOML validated against the parameter dataclasses.

A scenario has the sections ``[sim]``, ``[path]``, ``[vehicle]``, ``[user]`` (with
``[user.speed]``), ``[controller]`` and optionally ``[map]``. The accepted keys of each
parameter group are generated from the frozen dataclass that holds its defaults
(:func:`sharewalk._params.param`), with a unit suffix: ``_s``, ``_m``, ``_mps``,
``_radps``, ``_hz``, ``_a``, and ``_deg`` for angles (degrees only at this edge). So a
default lives in one place and the file schema cannot drift from the code.

Errors name the file, the key path (``controller.kappa``) and what was expected, and
all problems of a file are reported at once.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import typing
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path as FsPath
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model

from .._params import ParameterError, param, validate
from ..control.approach import DEFAULT_APPROACH_GAIN
from ..control.registry import STRATEGIES, StrategySpec
from ..errors import InputError
from ..geometry.path import DEFAULT_SPACING_M, Path, PathError
from ..localization.odometry import OdometryEstimator, OdometryParams
from ..models.walkers import WALKERS, Walker, WalkerGeometry
from ..users import USER_MODELS
from ..users.haptic import HapticResponse
from ..users.speed import SPEED_PROFILES
from ..users.user import SimulatedUser
from .faults import FaultParams
from .loop import ResourceLimitError, SimSettings, simulate_walkers
from .result import Result
from .world import World

Loc = tuple[str | int, ...]

#: Config-key suffix for each SI unit of a parameter field.
UNIT_SUFFIX = {"s": "_s", "m": "_m", "m/s": "_mps", "rad": "_deg", "rad/s": "_radps",
               "Hz": "_hz", "A": "_a"}


class ScenarioError(InputError):
    """Invalid scenario: ``problems`` lists ``(key path, what was expected)``."""


# ---------------------------------------------------------------- parameter groups
def config_key(f: dataclasses.Field) -> str:
    if _is_angle(f) and f.metadata.get("unit") == "rad/s":
        return f.name + "_dps"
    return f.name + UNIT_SUFFIX.get(f.metadata.get("unit", ""), "")


def _is_angle(f: dataclasses.Field) -> bool:
    """Fields exposed in degrees (or degrees per second) in scenario files."""
    unit = f.metadata.get("unit")
    return unit == "rad" or (unit == "rad/s" and bool(f.metadata.get("degrees")))


@cache
def config_model(cls: type) -> type[BaseModel]:
    """Pydantic model of the config keys of a parameter dataclass (cached)."""
    hints = typing.get_type_hints(cls)
    fields: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        meta = f.metadata
        if dataclasses.is_dataclass(hints[f.name]):  # a nested table, e.g. [user.haptic]
            sub = config_model(hints[f.name])
            fields[f.name] = (sub, Field(default_factory=sub))
            continue
        scale = math.degrees(1.0) if _is_angle(f) else 1.0
        bounds = {}
        for b in ("gt", "ge", "lt", "le"):
            if meta.get(b) is not None:
                bounds[b] = meta[b] * scale
        typ = _config_type(hints[f.name])
        if meta.get("choices"):
            typ = Literal[tuple(meta["choices"])]  # type: ignore[misc]
        default = f.default
        if _is_angle(f) and default is not None:
            default = math.degrees(default)
        desc = " ".join(x for x in (meta.get("doc", ""), meta.get("source", "")) if x)
        fields[config_key(f)] = (typ, Field(default, description=desc, **bounds))
    return create_model(f"{cls.__name__}Config", __config__=ConfigDict(extra="forbid", strict=True, allow_inf_nan=False),
                        **fields)


def _config_type(typ: Any) -> Any:
    """TOML has arrays, not tuples: accept lists where the dataclass stores tuples."""
    if typing.get_origin(typ) is tuple:
        args = [a for a in typing.get_args(typ) if a is not Ellipsis]
        inner = _config_type(args[0]) if len(set(args)) == 1 else Any
        return list[inner]  # type: ignore[valid-type]
    return typ


def build_params(cls: type, data: dict[str, Any], loc: Loc, problems: list[tuple[str, str]],
                 **fixed: Any) -> Any:
    """Validate ``data`` (config keys) and build ``cls``; record problems at ``loc``."""
    try:
        model = config_model(cls).model_validate(data)
    except ValidationError as exc:
        problems.extend(_pydantic_problems(exc, loc))
        return None
    return _from_model(cls, model, loc, problems, fixed)


def _from_model(cls: type, model: BaseModel, loc: Loc, problems: list[tuple[str, str]],
                fixed: dict[str, Any] | None = None) -> Any:
    """Build the dataclass from its validated config model, converting degrees."""
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = dict(fixed or {})
    keys = {}
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(hints[f.name]):
            sub = _from_model(hints[f.name], getattr(model, f.name), loc + (f.name,), problems)
            if sub is None:
                return None
            kwargs[f.name] = sub
            continue
        key = config_key(f)
        keys[f.name] = key
        val = getattr(model, key)
        if _is_angle(f) and val is not None:
            val = math.radians(val)
        elif isinstance(val, list):
            val = tuple(tuple(v) if isinstance(v, list) else v for v in val)
        kwargs[f.name] = val
    try:
        return cls(**kwargs)
    except ParameterError as exc:
        problems.append((_dotted(loc + (keys.get(exc.field, exc.field),)), exc.message))
        return None


def _dotted(loc: Loc) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _pydantic_problems(exc: ValidationError, loc: Loc) -> list[tuple[str, str]]:
    out = []
    for err in exc.errors(include_url=False):
        where = _dotted(loc + tuple(err["loc"]))
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        elif "input" in err and err["type"] not in ("missing",):
            msg += f" (got {err['input']!r})"
        out.append((where, msg))
    return out


def _select(data: dict[str, Any], key: str, registry: dict[str, Any], loc: Loc,
            problems: list[tuple[str, str]], default: str | None = None) -> str | None:
    """Pop the selector ``key`` (e.g. ``strategy``) and check it names a registry entry."""
    name = data.pop(key, default)
    if name is None:
        problems.append((_dotted(loc + (key,)), f"missing; expected one of {sorted(registry)}"))
        return None
    if not isinstance(name, str) or name not in registry:
        problems.append((_dotted(loc + (key,)), f"expected one of {sorted(registry)}, got {name!r}"))
        return None
    return name


# ---------------------------------------------------------------- strategies
def _build_strategy(spec: StrategySpec, path: Path, data: dict[str, Any], loc: Loc, problems: list,
                    geometry: WalkerGeometry | None) -> Any:
    """The strategy of a registry record from the ``[controller]`` keys (without
    ``strategy``): its variant (``law = ...``), its parameters, the walker's geometry."""
    variant = spec.default_variant
    if spec.selector is not None:
        variant = _select(data, spec.selector, dict(spec.params), loc, problems, default=spec.default_variant)
        if variant is None:
            return None
    params = build_params(spec.params[variant], data, loc, problems)
    return None if params is None else spec.build(path, params, geometry, variant)


@dataclass(frozen=True, kw_only=True)
class RunOptions:
    """``[sim]`` keys that are not simulation settings: the seed and the batch size."""

    seed: int = param(0, unit="", symbol="", source="", doc="root seed of every random stream", ge=0,
                      le=2**53)
    batch: int = param(1, unit="", symbol="", source="",
                       doc="walkers simulated at once (Monte Carlo; a run that would not fit in memory is refused)",
                       ge=1, le=100_000_000)

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True, kw_only=True)
class PathOptions:
    """``[path]`` keys: the path given by waypoints, or planned on the ``[map]``."""

    waypoints: list[list[float]] | None = param(
        None, unit="", source="§2.2.1", doc="[[x, y], ...] in metres: 2 points make a line, more a G1 clothoid "
        "spline through them (give either waypoints or plan_to)")
    plan_to: str | list[float] | None = param(
        None, unit="", source="§3.3", doc="a place of the [map] or [x, y] in metres: the path is planned from "
        "vehicle.pose (give either waypoints or plan_to)")
    start_heading: float | None = param(None, unit="rad", source="chosen",
                                        doc="heading imposed at the first waypoint (default: the spline's)",
                                        ge=-2 * math.pi, le=2 * math.pi)
    spacing: float = param(DEFAULT_SPACING_M, unit="m", source="chosen",
                           doc="distance between the path samples used for evaluation and projection",
                           ge=0.001, le=0.1)

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True, kw_only=True)
class MapOptions:
    """``[map]`` keys: a map file or bundled map, and/or inline obstacles."""

    file: str | None = param(None, unit="", source="§3.3",
                             doc="a map TOML file, relative to the scenario (see `sharewalk maps`)")
    name: str | None = param(None, unit="", source="§3.3", doc="a bundled map: \"lab\" or \"department\"")
    obstacles: list[list[list[float]]] | None = param(None, unit="", source="chosen",
                                                      doc="polygons [[[x, y], ...], ...] in metres, added to the map's")


def parameter_groups() -> list[tuple[str, str, type]]:
    """``(section, selector, parameter class)`` for every group of scenario keys."""
    groups: list[tuple[str, str, type]] = [("sim", "", RunOptions), ("sim", "", SimSettings),
                                           ("path", "", PathOptions), ("map", "", MapOptions),
                                           ("vehicle", "", WalkerGeometry)]
    groups += _hardware_groups()
    groups += [("user", f'model = "{n}"', c) for n, c in USER_MODELS.items()]
    groups += [("user.haptic", 'model = "haptic_responsive"', HapticResponse)]
    groups += [("user.speed", f'profile = "{n}"', c) for n, c in SPEED_PROFILES.items()]
    for name, spec in STRATEGIES.items():
        groups += [("controller", f'strategy = "{name}"' + (f', {spec.selector} = "{v}"' if spec.selector else ""), c)
                   for v, c in spec.params.items()]
    groups += [("localization", 'model = "odometry"', OdometryParams)]
    groups += [("faults", "", FaultParams)]
    return groups


def _hardware_groups() -> list[tuple[str, str, type]]:
    """The ``[vehicle]`` keys of each walker's hardware, and their nested tables."""
    out = []
    for name, cls in WALKERS.items():
        hw = cls.hardware_params
        if hw is None:
            continue
        out.append(("vehicle", f'model = "{name}"', hw))
        hints = typing.get_type_hints(hw)
        out += [(f"vehicle.{f.name}", f'model = "{name}"', hints[f.name]) for f in dataclasses.fields(hw)
                if dataclasses.is_dataclass(hints[f.name])]
    return out


def describe_keys(cls: type) -> list[dict[str, Any]]:
    """One row per scenario key of a parameter class: key, default (config units), unit,
    thesis symbol, source, description and range.

    ``range`` is the accepted interval in config units (degrees for ``_deg`` keys) as
    :func:`sharewalk._params.param_range` gives it, ``{"low", "low_inclusive", "high",
    "high_inclusive", "text"}`` with e.g. ``text = "(0, 1]"``; ``None`` for a key that is not
    a number (a flag, a choice, a list)."""
    from .._params import is_numeric, param_range

    rows = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(hints[f.name]):
            continue  # a nested table, listed as its own group
        meta = f.metadata
        default = f.default
        unit = meta.get("unit", "")
        angle = _is_angle(f)
        if angle:
            default = None if default is None else math.degrees(default)
            unit = "deg" if unit == "rad" else "deg/s"
        numeric = is_numeric(hints[f.name]) and not meta.get("choices")
        rows.append({"key": config_key(f), "default": default, "unit": unit,
                     "symbol": meta.get("symbol", ""), "source": meta.get("source", ""),
                     "doc": meta.get("doc", ""),
                     "range": param_range(meta, math.degrees if angle else None) if numeric else None})
    return rows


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

    def replace(self, **changes: Any) -> Scenario:
        return dataclasses.replace(self, **changes)


_SECTIONS = ("sim", "path", "vehicle", "user", "controller", "map", "localization", "faults")

#: ``[localization] model``: what pose the controller sees.
ESTIMATORS = {"truth": None, "odometry": OdometryParams}


def _section(data: dict[str, Any], name: str, problems: list, required: bool = True) -> dict[str, Any]:
    sec = data.get(name)
    if sec is None:
        if required:
            problems.append((name, "missing section"))
        return {}
    if not isinstance(sec, dict):
        problems.append((name, f"expected a table, got {type(sec).__name__}"))
        return {}
    return dict(sec)


def parse_scenario(data: dict[str, Any], source: str | None = None) -> Scenario:
    """Validate a scenario given as a dict (the parsed TOML) and build its objects."""
    problems: list[tuple[str, str]] = []
    if not isinstance(data, dict):
        raise ScenarioError([("", "a scenario must be a table")], source)
    for key in data:
        if key not in _SECTIONS:
            problems.append((key, f"unknown section; expected one of {list(_SECTIONS)}"))

    # [sim]
    sim = _section(data, "sim", problems, required=False)
    run_keys = {config_key(f) for f in dataclasses.fields(RunOptions)}
    run = build_params(RunOptions, {k: v for k, v in sim.items() if k in run_keys}, ("sim",), problems)
    run = run or RunOptions()
    seed, batch = run.seed, run.batch
    settings = build_params(SimSettings, {k: v for k, v in sim.items() if k not in run_keys}, ("sim",),
                            problems) or SimSettings()

    # [vehicle]
    sec = _section(data, "vehicle", problems)
    model_name = _select(sec, "model", WALKERS, ("vehicle",), problems)
    pose_raw = sec.pop("pose", None)
    pose = (0.0, 0.0, 0.0)
    if pose_raw is None:
        problems.append(("vehicle.pose", "missing; expected [x_m, y_m, theta_deg]"))
    elif (not isinstance(pose_raw, list) or len(pose_raw) != 3
          or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                     for v in pose_raw)):
        problems.append(("vehicle.pose", f"expected [x_m, y_m, theta_deg], three finite numbers, got {pose_raw!r}"))
    else:
        pose = (float(pose_raw[0]), float(pose_raw[1]), math.radians(pose_raw[2]))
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

    # [user] and [user.speed]
    sec = _section(data, "user", problems)
    speed_sec = sec.pop("speed", {"profile": "constant"})
    if not isinstance(speed_sec, dict):
        problems.append(("user.speed", "expected a table"))
        speed_sec = {"profile": "constant"}
    speed_sec = dict(speed_sec)
    behaviour = _select(sec, "model", USER_MODELS, ("user",), problems)
    user_keys = set(sec)
    steering = build_params(USER_MODELS[behaviour], sec, ("user",), problems) if behaviour else None
    profile = _select(speed_sec, "profile", SPEED_PROFILES, ("user", "speed"), problems, default="constant")
    speed = build_params(SPEED_PROFILES[profile], speed_sec, ("user", "speed"), problems) if profile else None

    # [map]
    world, map_data = None, None
    sec = _section(data, "map", problems, required=False)
    if sec:
        mc = build_params(MapOptions, sec, ("map",), problems)
        if mc is not None:
            map_data = _load_map_section(mc, source, problems)
            polygons = list(mc.obstacles or ())
            labels = [f"obstacle {i}" for i in range(len(polygons))]  # under the key map.obstacles
            if map_data is not None:
                known = map_data.obstacle_polygons()
                polygons = known + polygons
                labels = [f"the map's obstacle or wall {i}" for i in range(len(known))] + labels
            if polygons:
                try:
                    world = World(polygons, labels=labels)
                except ValueError as exc:
                    problems.append(("map.obstacles", str(exc)))

    # [path]
    path = None
    sec = _section(data, "path", problems)
    pc = build_params(PathOptions, sec, ("path",), problems)
    if pc is not None:
        if (pc.waypoints is None) == (pc.plan_to is None):
            problems.append(("path", "give either waypoints = [[x, y], ...] or plan_to = \"place\" (with [map])"))
        elif pc.waypoints is not None:
            try:
                path = Path.from_waypoints(pc.waypoints, start_heading=pc.start_heading, spacing=pc.spacing)
            except PathError as exc:
                problems.append(("path.waypoints", str(exc)))
        elif map_data is None:
            if not any(key == "map" or key.startswith("map.") for key, _ in problems):
                problems.append(("path.plan_to", "planning needs a map: add [map] file = \"...\" or name = \"lab\""))
        elif geometry is not None:
            path = _plan(map_data, pose, pc.plan_to, geometry, pc.start_heading, problems)

    if path is not None and walker is not None and not any(k == "vehicle.pose" for k, _ in problems):
        problems.extend(_start_problems(path, walker, world, pose, settings))

    # [localization]
    estimator = None
    sec = _section(data, "localization", problems, required=False)
    if sec:
        kind = _select(sec, "model", ESTIMATORS, ("localization",), problems, default="truth")
        if kind == "odometry":
            est_params = build_params(OdometryParams, sec, ("localization",), problems)
            if est_params is not None and geometry is not None:
                estimator = OdometryEstimator(geometry, est_params)
        elif kind == "truth" and sec:
            problems.extend((f"localization.{k}", "unknown key") for k in sec)

    # [faults]
    faults = None
    sec = _section(data, "faults", problems, required=False)
    if sec:
        faults = build_params(FaultParams, sec, ("faults",), problems)

    # [controller]
    sec = _section(data, "controller", problems)
    strategy = _select(sec, "strategy", STRATEGIES, ("controller",), problems)
    controller = None
    if strategy and path is not None:
        controller = _build_strategy(STRATEGIES[strategy], path, sec, ("controller",), problems, geometry)
    if controller is not None and walker is not None:
        problems.extend(_compatibility(strategy or "", controller, walker))
    if (steering is not None and geometry is not None and hasattr(steering, "front_distance")
            and "front_distance_m" not in user_keys):  # the user steers the walker they push
        steering = dataclasses.replace(steering, front_distance=geometry.front_distance)
    if steering is not None and walker is not None and steering.acts_on == "torque" \
            and not walker.has_steering_column:
        problems.append(("user.model", f"'{behaviour}' acts on a steering column, which vehicle.model "
                         f"'{walker.name}' does not have; expected vehicle.model = \"front_steering\""))

    if problems:
        raise ScenarioError(problems, source)
    assert path is not None and walker is not None and steering is not None and speed is not None
    approach = DEFAULT_APPROACH_GAIN if controller.approach_gain is None else controller.approach_gain
    return Scenario(path=path, walker=walker, user=SimulatedUser(path, speed, steering),
                    controller=controller, strategy=strategy or "", pose=pose, settings=settings,
                    seed=seed, batch=batch, world=world, monitor_approach_gain=approach,
                    estimator=estimator, faults=faults, source=source, raw=data)


def _load_map_section(mc: Any, source: str | None, problems: list[tuple[str, str]]) -> Any:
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


def load_scenario(path: str | FsPath) -> Scenario:
    """Read and validate a scenario TOML file (:class:`ScenarioError` if invalid)."""
    p = FsPath(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError([("", f"cannot read the file: {exc.strerror or exc}")], str(p)) from None
    except UnicodeDecodeError as exc:
        raise ScenarioError([("", f"expected UTF-8 text (TOML), got byte 0x{exc.object[exc.start]:02x} "
                                  f"at offset {exc.start}")], str(p)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError([("", f"invalid TOML: {exc}")], str(p)) from None
    except RecursionError:
        raise ScenarioError([("", "invalid TOML: arrays or tables nested too deeply")], str(p)) from None
    return parse_scenario(data, source=str(p))


def simulate(scenario: Scenario, *, seed: int | None = None, batch: int | None = None,
             progress: Callable[[float], None] | None = None) -> Result:
    """Run a scenario; ``seed`` and ``batch`` override the file's ``[sim]`` values."""
    b = scenario.batch if batch is None else int(batch)
    pose = np.tile(np.asarray(scenario.pose, dtype=float), (b, 1))
    info = {"strategy": scenario.strategy, "vehicle": scenario.walker.name,
            "source": scenario.source}
    try:
        return simulate_walkers(scenario.path, scenario.walker, scenario.user, scenario.controller,
                                pose, scenario.settings,
                                seed=scenario.seed if seed is None else int(seed),
                                world=scenario.world, monitor_approach_gain=scenario.monitor_approach_gain,
                                estimator=scenario.estimator, progress=progress, info=info,
                                faults=scenario.faults)
    except ResourceLimitError as exc:
        key = {"batch": "sim.batch", "duration": "sim.duration_s"}[exc.key]
        raise ScenarioError([(key, str(exc))], scenario.source) from None
