"""Re-planning around predicted people (issue 21, thesis §3.3): conflicts with the
time-aware margin, the detour in closed loop (no contact, G1 joints, no jump of the
strategy's errors), the people's metrics of the single-walker loop, and bad input."""

import numpy as np
import pytest

from sharewalk.cli import main
from sharewalk.control import AttitudeLaw
from sharewalk.geometry import Path
from sharewalk.models import UnicycleWalker, WalkerGeometry
from sharewalk.people import ScriptedPeople, ScriptedPerson
from sharewalk.planning.reactive import ReactiveReplanner, ReplanningParams
from sharewalk.sim import SimSettings, simulate_walkers
from sharewalk.users import ConstantSpeed, SimulatedUser, StraightSteering

PATH = Path.from_waypoints([(0, 0), (20, 0)])
GEOM = WalkerGeometry()


def replanner(**params):
    return ReactiveReplanner(ReplanningParams(enabled=True, **params), lambda p: AttitudeLaw(p), geometry=GEOM)


def run(crowd, rp=None, duration=25.0):
    user = SimulatedUser(PATH, ConstantSpeed(mean=1.0), StraightSteering())
    return simulate_walkers(PATH, UnicycleWalker(), user, AttitudeLaw(PATH), np.array([[0.0, 0.0, 0.0]]),
                            SimSettings(duration=duration), crowd=crowd, replanner=rp)


#: A person crossing the path at x = 10.5 m, timed to meet the walker (1 m/s from x = 0).
CROSSING = ScriptedPeople([ScriptedPerson("constant", (10.5, -5.0), (0.0, 0.5))])


@pytest.fixture(scope="module")
def crossing_runs():
    return run(CROSSING), run(CROSSING, replanner())


@pytest.mark.slow
def test_replanning_avoids_the_crossing_person_the_old_path_would_hit(crossing_runs):
    off, on = crossing_runs
    assert off.metrics["pedestrian_collisions"] == 1  # the original path meets the person
    assert off.metrics["min_pedestrian_distance_m"] < GEOM.footprint_radius + 0.25
    assert on.metrics["pedestrian_collisions"] == 0
    assert on.metrics["min_pedestrian_distance_m"] > GEOM.footprint_radius + 0.25 + 0.3  # the margin kept
    assert on.metrics["replans"] >= 1 and on.metrics["waits"] == 0
    assert on.metrics["added_length_m"] == pytest.approx(on.path.length - PATH.length, rel=1e-12)
    assert on.metrics["completed"]


@pytest.mark.slow
def test_the_new_path_joins_the_old_one_with_continuous_heading(crossing_runs):
    _, on = crossing_runs
    events = [e for e in on.info["replan_events"] if e["kind"] == "replan"]
    new = events[0]["path"]
    s = np.linspace(0.0, new.length, 20001)
    x, y, th = new.pose(s)
    turn = np.abs(np.diff(np.unwrap(th)))
    assert turn.max() < 0.01  # G1: no corner anywhere (5 mm of arc between samples)
    ahead = s <= events[0]["s"] + 0.5  # the detour leaves the old path ahead of the walker
    np.testing.assert_allclose(y[ahead], 0.0, atol=1e-9)
    np.testing.assert_allclose(x[ahead], s[ahead], atol=1e-9)


@pytest.mark.slow
def test_the_strategys_lateral_error_does_not_jump_at_the_switch(crossing_runs):
    _, on = crossing_runs
    l_y = on.log["ctrl.l_y"][:, 0]
    assert np.max(np.abs(np.diff(l_y))) < 5e-3  # 7 ms at 1 m/s: a jump would be centimetres
    t = on.log["t"][:, 0]
    for e in on.info["replan_events"]:
        k = int(np.searchsorted(t, e["t"]))
        assert abs(l_y[k] - l_y[k - 1]) < 1e-3


def test_a_conflict_needs_the_time_aware_clearance_exactly():
    """A person standing on the walker's predicted position tau = 1.2 s ahead conflicts
    when closer than R_footprint + r_person + margin + growth tau, not at it."""
    rp = replanner(margin=0.3, margin_growth=0.1)
    taus = np.arange(13) * 0.4
    walker = rp.walker_centres(PATH, 0.0, 1.0, taus)
    need = rp.clearance_needed(taus)
    assert need[3] == pytest.approx(GEOM.footprint_radius + 0.25 + 0.3 + 0.1 * 1.2)
    for offset, expected in ((need[3] - 1e-9, True), (need[3], False)):
        predicted = np.full((1, 13, 2), 50.0)
        predicted[0, 3] = walker[3] + [0.0, offset]
        found = rp.conflicts(predicted, taus, PATH, 0.0, 1.0)
        assert (found is not None) == expected
        if expected:
            assert found[0].tolist() == [0] and found[1:] == (3, 3)


def test_nobody_near_the_path_means_no_check_finds_a_conflict():
    far = ScriptedPeople([ScriptedPerson("constant", (10.0, 8.0), (0.0, 0.0))])
    r = run(far, replanner(), duration=6.0)
    assert r.metrics["replans"] == 0 and r.metrics["waits"] == 0
    assert r.metrics["replan_checks"] == 11  # every 0.5 s from 0.5 s (two observations needed) to 5.5 s


def test_the_people_metrics_of_the_loop():
    """A person standing 1.5 m beside the path: the closest approach of the footprint
    centre is 1.5 m, no contact, one encounter (within 3 m)."""
    still = ScriptedPeople([ScriptedPerson("constant", (5.0, 1.5), (0.0, 0.0))])
    r = run(still, duration=10.0)
    assert r.metrics["min_pedestrian_distance_m"] == pytest.approx(1.5, abs=1e-3)
    assert r.metrics["pedestrian_collisions"] == 0 and r.metrics["pedestrian_encounters"] == 1
    assert r.info["people"]["x"].shape == (len(r.log["t"]), 1, 1)


def test_replanning_needs_one_walker_and_people():
    user = SimulatedUser(PATH, ConstantSpeed(mean=1.0), StraightSteering())
    with pytest.raises(ValueError, match="batch 1"):
        simulate_walkers(PATH, UnicycleWalker(), user, AttitudeLaw(PATH), np.zeros((2, 3)), SimSettings(duration=1.0),
                         crowd=CROSSING, replanner=replanner())


BASE = """
[sim]
duration_s = 2.0
{batch}
[path]
waypoints = [[0, 0], [20, 0]]
[vehicle]
model = "unicycle"
pose = [0.0, 0.0, 0.0]
[user]
model = "straight"
[controller]
strategy = "path_following"
{people}
[replanning]
{replanning}
"""
PERSON = "[[obstacles_moving]]\nstart = [10.5, -5.0]\nvelocity_mps = [0.0, 0.45]\n"


@pytest.mark.parametrize("replanning, people, batch, key", [
    ('enabled = true\npredictor = "kalman"', PERSON, "", "replanning.predictor"),
    ("enabled = true\nmargin_m = -1.0", PERSON, "", "replanning.margin_m"),
    ("enabled = true\nhorizon_s = 0", PERSON, "", "replanning.horizon_s"),
    ("enabled = true\nperiod = 0.5", PERSON, "", "replanning.period"),
    ("enabled = true", "", "", "replanning.enabled"),
    ("enabled = true", PERSON, "batch = 2", "sim.batch"),
])
def test_bad_replanning_input_exits_2_naming_the_key(tmp_path, capsys, replanning, people, batch, key):
    f = tmp_path / "s.toml"
    f.write_text(BASE.format(replanning=replanning, people=people, batch=batch))
    assert main(["run", str(f), "--json"]) == 2
    err = capsys.readouterr().err
    assert key in err and "s.toml" in err


def _diff_drive_run(rp, duration=6.0):
    from sharewalk.models import DiffDriveWalker

    walker = DiffDriveWalker()
    user = SimulatedUser(PATH, ConstantSpeed(mean=1.0), StraightSteering())
    standing = ScriptedPeople([ScriptedPerson("constant", (2.2, 0.0), (0.0, 0.0))])
    return simulate_walkers(PATH, walker, user, AttitudeLaw(PATH), np.array([[0.0, 0.0, 0.0]]),
                            SimSettings(duration=duration), crowd=standing, replanner=rp)


def test_a_walker_that_can_stop_its_user_waits_when_no_detour_is_safe():
    """A person standing on the path 2.2 m ahead: at the first check (0.5 s) they are
    already within the clearance, no detour can start, and the diff-drive walker's motors
    hold it (wheels at 0) while the person stays; without re-planning it walks into them."""
    off = _diff_drive_run(None)
    on = _diff_drive_run(replanner())
    assert off.metrics["pedestrian_collisions"] == 1
    assert on.metrics["pedestrian_collisions"] == 0
    assert on.metrics["waits"] >= 10 and on.metrics["replans"] == 0
    assert on.metrics["wait_time_s"] == pytest.approx(6.0 - 0.5, abs=0.02)
    assert np.abs(on.log["v"][-50:, 0]).max() < 1e-3  # stopped
    assert UnicycleWalker().hold_command(1) is None  # a walker without drive motors cannot hold its user
    assert run(CROSSING, replanner(), duration=2.0).metrics["wait_time_s"] is None
