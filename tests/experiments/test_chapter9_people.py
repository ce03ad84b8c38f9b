"""Chapter-9 experiments with moving people: the shapes of the limit cycle (Fig 9.11),
the scripted humans of §9.8.3 (Figs 9.25-9.30) and the replay of real recordings. The
runs are ``slow`` and small (the replay with 5 windows per recording)."""

import math

import pytest

from sharewalk.errors import InputError
from sharewalk.experiments import EXPERIMENTS
from sharewalk.experiments.base import build_options
from sharewalk.experiments.chapter9_people import (
    CROSSING_COLUMNS,
    REPLAY_COLUMNS,
    SCENARIOS,
    SHAPES_COLUMNS,
    ReplayOptions,
    limit_cycle_shapes,
    pedestrian_crossing,
    pedestrian_replay,
    pedestrians_dir,
)
from sharewalk.group.params import LimitCycleParams


def test_registered_with_options():
    for name in ("limit-cycle-shapes", "pedestrian-crossing", "pedestrian-replay"):
        assert isinstance(EXPERIMENTS[name].defaults()["limit_cycle"], LimitCycleParams)
    opts = build_options(EXPERIMENTS["pedestrian-replay"], {"replay": {"data_dir": "/x"}, "limit_cycle": {"w3": 2}})
    assert opts["replay"].data_dir == "/x" and opts["limit_cycle"].w3 == 2


def test_missing_pedestrian_folder_is_an_input_error(tmp_path, monkeypatch):
    missing = tmp_path / "nowhere"
    with pytest.raises(InputError, match="nowhere"):
        pedestrians_dir(ReplayOptions(data_dir=str(missing)))
    monkeypatch.setenv("SHAREWALK_PEDESTRIANS", str(missing))
    with pytest.raises(InputError, match="nowhere"):
        pedestrians_dir(ReplayOptions())


@pytest.fixture(scope="module")
def shapes():
    return limit_cycle_shapes(runs=1, seed=0)


@pytest.mark.slow
def test_limit_cycle_shapes_table_and_claims(shapes):
    assert shapes.columns == SHAPES_COLUMNS
    assert [r["shape"] for r in shapes.rows][:3] == ["circle", "ellipse", "oval"]
    for row in shapes.rows[:3]:
        assert row["min_distance_m"] > 0.65  # no contact with the obstacle
        assert row["time_to_goal_s"] is not None
    claims = shapes.summary["claims"]
    assert set(claims) == {"ellipse_and_oval_start_earlier", "oval_farther_in_last_part"}
    assert all(isinstance(c["reproduced"], bool) for c in claims.values())
    assert isinstance(shapes.summary["reproduced"], bool)


@pytest.fixture(scope="module")
def crossing():
    return pedestrian_crossing(runs=1, seed=0)


@pytest.mark.slow
def test_walkers_never_collide_with_scripted_people(crossing):
    """The issue's test: "Walkers never collide with scripted people in pedestrian-crossing"."""
    assert crossing.columns == CROSSING_COLUMNS
    on = [r for r in crossing.rows if r["limit_cycles"] == "on"]
    assert {r["scenario"] for r in on} == set(SCENARIOS)
    for row in on:
        assert row["pedestrian_collisions"] == 0, row["scenario"]
        assert row["walker_collisions"] == 0, row["scenario"]
        assert row["min_distance_to_people_m"] > 0.65, row["scenario"]
    assert crossing.summary["claims"]["no_collision_with_scripted_people"]["reproduced"] is True


@pytest.mark.slow
def test_crossings_pass_behind(crossing):
    """§9.8.3, Figs 9.28-9.30: crossing people are passed behind (f3 of (9.19))."""
    for name in ("crossing single", "crossing pair"):
        row = next(r for r in crossing.rows if r["scenario"] == name and r["limit_cycles"] == "on")
        assert row["passed_behind_fraction"] == 1.0, row


@pytest.mark.slow
def test_crossing_claims_are_booleans(crossing):
    claims = crossing.summary["claims"]
    assert all(isinstance(c["reproduced"], bool) for c in claims.values())
    assert all(math.isfinite(r["time_to_goal_s"]) for r in crossing.rows if r["limit_cycles"] == "on")


@pytest.mark.slow
def test_replay_runs_and_reports_numbers():
    out = pedestrian_replay(runs=5, seed=0)
    assert out.columns == REPLAY_COLUMNS
    assert {(r["recording"], r["limit_cycles"]) for r in out.rows} == {
        (n, s) for n in ("eth", "zara01", "univ") for s in ("on", "off")}
    for row in out.rows:
        assert row["windows"] == 5
        assert 0.0 <= row["collision_rate"] <= 1.0
        assert row["min_distance_min_m"] is not None and row["min_distance_min_m"] >= 0.0
        assert 0.0 <= row["goal_reached"] <= 1.0
    assert all(isinstance(c["reproduced"], bool) for c in out.summary["claims"].values())
    for name in ("eth", "zara01", "univ"):
        route = out.summary["routes"][name]
        length = math.dist(route["start_m"], route["goal_m"])
        assert 12.0 <= length <= 16.0
