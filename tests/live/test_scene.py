"""The run's log as Foxglove messages, without a server: device events and signals."""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest
from live_client import Descriptors

from sharewalk.live.scene import LiveRun, device_events


def test_device_events_and_non_finite_signals():
    """Brake and bracelet onsets and releases, motors, the authority; NaN sent as null."""
    t = np.arange(6, dtype=float)[:, None] * 0.1
    log = {"t": t, "active": np.ones((6, 1)), "x": t.copy(), "y": np.zeros((6, 1)), "theta": np.zeros((6, 1)),
           "act.brake": np.array([[0], [1], [1], [0], [-1], [-1]], dtype=float),
           "act.bracelet": np.array([[0], [0], [-1], [-1], [0], [0]], dtype=float),
           "authority": np.array([[0], [0], [0], [0], [1], [1]], dtype=float),
           "l_y": np.array([[0.1], [np.nan], [0.0], [0.0], [0.0], [0.0]])}
    events = device_events(log, log["active"] > 0.5)
    assert [(e.row, e.text) for e in events] == [
        (1, "brake: left wheel"), (2, "bracelet: turn right"), (3, "brake released"), (4, "brake: right wheel"),
        (4, "bracelets off"), (4, "robot takes the authority")]

    class _Result:
        has_log, info, world = True, {}, None

    r = _Result()
    r.log = log
    run = LiveRun(r)
    assert json.loads(run.signals_json(1))["walkers"][0]["l_y_m"] is None
    assert json.loads(run.signals_json(0))["walkers"][0]["l_y_m"] == 0.1


@pytest.mark.slow
def test_single_run_pedestrians_one_per_walker_window():
    """A single run with [[obstacles_moving]] (replanning_crossing.toml without its
    re-planner, 2 walkers): the people of each walker (its own window of a replayed crowd) are drawn as
    ``person/<walker>/<person>`` at the logged position."""
    from sharewalk.sim.scenario import parse_scenario, read_scenario_file, simulate

    data = read_scenario_file("scenarios/replanning_crossing.toml")
    data["sim"]["duration_s"] = 2.0
    data.pop("replanning", None)
    scenario = parse_scenario(data, source="replanning_crossing.toml")
    result = simulate(scenario, batch=2)
    run = LiveRun(result, scenario)
    px, py = result.info["people"]["x"], result.info["people"]["y"]
    k = run.rows - 1
    from foxglove.messages import SceneUpdate

    schema = Descriptors(base64.b64encode(SceneUpdate.get_schema().data).decode())
    update = schema.decode(run.scene_update(k).encode(), "foxglove.SceneUpdate")
    people = {e["id"]: e for e in update["entities"] if e["id"].startswith("person/")}
    assert set(people) == {"person/0/0", "person/1/0"}
    for i in range(2):
        centre = people[f"person/{i}/0"]["cylinders"][0]["pose"]["position"]
        assert (centre.get("x", 0.0), centre.get("y", 0.0)) == pytest.approx((px[k, i, 0], py[k, i, 0]))
