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
    assert {p.stem for p in GROUP_EXAMPLES} >= {"group_corridor", "group_single", "group_pedestrians_scripted",
                                                 "group_pedestrians_replay"}


# ---------------------------------------------------------------- moving people, limit cycles
from sharewalk.group.scenario import CombinedCrowd, group_parameter_groups  # noqa: E402
from sharewalk.people import ReactivePeople, ReplayedPeople, ScriptedPeople  # noqa: E402

PEOPLE_METRICS = ("min_pedestrian_distance_m", "pedestrian_collisions", "pedestrian_encounters",
                  "passed_behind_fraction")
MOVING = [{"start": [8.0, 0.3], "velocity_mps": [-1.0, 0.0]},
          {"start": [4.0, -3.0], "velocity_mps": [0.0, 1.0], "mode": "back_and_forth", "period_s": 3.0},
          {"start": [5.0, 3.0], "velocity_mps": [0.0, -1.0], "mode": "crossing", "t_start_s": 1.0, "t_end_s": 5.0}]


def write_people(folder, rows=None, name="people.txt"):
    """A four-column file: two people crossing the route, every 0.4 s (6 frames at 15 fps)."""
    if rows is None:
        rows = [f"{6 * k}\t{p}\t{3.0 + 2 * p}\t{-4.0 + 0.5 * k}" for p in (1, 2) for k in range(10)]
        rows += [f"{6 * k}\t3\t20.0\t{0.4 * k}" for k in range(5, 10)]  # arrives at 2 s
    path = folder / name
    path.write_text("\n".join(rows) + "\n")
    return path


def with_people(folder, **pedestrians):
    write_people(folder)
    return data(pedestrians={"file": "people.txt", **pedestrians})


def test_obstacles_moving_become_scripted_people():
    sc = parse_group_scenario(data(obstacles_moving=MOVING))
    crowd = sc.crowd
    assert isinstance(crowd, ScriptedPeople) and crowd.size == 3
    kinds = [p.kind for p in crowd.people]
    assert kinds == ["constant", "back_and_forth", "crossing"]
    assert crowd.people[1].period_s == 3.0
    assert (crowd.people[2].t_start_s, crowd.people[2].t_end_s) == (1.0, 5.0)
    at0 = crowd.observe(crowd.init(1))
    np.testing.assert_allclose(at0[0, 0], [8.0, 0.3, -1.0, 0.0])
    assert np.isnan(at0[0, 2]).all()  # not crossing yet
    assert parse_group_scenario(data()).crowd is None


def test_a_crossing_person_without_times_is_always_there():
    sc = parse_group_scenario(data(obstacles_moving=[{"start": [1.0, 2.0], "velocity_mps": [0.0, 0.0],
                                                      "mode": "crossing"}]))
    p = sc.crowd.people[0]
    assert p.t_start_s == 0.0 and p.t_end_s == math.inf


MOVING_BAD = [
    ({"obstacles_moving": {"start": [0, 0]}}, "obstacles_moving"),
    ({"obstacles_moving": [{"velocity_mps": [1.0, 0.0]}]}, "obstacles_moving[0].start"),
    ({"obstacles_moving": [MOVING[0], {"start": [1.0], "velocity_mps": [1.0, 0.0]}]}, "obstacles_moving[1].start"),
    ({"obstacles_moving": [{"start": [1.0, 0.0]}]}, "obstacles_moving[0].velocity_mps"),
    ({"obstacles_moving": [MOVING[0], MOVING[1], {"start": [1.0, 0.0], "velocity_mps": [math.nan, 0.0]}]},
     "obstacles_moving[2].velocity_mps"),
    ({"obstacles_moving": [{"start": [1.0, 0.0], "velocity_mps": [20.0, 0.0]}]}, "obstacles_moving[0].velocity_mps"),
    ({"obstacles_moving": [{**MOVING[0], "mode": "zigzag"}]}, "obstacles_moving[0].mode"),
    ({"obstacles_moving": [{**MOVING[1], "period_s": None}]}, "obstacles_moving[0].period_s"),
    ({"obstacles_moving": [{**MOVING[1], "period_s": 0.0}]}, "obstacles_moving[0].period_s"),
    ({"obstacles_moving": [{**MOVING[0], "period_s": 2.0}]}, "obstacles_moving[0].period_s"),
    ({"obstacles_moving": [{**MOVING[1], "t_end_s": 2.0}]}, "obstacles_moving[0].t_end_s"),
    ({"obstacles_moving": [{**MOVING[2], "t_end_s": 0.5}]}, "obstacles_moving[0].t_end_s"),
    ({"obstacles_moving": [{**MOVING[2], "t_start_s": "soon"}]}, "obstacles_moving[0].t_start_s"),
    ({"obstacles_moving": [{**MOVING[0], "speed": 1.0}]}, "obstacles_moving[0].speed"),
    ({"limit_cycle": {"shape": "square"}}, "limit_cycle.shape"),
    ({"limit_cycle": {"b1_m": -1.0}}, "limit_cycle.b1_m"),
    ({"limit_cycle": {"f_min": 3.0}}, "limit_cycle.f_min"),
    ({"limit_cycle": {"x_c_m": -3.0}}, "limit_cycle.x_c_m"),
    ({"limit_cycle": {"radius_m": 1.0}}, "limit_cycle.radius_m"),
    ({"limit_cycle": 1}, "limit_cycle"),
    ({"pedestrians": {"format": "obsmat"}}, "pedestrians.file"),
    ({"pedestrians": {"file": 3}}, "pedestrians.file"),
    ({"pedestrians": {"file": "missing.txt"}}, "pedestrians.file"),
    ({"pedestrians": 1}, "pedestrians"),
]


@pytest.mark.parametrize(("changes", "key"), MOVING_BAD, ids=[k for _, k in MOVING_BAD])
def test_every_bad_people_or_limit_cycle_key_is_named(changes, key):
    d = data()
    d.update(changes)
    found, text = problems_of(d)
    assert key in found, found
    assert "g.toml" in text


def test_the_limit_cycle_keys_reach_the_controller():
    keys = {"enabled": False, "shape": "ellipse", "b1_m": 3.0, "b2_m": 2.0, "nu": 0.2, "x_c_m": -0.5, "f_max": 3.0,
            "f_min": 0.5, "feedback_gain": 2.0, "w1": 0.5, "w2": 0.7, "w3": 4.0, "v_bar_mps": 0.4,
            "theta_deg": 20.0, "alpha0_deg": 5.0}
    lc = parse_group_scenario(data(limit_cycle=keys)).controller.limit_cycle
    assert (lc.enabled, lc.shape, lc.b1, lc.b2, lc.nu, lc.x_c) == (False, "ellipse", 3.0, 2.0, 0.2, -0.5)
    assert (lc.f_max, lc.f_min, lc.feedback_gain, lc.w1, lc.w2, lc.w3, lc.v_bar) == (3.0, 0.5, 2.0, 0.5, 0.7, 4.0,
                                                                                     0.4)
    assert lc.theta == pytest.approx(math.radians(20.0)) and lc.alpha0 == pytest.approx(math.radians(5.0))
    assert parse_group_scenario(data()).controller.limit_cycle.shape == "oval"
    assert ("limit_cycle", "", type(lc)) in group_parameter_groups()


def test_pedestrians_replay_a_recording_relative_to_the_scenario(tmp_path):
    d = with_people(tmp_path, time_offset_s=0.4, transform={"x_m": 1.0, "y_m": 2.0, "theta_deg": 90.0},
                    format="four_column", frame_rate_hz=15.0)
    sc = parse_group_scenario(d, source=str(tmp_path / "g.toml"))
    crowd = sc.crowd
    assert isinstance(crowd, ReplayedPeople) and crowd.size == 3
    np.testing.assert_allclose(crowd.window_starts_s, [0.4])
    first = crowd.observe(crowd.init(1))[0]
    # ped 1 at frame 6: (5.0, -3.5) rotated by 90 deg -> (3.5, 5.0), then + (1, 2)
    np.testing.assert_allclose(first[0, :2], [4.5, 7.0], atol=1e-12)
    np.testing.assert_allclose(first[0, 2:], [-1.25, 0.0], atol=1e-12)  # 0.5 m per 0.4 s along y -> -x


def test_stacked_groups_replay_their_own_windows(tmp_path):
    d = with_people(tmp_path, window_step_s=0.8)
    d["sim"]["batch"] = 2
    sc = parse_group_scenario(d, source=str(tmp_path / "g.toml"))
    np.testing.assert_allclose(sc.crowd.window_starts_s, [0.0, 0.8])  # default start: the first annotation
    again = parse_group_scenario(with_people(tmp_path, max_people=1) | {"sim": {"batch": 3, "duration_s": 1.2}},
                                 source=str(tmp_path / "g.toml"))
    np.testing.assert_allclose(again.crowd.window_starts_s, [0.0, 1.2, 2.4])  # default step: the duration
    assert again.crowd.size == 1
    assert len(again.crowd_for(5).window_starts_s) == 5


def test_reactive_pedestrians_start_where_the_recording_is(tmp_path):
    d = with_people(tmp_path, reactive=True, time_offset_s=0.4)
    crowd = parse_group_scenario(d, source=str(tmp_path / "g.toml")).crowd
    assert isinstance(crowd, ReactivePeople) and crowd.size == 2  # ped 3 is not there yet
    np.testing.assert_allclose(crowd.starts, [[5.0, -3.5], [7.0, -3.5]])
    np.testing.assert_allclose(crowd.goals, [[5.0, 0.5], [7.0, 0.5]])
    np.testing.assert_allclose(crowd.speeds, [1.25, 1.25])
    one = parse_group_scenario(with_people(tmp_path, reactive=True, max_people=1), source=str(tmp_path / "g.toml"))
    assert one.crowd.size == 1


def test_a_homography_maps_pixels_relative_to_the_scenario(tmp_path):
    (tmp_path / "H.txt").write_text("0 2 0\n2 0 0\n0 0 1\n")  # (row, col) -> (2 col, 2 row)
    sc = parse_group_scenario(with_people(tmp_path, homography="H.txt"), source=str(tmp_path / "g.toml"))
    first = sc.crowd.observe(sc.crowd.init(1))[0]
    np.testing.assert_allclose(first[0, :2], [-8.0, 10.0])


def test_scripted_and_recorded_people_are_combined(tmp_path):
    d = with_people(tmp_path)
    d["obstacles_moving"] = MOVING
    sc = parse_group_scenario(d, source=str(tmp_path / "g.toml"))
    assert isinstance(sc.crowd, CombinedCrowd) and sc.crowd.size == 3 + 3
    state = sc.crowd.init(1)
    obs = sc.crowd.observe(state)
    assert obs.shape == (1, 6, 4)
    np.testing.assert_allclose(obs[0, 0], [8.0, 0.3, -1.0, 0.0])
    state = sc.crowd.step(state, 0.0, 0.4, sc.poses[:, :2], 2)
    np.testing.assert_allclose(sc.crowd.observe(state)[0, 0, :2], [7.6, 0.3])


PEDESTRIANS_BAD = [
    ({"format": "csv"}, "pedestrians.format"),
    ({"frame_rate_hz": 0.0}, "pedestrians.frame_rate_hz"),
    ({"time_offset_s": "start"}, "pedestrians.time_offset_s"),
    ({"time_offset_s": 100.0}, "pedestrians.time_offset_s"),
    ({"window_step_s": -1.0}, "pedestrians.window_step_s"),
    ({"reactive": "yes"}, "pedestrians.reactive"),
    ({"reactive": True, "window_step_s": 3.0}, "pedestrians.window_step_s"),
    ({"max_people": 0}, "pedestrians.max_people"),
    ({"max_people": 1.5}, "pedestrians.max_people"),
    ({"transform": [1.0, 2.0]}, "pedestrians.transform"),
    ({"transform": {"x_m": math.nan}}, "pedestrians.transform.x_m"),
    ({"transform": {"z_m": 1.0}}, "pedestrians.transform.z_m"),
    ({"homography": 3}, "pedestrians.homography"),
    ({"homography": "missing_H.txt"}, "pedestrians.homography"),
    ({"speed": 1.0}, "pedestrians.speed"),
]


@pytest.mark.parametrize(("changes", "key"), PEDESTRIANS_BAD, ids=[k + ":" + ",".join(c) for c, k in PEDESTRIANS_BAD])
def test_every_bad_pedestrians_key_is_named(tmp_path, changes, key):
    with pytest.raises(ScenarioError) as info:
        parse_group_scenario(with_people(tmp_path, **changes), source=str(tmp_path / "g.toml"))
    found = dict(info.value.problems)
    assert key in found, found


MALFORMED = [
    (["0 1 3.0 -4.0", "6 1 3.0"], "line 2", "expected 4 columns"),
    (["0 1 3.0 -4.0", "6 1 nan -3.5"], "line 2", "finite"),
    (["0 1 3.0 -4.0", "6 1 3.0 -3.5", "6 1 3.1 -3.4"], "line 3", "one row per (frame, ped_id)"),
    (["0 1 3.0 -4.0 0.0"], "line 1", "expected 8 columns"),
    (["0 1 3.0 x"], "line 1", "'x'"),
    ([], "", "empty file"),
]


@pytest.mark.parametrize(("rows", "line", "what"), MALFORMED, ids=[w for _, _, w in MALFORMED])
def test_a_malformed_pedestrian_file_names_itself_and_its_line(tmp_path, rows, line, what):
    write_people(tmp_path, rows, name="bad.txt")
    with pytest.raises(ScenarioError) as info:
        parse_group_scenario(data(pedestrians={"file": "bad.txt"}), source=str(tmp_path / "g.toml"))
    text = str(info.value)
    assert "pedestrians.file" in dict(info.value.problems)
    assert "bad.txt" in text and line in text and what in text and "g.toml" in text


def test_people_reach_the_run_and_its_metrics(tmp_path):
    d = data(obstacles_moving=MOVING[:1], sim__duration_s=1.0)
    r = simulate_group_scenario(parse_group_scenario(d))
    assert set(PEOPLE_METRICS) <= set(r.metrics)
    assert r.metrics["min_pedestrian_distance_m"] < 8.0
    assert r.info["people"]["x"].shape[1:] == (1, 1)
    assert "min_pedestrian_distance_m" not in simulate_group_scenario(parse_group_scenario(
        data(sim__duration_s=0.2))).metrics


def test_a_batch_override_rebuilds_the_replayed_windows(tmp_path):
    d = with_people(tmp_path, window_step_s=0.4)
    d["sim"]["duration_s"] = 0.4
    sc = parse_group_scenario(d, source=str(tmp_path / "g.toml"))
    r = simulate_group_scenario(sc, batch=3)
    assert r.metrics["groups"] == 3
    x = r.info["people"]["x"]
    assert x.shape[1] == 3
    np.testing.assert_allclose(x[0, :, 0], [3.0 + 2, 3.0 + 2, 3.0 + 2])  # ped 1 stays at x = 5 in every window
    np.testing.assert_allclose(r.info["people"]["y"][0, :, 0], [-4.0, -3.5, -3.0])
