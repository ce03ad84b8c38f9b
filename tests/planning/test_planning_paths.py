"""The planner: poses, G1 continuity, clearance, curvature, comfort and errors.

Oracles: the start pose and goal are the inputs; clearance is re-measured independently
of the planner, with :class:`sharewalk.sim.World` (exact shapely distances to the true
obstacles and wall strips) for the walker's footprint every centimetre along the path.
"""

import json
import math

import numpy as np
import pytest

from sharewalk.geometry import Path, wrap_angle
from sharewalk.models import WalkerGeometry, initial_state
from sharewalk.planning import (
    PlannerParams,
    PlanningError,
    comfort_cost,
    load_bundled_map,
    naive_headings,
    parse_map,
    plan_path,
    prepare,
)
from sharewalk.planning.fitting import fit_pieces, max_abs_curvature, optimize_headings
from sharewalk.sim import World

PARAMS = PlannerParams()
GEOM = WalkerGeometry()


@pytest.fixture(scope="module")
def maps():
    out = {name: load_bundled_map(name) for name in ("lab", "department")}
    for m in out.values():
        prepare(m)
    return out


QUERIES = [
    ("department", (3.2, 2.5, math.radians(80)), "hall"),       # across the department, through the crossing
    ("department", (28.8, 7.3, math.pi), "restrooms"),          # corridor, then a door
    ("department", (3.8, 11.5, -math.pi / 2), "room_c"),
    ("department", (14.3, 1.2, math.pi / 2), (9.0, 14.0)),      # to a point
    ("lab", (1.2, 1.2, 0.0), "corner_ne"),
    ("lab", (1.2, 5.8, 0.0), "corner_se"),
    ("lab", (7.8, 6.0, math.pi), "home"),
]


def _independent_clearance(m, path, step=0.01):
    """Footprint clearance [m] along the path every ``step`` metres, from World."""
    world = World(m.obstacle_polygons())
    s = np.linspace(0.0, path.length, int(math.ceil(path.length / step)) + 1)
    x, y, th = path.pose(s)
    return s, world.clearance(GEOM, initial_state(np.column_stack([x, y, th])))


@pytest.mark.parametrize(("name", "start", "goal"), QUERIES)
def test_planned_path_is_safe_and_smooth(maps, name, start, goal):
    m = maps[name]
    plan = plan_path(m, start, goal)
    path = plan.path
    # starts at the pose, with its heading
    p0 = path.evaluate(0.0)
    assert (float(p0.x), float(p0.y)) == pytest.approx(start[:2], abs=1e-9)
    assert float(wrap_angle(p0.theta - start[2])) == pytest.approx(0.0, abs=1e-9)
    # ends at the place
    gx, gy = m.places[goal] if isinstance(goal, str) else goal
    p1 = path.evaluate(path.length)
    assert math.hypot(float(p1.x) - gx, float(p1.y) - gy) < 1e-6
    # G1: positions and headings continuous at every joint, heading continuous between samples
    for a, b in zip(path.pieces[:-1], path.pieces[1:], strict=True):
        xe, ye, te = a.end_pose()
        assert math.hypot(xe - b.x0, ye - b.y0) < 1e-6
        assert abs(float(wrap_angle(te - b.theta0))) < 1e-6
    s = np.linspace(0.0, path.length, 20_001)
    th = path.evaluate(s).theta
    assert np.max(np.abs(np.diff(th))) <= PARAMS.max_curvature * np.max(np.diff(s)) + 1e-9
    # curvature limit, everywhere
    assert np.max(np.abs(path.evaluate(s).kappa)) <= PARAMS.max_curvature * (1 + 1e-6)
    assert plan.max_curvature_per_m <= PARAMS.max_curvature * (1 + 1e-6)
    # clearance, checked densely against the true obstacles plus the footprint
    _, clearance = _independent_clearance(m, path)
    assert clearance.min() >= PARAMS.min_clearance - 1e-3
    assert plan.min_clearance_m == pytest.approx(clearance.min(), abs=5e-3)
    assert plan.length_m == pytest.approx(path.length)
    assert 0.0 < plan.planning_time_s < 5.0


def test_plan_json(maps):
    plan = plan_path(maps["department"], (3.2, 2.5, math.radians(80)), "hall")
    out = plan.to_json()
    text = json.dumps(out)
    assert set(json.loads(text)) >= {"waypoints", "segments", "polyline", "length_m", "max_curvature_per_m",
                                     "min_clearance_m", "planning_time_s"}
    poly = np.array(out["polyline"])
    assert np.max(np.hypot(*np.diff(poly, axis=0).T)) <= 0.05 + 1e-12
    assert poly[0] == pytest.approx([3.2, 2.5]) and poly[-1] == pytest.approx(maps["department"].places["hall"])
    seg = out["segments"]
    assert len(seg) == len(out["waypoints"]) - 1
    rebuilt = Path.from_pieces(seg[0]["x0"], seg[0]["y0"], seg[0]["theta0"],
                               [(q["length"], q["kappa0"], q["dkappa"]) for q in seg])
    assert rebuilt.length == pytest.approx(out["length_m"])
    assert rebuilt.evaluate(rebuilt.length).x == pytest.approx(poly[-1][0], abs=1e-6)


def test_comfort_optimization_beats_naive_headings(maps):
    """Same waypoints: the optimized headings cost less than the chord bisectors and
    than the clothoid library's own G1 spline headings."""
    for name, start, goal in QUERIES[:5]:
        plan = plan_path(maps[name], start, goal)
        pts = plan.waypoints
        naive = comfort_cost(fit_pieces(pts, naive_headings(pts, start[2])), PARAMS.jerk_weight)
        library = comfort_cost(Path.clothoid_spline(pts, start_heading=start[2]).pieces, PARAMS.jerk_weight)
        assert plan.comfort_cost < naive, name
        assert plan.comfort_cost < library, name
        assert plan.comfort_cost == pytest.approx(comfort_cost(plan.path.pieces, PARAMS.jerk_weight))


def test_heading_optimization_closed_form_cost_and_bound():
    """On a zigzag the optimizer lowers the cost of the bisector headings and keeps
    |c| under the bound; the cost is the closed form of int (c^2 + w c'^2) ds."""
    pts = np.array([[0.0, 0.0], [3.0, 0.5], [4.0, 3.0], [7.0, 3.5], [8.0, 6.0]])
    naive = fit_pieces(pts, naive_headings(pts, 0.0))
    for cmax in (2.0, 1.0):
        fit = optimize_headings(pts, 0.0, end_heading=None, max_curvature=cmax, jerk_weight=1.0)
        pieces = fit_pieces(pts, fit.headings)
        assert fit.feasible and max_abs_curvature(pieces) <= cmax * (1 + 1e-6)
        assert fit.comfort_cost < comfort_cost(naive, 1.0)
        assert fit.headings[0] == pytest.approx(0.0, abs=1e-12)
    # closed form against numerical quadrature of the sampled curvature
    path = Path(pieces)
    s = np.linspace(0.0, path.length, 200_001)
    p = path.evaluate(s)
    numeric = np.trapezoid(p.kappa**2 + p.dkappa**2, s)
    assert comfort_cost(pieces, 1.0) == pytest.approx(numeric, rel=1e-3)


def test_tighter_curvature_bound_is_respected(maps):
    params = PlannerParams(max_curvature=1.0)
    plan = plan_path(maps["lab"], (1.2, 1.2, 0.0), "corner_ne", params)
    assert plan.max_curvature_per_m <= 1.0 * (1 + 1e-6)
    assert np.max(np.abs(plan.path.samples.kappa)) <= 1.0 * (1 + 1e-6)


def test_planning_is_deterministic(maps):
    a = plan_path(maps["lab"], (1.2, 1.2, 0.0), "corner_ne")
    b = plan_path(maps["lab"], (1.2, 1.2, 0.0), "corner_ne")
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    np.testing.assert_array_equal(a.headings, b.headings)


def test_start_next_to_a_table_can_leave(maps):
    """A walker parked closer to a table than the safety margin still gets a path that
    moves away and never comes closer than it stands."""
    m = maps["lab"]
    start = (2.5, 3.75, -math.pi / 2)  # 0.25 m south of table_1, facing away from it
    plan = plan_path(m, start, "home")
    _, clearance = _independent_clearance(m, plan.path)
    assert clearance[0] == pytest.approx(0.05, abs=1e-9)
    assert clearance.min() >= min(PARAMS.min_clearance, clearance[0]) - 1e-3


def test_unknown_place(maps):
    with pytest.raises(PlanningError, match=r"places\.nowhere: unknown place 'nowhere' in map 'lab'") as info:
        plan_path(maps["lab"], (1.2, 1.2, 0.0), "nowhere")
    assert info.value.key == "places.nowhere"
    assert "corner_ne" in str(info.value)


def test_start_inside_an_obstacle(maps):
    with pytest.raises(PlanningError, match=r"start: \(2\.5, 4\.4\) is inside obstacles\[0\] 'table_1'"):
        plan_path(maps["lab"], (2.5, 4.4, 0.0), "home")
    with pytest.raises(PlanningError, match=r"start: .*outside the boundary"):
        plan_path(maps["lab"], (-1.0, 1.0, 0.0), "home")
    with pytest.raises(PlanningError, match=r"start: the walker's footprint .* overlaps obstacles\[0\] 'table_1'"):
        plan_path(maps["lab"], (1.5, 4.4, 0.0), "home")  # the footprint, 0.2 m ahead, reaches into table_1
    with pytest.raises(PlanningError, match=r"goal: \(5\.4, 2\) is inside obstacles\[1\] 'table_2'"):
        plan_path(maps["lab"], (1.2, 1.2, 0.0), (5.4, 2.0))
    with pytest.raises(PlanningError, match="start: expected three finite numbers"):
        plan_path(maps["lab"], (1.2, math.nan, 0.0), "home")


def test_unreachable_place():
    """A place in a room whose only door is narrower than the walker needs."""
    closed = parse_map({
        "name": "closed",
        "boundary": {"polygon": [[0, 0], [10, 0], [10, 5], [0, 5]]},
        "obstacles": [
            {"name": "wall_south", "polygon": [[5, 0], [5.2, 0], [5.2, 2.0], [5, 2.0]]},
            {"name": "wall_north", "polygon": [[5, 2.9], [5.2, 2.9], [5.2, 5], [5, 5]]},  # 0.9 m door
        ],
        "places": {"inside": [8, 2.5], "outside": [2, 2.5]},
    })
    with pytest.raises(PlanningError, match=r"places\.inside: unreachable: no collision-free route") as info:
        plan_path(closed, (2.0, 2.5, 0.0), "inside")
    assert "passages narrower than 1.10 m are closed" in str(info.value)


def test_feasibility_check_inserts_waypoints_until_clear():
    """With an optimistic clearance model the waypoint selection cuts the corner of a
    table; the exact check catches it and route nodes are inserted until the path
    keeps the clearance."""
    from sharewalk.geometry import Path as GeoPath
    from sharewalk.planning import Planner
    from sharewalk.planning.feasibility import check_path
    from sharewalk.planning.planner import field_clearance, fit_and_repair
    from sharewalk.planning.waypoints import resample_route, route_headings

    m = parse_map({"name": "corner", "boundary": {"polygon": [[0, 0], [8, 0], [8, 8], [0, 8]]},
                   "obstacles": [{"name": "table", "polygon": [[2, 2], [6, 2], [6, 6], [2, 6]]}],
                   "places": {"a": [1, 4], "b": [4, 7]}})
    planner = Planner(m, PARAMS, GEOM)
    route = planner.free_space.route((1.0, 4.0), (4.0, 7.0))
    nodes, s = resample_route(route)
    headings = route_headings(nodes, s, math.pi / 2)
    blind = field_clearance(lambda x, y: np.full(np.shape(x), 10.0), GEOM)

    def assemble(pieces):
        return GeoPath(pieces), 0

    def check(path):
        return check_path(path, planner.blocked, GEOM, required=PARAMS.min_clearance, max_curvature=PARAMS.max_curvature)

    idx, fit, path, feas, inserted = fit_and_repair(nodes, headings, None, PARAMS, blind, assemble, check,
                                                    lambda x, y: "table", "goal")
    assert inserted > 0 and feas.ok
    _, clearance = _independent_clearance(m, path)
    assert clearance.min() >= PARAMS.min_clearance - 1e-3


def test_parameters_are_validated():
    from sharewalk._params import ParameterError

    with pytest.raises(ParameterError, match="min_clearance: expected a value <= safety_margin"):
        PlannerParams(min_clearance=0.2, safety_margin=0.1)
    with pytest.raises(ParameterError, match="max_curvature"):
        PlannerParams(max_curvature=0.0)
    with pytest.raises(ParameterError, match="sample_spacing"):
        PlannerParams(sample_spacing=0.1)
    with pytest.raises(TypeError):
        PlannerParams(clearance=0.1)  # unknown names are rejected
