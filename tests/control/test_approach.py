"""Approaching angle (4.10) and the critical distance of Theorem 2."""

import numpy as np
import pytest

from sharewalk._params import ParameterError
from sharewalk.control import TanhApproach, check_approach_angle


@pytest.mark.parametrize("k", [0.5, 1.0])  # the thesis uses k = 1/2 (4.10) and k = 1 (§6.7)
def test_tanh_approach_has_the_properties_theorems_2_and_3_need(k):
    a = TanhApproach(k=k)
    check_approach_angle(a.delta)  # odd, strictly decreasing, |delta| < pi/2, delta(0) = 0
    assert a.delta(np.array([-1.0]))[0] > 0  # delta(l) l < 0


def test_derivatives_match_finite_differences():
    a = TanhApproach(k=0.5)
    l = np.linspace(-6, 6, 101)
    h = 1e-5
    assert np.allclose((a.delta(l + h) - a.delta(l - h)) / (2 * h), a.ddelta(l), atol=1e-8)
    assert np.allclose((a.ddelta(l + h) - a.ddelta(l - h)) / (2 * h), a.d2delta(l), atol=1e-7)
    d, dd = a.delta_and_slope(l)
    assert np.allclose(d, a.delta(l)) and np.allclose(dd, a.ddelta(l))


def test_inverse_and_critical_distance():
    a = TanhApproach(k=0.5)
    l = np.linspace(-5, 5, 41)
    assert np.allclose(a.inverse(a.delta(l)), l, atol=1e-9)
    theta = np.radians(40.0)
    lo = a.critical_distance(theta)
    assert abs(a.delta(lo)) == pytest.approx(theta)
    # Table 5.1 / Fig 5.9: a larger tolerance theta_q2 gives a larger critical distance
    assert a.critical_distance(np.radians(20)) < a.critical_distance(np.radians(30)) < lo
    with pytest.raises(ParameterError):
        a.critical_distance(np.pi / 2)
    with pytest.raises(ValueError):
        a.inverse(np.pi / 2)


def test_check_rejects_bad_candidates():
    with pytest.raises(ValueError, match="odd"):
        check_approach_angle(lambda l: -np.arctan(l) + 0.01 * l**2 - 0.0)
    with pytest.raises(ValueError, match="decreasing"):
        check_approach_angle(lambda l: np.arctan(l))
    with pytest.raises(ValueError, match="pi/2"):
        check_approach_angle(lambda l: -0.3 * l)


def test_gain_must_be_positive():
    with pytest.raises(ParameterError, match="k"):
        TanhApproach(k=0.0)
