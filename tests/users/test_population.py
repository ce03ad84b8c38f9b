"""The cross-plant population (sharewalk.users.population; issue 20 item 2): the same
person on the braked, diff-drive and front-steering walkers."""

import math

import numpy as np
import pytest

from sharewalk._params import ParameterError
from sharewalk.contract import Observation
from sharewalk.geometry.path import Path
from sharewalk.models.walkers import FrontSteeringWalker
from sharewalk.users.population import ACTS_ON, PopulationParams, PopulationUser, trait_table

PATH = Path.from_waypoints([(0.0, 0.0), (10.0, 0.0)])
PLANTS = ("braked", "diff_drive", "front_steering")


def _flat(traits):
    return np.concatenate([*traits.response, *traits[1:]])


def test_the_person_is_the_same_on_every_plant():
    traits = [PopulationUser(PATH, plant=p).traits(8, seed=5) for p in PLANTS]
    for t in traits[1:]:
        assert np.array_equal(_flat(t), _flat(traits[0]))
    # and person i is the same whatever the batch split
    single = PopulationUser(PATH, plant="front_steering").traits(1, seed=5, walker_offset=3)
    assert np.array_equal(_flat(single), _flat(traits[0])[3::8])


def test_people_differ_from_one_another_and_spread_zero_gives_the_nominal_person():
    t = PopulationUser(PATH).traits(20, seed=1)
    assert np.ptp(t.pace_mean) > 0.1 and np.ptp(t.hand_stiffness) > 1.0 and np.ptp(t.response.sigma) > 0.05
    lo, hi = 0.8 * 0.7, 0.8 * 1.3
    assert np.all((t.pace_mean >= lo) & (t.pace_mean <= hi))
    nominal = PopulationUser(PATH, PopulationParams(spread=0.0)).traits(4, seed=1)
    assert np.all(nominal.pace_mean == 0.8) and np.all(nominal.hand_stiffness == 10.0)
    assert len(trait_table(t)) == 20


def _obs(t: float, batch: int, phi=None, phi_rate=None):
    z = np.zeros(batch)
    return Observation(t, z, z, z, z + 0.8, z, phi=phi, phi_rate=phi_rate)


def test_the_same_intent_on_every_plant_and_the_grip_on_the_column():
    batch, dt = 5, 0.007
    users = {p: PopulationUser(PATH, plant=p) for p in PLANTS}
    states = {p: u.init(batch, seed=2) for p, u in users.items()}
    phi = np.linspace(-0.2, 0.2, batch)
    phi_rate = np.full(batch, 0.3)
    for k in range(300):
        t = k * dt
        cues = {"bracelet": np.where(k > 100, 1.0, 0.0) * np.ones(batch)}
        out = {}
        for p, u in users.items():
            obs = _obs(t, batch, phi, phi_rate) if p == "front_steering" else _obs(t, batch)
            states[p], out[p] = u.step(states[p], obs, dt, cues)
        assert np.array_equal(out["braked"].v, out["diff_drive"].v)
        assert np.array_equal(out["braked"].omega, out["front_steering"].omega)
        assert out["braked"].torque is None
    # the torque is the person's grip: K_h,i (phi_u - phi) - B_h,i phi_dot
    tr = states["front_steering"].traits
    intent = out["front_steering"]
    wanted = np.clip(np.arctan2(0.6 * intent.omega, intent.v), -math.radians(60), math.radians(60))
    assert np.allclose(intent.torque, tr.hand_stiffness * (wanted - phi) - tr.hand_damping * phi_rate)
    assert ACTS_ON["front_steering"] == users["front_steering"].acts_on == "torque"


def test_the_front_steering_walker_takes_the_persons_torque():
    walker = FrontSteeringWalker()
    user = PopulationUser(PATH, plant="front_steering", geometry=walker.geometry)
    state = walker.init(np.zeros((2, 3)))
    ustate = user.init(2, seed=0)
    _, intent = user.step(ustate, walker.observe(state, 0.0, np.zeros(2), np.zeros(2)), 0.007)
    assert np.array_equal(walker.user_torque(state, intent), intent.torque)


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="plant"):
        PopulationUser(PATH, plant="bicycle")
    with pytest.raises(ParameterError, match="pace_amplitude"):
        PopulationParams(pace_mean=0.5, pace_amplitude=0.6)


def test_the_defaults_are_the_sources_values():
    """Each default in one place: the chapter-5 fitted cue response and lab pace (§5.5,
    Table 5.3), the §5.3.2 drift and the FrontSteeringHardware grip."""
    from sharewalk.experiments.chapter5 import FITTED_HAPTIC_RESPONSE, LAB_SPEED
    from sharewalk.models.walkers import FrontSteeringHardware
    from sharewalk.users.steering import DriftSteering

    p = PopulationParams()
    assert p.haptic == FITTED_HAPTIC_RESPONSE
    assert (p.pace_mean, p.pace_amplitude, p.pace_frequency) == (LAB_SPEED.mean, LAB_SPEED.amplitude,
                                                                  LAB_SPEED.frequency)
    assert (p.sigma, p.tau) == (DriftSteering().sigma, DriftSteering().tau)
    hw = FrontSteeringHardware()
    assert (p.hand_stiffness, p.hand_damping) == (hw.hand_stiffness, hw.hand_damping)
