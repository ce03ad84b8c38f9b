"""What a run folder holds beyond its log, and the conventions every exported stream shares.

``run.json`` (:data:`RUN_DESCRIPTION`, schema :data:`DESCRIPTION_SCHEMA`) is written by
:func:`sharewalk.io.outputs.write_outputs` beside ``metrics.json`` and the log for every
single run: the planned path (the one at t = 0), each path adopted by re-planning
(``replans``: ``t_s`` and the path, §3.3), the map's obstacles, walls and landmarks, and
the scenario's name, strategy, vehicle, period and actuation delay. The ROS 2 bags of
``sharewalk export RUN_DIR`` need it (:mod:`sharewalk.ros.export`).

The bags and the live Foxglove view (:mod:`sharewalk.live`) stamp the simulated time ``t``
[s] on one fixed epoch, :data:`SIM_EPOCH_NS` (2024-01-01T00:00:00Z; a fixed, non-zero
epoch: the same run gives the same bytes, and no tool reads a zero stamp as "unset"),
and name the walkers' body frames alike (:func:`base_frame`, REP-105).
"""

from __future__ import annotations

import json
import os
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ..errors import InputError

#: The description of a run folder that a bag needs beyond its log.
RUN_DESCRIPTION = "run.json"
#: The version tag of :data:`RUN_DESCRIPTION`.
DESCRIPTION_SCHEMA = "sharewalk.run/1"
#: The epoch of simulated time in exported streams [ns since 1970-01-01T00:00:00Z]:
#: 2024-01-01T00:00:00Z; a step at simulated time ``t`` [s] is stamped
#: ``SIM_EPOCH_NS + round(t * 1e9)`` (:func:`stamp_ns`).
SIM_EPOCH_NS = 1_704_067_200 * 1_000_000_000


def stamp_ns(t_s: float) -> int:
    """The stamp [ns] of simulated time ``t_s`` [s] on :data:`SIM_EPOCH_NS`."""
    return SIM_EPOCH_NS + round(float(t_s) * 1e9)


def frame_prefix(walker: int, walkers: int) -> str:
    """The frame prefix of walker ``walker`` of ``walkers``: none for a single walker,
    ``walker_<i>/`` for each walker of a batch (REP-105 frames ``walker_<i>/odom``,
    ``walker_<i>/base_link``)."""
    return "" if walkers == 1 else f"walker_{walker}/"


def base_frame(walker: int, walkers: int) -> str:
    """The body frame (REP-105 ``base_link``) of walker ``walker`` of ``walkers``."""
    return frame_prefix(walker, walkers) + "base_link"


def _ring(points: Any) -> list[list[float]]:
    return [[float(x), float(y)] for x, y in np.asarray(points, dtype=float).reshape(-1, 2)]


def _path_dict(path: Any) -> dict[str, list[float]]:
    pts = path.samples
    return {"x_m": pts.x.tolist(), "y_m": pts.y.tolist(), "theta_rad": pts.theta.tolist()}


def describe_result(result: Any, scenario: Any = None, name: str | None = None) -> dict[str, Any]:
    """The :data:`RUN_DESCRIPTION` of a run: its path, map and what produced it. With the
    scenario, obstacles and walls are told apart (the map's boundary is its walls);
    without, every obstacle of the result's world is an obstacle.

    A re-planned run (``result.info["replan_events"]`` of kind ``"replan"``) ends on its
    last detour (``result.path``): ``path`` is then the scenario's, the one at t = 0, and
    ``replans`` lists each adopted path with its time ``t_s``. Without the scenario the
    path at t = 0 is unknown: ``path`` is None."""
    info = dict(result.info or {})
    source = info.get("source") or (getattr(scenario, "source", None) if scenario is not None else None)
    path = result.path
    replans = [e for e in info.get("replan_events") or [] if e.get("kind") == "replan"]
    if replans:  # the path at t = 0 is the scenario's (unknown without it: None, no bag can be written)
        path = getattr(scenario, "path", None) if scenario is not None else None
    settings = getattr(result, "settings", None)
    desc: dict[str, Any] = {
        "schema": DESCRIPTION_SCHEMA,
        "scenario": name or (FsPath(source).stem if source else None),
        "source": source, "strategy": info.get("strategy"), "vehicle": info.get("vehicle"),
        "dt_s": float(settings.dt) if settings is not None else None,
        "actuation_delay_s": float(info.get("effective_delay_s", 0.0)),
        "path": None, "obstacles": [], "walls": [], "landmarks": [],
    }
    if path is not None:
        desc["path"] = _path_dict(path)
    if replans:
        desc["replans"] = [{"t_s": float(e["t"]), **_path_dict(e["path"])} for e in replans]
    map_data = getattr(scenario, "map_data", None) if scenario is not None else None
    if map_data is not None:
        desc["obstacles"] = [_ring(p) for p in map_data.obstacles]
        if map_data.boundary is not None:
            desc["walls"] = [_ring(map_data.boundary)]
        desc["landmarks"] = _ring(map_data.landmarks)
        inline = scenario.raw.get("map", {}).get("obstacles") if isinstance(scenario.raw, dict) else None
        desc["obstacles"] += [_ring(p) for p in (inline or [])]
    elif getattr(result, "world", None) is not None:
        desc["obstacles"] = [_ring(np.asarray(p.exterior.coords)[:-1]) for p in result.world.polygons]
    if "landmarks" in info:  # the estimator's landmark set (the map's and the scenario's)
        desc["landmarks"] = _ring(info["landmarks"])
    return desc


def write_description(folder: FsPath, desc: dict[str, Any]) -> FsPath:
    """Write ``desc`` as ``folder/run.json`` (under a temporary name, then renamed)."""
    file = FsPath(folder) / RUN_DESCRIPTION
    tmp = file.with_name(f".{file.name}.partial-{os.getpid()}")
    try:
        tmp.write_text(json.dumps(desc) + "\n", encoding="utf-8")
        os.replace(tmp, file)
    finally:
        tmp.unlink(missing_ok=True)
    return file


def read_description(run_dir: FsPath) -> dict[str, Any]:
    """The :data:`RUN_DESCRIPTION` of a run folder, checked (:class:`InputError` naming the
    file and key otherwise)."""
    file = FsPath(run_dir) / RUN_DESCRIPTION
    if not file.is_file():
        raise InputError([("", f"no {RUN_DESCRIPTION}: the planned path and the map a bag needs are missing; "
                               "expected a folder of one run written by `sharewalk run SCENARIO.toml`")],
                         str(run_dir))
    try:
        desc = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError([("", f"cannot read it as JSON: {exc}")], str(file)) from None
    problems: list[tuple[str, str]] = []
    if not isinstance(desc, dict) or desc.get("schema") != DESCRIPTION_SCHEMA:
        raise InputError([("schema", f"expected {DESCRIPTION_SCHEMA!r}")], str(file))
    path = desc.get("path")
    if not isinstance(path, dict):
        problems.append(("path", "missing: expected the planned path {x_m, y_m, theta_rad}"))
    else:
        _check_path(path, "path", problems)
    replans = desc.get("replans", [])
    if not isinstance(replans, list):
        problems.append(("replans", "expected a list of {t_s, x_m, y_m, theta_rad}"))
    else:
        for i, r in enumerate(replans):
            key = f"replans[{i}]"
            if not isinstance(r, dict):
                problems.append((key, "expected {t_s, x_m, y_m, theta_rad}"))
                continue
            t_s = _numbers(r.get("t_s"), ())
            if t_s is None or t_s < 0:
                problems.append((f"{key}.t_s", "expected a finite time >= 0 [s]"))
            _check_path(r, key, problems)
    for key in ("obstacles", "walls"):
        rings = desc.get(key, [])
        if not isinstance(rings, list):
            problems.append((key, "expected a list of polygons [[x, y], ...]"))
            continue
        for i, ring in enumerate(rings):
            pts = _numbers(ring, (-1, 2))
            if pts is None or len(pts) < 3:
                problems.append((f"{key}[{i}]", "expected a polygon: at least 3 points [x, y] of finite numbers"))
    if _numbers(desc.get("landmarks", []), (-1, 2)) is None:
        problems.append(("landmarks", "expected a list of points [x, y] of finite numbers"))
    if problems:
        raise InputError(problems, str(file))
    return desc


def _numbers(value: Any, shape: tuple[int, ...]) -> Any:
    """``value`` as a float array of ``shape`` (``-1``: any length; ``()``: a scalar), or
    None when it is not one (strings, ragged or nested lists, booleans, NaN, infinity)."""
    if isinstance(value, (bool, str)) or value is None:
        return None
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    if shape == ():
        return float(arr) if arr.ndim == 0 and np.isfinite(arr) else None
    if arr.size == 0 and shape == (-1, 2):
        return arr.reshape(0, 2)
    if arr.ndim != len(shape) or any(want != -1 and got != want for got, want in zip(arr.shape, shape, strict=True)):
        return None
    if np.asarray(value, dtype=object).dtype == object and any(isinstance(v, (bool, str)) for v in np.ravel(
            np.asarray(value, dtype=object))):
        return None
    return arr if np.isfinite(arr).all() else None


def _check_path(path: dict[str, Any], key: str, problems: list[tuple[str, str]]) -> None:
    arrays = [_numbers(path.get(k), (-1,)) for k in ("x_m", "y_m", "theta_rad")]
    if any(a is None for a in arrays) or len(arrays[0]) < 2 or any(len(a) != len(arrays[0]) for a in arrays):
        problems.append((key, "expected x_m, y_m, theta_rad: equal lists of at least 2 finite numbers"))


__all__ = ["DESCRIPTION_SCHEMA", "RUN_DESCRIPTION", "SIM_EPOCH_NS", "base_frame", "describe_result", "frame_prefix",
           "read_description", "stamp_ns", "write_description"]
