"""Issue 13 part 6: thresholds that adapt to free space (§5.6 future work) for the braking,
haptic and combined strategies."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sharewalk._params import ParameterError
from sharewalk.control import Observation
from sharewalk.control.approach import TanhApproach
from sharewalk.control.guidance import (
    BrakingGuidance,
    BrakingHapticGuidance,
    BrakingHapticParams,
    BrakingParams,
    HapticGuidance,
    HapticParams,
    adaptive_threshold_scale,
)
from sharewalk.control.hybrid import sharp_switch
from sharewalk.geometry import Path
from sharewalk.models import BrakedWalker
from sharewalk.sim import SimSettings, simulate_walkers
from sharewalk.users import DriftSteering, OscillatingSpeed, SimulatedUser

D = math.radians
K = 0.5
MARGIN = 0.35


def _path(clearance=None):
    path = Path.from_waypoints([[0, 7.5], [6, 8.5], [12, 6.5], [18, 8], [24, 7.5], [40, 7.5]])
    if clearance is not None:
        s = np.linspace(0.0, path.length, 200)
        path.set_clearance(s, clearance(s))
    return path


FLOOR = D(10)


def _theta(c, outer, floor=FLOOR):
    return min(max(0.5 * math.pi * math.tanh(K * (c - MARGIN)), floor), outer)


# ------------------------------------------------------------ the thresholds exactly
@pytest.mark.parametrize("c", [0.0, 0.2, 0.35, 0.5, 0.7, 1.0, 1.3, 2.0, 10.0, math.inf])
def test_braking_thresholds_at_given_clearances(c):
    path = _path()
    path.set_clearance([0.0, path.length], [c, c] if math.isfinite(c) else [0.0, 0.0])
    if not math.isfinite(c):
        path.set_clearance(None)  # no profile: +inf everywhere
    g = BrakingGuidance(path, BrakingParams(theta_q1=D(20), theta_q2=D(40), adaptive_thresholds=True))
    th = g.thresholds(np.array([3.0]))
    outer = _theta(c, D(40))
    r = adaptive_threshold_scale(np.array([c]), D(40), margin=MARGIN, k=K, floor=D(10))[0]
    assert th["theta_q2"][0] == pytest.approx(outer, rel=1e-14)
    assert r == pytest.approx(outer / D(40), rel=1e-14)
    assert th["theta_q2"][0] == r * D(40) and th["theta_q1"][0] == r * D(20)
    assert th["epsilon"][0] == r * D(30)


def test_clip_bounds_and_critical_distance():
    approach = TanhApproach(k=K)
    floor, outer = D(10), D(40)
    # below the margin (and a little above) the floor holds
    c = np.array([0.0, 0.1, MARGIN, MARGIN + 0.1])
    r = adaptive_threshold_scale(c, outer, margin=MARGIN, k=K, floor=floor)
    assert np.all(r == floor / outer)
    # open space: exactly the configured thresholds (no widening)
    r = adaptive_threshold_scale(np.array([5.0, 100.0, np.inf]), outer, margin=MARGIN, k=K, floor=floor)
    assert np.all(r == 1.0)
    # in between l_o(theta_q2(s)) = c - margin
    for c in (0.6, 0.8, 1.0, 1.2):
        theta = float(adaptive_threshold_scale(np.array([c]), outer, margin=MARGIN, k=K, floor=floor)[0]) * outer
        assert D(10) < theta < outer
        assert approach.critical_distance(theta) == pytest.approx(c - MARGIN, rel=1e-9)
    # the upper clip: l_o of the configured threshold is within c - margin
    assert approach.critical_distance(outer) <= 5.0 - MARGIN


def test_nan_clearance_counts_as_none():
    r = adaptive_threshold_scale(np.array([np.nan, 0.0]), D(40), margin=MARGIN, k=K, floor=D(10))
    assert np.all(np.isfinite(r)) and r[0] == r[1] == 0.25


def test_haptic_pair_scales_with_its_own_outer_threshold():
    path = _path(lambda s: np.full_like(s, 0.9))
    g = HapticGuidance(path, HapticParams(haptic_theta_q1=D(20), haptic_theta_q2=D(30), adaptive_thresholds=True))
    th = g.thresholds(np.array([1.0, 2.0]))
    outer = _theta(0.9, D(30))
    r = adaptive_threshold_scale(np.array([0.9]), D(30), margin=MARGIN, k=K, floor=D(10))[0]
    assert th["haptic_theta_q2"] == pytest.approx(outer, rel=1e-14)
    assert np.all(th["haptic_theta_q1"] == r * D(20)) and np.all(th["haptic_theta_q2"] == r * D(30))


def test_combined_takes_the_scale_of_its_brake_pair():
    path = _path(lambda s: np.full_like(s, 0.9))
    g = BrakingHapticGuidance(path, BrakingHapticParams(adaptive_thresholds=True))
    th = g.thresholds(np.array([1.0]))
    r = adaptive_threshold_scale(np.array([0.9]), D(40), margin=MARGIN, k=K, floor=D(10))[0]
    assert th["theta_q2"][0] == r * D(40) and th["haptic_theta_q2"][0] == r * D(30)
    assert th["theta_q1"][0] == r * D(20) and th["haptic_theta_q1"][0] == r * D(20)


def test_floor_validation():
    with pytest.raises(ParameterError, match="adaptive_floor"):
        BrakingParams(theta_q1=D(2), theta_q2=D(8), adaptive_thresholds=True)
    BrakingParams(theta_q1=D(2), theta_q2=D(8))  # off: the floor does not matter
    with pytest.raises(ParameterError, match="adaptive_floor"):
        HapticParams(haptic_theta_q1=D(3), haptic_theta_q2=D(6), adaptive_thresholds=True, adaptive_floor=D(7))
    with pytest.raises(ParameterError):
        BrakingParams(lateral_margin=-0.1)


# ------------------------------------------------------------ orderings of §5.4
@st.composite
def combined_params(draw):
    gap = st.floats(min_value=0.01, max_value=20.0)
    h1 = draw(st.floats(min_value=0.5, max_value=30.0))
    q1 = h1 + draw(st.one_of(st.just(0.0), gap))          # theta_q1 >= theta_q1^h
    h2 = q1 + draw(gap)                                    # theta_q2^h > theta_q1 (>= theta_q1^h)
    q2 = h2 + draw(gap)                                    # theta_q2 > theta_q2^h
    eps = draw(st.one_of(st.none(), st.floats(min_value=0.01, max_value=0.99).map(lambda u: q1 + u * (h2 - q1))))
    floor = draw(st.floats(min_value=0.1, max_value=min(q2, 89.0)))
    return BrakingHapticParams(theta_q1=D(q1), theta_q2=D(q2), haptic_theta_q1=D(h1), haptic_theta_q2=D(h2),
                               epsilon_q=None if eps is None else D(eps), adaptive_thresholds=True,
                               adaptive_floor=D(floor),
                               lateral_margin=draw(st.floats(min_value=0.0, max_value=1.0)),
                               approach_gain=draw(st.floats(min_value=0.05, max_value=5.0)))


@settings(max_examples=200, deadline=None)
@given(combined_params(), st.lists(st.one_of(st.floats(min_value=0.0, max_value=20.0), st.just(math.inf)),
                                   min_size=2, max_size=30))
def test_combined_orderings_hold_at_every_clearance(params, clearances):
    path = _path()
    c = np.asarray(clearances)
    s = np.linspace(0.0, path.length, len(c))
    finite = np.isfinite(c)
    path.set_clearance(s, np.where(finite, c, 1e6))
    th = BrakingHapticGuidance(path, params).thresholds(s)
    assert all(np.all(np.isfinite(v)) for v in th.values())
    assert np.all(th["theta_q2"] > th["theta_q1"])
    assert np.all(th["haptic_theta_q2"] > th["haptic_theta_q1"])
    assert np.all(th["theta_q2"] > th["haptic_theta_q2"])
    assert np.all(th["theta_q1"] >= th["haptic_theta_q1"])
    assert np.all(th["haptic_theta_q2"] > th["theta_q1"])
    assert np.all((th["theta_q1"] < th["epsilon"]) & (th["epsilon"] < th["haptic_theta_q2"]))
    # never wider than configured, never below the floor (to rounding)
    assert np.all(th["theta_q2"] <= params.theta_q2)
    assert np.all(th["theta_q2"] >= params.adaptive_floor * (1 - 1e-15))


# ------------------------------------------------------------ off: nothing changes
def _sim(controller, path, batch=4, duration=20.0, delay=0.1):
    user = SimulatedUser(path, OscillatingSpeed(), DriftSteering())
    return simulate_walkers(path, BrakedWalker(), user, controller, np.tile((1.3, 8.0, 0.0), (batch, 1)),
                            SimSettings(duration=duration, actuation_delay=delay), seed=5)


CASES = [
    (BrakingGuidance, BrakingParams, {}),
    (BrakingGuidance, BrakingParams, {"delay_compensation": 0.1}),
    (HapticGuidance, HapticParams, {}),
    (BrakingHapticGuidance, BrakingHapticParams, {"delay_compensation": 0.1, "delay_prediction": "literal"}),
]


@pytest.mark.parametrize(("cls", "params", "kw"), CASES)
def test_off_gives_identical_runs(cls, params, kw):
    """Off (the default), a clearance profile changes nothing; on, a path without a profile
    (open space) gives the fixed strategy bit for bit."""
    plain = _sim(cls(_path(), params(**kw)), _path())
    annotated = _path(lambda s: 0.2 + 0.0 * s)
    off = _sim(cls(annotated, params(**kw)), annotated)
    open_space = _sim(cls(_path(), params(adaptive_thresholds=True, **kw)), _path())
    for other in (off, open_space):
        assert plain.log.keys() == other.log.keys()
        for key in plain.log:
            np.testing.assert_array_equal(np.asarray(plain.log[key]), np.asarray(other.log[key]), err_msg=key)


def test_off_step_uses_the_configured_thresholds():
    path = _path(lambda s: np.zeros_like(s))
    g = BrakingGuidance(path, BrakingParams())
    th = g.thresholds(np.array([1.0, 2.0]))
    p = g.params
    assert th == {"theta_q1": p.theta_q1, "theta_q2": p.theta_q2, "epsilon": p.epsilon}
    assert g.threshold_scale(np.array([1.0])) is None


@pytest.mark.parametrize(("cls", "params", "kw"), CASES)
def test_adaptive_runs_have_no_nan_and_brake_more_where_narrow(cls, params, kw):
    narrow = _path(lambda s: np.where((s > 8.0) & (s < 20.0), 0.4, 3.0))
    fixed = _sim(cls(narrow, params(**kw)), narrow)
    adaptive = _sim(cls(narrow, params(adaptive_thresholds=True, **kw)), narrow)
    for key, value in adaptive.log.items():
        a = np.asarray(value)
        if a.dtype.kind == "f":
            assert not np.any(np.isnan(a)), key
    key = "act.brake" if cls is not HapticGuidance else "act.bracelet"
    assert np.mean(np.asarray(adaptive.log[key]) != 0) >= np.mean(np.asarray(fixed.log[key]) != 0)


def test_a_step_switches_at_the_scaled_threshold():
    """One step by hand: at clearance 0.9 m the brakes act from theta_q2(s), not theta_q2."""
    path = Path.line((0.0, 0.0), (10.0, 0.0))
    path.set_clearance([0.0, 10.0], [0.9, 0.9])
    g = BrakingGuidance(path, BrakingParams(theta_q1=D(20), theta_q2=D(40), adaptive_thresholds=True))
    outer = _theta(0.9, D(40))
    for heading, braked in ((outer * (1 + 1e-9), True), (outer * (1 - 1e-6), False)):
        obs = Observation(0.0, np.array([1.0]), np.array([0.0]), np.array([heading]), np.ones(1), np.zeros(1))
        state = g.init(1, obs)
        _, cmd = g.step(state, obs, 0.007)
        assert (cmd.actuators["brake"][0] != 0.0) == braked
        q, sigma = sharp_switch(state.q, state.sigma, np.array([heading]), D(20) * outer / D(40), outer,
                                D(30) * outer / D(40))
        assert cmd.actuators["brake"][0] == sigma[0]


def test_a_scenario_with_a_map_adapts_and_one_without_obstacles_is_refused():
    """``[controller] adaptive_thresholds = true`` gives the path the clearance profile of
    the scenario's obstacles; without obstacles it is an input error naming the key."""
    import pathlib
    import tomllib

    from sharewalk.sim.scenario import ScenarioError, parse_scenario

    example = pathlib.Path(__file__).resolve().parents[2] / "scenarios" / "demo_lab_guidance.toml"
    data = tomllib.loads(example.read_text())
    data["controller"]["adaptive_thresholds"] = True
    sc = parse_scenario(data)
    assert sc.path.clearance is not None
    c = sc.path.clearance_at(np.linspace(0.0, sc.path.length, 50))
    assert np.all(np.isfinite(c)) and np.all(c >= 0.0) and c.min() < 2.0  # the lab's tables are near the route
    fixed = parse_scenario(tomllib.loads(example.read_text()))
    assert fixed.path.clearance is None  # off: no profile, nothing computed
    del data["map"]
    data["path"] = {"waypoints": [[0.0, 0.0], [5.0, 0.0]]}
    data["vehicle"]["pose"] = [0.0, 0.0, 0.0]
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    assert any(k == "controller.adaptive_thresholds" for k, _ in info.value.problems)
