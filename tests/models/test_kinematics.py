"""Vehicle models of thesis §2.1 and the braked walker (5.1)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sharewalk.models import (
    ackermann_angles,
    ackermann_rates,
    braked_angular_velocity,
    unicycle_step,
    unicycle_to_wheels,
    wheels_to_unicycle,
)
from sharewalk.models.kinematics import ackermann_rates_printed

D, W = 0.6, 0.5


@given(st.floats(-3, 3), st.floats(-5, 5), st.floats(0.05, 0.5), st.floats(0.2, 1.0))
def test_wheel_mapping_round_trip(v, omega, r, b):
    """(2.2) and its inverse."""
    wr, wl = unicycle_to_wheels(v, omega, r, b)
    v2, w2 = wheels_to_unicycle(wr, wl, r, b)
    assert v2 == pytest.approx(v, abs=1e-9) and w2 == pytest.approx(omega, abs=1e-9)


def test_wheel_mapping_signs():
    # left wheel faster than right: turning clockwise (omega < 0)
    v, w = wheels_to_unicycle(1.0, 2.0, 0.1, 0.5)
    assert v == pytest.approx(0.15) and w < 0


def test_rk2_is_exact_on_a_circle():
    """The second-order scheme of §3.2 moves along the chord of the exact arc."""
    x, y, th = np.zeros(1), np.zeros(1), np.zeros(1)
    v, w, dt = np.ones(1), np.array([0.5]), 0.007
    for _ in range(1000):
        x, y, th = unicycle_step(x, y, th, v, w, dt)
    # exact circle of radius 2 about (0, 2)
    assert np.hypot(x[0], y[0] - 2.0) == pytest.approx(2.0, abs=1e-5)
    assert th[0] == pytest.approx(0.5 * 7.0)


def test_braked_walker_turns_left_when_left_wheel_blocked():
    """(5.1) and slip 3: sigma = +1 (left wheel blocked) turns counter-clockwise about the
    left wheel: omega = v/R with R = b/2."""
    b = 0.56
    assert braked_angular_velocity(1, 1.2, b / 2) == pytest.approx(1.2 / 0.28)
    assert braked_angular_velocity(-1, 1.2, b / 2) == pytest.approx(-1.2 / 0.28)
    # the blocked left wheel (at +R along the left normal) does not move
    x, y, th = np.zeros(1), np.zeros(1), np.zeros(1)
    w = braked_angular_velocity(np.ones(1), np.ones(1), b / 2)
    for _ in range(50):
        x, y, th = unicycle_step(x, y, th, np.ones(1), w, 0.007)
    left_wheel = (x - b / 2 * np.sin(th), y + b / 2 * np.cos(th))
    # RK2 moves v T along the chord instead of the arc: an error of order T^3 per step
    assert left_wheel[0][0] == pytest.approx(0.0, abs=1e-4)
    assert left_wheel[1][0] == pytest.approx(b / 2, abs=1e-4)


@pytest.mark.parametrize("phi", np.radians([-50, -20, -3, 3, 20, 50]))
def test_ackermann_wheels_point_at_the_icr(phi):
    """(2.4): both wheel axes pass through the ICR at (0, d / tan(phi)) in the body frame."""
    pl, pr = ackermann_angles(phi, D, W)
    y_icr = D / np.tan(phi)
    for angle, y_wheel in ((pl, W / 2), (pr, -W / 2)):
        # wheel at (d, y_wheel); its axle direction is perpendicular to its heading
        normal = np.array([-np.sin(angle), np.cos(angle)])
        to_icr = np.array([0.0 - D, y_icr - y_wheel])
        cross = normal[0] * to_icr[1] - normal[1] * to_icr[0]
        assert cross == pytest.approx(0.0, abs=1e-9)
    # the inner wheel steers more than the outer one
    inner, outer = (pl, pr) if phi > 0 else (pr, pl)
    assert abs(inner) > abs(phi) > abs(outer)


def test_ackermann_matches_printed_formula_and_is_regular_at_zero():
    phi = np.radians(np.linspace(-60, 60, 121))
    phi = phi[np.abs(phi) > 1e-6]
    y_icr = D / np.tan(phi)
    pl, pr = ackermann_angles(phi, D, W)
    assert np.allclose(pl, np.arctan(D / (y_icr - W / 2)))
    assert np.allclose(pr, np.arctan(D / (y_icr + W / 2)))
    assert ackermann_angles(0.0, D, W) == (0.0, 0.0)


def test_rates_2_6_are_the_derivative_of_2_4_and_tend_to_phi_dot():
    phi = np.radians(np.linspace(-55, 55, 111))
    phi = phi[np.abs(phi) > 1e-3]
    h = 1e-6
    for i, (rate, printed) in enumerate(zip(ackermann_rates(phi, 1.0, D, W),
                                            ackermann_rates_printed(phi, 1.0, D, W), strict=False)):
        fd = (ackermann_angles(phi + h, D, W)[i] - ackermann_angles(phi - h, D, W)[i]) / (2 * h)
        assert np.allclose(rate, fd, atol=1e-6)
        assert np.allclose(rate, printed, atol=1e-9)
    for eps in (1e-3, 1e-6, 0.0):
        l, r = ackermann_rates(eps, 0.7, D, W)
        assert l == pytest.approx(0.7, abs=1e-2) and r == pytest.approx(0.7, abs=1e-2)
    assert ackermann_rates(0.0, 0.7, D, W) == (pytest.approx(0.7), pytest.approx(0.7))
