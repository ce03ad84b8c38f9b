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
    ComfortParams,
    ComfortStatistics,
    ComfortWriter,
    comfort_from_log,
    turn_rate_from_torque,
)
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
    assert m["handovers_per_min"] == pytest.approx(2 / minutes)  # taken and given back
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
    # no change of motion: only the two hand-overs (the robot took the authority and gave it back)
    assert values[0] == pytest.approx(2 / (600 * DT / 60.0) / 60.0 * ComfortParams().reaction_time)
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
