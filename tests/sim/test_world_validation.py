"""World's obstacles follow the polygon rules of map files (issue 10): the same
function, the same messages; its distances raise no numpy/shapely warnings.

Oracles: the map loader's problem for the same polygon (its message must be the one
World gives), shapely's own distance for ordinary points, and ``math.hypot`` for
points far away.
"""

import math
import warnings

import numpy as np
import pytest
import shapely

from sharewalk.models import WalkerGeometry, initial_state
from sharewalk.planning import MapError, load_map, parse_map
from sharewalk.sim import World
from sharewalk.sim.scenario import ScenarioError, parse_scenario

NAN, INF = math.nan, math.inf

# (polygon, index of the vertex at fault or None, words of the message)
BAD = {
    "repeated vertex": ([[1, 1], [2, 1], [2, 1], [1, 2]], None, "vertices 1 and 2 coincide"),
    "repeated vertex, not adjacent": ([[0, 0], [2, 0], [1, 1], [2, 2], [0, 2], [1, 1]], None,
                                      "vertices 2 and 5 coincide"),
    "first and last coincide within 1e-12": ([[0, 0], [1, 0], [0, 1], [1e-12, 0]], None, "vertices 3 and 0 coincide"),
    "only a closed segment": ([[0, 0], [1, 0], [0, 0]], None, "at least 3 distinct vertices, got 2"),
    "two vertices": ([[0, 0], [1, 0]], None, "at least 3 distinct vertices, got 2"),
    "self-intersecting": ([[0, 0], [1, 1], [1, 0], [0, 1]], None, "not simple"),
    "collinear": ([[0, 0], [1, 1], [2, 2]], None, "no area (its vertices are collinear)"),
    "NaN vertex": ([[0, 0], [NAN, 0], [0, 1]], 1, "expected finite coordinates"),
    "infinite vertex": ([[0, 0], [1, 0], [0, -INF]], 2, "expected finite coordinates"),
    "absurd vertex": ([[0, 0], [1e15, 0], [0, 1]], 1, "expected coordinates within +-1e+06 m"),
    "boolean coordinate": ([[0, 0], [True, 0], [0, 1]], 1, "two numbers"),
    "three coordinates": ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], 0, "two numbers"),
}
# what pydantic lets through to World from a scenario's [map] obstacles (finite floats)
INLINE = [k for k in BAD if k not in ("NaN vertex", "infinite vertex", "boolean coordinate")]


def _map_problem(polygon):
    data = {"name": "m", "obstacles": [{"polygon": polygon}], "places": {"a": [5.0, 5.0]}}
    with pytest.raises(MapError) as info:
        parse_map(data, source="m.toml")
    ((key, message),) = info.value.problems
    return key, message


@pytest.mark.parametrize("case", sorted(BAD))
def test_world_and_map_files_refuse_the_same_polygons_with_the_same_message(case):
    polygon, vertex, words = BAD[case]
    key, message = _map_problem(polygon)
    assert words in message
    assert key == ("obstacles[0].polygon" if vertex is None else f"obstacles[0].polygon[{vertex}]")
    with pytest.raises(ValueError) as info:
        World([[[10, 10], [11, 10], [11, 11]], polygon])
    where = "obstacle 1" if vertex is None else f"obstacle 1, vertex {vertex}"
    assert str(info.value) == f"{where}: {message}"


@pytest.mark.parametrize("case", INLINE)
def test_inline_scenario_obstacles_give_the_map_file_message(case):
    polygon, vertex, _ = BAD[case]
    polygon = [[float(c) for c in v] for v in polygon]  # as pydantic passes them on
    _, message = _map_problem(polygon)
    data = {"path": {"waypoints": [[0, 0], [5, 0]]}, "vehicle": {"model": "unicycle", "pose": [0, 0.2, 0]},
            "user": {"model": "straight"}, "controller": {"strategy": "path_following"},
            "sim": {"duration_s": 1.0}, "map": {"obstacles": [polygon]}}
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    where = "obstacle 0" if vertex is None else f"obstacle 0, vertex {vertex}"
    assert ("map.obstacles", f"{where}: {message}") in info.value.problems


def test_map_file_and_world_agree_on_a_repeated_vertex(tmp_path):
    """The issue's case: a map file refused the repeated vertex that inline obstacles
    accepted."""
    polygon = [[4.0, 2.0], [6.0, 2.0], [6.0, 2.0], [6.0, 4.0], [4.0, 4.0]]
    path = tmp_path / "room.toml"
    path.write_text(f'name = "room"\n[[obstacles]]\npolygon = {polygon}\n[places]\na = [1, 1]\n', encoding="utf-8")
    with pytest.raises(MapError) as info:
        load_map(path)
    assert str(info.value) == f"{path}: obstacles[0].polygon: vertices 1 and 2 coincide; expected a simple polygon"
    with pytest.raises(ValueError, match=r"^obstacle 0: vertices 1 and 2 coincide; expected a simple polygon$"):
        World([polygon])


def test_world_labels_name_the_obstacles_in_messages():
    with pytest.raises(ValueError, match=r"^map\.obstacles\[0\], vertex 1: expected finite coordinates"):
        World([[[0, 0], [NAN, 0], [0, 1]]], labels=["map.obstacles[0]"])


def test_distances_of_degenerate_points_raise_no_warnings():
    """Before: shapely warned ``invalid value encountered in distance`` for NaN or
    infinite points (a diverged walker) and ``overflow`` for points far away."""
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    world = World([square, square, [[0.5, 0.5], [2, 0.5], [2, 2]], [[1, 0], [2, 0], [2, 0.5]]])
    x = np.array([0.5, 1.0, 0.0, 2.0, 0.3, NAN, 0.0, INF, -INF, 1e300, 3e154, 5.0])
    y = np.array([0.0, 0.5, 0.0, 2.0, 0.3, 0.0, NAN, 0.0, 1.0, 1e300, 0.0, 0.5])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = world.distance(x, y)
        c = world.clearance(WalkerGeometry(), initial_state(np.array([[NAN, 0.0, 0.0], [INF, 0.0, 0.0]])))
    assert d[:5].tolist() == [0.0, 0.0, 0.0, 0.0, 0.0]  # on edges and vertices, inside overlapping obstacles
    assert np.isnan(d[5]) and np.isnan(d[6]) and d[7] == d[8] == INF
    assert d[9] == pytest.approx(math.hypot(1e300, 1e300), rel=1e-12)
    assert d[10] == pytest.approx(3e154, rel=1e-12)
    assert d[11] == pytest.approx(float(shapely.distance(world._union, shapely.Point(5.0, 0.5))), abs=1e-15)
    assert np.isnan(c[0]) and c[1] == INF


def test_huge_polygons_are_refused():
    """Before: accepted, and every distance then warned ``overflow``."""
    with pytest.raises(ValueError, match=r"^obstacle 0, vertex 0: expected coordinates within \+-1e\+06 m"):
        World([[[-1e300, -1e300], [1e300, -1e300], [0, 1e300]]])


def test_wall_strips_of_valid_maps_pass_world_validation():
    """The wall strips that MapData.obstacle_polygons adds are polygons like any other:
    on this boundary GEOS leaves two strip vertices 6e-17 m apart, which the strips
    merge instead of World refusing the map."""
    boundary = [[0.1, 0.1], [0.5, 0.5], [0.6, 0.9], [-0.2, 0.7], [-0.1, 0.1], [-0.4, 0.5], [-0.9, -0.4], [-0.3, -0.5],
                [0.0, -0.7], [0.2, -0.3], [0.0, 0.0], [0.1, -0.1], [0.5, -0.1]]
    m = parse_map({"name": "odd", "boundary": {"polygon": boundary}, "places": {"a": [-0.4, -0.2]}})
    strips = m.obstacle_polygons()
    world = World(strips)
    assert shapely.union_all([shapely.Polygon(p) for p in strips]).area == pytest.approx(
        shapely.Polygon(boundary).buffer(0.2, join_style="mitre").difference(shapely.Polygon(boundary)).area, rel=0.3)
    inside = shapely.Polygon(boundary)
    for x, y in [(-0.4, -0.2), (0.3, 0.4), (-0.5, 0.0)]:
        assert world.distance(x, y) == pytest.approx(inside.exterior.distance(shapely.Point(x, y)), abs=1e-9)


def test_coordinates_near_1e_minus_160_do_not_make_shapely_warn():
    """Found by the reliability campaign: GEOS divided by zero (RuntimeWarning) on a vertex
    at 1e-162 m; such coordinates are 0 (pytest turns warnings into errors)."""
    polys = [[(0.0, 0.0), (0.5, 0.0), (0.5403023058681398, 0.8414709848078965)],
             [(1.0, 0.0), (0.5403023058681398, 0.8414709848078965), (1.2325706855800004e-162, 1.9196151069054813e-162)]]
    d = World(polys).distance(np.array([0.0, 3.0]), np.array([0.0, -2.0]))
    assert d[0] == 0.0 and d[1] == pytest.approx(np.hypot(2.0, 2.0))
