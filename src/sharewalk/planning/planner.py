"""The path planner of thesis §3.3 (the ACANTO planner of its reference [19]).

:meth:`Planner.plan` (or :func:`plan_path`) takes the walker's pose and a goal on a map
(a named place or a point) and returns a :class:`Plan`, in the three steps of §3.3:

1. **Waypoints by graph search** (:mod:`.roadmap`, :mod:`.waypoints`): obstacles and
   walls inflated by the footprint radius plus the safety margin; the medial-axis
   roadmap of the free space (built once by the :class:`Planner`); A* from the
   walker's position to the goal; then the waypoints, chosen along that route as the
   cheapest chain of clothoid pieces that respect the curvature bound and keep the
   clearance (dynamic programming over route nodes every 0.5 m).
2. **Clothoid fitting with comfort** (:mod:`.fitting`): the G1 clothoid spline from the
   walker's position *with its heading* through the waypoints, the other headings
   minimizing the comfort cost ``int (c^2 + w c'^2) ds`` subject to ``|c| <= c_max``
   (SLSQP), with a penalty that keeps the clearance the chosen pieces had.
3. **Feasibility check** (:mod:`.feasibility`): the footprint swept along the sampled
   path must keep ``min_clearance`` from the true obstacles, checked exactly. If the
   optimized path fails, the path with the step-1 headings is checked; if that fails
   too, the route node nearest to the worst sample of each offending piece becomes a
   waypoint and step 2 is repeated, up to ``max_refinements`` waypoints; then the
   planner fails with a :class:`PlanningError`.

A walker that stands closer to an obstacle than ``min_clearance`` (parked next to a
table) may start: its first piece need only keep the clearance it starts with.
"""

from __future__ import annotations

import math
import threading
import time
import weakref
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry.base import BaseGeometry

from ..geometry.path import Path, Piece
from ..models.walkers import WalkerGeometry
from .feasibility import Feasibility, check_path, piece_joints, pose_clearance
from .fitting import ClearanceFn, HeadingFit, comfort_cost, fit_pieces, max_abs_curvature, optimize_headings
from .maps import UNBOUNDED_PAD_M, MapData, MapError
from .params import PlannerParams
from .roadmap import DistanceField, DistanceFn, FreeSpace, NoRoute, TooLarge
from .waypoints import NoChain, resample_route, route_headings, select_waypoints

FloatArray = NDArray[np.float64]

#: Spacing [m] of the ``polyline`` of :meth:`Plan.to_json` (at most 5 cm apart).
JSON_POLYLINE_SPACING_M = 0.05


#: A goal closer than this to the start is refused: there is no path to plan [m].
MIN_TRAVEL_M = 0.05


class PlanningError(ValueError):
    """No path can be planned; ``key`` names the input at fault (``start``,
    ``places.restrooms``, ``goal``, ``obstacle``...) and the message says why."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(f"{key}: {message}" if key else message)
        self.key = key
        self.message = message


@dataclass(frozen=True)
class Detour:
    """Where a re-planned path (:func:`~sharewalk.planning.replan_around`) departs from
    and rejoins the old one.

    Attributes
    ----------
    departure_s : float
        Abscissa [m] where the detour leaves the old path (the same on both paths).
    rejoin_s_old : float
        Abscissa [m] on the old path where the detour rejoins it.
    rejoin_s_new : float
        The same point's abscissa [m] on the new path.
    """

    departure_s: float
    rejoin_s_old: float
    rejoin_s_new: float


@dataclass(frozen=True, eq=False)
class Plan:
    """A planned path and its figures.

    Attributes
    ----------
    path : Path
        The G1 clothoid path to follow (rear-axle midpoint).
    waypoints : (K, 2) array
        The joints of the clothoid pieces [m]: start, waypoints, goal.
    headings : (K,) array
        Headings at ``waypoints`` [rad] (``headings[0]`` is the start heading).
    length_m : float
        Path length [m].
    max_curvature_per_m : float
        ``max |c(s)|`` [1/m].
    min_clearance_m : float or None
        Smallest clearance of the footprint from the obstacles along the path [m]
        (``None`` when there is nothing to clear).
    planning_time_s : float
        Wall time of the planning call [s].
    comfort_cost : float
        ``int (c^2 + w c'^2) ds`` [1/m] (:mod:`sharewalk.planning.fitting`).
    goal_name : str or None
        The place planned to, if a named one.
    refinements : int
        Waypoints inserted by the feasibility check.
    detour : Detour or None
        For re-planned paths, where they leave and rejoin the old path.
    """

    path: Path
    waypoints: FloatArray
    headings: FloatArray
    length_m: float
    max_curvature_per_m: float
    min_clearance_m: float | None
    planning_time_s: float
    comfort_cost: float
    goal_name: str | None = None
    refinements: int = 0
    detour: Detour | None = None

    @property
    def segments(self) -> tuple[Piece, ...]:
        """The clothoid pieces of :attr:`path`."""
        return self.path.pieces

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict: ``waypoints``, ``headings_rad``, ``segments`` (``x0``, ``y0``,
        ``theta0``, ``kappa0``, ``dkappa``, ``length``), ``polyline`` (``[[x, y], ...]``
        at most 5 cm apart), ``length_m``, ``max_curvature_per_m``, ``min_clearance_m``,
        ``planning_time_s``, ``comfort_cost``, ``goal`` and ``refinements`` (SI units)."""
        n = int(math.ceil(self.path.length / JSON_POLYLINE_SPACING_M)) + 1
        p = self.path.evaluate(np.linspace(0.0, self.path.length, n))
        out: dict[str, Any] = {
            "waypoints": self.waypoints.tolist(),
            "headings_rad": self.headings.tolist(),
            "segments": [{"x0": q.x0, "y0": q.y0, "theta0": q.theta0, "kappa0": q.kappa0,
                          "dkappa": q.dkappa, "length": q.length} for q in self.path.pieces],
            "polyline": np.column_stack([p.x, p.y]).tolist(),
            "length_m": self.length_m,
            "max_curvature_per_m": self.max_curvature_per_m,
            "min_clearance_m": self.min_clearance_m,
            "planning_time_s": self.planning_time_s,
            "comfort_cost": self.comfort_cost,
            "goal": self.goal_name,
            "refinements": self.refinements,
        }
        if self.detour is not None:
            out["detour"] = {"departure_s_m": self.detour.departure_s,
                             "rejoin_s_old_m": self.detour.rejoin_s_old,
                             "rejoin_s_new_m": self.detour.rejoin_s_new}
        return out


# --------------------------------------------------------------------- planning
class _Cache:
    """Values built once, on first use, under a lock (one build at a time; a build may
    use other values of the same cache)."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._values: dict[Hashable, Any] = {}

    def get(self, key: Hashable, build: Callable[[], Any]) -> Any:
        try:
            return self._values[key]
        except KeyError:
            pass
        with self._lock:
            if key not in self._values:
                self._values[key] = build()
            return self._values[key]


class Planner:
    """The path planner on one map, for one walker footprint and parameter set.

    It owns what planning derives from the map, each built on first use and kept
    (thread-safe: concurrent queries build each value once): the map's shapely
    geometry (:attr:`obstacle_shapes`, :attr:`boundary_shape`, :attr:`blocked`), the
    inflated free area and its roadmap (:attr:`free_space`, one per inflation radius)
    and the distance field (:attr:`distance_field`). :meth:`prepare` builds them at
    once, so that the first query is as fast as the others.

    Parameters
    ----------
    map : MapData
        The environment.
    params : PlannerParams, optional
        Safety, comfort and sampling parameters.
    geometry : WalkerGeometry, optional
        The walker's footprint (radius and offset).

    Notes
    -----
    The module-level functions (:func:`plan_path`, :func:`prepare`,
    :func:`~sharewalk.planning.replan_around`) use :func:`planner_for`, whose planners
    share one cache per map object. Planners made with :meth:`with_options` share the
    caches of the planner they come from.
    """

    def __init__(self, map: MapData, params: PlannerParams | None = None,
                 geometry: WalkerGeometry | None = None) -> None:
        self.map = map
        self.params = params or PlannerParams()
        self.geometry = geometry or WalkerGeometry()
        self._cache = _Cache()

    def __repr__(self) -> str:
        return f"Planner({self.map!r}, inflation={self.inflation:g} m)"

    def with_options(self, params: PlannerParams | None = None, geometry: WalkerGeometry | None = None) -> Planner:
        """A planner for the same map with other parameters or footprint (``None``: this
        one's), sharing this one's caches (returns this one if nothing changes)."""
        params = params or self.params
        geometry = geometry or self.geometry
        if params == self.params and geometry == self.geometry:
            return self
        other = Planner(self.map, params, geometry)
        other._cache = self._cache
        return other

    @property
    def inflation(self) -> float:
        """Inflation radius [m] of the roadmap: footprint radius plus safety margin."""
        return self.geometry.footprint_radius + self.params.safety_margin

    # ----------------------------------------------------------- cached geometry
    @property
    def obstacle_shapes(self) -> tuple[shapely.Polygon, ...]:
        """The map's obstacles as shapely polygons."""
        return self._cache.get("obstacle_shapes", lambda: tuple(shapely.Polygon(p) for p in self.map.obstacles))

    @property
    def boundary_shape(self) -> shapely.Polygon | None:
        """The boundary as a shapely polygon (``None`` without a boundary)."""
        boundary = self.map.boundary
        return None if boundary is None else self._cache.get("boundary_shape", lambda: shapely.Polygon(boundary))

    @property
    def blocked(self) -> BaseGeometry:
        """Everything the footprint must stay clear of: the union of the obstacles and,
        with a boundary, the outside of the boundary (prepared for fast queries)."""
        return self._cache.get("blocked", self._build_blocked)

    @property
    def free_space(self) -> FreeSpace:
        """The inflated free area and its roadmap for :attr:`inflation`
        (:meth:`free_space_for`)."""
        return self.free_space_for(self.inflation)

    def free_space_for(self, inflation: float) -> FreeSpace:
        """The map's free area inflated by ``inflation`` [m] and its roadmap.

        Raises
        ------
        MapError
            At ``obstacles`` if the roadmap would exceed the planner's size limits
            (:data:`~sharewalk.planning.roadmap.MAX_ROADMAP_SAMPLES`).
        """
        def build() -> FreeSpace:
            try:
                return self._build_free_space(inflation)
            except TooLarge as exc:
                raise MapError([("obstacles", str(exc))], self.map.source) from None

        return self._cache.get(("free_space", round(float(inflation), 9)), build)

    @property
    def distance_field(self) -> DistanceField:
        """Distance field [m] of the map's true obstacles and walls.

        Raises
        ------
        MapError
            At ``boundary`` if the field would exceed the planner's size limits
            (:data:`~sharewalk.planning.roadmap.MAX_FIELD_CELLS`; :func:`parse_map`
            already refuses such maps).
        """
        def build() -> DistanceField:
            try:
                return DistanceField.build(list(self.obstacle_shapes), self.map.planning_bounds(),
                                           inside=self.boundary_shape)
            except TooLarge as exc:
                raise MapError([("boundary" if self.map.boundary is not None else "", str(exc))],
                               self.map.source) from None

        return self._cache.get("distance_field", build)

    def prepare(self) -> Planner:
        """Build what :meth:`plan` needs (inflated free area, roadmap, distance field,
        blocked area) now; returns the planner."""
        _ = self.free_space, self.distance_field, self.blocked
        return self

    def _build_blocked(self) -> BaseGeometry:
        parts: list[BaseGeometry] = list(self.obstacle_shapes)
        boundary = self.boundary_shape
        if boundary is not None:
            xmin, ymin, xmax, ymax = boundary.bounds
            pad = 10.0 + max(xmax - xmin, ymax - ymin)
            outer = shapely.box(xmin - pad, ymin - pad, xmax + pad, ymax + pad)
            parts.append(outer.difference(boundary))
        geom = shapely.union_all(parts) if parts else shapely.GeometryCollection()
        shapely.prepare(geom)
        return geom

    def _build_free_space(self, inflation: float) -> FreeSpace:
        boundary = self.boundary_shape
        if boundary is not None:
            outer = shapely.buffer(boundary, -inflation, join_style="mitre")
        else:
            outer = shapely.box(*self.map.planning_bounds())
        if self.map.obstacles:
            inflated = shapely.buffer(np.array(self.obstacle_shapes, dtype=object), inflation, join_style="mitre")
            outer = shapely.difference(outer, shapely.union_all(inflated))
        return FreeSpace.build(outer, inflation)

    # ------------------------------------------------------------------ queries
    def obstacle_at(self, x: float, y: float) -> int | None:
        """Index of an obstacle containing or touching ``(x, y)`` [m], else ``None``."""
        hits = shapely.intersects_xy(list(self.obstacle_shapes), x, y) if self.map.obstacles else []
        idx = np.flatnonzero(hits)
        return int(idx[0]) if len(idx) else None

    def nearest_obstacle(self, x: float, y: float) -> tuple[str, float]:
        """Label (``obstacles[2] 'table_2'`` or ``boundary``) and distance [m] of the
        obstacle or wall nearest to ``(x, y)``."""
        best = ("boundary", math.inf)
        pt = shapely.Point(x, y)
        for k, poly in enumerate(self.obstacle_shapes):
            d = float(poly.distance(pt))
            if d < best[1]:
                best = (self.map.obstacle_label(k), d)
        boundary = self.boundary_shape
        if boundary is not None:
            d = float(boundary.exterior.distance(pt))
            if d < best[1]:
                best = ("boundary", d)
        return best

    def inside_boundary(self, x: float, y: float) -> bool:
        """Whether ``(x, y)`` [m] lies strictly inside the boundary (always without one)."""
        boundary = self.boundary_shape
        return True if boundary is None else bool(shapely.contains_xy(boundary, x, y))

    # ----------------------------------------------------------------- planning
    def plan(self, start: ArrayLike, goal: str | ArrayLike) -> Plan:
        """Plan a safe, comfortable path from the walker's pose to a goal.

        Parameters
        ----------
        start : (x, y, theta)
            The walker's pose: rear-axle midpoint [m] and heading [rad]. The path starts
            there with that heading.
        goal : str or (x, y)
            A place of the map by name, or a point [m].

        Returns
        -------
        Plan

        Raises
        ------
        PlanningError
            Unknown place, start or goal inside an obstacle or outside the map (for a
            map without a boundary: outside the area searched, see below), goal not
            reachable, or no path meeting the clearance and curvature bounds.
        MapError
            If the map is too large for the planner's size limits
            (:mod:`sharewalk.planning.roadmap`; it names the map's file).

        Notes
        -----
        The first query builds the roadmap and distance field (:meth:`prepare`). On a
        map without a boundary the search area is the extent of its obstacles and
        places padded by :data:`UNBOUNDED_PAD_M`; the start and the goal must lie
        inside it (a start far outside would make the route, and the planner's arrays
        along it, arbitrarily long).
        """
        t0 = time.perf_counter()
        params, geometry = self.params, self.geometry
        x0, y0, th0 = _pose(start)
        gx, gy, goal_key, goal_name = _goal(self.map, goal)
        self._check_point(x0, y0, "start")
        self._check_point(gx, gy, goal_key)
        if math.hypot(gx - x0, gy - y0) < MIN_TRAVEL_M:
            raise PlanningError(goal_key, f"the goal ({gx:g}, {gy:g}) is where the walker stands "
                                f"(closer than {MIN_TRAVEL_M * 100:g} cm): nothing to plan")
        blocked = self.blocked
        c0 = float(pose_clearance(blocked, x0, y0, th0, geometry))
        if c0 < 0:
            label, _ = self.nearest_obstacle(x0 + geometry.footprint_offset * math.cos(th0),
                                             y0 + geometry.footprint_offset * math.sin(th0))
            raise PlanningError("start", f"the walker's footprint at ({x0:g}, {y0:g}, "
                                f"{math.degrees(th0):.1f} deg) overlaps {label} (clearance {c0:.3f} m)")
        inflation = self.inflation
        space = self.free_space
        field = self.distance_field
        try:
            route = space.route((x0, y0), (gx, gy))
        except NoRoute:
            raise PlanningError(goal_key, f"unreachable: no collision-free route from ({x0:g}, {y0:g}) to "
                                f"({gx:g}, {gy:g}) for a footprint of radius {geometry.footprint_radius:g} m "
                                f"plus a margin of {params.safety_margin:g} m (passages narrower than "
                                f"{2 * inflation:.2f} m are closed)") from None
        nodes, s_nodes = resample_route(route)
        headings = route_headings(nodes, s_nodes, th0)
        clearance = field_clearance(field, geometry)

        def assemble(pieces: list[Piece]) -> tuple[Path, int]:
            return Path(pieces, spacing=params.sample_spacing), 0

        def check(path: Path) -> Feasibility:
            return check_path(path, blocked, geometry, required=params.min_clearance,
                              max_curvature=params.max_curvature, relaxed_until=float(path.pieces[0].length),
                              relaxed_required=c0)

        def label(x: float, y: float) -> str:
            return self.nearest_obstacle(x, y)[0]

        idx, fit, path, feas, inserted = fit_and_repair(nodes, headings, None, params, clearance, assemble, check,
                                                        label, goal_key)
        return record_plan(path, nodes[idx], fit, feas, params, t0, goal_name=goal_name, refinements=inserted)

    def replan_around(self, plan_or_path: Plan | Path, obstacle_polygon: ArrayLike | BaseGeometry, *,
                      walker_s: float) -> Plan:
        """A new path that avoids an unexpected obstacle with a local detour, keeping
        clear of this planner's map too (:func:`sharewalk.planning.replan_around`)."""
        from .replan import detour_around

        return detour_around(plan_or_path, obstacle_polygon, walker_s, self.params, self.geometry, self)

    def _check_point(self, x: float, y: float, key: str) -> None:
        m = self.map
        if not self.inside_boundary(x, y):
            raise PlanningError(key, f"({x:g}, {y:g}) is outside the boundary of map '{m.name}'")
        if m.boundary is None:
            xmin, ymin, xmax, ymax = m.planning_bounds()
            if not (xmin < x < xmax and ymin < y < ymax):
                raise PlanningError(key, f"({x:g}, {y:g}) is outside the area the planner searches on map "
                                    f"'{m.name}', which has no boundary: x in ({xmin:g}, {xmax:g}), y in "
                                    f"({ymin:g}, {ymax:g}) m, its obstacles and places padded by "
                                    f"{UNBOUNDED_PAD_M:g} m")
        k = self.obstacle_at(x, y)
        if k is not None:
            raise PlanningError(key, f"({x:g}, {y:g}) is inside {m.obstacle_label(k)}")


#: The caches of the module-level functions' planners, one per map object (weakly
#: keyed: they go with the map).
_SHARED: weakref.WeakKeyDictionary[MapData, _Cache] = weakref.WeakKeyDictionary()
_SHARED_LOCK = threading.Lock()


def planner_for(map: MapData, params: PlannerParams | None = None,
                geometry: WalkerGeometry | None = None) -> Planner:
    """A :class:`Planner` for ``map`` sharing the caches of every other planner this
    function made for the same map object (the module-level functions use it), kept as
    long as the map is."""
    with _SHARED_LOCK:
        cache = _SHARED.get(map)
        if cache is None:
            cache = _SHARED[map] = _Cache()
    planner = Planner(map, params, geometry)
    planner._cache = cache
    return planner


def planning_bounds(map: MapData) -> tuple[float, float, float, float]:
    """``(xmin, ymin, xmax, ymax)`` [m] of the area the planner searches
    (:meth:`MapData.planning_bounds`): the boundary's bounds, or for an unbounded map
    its obstacles and places padded by :data:`UNBOUNDED_PAD_M`."""
    return map.planning_bounds()


def free_space(map: MapData, inflation: float) -> FreeSpace:
    """The inflated free area of ``map`` and its roadmap for an inflation radius [m]
    (:meth:`Planner.free_space_for`, cached with :func:`planner_for`)."""
    return planner_for(map).free_space_for(inflation)


def distance_field(map: MapData) -> DistanceField:
    """Distance field [m] of the true obstacles and walls of ``map``
    (:attr:`Planner.distance_field`, cached with :func:`planner_for`)."""
    return planner_for(map).distance_field


def prepare(map: MapData, params: PlannerParams | None = None, geometry: WalkerGeometry | None = None) -> Planner:
    """Build and cache what :func:`plan_path` needs on ``map`` (inflated free area,
    roadmap, distance field), so that the first query is as fast as the others
    (:meth:`Planner.prepare`); returns the planner."""
    return planner_for(map, params, geometry).prepare()


def plan_path(map: MapData, start: ArrayLike, goal: str | ArrayLike, params: PlannerParams | None = None,
              geometry: WalkerGeometry | None = None) -> Plan:
    """Plan a safe, comfortable path from the walker's pose to a goal: :meth:`Planner.plan`
    with the planner of :func:`planner_for` (its caches kept on the map object).

    Parameters
    ----------
    map : MapData
        The environment.
    start : (x, y, theta)
        The walker's pose: rear-axle midpoint [m] and heading [rad].
    goal : str or (x, y)
        A place of ``map`` by name, or a point [m].
    params : PlannerParams, optional
        Safety, comfort and sampling parameters.
    geometry : WalkerGeometry, optional
        The walker's footprint (radius and offset).

    Returns
    -------
    Plan

    Raises
    ------
    PlanningError, MapError
        As :meth:`Planner.plan`.
    """
    return planner_for(map, params, geometry).plan(start, goal)


def field_clearance(field: DistanceFn, geometry: WalkerGeometry) -> ClearanceFn:
    """Footprint clearance [m] of poses ``(x, y, theta)`` from a distance function."""
    off = geometry.footprint_offset
    radius = geometry.footprint_radius

    def clearance(x: FloatArray, y: FloatArray, theta: FloatArray) -> FloatArray:
        return field(x + off * np.cos(theta), y + off * np.sin(theta)) - radius

    return clearance


def fit_and_repair(nodes: FloatArray, headings: FloatArray, end_heading: float | None, params: PlannerParams,
                   clearance: ClearanceFn, assemble: Callable[[list[Piece]], tuple[Path, int]],
                   check: Callable[[Path], Feasibility], label: Callable[[float, float], str],
                   key: str) -> tuple[NDArray[np.intp], HeadingFit, Path, Feasibility, int]:
    """Steps 2 and 3 on the route ``nodes`` with their route ``headings`` [rad] (the
    first is the start heading, and with ``end_heading`` the last is imposed).

    The waypoints are selected (:func:`~sharewalk.planning.waypoints.select_waypoints`),
    their headings optimized for comfort, and the path checked exactly; if it fails,
    the path with the selection's own headings is checked; if that fails too, the node
    nearest to the worst sample of each offending piece is inserted as a waypoint and
    the headings optimized again, up to ``max_refinements`` rounds.

    ``assemble(pieces)`` returns the full path and the index of its first fitted piece
    (re-planning embeds the fitted pieces between kept parts of the old path);
    ``check(path)`` returns its :class:`Feasibility`; ``label(x, y)`` names the obstacle
    nearest a point; ``key`` prefixes errors. Returns the waypoint indices into
    ``nodes``, the heading fit, the path, its feasibility and the number of inserted
    waypoints.
    """
    try:
        sel = select_waypoints(nodes, headings, clearance, params)
    except NoChain as exc:
        raise PlanningError(key, f"no smooth path: the route cannot go on from near ({exc.point[0]:.2f}, "
                            f"{exc.point[1]:.2f}): {exc.reason} (max_curvature {params.max_curvature:g} 1/m, "
                            f"min_clearance {params.min_clearance:g} m; a start heading far from the "
                            "direction of travel also makes this)") from None
    idx = sel.indices
    required = sel.required
    inserted = 0
    while True:
        pts = nodes[idx]
        start_heading = float(headings[0])
        fit = optimize_headings(pts, start_heading, end_heading=end_heading, max_curvature=params.max_curvature,
                                jerk_weight=params.jerk_weight, initial=headings[idx], clearance=clearance,
                                required=required)
        tried = []
        for th in ([fit.headings] if fit.feasible else []) + [headings[idx]]:
            pieces = fit_pieces(pts, th)
            path, offset = assemble(pieces)
            feas = check(path)
            if feas.ok:
                if th is not fit.headings:
                    fit = HeadingFit(headings=np.asarray(th), comfort_cost=comfort_cost(pieces, params.jerk_weight),
                                     max_curvature=max_abs_curvature(pieces), feasible=True)
                return idx, fit, path, feas, inserted
            tried.append((pieces, path, offset, feas))
        pieces, path, offset, feas = tried[-1]
        new: list[int] = []
        new_required: list[float] = []
        for k_path, s_bad in feas.worst_per_piece(piece_joints(path.pieces)).items():
            k = k_path - offset
            if not 0 <= k < len(pieces) or idx[k + 1] - idx[k] < 2:
                continue
            p = path.evaluate(s_bad)
            between = nodes[idx[k] + 1:idx[k + 1]]
            new.append(int(idx[k]) + 1 + int(np.argmin(np.hypot(between[:, 0] - p.x, between[:, 1] - p.y))))
            new_required.append(float(required[k]))
        if not new or inserted >= params.max_refinements:
            if not feas.curvature_ok:
                raise PlanningError(key, f"no path within the curvature bound: the path needs |c| = "
                                    f"{feas.max_curvature:.2f} 1/m > max_curvature {params.max_curvature:g} 1/m")
            i = int(np.argmin(feas.clearance - feas.required))
            p = path.evaluate(feas.s[i])
            raise PlanningError(key, f"no feasible path: near ({float(p.x):.2f}, {float(p.y):.2f}) the walker's "
                                f"footprint comes within {feas.clearance[i]:.3f} m of "
                                f"{label(float(p.x), float(p.y))} (required {feas.required[i]:.3f} m) after "
                                f"{inserted} inserted waypoints")
        order = np.argsort(np.r_[idx, new], kind="stable")
        merged = np.r_[idx, new][order]
        # each new waypoint splits a piece: both halves keep that piece's requirement
        piece_of_new = np.searchsorted(idx, new) - 1
        req_list = list(required)
        for k, r in sorted(zip(piece_of_new, new_required, strict=True), reverse=True):
            req_list.insert(int(k) + 1, r)
        idx = merged.astype(np.intp)
        required = np.asarray(req_list, dtype=float)
        inserted += len(new)


def record_plan(path: Path, points: FloatArray, fit: HeadingFit, feas: Feasibility, params: PlannerParams,
                t0: float, *, goal_name: str | None = None, refinements: int = 0,
                detour: Detour | None = None) -> Plan:
    """The :class:`Plan` of a checked path (``t0``: ``time.perf_counter()`` at the start
    of planning)."""
    c = feas.min_clearance
    return Plan(path=path, waypoints=np.asarray(points, dtype=float), headings=np.asarray(fit.headings, dtype=float),
                length_m=float(path.length), max_curvature_per_m=float(max_abs_curvature(path.pieces)),
                min_clearance_m=None if not math.isfinite(c) else float(c),
                planning_time_s=time.perf_counter() - t0,
                comfort_cost=comfort_cost(path.pieces, params.jerk_weight), goal_name=goal_name,
                refinements=refinements, detour=detour)


# ----------------------------------------------------------------- input checks
def _pose(start: ArrayLike) -> tuple[float, float, float]:
    try:
        arr = np.asarray(start, dtype=float)
    except (TypeError, ValueError):
        raise PlanningError("start", f"expected (x [m], y [m], theta [rad]), got {start!r}") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise PlanningError("start", f"expected three finite numbers (x [m], y [m], theta [rad]), got {start!r}")
    return float(arr[0]), float(arr[1]), float(arr[2])


def _goal(map: MapData, goal: str | ArrayLike) -> tuple[float, float, str, str | None]:
    if isinstance(goal, str):
        if goal not in map.places:
            raise PlanningError(f"places.{goal}", f"unknown place {goal!r} in map '{map.name}'; expected one "
                                f"of {sorted(map.places)}")
        x, y = map.places[goal]
        return x, y, f"places.{goal}", goal
    try:
        arr = np.asarray(goal, dtype=float)
    except (TypeError, ValueError):
        raise PlanningError("goal", f"expected a place name or (x [m], y [m]), got {goal!r}") from None
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise PlanningError("goal", f"expected a place name or two finite numbers (x [m], y [m]), got {goal!r}")
    return float(arr[0]), float(arr[1]), "goal", None
