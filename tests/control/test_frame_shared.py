"""Every controller computes the dynamic-frame quantities with the one numpy implementation
of :mod:`sharewalk.geometry.frenet` (the pose in the frame, (2.10), ``xi_dot`` of (4.7))
and of :func:`~sharewalk.control.approach.tanh_terms` (``delta`` and its derivatives): one
function each, not copies. The compiled kernel of the frame terms
(:data:`sharewalk.control.laws.frame_terms_kernel`) is their second, scalar form, checked
equal to them here and in ``tests/test_kernels.py``."""

import numpy as np
import pytest

import sharewalk.control.approach as approach_module
from sharewalk import kernels
from sharewalk.control import guidance, laws, steering_experiments, steering_laws, stiffness, strategies
from sharewalk.control.approach import TanhApproach
from sharewalk.control.base import Observation
from sharewalk.control.guidance import (
    BrakingGuidance,
    BrakingHapticGuidance,
    BrakingParams,
    ChatteringBraking,
    HapticGuidance,
)
from sharewalk.control.laws import AttitudeLaw, SoetantoLaw
from sharewalk.control.passivity import SimulatedPassivity
from sharewalk.control.steering_experiments import PositionSteering, SingularSteering, SingularSteeringParams
from sharewalk.control.stiffness import RigidSteering, StiffnessParams, VariableStiffness
from sharewalk.control.strategies import UserOnly
from sharewalk.geometry import Path, frenet

D = 0.6
PATH = Path.clothoid_spline([[0, 0], [4, 2], [8, -1], [12, 1]])
#: controller, and the shared functions (module attribute names) each of its steps calls
CONTROLLERS = {
    "none": (lambda p: UserOnly(p), {"frame_velocity"}),
    "attitude": (lambda p: AttitudeLaw(p), {"frame_velocity", "lateral_rate"}),
    "soetanto": (lambda p: SoetantoLaw(p), {"lateral_rate"}),
    "braking": (lambda p: BrakingGuidance(p), {"frame_velocity"}),
    "braking_delay": (lambda p: BrakingGuidance(p, BrakingParams(delay_compensation=0.2)),
                      {"frame_velocity", "dynamic_frame_rates", "lateral_rate"}),
    "chattering": (lambda p: ChatteringBraking(p), {"frame_velocity"}),
    "haptic": (lambda p: HapticGuidance(p), {"frame_velocity"}),
    "braking_haptic": (lambda p: BrakingHapticGuidance(p), {"frame_velocity"}),
    "passivity": (lambda p: SimulatedPassivity(p), {"frame_velocity", "lateral_rate"}),
    "stiffness": (lambda p: VariableStiffness(p, None, front_distance=D),
                  {"frame_velocity", "frame_velocity_rate", "dynamic_frame_rates", "lateral_rate"}),
    "rigid": (lambda p: RigidSteering(p, StiffnessParams(u_v_law="full"), front_distance=D),
              {"frame_velocity", "frame_velocity_rate", "dynamic_frame_rates", "lateral_rate"}),
    "phi_d": (lambda p: PositionSteering(p, None, front_distance=D),
              {"frame_velocity", "frame_velocity_rate", "dynamic_frame_rates", "lateral_rate"}),
    "phi_2": (lambda p: SingularSteering(p, SingularSteeringParams(saturation=np.radians(45)), front_distance=D),
              {"lateral_rate"}),
}
SHARED = ("frame_coordinates_of", "frame_velocity", "frame_velocity_rate", "lateral_rate", "dynamic_frame_rates")
#: the modules that import the shared frame functions (each must use the frenet object itself)
USERS = {
    "frame_coordinates_of": (),
    "frame_velocity": (laws, guidance, strategies, steering_laws, stiffness),
    "frame_velocity_rate": (steering_laws,),
    "lateral_rate": (laws, steering_laws),
    "dynamic_frame_rates": (guidance, steering_laws),
}


def _observation(n=16, seed=0):
    rng = np.random.default_rng(seed)
    return Observation(0.0, rng.uniform(0, 12, n), rng.uniform(-2, 2, n), rng.uniform(-1, 1, n),
                       rng.uniform(0.2, 1.5, n), rng.uniform(-0.5, 0.5, n), phi=rng.uniform(-0.8, 0.8, n),
                       phi_rate=rng.uniform(-1, 1, n))


def test_the_frame_functions_are_imported_not_copied():
    for name, modules in USERS.items():
        for module in modules:
            assert getattr(module, name) is getattr(frenet, name), f"{module.__name__}.{name}"
    assert steering_laws.TanhApproach is approach_module.TanhApproach
    assert laws.frenet is frenet and laws.approach_module is approach_module
    assert not hasattr(stiffness, "_frame")  # the old local copy of frame_terms


@pytest.fixture
def calls(monkeypatch):
    """Count the calls of every shared frame function, wherever a controller module uses it."""
    counted: dict[str, int] = {}

    def spy(name, original):
        def wrapper(*args, **kwargs):
            counted[name] = counted.get(name, 0) + 1
            return original(*args, **kwargs)
        return wrapper

    for name in SHARED:
        wrapped = spy(name, getattr(frenet, name))
        monkeypatch.setattr(frenet, name, wrapped)
        for module in USERS[name]:
            monkeypatch.setattr(module, name, wrapped)
    monkeypatch.setattr(approach_module, "tanh_terms", spy("tanh_terms", approach_module.tanh_terms))
    return counted


@pytest.mark.parametrize("name", CONTROLLERS)
def test_every_controller_steps_through_the_shared_frame_functions(name, calls):
    """On the numpy backend (the references) every step goes through the shared functions."""
    factory, expected = CONTROLLERS[name]
    ctrl = factory(PATH)
    obs = _observation()
    with kernels.use("numpy"):
        state = ctrl.init(len(obs.x), obs)
        calls.clear()
        ctrl.step(state, obs, 0.007)
    assert {"frame_coordinates_of", "tanh_terms"} | expected <= set(calls), sorted(calls)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("name", CONTROLLERS)
def test_every_backend_steps_every_controller_alike(name, backend):
    """The compiled kernels give each controller's command as the numpy references do (1e-12)."""
    if backend == "numba":
        pytest.importorskip("numba")
    factory, _ = CONTROLLERS[name]
    obs = _observation(seed=3)
    out = {}
    for b in ("numpy", backend):
        ctrl = factory(PATH)
        with kernels.use(b):
            state = ctrl.init(len(obs.x), obs)
            for _ in range(3):
                state, cmd = ctrl.step(state, obs, 0.007)
        out[b] = (cmd.authority, cmd.omega, *(cmd.signals[k] for k in sorted(cmd.signals)))
    for got, want in zip(out[backend], out["numpy"], strict=True):
        assert np.allclose(got, want, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", CONTROLLERS)
def test_logged_frame_signals_are_the_frame_coordinates(name):
    """The l_x, l_y, theta~ every strategy logs are those of frenet.frame_coordinates at its s."""
    ctrl = CONTROLLERS[name][0](PATH)
    obs = _observation(seed=1)
    state = ctrl.init(len(obs.x), obs)
    for _ in range(3):
        s = state.s
        state, cmd = ctrl.step(state, obs, 0.007)
        f = frenet.frame_coordinates(PATH, s, obs.x, obs.y, obs.theta)
        for key in ("l_x", "l_y", "theta_tilde"):
            assert np.allclose(cmd.signals[key], getattr(f, key), rtol=0, atol=1e-12), key
        obs = obs._replace(x=obs.x + 0.01 * np.cos(obs.theta), y=obs.y + 0.01 * np.sin(obs.theta))


def test_stiffness_re_exports_the_split_modules():
    for name in steering_laws.__all__:
        assert getattr(stiffness, name) is getattr(steering_laws, name), name
    for name in steering_experiments.__all__:
        assert getattr(stiffness, name) is getattr(steering_experiments, name), name
    assert set(steering_laws.__all__) | set(steering_experiments.__all__) <= set(stiffness.__all__)
    with pytest.raises(AttributeError):
        stiffness.no_such_name  # noqa: B018


def test_approach_terms_is_tanh_approach_derivatives():
    l = np.linspace(-6, 6, 61)
    for got, want in zip(steering_laws.approach_terms(l, 0.7), TanhApproach(k=0.7).derivatives(l), strict=True):
        assert np.array_equal(got, want)
    a = TanhApproach(k=0.7)
    d0, d1, d2 = a.derivatives(l)
    assert np.array_equal(d0, a.delta(l)) and np.array_equal(d1, a.ddelta(l)) and np.array_equal(d2, a.d2delta(l))
