"""The authority-sharing automaton of thesis §9.6 (Fig 9.8) and the attitude controller
(9.10) with Theorems 10-11 (§9.3)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from sharewalk.group.controller import (
    MODE_BRAKING,
    MODE_ROBOT,
    MODE_ROBOT_MINIMUM,
    MODE_USER,
    SocialForceController,
    attitude_rate,
    automaton,
)
from sharewalk.group.forces import Forces
from sharewalk.group.params import SocialForceParams

P = SocialForceParams()
Z = np.zeros(1)


def forces(per=(1.0, 0.0), transient=(0.0, 0.0)):
    """Forces with the permanent part ``per`` (all in F_a) and the transient ``transient``
    (all in F_c)."""
    a = (np.array([per[0]]), np.array([per[1]]))
    c = (np.array([transient[0]]), np.array([transient[1]]))
    return Forces(a=a, obs=(Z, Z), vortex=(Z, Z), h=(Z, Z), c=c, obstacle_distance=np.full(1, np.inf),
                  nearest_walker=np.full(1, np.inf))


def auto(q, hx, hy, f, p=P):
    """One transition with the thresholds of ``p``."""
    return automaton(q, hx, hy, f.total, f.permanent, math.cos(p.theta1), math.cos(p.theta2), p.force_min)


def heading(angle):
    return np.array([math.cos(angle)]), np.array([math.sin(angle)])


# ------------------------------------------------------------------ §9.6.4 hysteresis
def test_robot_takes_the_steering_strictly_below_cos_theta2():
    """'omega = omega_robot if h . h_U < cos Theta' (§9.6.3), entered at Theta_2."""
    hx, hy = heading(P.theta2)  # h . h_U = cos(Theta_2) exactly, h_U = (1, 0)
    assert hx[0] * 1.0 + hy[0] * 0.0 == math.cos(P.theta2)
    q, lm, _, _ = auto(np.array([False]), hx, hy, forces())
    assert not q[0] and not lm[0]
    below = np.array([np.nextafter(hx[0], 0.0)])
    q, _, _, _ = auto(np.array([False]), below, hy, forces())
    assert q[0]


def test_user_gets_the_steering_back_at_cos_theta1():
    """Hysteresis Theta_2 > Theta_1 (§9.6.4): the robot steers until h . h_U >= cos Theta_1."""
    hx, hy = heading(P.theta1)
    q, _, _, _ = auto(np.array([True]), hx, hy, forces())
    assert not q[0]
    q, _, _, _ = auto(np.array([True]), np.array([np.nextafter(hx[0], 0.0)]), hy, forces())
    assert q[0]
    # between the thresholds the state is kept: robot stays robot, user stays user
    hx, hy = heading(0.5 * (P.theta1 + P.theta2))
    assert auto(np.array([True]), hx, hy, forces())[0][0]
    assert not auto(np.array([False]), hx, hy, forces())[0][0]


def test_local_minimum_when_the_transient_force_turns_the_total_against_the_permanent():
    """§9.6.1 case 2: brake when h_per . h_tot < 0 (strictly); then h_U = h_per (§9.6.2)."""
    hx, hy = heading(0.0)
    # F_tot = (0, 1): h_per . h_tot = 0, not below
    q, lm, ux, uy = auto(np.array([False]), hx, hy, forces(transient=(-1.0, 1.0)))
    assert not lm[0] and (ux[0], uy[0]) == (0.0, 1.0)
    q, lm, ux, uy = auto(np.array([False]), hx, hy, forces(transient=(np.nextafter(-1.0, -2.0), 1.0)))
    assert lm[0] and (ux[0], uy[0]) == (1.0, 0.0)
    assert not q[0]  # the heading is the permanent force's: braking mode, the user steers


def test_local_minimum_when_the_total_force_is_small():
    """§9.6.1 case 3: brake when |F_tot| < F_bar (strictly)."""
    hx, hy = heading(0.0)
    at = forces(per=(P.force_min, 0.0))
    assert not auto(np.array([False]), hx, hy, at)[1][0]
    below = forces(per=(np.nextafter(P.force_min, 0.0), 0.0))
    assert auto(np.array([False]), hx, hy, below)[1][0]


def test_modes_and_commands_of_the_four_states():
    """Fig 9.8 as §9.8.3 numbers it: IV user, III robot (reorient + brake), II braking
    (user steers), I robot towards h_per; a_robot = -kappa_b v (9.12)."""
    c = SocialForceController([[100.0, 0.0]], 1)
    from sharewalk.contract import Observation

    def run(theta, v=1.0, q=False):
        obs = Observation(t=0.0, x=np.zeros(1), y=np.zeros(1), theta=np.array([theta]), v=np.array([v]),
                          omega=np.zeros(1))
        s = c.init(1, obs)
        s = s._replace(q=np.array([float(q)]))
        return c.step(s, obs, 0.007)[1]

    user = run(0.0)
    assert user.signals["mode"][0] == MODE_USER and user.authority[0] == 0.0
    assert user.actuators["brake"][0] == 0.0 and user.actuators["steer"][0] == 0.0
    robot = run(0.5)  # 29 deg off the waypoint: robot steers back (clockwise) and brakes
    assert robot.signals["mode"][0] == MODE_ROBOT and robot.authority[0] == 1.0
    assert robot.actuators["steer"][0] == 1.0 and robot.omega[0] < 0.0
    assert robot.actuators["brake_accel"][0] == pytest.approx(-P.kappa_b * 1.0)
    still = run(0.5, v=0.0)
    assert still.actuators["brake"][0] == 1.0 and still.actuators["brake_accel"][0] == 0.0  # never backwards
    # a vanishing permanent force (the waypoint reached): a local minimum, braking, no turn
    q, lm, ux, uy = auto(np.array([False]), *heading(0.3), forces(per=(0.0, 0.0)), P)
    assert lm[0] and not q[0] and (ux[0], uy[0]) == pytest.approx((math.cos(0.3), math.sin(0.3)))
    assert MODE_BRAKING == 2 and MODE_ROBOT_MINIMUM == 1


def test_a_broken_observation_releases_the_walker():
    from sharewalk.contract import Observation

    c = SocialForceController([[10.0, 0.0]], 2)
    obs = Observation(t=0.0, x=np.array([0.0, np.nan]), y=np.array([0.0, 1.0]), theta=np.array([1.0, 1.0]),
                      v=np.ones(2), omega=np.zeros(2))
    s, cmd = c.step(c.init(2, obs), obs, 0.007)
    assert cmd.authority[1] == 0.0 and cmd.actuators["brake"][1] == 0.0 and cmd.actuators["steer"][1] == 0.0
    assert np.all(np.isfinite(cmd.omega)) and all(np.all(np.isfinite(a)) for a in cmd.actuators.values())
    assert cmd.signals["F_h_x"][0] == 0.0  # the broken walker exerts no force


# ------------------------------------------------------------------ Theorem 11
def _convergence_times(psi0, kappa, alpha, dt=1e-4, tol=1e-8, t_max=20.0):
    """Integrate the heading errors ``psi0`` (an array) under (9.10) with h_U constant
    (exact rotation per step): the first time each has 1 - cos(psi) < tol."""
    psi = np.array(psi0, dtype=float)
    done = np.full(psi.shape, np.inf)
    one, zero = np.ones(psi.shape), np.zeros(psi.shape)
    t = 0.0
    while t < t_max:
        fresh = (1.0 - np.cos(psi) < tol) & np.isinf(done)
        done[fresh] = t
        if np.isfinite(done).all():
            break
        psi = psi + attitude_rate(np.cos(psi), np.sin(psi), one, zero, kappa, alpha) * dt
        t += dt
    return done


def _exact_time(v0, kappa, alpha, tol=1e-8):
    """The time of (9.11) from V0 down to ``tol``: with h_U fixed the heading error psi
    obeys psi' = -kappa V^alpha sign(psi), V = 1 - cos psi = 2 sin^2(psi / 2), so
    t = int dpsi / (kappa V^alpha) (the same as int dV / (kappa V^alpha |h x h_U|))."""
    lo, hi = math.acos(1.0 - tol), math.acos(1.0 - v0)
    return quad(lambda p: 1.0 / (kappa * (2.0 * math.sin(0.5 * p) ** 2) ** alpha), lo, hi, limit=200)[0]


def _check_theorem11(alpha, psi0_deg, dt):
    kappa = 1.0
    psi0 = np.radians(psi0_deg)
    v0 = 1.0 - np.cos(psi0)
    times = _convergence_times(np.concatenate([psi0, -psi0]), kappa, alpha, dt=dt)
    for i, v in enumerate(v0):
        bound = v ** (0.5 - alpha) / (kappa * (0.5 - alpha))
        exact = _exact_time(v, kappa, alpha)
        assert exact <= bound
        assert times[i] <= bound
        assert times[i] == pytest.approx(exact, abs=10 * dt + 1e-3)
        assert times[i + len(v0)] == pytest.approx(times[i], abs=2 * dt)  # both sides converge alike


def test_theorem11_finite_time_within_the_bound():
    """Theorem 11: from V < 1, dV/dt <= -kappa V^(alpha + 1/2), so V reaches 0 by
    T = V0^(1/2 - alpha) / (kappa (1/2 - alpha)); the simulated convergence takes the
    exact time of (9.11), which is within that bound."""
    _check_theorem11(0.25, [20.0, 60.0, 89.0], dt=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("alpha", [0.1, 0.25, 0.45])
def test_theorem11_finite_time_for_every_alpha(alpha):
    """Theorem 11 for alpha across (0, 1/2), finer steps."""
    _check_theorem11(alpha, [20.0, 60.0, 89.0], dt=1e-4)


@pytest.mark.slow
def test_theorem11_from_any_heading_but_the_antipodal():
    """Almost global: from V >= 1 the heading still converges in finite time (the time of
    (9.11)); only h(0) . h_U = -1 stays (sign(0) = 0)."""
    alpha, kappa = 0.25, 1.0
    psi0 = np.radians([120.0, 170.0, 179.0])
    times = _convergence_times(psi0, kappa, alpha)
    for p, t in zip(psi0, times, strict=True):
        assert t == pytest.approx(_exact_time(1.0 - math.cos(p), kappa, alpha), abs=0.02)
    assert attitude_rate(np.array([-1.0]), np.array([0.0]), np.ones(1), np.zeros(1), kappa, alpha)[0] == 0.0


def test_attitude_rate_turns_the_short_way_with_magnitude_kappa_v_alpha():
    h = np.array([math.cos(0.3)]), np.array([math.sin(0.3)])
    w = attitude_rate(*h, np.ones(1), np.zeros(1), 2.0, 0.25)[0]
    assert w == pytest.approx(-2.0 * (1.0 - math.cos(0.3)) ** 0.25)
    assert attitude_rate(np.ones(1), np.zeros(1), np.ones(1), np.zeros(1), 2.0, 0.25)[0] == 0.0
