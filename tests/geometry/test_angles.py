"""Angle difference of thesis §2.2.5 (Listing 2.1)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sharewalk.geometry.angles import angle_diff, wrap_angle

D = np.deg2rad


@pytest.mark.parametrize("beta, alpha, expected", [
    (360.0, 0.0, 0.0),      # §2.2.5: 360 - 0 = 0
    (-170.0, 20.0, 170.0),  # -170 - 20 = 170
    (179.0, -179.0, -2.0),  # 179 - (-179) = -2
    (179.0, -90.0, -91.0),  # the unwinding example: -91, not +269
])
def test_listing_2_1_examples(beta, alpha, expected):
    assert np.degrees(angle_diff(D(beta), D(alpha))) == pytest.approx(expected, abs=1e-9)


def test_half_turn_maps_to_plus_pi():
    assert angle_diff(np.pi, 0.0) == pytest.approx(np.pi)
    assert angle_diff(0.0, np.pi) == pytest.approx(np.pi)
    assert wrap_angle(-np.pi) == pytest.approx(np.pi)


@given(st.floats(-1e4, 1e4), st.floats(-1e4, 1e4))
def test_difference_in_half_open_interval(beta, alpha):
    d = float(angle_diff(beta, alpha))
    assert -np.pi < d <= np.pi
    # same direction as the true difference modulo 2 pi
    assert np.cos(d) == pytest.approx(np.cos(beta - alpha), abs=1e-6)
    assert np.sin(d) == pytest.approx(np.sin(beta - alpha), abs=1e-6)


def test_vectorized():
    out = angle_diff(np.array([0.0, 3.0, -3.0]), np.array([0.0, -3.0, 3.0]))
    assert out.shape == (3,)
    assert out[1] == pytest.approx(6.0 - 2 * np.pi)
