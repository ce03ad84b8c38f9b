"""Static obstacles of the social force model: repulsion and vortex field (thesis §9.4, §9.5.2).

For a walker at ``p`` (its footprint centre) and each obstacle polygon ``i``, let ``c_i``
be the closest point of the polygon's boundary to ``p`` and ``d_i = |p - c_i|``. The
repulsive potential ``U = U0 exp(-d / R)`` gives the force

    F_obs,i = (U0 / R) exp(-d_i / R) (p - c_i) / d_i,

and the vortex field is ``F_obs,i`` turned by +90 deg (counter-clockwise, ``(-Fy, Fx)``)
or -90 deg (clockwise, ``(Fy, -Fx)``), whichever has ``F_vortex,i . (w - p) > 0`` for the
walker's current waypoint ``w``. The rules, the same in the numpy reference and the
compiled kernel (``group.obstacle_forces``):

* **cutoff**: only obstacles with ``d_i <= range_m`` contribute a force (``d_i == range_m``
  does); ``range_m`` is a parameter of :class:`ObstacleField`;
* **on the boundary** (``d_i == 0``): no force from that obstacle (no direction), but it
  counts for the distance;
* **inside** a polygon (even-odd ray casting over its edges): the force points out of the
  obstacle, direction ``(c_i - p) / d_i``, with the same magnitude, and the signed
  distance of that obstacle is ``-d_i``. The cutoff applies to ``d_i`` there too (deeper
  than ``range_m`` inside: no force, as the potential is cut off);
* **vortex sign**: clockwise when the counter-clockwise vortex has ``F . (w - p) < 0``,
  counter-clockwise otherwise: on a tie (dot product exactly 0) and when the waypoint is
  not finite (a NaN dot product); ``vortex=False``: zero vortex forces;
* **non-finite** ``px`` or ``py``: that walker's forces are 0 and its distance NaN (the
  caller releases the walker);
* **distance** ``dmin``: the minimum over **all** obstacles of the signed distances
  (not cut off by ``range_m``), ``+inf`` without obstacles.

Forces and vortex forces are summed over the obstacles. :class:`ObstacleField` prepares the
geometry once (edges in CSR form per obstacle, and a uniform grid listing for each cell
the obstacles within ``range_m`` of it), so a step scans only the few obstacles near each
walker; the distance of a walker with no obstacle within ``range_m`` (whose nearest
obstacle may be farther than the listed ones) is computed over all obstacles instead.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from ..geometry.polygons import PolygonError, validate_polygon
from ..kernels import as_batch, jitable, kernel, prange

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Slack [m] added to ``range_m`` when the grid lists the obstacles near a cell, so that a
#: point which rounding puts in a cell a hair away from it still finds every obstacle
#: within ``range_m``.
GRID_EPS_M = 1e-9
#: Most cells of the grid (a ``cell_m`` far too small for the obstacles' extent).
MAX_CELLS = 4_000_000


# ---------------------------------------------------------------------------------------
# numpy reference: every obstacle, vectorized over walkers x obstacles x edges


def obstacle_forces_reference(edges: FloatArray, obj_start: IntArray, x0: float, y0: float, cell_m: float,
                              nx: int, ny: int, cell_start: IntArray, cell_obj: IntArray, px: FloatArray,
                              py: FloatArray, wx: FloatArray, wy: FloatArray, u0: float, r: float,
                              range_m: float, vortex: bool) -> FloatArray:
    """Rows ``fobs_x, fobs_y, fvor_x, fvor_y, dmin`` (module docstring) over every obstacle
    (the grid arguments are not used: the grid lists every obstacle within ``range_m``)."""
    n = len(px)
    k_obst = len(obj_start) - 1
    out = np.zeros((5, n))
    ok = np.isfinite(px) & np.isfinite(py)
    if k_obst == 0 or n == 0:
        out[4] = np.where(ok, np.inf, np.nan)
        return out
    with np.errstate(all="ignore"):
        counts = np.diff(obj_start)
        m = int(counts.max())
        col = np.arange(m)
        valid = col[None, :] < counts[:, None]  # (K, M)
        idx = np.where(valid, obj_start[:-1, None] + col[None, :], 0)
        ax, ay, bx, by = (edges[idx, c][None] for c in range(4))  # (1, K, M)
        x = np.where(ok, px, 0.0)[:, None, None]
        y = np.where(ok, py, 0.0)[:, None, None]
        dx = bx - ax
        dy = by - ay
        l2 = dx * dx + dy * dy
        t = np.where(l2 > 0.0, ((x - ax) * dx + (y - ay) * dy) / l2, 0.0)
        t = np.where(t > 1.0, 1.0, np.where(t > 0.0, t, 0.0))
        cx = ax + t * dx
        cy = ay + t * dy
        d2 = np.where(valid, (x - cx) * (x - cx) + (y - cy) * (y - cy), np.inf)  # (B, K, M)
        best = np.argmin(d2, axis=2)[..., None]
        d2 = np.take_along_axis(d2, best, axis=2)[..., 0]  # (B, K)
        cx = np.take_along_axis(np.broadcast_to(cx, d2.shape + (m,)), best, axis=2)[..., 0]
        cy = np.take_along_axis(np.broadcast_to(cy, d2.shape + (m,)), best, axis=2)[..., 0]
        cross = ((ay > y) != (by > y)) & (x < dx * (y - ay) / dy + ax) & valid
        inside = (np.count_nonzero(cross, axis=2) % 2) == 1
        d = np.sqrt(d2)
        signed = np.where(inside, -d, d)
        out[4] = np.where(ok, signed.min(axis=1), np.nan)
        act = ok[:, None] & (d <= range_m) & (d > 0.0)
        mag = (u0 / r) * np.exp(-d / r) / d
        x2, y2 = x[..., 0], y[..., 0]
        ux = (x2 - cx) * mag
        uy = (y2 - cy) * mag
        ux = np.where(act, np.where(inside, -ux, ux), 0.0)
        uy = np.where(act, np.where(inside, -uy, uy), 0.0)
        out[0] = ux.sum(axis=1)
        out[1] = uy.sum(axis=1)
        if vortex:
            ex = (wx - px)[:, None]
            ey = (wy - py)[:, None]
            dot = -uy * ex + ux * ey
            ccw = ~(dot < 0.0)
            out[2] = np.where(act, np.where(ccw, -uy, uy), 0.0).sum(axis=1)
            out[3] = np.where(act, np.where(ccw, ux, -ux), 0.0).sum(axis=1)
    return out


# ---------------------------------------------------------------------------------------
# compiled kernel: candidate obstacles from the grid


@jitable
def closest_on_polygon(edges: FloatArray, start: int, stop: int, x: float, y: float) -> tuple[float, float, float, bool]:
    """``(d^2, cx, cy, inside)``: squared distance from ``(x, y)`` to the boundary of the
    polygon of edges ``start:stop``, its closest boundary point (the first edge's on a tie)
    and whether the point is inside (even-odd ray casting)."""
    best = math.inf
    bcx = 0.0
    bcy = 0.0
    inside = False
    for e in range(start, stop):
        ax = edges[e, 0]
        ay = edges[e, 1]
        bx = edges[e, 2]
        by = edges[e, 3]
        dx = bx - ax
        dy = by - ay
        l2 = dx * dx + dy * dy
        t = ((x - ax) * dx + (y - ay) * dy) / l2 if l2 > 0.0 else 0.0
        if t > 1.0:
            t = 1.0
        elif not t > 0.0:
            t = 0.0
        cx = ax + t * dx
        cy = ay + t * dy
        d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy)
        if d2 < best:
            best = d2
            bcx = cx
            bcy = cy
        if (ay > y) != (by > y) and x < dx * (y - ay) / dy + ax:
            inside = not inside
    return best, bcx, bcy, inside


def _example() -> tuple[Any, ...]:
    """Two obstacles; walkers inside, on the boundary, exactly at the cutoff, beyond it,
    in the grid with no obstacle in range, outside the grid, with both vortex senses, a
    tie, a NaN waypoint and NaN / infinite positions."""
    field = ObstacleField([[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
                           [[3.0, 0.0], [4.0, 0.5], [3.0, 1.5]]], range_m=1.5, cell_m=0.5)
    px = np.array([0.5, 0.2, 1.0, 2.5, 1.6, -0.6, 3.5, 3.2, -1.3, -1.2, 9.0, np.nan, 0.5, 1.7])
    py = np.array([0.5, 0.6, 0.4, 0.4, 1.8, 0.5, 1.0, 0.6, -1.3, 2.3, 9.0, 0.0, np.inf, 0.5])
    wx = np.array([1.0, 5.0, 2.0, 2.5, 3.0, -3.0, 3.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, np.nan])
    wy = np.array([2.0, 5.0, 0.4, 3.0, 0.0, 0.5, 3.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    return (*field._arrays, px, py, wx, wy, 2.0, 0.7, 1.5, True)


@jitable
def obstacle_force_at(edges: FloatArray, obj_start: IntArray, x0: float, y0: float, cell_m: float, nx: int, ny: int,
                      cell_start: IntArray, cell_obj: IntArray, x: float, y: float, wx: float, wy: float, u0: float,
                      r: float, range_m: float, vortex: bool) -> tuple[float, float, float, float, float]:
    """``(fobs_x, fobs_y, fvor_x, fvor_y, dmin)`` at one point heading for the waypoint
    ``(wx, wy)`` (the module's rules): the obstacles of the point's grid cell, then, if
    none is within ``range_m``, every obstacle for the distance."""
    fx = 0.0
    fy = 0.0
    vx = 0.0
    vy = 0.0
    if not (math.isfinite(x) and math.isfinite(y)):
        return fx, fy, vx, vy, math.nan
    dmin = math.inf
    scale = u0 / r
    ex = wx - x
    ey = wy - y
    gx = (x - x0) / cell_m
    gy = (y - y0) / cell_m
    if gx >= 0.0 and gx < nx and gy >= 0.0 and gy < ny:
        c = int(gy) * nx + int(gx)
        for q in range(cell_start[c], cell_start[c + 1]):
            i = cell_obj[q]
            d2, cx, cy, inside = closest_on_polygon(edges, obj_start[i], obj_start[i + 1], x, y)
            d = math.sqrt(d2)
            s = -d if inside else d
            if s < dmin:
                dmin = s
            if d <= range_m and d > 0.0:
                mag = scale * math.exp(-d / r) / d
                ux = (x - cx) * mag
                uy = (y - cy) * mag
                if inside:
                    ux = -ux
                    uy = -uy
                fx += ux
                fy += uy
                if vortex:
                    if -uy * ex + ux * ey < 0.0:
                        vx += uy
                        vy += -ux
                    else:
                        vx += -uy
                        vy += ux
    if not dmin <= range_m:
        # no listed obstacle within range: the nearest may be any one
        dmin = math.inf
        for i in range(len(obj_start) - 1):
            d2, cx, cy, inside = closest_on_polygon(edges, obj_start[i], obj_start[i + 1], x, y)
            d = math.sqrt(d2)
            s = -d if inside else d
            if s < dmin:
                dmin = s
    return fx, fy, vx, vy, dmin


@kernel("group.obstacle_forces", obstacle_forces_reference, example=_example, parallel=True, batch_arg=9)
def obstacle_forces(edges: FloatArray, obj_start: IntArray, x0: float, y0: float, cell_m: float, nx: int, ny: int,
                    cell_start: IntArray, cell_obj: IntArray, px: FloatArray, py: FloatArray, wx: FloatArray,
                    wy: FloatArray, u0: float, r: float, range_m: float, vortex: bool) -> FloatArray:
    n = len(px)
    out = np.empty((5, n))
    for j in prange(n):
        fx, fy, vx, vy, dmin = obstacle_force_at(edges, obj_start, x0, y0, cell_m, nx, ny, cell_start, cell_obj,
                                                 px[j], py[j], wx[j], wy[j], u0, r, range_m, vortex)
        out[0, j] = fx
        out[1, j] = fy
        out[2, j] = vx
        out[3, j] = vy
        out[4, j] = dmin
    return out


# ---------------------------------------------------------------------------------------


def _positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return v


class ObstacleField:
    """Static obstacles prepared for the social force: edges and a grid of nearby obstacles.

    Parameters
    ----------
    polygons
        Obstacle polygons, each a sequence of ``[x, y]`` vertices [m] (at least one
        polygon; each validated by :func:`sharewalk.geometry.validate_polygon`: at least
        3 distinct finite vertices, not self-intersecting, a non-zero area).
    range_m
        Cutoff [m]: obstacles farther than this from a walker exert no force.
    cell_m
        Side [m] of the grid's square cells.

    Stored arrays (contiguous): ``edges`` ``(E, 4)`` ``[ax, ay, bx, by]``, ``obj_start``
    ``(K + 1,)`` (obstacle ``i`` has edges ``obj_start[i]:obj_start[i + 1]``), and a grid
    of ``nx x ny`` cells from ``(x0, y0)`` over the obstacles' bounding box padded by
    ``range_m``; cell ``iy * nx + ix`` lists in ``cell_obj[cell_start[c]:cell_start[c + 1]]``
    (ascending) the obstacles within ``range_m`` (+ :data:`GRID_EPS_M`) of its square.
    """

    def __init__(self, polygons: Sequence[ArrayLike], range_m: float = 2.5, cell_m: float = 1.0) -> None:
        self._range_m = _positive("range_m", range_m)
        self._cell_m = _positive("cell_m", cell_m)
        if isinstance(polygons, np.ndarray) and polygons.ndim == 2:
            raise ValueError("expected a sequence of polygons, got one (N, 2) array: wrap it in a list")
        rings = []
        for k, ring in enumerate(list(polygons)):
            try:
                pts = validate_polygon(ring.tolist() if isinstance(ring, np.ndarray) and ring.ndim == 2 else ring)
            except PolygonError as exc:
                where = f"polygon {k}" if exc.vertex is None else f"polygon {k}, vertex {exc.vertex}"
                raise ValueError(f"{where}: {exc.message}") from None
            rings.append(pts)
        if not rings:
            raise ValueError("an obstacle field needs at least one polygon")
        self._polygons = rings
        edges = [np.hstack([pts, np.roll(pts, -1, axis=0)]) for pts in rings]
        self.edges: FloatArray = np.ascontiguousarray(np.vstack(edges), dtype=np.float64)
        self.obj_start: IntArray = np.ascontiguousarray(
            np.concatenate([[0], np.cumsum([len(e) for e in edges])]), dtype=np.int64)
        allp = np.vstack(rings)
        lo = allp.min(axis=0) - self._range_m
        hi = allp.max(axis=0) + self._range_m
        # floor + 1: the cells cover the closed padded box (its far edge included)
        nx = math.floor((hi[0] - lo[0]) / self._cell_m) + 1
        ny = math.floor((hi[1] - lo[1]) / self._cell_m) + 1
        if nx * ny > MAX_CELLS:
            raise ValueError(f"cell_m={cell_m!r} makes {nx} x {ny} cells over the obstacles (at most {MAX_CELLS}): "
                             f"use larger cells")
        self.x0, self.y0 = float(lo[0]), float(lo[1])
        self.nx, self.ny = int(nx), int(ny)
        iy, ix = np.divmod(np.arange(nx * ny), nx)
        c = self._cell_m
        boxes = shapely.box(self.x0 + ix * c, self.y0 + iy * c, self.x0 + (ix + 1) * c, self.y0 + (iy + 1) * c)
        shapes = [shapely.Polygon(p) for p in rings]
        obj, cell = shapely.STRtree(boxes).query(shapes, predicate="dwithin", distance=self._range_m + GRID_EPS_M)
        order = np.lexsort((obj, cell))
        self.cell_obj: IntArray = np.ascontiguousarray(obj[order], dtype=np.int64)
        self.cell_start: IntArray = np.ascontiguousarray(
            np.concatenate([[0], np.cumsum(np.bincount(cell, minlength=nx * ny))]), dtype=np.int64)

    @classmethod
    def from_map(cls, map_data: Any, range_m: float = 2.5, cell_m: float = 1.0) -> ObstacleField:
        """The field of a :class:`~sharewalk.planning.MapData`'s obstacles and wall strips
        (``obstacle_polygons(include_walls=True)``)."""
        return cls(map_data.obstacle_polygons(include_walls=True), range_m=range_m, cell_m=cell_m)

    @property
    def polygons(self) -> list[FloatArray]:
        """The validated polygons (counter-clockwise open rings, ``(n, 2)`` [m], read-only)."""
        return list(self._polygons)

    @property
    def range_m(self) -> float:
        """Cutoff distance [m] of the forces."""
        return self._range_m

    @property
    def cell_m(self) -> float:
        """Side [m] of the grid's cells."""
        return self._cell_m

    @property
    def _arrays(self) -> tuple[Any, ...]:
        """The geometry arguments of the kernel, in its order."""
        return (self.edges, self.obj_start, self.x0, self.y0, self._cell_m, self.nx, self.ny, self.cell_start,
                self.cell_obj)

    def forces(self, px: ArrayLike, py: ArrayLike, wx: ArrayLike, wy: ArrayLike, u0: float, r: float,
               vortex: bool = True) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(fobs_x, fobs_y, fvor_x, fvor_y, dmin)`` per walker at ``(px, py)`` heading for
        the waypoint ``(wx, wy)`` (broadcast to one length): the obstacle force and the
        vortex force [N, or the units of ``u0 / r``], summed over the obstacles, and the
        signed distance [m] to the nearest obstacle (module docstring). ``u0`` is the
        potential's strength (finite), ``r`` its range [m] (positive, finite)."""
        u0 = float(u0)
        if not math.isfinite(u0):
            raise ValueError(f"u0 must be finite, got {u0!r}")
        r = _positive("r", r)
        px, py, wx, wy = as_batch(px, py, wx, wy)
        out = obstacle_forces(*self._arrays, px, py, wx, wy, u0, r, self._range_m, bool(vortex))
        return out[0], out[1], out[2], out[3], out[4]

    def distance(self, px: ArrayLike, py: ArrayLike) -> FloatArray:
        """Signed distance [m] from the points to the nearest obstacle's boundary, negative
        inside one, NaN for a non-finite point (the ``dmin`` of :meth:`forces`)."""
        px, py = as_batch(px, py)
        return obstacle_forces(*self._arrays, px, py, px, py, 0.0, 1.0, self._range_m, False)[4]

    def potential_sum(self, px: ArrayLike, py: ArrayLike, r: float) -> FloatArray:
        """``sum_i exp(-d_i / r)`` over the obstacles with ``0 < d_i <= range_m`` of points
        outside every obstacle: the potential whose gradient the forces are, divided by
        ``U0`` (for analysis and tests: one shapely call per obstacle, not a step's work)."""
        r = _positive("r", r)
        pts = shapely.points(*as_batch(px, py))
        out = np.zeros(len(pts))
        for poly in self._polygons:
            d = shapely.distance(shapely.Polygon(poly), pts)
            out += np.where((d > 0.0) & (d <= self._range_m), np.exp(-d / r), 0.0)
        return out

    def __repr__(self) -> str:
        return (f"ObstacleField({len(self._polygons)} polygons, range_m={self._range_m}, cell_m={self._cell_m}, "
                f"grid {self.nx} x {self.ny})")
