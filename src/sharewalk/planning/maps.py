"""Maps: walls, furniture and named places, loaded from validated TOML files.

File format
-----------
All coordinates are metres in one world frame (x to the east, y to the north)::

    # Optional comments document the map.
    name = "lab"                                  # required, non-empty
    description = "8 m x 6 m arena, 3 tables"     # optional

    [boundary]                                    # optional: the outer walls
    polygon = [[0, 0], [8, 0], [8, 6], [0, 6]]    # the free area is inside

    [[obstacles]]                                 # zero or more walls / furniture
    name = "table_1"                              # optional (default "obstacle_<i>")
    polygon = [[1.5, 3.5], [3.1, 3.5], [3.1, 4.3], [1.5, 4.3]]

    [places]                                      # required, at least one
    home = [1.0, 1.0]                             # name = [x, y]

A polygon is a list of at least three ``[x, y]`` vertices in either orientation; the
closing vertex may be repeated. Loading checks that every polygon is simple (no
self-intersection, no repeated vertex, non-zero area), that no obstacle lies entirely
outside the boundary, and that every place lies in free space (inside the boundary and
outside every obstacle). Obstacles may overlap (their union is the blocked area) and
may cross the boundary. Unknown keys are errors. The polygon rules and their messages
are those of :func:`sharewalk.geometry.validate_polygon`, which
:class:`sharewalk.sim.World` (a scenario's inline ``[map] obstacles``) applies too.

Limits
------
A map describes one building floor, a few hundred metres at most:

* every coordinate (vertex or place) is finite and within
  :data:`~sharewalk.geometry.MAX_COORDINATE_M` = 1e6 m of the origin;
* the *planning area* (the boundary's bounding box; without a boundary, the bounding
  box of the obstacles and places padded by :data:`UNBOUNDED_PAD_M`) must fit the
  planner's 5 cm distance field of at most
  :data:`~sharewalk.planning.roadmap.MAX_FIELD_CELLS` = 12.5 million cells (about
  425 MB), e.g. 300 m x 100 m or 175 m x 175 m. Larger maps are refused at ``boundary``
  (without a boundary, at the obstacle or place that lies farthest out), never
  allocated;
* when planning, the outline of the walker's free area (the obstacles inflated by the
  footprint radius and safety margin, and the walls) must need at most
  :data:`~sharewalk.planning.roadmap.MAX_ROADMAP_SAMPLES` roadmap samples (12 km of
  outline, about 500 MB); above, the planner refuses the map at ``obstacles``.

The grid is never coarsened to fit (see :mod:`sharewalk.planning.roadmap`).

A :class:`MapError` names the file, the key path (``places.restrooms``,
``obstacles[2].polygon``) and what was expected, for every problem found at once.
"""

from __future__ import annotations

import math
import threading
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path as FsPath
from types import MappingProxyType
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry

from ..geometry.polygons import COINCIDENT_TOL_M, PolygonError, validate_point, validate_polygon
from .roadmap import TooLarge, check_field_size

FloatArray = NDArray[np.float64]

#: Thickness [m] of the wall strips that :meth:`MapData.obstacle_polygons` builds
#: outside the boundary (clearance only depends on their inner side).
WALL_THICKNESS_M = 0.2
#: Margin [m] around the obstacles and places of an unbounded map (no boundary) inside
#: which the planner searches.
UNBOUNDED_PAD_M = 5.0

_TOP_KEYS = ("name", "description", "boundary", "obstacles", "places")


class MapError(ValueError):
    """Invalid map: ``problems`` lists ``(key path, what was expected)``."""

    def __init__(self, problems: Sequence[tuple[str, str]], source: str | None = None) -> None:
        self.problems = list(problems)
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__("\n".join(f"{where}{key}: {msg}" if key else f"{where}{msg}"
                                   for key, msg in self.problems))


@dataclass(frozen=True, eq=False)
class MapData:
    """A validated map (build it with :func:`load_map`, :func:`parse_map` or
    :func:`load_bundled_map`).

    Attributes
    ----------
    name : str
        Map name.
    places : mapping of str to (float, float)
        Named places ``(x, y)`` [m], read-only.
    obstacles : tuple of (N, 2) arrays
        Obstacle polygons [m] (walls and furniture), counter-clockwise, open rings.
    obstacle_names : tuple of str
        One name per obstacle.
    boundary : (N, 2) array or None
        Polygon of the outer walls [m]; the free area is inside. ``None``: unbounded.
    description : str
        Free text.
    source : str
        Where the map came from (file path or ``"<dict>"``), used in messages.
    """

    name: str
    places: Mapping[str, tuple[float, float]]
    obstacles: tuple[FloatArray, ...]
    obstacle_names: tuple[str, ...]
    boundary: FloatArray | None = None
    description: str = ""
    source: str = "<dict>"
    _cache: dict[Any, Any] = field(default_factory=dict, init=False, repr=False)
    _lock: threading.RLock = field(default_factory=threading.RLock, init=False, repr=False)

    # ---------------------------------------------------------------- geometry
    def obstacle_polygons(self, include_walls: bool = True) -> list[FloatArray]:
        """Obstacle polygons [m] for :class:`sharewalk.sim.World`: the obstacles and, with
        ``include_walls``, strips :data:`WALL_THICKNESS_M` thick outside each boundary
        edge, so that the clearance to the walls is measured too."""
        polys = [p.copy() for p in self.obstacles]
        if include_walls and self.boundary is not None:
            polys.extend(_wall_strips(self.boundary, WALL_THICKNESS_M))
        return polys

    @property
    def obstacle_shapes(self) -> tuple[shapely.Polygon, ...]:
        """The obstacles as shapely polygons."""
        return self.cached("obstacle_shapes", lambda: tuple(shapely.Polygon(p) for p in self.obstacles))

    @property
    def boundary_shape(self) -> shapely.Polygon | None:
        """The boundary as a shapely polygon (``None`` without a boundary)."""
        return None if self.boundary is None else self.cached("boundary_shape",
                                                              lambda: shapely.Polygon(self.boundary))

    @property
    def blocked(self) -> BaseGeometry:
        """Everything the footprint must stay clear of: the union of the obstacles and,
        with a boundary, the outside of the boundary (prepared for fast queries)."""
        return self.cached("blocked", self._build_blocked)

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` [m] of the boundary, obstacles and places."""
        pts = list(self.obstacles)
        if self.boundary is not None:
            pts.append(self.boundary)
        if self.places:
            pts.append(np.array(list(self.places.values()), dtype=float))
        allp = np.vstack(pts)
        lo = allp.min(axis=0)
        hi = allp.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def planning_bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` [m] of the area the planner searches: the
        boundary's bounds, or without a boundary :meth:`bounds` padded by
        :data:`UNBOUNDED_PAD_M`."""
        if self.boundary is not None:
            lo, hi = self.boundary.min(axis=0), self.boundary.max(axis=0)
            return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])
        xmin, ymin, xmax, ymax = self.bounds()
        return xmin - UNBOUNDED_PAD_M, ymin - UNBOUNDED_PAD_M, xmax + UNBOUNDED_PAD_M, ymax + UNBOUNDED_PAD_M

    def obstacle_at(self, x: float, y: float) -> int | None:
        """Index of an obstacle containing or touching ``(x, y)`` [m], else ``None``."""
        hits = shapely.intersects_xy(list(self.obstacle_shapes), x, y) if self.obstacles else []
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
                best = (self.obstacle_label(k), d)
        if self.boundary_shape is not None:
            d = float(self.boundary_shape.exterior.distance(pt))
            if d < best[1]:
                best = ("boundary", d)
        return best

    def obstacle_label(self, k: int) -> str:
        """``obstacles[k] 'name'``: how messages name obstacle ``k``."""
        return f"obstacles[{k}] '{self.obstacle_names[k]}'"

    def inside_boundary(self, x: float, y: float) -> bool:
        """Whether ``(x, y)`` [m] lies strictly inside the boundary (always without one)."""
        b = self.boundary_shape
        return True if b is None else bool(shapely.contains_xy(b, x, y))

    def cached(self, key: Any, build: Any) -> Any:
        """Value cached on this map under ``key``, built once by ``build()`` (the
        planner caches its inflated geometry and visibility graph here)."""
        with self._lock:
            if key not in self._cache:
                self._cache[key] = build()
            return self._cache[key]

    def _build_blocked(self) -> BaseGeometry:
        parts: list[BaseGeometry] = list(self.obstacle_shapes)
        if self.boundary_shape is not None:
            xmin, ymin, xmax, ymax = self.boundary_shape.bounds
            pad = 10.0 + max(xmax - xmin, ymax - ymin)
            outer = shapely.box(xmin - pad, ymin - pad, xmax + pad, ymax + pad)
            parts.append(outer.difference(self.boundary_shape))
        geom = shapely.union_all(parts) if parts else shapely.GeometryCollection()
        shapely.prepare(geom)
        return geom

    def to_json(self) -> dict[str, Any]:
        """``name``, ``description``, ``places`` (list of name, x, y), ``boundary`` and
        ``obstacles`` (name, polygon), all in metres."""
        return {
            "name": self.name,
            "description": self.description,
            "places": [{"name": k, "x": v[0], "y": v[1]} for k, v in self.places.items()],
            "boundary": None if self.boundary is None else self.boundary.tolist(),
            "obstacles": [{"name": n, "polygon": p.tolist()}
                          for n, p in zip(self.obstacle_names, self.obstacles, strict=True)],
        }

    def __repr__(self) -> str:
        return (f"MapData(name={self.name!r}, places={len(self.places)}, "
                f"obstacles={len(self.obstacles)}, boundary={self.boundary is not None})")


# ------------------------------------------------------------------ loading
def load_map(path: str | FsPath) -> MapData:
    """Read and validate a TOML map file (format in the module docstring).

    Raises
    ------
    MapError
        If the file cannot be read, is not TOML, or is not a valid map.
    """
    p = FsPath(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise MapError([("", f"cannot read the map file: {exc.strerror or exc}")], str(p)) from None
    except UnicodeDecodeError:
        raise MapError([("", "the map file is not UTF-8 text")], str(p)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MapError([("", f"not valid TOML: {exc}")], str(p)) from None
    except RecursionError:
        raise MapError([("", "not valid TOML: arrays or tables nested too deeply")], str(p)) from None
    return parse_map(data, source=str(p))


def bundled_maps() -> list[str]:
    """Names of the maps shipped with sharewalk, sorted (``["department", "lab"]``)."""
    folder = resources.files("sharewalk").joinpath("data/maps")
    return sorted(entry.name[:-5] for entry in folder.iterdir() if entry.name.endswith(".toml"))


def load_bundled_map(name: str) -> MapData:
    """Load a bundled map by name (see :func:`bundled_maps`).

    Raises
    ------
    MapError
        If no bundled map has that name.
    """
    names = bundled_maps()
    if name not in names:
        raise MapError([("", f"no bundled map named {name!r}; expected one of {names}")])
    entry = resources.files("sharewalk").joinpath(f"data/maps/{name}.toml")
    try:
        data = tomllib.loads(entry.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:  # pragma: no cover - bundled files are tested
        raise MapError([("", f"not valid TOML: {exc}")], f"{name}.toml") from None
    return parse_map(data, source=f"<bundled map {name}.toml>")


def parse_map(data: Mapping[str, Any], source: str = "<dict>") -> MapData:
    """Validate map data (the parsed TOML tables) and build a :class:`MapData`.

    Raises
    ------
    MapError
        Listing every problem found, each with its key path.
    """
    problems: list[tuple[str, str]] = []
    if not isinstance(data, Mapping):
        raise MapError([("", f"expected a table of map keys, got {type(data).__name__}")], source)
    for key in data:
        if key not in _TOP_KEYS:
            problems.append((str(key), f"unknown key; expected one of {list(_TOP_KEYS)}"))

    name = data.get("name")
    if name is None:
        problems.append(("name", "missing; expected the map's name (a string)"))
        name = ""
    elif not isinstance(name, str) or not name.strip():
        problems.append(("name", f"expected a non-empty string, got {name!r}"))
        name = ""
    description = data.get("description", "")
    if not isinstance(description, str):
        problems.append(("description", f"expected a string, got {type(description).__name__}"))
        description = ""

    boundary = None
    if "boundary" in data:
        b = data["boundary"]
        if not isinstance(b, Mapping):
            problems.append(("boundary", "expected a table with a 'polygon' key"))
        else:
            for key in b:
                if key != "polygon":
                    problems.append((f"boundary.{key}", "unknown key; expected 'polygon'"))
            if "polygon" not in b:
                problems.append(("boundary.polygon", "missing; expected a list of [x, y] vertices [m]"))
            else:
                boundary = _polygon(b["polygon"], "boundary.polygon", problems)

    obstacles: list[FloatArray] = []
    names: list[str] = []
    kept: list[int] = []  # index in the file of each obstacle kept
    raw_obstacles = data.get("obstacles", [])
    if not isinstance(raw_obstacles, list):
        problems.append(("obstacles", "expected an array of tables ([[obstacles]] with 'polygon')"))
        raw_obstacles = []
    bshape = None if boundary is None else shapely.Polygon(boundary)
    for k, ob in enumerate(raw_obstacles):
        key = f"obstacles[{k}]"
        if not isinstance(ob, Mapping):
            problems.append((key, "expected a table with 'polygon' (and optional 'name')"))
            continue
        for sub in ob:
            if sub not in ("name", "polygon"):
                problems.append((f"{key}.{sub}", "unknown key; expected 'name' or 'polygon'"))
        oname = ob.get("name", f"obstacle_{k}")
        if not isinstance(oname, str) or not oname.strip():
            problems.append((f"{key}.name", f"expected a non-empty string, got {oname!r}"))
            oname = f"obstacle_{k}"
        if "polygon" not in ob:
            problems.append((f"{key}.polygon", "missing; expected a list of [x, y] vertices [m]"))
            continue
        poly = _polygon(ob["polygon"], f"{key}.polygon", problems)
        if poly is None:
            continue
        if bshape is not None and not bshape.intersects(shapely.Polygon(poly)):
            problems.append((key, "lies entirely outside the boundary"))
            continue
        obstacles.append(poly)
        names.append(oname)
        kept.append(k)

    places: dict[str, tuple[float, float]] = {}
    raw_places = data.get("places")
    if raw_places is None:
        problems.append(("places", "missing; expected a table of name = [x, y] [m]"))
    elif not isinstance(raw_places, Mapping):
        problems.append(("places", "expected a table of name = [x, y] [m]"))
    elif not raw_places:
        problems.append(("places", "expected at least one place"))
    else:
        shapes = [shapely.Polygon(p) for p in obstacles]
        for pname, value in raw_places.items():
            key = f"places.{pname}"
            xy = _point(value, key, problems)
            if xy is None:
                continue
            if bshape is not None and not shapely.contains_xy(bshape, *xy):
                problems.append((key, f"({xy[0]:g}, {xy[1]:g}) is not inside the boundary; "
                                      "expected a point in free space"))
                continue
            hit = next((i for i, s in enumerate(shapes) if shapely.intersects_xy(s, *xy)), None)
            if hit is not None:
                problems.append((key, f"({xy[0]:g}, {xy[1]:g}) is inside obstacles[{hit}] "
                                      f"'{names[hit]}'; expected a point in free space"))
                continue
            places[str(pname)] = xy

    problems.extend(_size_problems(boundary, obstacles, [f"obstacles[{k}]" for k in kept], places))
    if problems:
        raise MapError(problems, source)
    return MapData(name=str(name), places=MappingProxyType(places), obstacles=tuple(obstacles),
                   obstacle_names=tuple(names), boundary=boundary, description=description,
                   source=source)


# ------------------------------------------------------------------ helpers
def _point(value: Any, key: str, problems: list[tuple[str, str]]) -> tuple[float, float] | None:
    try:
        return validate_point(value)
    except PolygonError as exc:
        problems.append((key, exc.message))
        return None


def _polygon(value: Any, key: str, problems: list[tuple[str, str]]) -> FloatArray | None:
    """A validated polygon as a counter-clockwise open ring (N x 2), or ``None``: the
    rules and messages of :func:`sharewalk.geometry.validate_polygon`, which
    :class:`sharewalk.sim.World` applies too."""
    try:
        return validate_polygon(value)
    except PolygonError as exc:
        problems.append((exc.key(key), exc.message))
        return None


def _size_problems(boundary: FloatArray | None, obstacles: list[FloatArray], obstacle_keys: list[str],
                   places: Mapping[str, tuple[float, float]]) -> list[tuple[str, str]]:
    """The planning area must fit the planner's distance field (module docstring,
    Limits): a problem at ``boundary`` or, without one, at the obstacle or place that
    lies farthest from the others (the median of their centres)."""
    if boundary is not None:
        lo, hi = boundary.min(axis=0), boundary.max(axis=0)
        try:
            check_field_size((float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])))
        except TooLarge as exc:
            return [("boundary", f"{exc} (the planning area is the boundary's bounding box)")]
        return []
    items = [(key, poly.min(axis=0), poly.max(axis=0)) for key, poly in zip(obstacle_keys, obstacles, strict=True)]
    items += [(f"places.{name}", np.array(xy), np.array(xy)) for name, xy in places.items()]
    if not items:
        return []
    lo = np.min([i[1] for i in items], axis=0) - UNBOUNDED_PAD_M
    hi = np.max([i[2] for i in items], axis=0) + UNBOUNDED_PAD_M
    try:
        check_field_size((float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])))
    except TooLarge as exc:
        centre = np.median([0.5 * (i[1] + i[2]) for i in items], axis=0)
        reach = [float(np.max(np.maximum(np.abs(i[1] - centre), np.abs(i[2] - centre)))) for i in items]
        key = items[int(np.argmax(reach))][0]
        return [(key, f"{exc} (the map has no boundary: the planning area is the bounding box of its obstacles "
                      f"and places padded by {UNBOUNDED_PAD_M:g} m, and {key} lies farthest out)")]
    return []


def _wall_strips(boundary: FloatArray, thickness: float) -> list[FloatArray]:
    """Quadrilaterals ``thickness`` [m] deep outside each boundary edge, clipped so they
    never enter the free area (at reflex corners); each a simple polygon."""
    inside = shapely.Polygon(boundary)
    out: list[FloatArray] = []
    n = len(boundary)
    for i in range(n):
        a = boundary[i]
        b = boundary[(i + 1) % n]
        d = b - a
        normal = np.array([d[1], -d[0]]) / math.hypot(*d)  # outward for a CCW ring
        quad = shapely.Polygon([a, b, b + thickness * normal, a + thickness * normal])
        piece = quad.difference(inside)
        for part in shapely.get_parts(piece):
            if not isinstance(part, shapely.Polygon) or part.area <= 1e-12:
                continue
            if len(part.interiors):
                rings = [np.asarray(t.exterior.coords)[:-1]
                         for t in shapely.get_parts(shapely.constrained_delaunay_triangles(part))]
            else:
                rings = [np.asarray(shapely.orient_polygons(part).exterior.coords)[:-1]]
            for ring in rings:
                # GEOS may leave vertices a rounding error apart, which World (the rules of
                # map polygons) refuses as repeated: merge them, drop slivers of no width
                gaps = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
                try:
                    out.append(validate_polygon(ring[gaps >= COINCIDENT_TOL_M]).copy())
                except PolygonError:
                    continue
    return out
