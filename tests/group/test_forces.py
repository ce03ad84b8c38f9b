"""The social forces of thesis §9.4-9.5 and Theorem 10 (§9.3.2)."""

import math

import numpy as np
import pytest

from sharewalk.group.field import ObstacleField
from sharewalk.group.forces import attraction, cohesion, potential, social_forces, walker_repulsion
from sharewalk.group.params import CohesionParams, ForceParams
from sharewalk.planning import load_bundled_map

F = ForceParams()


@pytest.fixture(scope="module")
def field():
    return ObstacleField.from_map(load_bundled_map("department"), range_m=F.obstacle_range)


def test_attraction_has_magnitude_kappa_a_towards_the_waypoint():
    fx, fy = attraction(np.array([0.0, 5.0]), np.array([0.0, 5.0]), np.array([3.0, 5.0]), np.array([4.0, 5.0]), 2.0)
    np.testing.assert_allclose((fx[0], fy[0]), (1.2, 1.6))
    assert (fx[1], fy[1]) == (0.0, 0.0)  # at the waypoint: no direction


def test_cohesion_is_piecewise_linear_between_d1_and_d2():
    """F_c = 0 for d_c <= d_1, F_max (d_c - d_1) / (d_2 - d_1) between, F_max beyond (§9.4)."""
    p = CohesionParams(d1=1.0, d2=3.0, f_max=2.0)
    d = np.array([0.0, 1.0, 2.0, 3.0, 10.0])
    fx, fy, dc = cohesion(-d, np.zeros(5), np.zeros(5), np.zeros(5), p)
    np.testing.assert_allclose(fx, [0.0, 0.0, 1.0, 2.0, 2.0])
    np.testing.assert_allclose(dc, d)


def test_walker_repulsion_is_pairwise_within_each_group_only():
    """U_h = U_0 exp(-d/R) between the walkers of one group; stacked groups (Monte Carlo)
    do not feel each other; the pair forces are opposite."""
    px = np.array([0.0, 1.0, 0.0, 1.0])
    py = np.zeros(4)
    fx, fy, nearest = walker_repulsion(px, py, np.ones(4, dtype=bool), 2, F.u0_h, F.r_h)
    mag = F.u0_h / F.r_h * math.exp(-1.0 / F.r_h)
    np.testing.assert_allclose(fx, [-mag, mag, -mag, mag])
    np.testing.assert_allclose(nearest, 1.0)
    gone = np.array([True, False, True, True])
    fx, _, nearest = walker_repulsion(px, py, gone, 2, F.u0_h, F.r_h)
    assert fx[0] == 0.0 and nearest[0] == math.inf


def test_permanent_and_transient_forces(field):
    """F_per = F_a + sum(F_obs + F_vortex) and F_tot = F_per + F_c + sum F_h (§9.5.3, §9.6)."""
    px = np.array([5.0, 6.0, 20.0])
    py = np.array([7.3, 7.0, 7.3])
    f = social_forces(px, py, np.full(3, 28.0), np.full(3, 7.3), np.full(3, 10.0), np.full(3, 7.2),
                      np.ones(3, dtype=bool), 3, field, F, CohesionParams())
    per = f.permanent
    np.testing.assert_allclose(per[0], f.a[0] + f.obs[0] + f.vortex[0])
    np.testing.assert_allclose(f.total[1], per[1] + f.c[1] + f.h[1])
    np.testing.assert_allclose(np.hypot(*f.a), F.kappa_a)
    assert f.c[0][2] < 0.0  # the far walker is pulled back towards the centroid


def test_forces_are_the_negative_gradient_of_the_potential(field):
    """F_a + F_obs = -grad U (the vortex, turned 90 degrees, is not a gradient)."""
    rng = np.random.default_rng(3)
    pts = rng.uniform([1.0, 6.5], [29.0, 8.1], size=(50, 2))
    x, y = pts.T
    wx, wy = np.full(50, 28.0), np.full(50, 7.3)
    no_vortex = ForceParams(vortex=False)
    f = social_forces(x, y, wx, wy, x, y, np.ones(50, dtype=bool), 50, field, no_vortex, CohesionParams())
    h = 1e-6
    gx = (potential(x + h, y, wx, wy, field, F) - potential(x - h, y, wx, wy, field, F)) / (2 * h)
    gy = (potential(x, y + h, wx, wy, field, F) - potential(x, y - h, wx, wy, field, F)) / (2 * h)
    np.testing.assert_allclose(f.a[0] + f.obs[0], -gx, atol=1e-5)
    np.testing.assert_allclose(f.a[1] + f.obs[1], -gy, atol=1e-5)


@pytest.mark.slow
def test_theorem10_the_potential_decreases_while_the_heading_is_in_the_cone(field):
    """Theorem 10: if h . h_U in (0, 1] with h_U = -grad U / |grad U| (9.5), then
    dU/dt = -v |grad U| h_U . h < 0 (9.7): walkers moving in any direction of the cone
    (here up to 80 degrees off h_U, changing at random) see U fall at every step."""
    rng = np.random.default_rng(7)
    n = 40
    x = rng.uniform(2.0, 12.0, n)
    y = rng.uniform(6.7, 7.9, n)
    wx, wy = np.full(n, 27.0), np.full(n, 7.3)
    p = ForceParams(vortex=False)
    u = potential(x, y, wx, wy, field, p)
    step = 0.005
    for _ in range(300):
        f = social_forces(x, y, wx, wy, x, y, np.ones(n, dtype=bool), n, field, p, CohesionParams())
        gx, gy = f.a[0] + f.obs[0], f.a[1] + f.obs[1]
        psi = np.arctan2(gy, gx) + rng.uniform(-math.radians(80), math.radians(80), n)
        x, y = x + step * np.cos(psi), y + step * np.sin(psi)
        u_next = potential(x, y, wx, wy, field, p)
        assert np.all(u_next < u)
        u = u_next
    assert np.all(field.distance(x, y) > 0.0)
