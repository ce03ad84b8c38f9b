"""Simulated users: speed profiles and steering behaviours (§5.3.2, §7.5)."""

import numpy as np
import pytest

import helpers
from sharewalk._params import ParameterError
from sharewalk.control import Observation
from sharewalk.geometry import Path
from sharewalk.users import (
    ConstantSpeed,
    DriftSteering,
    FollowSteering,
    NormalStream,
    OscillatingSpeed,
    SimulatedUser,
    StopAndGo,
    StraightSteering,
    walker_seeds,
)


def run_speed(profile, t_end, dt=0.007, batch=1):
    return helpers.run_speed(profile, t_end, dt, batch)[0]


def test_oscillating_speed_of_section_5_3_2():
    v = run_speed(OscillatingSpeed(), 100 / 0.3 * 0.3, dt=0.01)[:, 0]  # 100 s
    assert v.mean() == pytest.approx(1.0, abs=0.01)
    assert v.max() == pytest.approx(1.5, abs=1e-3) and v.min() == pytest.approx(0.5, abs=1e-3)
    spectrum = np.abs(np.fft.rfft(v - v.mean()))
    freqs = np.fft.rfftfreq(len(v), 0.01)
    assert freqs[np.argmax(spectrum)] == pytest.approx(0.3, abs=0.01)


def test_oscillating_speed_never_backwards():
    with pytest.raises(ParameterError, match="amplitude"):
        OscillatingSpeed(mean=0.5, amplitude=0.6)


def test_stop_and_go_stops_at_positions_for_durations():
    prof = StopAndGo(mean=1.0, stops=((2.0, 5.0), (4.0, 1.0)))
    dt = 0.01
    v = run_speed(prof, 12.0, dt)[:, 0]
    stopped = v == 0.0
    assert stopped.sum() * dt == pytest.approx(6.0, abs=0.02)
    first = np.argmax(stopped) * dt
    assert first == pytest.approx(2.0, abs=0.02)
    # total distance after 12 s: 12 - 6 s of standing
    assert v.sum() * dt == pytest.approx(6.0, abs=0.02)


def test_stop_and_go_validation():
    with pytest.raises(ParameterError, match="stops"):
        StopAndGo(stops=((3.0, 1.0), (2.0, 1.0)))
    with pytest.raises(ParameterError, match="stops"):
        StopAndGo(stops=((3.0, -1.0),))


def test_drift_is_low_pass_filtered_noise_with_documented_statistics():
    d = DriftSteering(sigma=0.3, tau=0.5)
    noise = NormalStream(walker_seeds(4, 200))
    dt = 0.007
    obs = Observation(0.0, np.zeros(200), np.zeros(200), np.zeros(200), np.ones(200), np.zeros(200))
    state = d.init(200, None, noise, obs)
    samples = []
    for _k in range(3000):
        state, om = d.step(state, obs, dt, noise)
        samples.append(om)
    w = np.array(samples)[1000:]  # stationary part
    assert w.std() == pytest.approx(0.3, rel=0.05)
    lag = int(0.5 / dt)  # autocorrelation exp(-1) at one correlation time
    rho = np.mean(w[:-lag] * w[lag:]) / w.var()
    assert rho == pytest.approx(np.exp(-1), abs=0.05)


def test_users_are_seeded_per_walker():
    path = Path.line([0, 0], [10, 0])
    user = SimulatedUser(path, ConstantSpeed(), DriftSteering())

    def omegas(batch, offset, seed):
        st = user.init(batch, seed, None, walker_offset=offset)
        o = Observation(0.0, np.zeros(batch), np.zeros(batch), np.zeros(batch), np.ones(batch), np.zeros(batch))
        out = []
        for _ in range(50):
            st, intent = user.step(st, o, 0.007)
            out.append(intent.omega.copy())
        return np.array(out)

    batch = omegas(3, 0, seed=11)
    assert np.array_equal(batch[:, 2], omegas(1, 2, seed=11)[:, 0])
    assert not np.array_equal(batch[:, 0], batch[:, 1])
    assert np.array_equal(batch, omegas(3, 0, seed=11))
    assert not np.array_equal(batch, omegas(3, 0, seed=12))


def test_follow_user_steers_onto_the_path():
    path = Path.line([0, 0], [40, 0])
    f = FollowSteering()
    obs = Observation(0.0, np.array([0.0]), np.array([-1.0]), np.array([0.0]), np.ones(1), np.zeros(1))
    state = f.init(1, path, None, obs)
    _, om = f.step(state, obs, 0.007, None)
    assert om[0] > 0  # below the path: turn left


def test_straight_user():
    obs = Observation(0.0, np.zeros(2), np.zeros(2), np.zeros(2), np.ones(2), np.zeros(2))
    assert StraightSteering().step(None, obs, 0.007, None)[1].tolist() == [0.0, 0.0]
