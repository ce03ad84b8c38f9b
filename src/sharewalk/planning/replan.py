"""Reactive local re-planning (the thesis's reference [20], §3.3).

When an obstacle unknown to the map (a standing person, a trolley) blocks the path
ahead of the walker, :func:`replan_around` replaces the stretch it blocks by a local
detour:

1. The footprint is swept along the old path from the walker's frame abscissa on; the
   *blocked stretch* is where it comes closer than ``min_clearance`` to the obstacle.
2. The detour leaves the old path ``detour_departure`` before the blocked stretch (but
   at least ``detour_min_lead`` ahead of the walker) at ``A`` and rejoins it
   ``detour_rejoin`` after it at ``B``, both poses taken exactly from the old path.
3. Between ``A`` and ``B`` it is planned like a path (:mod:`.planner`) in a window
   around them: the map's inflated free area minus the inflated obstacle, its
   medial-axis roadmap, waypoint selection, comfort-optimal headings with the
   headings at ``A`` and ``B`` imposed (G1 at both joints), and the exact clearance
   check against the map and the obstacle. If that fails, the detour is widened
   (departure and rejoin distances times 1.5, then 2).
4. The new path is the old path's pieces up to ``A`` (the same start point and
   heading, the same abscissae), the detour, and the old path's pieces from ``B``.

Because the new path coincides with the old one up to ``A``, ahead of the walker, a
controller's dynamic Frenet frame (2.10) whose abscissa ``s`` is still before ``A``
keeps the same frame pose on the new path: switching paths leaves ``(l_x, l_y,
theta~)`` unchanged. :func:`remap_abscissa` maps abscissae between the two paths.
"""

from __future__ import annotations

import math
import time

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry.base import BaseGeometry

from ..geometry.angles import wrap_angle
from ..geometry.path import Path, Piece
from ..geometry.polygons import PolygonError, validate_polygon
from ..models.walkers import WalkerGeometry
from .feasibility import Feasibility, check_path, footprint_clearance, piece_joints
from .fitting import ClearanceFn, HeadingFit, comfort_cost, max_abs_curvature
from .maps import MapData
from .params import PlannerParams
from .planner import Detour, Plan, Planner, PlanningError, field_clearance, fit_and_repair, planner_for, record_plan
from .roadmap import DistanceField, FreeSpace, NoRoute, TooLarge
from .waypoints import resample_route, route_headings

FloatArray = NDArray[np.float64]

#: Extra width [m] of the planning window around the departure, rejoin and obstacle.
WINDOW_PAD_M = 2.0
#: Factors by which the departure and rejoin distances grow when a detour fails.
WIDENING = (1.0, 1.5, 2.0)


def replan_around(plan_or_path: Plan | Path, obstacle_polygon: ArrayLike | BaseGeometry, *, walker_s: float,
                  map: MapData | None = None, params: PlannerParams | None = None,
                  geometry: WalkerGeometry | None = None) -> Plan:
    """A new path that avoids an unexpected obstacle with a local detour.

    Parameters
    ----------
    plan_or_path : Plan or Path
        The path the walker follows.
    obstacle_polygon : (N, 2) array or shapely Polygon
        The obstacle [m].
    walker_s : float
        The walker's abscissa on the path [m] (a controller's dynamic-frame ``s``).
    map : MapData, optional
        The map whose obstacles the detour must also avoid (its planner,
        :func:`~sharewalk.planning.planner.planner_for`, caches its free area and
        distance field; :meth:`Planner.replan_around` is the same with a planner).
    params : PlannerParams, optional
    geometry : WalkerGeometry, optional

    Returns
    -------
    Plan
        With :attr:`Plan.detour` set; or the old path unchanged (``detour`` is ``None``)
        when the obstacle does not come within ``min_clearance`` of the footprint ahead.

    Raises
    ------
    PlanningError
        Invalid obstacle or abscissa, an obstacle too close to the walker to go around,
        or no detour keeping the clearance and curvature bounds.
    """
    if map is not None:
        return planner_for(map, params, geometry).replan_around(plan_or_path, obstacle_polygon, walker_s=walker_s)
    return detour_around(plan_or_path, obstacle_polygon, walker_s, params or PlannerParams(),
                         geometry or WalkerGeometry(), None)


def detour_around(plan_or_path: Plan | Path, obstacle_polygon: ArrayLike | BaseGeometry, walker_s: float,
                  params: PlannerParams, geometry: WalkerGeometry, planner: Planner | None) -> Plan:
    """:func:`replan_around` with the ``planner`` of the map (``None``: no map)."""
    t0 = time.perf_counter()
    old = plan_or_path.path if isinstance(plan_or_path, Plan) else plan_or_path
    obstacle = _obstacle(obstacle_polygon)
    s_w = float(walker_s)
    if not (math.isfinite(s_w) and -1e-9 <= s_w <= old.length + 1e-9):
        raise PlanningError("walker_s", f"expected an abscissa in [0, {old.length:.3f}] m, got {walker_s!r}")
    s_w = min(max(s_w, 0.0), old.length)
    shapely.prepare(obstacle)
    blocked_all = obstacle if planner is None else shapely.union(planner.blocked, obstacle)
    shapely.prepare(blocked_all)

    s = old.s_samples[old.s_samples >= s_w]
    c_obs = footprint_clearance(obstacle, old, s, geometry)
    hit = np.flatnonzero(c_obs < params.min_clearance)
    if not len(hit):
        feas = check_path(old, blocked_all, geometry, required=-math.inf, max_curvature=math.inf, s_range=(s_w, old.length))
        joints, fit = _joint_fit(old, params)
        return record_plan(old, joints, fit, feas, params, t0)
    s_block0, s_block1 = float(s[hit[0]]), float(s[hit[-1]])
    if s_block0 <= s_w + params.detour_min_lead:
        raise PlanningError("obstacle", f"the obstacle is already within {params.min_clearance:g} m of the "
                            f"walker's footprint at s = {s_block0:.2f} m, {s_block0 - s_w:.2f} m ahead of the "
                            "walker: too close to go around (stop and re-plan from the walker's pose)")

    inflation = geometry.footprint_radius + params.safety_margin
    if planner is not None:
        base_free = planner.free_space_for(inflation).free
        map_field: DistanceField | None = planner.distance_field
    else:
        base_free = None
        map_field = None
    xmin, ymin, xmax, ymax = obstacle.bounds
    try:
        obs_field = DistanceField.build([obstacle], (xmin - WINDOW_PAD_M, ymin - WINDOW_PAD_M,
                                                   xmax + WINDOW_PAD_M, ymax + WINDOW_PAD_M), outside=1e9)
    except TooLarge as exc:
        raise PlanningError("obstacle", f"too large to plan around: {exc}") from None

    def distance(x: FloatArray, y: FloatArray) -> FloatArray:
        d = obs_field(x, y)
        return d if map_field is None else np.minimum(d, map_field(x, y))

    clearance = field_clearance(distance, geometry)
    obstacle_inflated = shapely.buffer(obstacle, inflation, join_style="mitre")
    last_error: PlanningError | None = None
    for factor in WIDENING:
        s_a = max(s_w + params.detour_min_lead, s_block0 - factor * params.detour_departure)
        s_b = min(old.length, s_block1 + factor * params.detour_rejoin)
        try:
            return _detour(old, s_w, s_a, s_b, obstacle, obstacle_inflated, blocked_all, base_free, clearance,
                           params, geometry, inflation, t0, planner)
        except PlanningError as exc:
            last_error = exc
        if s_a <= s_w + params.detour_min_lead and s_b >= old.length:
            break
    assert last_error is not None
    raise last_error


def remap_abscissa(old_path: Path, new_path: Path, s_old: ArrayLike) -> FloatArray:
    """Abscissae [m] on ``new_path`` of the frame points at ``s_old`` [m] on ``old_path``.

    Where the two paths coincide (the part before a detour, which keeps its abscissae,
    and the part after it, which is shifted) the new abscissa has the same point and
    heading, so a dynamic Frenet frame moved there keeps its coordinates ``(l_x, l_y,
    theta~)`` exactly; elsewhere (on the replaced stretch) it is the closest point of
    the new path.
    """
    s = np.asarray(s_old, dtype=float)
    p = old_path.evaluate(s)
    same = new_path.evaluate(s)
    identical = ((np.hypot(same.x - p.x, same.y - p.y) < 1e-6)
                 & (np.abs(wrap_angle(same.theta - p.theta)) < 1e-6) & (s <= new_path.length))
    proj = new_path.project(p.x, p.y)
    return np.where(identical, s, proj.s)


# ---------------------------------------------------------------------- helpers
def _detour(old: Path, s_w: float, s_a: float, s_b: float, obstacle: BaseGeometry,
            obstacle_inflated: BaseGeometry, blocked_all: BaseGeometry, base_free: BaseGeometry | None,
            clearance: ClearanceFn, params: PlannerParams, geometry: WalkerGeometry, inflation: float, t0: float,
            planner: Planner | None) -> Plan:
    """The path that leaves ``old`` at ``s_a`` and rejoins it at ``s_b`` [m] around the
    obstacle (steps 3 and 4 of the module docstring)."""
    prefix = _cut(old.pieces, 0.0, s_a)
    suffix = _cut(old.pieces, s_b, old.length)
    first = old.pieces[0]
    a = prefix[-1].end_pose() if prefix else (first.x0, first.y0, first.theta0)
    b = (suffix[0].x0, suffix[0].y0, suffix[0].theta0) if suffix else old.pieces[-1].end_pose()
    bx = [a[0], b[0], *obstacle.bounds[0::2]]
    by = [a[1], b[1], *obstacle.bounds[1::2]]
    window = shapely.box(min(bx) - WINDOW_PAD_M, min(by) - WINDOW_PAD_M, max(bx) + WINDOW_PAD_M,
                         max(by) + WINDOW_PAD_M)
    free = window if base_free is None else shapely.intersection(base_free, window)
    try:
        space = FreeSpace.build(shapely.difference(free, obstacle_inflated), inflation)
    except TooLarge as exc:
        raise PlanningError("obstacle", f"too large to plan around: {exc}") from None
    try:
        route = space.route((a[0], a[1]), (b[0], b[1]))
    except NoRoute:
        raise PlanningError("obstacle", f"no way around the obstacle between s = {s_a:.2f} m and "
                            f"s = {s_b:.2f} m of the path (the passage is narrower than "
                            f"{2 * inflation:.2f} m)") from None
    nodes, s_nodes = resample_route(route)
    headings = route_headings(nodes, s_nodes, a[2], b[2])
    # never demand more clearance than the old path has where the detour joins it
    required = min(params.min_clearance, _pose_clear(blocked_all, a, geometry) - 1e-3,
                   _pose_clear(blocked_all, b, geometry) - 1e-3)

    def assemble(pieces: list[Piece]) -> tuple[Path, int]:
        return Path([*prefix, *pieces, *suffix], spacing=params.sample_spacing), len(prefix)

    def check(path: Path) -> Feasibility:
        """The detour against the map and the obstacle; the rest, from the walker on,
        against the obstacle."""
        joints = piece_joints(path.pieces)
        lo = float(joints[len(prefix)])
        hi = float(joints[len(path.pieces) - len(suffix)])
        detour = check_path(path, blocked_all, geometry, required=required, max_curvature=params.max_curvature,
                            s_range=(lo, hi))
        rest = check_path(path, obstacle, geometry, required=params.min_clearance, max_curvature=math.inf,
                          s_range=(s_w, path.length))
        keep = (rest.s < lo) | (rest.s > hi)
        return Feasibility(s=np.r_[detour.s, rest.s[keep]], clearance=np.r_[detour.clearance, rest.clearance[keep]],
                           required=np.r_[detour.required, rest.required[keep]],
                           max_curvature=detour.max_curvature, curvature_ok=detour.curvature_ok)

    def label(x: float, y: float) -> str:
        if planner is None:
            return "the obstacle"
        name, d_map = planner.nearest_obstacle(x, y)
        return "the obstacle" if float(obstacle.distance(shapely.Point(x, y))) <= d_map else name

    idx, fit, path, _, inserted = fit_and_repair(nodes, headings, b[2], params, clearance, assemble, check,
                                                 label, "obstacle")
    n_detour = len(path.pieces) - len(prefix) - len(suffix)
    detour_len = sum(p.length for p in path.pieces[len(prefix):len(prefix) + n_detour])
    info = Detour(departure_s=s_a, rejoin_s_old=s_b, rejoin_s_new=s_a + detour_len)
    whole = check_path(path, blocked_all, geometry, required=-math.inf, max_curvature=math.inf,
                       s_range=(s_w, path.length))
    after = suffix[1:]
    waypoints = np.vstack([np.array([(p.x0, p.y0) for p in prefix]).reshape(-1, 2), nodes[idx],
                           np.array([(p.x0, p.y0) for p in after]).reshape(-1, 2),
                           np.array([suffix[-1].end_pose()[:2]]) if suffix else np.zeros((0, 2))])
    headings_all = np.r_[[p.theta0 for p in prefix], fit.headings, [p.theta0 for p in after],
                         [suffix[-1].end_pose()[2]] if suffix else []]
    joint_fit = HeadingFit(headings=headings_all, comfort_cost=comfort_cost(path.pieces, params.jerk_weight),
                           max_curvature=max_abs_curvature(path.pieces), feasible=True)
    return record_plan(path, waypoints, joint_fit, whole, params, t0, refinements=inserted, detour=info)


def _pose_clear(blocked: BaseGeometry, pose: tuple[float, float, float], geometry: WalkerGeometry) -> float:
    x, y, th = pose
    cx = x + geometry.footprint_offset * math.cos(th)
    cy = y + geometry.footprint_offset * math.sin(th)
    return float(blocked.distance(shapely.Point(cx, cy))) - geometry.footprint_radius


def _cut(pieces: tuple[Piece, ...], s0: float, s1: float) -> list[Piece]:
    """The part of a chain of pieces between abscissae ``s0`` and ``s1`` [m], exact
    (a sub-arc of a clothoid is a clothoid)."""
    out: list[Piece] = []
    start = 0.0
    for p in pieces:
        end = start + p.length
        lo = max(s0, start)
        hi = min(s1, end)
        if hi - lo > 1e-9:
            u0 = lo - start
            if u0 > 0.0:
                x, y = p.points(np.array([u0]))
                th = float(p.theta(np.array([u0]))[0])
                q = Piece(float(x[0]), float(y[0]), th, p.kappa0 + p.dkappa * u0, p.dkappa, hi - lo)
            else:
                q = Piece(p.x0, p.y0, p.theta0, p.kappa0, p.dkappa, hi - lo)
            out.append(q)
        start = end
    return out


def _joint_fit(path: Path, params: PlannerParams) -> tuple[FloatArray, HeadingFit]:
    """Joints [m] and headings [rad] of an existing path's pieces, as a plan records them."""
    pts = np.array([(p.x0, p.y0) for p in path.pieces] + [path.pieces[-1].end_pose()[:2]], dtype=float)
    th = np.r_[[p.theta0 for p in path.pieces], path.pieces[-1].end_pose()[2]]
    return pts, HeadingFit(headings=th, comfort_cost=comfort_cost(path.pieces, params.jerk_weight),
                           max_curvature=max_abs_curvature(path.pieces), feasible=True)


def _obstacle(polygon: ArrayLike | BaseGeometry) -> shapely.Polygon:
    """The obstacle, validated like the polygons of maps and worlds
    (:func:`sharewalk.geometry.validate_polygon`; a shapely polygon by its exterior,
    and it must be valid, holes included)."""
    given = polygon if isinstance(polygon, shapely.Polygon) else None
    if given is not None:
        polygon = np.asarray(given.exterior.coords) if not given.is_empty else []
    try:
        pts = validate_polygon(polygon)
    except PolygonError as exc:
        where = "" if exc.vertex is None else f"vertex {exc.vertex}: "
        raise PlanningError("obstacle", where + exc.message) from None
    if given is not None:
        if not given.is_valid:
            raise PlanningError("obstacle", f"the polygon is not valid ({shapely.is_valid_reason(given)})")
        return given
    return shapely.Polygon(pts)
