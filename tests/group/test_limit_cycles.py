"""Limit cycles around moving people (thesis §9.7, slips 8-10 of the spec index)."""

import math

import numpy as np
import pytest

from sharewalk.group.limit_cycles import PLAIN, limit_cycle_force, oval_field, oval_rho, r_star
from sharewalk.group.params import LimitCycleParams

SHAPES = {name: LimitCycleParams(shape=name).curve() for name in ("circle", "ellipse", "oval")}
LC = LimitCycleParams()


def test_trajectories_from_inside_and_outside_converge_to_the_curve():
    """(9.13), (9.16)-(9.18): solutions spiral onto rho = 0 from inside and outside, for
    the three shapes and both directions of rotation (integrated together)."""
    runs = [(curve, sigma, start) for curve in SHAPES.values() for sigma in (1.0, -1.0)
            for start in ((curve[3] + 0.3, 0.2), (4.0, 3.0), (-3.5, -0.5))]
    b1, b2, nu, xc = (np.array([r[0][i] for r in runs]) for i in range(4))
    sigma = np.array([r[1] for r in runs])
    x = np.array([r[2] for r in runs], dtype=float).T
    for _ in range(8000):
        d = oval_field(x[0], x[1], sigma, b1, b2, nu, xc)
        x = x + 4e-3 * np.array(d)
    rho = oval_rho(x[0], x[1], b1, b2, nu)
    assert np.all(np.abs(rho) < 5e-3), rho


def test_sigma_plus_one_turns_counter_clockwise():
    """Slip 8: sigma = +1 is counter-clockwise in (9.13) and (9.18)."""
    for b1, b2, nu, xc in SHAPES.values():
        d1, d2 = oval_field(b1, 0.0, 1.0, b1, b2, nu, xc)  # on the curve, on the +x1 axis
        assert d2 > 0.0 and abs(d1) < 1e-12


def test_the_unstable_equilibrium_sits_on_the_person():
    """§9.7.2: the field vanishes at [x_c, 0] and pushes away from it."""
    b1, b2, nu, xc = SHAPES["oval"]
    assert oval_field(xc, 0.0, 1.0, b1, b2, nu, xc) == (0.0, 0.0)
    for ang in np.linspace(0, 2 * np.pi, 12, endpoint=False):
        p = np.array([xc + 0.05 * math.cos(ang), 0.05 * math.sin(ang)])
        d = np.array(oval_field(p[0], p[1], 1.0, b1, b2, nu, xc))
        assert np.dot(d, p - [xc, 0.0]) > 0.0  # away from the person


def test_r_star_solves_9_17_in_closed_form():
    """Slip 9: (9.17) is quadratic in r; its positive root."""
    b1, b2, nu, xc = SHAPES["oval"]
    rng = np.random.default_rng(0)
    x1, x2 = rng.uniform(-4, 4, (2, 500))
    r = r_star(x1, x2, b1, b2, nu, xc)
    eps = b1 / b2
    lhs = ((x1 - xc * (1 - r / b1)) / r) ** 2 + (x2 * eps / r) ** 2 * np.exp(nu * x1)
    assert np.all(r > 0.0)
    np.testing.assert_allclose(lhs, 1.0, atol=1e-12)
    np.testing.assert_allclose(r_star(b1, 0.0, b1, b2, nu, xc), b1)  # the main oval itself


def _force(walker, heading, per, person, velocity, route=(1.0, 0.0), **changes):
    p = LimitCycleParams(**changes)
    b1, b2, nu, xc = p.curve()
    return limit_cycle_force(walker[0], walker[1], heading[0], heading[1], per[0], per[1], person[0], person[1],
                             velocity[0], velocity[1], route[0], route[1], b1, b2, nu, xc, p.f_max, p.f_min,
                             p.feedback_gain, p.w1, p.w2, p.w3, p.v_bar, p.theta, p.alpha0, p.edge_band)


def test_force_is_the_rotated_field_with_the_magnitude_of_9_14():
    """Inside the curve the force lies along (9.18) turned by h_oval, with |F| = F_max -
    (F_max - F_min) rho; outside it vanishes."""
    # the walker west of a still person, going east along the route: h_oval points west
    fx, fy, sigma, rho = _force((-1.5, 0.4), (1.0, 0.0), (1.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    b1, b2, nu, xc = LC.curve()
    x1, x2 = 1.5 + xc, -0.4  # R(h_oval = -x)^T (p - p_obs) + [x_c, 0]
    d1, d2 = oval_field(x1, x2, sigma, b1, b2, nu, xc)
    assert rho == pytest.approx(float(oval_rho(x1, x2, b1, b2, nu)))
    assert rho > 0.0
    mag = LC.f_max - (LC.f_max - LC.f_min) * rho
    np.testing.assert_allclose([fx, fy], -mag * np.array([d1, d2]) / math.hypot(d1, d2), rtol=1e-9)
    out = _force((-9.0, 0.4), (1.0, 0.0), (1.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    assert out[0] == 0.0 and out[1] == 0.0 and out[3] < 0.0


def test_direction_of_rotation_follows_each_weight_alone():
    """(9.19) and §9.7.3: w1 alone goes round on the permanent force's side, w2 alone on
    the heading's side, w3 alone passes behind a moving person."""
    walker, person = (-2.0, 0.0), (0.0, 0.0)
    # h_+ at the walker is (0, -1): counter-clockwise round the person passes south of it
    up, down = (0.0, 1.0), (0.0, -1.0)
    goal_north = (0.6, 0.8)
    goal_south = (0.6, -0.8)
    assert _force(walker, (1.0, 0.0), goal_south, person, (0, 0), w1=1, w2=0, w3=0)[2] == 1.0
    assert _force(walker, (1.0, 0.0), goal_north, person, (0, 0), w1=1, w2=0, w3=0)[2] == -1.0
    assert _force(walker, (0.6, -0.8), (1.0, 0.0), person, (0, 0), w1=0, w2=1, w3=0)[2] == 1.0
    assert _force(walker, (0.6, 0.8), (1.0, 0.0), person, (0, 0), w1=0, w2=1, w3=0)[2] == -1.0
    # a person walking north: passing behind is going round south (counter-clockwise here)
    assert _force(walker, (1.0, 0.0), (1.0, 0.0), person, (0.0, 1.2), w1=0, w2=0, w3=1)[2] == 1.0
    assert _force(walker, (1.0, 0.0), (1.0, 0.0), person, (0.0, -1.2), w1=0, w2=0, w3=1)[2] == -1.0
    # slip 10: f4 = 0 for a person standing still, f5 = 0 when overtaking: f3 then says nothing
    assert _force(walker, (1.0, 0.0), (1.0, 0.0), person, (0.0, 0.0), w1=0, w2=0, w3=1)[2] == 1.0  # tie: +1
    assert _force(walker, (1.0, 0.0), (1.0, 0.0), person, (1.2, 0.0), w1=0, w2=0, w3=1)[2] == 1.0
    assert up != down


def test_the_plain_form_is_the_same_function_on_arrays():
    args = [np.array([-1.5, -2.0]), np.array([0.4, -0.3]), np.ones(2), np.zeros(2), np.ones(2), np.zeros(2),
            np.zeros(2), np.zeros(2), np.array([0.0, 0.5]), np.array([1.0, 0.0]), np.ones(2), np.zeros(2)]
    b1, b2, nu, xc = LC.curve()
    const = (b1, b2, nu, xc, LC.f_max, LC.f_min, LC.feedback_gain, LC.w1, LC.w2, LC.w3, LC.v_bar, LC.theta, LC.alpha0,
             0.2)
    out = PLAIN["limit_cycle_force"](*args, *const)
    for i in range(2):
        one = limit_cycle_force(*(float(a[i]) for a in args), *const)
        np.testing.assert_allclose([o[i] for o in out], one, rtol=1e-12)


@pytest.mark.slow
def test_the_compiled_step_among_people_equals_its_numpy_reference():
    """The compiled step skips the people beyond the limit cycle's reach: the same forces
    as the reference, which computes every pair."""
    from sharewalk import kernels
    from sharewalk.contract import Observation
    from sharewalk.group.controller import SocialForceController

    rng = np.random.default_rng(4)
    people = np.concatenate([rng.uniform(-8, 8, (2, 20, 2)), rng.uniform(-1.4, 1.4, (2, 20, 2))], axis=2)
    people[1, 5:8] = np.nan
    obs = Observation(0.0, rng.uniform(-3, 3, 6), rng.uniform(-3, 3, 6), rng.uniform(-3, 3, 6),
                      rng.uniform(0, 1.2, 6), np.zeros(6), people=people)
    for band in (0.0, 0.3):
        c = SocialForceController([[10.0, 0.0], [12.0, 4.0]], 3, limit_cycle=LimitCycleParams(edge_band=band))
        out = {}
        for backend in ("numpy", "numba"):
            with kernels.use(backend):
                _, cmd = c.step(c.init(6, obs), obs, 0.007)
                out[backend] = np.array([cmd.signals[k] for k in ("F_lc_x", "F_lc_y", "F_p_x", "F_tot_y")])
        assert np.abs(out["numpy"]).max() > 0.1
        np.testing.assert_allclose(out["numba"], out["numpy"], rtol=0, atol=1e-12)
