"""Static obstacles (walls, furniture) for clearance and collision checks."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from ..geometry.path import Path
from ..geometry.polygons import PolygonError, validate_polygon
from ..models.walkers import WalkerGeometry, WalkerState

#: Points farther than this [m] from the origin get their distance from the obstacles'
#: bounding-box centre: there the squared distances shapely computes would overflow,
#: and the obstacles (within :data:`~sharewalk.geometry.MAX_COORDINATE_M`) are a point
#: to double precision.
FAR_POINT_M = 1e150


class World:
    """Polygonal obstacles [m]; the walker is a footprint disc (:class:`WalkerGeometry`).

    ``clearance`` is the distance from the footprint disc to the nearest obstacle [m],
    negative when they overlap (a collision).

    Each obstacle is validated by :func:`sharewalk.geometry.validate_polygon`, the rules
    of map files (:mod:`sharewalk.planning.maps`): at least 3 distinct vertices, no
    repeated vertex, not self-intersecting, a non-zero area, finite coordinates within
    :data:`~sharewalk.geometry.MAX_COORDINATE_M`. A :class:`ValueError` names the
    obstacle (``obstacle 2``, or ``labels[2]``), the vertex if one is at fault, and
    the rule's message.
    """

    def __init__(self, obstacles: Sequence[ArrayLike], labels: Sequence[str] | None = None) -> None:
        obstacles = list(obstacles)
        if labels is not None and len(labels) != len(obstacles):
            raise ValueError(f"expected one label per obstacle ({len(obstacles)}), got {len(labels)}")
        polys = []
        for k, ring in enumerate(obstacles):
            label = f"obstacle {k}" if labels is None else labels[k]
            try:
                pts = validate_polygon(ring)
            except PolygonError as exc:
                where = label if exc.vertex is None else f"{label}, vertex {exc.vertex}"
                raise ValueError(f"{where}: {exc.message}") from None
            polys.append(shapely.Polygon(pts))
        if not polys:
            raise ValueError("a world needs at least one obstacle")
        self.polygons = polys
        self._union = shapely.union_all(polys)
        shapely.prepare(self._union)
        xmin, ymin, xmax, ymax = self._union.bounds
        self._centre = (0.5 * (xmin + xmax), 0.5 * (ymin + ymax))

    def distance(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Distance [m] from points to the nearest obstacle (0 inside one).

        A point with a NaN coordinate (a diverged simulation) has a NaN distance, one
        with an infinite coordinate an infinite distance, without asking shapely (which
        warns ``invalid value`` or ``overflow``)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        out = np.empty(x.shape)
        nan = np.isnan(x) | np.isnan(y)
        far = ~nan & (np.maximum(np.abs(x), np.abs(y)) > FAR_POINT_M)
        near = ~(nan | far)
        out[nan] = np.nan
        if far.any():
            # the obstacles are within MAX_COORDINATE_M, a point from out here; hypot is exact
            # to rounding and inf only where the distance exceeds the largest double
            half = np.hypot(np.abs(x[far] - self._centre[0]) / 2.0, np.abs(y[far] - self._centre[1]) / 2.0)
            limit = np.finfo(float).max / 2.0
            out[far] = np.where(half > limit, np.inf, 2.0 * np.minimum(half, limit))
        if near.any():
            out[near] = shapely.distance(self._union, shapely.points(x[near], y[near]))
        return out

    def clearance(self, geometry: WalkerGeometry, state: WalkerState) -> NDArray[np.float64]:
        cx, cy = geometry.footprint_centre(state)
        return self.distance(cx, cy) - geometry.footprint_radius



def clearance_profile(path: Path, world: World, spacing: float = 0.1) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Clearance profile of ``path`` in ``world``: ``(s_grid, clearance)`` [m], with
    ``s_grid`` from 0 to the path's length ``L`` at most ``spacing`` [m] apart and the
    distance from the path point ``(x_d(s), y_d(s))`` to the nearest obstacle (0 where the
    path runs inside one; :meth:`World.distance`, one vectorized shapely call).

    It is the free space around the path itself, not the walker's footprint clearance
    (:meth:`World.clearance`): the adaptive thresholds of
    :mod:`sharewalk.control.guidance` subtract their own lateral margin. Pass the result
    to :meth:`Path.set_clearance`."""
    if not (spacing > 0.0 and np.isfinite(spacing)):
        raise ValueError(f"spacing must be a positive number of metres, got {spacing!r}")
    n = max(2, int(np.ceil(path.length / spacing)) + 1)
    s = np.linspace(0.0, path.length, n)
    x, y, _ = path.pose(s)
    return s, np.maximum(world.distance(x, y), 0.0)
