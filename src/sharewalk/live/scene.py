"""A run's log as Foxglove messages: the static map, and per logged step the walkers'
footprints, frames, people, device events and signals (see :mod:`.channels` for the
topics).

:class:`LiveRun` reads a :class:`~sharewalk.sim.result.Result` (a single run of
:class:`~sharewalk.sim.scenario.Scenario` or a group run of
:class:`~sharewalk.group.scenario.GroupScenario`) once, into (T, B) arrays, and builds the
messages of row ``k`` on demand; nothing here opens a socket, so the same messages can
be encoded without a server (the benchmark's reference).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from foxglove.messages import (
    ArrowPrimitive,
    Color,
    CubePrimitive,
    CylinderPrimitive,
    FrameTransform,
    FrameTransforms,
    LinePrimitive,
    LinePrimitiveLineType,
    Log,
    LogLevel,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneEntityDeletion,
    SceneEntityDeletionType,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    Timestamp,
    TriangleListPrimitive,
    Vector3,
)

from ..models.geometry import WalkerGeometry
from .channels import MAP_FRAME, SIGNAL_FIELDS, TRAIL_EVERY_S, TRAIL_MAX_POINTS, base_frame, log_time_ns

# Colours (r, g, b, a), as the figures of sharewalk.viz draw them.
USER_RGBA = (0.12, 0.47, 0.71, 0.85)      # tab:blue: the user holds the authority
ROBOT_RGBA = (0.84, 0.15, 0.16, 0.85)     # tab:red: the robot holds it
BRAKING_RGBA = (1.0, 0.50, 0.05, 0.85)    # tab:orange: the braking mode of a group run
FINISHED_RGBA = (0.5, 0.5, 0.5, 0.5)
OBSTACLE_RGBA = (0.55, 0.55, 0.55, 0.9)
WALL_RGBA = (0.35, 0.35, 0.35, 1.0)
PATH_RGBA = (0.1, 0.1, 0.1, 1.0)
WAYPOINT_RGBA = (0.9, 0.0, 0.0, 1.0)
LANDMARK_RGBA = (0.35, 0.35, 0.35, 1.0)
PLACE_RGBA = (0.17, 0.63, 0.17, 1.0)
PERSON_RGBA = (0.55, 0.34, 0.29, 0.9)     # tab:brown
EVENT_RGBA = {"brake": (0.0, 0.0, 0.0, 1.0), "bracelet_left": (1.0, 0.50, 0.05, 1.0),
              "bracelet_right": (0.58, 0.40, 0.74, 1.0), "motor": (0.84, 0.15, 0.16, 1.0),
              "steer": (0.09, 0.75, 0.81, 1.0)}
#: Heights [m] of the extruded obstacles and walls, and of the walker's disc.
OBSTACLE_HEIGHT_M = 0.75
WALL_HEIGHT_M = 1.2
FOOTPRINT_HEIGHT_M = 0.05
PERSON_HEIGHT_M = 1.7
#: A device event's marker [m] (a sphere where the walker was at its onset).
EVENT_MARKER_M = 0.12


def _colour(rgba: tuple[float, float, float, float]) -> Color:
    return Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _stamp(ns: int) -> Timestamp:
    return Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def _yaw(theta: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * theta), w=math.cos(0.5 * theta))


def _pose(x: float = 0.0, y: float = 0.0, z: float = 0.0, theta: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=_yaw(theta))


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _ffill(values: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """``values`` (T, B) with each invalid entry replaced by the last valid one above it
    (the first valid one for a leading run of invalid entries)."""
    out = values.astype(float, copy=True)
    for j in range(out.shape[1]):
        ok = np.flatnonzero(valid[:, j])
        if not len(ok):
            out[:, j] = 0.0
            continue
        idx = np.maximum.accumulate(np.where(valid[:, j], np.arange(len(out)), -1))
        idx[idx < 0] = ok[0]
        out[:, j] = out[idx, j]
    return out


@dataclass(frozen=True)
class Event:
    """A device event: at row ``row``, walker ``walker`` ``kind`` (a key of
    :data:`EVENT_RGBA`, or ``authority``), described by ``text``."""

    row: int
    walker: int
    kind: str
    text: str


def device_events(log: dict[str, np.ndarray], active: np.ndarray) -> list[Event]:
    """Every onset or release of a device command and every authority change in the log,
    in row order: ``act.brake`` and ``act.bracelet`` (sided: +1 left, -1 right),
    ``act.motor_left``/``act.motor_right`` (engaged when non-zero), ``act.steer_mode``
    (rigid / compliant) and ``authority`` (the robot takes over / hands back), only
    while the walker is active."""
    events: list[Event] = []
    rows, walkers = active.shape

    def changes(values: np.ndarray) -> np.ndarray:
        v = np.nan_to_num(np.asarray(values, dtype=float))
        prev = np.vstack([np.zeros((1, walkers)), v[:-1]])
        return (v != prev) & active

    if "act.brake" in log:
        v = np.nan_to_num(log["act.brake"])
        for k, i in zip(*np.nonzero(changes(v)), strict=True):
            side = {1.0: "left wheel", -1.0: "right wheel"}.get(float(np.sign(v[k, i])), "")
            text = f"brake: {side}" if v[k, i] != 0 else "brake released"
            events.append(Event(int(k), int(i), "brake", text))
    if "act.bracelet" in log:
        v = np.nan_to_num(log["act.bracelet"])
        for k, i in zip(*np.nonzero(changes(v)), strict=True):
            if v[k, i] == 0:
                events.append(Event(int(k), int(i), "bracelet_off", "bracelets off"))
            else:
                side = "left" if v[k, i] > 0 else "right"
                events.append(Event(int(k), int(i), f"bracelet_{side}", f"bracelet: turn {side}"))
    motors = [log[c] for c in ("act.motor_left", "act.motor_right") if c in log]
    if motors:
        engaged = np.any([np.nan_to_num(m) != 0 for m in motors], axis=0).astype(float)
        for k, i in zip(*np.nonzero(changes(engaged)), strict=True):
            events.append(Event(int(k), int(i), "motor", "motors engaged" if engaged[k, i] else "motors passive"))
    if "act.steer_mode" in log:
        v = np.nan_to_num(log["act.steer_mode"])
        first = np.zeros_like(active)
        first[0] = True  # the initial mode is a state, not an event
        for k, i in zip(*np.nonzero(changes(v) & ~first), strict=True):
            events.append(Event(int(k), int(i), "steer", "steering rigid" if v[k, i] else "steering compliant"))
    if "authority" in log:
        robot = (np.nan_to_num(log["authority"]) > 0).astype(float)
        for k, i in zip(*np.nonzero(changes(robot)), strict=True):
            events.append(Event(int(k), int(i), "authority",
                                "robot takes the authority" if robot[k, i] else "user holds the authority"))
    events.sort(key=lambda e: (e.row, e.walker))
    return events


class LiveRun:
    """A run's log ready to be played (module docstring).

    ``result``: a :class:`~sharewalk.sim.result.Result` with its log; ``scenario``: the
    scenario it came from (for the map's walls, landmarks and places and the walker's
    geometry), or None.
    """

    def __init__(self, result: Any, scenario: Any = None) -> None:
        if not result.has_log or not len(result.log["t"]):
            raise ValueError("the live view needs the run's per-step log (simulate with keep_log=True)")
        log = result.log
        self.result = result
        self.scenario = scenario
        self.t = np.asarray(log["t"][:, 0], dtype=float)
        self.rows, self.walkers = log["t"].shape
        self.active = np.asarray(log["active"]) > 0.5
        valid = self.active & np.isfinite(log["x"]) & np.isfinite(log["y"]) & np.isfinite(log["theta"])
        self.x, self.y, self.theta = (_ffill(np.asarray(log[c]), valid) for c in ("x", "y", "theta"))
        walker = getattr(scenario, "walker", None)
        geometry = getattr(walker, "geometry", None) or WalkerGeometry()
        self.radius = float(result.info.get("footprint_radius", geometry.footprint_radius))
        self.offset = float(geometry.footprint_offset)
        self.robot = np.nan_to_num(np.asarray(log.get("authority", np.zeros_like(self.x)))) > 0
        mode = log.get("mode")
        self.braking = (np.nan_to_num(np.asarray(mode)) == 2) if mode is not None else np.zeros_like(self.robot)
        self.fields = [name for name, (col, _, _) in SIGNAL_FIELDS.items() if col in log]
        self._columns = [(name, np.asarray(log[SIGNAL_FIELDS[name][0]], dtype=float)) for name in self.fields]
        self.events = device_events(log, self.active)
        self._events_at: dict[int, list[Event]] = {}
        for e in self.events:
            self._events_at.setdefault(e.row, []).append(e)
        self.people = self._people(result.info.get("people"))
        self._present = np.zeros(0, dtype=bool)
        dt = float(np.median(np.diff(self.t))) if self.rows > 1 else 1.0
        self.trail_every = max(1, int(round(TRAIL_EVERY_S / dt))) if dt > 0 else 1

    # ------------------------------------------------------------------ people
    def _people(self, people: Any) -> tuple[np.ndarray, np.ndarray, float, int] | None:
        """(T, G, P) positions of the moving people, their radius and the walkers per
        group (a single run: one walker per window; a group run: ``group_size``)."""
        if not people or np.asarray(people["x"]).size == 0:
            return None
        px, py = np.asarray(people["x"], dtype=float), np.asarray(people["y"], dtype=float)
        if px.ndim != 3:
            return None
        per_group = int(self.result.info.get("group_size", 1))
        return px, py, float(people.get("radius_m", 0.25)), per_group

    # ------------------------------------------------------------------ static scene
    def static_update(self) -> SceneUpdate:
        """The static scene in the ``map`` frame: obstacles (grey prisms), walls, landmarks,
        places, the planned path (black) and its waypoints (red)."""
        r, sc = self.result, self.scenario
        map_data = getattr(sc, "map_data", None)
        stamp = _stamp(log_time_ns(self.t[0]))
        entities: list[SceneEntity] = []
        world = r.world if r.world is not None else getattr(sc, "world", None)
        boundary = getattr(map_data, "boundary", None)
        if world is not None:
            triangles, outlines = [], []
            for poly in world.polygons:
                ring = np.asarray(poly.exterior.coords, dtype=float)[:-1]
                if boundary is not None and _is_wall_strip(ring, np.asarray(boundary, dtype=float)):
                    continue  # the wall strips of a bounded map are drawn as the walls below
                triangles.append(_prism(poly, OBSTACLE_HEIGHT_M, OBSTACLE_RGBA))
                outlines.append(_loop(ring, OBSTACLE_HEIGHT_M + 0.002, (0.2, 0.2, 0.2, 1.0), 0.02))
            entities.append(SceneEntity(timestamp=stamp, frame_id=MAP_FRAME, id="map/obstacles",
                                        triangles=triangles, lines=outlines))
        if boundary is not None:
            ring = np.asarray(boundary, dtype=float)
            walls = [_loop(ring, z, WALL_RGBA, 0.05) for z in (0.0, WALL_HEIGHT_M)]
            walls.append(LinePrimitive(type=LinePrimitiveLineType.LineList, thickness=0.05, color=_colour(WALL_RGBA),
                                       points=[Point3(x=float(px), y=float(py), z=z) for px, py in ring
                                               for z in (0.0, WALL_HEIGHT_M)]))
            entities.append(SceneEntity(timestamp=stamp, frame_id=MAP_FRAME, id="map/walls", lines=walls))
        landmarks = r.info.get("landmarks")
        if landmarks is None and map_data is not None:
            landmarks = map_data.landmarks
        lm = np.asarray(landmarks if landmarks is not None else np.zeros((0, 2)), dtype=float).reshape(-1, 2)
        if len(lm):
            entities.append(SceneEntity(timestamp=stamp, frame_id=MAP_FRAME, id="map/landmarks", cubes=[
                CubePrimitive(pose=_pose(float(x), float(y), 0.005), size=Vector3(x=0.2, y=0.2, z=0.01),
                              color=_colour(LANDMARK_RGBA)) for x, y in lm]))
        places = dict(getattr(map_data, "places", {}) or {})
        if places:
            entities.append(SceneEntity(
                timestamp=stamp, frame_id=MAP_FRAME, id="map/places",
                spheres=[SpherePrimitive(pose=_pose(float(x), float(y), 0.05), size=Vector3(x=0.1, y=0.1, z=0.1),
                                         color=_colour(PLACE_RGBA)) for x, y in places.values()],
                texts=[TextPrimitive(pose=_pose(float(x), float(y), 0.3), billboard=True, font_size=14.0,
                                     scale_invariant=True, color=_colour(PLACE_RGBA), text=name)
                       for name, (x, y) in places.items()]))
        pl = np.asarray(r.path.polyline(), dtype=float)
        path_lines = [LinePrimitive(type=LinePrimitiveLineType.LineStrip, thickness=0.03, color=_colour(PATH_RGBA),
                                    points=[Point3(x=float(px), y=float(py), z=0.01) for px, py in pl])]
        waypoints = r.path.waypoints if r.path.waypoints is not None else r.info.get("waypoints")
        wp = np.asarray(waypoints if waypoints is not None else np.zeros((0, 2)), dtype=float).reshape(-1, 2)
        entities.append(SceneEntity(
            timestamp=stamp, frame_id=MAP_FRAME, id="map/path", lines=path_lines,
            spheres=[SpherePrimitive(pose=_pose(float(x), float(y), 0.02), size=Vector3(x=0.12, y=0.12, z=0.12),
                                     color=_colour(WAYPOINT_RGBA)) for x, y in wp]))
        return SceneUpdate(entities=entities)

    # ------------------------------------------------------------------ per step
    def transforms(self, k: int) -> FrameTransforms:
        """``map`` -> each walker's ``base_link`` at row ``k`` (REP-105)."""
        stamp = _stamp(log_time_ns(self.t[k]))
        return FrameTransforms(transforms=[
            FrameTransform(timestamp=stamp, parent_frame_id=MAP_FRAME, child_frame_id=base_frame(i, self.walkers),
                           translation=Vector3(x=float(self.x[k, i]), y=float(self.y[k, i]), z=0.0),
                           rotation=_yaw(float(self.theta[k, i])))
            for i in range(self.walkers)])

    def _rgba(self, k: int, i: int) -> tuple[float, float, float, float]:
        if not self.active[k, i]:
            return FINISHED_RGBA
        if self.braking[k, i]:
            return BRAKING_RGBA
        return ROBOT_RGBA if self.robot[k, i] else USER_RGBA

    def scene_update(self, k: int) -> SceneUpdate:
        """Row ``k``'s scene: every walker's footprint and heading (in its ``base_link``,
        frame-locked), the people, the event markers of this row and, every
        :attr:`trail_every` rows (and at the last), the trails."""
        stamp = _stamp(log_time_ns(self.t[k]))
        entities, deletions = [], []
        for i in range(self.walkers):
            colour = _colour(self._rgba(k, i))
            holder = "finished" if not self.active[k, i] else ("robot" if self.robot[k, i] else "user")
            entities.append(SceneEntity(
                timestamp=stamp, frame_id=base_frame(i, self.walkers), id=f"walker/{i}", frame_locked=True,
                cylinders=[CylinderPrimitive(pose=_pose(self.offset, 0.0, 0.5 * FOOTPRINT_HEIGHT_M),
                                             size=Vector3(x=2 * self.radius, y=2 * self.radius, z=FOOTPRINT_HEIGHT_M),
                                             bottom_scale=1.0, top_scale=1.0, color=colour)],
                arrows=[ArrowPrimitive(pose=_pose(0.0, 0.0, FOOTPRINT_HEIGHT_M + 0.01), shaft_length=0.45,
                                       shaft_diameter=0.05, head_length=0.15, head_diameter=0.12, color=colour)],
                texts=[TextPrimitive(pose=_pose(self.offset, 0.0, 0.6), billboard=True, font_size=12.0,
                                     scale_invariant=True, color=colour, text=f"walker {i}: {holder}")]))
        for e in self._events_at.get(k, ()):
            if e.kind in EVENT_RGBA:
                entities.append(SceneEntity(
                    timestamp=stamp, frame_id=MAP_FRAME, id=f"event/{e.walker}/{k}/{e.kind}",
                    spheres=[SpherePrimitive(pose=_pose(float(self.x[k, e.walker]), float(self.y[k, e.walker]), 0.1),
                                             size=Vector3(x=EVENT_MARKER_M, y=EVENT_MARKER_M, z=EVENT_MARKER_M),
                                             color=_colour(EVENT_RGBA[e.kind]))]))
        if self.people is not None:
            self._add_people(k, stamp, entities, deletions)
        if k % self.trail_every == 0 or k == self.rows - 1:
            entities.extend(self._trail(k, i, stamp) for i in range(self.walkers))
        return SceneUpdate(deletions=deletions, entities=entities)

    def _add_people(self, k: int, stamp: Timestamp, entities: list, deletions: list) -> None:
        px, py, radius, _ = self.people
        row = min(k, len(px) - 1)
        x, y = px[row], py[row]
        present = np.isfinite(x) & np.isfinite(y)
        if k == 0 or self._present.shape != present.shape:
            self._present = np.zeros_like(present)
        for g, j in zip(*np.nonzero(self._present & ~present), strict=True):
            deletions.append(SceneEntityDeletion(timestamp=stamp, type=SceneEntityDeletionType.MatchingId,
                                                 id=f"person/{g}/{j}"))
        for g, j in zip(*np.nonzero(present), strict=True):
            entities.append(SceneEntity(
                timestamp=stamp, frame_id=MAP_FRAME, id=f"person/{g}/{j}",
                cylinders=[CylinderPrimitive(pose=_pose(float(x[g, j]), float(y[g, j]), 0.5 * PERSON_HEIGHT_M),
                                             size=Vector3(x=2 * radius, y=2 * radius, z=PERSON_HEIGHT_M),
                                             bottom_scale=1.0, top_scale=1.0, color=_colour(PERSON_RGBA))]))
        self._present = present

    def _trail(self, k: int, i: int, stamp: Timestamp) -> SceneEntity:
        rows = np.flatnonzero(self.active[: k + 1, i])
        if len(rows) > TRAIL_MAX_POINTS:
            rows = rows[np.linspace(0, len(rows) - 1, TRAIL_MAX_POINTS).round().astype(int)]
        points = [Point3(x=float(self.x[r, i]), y=float(self.y[r, i]), z=0.02) for r in rows]
        colours = [_colour(ROBOT_RGBA if self.robot[r, i] else USER_RGBA) for r in rows]
        line = LinePrimitive(type=LinePrimitiveLineType.LineStrip, thickness=0.04, points=points, colors=colours,
                             color=_colour(USER_RGBA))
        return SceneEntity(timestamp=stamp, frame_id=MAP_FRAME, id=f"trail/{i}", lines=[line] if len(points) > 1 else [])

    def signals(self, k: int) -> dict[str, Any]:
        """Row ``k``'s signals (the JSON of ``/sharewalk/signals``)."""
        walkers = []
        for i in range(self.walkers):
            item: dict[str, Any] = {"walker": i, "active": bool(self.active[k, i])}
            for name, column in self._columns:
                item[name] = _finite(column[k, i])
            walkers.append(item)
        return {"t_s": float(self.t[k]), "walkers": walkers}

    def signals_json(self, k: int) -> bytes:
        return json.dumps(self.signals(k), allow_nan=False, separators=(",", ":")).encode()

    def event_logs(self, k: int) -> list[Log]:
        """The ``foxglove.Log`` messages of the events of row ``k``."""
        stamp = _stamp(log_time_ns(self.t[k]))
        return [Log(timestamp=stamp, level=LogLevel.Info, name=f"walker {e.walker}",
                    message=f"t = {self.t[k]:.3f} s, walker {e.walker}: {e.text}") for e in self._events_at.get(k, ())]


def _loop(ring: np.ndarray, z: float, rgba: tuple[float, float, float, float], thickness: float) -> LinePrimitive:
    return LinePrimitive(type=LinePrimitiveLineType.LineLoop, thickness=thickness, color=_colour(rgba),
                         points=[Point3(x=float(x), y=float(y), z=z) for x, y in ring])


def _prism(poly: Any, height: float, rgba: tuple[float, float, float, float]) -> TriangleListPrimitive:
    """An obstacle polygon extruded to ``height`` [m]: its top face (a constrained
    Delaunay triangulation, so concave obstacles stay concave) and its sides."""
    import shapely

    points: list[Point3] = []
    for tri in shapely.get_parts(shapely.constrained_delaunay_triangles(poly)):
        for x, y in np.asarray(tri.exterior.coords)[:3]:
            points.append(Point3(x=float(x), y=float(y), z=height))
    ring = np.asarray(poly.exterior.coords, dtype=float)
    for (x0, y0), (x1, y1) in zip(ring[:-1], ring[1:], strict=True):
        a, b = Point3(x=float(x0), y=float(y0), z=0.0), Point3(x=float(x1), y=float(y1), z=0.0)
        c, d = Point3(x=float(x1), y=float(y1), z=height), Point3(x=float(x0), y=float(y0), z=height)
        points.extend((a, b, c, a, c, d))
    return TriangleListPrimitive(pose=_pose(), points=points, color=_colour(rgba))


def _is_wall_strip(ring: np.ndarray, boundary: np.ndarray) -> bool:
    """Whether an obstacle ring is one of the strips a bounded map adds outside its
    boundary (:meth:`~sharewalk.planning.maps.MapData.obstacle_polygons`): all its
    vertices on or outside the boundary."""
    import shapely

    inner = shapely.Polygon(boundary).buffer(-1e-6)
    return not any(inner.contains(shapely.Point(float(x), float(y))) for x, y in ring)
