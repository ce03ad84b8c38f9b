"""Static (2.8) and dynamic (2.10) Frenet frames with the frame velocity (4.7)."""

import numpy as np
import pytest

from helpers import closed_loop
from sharewalk.control import AttitudeLaw, AttitudeLawParams, FrameState, Observation
from sharewalk.geometry import Path, dynamic_frame_rates, frame_coordinates, static_frame_rates


@pytest.mark.parametrize("path, start", [
    (Path.line([0, 0], [60, 0]), (0.5, -1.0, 0.1)),
    (Path.arc([0, 0], 8.0, -np.pi / 2, 1.8 * np.pi), (0.5, -9.0, 0.1)),
], ids=["line", "circle"])
def test_dynamic_frame_with_4_7_converges_to_static_projection(path, start):
    """§2.2.2 and Theorem 3: s_dot = v (cos(theta~) + kappa_x l_x) drives l_x to 0, where
    the dynamic frame coincides with the closest point (l_y = l). The frame starts 2 m
    ahead of the closest point; the walker is steered onto the path by law (6.2)."""
    law = AttitudeLaw(path, AttitudeLawParams(kappa=2.0, kappa_x=1.0))
    s0 = path.project(start[0], start[1]).s + 2.0
    log = closed_loop(law, path, start, lambda t: 1.0, 25.0, state=FrameState(np.atleast_1d(s0)))
    assert abs(log["l_x"][0]) > 1.5
    x, y, th, state = log["final"]
    f = frame_coordinates(path, state.s, x, y, th)
    pr = path.project(x, y)
    assert abs(f.l_x[0]) < 1e-3
    assert f.l_y[0] == pytest.approx(pr.l[0], abs=1e-3)
    assert state.s[0] == pytest.approx(pr.s[0], abs=1e-3)


def test_frame_4_7_keeps_an_offset_on_a_curve_away_from_the_path():
    """(4.7) has no 1/(1 - c l_y) factor: off a curved path l_x settles at
    c l_y cos(theta~) / (kappa_x (1 - c l_y)), bounded as Theorem 3 states, not zero."""
    path = Path.arc([0, 0], 8.0, -np.pi / 2, 1.8 * np.pi)
    kappa_x, dt = 1.0, 0.007
    s = np.array([0.0])
    for k in range(int(20 / dt)):  # a walker on the concentric circle of radius 7 m
        ang = -np.pi / 2 + (k * dt) / 7.0
        x, y, th = 7 * np.cos(ang), 7 * np.sin(ang), ang + np.pi / 2
        f = frame_coordinates(path, s, np.array([x]), np.array([y]), np.array([th]))
        s = s + (np.cos(f.theta_tilde) + kappa_x * f.l_x) * dt
    c, ly = 1 / 8.0, f.l_y[0]
    assert ly == pytest.approx(1.0, abs=1e-2)
    assert f.l_x[0] == pytest.approx(c * ly / (kappa_x * (1 - c * ly)), rel=0.02)


def test_dynamic_rates_match_finite_differences_of_the_geometry():
    """(2.10) is the derivative of the geometric frame coordinates."""
    path = Path.clothoid_spline([[0, 0], [4, 2], [8, -1], [12, 1]])
    x, y, th, s = np.array([3.0]), np.array([2.4]), np.array([0.4]), np.array([3.2])
    v, omega, s_dot = np.array([0.9]), np.array([0.3]), np.array([0.7])
    h = 1e-6
    f0 = frame_coordinates(path, s, x, y, th)
    x1, y1, th1 = x + v * np.cos(th) * h, y + v * np.sin(th) * h, th + omega * h
    f1 = frame_coordinates(path, s + s_dot * h, x1, y1, th1)
    rates = dynamic_frame_rates(f0.kappa, f0.l_x, f0.l_y, f0.theta_tilde, v, omega, s_dot)
    fd = [(f1.l_x - f0.l_x) / h, (f1.l_y - f0.l_y) / h, (f1.theta_tilde - f0.theta_tilde) / h]
    for r, d in zip(rates, fd, strict=False):
        assert r[0] == pytest.approx(d[0], abs=1e-4)


def test_static_rates_match_the_moving_closest_point():
    path = Path.arc([0, 0], 5.0, -np.pi / 2, 2.0)
    x, y, th = np.array([0.3]), np.array([-4.0]), np.array([0.2])
    v, omega = np.array([1.0]), np.array([0.1])
    h = 1e-6
    p0 = path.project(x, y)
    p1 = path.project(x + v * np.cos(th) * h, y + v * np.sin(th) * h)
    s_dot, l_dot, _ = static_frame_rates(p0.kappa, p0.l, th - p0.theta_d, v, omega)
    assert s_dot[0] == pytest.approx((p1.s - p0.s)[0] / h, rel=1e-3)
    assert l_dot[0] == pytest.approx((p1.l - p0.l)[0] / h, rel=1e-3)


def test_static_rates_singular_at_curvature_centre():
    s_dot, _, _ = static_frame_rates(np.array([0.5]), np.array([2.0]), np.array([0.0]),
                                     np.array([1.0]), np.array([0.0]))
    assert not np.isfinite(s_dot[0])


def test_dynamic_frame_does_not_jump_near_the_curvature_centre():
    """Fig 2.6: crossing the centre of an arc, the closest point jumps along the path, but
    the dynamic frame's s, integrated from (4.7), moves at most |s_dot| dt per step."""
    path = Path.arc([0, 0], 2.0, -np.pi / 2, 1.5 * np.pi)
    law = AttitudeLaw(path)
    dt = 0.007
    xs = np.linspace(-0.3, 0.3, 200)  # a walker sliding past the centre at 1 m/s
    state = FrameState(np.array([1.0]))
    s_dyn, s_static = [], []
    for x in xs:
        obs = Observation(0.0, np.array([x]), np.array([0.0]), np.array([0.0]), np.ones(1), np.zeros(1))
        state, _ = law.step(state, obs, dt)
        s_dyn.append(state.s[0])
        s_static.append(float(path.project(x, 0.0).s))
    assert np.max(np.abs(np.diff(s_static))) > 1.0  # the static frame jumps
    assert np.max(np.abs(np.diff(s_dyn))) < 3.0 * dt  # |s_dot| <= v (1 + kappa_x |l_x|) with |l_x| <= 2
