"""The common comfort metric (sharewalk.metrics.comfort; issue 20 item 1, thesis §10.2:
"a single common comfort metric suitable for all guidance systems")."""

import math

import numpy as np
import pytest

from sharewalk.control.guidance import BrakingGuidance, BrakingParams
from sharewalk.control.strategies import UserOnly
from sharewalk.geometry.path import Path
from sharewalk.metrics.comfort import (
    COMFORT_KEYS,
    HAND_KEYS,
    ComfortParams,
    ComfortStatistics,
    ComfortWriter,
    comfort_from_log,
    turn_rate_from_torque,
)
from sharewalk.models.geometry import WalkerGeometry
from sharewalk.models.walkers import BrakedWalker, FrontSteeringHardware
from sharewalk.sim.loop import SimSettings, simulate_walkers
from sharewalk.users.population import PopulationParams, PopulationUser

DT = 0.007


def _run(controller_for, batch: int, duration: float = 6.0, offset: int = 0, keep_log: bool = False):
    path = Path.from_waypoints([(0.0, 0.0), (4.0, 1.0), (8.0, 0.0), (14.0, 1.5)])
    walker = BrakedWalker()
    user = PopulationUser(path, PopulationParams(), plant="braked")
    writer = ComfortWriter(DT)
    r = simulate_walkers(path, walker, user, controller_for(path), np.tile([0.0, 0.2, 0.1], (batch, 1)),
                         SimSettings(duration=duration, log_every=1, actuation_delay=0.1), seed=3,
                         walker_offset=offset, keep_log=keep_log, writers=[writer])
    return r, writer.metrics()


def test_none_on_a_free_path_is_zero():
    """The plain rollator (``none``, no obstacles) does exactly what its person intends."""
    _, metrics = _run(lambda p: UserOnly(p), batch=3, duration=3.0)
    for m in metrics:
        assert m["mean_intended_speed_mps"] > 0.3  # they walked
        for key in COMFORT_KEYS:
            if key != "mean_intended_speed_mps":
                assert m[key] == 0.0, key


def _override(size: float, start: int = 200, stop: int = 400, steps: int = 600):
    """A controlled override: the walker turns ``size`` rad/s more than its person wants
    between two steps, the robot holding the authority meanwhile."""
    stats = ComfortStatistics(1, DT)
    one = np.ones(1)
    for k in range(steps):
        on = start <= k < stop
        stats.update(one, 0.8 * one, 0.1 * one, 0.8 * one, (0.1 + (size if on else 0.0)) * one,
                     one if on else 0.0 * one)
    return stats.walker_metrics(0)


def test_a_controlled_override_gives_the_expected_parts():
    size = 0.5
    m = _override(size)
    p = ComfortParams()
    share = 200 / 600
    assert m["intent_mismatch_mps"] == pytest.approx(share * size * p.handle_half_width, rel=1e-12)
    assert m["turn_mismatch_radps"] == pytest.approx(share * size, rel=1e-12)
    assert m["speed_mismatch_mps"] == 0.0
    minutes = 600 * DT / 60.0
    assert m["handovers_per_min"] == pytest.approx(1 / minutes)  # taken (giving it back is no activation)
    assert m["cue_onsets_per_min"] == 0.0
    # a step S of the handle mismatch gives S / T_j^2 whatever the step (T_j = 14 steps of 7 ms)
    tj = round(p.jerk_window / DT) * DT
    assert m["peak_jerk_mps3"] == pytest.approx(size * p.handle_half_width / tj**2, rel=1e-9)
    v = 0.8
    assert m["discomfort_index"] == pytest.approx(
        m["intent_mismatch_mps"] / v + m["interventions_per_min"] / 60 * p.reaction_time
        + m["peak_jerk_mps3"] * tj**2 / v, rel=1e-12)
    assert m["discomfort_index"] == pytest.approx(m["intent_mismatch"] + m["intervention_share"] + m["jerk_share"])


def test_the_metric_grows_with_the_override():
    values = [_override(s)["discomfort_index"] for s in (0.0, 0.1, 0.3, 0.9)]
    # no change of motion: only the one hand-over (the robot took the authority; giving it back is no activation)
    assert values[0] == pytest.approx(1 / (600 * DT / 60.0) / 60.0 * ComfortParams().reaction_time)
    assert all(b > a for a, b in zip(values, values[1:], strict=False))


def test_a_braking_robot_scores_above_the_plain_rollator():
    """Brakes that act (§5.2: rotations about a blocked wheel) cost comfort."""
    _, metrics = _run(lambda p: BrakingGuidance(p, BrakingParams(theta_q1=math.radians(5),
                                                                 theta_q2=math.radians(15))), batch=2,
                      duration=4.0)
    assert all(m["handovers_per_min"] > 0 and m["peak_jerk_mps3"] > 0 and m["discomfort_index"] > 0
               for m in metrics)


@pytest.mark.slow
def test_invariant_to_the_batch_split():
    """A batch of N walkers gives exactly the metrics of N single runs."""
    make = lambda p: BrakingGuidance(p, BrakingParams(theta_q1=math.radians(5), theta_q2=math.radians(20)))  # noqa: E731
    _, batch = _run(make, batch=3)
    singles = [_run(make, batch=1, offset=i)[1][0] for i in range(3)]
    for a, b in zip(batch, singles, strict=True):
        for key in COMFORT_KEYS:
            assert a[key] == pytest.approx(b[key], rel=1e-12, abs=1e-15), key


def test_full_log_gives_the_writer_values():
    r, metrics = _run(lambda p: BrakingGuidance(p, BrakingParams(theta_q1=math.radians(5),
                                                                 theta_q2=math.radians(15))),
                      batch=2, duration=3.0, keep_log=True)
    again = comfort_from_log(r.log, DT)
    for a, b in zip(metrics, again, strict=True):
        for key in COMFORT_KEYS:
            assert a[key] == pytest.approx(b[key], rel=1e-12, abs=1e-15), key


def test_the_writer_needs_every_step():
    path = Path.from_waypoints([(0.0, 0.0), (6.0, 0.0)])
    with pytest.raises(ValueError, match="every step"):
        simulate_walkers(path, BrakedWalker(), PopulationUser(path), UserOnly(path), [[0.0, 0.0, 0.0]],
                         SimSettings(duration=0.5, log_every=2), writers=[ComfortWriter(DT)], keep_log=False)
    with pytest.raises(ValueError, match="torque"):
        ComfortWriter(DT, intent="torque")


def test_torque_maps_back_to_the_turning_rate_the_hand_wants():
    """The hand model tau = K_h (phi_u - phi) - B_h phi_dot, inverted (§7.5 torque users)."""
    hw = FrontSteeringHardware()
    rng = np.random.default_rng(0)
    v = rng.uniform(0.2, 1.2, 50)
    phi, phi_rate = rng.uniform(-0.5, 0.5, 50), rng.uniform(-1.0, 1.0, 50)
    wanted = rng.uniform(-0.8, 0.8, 50)
    torque = hw.hand_stiffness * (wanted - phi) - hw.hand_damping * phi_rate
    omega = turn_rate_from_torque(v, phi, phi_rate, torque, hand_stiffness=hw.hand_stiffness,
                                  hand_damping=hw.hand_damping, front_distance=0.6, max_steering=math.radians(60))
    assert np.allclose(omega, v * np.tan(wanted) / 0.6)


def test_a_robot_in_control_from_the_start_hands_nothing_over():
    stats = ComfortStatistics(2, DT)
    one = np.ones(2)
    for _ in range(50):
        stats.update(one, 0.8 * one, 0.0 * one, 0.8 * one, 0.0 * one, np.array([1.0, 0.3]))
    assert [m["handovers_per_min"] for m in stats.metrics()] == [0.0, 0.0]


def test_cue_onsets_count_bracelet_starts_and_side_switches():
    stats = ComfortStatistics(1, DT)
    one, zero = np.ones(1), np.zeros(1)
    for cue in (0, 1, 1, 0, -1, 1, 1, 0):
        stats.update(one, 0.8 * one, zero, 0.8 * one, zero, zero, cue * one)
    m = stats.walker_metrics(0)
    assert m["cue_onsets_per_min"] == pytest.approx(3 / (8 * DT / 60))
    assert m["intent_mismatch"] == 0.0 and m["handovers_per_min"] == 0.0


def _feed(stats, v_user, omega_user, v, omega, authority=None, brake=None, cue=None):
    """Feed (T,) sequences of one walker to ``stats``."""
    one = np.ones(1)
    for k in range(len(v)):
        stats.update(one, v_user[k] * one, omega_user[k] * one, v[k] * one, omega[k] * one,
                     (0.0 if authority is None else authority[k]) * one,
                     None if cue is None else cue[k] * one, None if brake is None else brake[k] * one)
    return stats.walker_metrics(0)


def test_jerk_of_a_ramp_and_a_parabola():
    """§5.1 / §5.3: the jerk is the motion's second difference over T_j. A ramp of slope r
    (an acceleration step) gives r / T, a parabola c t^2 / 2 gives c (its jerk): a first
    difference over T_j^2 or a lagged difference would grow without bound on the parabola."""
    n = round(ComfortParams().jerk_window / DT)
    tj = n * DT
    t = (np.arange(900) - 300) * DT  # starting on a step
    const = np.full(900, 0.8)
    zero = np.zeros(900)
    r = 0.5
    ramp = 0.8 + r * np.maximum(t, 0.0)
    m = _feed(ComfortStatistics(1, DT), const, zero, ramp, zero)
    assert m["peak_jerk_mps3"] == pytest.approx(r / tj, rel=1e-9)
    c = 0.3
    parabola = 0.8 + 0.5 * c * np.maximum(t, 0.0) ** 2
    m = _feed(ComfortStatistics(1, DT), const, zero, parabola, zero)
    assert m["peak_jerk_mps3"] == pytest.approx(c, rel=1e-6)


def _drift(steps: int, seed: int = 0, sigma: float = 0.25, tau: float = 0.5) -> np.ndarray:
    """An Ornstein-Uhlenbeck turning rate as the people's (§5.3.2 drift)."""
    rng = np.random.default_rng(seed)
    a = math.exp(-DT / tau)
    w = np.zeros(steps)
    for k in range(1, steps):
        w[k] = a * w[k - 1] + sigma * math.sqrt(1 - a * a) * rng.standard_normal()
    return w


def test_the_persons_own_noise_is_not_the_robots_jerk():
    """A rough intent (the people's drift) passed through unchanged costs nothing, however
    rough; smoothed by the walker (a causal average shorter than T_j) it adds no jerk
    either; the mismatch's own second difference would have charged it (issue 20 review)."""
    steps = 1500
    w = _drift(steps)
    v = 0.8 + 0.3 * np.sin(np.arange(steps) * DT)
    m = _feed(ComfortStatistics(1, DT), v, w, v, w)
    assert m["peak_jerk_mps3"] == 0.0 and m["discomfort_index"] == 0.0
    n = round(ComfortParams().jerk_window / DT)
    w[: 3 * n] = 0.0  # the walker's average needs its own past
    smooth = np.convolve(w, np.ones(n // 2) / (n // 2))[:steps]
    m = _feed(ComfortStatistics(1, DT), v, w, v, smooth)
    assert m["turn_mismatch_radps"] > 0.005  # it lags the person ...
    assert m["peak_jerk_mps3"] == pytest.approx(0.0, abs=1e-9)  # ... but jolts no one
    # the mismatch's jerk (the old definition) on the same run: the person's noise
    y = ComfortParams().handle_half_width
    d = y * (smooth - w)
    d2 = d[2 * n:] - 2 * d[n:-n] + d[: -2 * n]
    assert np.abs(d2).max() / (n * DT) ** 2 > 1.0
    # a real jolt on top of the same rough intent is seen
    jolt = smooth + np.where(np.arange(steps) > 900, 0.5, 0.0)
    m = _feed(ComfortStatistics(1, DT), v, w, v, jolt)
    assert m["peak_jerk_mps3"] > 0.8 * 0.5 * y / (n * DT) ** 2


def test_handle_formula_with_both_mismatches_and_handles_ahead():
    """D = mean over the hands of |(dv - h y_h domega, x_h domega)| (module docstring)."""
    dv, dw = 0.2, 0.7
    for x_h, y_h in ((0.0, 0.28), (0.35, 0.25)):
        p = ComfortParams(handle_forward=x_h, handle_half_width=y_h)
        m = _feed(ComfortStatistics(1, DT, p), [0.8] * 50, [0.1] * 50, [0.8 + dv] * 50, [0.1 + dw] * 50)
        expected = 0.5 * (math.hypot(dv - y_h * dw, x_h * dw) + math.hypot(dv + y_h * dw, x_h * dw))
        assert m["intent_mismatch_mps"] == pytest.approx(expected, rel=1e-12)
        assert m["speed_mismatch_mps"] == pytest.approx(dv) and m["turn_mismatch_radps"] == pytest.approx(dw)
    assert ComfortParams().handle_half_width == WalkerGeometry().semi_axle


def test_gradual_authority_counts_variation_not_handovers():
    a = np.concatenate([np.zeros(50), np.linspace(0, 1, 101), np.ones(50), np.linspace(1, 0, 101)])
    k = len(a)
    m = _feed(ComfortStatistics(1, DT), [0.8] * k, [0.0] * k, [0.8] * k, [0.0] * k, authority=a)
    minutes = k * DT / 60
    assert m["handovers_per_min"] == 0.0
    assert m["authority_variation_per_min"] == pytest.approx(2.0 / minutes)


def test_the_pace_normaliser_is_the_intended_speed_with_a_floor():
    # the person wants 0.5 m/s, the walker goes 0.8: D = 0.3 m/s over v_bar = 0.5, not over 0.8
    m = _feed(ComfortStatistics(1, DT), [0.5] * 100, [0.0] * 100, [0.8] * 100, [0.0] * 100)
    assert m["mean_intended_speed_mps"] == pytest.approx(0.5)
    assert m["intent_mismatch"] == pytest.approx(0.3 / 0.5)
    # a person who does not walk: the floor min_speed
    p = ComfortParams(min_speed=0.1)
    m = _feed(ComfortStatistics(1, DT, p), [0.0] * 100, [0.0] * 100, [0.2] * 100, [0.0] * 100)
    assert m["intent_mismatch"] == pytest.approx(0.2 / 0.1)


def test_brake_activations_count_once_and_switches_count():
    """§5.5.1 counts the times the brakes are activated: an engagement (with the authority
    rising at the same step: one count), a switch of wheel (no change of authority: one
    count); a release none."""
    brake = [0, 1, 1, -1, -1, 0, 0, 1, 0]
    authority = [0, 1, 1, 1, 1, 0, 0, 1, 0]
    k = len(brake)
    m = _feed(ComfortStatistics(1, DT), [0.8] * k, [0.0] * k, [0.8] * k, [0.0] * k, authority=authority,
              brake=brake)
    assert m["handovers_per_min"] == pytest.approx(3 / (k * DT / 60))
    assert m["sharp_releases_per_min"] == pytest.approx(2 / (k * DT / 60))  # reported apart, not in the index


def test_torque_intent_is_checked_at_construction():
    hand = {"hand_stiffness": 10.0, "hand_damping": 0.5, "front_distance": 0.6, "max_steering": 1.0}
    assert set(hand) == set(HAND_KEYS)
    ComfortWriter(DT, intent="torque", hand=hand)
    with pytest.raises(ValueError, match="hand_stiffness"):
        ComfortWriter(DT, intent="torque", hand={**hand, "hand_stiffness": 0.0})
    with pytest.raises(ValueError, match="keys"):
        ComfortWriter(DT, intent="torque", hand={k: v for k, v in hand.items() if k != "max_steering"})
    with pytest.raises(ValueError, match="finite"):
        ComfortWriter(DT, intent="torque", hand={**hand, "hand_damping": math.nan})
    # each person's grip: one gain per walker, refused at begin() if the batch differs
    w = ComfortWriter(DT, intent="torque", hand={**hand, "hand_stiffness": np.array([8.0, 12.0])})
    w.begin(2, 0, 1)
    with pytest.raises(ValueError, match="one per walker"):
        w.begin(3, 0, 1)


def test_torque_inversion_with_each_persons_gains():
    k_h, b_h = np.array([7.0, 10.0, 13.0]), np.array([0.35, 0.5, 0.65])
    v, phi, rate, wanted = np.full(3, 0.8), np.array([0.1, -0.2, 0.0]), np.array([0.3, 0.0, -0.5]), np.full(3, 0.2)
    torque = k_h * (wanted - phi) - b_h * rate
    omega = turn_rate_from_torque(v, phi, rate, torque, hand_stiffness=k_h, hand_damping=b_h, front_distance=0.6,
                                  max_steering=1.0)
    assert np.allclose(omega, v * np.tan(wanted) / 0.6)
