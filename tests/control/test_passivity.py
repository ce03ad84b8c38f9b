"""Simulated passivity (thesis chapter 6): forward velocity (6.1)/(6.6), the hybrid
automaton (6.4)-(6.12) and the never-pulling guarantee."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sharewalk._params import ParameterError
from sharewalk.control import Observation, PassivityParams, SimulatedPassivity
from sharewalk.control.passivity import forward_velocity, projection_selected, user_window
from sharewalk.geometry import Path
from sharewalk.models import DiffDriveHardware, DiffDriveWalker, UserIntent, WalkerGeometry
from sharewalk.sim import SimSettings, simulate_walkers
from sharewalk.users import ConstantSpeed, DriftSteering, SimulatedUser, StopAndGo

B_AXLE = 0.56
D = math.radians


def runs_of(flag: np.ndarray) -> list[tuple[int, int]]:
    """(start, length) of each run of True."""
    out, start = [], None
    for k, f in enumerate(flag):
        if f and start is None:
            start = k
        elif not f and start is not None:
            out.append((start, k - start))
            start = None
    if start is not None:
        out.append((start, len(flag) - start))
    return out


def test_velocity_projection_puts_the_fastest_wheel_at_v_user():
    """§6.3.1 with slip 2: v* = v_user - |omega*| b/2, so the fastest wheel moves at
    v_user exactly (omega* = c v* of (6.2))."""
    v_hat = np.array([1.0, 0.7, 0.7, 0.0])
    c = np.array([0.0, 0.8, -2.5, 3.0])
    v = forward_velocity(v_hat, c, np.ones(4), alpha=0.37, axle_length=B_AXLE)
    omega = c * v
    assert np.allclose(v + np.abs(omega) * B_AXLE / 2, v_hat)
    assert np.allclose(v, v_hat - np.abs(omega) * B_AXLE / 2)


def test_braking_actuation_slows_to_alpha_v_user_and_never_lets_a_wheel_pass_it():
    """§6.3.2: v* = alpha v_user; the documented deviation slows further when a sharp
    correction would push the fastest wheel above v_user."""
    v_hat = np.ones(3)
    c = np.array([0.5, 2.0 * (1 - 0.37) / B_AXLE, 10.0])  # gentle, at the limit, sharp
    v = forward_velocity(v_hat, c, np.zeros(3), alpha=0.37, axle_length=B_AXLE)
    assert v[0] == pytest.approx(0.37) and v[1] == pytest.approx(0.37)
    assert v[2] < 0.37
    assert np.all(v + np.abs(c * v) * B_AXLE / 2 <= v_hat + 1e-12)


def test_h_selects_the_projection_exactly_when_the_turn_change_is_within_omega():
    """(6.1): projection when |omega - omega*| <= Omega, braking when it is larger."""
    omega_star = np.array([0.25, 0.25, 0.25])  # binary-exact values: the threshold itself is hit
    omega = omega_star + np.array([0.125, 0.125 + 1e-9, -0.125])
    assert list(projection_selected(omega, omega_star, 0.125)) == [1.0, 0.0, 1.0]


def test_user_window_follows_6_12_and_never_exceeds_its_maximum():
    """(6.12): T_U = min(a1 / (a2 |v| + a3 |omega|), T_U^max); T_U^max for a still walker."""
    p = PassivityParams()
    v = np.array([0.0, 0.1, 0.8, 1.5])
    om = np.array([0.0, 0.0, 0.3, -0.5])
    t = user_window(p, v, om)
    assert t[0] == p.user_window_max and t[1] == p.user_window_max  # 2 / 0.2 = 10 s is capped
    assert t[2] == pytest.approx(2 / (2 * 0.8 + 0.3)) and t[3] == pytest.approx(2 / (3.0 + 0.5))
    fixed = user_window(PassivityParams(adaptive_user_window=False, user_window_max=1.0), v, om)
    assert np.all(fixed == 1.0)


def test_table_6_2_defaults_and_validation():
    p = PassivityParams()
    assert (p.alpha, p.omega_threshold, p.robot_window, p.user_window_max) == (0.37, 0.08, 2.0, 4.0)
    assert math.degrees(p.theta_q1) == pytest.approx(8) and math.degrees(p.theta_q2) == pytest.approx(15)
    assert (p.a1, p.a2, p.a3) == (2.0, 2.0, 1.0)
    with pytest.raises(ParameterError) as err:
        PassivityParams(theta_q1=D(20), theta_q2=D(10))
    assert err.value.field == "theta_q2"


def test_a_still_walker_is_never_turned():
    """§6.4: omega* is linear in v; with the user's pace measured as 0 the robot commands
    both wheels to stand still, whatever the error."""
    path = Path.line((0, 0), (10, 0))
    ctrl = SimulatedPassivity(path, PassivityParams())
    obs = Observation(0.0, np.array([2.0]), np.array([-1.0]), np.array([-1.2]), np.zeros(1), np.zeros(1))
    state = ctrl.init(1, obs)._replace(q=np.ones(1), p=np.ones(1), estimated=np.ones(1), motors=np.ones(1))
    state, cmd = ctrl.step(state, obs, 0.007)
    assert cmd.authority[0] == 1.0
    assert cmd.actuators["motor_right"][0] == 0.0 and cmd.actuators["motor_left"][0] == 0.0
    assert cmd.omega[0] == 0.0


def _run(params, steering, speed=None, duration=30.0, batch=1, seed=0, hardware=None, path=None, pose=(0, 1.5, 0.6)):
    path = path or Path.from_waypoints([(0, 0), (8, 2), (16, -2), (24, 0), (32, 3)])
    walker = DiffDriveWalker(WalkerGeometry(), hardware)
    ctrl = SimulatedPassivity(path, params, axle_length=walker.geometry.axle_length,
                              wheel_radius=walker.geometry.wheel_radius)
    user = SimulatedUser(path, speed or ConstantSpeed(mean=0.9), steering)
    return simulate_walkers(path, walker, user, ctrl, np.tile(pose, (batch, 1)),
                            SimSettings(duration=duration, stop_at_path_end=False), seed=seed)


@pytest.mark.slow
def test_windows_respect_t_r_and_t_u():
    """§6.5.2: no robot window lasts longer than T_R; a user window lasts T_U unless q
    drops to 0 (here q stays 1 for an uncooperative user, so each user window between two
    robot windows lasts T_U, within a step)."""
    p = PassivityParams(robot_window=1.5, user_window_max=1.0, adaptive_user_window=False)
    r = _run(p, DriftSteering(sigma=0.05, bias=0.6))
    w = r.walker(0)
    dt = 0.007
    robot = w["authority"] > 0.5
    windows = runs_of(robot)
    assert len(windows) >= 5
    assert max(n for _, n in windows) * dt <= p.robot_window + 1e-9
    # with q held at 1 the robot keeps its window to the end: T_R within a step
    full = [n for s, n in windows if s + n < len(robot) and w["ctrl.q"][s:s + n + 1].min() > 0.5]
    assert full and all(abs(n * dt - p.robot_window) <= dt for n in full)
    gaps = runs_of(~robot)[1:-1]  # user windows between robot windows
    q_one = [n for s, n in gaps if w["ctrl.q"][s - 1:s + n + 1].min() > 0.5]
    assert q_one and all(abs(n * dt - 1.0) <= dt + 1e-9 for n in q_one)


@pytest.mark.slow
def test_adaptive_user_window_is_set_by_6_12_at_each_window_start():
    p = PassivityParams()
    r = _run(p, DriftSteering(sigma=0.05, bias=0.5), duration=25.0)
    w = r.walker(0)
    t_u = w["ctrl.t_u"]
    assert np.all(t_u <= p.user_window_max + 1e-12)
    changes = np.flatnonzero(np.diff(t_u) != 0) + 1
    assert len(changes) >= 3
    expected = user_window(p, w["ctrl.v_hat"][changes], w["ctrl.omega_hat"][changes])
    assert np.allclose(t_u[changes], expected)
    assert t_u[changes].min() < p.user_window_max  # at 0.9 m/s (6.12) gives about 1.1 s


@pytest.mark.slow
def test_q_dropping_hands_back_at_once():
    """(6.10): when q jumps to 0 the robot window ends immediately (p+ = 0)."""
    r = _run(PassivityParams(robot_window=3.0), DriftSteering(sigma=0.2), duration=30.0)
    w = r.walker(0)
    robot = w["authority"] > 0.5
    q = w["ctrl.q"] > 0.5
    assert not np.any(robot & ~q)
    assert np.all((w["ctrl.p"] > 0.5) | ~robot)


@pytest.mark.slow
@settings(max_examples=15, deadline=None)
@given(bias=st.floats(-0.8, 0.8), sigma=st.floats(0.0, 0.5), speed=st.floats(0.2, 1.4),
       q1=st.floats(2.0, 20.0), gap=st.floats(1.0, 30.0), alpha=st.floats(0.0, 1.0),
       t_r=st.floats(0.2, 3.0), omega_thr=st.floats(0.01, 0.5), seed=st.integers(0, 1000))
def test_the_user_is_never_pulled(bias, sigma, speed, q1, gap, alpha, t_r, omega_thr, seed):
    """Issue 4, point 6: during robot control no rear wheel is commanded faster than the
    estimated v_user, whichever branch of (6.1) is active, and the walker never moves
    backwards."""
    p = PassivityParams(theta_q1=D(q1), theta_q2=D(q1 + gap), alpha=alpha, robot_window=t_r,
                        omega_threshold=omega_thr)
    r = _run(p, DriftSteering(sigma=sigma, bias=bias), ConstantSpeed(mean=speed), duration=8.0, seed=seed)
    ratio = r.metrics["max_wheel_speed_ratio"]
    w = r.walker(0)
    assert (ratio is None) == (not np.any(w["authority"] > 0.5))  # None: the robot never drove
    assert ratio is None or ratio <= 1.0 + 1e-9
    assert np.all(w["v"] >= -1e-12)
    assert np.all(np.isfinite(w["ref_right"])) and np.all(np.isfinite(w["ref_left"]))
    robot = w["authority"] > 0.5
    fastest = 0.1 * np.maximum(w["ref_right"], w["ref_left"])
    assert np.all(fastest[robot] <= w["ctrl.v_hat"][robot] + 1e-9)
    assert np.all(np.minimum(w["ref_right"], w["ref_left"]) >= -1e-12)  # no wheel driven backwards


@pytest.mark.slow
def test_the_speed_estimate_converges_to_the_users_speed():
    """§6.5: v_user is estimated from the encoders while the user holds the authority.
    With the default encoder noise (6.3 mm/s per wheel) the estimate of a steady 0.9 m/s
    pace is within 1 cm/s of it."""
    r = _run(PassivityParams(), DriftSteering(sigma=0.1, bias=0.3), ConstantSpeed(mean=0.9), duration=20.0, batch=4)
    for m in r.per_walker:
        assert m["speed_estimate_rmse_mps"] < 0.01
    w = r.walker(0)
    ready = w["ctrl.estimated"] > 0.5
    assert ready.any()
    assert np.max(np.abs(w["ctrl.v_hat"][ready] - 0.9)) < 0.01
    # the robot really drives at that pace: the walker's speed over the user's, 1 at most
    assert 0.3 < r.metrics["mean_speed_ratio"] <= 1.0


@pytest.mark.slow
def test_no_robot_window_before_the_pace_is_known_and_a_stopping_user():
    """The robot never acts before a user window measured the pace; a user who stops
    (stop-and-go) is measured at 0 and then never driven."""
    speed = StopAndGo(mean=0.8, stops=((4.0, 6.0),))
    r = _run(PassivityParams(user_window_max=1.0, adaptive_user_window=False), DriftSteering(sigma=0.05, bias=0.5),
             speed, duration=20.0)
    w = r.walker(0)
    first = np.flatnonzero(w["authority"] > 0.5)
    assert first.size and w["t"][first[0]] >= 1.0 - 0.007
    assert np.all(w["v"] >= 0.0)


def test_encoder_noise_free_walker_estimates_exactly():
    r = _run(PassivityParams(), DriftSteering(sigma=0.0, bias=0.4), ConstantSpeed(mean=0.7), duration=10.0,
             hardware=DiffDriveHardware(encoder_noise=0.0))
    assert r.metrics["speed_estimate_rmse_mps"] < 1e-9


@settings(max_examples=40, deadline=None)
@given(x=st.floats(allow_nan=True, allow_infinity=True, width=64),
       v=st.floats(allow_nan=True, allow_infinity=True, width=64),
       omega=st.floats(allow_nan=True, allow_infinity=True, width=64),
       theta=st.floats(-1e6, 1e6))
def test_no_nan_or_infinity_reaches_the_motors(x, v, omega, theta):
    """Bad input (an estimator failure, a glitch) releases the motors; the wheel
    references are always finite."""
    path = Path.from_waypoints([(0, 0), (5, 1), (10, 0)])
    ctrl = SimulatedPassivity(path, PassivityParams(user_window_max=0.1, adaptive_user_window=False))
    good = Observation(0.0, np.array([1.0]), np.array([0.5]), np.array([0.3]), np.array([0.8]), np.array([0.1]))
    state = ctrl.init(1, good)
    for _ in range(20):  # a valid estimate first, so that the robot could act
        state, _ = ctrl.step(state, good, 0.007)
    bad = Observation(0.1, np.array([x]), np.array([0.5]), np.array([theta]), np.array([v]), np.array([omega]))
    state, cmd = ctrl.step(state, bad, 0.007)
    for a in (cmd.authority, cmd.omega, cmd.actuators["motor_right"], cmd.actuators["motor_left"]):
        assert np.all(np.isfinite(a))
    if not (np.isfinite(x) and np.isfinite(v)):
        assert cmd.authority[0] == 0.0 and cmd.actuators["motor_right"][0] == 0.0
    state, cmd = ctrl.step(state, good, 0.007)
    assert all(np.all(np.isfinite(np.asarray(s))) for s in state)


@pytest.mark.slow
def test_no_window_mode_waits_for_a_walking_pace():
    """(6.3) alone with a user who starts from rest 3 m off the path: the robot takes over
    only once it has measured a walking pace (min_pace), and then brings the walker to
    the path instead of holding it at a near-zero speed. (Without time windows it keeps
    the pace of the moment it took over until q drops: the reason for the windows of §6.5.2.)"""
    path = Path.line((0.0, 0.0), (40.0, 0.0))
    speed = StopAndGo(mean=0.8, stops=((100.0, 1.0),), acceleration=0.5)
    p = PassivityParams(time_windows=False, theta_q1=D(5), theta_q2=D(20))
    r = _run(p, DriftSteering(sigma=0.0), speed, duration=30.0, path=path, pose=(0.0, 3.0, 0.0))
    w = r.walker(0)
    robot = w["authority"] > 0.5
    assert robot.any() and np.all(w["ctrl.v_hat"][robot] >= p.min_pace)
    assert abs(w["l_y"][-1]) < 0.5 and w["s"][-1] > 2.0
    assert w["ctrl.v_hat"][robot][0] < 0.2  # the first entry measured the start of the walk
    assert w["ctrl.v_hat"][-1] == pytest.approx(0.8, abs=0.02)  # later entries the walking pace


@pytest.mark.slow
def test_a_standing_user_is_not_driven_and_a_window_without_pace_is_skipped():
    """A robot window never opens on a pace below min_pace; robot_distance_user_still_m
    reports what (6.7)-(6.8) cannot avoid, a user stopping inside a robot window."""
    speed = StopAndGo(mean=0.8, stops=((3.0, 4.0),))
    p = PassivityParams(user_window_max=1.0, adaptive_user_window=False, robot_window=2.0)
    r = _run(p, DriftSteering(sigma=0.05, bias=0.5), speed, duration=15.0)
    w = r.walker(0)
    robot = w["authority"] > 0.5
    assert np.all(w["ctrl.v_hat"][robot] >= p.min_pace)
    still = robot & (w["v_user"] <= 0.05)
    driven = float(np.sum(np.abs(w["v"][still])) * 0.007)
    assert r.metrics["robot_distance_user_still_m"] == pytest.approx(driven, abs=1e-9)
    assert r.metrics["robot_distance_user_still_m"] <= 0.8 * p.robot_window + 1e-9


@pytest.mark.slow
def test_the_estimate_uses_the_drives_feedback_under_an_actuation_delay():
    """With a 100 ms actuation delay the samples driven by the motors arrive after the
    command was released; the walker's own feedback (Observation.actuated) keeps them
    out of the user's pace."""
    path = Path.from_waypoints([(0, 0), (8, 2), (16, -2), (24, 0), (32, 3)])
    walker = DiffDriveWalker(WalkerGeometry(), DiffDriveHardware(encoder_noise=0.0))
    ctrl = SimulatedPassivity(path, PassivityParams(user_window_max=1.0, adaptive_user_window=False))
    user = SimulatedUser(path, ConstantSpeed(mean=0.8), DriftSteering(sigma=0.05, bias=0.5))
    r = simulate_walkers(path, walker, user, ctrl, np.array([[0, 1.5, 0.6]]),
                         SimSettings(duration=20.0, actuation_delay=0.1, stop_at_path_end=False))
    assert r.metrics["robot_windows"] >= 3
    assert r.metrics["speed_estimate_rmse_mps"] < 0.005


def test_a_stopped_walker_is_released():
    """A walker past the path end gets no more motor commands: it stands still."""
    path = Path.line((0.0, 0.0), (3.0, 0.0))
    walker = DiffDriveWalker()
    ctrl = SimulatedPassivity(path, PassivityParams(user_window_max=0.5, adaptive_user_window=False))
    user = SimulatedUser(path, ConstantSpeed(mean=0.9), DriftSteering(sigma=0.0, bias=0.3))
    # the second walker starts 3 m further back, so the loop runs on after the first stops
    r = simulate_walkers(path, walker, user, ctrl, np.array([[0.0, 0.3, 0.3], [-3.0, 0.3, 0.3]]),
                         SimSettings(duration=15.0))
    assert r.metrics["robot_windows"] >= 1
    assert r.per_walker[0]["duration_s"] < r.per_walker[1]["duration_s"] < 15.0
    inactive = r.log["active"][:, 0] < 0.5
    assert inactive.any() and np.all(r.log["v"][inactive, 0] == 0.0)


# --- Issue 10, defect 8: a standing user is never taken over ---------------------------------------------


class StopTurnRestart:
    """A scripted user on the x axis: walks straight at ``pace`` along the path (heading 0,
    so ``e_theta = 0``, ``q = 0``), stops at ``stop`` (one time per walker), turns on the
    spot (``v = 0``, ``omega = turn``: one rear wheel rolls backwards) for ``turn_time``,
    stands still for ``wait``, then walks straight again at the new heading."""

    def __init__(self, stop, pace=0.8, turn=2.0, turn_time=0.4, wait=3.0):
        self.stop = np.asarray(stop, dtype=float)
        self.pace, self.turn, self.turn_time = pace, turn, turn_time
        self.restart = self.stop + turn_time + wait

    def init(self, batch, seed=0, observation=None, walker_offset=0):
        return None

    def step(self, state, obs, dt, cues=None):
        standing = (obs.t >= self.stop) & (obs.t < self.restart)
        turning = (obs.t >= self.stop) & (obs.t < self.stop + self.turn_time)
        return None, UserIntent(np.where(standing, 0.0, self.pace), np.where(turning, self.turn, 0.0))


#: Stop times spread over more than one user window (T_U = 2 / (2 * 0.8) = 1.25 s by (6.12)),
#: so that some users stop just before a user window closes, while the pace filter still
#: remembers their walking pace.
STOPS = 3.0 + 0.05 * np.arange(27)


def _run_stop_turn_restart(params, duration=15.0):
    path = Path.line((0.0, 0.0), (40.0, 0.0))
    walker = DiffDriveWalker(WalkerGeometry())
    ctrl = SimulatedPassivity(path, params, axle_length=walker.geometry.axle_length,
                              wheel_radius=walker.geometry.wheel_radius)
    user = StopTurnRestart(STOPS)
    pose = np.zeros((len(STOPS), 3))
    return user, simulate_walkers(path, walker, user, ctrl, pose,
                                  SimSettings(duration=duration, stop_at_path_end=False))


@pytest.fixture(scope="module")
def stop_turn_restart():
    return _run_stop_turn_restart(PassivityParams())


def _openings(w):
    robot = w["authority"] > 0.5
    return np.flatnonzero(robot & ~np.r_[False, robot[:-1]])


@pytest.mark.slow
def test_no_robot_window_opens_while_the_user_stands(stop_turn_restart):
    """§6.2 and §6.5: the robot in control mode imposes v* computed from the pace v_user
    the user imposes; a user who has stopped imposes none, and §6.4 wants a walker
    "completely still ... whenever they stop walking". Users stop (true speed 0), turn on
    the spot so that |e_theta| passes theta_q2 (q = 1), and wait through several user
    windows: no robot window may open while they stand, even for those who stopped a
    fraction of a second before a user window closed."""
    user, r = stop_turn_restart
    for i in range(r.batch):
        w = r.walker(i)
        standing = (w["t"] >= user.stop[i]) & (w["t"] < user.restart[i])
        assert np.any(w["ctrl.q"][standing] > 0.5), "the test needs q = 1 while the user stands"
        assert not np.any(w["authority"][standing] > 0.5), f"user {i} (stop at {user.stop[i]:.2f} s) was taken over"
        for k in _openings(w):
            assert w["v_user"][k] > 0.05


@pytest.mark.slow
def test_no_robot_window_opens_with_a_stale_pace(stop_turn_restart):
    """(6.5)/(6.6): the robot drives at the v_user estimated in the user window that just
    closed, so the estimate must be that of a user walking now, not the pace the filter
    remembers from before a stop: at every hand-over the user has been walking (true
    speed >= min_pace) over the last pace_freshness seconds, and v_hat is not above the
    user's pace."""
    user, r = stop_turn_restart
    p = PassivityParams()
    n = int(round(p.pace_freshness / 0.007))
    for i in range(r.batch):
        w = r.walker(i)
        for k in _openings(w):
            assert np.all(w["v_user"][max(k - n, 0):k] >= p.min_pace)
            assert w["ctrl.v_hat"][k] <= user.pace + 0.02


def test_turning_on_the_spot_drives_no_wheel_backwards(stop_turn_restart):
    """§6.2 (the robot never pulls the user: v* <= v_user) and §6.4 (a still walker never
    rotates; the walker turns only while moving forward, like a car): the robot never takes
    over while the user turns on the spot (v = 0, omega != 0, the inner rear wheel rolls
    backwards), and during every robot window no wheel is commanded backwards nor rolls
    backwards under the motors."""
    user, r = stop_turn_restart
    for i in range(r.batch):
        w = r.walker(i)
        turning = (w["t"] >= user.stop[i]) & (w["t"] < user.stop[i] + user.turn_time)
        assert np.min(np.minimum(w["wheel_right"][turning], w["wheel_left"][turning])) < -1.0  # backwards [rad/s]
        assert not np.any(w["authority"][turning] > 0.5)
        robot = w["authority"] > 0.5
        assert np.all(np.minimum(w["ref_right"], w["ref_left"])[robot] >= 0.0)
        assert np.all(np.minimum(w["wheel_right"], w["wheel_left"])[robot] >= -1e-9)
    # the same seen by the step metrics
    assert r.metrics["robot_windows_user_still"] == 0
    assert r.metrics["min_robot_wheel_speed_mps"] >= -1e-9


def test_a_robot_window_opens_again_once_a_fresh_pace_is_measured(stop_turn_restart):
    """§6.5.2, (6.5) and (6.12): after the restart the users walk 46 degrees off the path
    (q = 1); once a user window has measured their new pace the robot takes over again,
    at most T_U^max (the window of a still walker) plus pace_freshness later, at a pace
    between min_pace and the user's."""
    user, r = stop_turn_restart
    p = PassivityParams()
    for i in range(r.batch):
        w = r.walker(i)
        after = [k for k in _openings(w) if w["t"][k] >= user.restart[i]]
        assert after, f"user {i} was never helped after walking again"
        k = after[0]
        assert w["t"][k] <= user.restart[i] + p.user_window_max + p.pace_freshness + 0.1
        assert p.min_pace <= w["ctrl.v_hat"][k] <= user.pace + 0.02


@pytest.mark.slow
def test_without_time_windows_a_standing_user_is_not_taken_over():
    """(6.3) alone (§6.6, Controller 2): the robot takes over when q jumps to 1, at the
    pace measured while the user was last in control; a user who stops and turns on the
    spot past theta_q2 must not be taken over at the pace remembered from before the stop,
    and is helped again once walking."""
    p = PassivityParams(time_windows=False)
    user, r = _run_stop_turn_restart(p, duration=10.0)
    for i in range(r.batch):
        w = r.walker(i)
        standing = (w["t"] >= user.stop[i]) & (w["t"] < user.restart[i])
        assert np.any(w["ctrl.q"][standing] > 0.5)
        assert not np.any(w["authority"][standing] > 0.5)
        robot = w["authority"] > 0.5
        assert np.all(np.minimum(w["wheel_right"], w["wheel_left"])[robot] >= -1e-9)
        assert np.any(robot & (w["t"] >= user.restart[i]))


def test_metrics_count_windows_opened_on_a_standing_user_and_backward_wheels():
    """The step metrics behind the checks above, on synthetic steps: a window that opens
    while the user's true speed is 0 is counted, and the slowest true wheel rim speed
    under the motors is reported (negative: a wheel rolled backwards)."""
    from types import SimpleNamespace

    from sharewalk.metrics.passivity import PassivityMetrics

    acc = PassivityMetrics(1, DiffDriveWalker(), None)
    # (robot, v_user, wheel_right, wheel_left) [-, m/s, rad/s, rad/s]
    seq = [(0, 0.8, 8.0, 8.0), (1, 0.8, 8.0, 7.0), (0, 0.0, 2.0, -2.0), (1, 0.0, 1.0, -1.5), (1, 0.0, 1.0, 0.0)]
    for robot, v_user, w_r, w_l in seq:
        applied = SimpleNamespace(authority=np.array([float(robot)]),
                                  actuators={"motor_right": np.array([5.0]), "motor_left": np.array([0.0])},
                                  signals={"v_hat": np.array([0.8]), "estimated": np.array([1.0])})
        motion = SimpleNamespace(v=np.array([0.05 * (w_r + w_l)]),
                                 extras={"wheel_right": np.array([w_r]), "wheel_left": np.array([w_l])})
        acc.update(np.ones(1, dtype=bool), None, applied, motion, SimpleNamespace(v=np.array([v_user])), None)
    m = acc.walker_metrics(0, len(seq), 0.007)
    assert m["robot_windows"] == 2 and m["robot_windows_user_still"] == 1
    assert m["min_robot_wheel_speed_mps"] == pytest.approx(-0.15)
    agg = PassivityMetrics.aggregate([m, {**m, "robot_windows_user_still": 2, "min_robot_wheel_speed_mps": None}])
    assert agg["robot_windows_user_still"] == 3 and agg["min_robot_wheel_speed_mps"] == pytest.approx(-0.15)
