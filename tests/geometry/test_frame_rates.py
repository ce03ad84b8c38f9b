"""The single implementation of the dynamic-frame quantities (geometry/frenet.py) against
finite differences of the geometric frame along trajectories.

Along a trajectory of the unicycle (2.1) with a time-varying ``v`` and ``omega`` and
the frame moving with (4.7), ``s_dot = v xi_dot``, on clothoid pieces (``dc/ds != 0``):
(2.10) (:func:`dynamic_frame_rates`) is the derivative of :func:`frame_coordinates`,
:func:`frame_velocity_rate` that of :func:`frame_velocity`, and :func:`lateral_rate` per unit
speed is the ``l_y`` rate divided by ``v``.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sharewalk.geometry import Path, dynamic_frame_rates, frame_coordinates
from sharewalk.geometry.frenet import frame_velocity, frame_velocity_rate, lateral_rate

#: continuous curvature, piecewise constant dc/ds (joints at s = 6 and 12 m)
CLOTHOIDS = Path.from_pieces(0.0, 0.0, 0.0, [(6.0, 0.0, 0.05), (6.0, 0.3, -0.05), (30.0, 0.0, 0.0)])
JOINTS = np.array([6.0, 12.0])
KAPPA_X = 1.3


def _speed(t):
    return 0.8 + 0.5 * np.sin(1.3 * t)


def _turn(t):
    return 0.3 * np.cos(0.9 * t + np.array([0.0, 1.0, 2.0]))


def _rhs(t, flat):
    x, y, th, s = flat.reshape(4, -1)
    f = frame_coordinates(CLOTHOIDS, s, x, y, th)
    v = _speed(t)
    return np.concatenate([v * np.cos(th), v * np.sin(th), _turn(t), v * frame_velocity(f.theta_tilde, f.l_x, KAPPA_X)])


@pytest.fixture(scope="module")
def trajectory():
    """(2.1) + (4.7) integrated from three off-path starts (one on each piece), sampled
    every ``dt``: times (T,) and states (T, 4, 3) = x, y, theta, s."""
    dt = 1e-3
    s0 = np.array([0.5, 4.0, 9.0])
    x0, y0, th0 = CLOTHOIDS.pose(s0)
    off = np.array([0.6, -0.4, 0.8])
    X0 = np.array([x0 - off * np.sin(th0), y0 + off * np.cos(th0), th0 + np.array([0.3, -0.2, 0.1]), s0 + 0.5])
    t = np.arange(6001) * dt
    sol = solve_ivp(_rhs, (0.0, t[-1]), X0.ravel(), method="DOP853", t_eval=t, rtol=1e-12, atol=1e-12)
    assert sol.success
    return t, sol.y.T.reshape(len(t), 4, -1), dt


def test_dynamic_rates_and_xi_ddot_match_finite_differences_along_trajectories(trajectory):
    t, X, dt = trajectory
    x, y, th, s = np.moveaxis(X, 1, 0)
    f = frame_coordinates(CLOTHOIDS, s, x, y, th)
    v = _speed(t)[:, None]
    omega = np.array([_turn(ti) for ti in t])
    xi = frame_velocity(f.theta_tilde, f.l_x, KAPPA_X)
    s_dot = v * xi
    rates = dynamic_frame_rates(f.kappa, f.l_x, f.l_y, f.theta_tilde, v, omega, s_dot)
    xi_ddot = frame_velocity_rate(f.theta_tilde, rates[2], rates[0], KAPPA_X)
    away = np.min(np.abs(s[1:-1, :, None] - JOINTS), axis=-1) > 0.01  # dc/ds jumps at the joints
    crossed = (s.min(axis=0) < JOINTS[:, None]) & (s.max(axis=0) > JOINTS[:, None])
    assert crossed.any(axis=1).all()
    assert np.all(np.abs(f.theta_tilde) < 3.0)  # no wrap at +-pi inside the differences
    for rate, coordinate in zip(rates, (f.l_x, f.l_y, f.theta_tilde), strict=True):
        fd = (coordinate[2:] - coordinate[:-2]) / (2 * dt)
        assert np.max(np.abs(fd - rate[1:-1])[away]) < 1e-6
    fd_xi = (xi[2:] - xi[:-2]) / (2 * dt)
    assert np.max(np.abs(fd_xi - xi_ddot[1:-1])[away]) < 1e-5
    assert np.max(np.abs(xi_ddot)) > 0.1  # not trivially small
    # the l_y row is v times the rate per unit speed (the lateral term of gamma (5.6))
    assert np.allclose(rates[1], v * lateral_rate(f.kappa, f.l_x, f.theta_tilde, 1.0, xi), rtol=1e-12, atol=1e-14)


def test_in_range_coordinates_equal_the_clamped_ones():
    path = Path.clothoid_spline([[0, 0], [4, 2], [8, -1], [12, 1]])
    rng = np.random.default_rng(0)
    s = rng.uniform(0.0, path.length, 200)
    x, y, th = rng.uniform(-2, 14, 200), rng.uniform(-4, 4, 200), rng.uniform(-4, 4, 200)
    fast = frame_coordinates(path, s, x, y, th, in_range=True)
    for a, b in zip(fast, frame_coordinates(path, s, x, y, th), strict=True):
        assert np.array_equal(a, b)
    beyond = frame_coordinates(path, np.array([-1.0, path.length + 1.0]), x[:2], y[:2], th[:2])
    ends = frame_coordinates(path, np.array([0.0, path.length]), x[:2], y[:2], th[:2])
    assert np.array_equal(beyond.l_x, ends.l_x)  # the default clamps s to [0, L]
