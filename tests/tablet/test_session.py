"""The session behind the tablet page (ACANTO workflow, thesis §1 and §7.6): a
destination plans a path (§3.3) from the walker's pose and starts the scenario's
strategy on the runtime; stop releases; arrival and unplannable paths are announced."""

from __future__ import annotations

import math

import pytest
from tablet_helpers import make_session, wait_for

from sharewalk.errors import InputError
from sharewalk.tablet.session import START_POSES_DEG, display_name, open_page


def announcements(session):
    return [e for e in session.events_since(0) if e["type"] == "announce"]


def test_display_names_are_plain_words():
    assert display_name("room_a") == "Room A"
    assert display_name("corner_nw") == "Corner NW"
    assert display_name("restrooms") == "Restrooms"


def test_open_page_moves_the_walker_to_the_chosen_map():
    map_data, scenario = open_page("department", None)
    assert map_data.name == "department"
    x, y, theta_deg = START_POSES_DEG["department"]
    assert scenario.pose == pytest.approx((x, y, math.radians(theta_deg)))
    assert scenario.strategy == "braking_haptic"  # the bundled tablet scenario's (§5.4)
    assert scenario.controller_for is not None


def test_open_page_keeps_the_scenario_pose_on_its_own_map():
    map_data, scenario = open_page(None, None)
    assert map_data.name == "lab"
    assert scenario.pose[:2] == (1.0, 1.0)


def test_open_page_names_a_bad_map_and_a_bad_scenario(tmp_path):
    with pytest.raises(InputError, match="--map.*'atlantis'"):
        open_page("atlantis", None)
    bad = tmp_path / "bad.toml"
    bad.write_text('[vehicle]\nmodel = "hovercraft"\n[path]\nplan_to = "middle"\n[controller]\nstrategy = "none"\n'
                   '[user]\nmodel = "straight"\n[map]\nname = "lab"\n', encoding="utf-8")
    with pytest.raises(InputError, match="bad.toml.*vehicle.model"):
        open_page(None, str(bad))
    with pytest.raises(InputError, match="--scenario.*missing.toml"):
        open_page(None, str(tmp_path / "missing.toml"))


def test_open_page_on_a_map_file_plans_a_first_path_it_can(walled_map):
    map_data, scenario = open_page(str(walled_map), None)
    # the farthest place, the walled-in vault, cannot be reached: the first path goes elsewhere
    end = scenario.path.evaluate(scenario.path.length)
    assert math.hypot(float(end.x) - 5.0, float(end.y) - 3.0) > 1.0


@pytest.mark.slow
def test_go_guides_the_walker_to_the_place_and_announces_arrival():
    session = make_session(speed=6.0)
    places = session.map.places
    result = session.go("middle")
    assert result["ok"] and result["path"]["place"] == "middle"
    assert wait_for(lambda: session.snapshot()[1]["phase"] in ("arrived", "failed"), timeout=30)
    state = session.snapshot()[1]
    assert state["phase"] == "arrived", announcements(session)
    assert math.hypot(state["x"] - places["middle"][0], state["y"] - places["middle"][1]) < 1.0
    texts = [a["text"] for a in announcements(session)]
    assert texts[0].startswith("Going to Middle")
    assert texts[-1] == "You have arrived at Middle."
    assert state["counts"]["bracelet"] + state["counts"]["brake"] > 0  # the guidance of §5.4 acted
    # the next destination is planned from where the walker now stands
    plan, turn = session.plan_turn("home")  # behind the person, past table 1: they turn first
    assert plan.waypoints[0] == pytest.approx([state["x"], state["y"]], abs=0.05)
    assert abs(turn) >= math.radians(45)
    assert session.go("home")["text"].startswith(("Going to Home", "First turn"))
    session.close()


@pytest.mark.slow
def test_stop_releases_the_walker_at_once_and_a_new_destination_replaces_the_old():
    session = make_session("department", speed=5.0)
    assert session.go("lab")["ok"]
    assert wait_for(lambda: session.snapshot()[1]["s_m"] > 0.3, timeout=20)
    run = session._run
    session.go("restrooms")  # while walking: the first run is stopped, then the new one starts
    assert run.stop.is_set() and not run.thread.is_alive()
    assert session.current_path()["place"] == "restrooms"
    assert wait_for(lambda: session.snapshot()[1]["s_m"] > 0.2, timeout=20)
    reply = session.stop()
    assert reply["ok"] and session.guidance.io.released
    state = session.snapshot()[1]
    assert state["phase"] == "stopped" and state["authority"] == "user" and state["brake"] == 0
    assert session._run.thread is not None and not session._run.thread.is_alive()
    assert announcements(session)[-1]["text"].startswith("Stopped. The walker is released")
    session.close()


def test_a_path_that_cannot_be_planned_is_announced_and_leaves_the_walker_released(walled_map):
    session = make_session(str(walled_map))
    result = session.go("vault")
    assert not result["ok"]
    assert result["text"].startswith("Sorry, I cannot find a safe way to Vault from here.")
    assert "No passage wide enough" in result["text"] and "unreachable" in result["detail"]
    assert session.snapshot()[1]["phase"] == "failed"
    assert announcements(session)[-1]["level"] == "error"
    unknown = session.go("atlantis")
    assert not unknown["ok"] and "no place called atlantis" in unknown["text"]
    session.close()


def test_ticks_become_state_and_events_without_blocking():
    session = make_session()

    class Tick:  # the runtime's Tick fields the session reads
        def __init__(self, t_s, brake, bracelet, authority, x=2.0):
            self.t_s, self.x, self.y, self.theta, self.v, self.omega = t_s, x, 1.5, 0.1, 0.8, 0.0
            self.authority, self.s_m, self.l_y_m, self.arrived = authority, 1.0, 0.05, False
            self.actuators, self.signals = {"brake": brake, "bracelet": bracelet}, {}

    calls = []
    session.add_listener(lambda: calls.append(1))
    seq0 = session.last_seq
    session.on_tick(Tick(0.0, 0.0, 1.0, 0.0))
    session.on_tick(Tick(0.007, -1.0, 1.0, 1.0))
    session.on_tick(Tick(0.014, 0.0, 0.0, 0.0, x=float("nan")))
    kinds = [(e["kind"], e["value"]) for e in session.events_since(seq0)]
    assert kinds == [("bracelet", 1), ("authority", "robot"), ("brake", -1), ("authority", "user"),
                     ("brake", 0), ("bracelet", 0)]
    version, state = session.snapshot()
    assert len(calls) == 3 and state["x"] == 0.0  # a NaN never reaches the page
    assert state["counts"] == {"brake": 1, "bracelet": 1, "authority": 2, "motor": 0}
    assert session.events_since(session.last_seq) == []
    session.close()


# ---------------------------------------------------------------- review of issue 19
def test_the_walker_runs_at_the_scenarios_period(tmp_path):
    """The runtime's period is the scenario's dt (here 20 ms), as `sharewalk drive`'s."""
    import dataclasses
    import threading

    from sharewalk.tablet.session import RuntimeGuidance

    map_data, sc = open_page(None, None)
    sc = sc.replace(settings=dataclasses.replace(sc.settings, dt=0.02))
    guidance = RuntimeGuidance(sc)
    assert guidance.params.period_s == 0.02
    stop, ticks = threading.Event(), []

    def on_tick(tick):
        ticks.append(tick)
        if len(ticks) == 3:
            stop.set()
    report = guidance.guide(sc.path, sc.controller, stop, on_tick, 4.0)
    assert report.period_s == 0.02 and report.reason == "stopped"
    assert ticks[1].t_s - ticks[0].t_s == pytest.approx(0.02)


def test_stop_releases_at_once_while_a_go_is_planning():
    """Stop pressed while a Go plans (the command lock held): the walker is released at
    once, the stop is answered without waiting, and that Go does not start its run."""
    import threading
    import time

    session = make_session()
    real, planning = session.plan_turn, threading.Event()

    def slow(place):
        planning.set()
        time.sleep(0.25)
        return real(place)
    session.plan_turn = slow
    results = []
    go = threading.Thread(target=lambda: results.append(session.go("corner_ne")))
    go.start()
    assert planning.wait(5.0)
    began = time.monotonic()
    reply = session.stop()
    took = time.monotonic() - began
    go.join(5.0)
    assert reply["ok"] and took < 0.15 and session.guidance.io.released
    assert not results[0]["ok"] and session._run is None and session.snapshot()[1]["phase"] == "stopped"
    session.close()


def test_a_release_during_a_run_goes_through_its_runtime():
    """guidance.release while the runtime runs (a stop, a join that timed out): the
    runtime is marked released, so its period in progress writes nothing more."""
    import threading

    from sharewalk.tablet.session import RuntimeGuidance

    map_data, sc = open_page(None, None)
    guidance = RuntimeGuidance(sc)
    stop, seen = threading.Event(), []

    def on_tick(tick):
        seen.append(guidance.current)
        if len(seen) == 5:
            guidance.release("test")
    report = guidance.guide(sc.path, sc.controller, stop, on_tick, 4.0)
    assert report.reason == "test" and report.fault is None and seen[0].released
    assert guidance.current is None and guidance.io.writes == 5
