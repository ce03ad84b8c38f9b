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
#: Nearest roadmap nodes tried when the start or goal is joined to the roadmap.
CONNECT_CANDIDATES = (24, 200)


class NoRoute(Exception):
    """No collision-free route joins the two points in the inflated free space."""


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
        by one metre. Each obstacle is rasterized only over its bounding box."""
        xmin, ymin, xmax, ymax = bounds
        x0, y0 = xmin - 1.0, ymin - 1.0
        nx_ = int(math.ceil((xmax + 1.0 - x0) / cell)) + 1
        ny_ = int(math.ceil((ymax + 1.0 - y0) / cell)) + 1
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
        """Roadmap of the free area ``free`` (already inflated)."""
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
