"""Group scenario files (chapter 9): parsing, every bad input named by its key path, the
plan, the batch of stacked groups and the example files."""

import copy
import math
from pathlib import Path as FsPath

import numpy as np
import pytest

import sharewalk
from sharewalk.group.scenario import (
    MAX_WALKERS,
    GroupScenario,
    is_group_scenario,
    load_group_scenario,
    parse_group_scenario,
    simulate_group_scenario,
)
from sharewalk.sim.scenario import ScenarioError

ROOT = FsPath(__file__).resolve().parents[2]
GROUP_EXAMPLES = sorted((ROOT / "scenarios" / "group").glob("*.toml"))

#: Two walkers in open space, a short run (about 40 steps).
BASE = {
    "sim": {"dt_s": 0.05, "duration_s": 2.0, "seed": 3},
    "group": {"waypoints": [[6.0, 0.0], [10.0, 0.0]], "cohesion": {"d1_m": 1.0, "d2_m": 3.0}},
    "walkers": [{"pose": [0.0, 0.6, 0.0], "user": "cooperative"},
                {"pose": [0.0, -0.6, 10.0], "user": "uncooperative", "speed_mps": 0.8}],
}
BOX = [[[3.0, -3.0], [4.0, -3.0], [4.0, -2.0], [3.0, -2.0]]]


def data(**changes):
    """``BASE`` with ``section__key=value`` changes (``walkers__1__pose=...``; ``None`` deletes)."""
    d = copy.deepcopy(BASE)
    for path, value in changes.items():
        parts = [int(p) if p.isdigit() else p for p in path.split("__")]
        node = d
        for p in parts[:-1]:
            node = node.setdefault(p, {}) if isinstance(node, dict) else node[p]
        if value is None:
            del node[parts[-1]]
        else:
            node[parts[-1]] = value
    return d


def problems_of(d):
    with pytest.raises(ScenarioError) as info:
        parse_group_scenario(d, source="g.toml")
    return dict(info.value.problems), str(info.value)


def test_a_valid_group_scenario_builds_its_objects():
    sc = parse_group_scenario(data(sim__batch=2), source="g.toml")
    assert isinstance(sc, GroupScenario)
    assert sc.group_size == 2 and sc.batch == 2 and sc.seed == 3
    assert sc.poses.shape == (4, 3)
    assert sc.poses[1, 2] == pytest.approx(math.radians(10.0))
    np.testing.assert_array_equal(sc.poses[:2], sc.poses[2:])
    assert sc.users.models == ("cooperative", "uncooperative") * 2
    np.testing.assert_array_equal(sc.users.speeds, [1.0, 0.8, 1.0, 0.8])
    assert sc.controller.cohesion.d1 == 1.0 and sc.controller.cohesion.d2 == 3.0
    assert sc.controller.field is None and sc.world is None
    assert sc.settings.dt == 0.05 and sc.source == "g.toml"
    np.testing.assert_array_equal(sc.controller.waypoints, [[6.0, 0.0], [10.0, 0.0]])
    assert sc.route.length > 9.0


def test_the_keys_of_every_table_reach_the_objects():
    sc = parse_group_scenario(data(controller={"strategy": "social_force", "theta1_deg": 4.0, "kappa": 2.0},
                                   forces={"u0_obs": 2.0, "vortex": False, "obstacle_range_m": 2.0},
                                   user={"max_turn_rate_dps": 30.0, "speed_gain": 2.0},
                                   group__communication_range_m=5.0, group__consensus_iterations=3,
                                   map={"obstacles": BOX}))
    c = sc.controller
    assert c.params.theta1 == pytest.approx(math.radians(4.0)) and c.params.kappa == 2.0
    assert c.forces.u0_obs == 2.0 and c.forces.vortex is False
    assert c.field is not None and c.field.range_m == 2.0 and sc.world is not None
    assert sc.users.params.max_turn_rate == pytest.approx(math.radians(30.0))
    assert c.options.communication_range == 5.0 and c.options.consensus_iterations == 3


def test_is_group_scenario():
    assert is_group_scenario(BASE)
    assert is_group_scenario({"group": {}})
    assert not is_group_scenario({"path": {}, "vehicle": {}})
    assert not is_group_scenario([1])


BAD = [
    ({"sim__dt_s": -1.0}, "sim.dt_s"),
    ({"sim__bogus": 1}, "sim.bogus"),
    ({"sim__batch": 0}, "sim.batch"),
    ({"sim__batch": MAX_WALKERS}, "sim.batch"),
    ({"sim__log_every": 1, "sim__duration_s": 10_000.0, "sim__dt_s": 0.005}, "sim.log_every"),
    ({"walkers": []}, "walkers"),
    ({"walkers": None}, "walkers"),
    ({"walkers": {"pose": [0, 0, 0]}}, "walkers"),
    ({"walkers__0__pose": [0.0, 0.0]}, "walkers[0].pose"),
    ({"walkers__0__pose": [0.0, math.nan, 0.0]}, "walkers[0].pose"),
    ({"walkers__0__pose": None}, "walkers[0].pose"),
    ({"walkers__1__pose": [0.3, 0.4, 0.0]}, "walkers[1].pose"),
    ({"walkers__0__user": "lazy"}, "walkers[0].user"),
    ({"walkers__1__user": None}, "walkers[1].user"),
    ({"walkers__0__speed_mps": -1.0}, "walkers[0].speed_mps"),
    ({"walkers__0__speed_mps": True}, "walkers[0].speed_mps"),
    ({"walkers__1__colour": "red"}, "walkers[1].colour"),
    ({"map": {"obstacles": [[[-1.0, 0.0], [1.0, 0.0], [1.0, 1.0], [-1.0, 1.0]]]}}, "walkers[0].pose"),
    ({"map": {"obstacles": [[[0, 0], [1, 1], [0, 1], [1, 0]]]}}, "map.obstacles"),
    ({"map": {"name": "mars"}}, "map.name"),
    ({"map": {"name": "department"}}, "walkers[0].pose"),  # (0, 0.6) is outside its boundary
    ({"map": {"file": "missing.toml"}}, "map.file"),
    ({"map": {"wall": 1}}, "map.wall"),
    ({"group": None}, "group"),
    ({"group__waypoints": [[1.0, 2.0, 3.0]]}, "group.waypoints"),
    ({"group__waypoints": [[math.inf, 0.0]]}, "group.waypoints"),
    ({"group__waypoints": []}, "group.waypoints"),
    ({"group__plan_to": "room_a"}, "group"),
    ({"group__waypoints": None}, "group"),
    ({"group__waypoints": None, "group__plan_to": "room_a"}, "group.plan_to"),  # no map
    ({"group__waypoints": None, "group__plan_to": [1.0]}, "group.plan_to"),
    ({"group__cohesion": 3}, "group.cohesion"),
    ({"group__cohesion__d1_m": 5.0}, "group.cohesion.d2_m"),
    ({"group__cohesion__radius_m": 5.0}, "group.cohesion.radius_m"),
    ({"group__communication_range_m": -1.0}, "group.communication_range_m"),
    ({"group__speed": 1}, "group.speed"),
    ({"controller": {"strategy": "braking"}}, "controller.strategy"),
    ({"controller": {"theta1_deg": 20.0}}, "controller.theta2_deg"),
    ({"controller": {"kappa": "x"}}, "controller.kappa"),
    ({"controller": {"law": "x"}}, "controller.law"),
    ({"forces": {"r_obs_m": 0.0}}, "forces.r_obs_m"),
    ({"forces": {"extra": 1}}, "forces.extra"),
    ({"forces": 1}, "forces"),
    ({"user": {"model": "drift"}}, "user.model"),
    ({"user": {"speed_gain": 0.0}}, "user.speed_gain"),
    ({"vehicle": {"model": "braked"}}, "vehicle"),
    ({"path": {"waypoints": [[0, 0], [1, 0]]}}, "path"),
    ({"faults": {}}, "faults"),
    ({"foo": {}}, "foo"),
]


@pytest.mark.parametrize(("changes", "key"), BAD, ids=[k + ":" + ",".join(c) for c, k in BAD])
def test_every_bad_input_names_its_key(changes, key):
    found, text = problems_of(data(**changes))
    assert key in found, found
    assert "g.toml" in text and key in text


def test_every_problem_is_reported_at_once():
    found, _ = problems_of(data(sim__dt_s=0.0, walkers__0__user="x", group__goal_radius_m=-1.0,
                                controller={"kappa": -1.0}, vehicle={}))
    assert {"sim.dt_s", "walkers[0].user", "group.goal_radius_m", "controller.kappa", "vehicle"} <= set(found)


def test_plan_to_failures_carry_the_planners_message():
    d = data(map={"name": "department"}, walkers=[{"pose": [27.5, 7.3, 180.0], "user": "cooperative"}],
             group={"plan_to": "nowhere"})
    found, _ = problems_of(d)
    assert "nowhere" in found["group.plan_to"]


def test_a_file_names_itself_and_its_key(tmp_path):
    f = tmp_path / "crowd.toml"
    f.write_text('[group]\nwaypoints = [[1, 0]]\n[[walkers]]\npose = [0, 0]\nuser = "cooperative"\n')
    with pytest.raises(ScenarioError, match=r"crowd.toml(.|\n)*walkers\[0\]\.pose"):
        load_group_scenario(f)
    f.write_text("[group\n")
    with pytest.raises(ScenarioError, match="invalid TOML"):
        load_group_scenario(f)
    with pytest.raises(ScenarioError, match="cannot read"):
        load_group_scenario(tmp_path / "missing.toml")


def test_the_map_file_is_relative_to_the_scenario(tmp_path):
    src = ROOT / "scenarios"
    maps = sorted(src.glob("**/*map*.toml")) + sorted((ROOT / "src" / "sharewalk" / "data").glob("**/lab*.toml"))
    if not maps:
        pytest.skip("no map file to copy")
    (tmp_path / "m.toml").write_text(maps[0].read_text())
    sub = tmp_path / "s.toml"
    sub.write_text('[map]\nfile = "m.toml"\n[group]\nwaypoints = [[1, 0]]\n[[walkers]]\npose = [0, 0, 0]\n'
                   'user = "cooperative"\n')
    try:
        sc = load_group_scenario(sub)
    except ScenarioError as exc:  # the pose may be off this map's floor, but the map was found
        assert "map.file" not in dict(exc.problems)
    else:
        assert sc.map_data is not None


def test_the_lazy_names_of_the_package():
    assert sharewalk.GroupScenario is GroupScenario
    assert sharewalk.parse_group_scenario is parse_group_scenario
    assert sharewalk.load_group_scenario is load_group_scenario
    assert sharewalk.simulate_group_scenario is simulate_group_scenario
    assert "group" in dir(sharewalk) or sharewalk.group is not None


# ---------------------------------------------------------------- runs
def test_stacked_groups_run_identically_and_deterministically():
    sc = parse_group_scenario(data(sim__duration_s=1.5, map={"obstacles": BOX}))
    r = simulate_group_scenario(sc, batch=2, seed=9)
    assert r.info["seed"] == 9 and r.info["batch"] == 2
    assert r.metrics["groups"] == 2 and r.metrics["group_size"] == 2
    for key, col in r.log.items():
        assert col.shape[1] == 4, key
        np.testing.assert_array_equal(col[:, :2], col[:, 2:], err_msg=key)
    again = simulate_group_scenario(sc, batch=2, seed=9)
    for key, col in r.log.items():
        np.testing.assert_array_equal(col, again.log[key], err_msg=key)
    assert simulate_group_scenario(sc).info["seed"] == 3


def test_a_batch_override_too_large_is_refused():
    sc = parse_group_scenario(data())
    with pytest.raises(ScenarioError, match="sim.batch"):
        simulate_group_scenario(sc, batch=MAX_WALKERS)


@pytest.mark.slow
def test_plan_to_uses_the_planners_waypoints_and_path():
    from sharewalk.planning import load_bundled_map, plan_path

    walkers = [{"pose": [27.5, 7.3, 180.0], "user": "cooperative"}, {"pose": [28.5, 6.7, 180.0], "user": "cooperative"}]
    d = {"sim": {"duration_s": 1.0, "dt_s": 0.05}, "map": {"name": "department"}, "walkers": walkers,
         "group": {"plan_to": [9.8, 7.3]}}
    sc = parse_group_scenario(d)
    plan = plan_path(load_bundled_map("department"), start=(28.0, 7.0, math.pi), goal=(9.8, 7.3))
    np.testing.assert_allclose(sc.controller.waypoints, plan.waypoints[1:])
    assert sc.route.length == pytest.approx(plan.path.length)
    r = simulate_group_scenario(sc)
    assert r.path is sc.route and r.world is sc.world


@pytest.mark.slow
@pytest.mark.parametrize("path", GROUP_EXAMPLES, ids=lambda p: p.stem)
def test_example_group_scenarios_run(path):
    sc = load_group_scenario(path)
    short = sc.replace(settings=sc.settings.__class__(dt=sc.settings.dt, duration=2.0))
    r = simulate_group_scenario(short)
    assert r.metrics["duration_s"] > 0 and r.metrics["collisions"] == 0


def test_there_are_group_examples():
    assert {p.stem for p in GROUP_EXAMPLES} >= {"group_corridor", "group_single"}
