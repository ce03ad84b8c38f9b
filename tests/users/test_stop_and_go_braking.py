"""Opt-in bounded deceleration of the stop-and-go speed profile (a person's stop, §7.6.1);
the default stops at once."""

import numpy as np
import pytest

import helpers
from sharewalk._params import ParameterError
from sharewalk.users.speed import StopAndGo


def run_speed(profile, t_end, dt=0.007, batch=1):
    v, state = helpers.run_speed(profile, t_end, dt, batch)
    return v[:, 0], state


def test_default_stops_at_once():
    assert StopAndGo().deceleration is None
    v, _ = run_speed(StopAndGo(mean=0.8, stops=((2.0, 1.0),)), 6.0)
    k = int(np.argmax(v == 0.0))
    assert v[k - 1] == 0.8  # one step from walking to standing


@pytest.mark.parametrize("b", [0.5, 2.0])
def test_braking_is_bounded_and_ends_at_the_stop(b):
    dt = 0.007
    prof = StopAndGo(mean=0.8, stops=((3.0, 2.0),), acceleration=0.5, deceleration=b)
    v, state = run_speed(prof, 14.0, dt)
    dv = np.diff(v) / dt
    assert dv.min() >= -b * (1 + 1e-6)  # never brakes harder than b
    stopped = np.flatnonzero(v == 0.0)
    stopped = stopped[stopped > 10]  # after the start
    k = stopped[0]
    travelled = v[:k].sum() * dt
    assert travelled == pytest.approx(3.0, abs=b * dt**2)  # stands at the stop position
    assert stopped.size * dt == pytest.approx(2.0, abs=0.02)  # for its duration
    # it starts braking about v^2 / (2 b) before the stop
    brake_start = np.flatnonzero((v < 0.8 - 1e-9) & (np.arange(len(v)) < k) & (np.arange(len(v)) > 400))
    assert v[:brake_start[0]].sum() * dt == pytest.approx(3.0 - 0.8**2 / (2 * b), abs=0.01)
    assert dv.max() <= 0.5 * (1 + 1e-9)  # and restarts at the bounded acceleration
    assert state.travelled[0] == pytest.approx(v.sum() * dt)


def test_validation():
    with pytest.raises(ParameterError, match="deceleration"):
        StopAndGo(deceleration=0.0)
    with pytest.raises(ParameterError, match="deceleration"):
        StopAndGo(deceleration=20.0)
