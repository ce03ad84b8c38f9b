"""Opt-in standstill steering friction of the front-steering walker (§7.6.1, Fig 7.10):
the wheels of a still walker steer only against an extra friction torque that fades with
the forward speed; the default (0) leaves every model unchanged."""

import math

import numpy as np
import pytest

from sharewalk._params import ParameterError
from sharewalk.control import Command
from sharewalk.models import FrontSteeringWalker, UserIntent
from sharewalk.models.walkers import FrontSteeringHardware

DT = 0.007


def run(walker, v, curvature, steps=100):
    """``steps`` periods at forward speeds ``v`` (B,), the motors tracking atan(d c)."""
    v = np.asarray(v, float)
    st = walker.init(np.zeros((len(v), 3)))
    cmd = Command(authority=np.ones(len(v)), omega=np.zeros(len(v)), curvature=np.full(len(v), curvature))
    intent = UserIntent(v, np.zeros(len(v)))
    phis = []
    for _ in range(steps):
        st, m = walker.step(st, intent, cmd, DT)
        phis.append(m.extras["phi"].copy())
    return st, np.array(phis)


def test_default_is_off_and_identical():
    assert FrontSteeringHardware().standstill_friction == 0.0
    a = run(FrontSteeringWalker(), [0.0, 0.5], 1.0)
    b = run(FrontSteeringWalker(hardware=FrontSteeringHardware(standstill_friction=0.0, standstill_speed=1.0)),
            [0.0, 0.5], 1.0)
    for x, y in zip(a[0][:5] + tuple(a[0].motors), b[0][:5] + tuple(b[0].motors), strict=True):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(a[1], b[1])


def test_torque_fades_linearly_with_speed():
    hw = FrontSteeringHardware(standstill_friction=4.0, standstill_speed=0.2)
    np.testing.assert_allclose(hw.standstill_torque(np.array([0.0, 0.1, -0.1, 0.2, 1.0])), [4.0, 2.0, 2.0, 0.0, 0.0])


def test_moving_walker_is_unaffected():
    """At or above v_0 the friction has faded out: bit-identical to the default."""
    hw = FrontSteeringHardware(standstill_friction=20.0, standstill_speed=0.1)
    _, a = run(FrontSteeringWalker(), [0.1, 0.8], 1.0)
    _, b = run(FrontSteeringWalker(hardware=hw), [0.1, 0.8], 1.0)
    np.testing.assert_array_equal(a, b)


def test_still_wheels_steer_only_against_the_friction():
    """Still walker, target atan(d * 1 1/m) = 31 deg: without the friction (and with one
    below the ~9.4 N m a velocity-mode drive gives) the wheels get there; with one above
    it they barely move."""
    target = math.atan(FrontSteeringWalker().geometry.front_distance * 1.0)
    _, free = run(FrontSteeringWalker(), [0.0], 1.0, steps=150)
    _, below = run(FrontSteeringWalker(hardware=FrontSteeringHardware(standstill_friction=5.0)), [0.0], 1.0,
                   steps=150)
    _, above = run(FrontSteeringWalker(hardware=FrontSteeringHardware(standstill_friction=12.0)), [0.0], 1.0,
                   steps=150)
    assert free[-1, 0] == pytest.approx(target, abs=math.radians(0.5))
    assert below[-1, 0] == pytest.approx(target, abs=math.radians(1.0))
    assert abs(above[-1, 0]) < math.radians(2.0)
    # the friction slows the wheels on the way
    k = 10
    assert below[k, 0] < free[k, 0]


def test_mixed_batch_matches_single_walkers():
    """Still, slow and moving walkers in one batch step as each does alone."""
    w = FrontSteeringWalker(hardware=FrontSteeringHardware(standstill_friction=6.0, standstill_speed=0.1))
    speeds = [0.0, 0.04, 0.3, 0.0]
    _, batch = run(w, speeds, 1.5, steps=60)
    for i, v in enumerate(speeds):
        _, alone = run(FrontSteeringWalker(hardware=w.hardware), [v], 1.5, steps=60)
        np.testing.assert_allclose(batch[:, i], alone[:, 0], rtol=0, atol=1e-12)


def test_validation():
    with pytest.raises(ParameterError, match="standstill_friction"):
        FrontSteeringHardware(standstill_friction=-1.0)
    with pytest.raises(ParameterError, match="standstill_speed"):
        FrontSteeringHardware(standstill_speed=0.0)
