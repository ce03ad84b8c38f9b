"""The chapter-9 walker (9.1) and its working modes (§9.2.1): never pulling, never
backwards."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sharewalk.contract import Command
from sharewalk.models.acceleration import AccelerationWalker, AccelIntent

finite = st.floats(-50.0, 50.0, allow_nan=False)
anything = st.one_of(finite, st.just(float("nan")), st.just(float("inf")), st.just(-float("inf")))


def command(brake, a_robot, steer, omega):
    return Command(authority=np.array([steer]), omega=np.array([omega]),
                   actuators={"brake": np.array([brake]), "brake_accel": np.array([a_robot]),
                              "steer": np.array([steer])})


@settings(max_examples=150, deadline=None)
@given(v=st.floats(0.0, 3.0), a_user=anything, omega_user=anything, brake=st.sampled_from([0.0, 1.0, float("nan")]),
       a_robot=anything, steer=st.sampled_from([0.0, 1.0]), omega=anything, dt=st.floats(1e-4, 0.1))
def test_never_pulls_never_backwards(v, a_user, omega_user, brake, a_robot, steer, omega, dt):
    """In every mode the applied acceleration never exceeds what the user pushes with
    (a_user >= 0 taken as given, the robot only brakes: a_robot <= 0), the speed never
    goes negative, and a broken command releases the walker to the user."""
    w = AccelerationWalker()
    s = w.init([[0.0, 0.0, 0.3]], v)
    new, m = w.step(s, AccelIntent(np.array([a_user]), np.array([omega_user])), command(brake, a_robot, steer, omega), dt)
    user_a = max(np.nan_to_num(a_user, nan=0.0, posinf=0.0, neginf=0.0), 0.0)
    assert m.a[0] <= user_a
    assert new.v[0] >= 0.0
    assert all(np.isfinite(f[0]) for f in new)
    if m.braking[0]:
        assert new.v[0] <= v and m.a[0] <= 0.0
    broken = not all(np.isfinite(x) for x in (brake, a_robot, steer, omega))
    if broken:
        assert not m.braking[0] and not m.steering[0]


def test_modes_of_9_2_and_9_3():
    w = AccelerationWalker()
    s = w.init([[0.0, 0.0, 0.0]] * 3, 1.0)
    intent = AccelIntent(np.full(3, 0.4), np.full(3, 0.2))
    cmd = Command(authority=np.array([0.0, 1.0, 0.5]), omega=np.array([9.0, -0.5, 9.0]),
                  actuators={"brake": np.array([0.0, 1.0, 1.0]), "brake_accel": np.array([-5.0, -2.0, -2.0]),
                             "steer": np.array([0.0, 1.0, 0.0])})
    _, m = w.step(s, intent, cmd, 0.01)
    np.testing.assert_array_equal(m.a, [0.4, -2.0, -2.0])      # user; robot; braking
    np.testing.assert_array_equal(m.omega, [0.2, -0.5, 0.2])    # user steers in the braking mode
    # a_robot = 0 once v <= 0: the brakes hold a still walker, never push it back
    s0 = w.init([[0.0, 0.0, 0.0]], 0.0)
    new, m = w.step(s0, AccelIntent(np.ones(1), np.zeros(1)),
                    Command(authority=np.ones(1), omega=np.zeros(1),
                            actuators={"brake": np.ones(1), "brake_accel": -np.ones(1), "steer": np.zeros(1)}), 0.01)
    assert m.a[0] == 0.0 and new.v[0] == 0.0 and new.x[0] == 0.0
