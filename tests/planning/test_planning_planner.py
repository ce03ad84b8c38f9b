"""The Planner (issue 11): it owns the caches that MapData used to hide, builds each
once (also under concurrent first queries), and the module-level functions are thin
wrappers that give the same plans.

Oracles: the plans of :func:`plan_path` and :func:`replan_around` (to the last bit),
object identity for what is cached, build counts, and weak references for what a
cache keeps alive.
"""

import dataclasses
import gc
import math
import threading
import weakref

import numpy as np
import pytest

from sharewalk.models import WalkerGeometry
from sharewalk.planning import (
    MapData,
    Planner,
    PlannerParams,
    PlanningError,
    load_bundled_map,
    parse_map,
    plan_path,
    planner_for,
    prepare,
    replan_around,
    roadmap,
)
from sharewalk.planning import planner as planner_module

QUERIES = [((3.2, 2.5, math.radians(80)), "hall"), ((28.8, 7.3, math.pi), "restrooms"),
           ((14.3, 1.2, math.pi / 2), (9.0, 14.0))]


def _same(a, b):
    ja, jb = a.to_json(), b.to_json()
    ja.pop("planning_time_s")
    jb.pop("planning_time_s")
    return ja == jb


def _room():
    return parse_map({"name": "room", "boundary": {"polygon": [[0, 0], [10, 0], [10, 6], [0, 6]]},
                      "obstacles": [{"name": "box", "polygon": [[4, 2], [6, 2], [6, 4], [4, 4]]}],
                      "places": {"a": [1, 3], "b": [9, 3]}})


def test_map_data_is_plain_data():
    m = load_bundled_map("lab")
    assert [f.name for f in dataclasses.fields(MapData)] == [
        "name", "places", "obstacles", "obstacle_names", "boundary", "description", "source"]
    assert set(vars(m)) == {f.name for f in dataclasses.fields(MapData)}
    assert not hasattr(m, "cached")
    assert all(not p.flags.writeable for p in m.obstacles)


@pytest.mark.parametrize(("start", "goal"), QUERIES)
def test_planner_plans_what_plan_path_plans(start, goal):
    m = load_bundled_map("department")
    assert _same(Planner(m).plan(start, goal), plan_path(m, start, goal))


def test_planner_with_other_parameters_matches_plan_path():
    m = load_bundled_map("lab")
    params = PlannerParams(preferred_clearance=0.3, max_curvature=1.5)
    geometry = WalkerGeometry(footprint_radius=0.35)
    planner = Planner(m, params, geometry)
    assert planner.inflation == pytest.approx(0.35 + 0.15)
    assert _same(planner.plan((1.2, 1.2, 0.0), "corner_ne"),
                 plan_path(m, (1.2, 1.2, 0.0), "corner_ne", params=params, geometry=geometry))


def test_planner_replans_what_replan_around_replans():
    m = load_bundled_map("department")
    planner = Planner(m)
    plan = planner.plan((3.2, 2.5, math.radians(80)), "entrance")
    p = plan.path.evaluate(19.0)
    a = np.linspace(0.0, 2 * math.pi, 13)[:-1]
    cx, cy = float(p.x - 0.3 * np.sin(p.theta)), float(p.y + 0.3 * np.cos(p.theta))  # beside the path
    person = np.column_stack([cx + 0.3 * np.cos(a), cy + 0.3 * np.sin(a)])
    new = planner.replan_around(plan, person, walker_s=10.0)
    assert new.detour is not None
    assert _same(new, replan_around(plan, person, walker_s=10.0, map=m))


def test_caches_are_built_lazily_once_and_owned_by_the_planner():
    m = _room()
    planner = Planner(m)
    assert planner._cache._values == {}  # nothing is built before it is needed
    planner.plan((1.0, 3.0, 0.0), "b")
    space, field, blocked = planner.free_space, planner.distance_field, planner.blocked
    planner.plan((9.0, 3.0, math.pi), "a")
    assert planner.free_space is space and planner.distance_field is field and planner.blocked is blocked
    other = Planner(m)
    assert other.distance_field is not field  # each planner owns its caches
    assert planner.with_options() is planner
    wider = planner.with_options(geometry=WalkerGeometry(footprint_radius=0.3))
    assert wider.distance_field is field and wider.free_space is not space  # shared, per inflation
    assert wider.free_space.inflation == pytest.approx(0.45)


def test_module_functions_share_one_cache_per_map():
    m = _room()
    assert prepare(m).free_space is planner_for(m).free_space
    plan_path(m, (1.0, 3.0, 0.0), "b")
    assert planner_for(m).distance_field is planner_for(m, PlannerParams(preferred_clearance=0.3)).distance_field
    assert planner_for(_room()).distance_field is not planner_for(m).distance_field  # keyed by the map object


def test_the_shared_cache_does_not_keep_the_map_alive():
    m = _room()
    plan_path(m, (1.0, 3.0, 0.0), "b")
    ref = weakref.ref(m)
    n = len(planner_module._SHARED)
    del m
    gc.collect()
    assert ref() is None
    assert len(planner_module._SHARED) <= n - 1  # (other tests' maps may be collected too)


def test_concurrent_first_queries_build_each_cache_once(monkeypatch):
    builds = {"roadmap": 0, "field": 0}
    real_space, real_field = roadmap.FreeSpace.build.__func__, roadmap.DistanceField.build.__func__

    def count_space(cls, *args, **kwargs):
        builds["roadmap"] += 1
        return real_space(cls, *args, **kwargs)

    def count_field(cls, *args, **kwargs):
        builds["field"] += 1
        return real_field(cls, *args, **kwargs)

    monkeypatch.setattr(roadmap.FreeSpace, "build", classmethod(count_space))
    monkeypatch.setattr(roadmap.DistanceField, "build", classmethod(count_field))
    planner = Planner(load_bundled_map("department"))
    start, goal = QUERIES[0]
    plans, errors = [], []
    barrier = threading.Barrier(4)

    def query():
        try:
            barrier.wait()
            plans.append(planner.plan(start, goal))
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=query) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert builds == {"roadmap": 1, "field": 1}
    assert len(plans) == 4 and all(_same(p, plans[0]) for p in plans)


def test_planner_queries_and_errors():
    m = _room()
    planner = Planner(m)
    assert planner.obstacle_at(5.0, 3.0) == 0 and planner.obstacle_at(1.0, 1.0) is None
    assert planner.nearest_obstacle(5.0, 1.5) == ("obstacles[0] 'box'", pytest.approx(0.5))
    assert planner.nearest_obstacle(0.2, 3.0) == ("boundary", pytest.approx(0.2))
    assert planner.inside_boundary(1.0, 1.0) and not planner.inside_boundary(11.0, 1.0)
    with pytest.raises(PlanningError, match=r"^places\.c: unknown place 'c'"):
        planner.plan((1.0, 3.0, 0.0), "c")
    with pytest.raises(PlanningError, match=r"^start: \(5, 3\) is inside obstacles\[0\] 'box'"):
        planner.plan((5.0, 3.0, 0.0), "b")
    assert "Planner(MapData(name='room'" in repr(planner)
