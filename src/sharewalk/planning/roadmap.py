"""Waypoints by graph search: the medial-axis roadmap of the inflated free space.

The footprint disc is reduced to a point by *inflating* the obstacles (and shrinking the
boundary) by its radius plus the safety margin, with mitred joins: the mitred polygon
contains the round (Minkowski) inflation, so every point of the inflated free area
``F`` is at least the inflation distance from the true obstacles.

The roadmap is the medial axis of ``F`` (the points equidistant from two parts of its
boundary), approximated by the edges of the Voronoi diagram of points sampled every
:data:`ROADMAP_SAMPLE_SPACING_M` along the boundary that lie inside ``F`` (the
generalized Voronoi graph of robot motion planning).

Why a medial-axis roadmap rather than a visibility graph: a visibility graph gives the
shortest paths, but they touch every corner they turn around, at exactly the inflated
distance, so the smooth spline through its waypoints either cuts into the inflated
corners or needs sharp curvature to hug them. We built that first: on the department
map (90 place-to-place queries) its paths came as close as 0.11 m to the walls (the
0.10 m bound) and, with a 1 1/m curvature bound, 18 queries found no feasible path.
The medial axis runs through the middle of corridors and doors, as far as possible
from walls and furniture: the safest route for a fragile user (thesis §4.3: the
planned path is what keeps the user safe), with room on both sides for the spline to
bend; on the same queries the planned paths keep at least 0.30 m, and 7 fail with a
1 1/m bound (none at the default 2 1/m). Its extra length is removed when the
waypoints are chosen (:mod:`.waypoints`): a clothoid piece may replace any stretch of
the route it can follow with the required clearance.

The graph (about a thousand nodes for a department floor, mostly chains along
corridors) is built once per map and inflation and cached; per query, the start and
goal are joined to the visible roadmap nodes nearest to them and A* (networkx, with
the Euclidean heuristic) finds the route. Distances to the true obstacles come from a
distance field (:class:`DistanceField`).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import networkx as nx
import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.ndimage import distance_transform_edt, map_coordinates
from scipy.spatial import cKDTree
from shapely.geometry.base import BaseGeometry

FloatArray = NDArray[np.float64]
#: A distance function: ``(x, y) -> distance to the nearest obstacle`` [m], vectorized.
DistanceFn = Callable[[FloatArray, FloatArray], FloatArray]

#: Tolerance [m] of the visibility test: edges may graze the free-area boundary.
VISIBILITY_EPS_M = 1e-6
#: Spacing [m] of the boundary samples whose Voronoi diagram approximates the medial
#: axis (its error is about half of it where the boundary bends).
ROADMAP_SAMPLE_SPACING_M = 0.2
#: Cell size [m] of the distance field (its values are within about half a cell).
FIELD_CELL_M = 0.05
#: Margin [m] by which the distance field's grid extends beyond the area it covers.
FIELD_PAD_M = 1.0
#: Nearest roadmap nodes tried when the start or goal is joined to the roadmap.
CONNECT_CANDIDATES = (24, 200)

# ------------------------------------------------------------------ size limits
# The planner's big allocations grow with the map: the distance field with its area,
# the roadmap with the outline of its free area. Both are estimated before anything is
# allocated and refused above these limits (TooLarge), which bound the planner to a
# building floor of a few hundred metres. The grid is never coarsened instead: the
# waypoint selection adds FIELD_MARGIN_M = 3 cm to min_clearance for the field's error
# of about half a 5 cm cell (:mod:`.waypoints`); with coarser cells that error would
# exceed the margin (the exact check would still keep the walker safe, but reject the
# chosen pieces and fail plans that exist), and walls thinner than a cell could fall
# between the cell centres and vanish from the field.

#: Peak memory [bytes] per cell of :meth:`DistanceField.build` (measured with
#: tracemalloc: scipy's exact distance transform holds an int32 feature transform and
#: float64 intermediates, 33 B per cell, plus the mask).
FIELD_BYTES_PER_CELL = 34
#: Largest distance field [cells]: about 425 MB (405 MiB) at the peak and 4 s to build;
#: at 5 cm, a planning area of 300 m x 100 m or 175 m x 175 m (its grid extends 1 m
#: beyond it). A whole plan on a 298 m x 98 m floor took 7 s and 430 MB (measured).
MAX_FIELD_CELLS = 12_500_000
#: Peak memory [bytes] per boundary sample of :meth:`FreeSpace.build` (measured
#: resident memory: GEOS's Voronoi diagram, about 7 kB per sample, and the graph).
ROADMAP_BYTES_PER_SAMPLE = 8_000
#: Largest number of boundary samples of a roadmap: 12 km of free-area outline (the
#: obstacles inflated by footprint radius and margin, and the walls) at 0.2 m, about
#: 500 MB and 10 s (measured); the bundled department floor needs 1 600.
MAX_ROADMAP_SAMPLES = 60_000


class NoRoute(Exception):
    """No collision-free route joins the two points in the inflated free space."""


class TooLarge(ValueError):
    """What the planner would allocate exceeds its limits (:data:`MAX_FIELD_CELLS`,
    :data:`MAX_ROADMAP_SAMPLES`); the message gives the estimate and the limit."""


def format_bytes(n: float) -> str:
    """``n`` bytes in binary units (``"425 MiB"``, ``"284 PiB"``)."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if n < 1024 or unit == "EiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    raise AssertionError  # pragma: no cover


def field_shape(bounds: tuple[float, float, float, float], cell: float = FIELD_CELL_M) -> tuple[int, int]:
    """``(ny, nx)`` of the grid :meth:`DistanceField.build` allocates over ``bounds``
    = ``(xmin, ymin, xmax, ymax)`` [m] (padded by :data:`FIELD_PAD_M`), computed
    without allocating.

    Raises
    ------
    TooLarge
        If the bounds are not finite.
    """
    xmin, ymin, xmax, ymax = (float(v) for v in bounds)
    if not all(math.isfinite(v) for v in (xmin, ymin, xmax, ymax, cell)) or cell <= 0:
        raise TooLarge(f"the distance field needs finite bounds and a positive cell, got {bounds} and {cell}")
    x0, y0 = xmin - FIELD_PAD_M, ymin - FIELD_PAD_M
    nx_ = int(math.ceil((xmax + FIELD_PAD_M - x0) / cell)) + 1
    ny_ = int(math.ceil((ymax + FIELD_PAD_M - y0) / cell)) + 1
    return ny_, nx_


def check_field_size(bounds: tuple[float, float, float, float], cell: float = FIELD_CELL_M) -> None:
    """Refuse a distance field over ``bounds`` [m] larger than :data:`MAX_FIELD_CELLS`.

    Raises
    ------
    TooLarge
        Saying the area, the cells and memory it would need, and the limit.
    """
    ny_, nx_ = field_shape(bounds, cell)
    cells = nx_ * ny_
    if cells > MAX_FIELD_CELLS:
        w, h = bounds[2] - bounds[0], bounds[3] - bounds[1]
        raise TooLarge(f"the planning area is {w:.4g} m x {h:.4g} m: its distance field ({cell * 100:g} cm cells) "
                       f"would have {nx_} x {ny_} = {cells:.3g} cells and need about "
                       f"{format_bytes(cells * FIELD_BYTES_PER_CELL)}, more than the planner's limit of "
                       f"{MAX_FIELD_CELLS:.3g} cells ({format_bytes(MAX_FIELD_CELLS * FIELD_BYTES_PER_CELL)}, e.g. "
                       "300 m x 100 m or 175 m x 175 m); expected one building floor: split the map")


def check_roadmap_size(free: BaseGeometry, spacing: float = ROADMAP_SAMPLE_SPACING_M) -> None:
    """Refuse a roadmap of ``free`` with more than :data:`MAX_ROADMAP_SAMPLES` boundary
    samples (at most its outline over ``spacing``, plus its vertices).

    Raises
    ------
    TooLarge
        Saying the outline, the samples and memory it would need, and the limit.
    """
    outline = float(shapely.length(free.boundary)) if not free.is_empty else 0.0
    samples = outline / spacing + int(shapely.get_num_coordinates(free))
    if not math.isfinite(samples) or samples > MAX_ROADMAP_SAMPLES:
        raise TooLarge(f"the walker's free area has an outline of {outline:.4g} m: its roadmap would need about "
                       f"{samples:.3g} boundary samples ({spacing:g} m apart) and "
                       f"{format_bytes(samples * ROADMAP_BYTES_PER_SAMPLE)}, more than the planner's limit of "
                       f"{MAX_ROADMAP_SAMPLES:.3g} samples "
                       f"({format_bytes(MAX_ROADMAP_SAMPLES * ROADMAP_BYTES_PER_SAMPLE)}, "
                       f"{MAX_ROADMAP_SAMPLES * spacing / 1000:g} km of outline of the obstacles inflated by the "
                       "footprint radius and margin, and of the walls); expected one building floor: split the map")


@dataclass(frozen=True, eq=False)
class DistanceField:
    """Distance [m] to the nearest obstacle on a grid, interpolated bilinearly.

    Built by rasterizing the blocked area (cell centres inside it are 0) and taking the
    exact Euclidean distance transform (scipy), minus half a cell so that values do not
    overestimate the distance to the true boundary by more than about half a cell.
    Points outside the grid are at distance ``outside`` [m]: 0 (blocked) for a map's
    field, large for the field of one extra obstacle.
    """

    x0: float
    y0: float
    cell: float
    values: FloatArray  # (ny, nx)
    outside: float = 0.0

    @classmethod
    def build(cls, obstacles: list[BaseGeometry], bounds: tuple[float, float, float, float],
              inside: BaseGeometry | None = None, cell: float = FIELD_CELL_M, outside: float = 0.0) -> DistanceField:
        """Field of the ``obstacles`` and, with ``inside`` (a boundary polygon), of
        everything outside it, over ``bounds`` = ``(xmin, ymin, xmax, ymax)`` [m] padded
        by :data:`FIELD_PAD_M`. Each obstacle is rasterized only over its bounding box.

        Raises
        ------
        TooLarge
            If the grid would exceed :data:`MAX_FIELD_CELLS` (checked before allocating).
        """
        check_field_size(bounds, cell)
        ny_, nx_ = field_shape(bounds, cell)
        x0, y0 = float(bounds[0]) - FIELD_PAD_M, float(bounds[1]) - FIELD_PAD_M
        xs = x0 + cell * np.arange(nx_)
        ys = y0 + cell * np.arange(ny_)
        if inside is not None:
            gx, gy = np.meshgrid(xs, ys)
            mask = ~shapely.contains_xy(inside, gx, gy)
        else:
            mask = np.zeros((ny_, nx_), dtype=bool)
        for part in obstacles:
            bx0, by0, bx1, by1 = part.bounds
            i0, i1 = np.searchsorted(xs, [bx0, bx1])
            j0, j1 = np.searchsorted(ys, [by0, by1])
            i1, j1 = min(i1 + 1, nx_), min(j1 + 1, ny_)
            if i1 <= i0 or j1 <= j0:
                continue
            gx, gy = np.meshgrid(xs[i0:i1], ys[j0:j1])
            mask[j0:j1, i0:i1] |= shapely.intersects_xy(part, gx, gy)
        if mask.any():
            dist = np.maximum(distance_transform_edt(~mask, sampling=cell) - 0.5 * cell, 0.0)
        else:
            dist = np.full(mask.shape, 1e9)
        return cls(x0=x0, y0=y0, cell=cell, values=dist, outside=outside)

    def __call__(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """Distances [m] at the points ``(x, y)`` [m] (any shape), bilinear."""
        x = np.asarray(x, dtype=float)
        coords = np.stack([(np.asarray(y, dtype=float) - self.y0) / self.cell, (x - self.x0) / self.cell])
        return map_coordinates(self.values, coords.reshape(2, -1), order=1, mode="constant",
                               cval=self.outside).reshape(x.shape)


@dataclass(eq=False)
class FreeSpace:
    """The inflated free area of the footprint centre and its medial-axis roadmap.

    Attributes
    ----------
    free : shapely geometry
        The inflated free area ``F``.
    inflation : float
        Inflation radius [m] (footprint radius plus safety margin).
    nodes : (n, 2) array
        Roadmap nodes [m].
    graph : networkx.Graph
        Roadmap edges between nodes ``0..n-1``, weighted by length [m].
    """

    free: BaseGeometry
    inflation: float
    nodes: FloatArray
    graph: nx.Graph
    _covering: BaseGeometry = field(repr=False)
    _tree: cKDTree | None = field(repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    @classmethod
    def build(cls, free: BaseGeometry, inflation: float,
              spacing: float = ROADMAP_SAMPLE_SPACING_M) -> FreeSpace:
        """Roadmap of the free area ``free`` (already inflated).

        Raises
        ------
        TooLarge
            If its boundary needs more than :data:`MAX_ROADMAP_SAMPLES` samples
            (estimated from its length before anything is sampled).
        """
        check_roadmap_size(free, spacing)
        covering = shapely.buffer(free, VISIBILITY_EPS_M, join_style="mitre")
        shapely.prepare(covering)
        graph = nx.Graph()
        nodes = np.zeros((0, 2))
        if not free.is_empty:
            samples = np.unique(shapely.get_coordinates(shapely.segmentize(free.boundary, spacing)), axis=0)
            if len(samples) >= 3:
                edges = shapely.get_parts(shapely.voronoi_polygons(shapely.multipoints(samples), only_edges=True))
                edges = edges[shapely.covers(covering, edges)]
                if len(edges):
                    ends = shapely.get_coordinates(edges).reshape(-1, 2, 2)
                    keys = np.round(ends.reshape(-1, 2), 7)
                    nodes, inverse = np.unique(keys, axis=0, return_inverse=True)
                    pairs = inverse.reshape(-1, 2)
                    lengths = np.hypot(*(nodes[pairs[:, 1]] - nodes[pairs[:, 0]]).T)
                    ok = pairs[:, 0] != pairs[:, 1]
                    graph.add_nodes_from(range(len(nodes)))
                    graph.add_weighted_edges_from(zip(pairs[ok, 0].tolist(), pairs[ok, 1].tolist(),
                                                      lengths[ok].tolist(), strict=True))
        tree = cKDTree(nodes) if len(nodes) else None
        return cls(free=free, inflation=inflation, nodes=nodes, graph=graph, _covering=covering, _tree=tree)

    # ------------------------------------------------------------------ queries
    def contains(self, x: float, y: float) -> bool:
        """Whether ``(x, y)`` [m] lies in the inflated free area (within tolerance)."""
        return bool(shapely.intersects_xy(self._covering, x, y))

    def escape_radius(self, x: float, y: float) -> float:
        """0 inside the free area, else the distance [m] to it (plus a tolerance): the
        radius of the disc around a terminal inside which its edges may cross the
        inflated band it stands in (a walker parked next to a table can leave)."""
        if self.contains(x, y):
            return 0.0
        d = float(shapely.distance(self.free, shapely.Point(x, y)))
        return d + 10 * VISIBILITY_EPS_M if math.isfinite(d) else math.inf

    def route(self, start: tuple[float, float], goal: tuple[float, float]) -> FloatArray:
        """Route [m] (M x 2, start and goal included) from ``start`` to ``goal`` along the
        roadmap: both are joined to the visible roadmap nodes nearest to them, and A*
        (Euclidean heuristic) finds the shortest path through the roadmap.

        Raises
        ------
        NoRoute
            If the two points are not connected.
        """
        p = np.asarray(start, dtype=float)
        g = np.asarray(goal, dtype=float)
        rs = self.escape_radius(*p)
        rg = self.escape_radius(*g)
        if not (math.isfinite(rs) and math.isfinite(rg)):
            raise NoRoute("the free area is empty")
        if self._tree is None:
            if self.visible(p, g, rs, rg):
                return np.vstack([p, g])
            raise NoRoute("the free area has no roadmap")
        links = {name: self._links(point, radius) for name, point, radius in (("start", p, rs), ("goal", g, rg))}
        coords = {"start": p, "goal": g}

        def heuristic(u: object, v: object) -> float:
            a = coords[u] if isinstance(u, str) else self.nodes[u]
            b = coords[v] if isinstance(v, str) else self.nodes[v]
            return float(math.hypot(a[0] - b[0], a[1] - b[1]))

        with self._lock:
            graph = self.graph
            try:
                for name, (idx, lengths) in links.items():
                    graph.add_node(name)
                    graph.add_weighted_edges_from((name, int(k), float(w)) for k, w in zip(idx, lengths, strict=True))
                try:
                    names = nx.astar_path(graph, "start", "goal", heuristic=heuristic, weight="weight")
                except nx.NetworkXNoPath:
                    raise NoRoute("start and goal are not connected") from None
            finally:
                graph.remove_nodes_from(["start", "goal"])
        return np.array([coords[n] if isinstance(n, str) else self.nodes[n] for n in names], dtype=float)

    def visible(self, a: FloatArray, b: FloatArray, ra: float = 0.0, rb: float = 0.0) -> bool:
        """Whether the segment ``a``-``b`` [m] lies in the free area, except its parts
        within ``ra`` of ``a`` and ``rb`` of ``b`` [m]."""
        return bool(self._visible(np.asarray(a, dtype=float), ra, np.asarray(b, dtype=float)[None, :], rb)[0])

    def _links(self, point: FloatArray, radius: float) -> tuple[NDArray[np.intp], FloatArray]:
        """Visible roadmap nodes near ``point`` and their distances [m]."""
        assert self._tree is not None
        for k in CONNECT_CANDIDATES:
            dist, idx = self._tree.query(point, k=min(k, len(self.nodes)))
            idx = np.atleast_1d(idx)
            dist = np.atleast_1d(dist)
            ok = self._visible(point, radius, self.nodes[idx], 0.0)
            if ok.any():
                return idx[ok], dist[ok]
        return np.zeros(0, dtype=np.intp), np.zeros(0)

    def _visible(self, a: FloatArray, ra: float, b: FloatArray, rb: float) -> NDArray[np.bool_]:
        """Whether the segments from ``a`` to each row of ``b`` lie in the free area,
        exempting their parts within ``ra`` of ``a`` and ``rb`` of ``b`` [m]."""
        d = b - a[None, :]
        length = np.hypot(d[:, 0], d[:, 1])
        out = length <= ra + rb
        rest = ~out
        if rest.any():
            u = d[rest] / length[rest, None]
            p0 = a[None, :] + ra * u
            p1 = b[rest] - rb * u
            lines = shapely.linestrings(np.stack([p0, p1], axis=1))
            out[rest] = shapely.covers(self._covering, lines)
        return out
