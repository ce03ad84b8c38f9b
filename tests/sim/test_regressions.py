"""Inputs found in review that once crashed, misled or broke a guarantee."""

import copy

import numpy as np
import pytest

import sharewalk
from sharewalk.sim.scenario import ScenarioError, parse_scenario

BASE = {
    "sim": {"duration_s": 5.0, "seed": 1},
    "path": {"waypoints": [[0, 0], [10, 0]]},
    "vehicle": {"model": "unicycle", "pose": [0.0, 0.2, 0.0]},
    "user": {"model": "drift"},
    "controller": {"strategy": "path_following"},
}


def scenario(**sections):
    d = copy.deepcopy(BASE)
    for name, values in sections.items():
        d.setdefault(name, {}).update(values)
    return d


def test_closed_path_starts_at_its_start_and_is_not_completed_at_once():
    sc = parse_scenario(scenario(path={"waypoints": [[0, 0], [5, 0], [5, 5], [0, 5], [0, 0]]},
                                 vehicle={"pose": [0.0, 0.0, 0.0]}, user={"model": "straight"}))
    r = sharewalk.simulate(sc)
    assert r.log["s"][0, 0] == pytest.approx(0.0, abs=1e-6)
    assert r.log["ctrl.s"][0, 0] == pytest.approx(0.0, abs=1e-6)
    assert r.metrics["duration_s"] == pytest.approx(5.0, abs=0.01)  # still walking the loop


@pytest.mark.parametrize("heading", [float("nan"), float("inf")])
def test_non_finite_numbers_are_rejected_with_the_key(heading):
    with pytest.raises(ScenarioError, match="path.start_heading_deg"):
        parse_scenario(scenario(path={"waypoints": [[0, 0], [4, 1], [8, 0]], "start_heading_deg": heading}))
    with pytest.raises(ScenarioError, match="controller.kappa"):
        parse_scenario(scenario(controller={"kappa": heading}))


def test_start_at_the_path_end_is_an_input_error():
    """Issue 10, defect 4: a walker that cannot take a step is not a perfect run."""
    with pytest.raises(ScenarioError, match="vehicle.pose: .*past the end of the path"):
        parse_scenario(scenario(vehicle={"pose": [10.0, 0.0, 0.0]}))
    with pytest.raises(ScenarioError, match="vehicle.pose"):
        parse_scenario(scenario(vehicle={"pose": [10_000.0, 3.0, 0.0]}))  # 10 km away, beyond the end


def test_start_inside_an_obstacle_is_an_input_error():
    d = scenario(map={"obstacles": [[[-1, -1], [1, -1], [1, 1], [-1, 1]]]})
    with pytest.raises(ScenarioError, match="vehicle.pose: .*overlaps an obstacle"):
        parse_scenario(d)


def test_a_still_walker_never_turns_under_law_6_2():
    """With the controller's v one step old, the plant still applies omega = c v of the
    current step: v = 0 gives omega = 0 exactly (§6.4)."""
    d = scenario(user={"model": "straight", "speed": {"profile": "stop_and_go", "mean_mps": 1.0,
                                                      "stops": [[1.0, 1.0], [2.5, 0.5]]}},
                 vehicle={"pose": [0.0, 0.5, 0.3]})
    w = sharewalk.simulate(parse_scenario(d)).walker(0)
    still = w["v"] == 0
    assert still.sum() > 100 and np.all(w["omega"][still] == 0.0)


@pytest.mark.parametrize("sections, key", [
    ({"sim": {"duration_s": 1e9}}, "sim.duration_s"),
    ({"path": {"waypoints": [[0, 0], [10, 0]], "spacing_m": 1e-9}}, "path.spacing_m"),
    ({"path": {"waypoints": [[0, 0], [1e12, 0]]}}, "path.waypoints"),
    ({"sim": {"actuation_delay_s": 0.001}}, "sim.actuation_delay_s"),
    ({"path": {"waypoints": [[0, 0], [5, 0], [5, 1e-5]]}}, "path.waypoints"),
])
def test_resource_and_precision_limits_are_input_errors(sections, key):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(scenario(**sections))
    assert any(k == key for k, _ in info.value.problems), info.value.problems


def test_batch_override_is_bounded(monkeypatch):
    sc = parse_scenario(scenario(sim={"duration_s": 600.0}))
    # a million walkers within a 1 GiB budget: the working arrays (sim.batch; or the log,
    # sim.duration_s) cannot fit. (On a large machine they now can: the log of a batch run
    # is decimated and the metrics take O(B) memory; the budget makes the test the same
    # on every machine.)
    monkeypatch.setattr(sharewalk.sim.loop, "default_memory_budget", lambda: 1024**3)
    with pytest.raises(ScenarioError, match=r"sim\.(duration_s|batch)"):
        sharewalk.simulate(sc, batch=10**6)
