"""The cue-responsive user and the device interfaces of chapter 5."""

import math

import numpy as np
import pytest

from sharewalk.control import Observation
from sharewalk.devices import Device, SimulatedBracelets, SimulatedBrakes, simulated_devices
from sharewalk.users import HapticResponse, HapticResponsiveSteering, NormalStream, population_table, walker_seeds


def drive(steering, cue_of_t, batch=1, t_end=3.0, dt=0.007, seed=0):
    noise = NormalStream(walker_seeds(seed, batch))

    def obs(t):
        z = np.zeros(batch)
        return Observation(t, z, z, z, np.ones(batch), z)

    state = steering.init(batch, None, noise, obs(0.0))
    out = []
    for k in range(int(round(t_end / dt))):
        t = k * dt
        state, om = steering.step(state, obs(t), dt, noise, {"bracelet": np.full(batch, cue_of_t(t))})
        out.append((t, om.copy(), state.response.copy()))
    return out


def quiet(**haptic):
    return HapticResponsiveSteering(sigma=0.0, haptic=HapticResponse(**haptic))


def test_turns_towards_the_cue_after_the_reaction_time():
    s = quiet(reaction=0.5, turn_rate=math.radians(30), comply_probability=1.0, confuse_probability=0.0)
    rows = drive(s, lambda t: 1.0 if 1.0 <= t < 2.0 else 0.0)
    for t, om, _ in rows:
        if abs(t - 1.5) > 0.01 and abs(t - 2.5) > 0.01:
            expected = math.radians(30) if 1.5 <= t < 2.5 else 0.0
            assert om[0] == pytest.approx(expected), t


def test_right_cue_turns_right_and_confusion_turns_the_other_way():
    right = drive(quiet(reaction=0.0, comply_probability=1.0, confuse_probability=0.0), lambda t: -1.0)
    assert right[-1][1][0] < 0
    confused = drive(quiet(reaction=0.0, comply_probability=1.0, confuse_probability=1.0), lambda t: -1.0)
    assert confused[-1][1][0] > 0


def test_compliance_probability_over_a_population():
    s = quiet(reaction=1.0, comply_probability=0.7, confuse_probability=0.0)
    rows = drive(s, lambda t: 1.0, batch=2000, t_end=1.5)  # one decision, at t = 1 s
    complied = rows[-1][2] != 0
    assert complied.mean() == pytest.approx(0.7, abs=0.04)


def test_a_non_complying_user_drifts_on():
    s = HapticResponsiveSteering(sigma=0.2, haptic=HapticResponse(comply_probability=0.0))
    rows = drive(s, lambda t: 1.0, t_end=2.0)
    assert all(r[2][0] == 0 for r in rows)
    assert np.std([r[1][0] for r in rows]) > 0.01


def test_population_spread_draws_different_users_reproducibly():
    s = HapticResponsiveSteering(haptic=HapticResponse(spread=0.4))
    a, b = population_table(s, 30, seed=2), population_table(s, 30, seed=2)
    assert a == b
    reaction = np.array([r["reaction_s"] for r in a])
    assert reaction.min() >= 0.5 * 0.6 - 1e-12 and reaction.max() <= 0.5 * 1.4 + 1e-12
    assert reaction.std() > 0.05
    assert population_table(HapticResponsiveSteering(), 3)[0]["reaction_s"] == 0.5


def test_simulated_devices_implement_the_interface():
    brakes, bracelets = SimulatedBrakes(2), SimulatedBracelets(2)
    assert isinstance(brakes, Device) and isinstance(bracelets, Device)
    brakes.block_left(0.0)
    assert brakes.state.tolist() == [1.0, 1.0]
    brakes.command(np.array([-1.0, 0.0]), 0.1)
    assert brakes.state.tolist() == [-1.0, 0.0]
    brakes.release(0.2)
    assert brakes.events[-1] == (0.2, 0, 0.0)


def test_bracelets_are_felt_55_ms_after_the_command():
    """§3.1: lag of about 20 ms plus a 35 ms rise time."""
    b = SimulatedBracelets(1)
    b.left(0.0)
    for k in range(1, 20):
        b.command(1.0, k * 0.007)
        if k * 0.007 < 0.055 - 1e-9:
            assert b.state[0] == 0.0
    assert b.state[0] == 1.0
    assert b.events[0][0] == pytest.approx(0.055)


def test_simulated_devices_factory():
    d = simulated_devices(("brake", "bracelet"), 3)
    assert set(d) == {"brake", "bracelet"}
    with pytest.raises(ValueError):
        simulated_devices(("teleporter",), 1)


def test_an_ignored_cue_is_reconsidered_after_each_reaction_time():
    s = quiet(reaction=0.5, comply_probability=0.5, confuse_probability=0.0)
    rows = drive(s, lambda t: 1.0, batch=400, t_end=3.0)
    responding = rows[-1][2] != 0
    # after 3 s of vibration there were 5 decisions: 1 - 0.5**5 ~ 97 % respond
    assert responding.mean() == pytest.approx(1 - 0.5**5, abs=0.04)


def test_a_misread_cue_is_reconsidered_too():
    s = quiet(reaction=0.5, comply_probability=1.0, confuse_probability=0.5)
    rows = drive(s, lambda t: 1.0, batch=400, t_end=3.0)
    right_way = rows[-1][2] == 1.0
    assert right_way.mean() == pytest.approx(1 - 0.5**5, abs=0.04)
