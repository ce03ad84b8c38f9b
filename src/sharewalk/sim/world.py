"""Static obstacles (walls, furniture) for clearance and collision checks."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from ..models.walkers import WalkerGeometry, WalkerState


class World:
    """Polygonal obstacles [m]; the walker is a footprint disc (:class:`WalkerGeometry`).

    ``clearance`` is the distance from the footprint disc to the nearest obstacle [m],
    negative when they overlap (a collision).
    """

    def __init__(self, obstacles: Sequence[ArrayLike]) -> None:
        polys = []
        for k, ring in enumerate(obstacles):
            pts = np.asarray(ring, dtype=float)
            if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
                raise ValueError(f"obstacle {k}: a polygon needs at least 3 [x, y] vertices")
            if not np.all(np.isfinite(pts)):
                raise ValueError(f"obstacle {k}: vertices must be finite")
            poly = shapely.Polygon(pts)
            if not poly.is_valid or poly.area <= 0:
                raise ValueError(f"obstacle {k}: the polygon is self-intersecting or has no area")
            polys.append(poly)
        if not polys:
            raise ValueError("a world needs at least one obstacle")
        self.polygons = polys
        self._union = shapely.union_all(polys)
        shapely.prepare(self._union)

    def distance(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Distance [m] from points to the nearest obstacle (0 inside one)."""
        pts = shapely.points(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return np.asarray(shapely.distance(self._union, pts), dtype=float)

    def clearance(self, geometry: WalkerGeometry, state: WalkerState) -> NDArray[np.float64]:
        cx, cy = geometry.footprint_centre(state)
        return self.distance(cx, cy) - geometry.footprint_radius
