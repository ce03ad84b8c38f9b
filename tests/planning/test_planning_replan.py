"""Reactive re-planning around an obstacle unknown to the map, and the hand-over of the
controller's dynamic Frenet frame to the new path."""

import math

import numpy as np
import pytest
import shapely

from sharewalk.control import AttitudeLaw, FrameState, Observation
from sharewalk.geometry import Path, frame_coordinates, wrap_angle
from sharewalk.models import WalkerGeometry, initial_state, unicycle_step
from sharewalk.planning import PlannerParams, PlanningError, load_bundled_map, plan_path, remap_abscissa, replan_around
from sharewalk.sim import World

PARAMS = PlannerParams()
GEOM = WalkerGeometry()


def _person(x, y, radius=0.3):
    a = np.linspace(0.0, 2 * math.pi, 13)[:-1]
    return np.column_stack([x + radius * np.cos(a), y + radius * np.sin(a)])


@pytest.fixture(scope="module")
def corridor():
    """From room_a along the department's corridor to the entrance, with a person
    standing just left of the path in the corridor, 9 m ahead of the walker."""
    m = load_bundled_map("department")
    plan = plan_path(m, (3.2, 2.5, math.radians(80)), "entrance")
    walker_s = 10.0
    p = plan.path.evaluate(walker_s + 9.0)
    person = _person(float(p.x - 0.3 * np.sin(p.theta)), float(p.y + 0.3 * np.cos(p.theta)))
    new = replan_around(plan, person, walker_s=walker_s, map=m)
    return m, plan, person, walker_s, new


def _clearance(polygons, path, s0):
    world = World(polygons)
    s = np.linspace(s0, path.length, int(math.ceil((path.length - s0) / 0.01)) + 1)
    x, y, th = path.pose(s)
    return world.clearance(GEOM, initial_state(np.column_stack([x, y, th])))


def test_old_path_was_blocked(corridor):
    m, plan, person, walker_s, _ = corridor
    assert _clearance([person], plan.path, walker_s).min() < 0.0


def test_detour_keeps_clearance_and_curvature(corridor):
    m, _, person, walker_s, new = corridor
    assert new.detour is not None
    clearance = _clearance([*m.obstacle_polygons(), person], new.path, walker_s)
    assert clearance.min() >= PARAMS.min_clearance - 1e-3
    s = np.linspace(new.detour.departure_s, new.detour.rejoin_s_new, 5001)
    assert np.max(np.abs(new.path.evaluate(s).kappa)) <= PARAMS.max_curvature * (1 + 1e-6)


def test_detour_leaves_ahead_and_rejoins_downstream(corridor):
    _, plan, _, walker_s, new = corridor
    old, path, d = plan.path, new.path, new.detour
    assert walker_s + PARAMS.detour_min_lead <= d.departure_s < d.rejoin_s_old <= old.length
    # the same path up to the departure: same start point and heading, same abscissae
    s = np.linspace(0.0, d.departure_s, 2001)
    a, b = old.evaluate(s), path.evaluate(s)
    assert np.max(np.hypot(a.x - b.x, a.y - b.y)) < 1e-6
    assert np.max(np.abs(wrap_angle(a.theta - b.theta))) < 1e-6
    # the same path again after the rejoin, shifted in abscissa
    s_old = np.linspace(d.rejoin_s_old, old.length, 2001)
    a, b = old.evaluate(s_old), path.evaluate(s_old - d.rejoin_s_old + d.rejoin_s_new)
    assert np.max(np.hypot(a.x - b.x, a.y - b.y)) < 1e-6
    assert path.length == pytest.approx(old.length - d.rejoin_s_old + d.rejoin_s_new)
    # G1 at the departure and at the rejoin (heading continuous along the samples)
    th = path.evaluate(np.linspace(0.0, path.length, 40_001)).theta
    assert np.max(np.abs(np.diff(th))) < PARAMS.max_curvature * path.length / 40_000 + 1e-9
    # the detour really moves away from the old path
    mid = path.evaluate(0.5 * (d.departure_s + d.rejoin_s_new))
    assert float(old.project(mid.x, mid.y).distance) > 0.2


def test_frame_coordinates_do_not_jump(corridor):
    """A dynamic frame at any abscissa of the kept parts, moved with remap_abscissa,
    gives the walker the same (l_x, l_y, theta~) on the new path."""
    _, plan, _, walker_s, new = corridor
    d = new.detour
    s_old = np.r_[np.linspace(0.0, d.departure_s, 50), np.linspace(d.rejoin_s_old, plan.path.length, 50)]
    s_new = remap_abscissa(plan.path, new.path, s_old)
    np.testing.assert_array_equal(s_new[:50], s_old[:50])  # identical before the detour
    p = plan.path.evaluate(s_old)
    x = p.x - 0.25 * np.sin(p.theta) + 0.05  # a walker off the path, a bit ahead
    y = p.y + 0.25 * np.cos(p.theta)
    th = p.theta + 0.2
    a = frame_coordinates(plan.path, s_old, x, y, th)
    b = frame_coordinates(new.path, s_new, x, y, th)
    for name in ("l_x", "l_y", "theta_tilde"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), atol=1e-6)


def test_switching_paths_in_closed_loop(corridor):
    """The attitude law (6.2) follows the old path; the person is seen 9 m ahead, the
    path is replaced and the frame abscissa remapped: l_y does not jump, the walker
    passes the person with clearance and rejoins the old path."""
    m, plan, person, _, _ = corridor
    dt, v = 0.007, 0.8
    law = AttitudeLaw(plan.path)
    x, y, th = np.array([3.2]), np.array([2.6]), np.array([math.radians(80)])
    state = law.init(1, Observation(0.0, x, y, th, np.array([v]), np.zeros(1)))
    switched = False
    l_y, poses = [], []
    for k in range(int(60.0 / dt)):
        obs = Observation(k * dt, x, y, th, np.array([v]), np.zeros(1))
        if not switched and state.s[0] >= 10.0:
            new = replan_around(plan, person, walker_s=float(state.s[0]), map=m)
            before = law.step(state, obs, dt)[1].signals["l_y"][0]
            law = AttitudeLaw(new.path)
            state = FrameState(remap_abscissa(plan.path, new.path, state.s))
            after = law.step(state, obs, dt)[1].signals["l_y"][0]
            assert after == pytest.approx(before, abs=1e-9)
            switched = True
        state, cmd = law.step(state, obs, dt)
        l_y.append(cmd.signals["l_y"][0])
        poses.append((x[0], y[0], th[0]))
        x, y, th = unicycle_step(x, y, th, np.array([v]), cmd.omega, dt)
        if state.s[0] >= law.path.length - 1e-6:
            break
    assert switched
    l_y = np.array(l_y)
    assert np.max(np.abs(np.diff(l_y))) < 5e-3  # no step anywhere, at 7 ms and 0.8 m/s
    poses = np.array(poses)
    clearance = World([*m.obstacle_polygons(), person]).clearance(GEOM, initial_state(poses))
    assert clearance.min() > 0.0
    assert np.hypot(poses[-1, 0] - 28.8, poses[-1, 1] - 7.3) < 0.3


def test_obstacle_away_from_the_path_changes_nothing(corridor):
    m, plan, _, walker_s, _ = corridor
    same = replan_around(plan, _person(14.3, 14.0), walker_s=walker_s, map=m)
    assert same.detour is None and same.path is plan.path


def test_replan_without_a_map():
    path = Path.clothoid_spline([[0.0, 0.0], [6.0, 0.5], [12.0, 0.0]], start_heading=0.0)
    p = path.evaluate(6.0)
    person = _person(float(p.x), float(p.y))
    new = replan_around(path, person, walker_s=1.0)
    assert new.detour is not None
    assert _clearance([person], new.path, 1.0).min() >= PARAMS.min_clearance - 1e-3
    end = new.path.evaluate(new.path.length)
    assert (float(end.x), float(end.y)) == pytest.approx((12.0, 0.0), abs=1e-6)


def test_replan_errors(corridor):
    m, plan, _, walker_s, _ = corridor
    p = plan.path.evaluate(walker_s + 0.5)
    with pytest.raises(PlanningError, match="obstacle: the obstacle is already within"):
        replan_around(plan, _person(float(p.x), float(p.y)), walker_s=walker_s, map=m)
    with pytest.raises(PlanningError, match="obstacle: the polygon is not simple .*self-intersecting"):
        replan_around(plan, [[0, 0], [1, 1], [1, 0], [0, 1.5]], walker_s=walker_s, map=m)
    with pytest.raises(PlanningError, match="obstacle: expected at least 3 distinct vertices"):
        replan_around(plan, [[0, 0], [1, 1]], walker_s=walker_s, map=m)
    with pytest.raises(PlanningError, match=r"walker_s: expected an abscissa in \[0, "):
        replan_around(plan, shapely.box(0, 0, 1, 1), walker_s=-3.0, map=m)
    # a person filling the corridor: no way around
    q = plan.path.evaluate(walker_s + 9.0)
    with pytest.raises(PlanningError, match="obstacle: "):
        replan_around(plan, _person(float(q.x), 7.3, radius=0.9), walker_s=walker_s, map=m)
