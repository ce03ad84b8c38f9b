"""Polygon and point validation shared by map files and worlds.

One set of rules, one set of messages, for the obstacles of a map file
(:mod:`sharewalk.planning.maps`), the inline obstacles of a scenario and every other
:class:`sharewalk.sim.World` (which a scenario turns into problems at
``map.obstacles``), and the obstacle of a re-planning request. A polygon is a sequence
of ``[x, y]`` vertices [m], in either orientation; it is accepted when

1. every vertex is two real numbers (not booleans), finite, and within
   :data:`MAX_COORDINATE_M` of the origin in both coordinates;
2. after dropping a closing vertex equal to the first, at least 3 vertices remain;
3. no vertex repeats: consecutive vertices (the last and the first included) are at
   least :data:`COINCIDENT_TOL_M` apart, and no two vertices are equal;
4. its vertices are not collinear, it does not intersect or touch itself (shapely's
   validity), and its area exceeds :data:`MIN_AREA_M2`.

The first rule that fails gives the :class:`PolygonError`; its ``vertex`` is the index
of the offending vertex for rule 1 (callers put it in their key: ``obstacles[2].polygon[1]``).

Why a coordinate limit: sharewalk plans and simulates in one building's frame. Beyond
:data:`MAX_COORDINATE_M` (1000 km) a number is a unit mistake or a placeholder
(``1e15``), not a wall; up to it, doubles still resolve about 1e-10 m, far below the
finest tolerance of the geometry (:data:`COINCIDENT_TOL_M`), and the squared distances
shapely computes cannot overflow (which is what made it warn ``overflow encountered``
on huge polygons). A georeferenced plan (UTM) must be shifted to a local origin.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from numbers import Real
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Largest absolute coordinate [m] of a vertex or point (1000 km; module docstring).
MAX_COORDINATE_M = 1e6
#: Consecutive vertices closer than this [m] coincide (a repeated vertex).
COINCIDENT_TOL_M = 1e-9
#: Polygons with an area at most this [m^2] have no area.
MIN_AREA_M2 = 1e-12
#: Coordinates smaller than this [m] are 0: far below any tolerance, and GEOS divides by
#: zero on squared distances of numbers near 1e-160 (a RuntimeWarning found by the
#: reliability campaign).
ZERO_COORDINATE_M = 1e-12


class PolygonError(ValueError):
    """An invalid polygon or point; ``vertex`` is the index of the offending vertex
    (``None`` when the polygon as a whole is at fault)."""

    def __init__(self, message: str, vertex: int | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.vertex = vertex

    def key(self, base: str) -> str:
        """``base`` with the vertex index appended (``obstacles[0].polygon[3]``)."""
        return base if self.vertex is None else f"{base}[{self.vertex}]"


def _is_number(v: Any) -> bool:
    return isinstance(v, Real) and not isinstance(v, (bool, np.bool_))


def validate_point(value: Any) -> tuple[float, float]:
    """``(x, y)`` [m] of a point given as two real numbers, finite and within
    :data:`MAX_COORDINATE_M`; coordinates below :data:`ZERO_COORDINATE_M` become 0.

    Raises
    ------
    PolygonError
        Saying what was expected (``vertex`` is ``None``).
    """
    items = value.tolist() if isinstance(value, np.ndarray) and value.ndim == 1 else value
    if not isinstance(items, (list, tuple)) or len(items) != 2 or not all(_is_number(v) for v in items):
        raise PolygonError(f"expected [x, y], two numbers [m], got {_show(value)}")
    x, y = float(items[0]), float(items[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise PolygonError(f"expected finite coordinates, got {_show(value)}")
    if max(abs(x), abs(y)) > MAX_COORDINATE_M:
        raise PolygonError(f"expected coordinates within +-{MAX_COORDINATE_M:g} m of the origin (one building's "
                           f"frame; shift a georeferenced map to a local origin), got {_show(value)}")
    return (0.0 if abs(x) < ZERO_COORDINATE_M else x), (0.0 if abs(y) < ZERO_COORDINATE_M else y)


def validate_polygon(value: Any) -> FloatArray:
    """A validated polygon (rules of the module docstring) as a counter-clockwise open
    ring (N x 2) [m], read-only.

    Raises
    ------
    PolygonError
        For the first rule that fails.
    """
    if isinstance(value, np.ndarray):
        if value.ndim != 2:
            raise PolygonError(f"expected a list of [x, y] vertices [m], got an array of shape {value.shape}")
        rows: Sequence[Any] = list(value)
    elif isinstance(value, (list, tuple)):
        rows = value
    else:
        raise PolygonError(f"expected a list of [x, y] vertices [m], got {type(value).__name__}")
    pts = []
    for i, v in enumerate(rows):
        try:
            pts.append(validate_point(v))
        except PolygonError as exc:
            raise PolygonError(exc.message, vertex=i) from None
    if len(pts) >= 2 and pts[0] == pts[-1]:
        pts = pts[:-1]  # explicitly closed ring
    if len(pts) < 3:
        raise PolygonError(f"expected at least 3 distinct vertices, got {len(pts)}")
    arr = np.array(pts, dtype=float)
    gaps = np.hypot(*(np.roll(arr, -1, axis=0) - arr).T)
    if np.any(gaps < COINCIDENT_TOL_M):
        i = int(np.argmax(gaps < COINCIDENT_TOL_M))
        raise PolygonError(f"vertices {i} and {(i + 1) % len(arr)} coincide; expected a simple polygon")
    _, first, inverse = np.unique(arr, axis=0, return_index=True, return_inverse=True)
    repeated = np.flatnonzero(first[inverse.ravel()] != np.arange(len(arr)))
    if len(repeated):
        j = int(repeated[0])
        raise PolygonError(f"vertices {int(first[inverse.ravel()[j]])} and {j} coincide; expected a simple polygon")
    import shapely  # only here: the control core imports this module without shapely

    centred = arr - arr.mean(axis=0)
    if np.linalg.svd(centred, compute_uv=False)[-1] <= 1e-9 * max(1.0, float(np.abs(centred).max())):
        raise PolygonError("the polygon has no area (its vertices are collinear)")
    poly = shapely.Polygon(arr)
    if not poly.is_valid:
        raise PolygonError(f"the polygon is not simple ({shapely.is_valid_reason(poly)}); expected a closed, "
                           "non-self-intersecting ring")
    if poly.area <= MIN_AREA_M2:
        raise PolygonError("the polygon has no area")
    if not poly.exterior.is_ccw:
        arr = arr[::-1].copy()
    arr.setflags(write=False)
    return arr


def _show(value: Any) -> str:
    """``value`` for a message, lists for arrays, shortened if long."""
    text = repr(value.tolist() if isinstance(value, np.ndarray) else value)
    return text if len(text) <= 80 else text[:77] + "..."
