"""Every scenario key: the parameter groups of each section, and their documentation.

:func:`parameter_groups` lists ``(section, selector, parameter class)`` for every group
of keys (the ``[sim]`` settings, the path and map options, the walker's geometry and
hardware, each user model and speed profile, each registered strategy and its variants,
the localization, the faults); :func:`describe_keys` gives their rows for
``sharewalk params``.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass
from typing import Any

from .._params import param, validate
from ..control.registry import STRATEGIES
from ..geometry.path import DEFAULT_SPACING_M
from ..localization.ekf import EkfParams
from ..localization.landmarks import LandmarkSensorParams
from ..localization.odometry import OdometryParams
from ..models.walkers import WALKERS, WalkerGeometry
from ..users import USER_MODELS
from ..users.haptic import HapticResponse
from ..users.speed import SPEED_PROFILES
from .config import config_key, is_angle
from .faults import FaultParams
from .loop import SimSettings

#: ``[localization] model``: what pose the controller sees (``None``: the truth).
ESTIMATORS: dict[str, type | None] = {"truth": None, "odometry": OdometryParams, "ekf": EkfParams}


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
    groups += [("localization", 'model = "ekf"', EkfParams), ("localization", 'model = "ekf"', LandmarkSensorParams)]
    groups += [("faults", "", FaultParams)]
    from ..planning.reactive import ReplanningParams  # (planning is imported when the keys are listed)

    groups += [("replanning", "", ReplanningParams)]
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
        angle = is_angle(f)
        if angle:
            default = None if default is None else math.degrees(default)
            unit = "deg" if unit == "rad" else "deg/s"
        numeric = is_numeric(hints[f.name]) and not meta.get("choices")
        rows.append({"key": config_key(f), "default": default, "unit": unit,
                     "symbol": meta.get("symbol", ""), "source": meta.get("source", ""),
                     "doc": meta.get("doc", ""),
                     "range": param_range(meta, math.degrees if angle else None) if numeric else None})
    return rows
