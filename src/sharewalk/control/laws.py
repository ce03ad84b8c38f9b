"""Path-following laws on the dynamic Frenet frame: Theorem 1 (2.12) and law (6.2).

Both are controllers in the sense of :mod:`sharewalk.control.base`: the robot holds the
authority at every step and requests an angular velocity; the forward velocity ``v`` is
the user's and is only measured. Their state is the abscissa ``s`` of their dynamic
Frenet frame, initialised at the closest point of the path to the first observed pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._params import param, validate
from ..geometry import frenet, sampled
from ..geometry.angles import wrap_angle
from ..geometry.frenet import advance_abscissa, frame_velocity, lateral_rate
from ..geometry.path import Path, PathPoint
from ..kernels import as_batch, jitable, kernel, prange
from ..models.geometry import WalkerGeometry
from . import approach as approach_module
from .approach import DEFAULT_APPROACH_GAIN, TanhApproach
from .base import MAX_COORDINATE, MAX_SPEED, Command, ControllerBase, Observation, guarded, sanitize

FloatArray = NDArray[np.float64]
_MAX_FLOAT = float(np.finfo(float).max)


class FrameState(NamedTuple):
    """State of a controller that owns a dynamic Frenet frame: its abscissa ``s`` [m]."""

    s: FloatArray


def initial_abscissa(path: Path, batch: int, observation: Observation | None) -> FloatArray:
    """``s(0)``: the closest point of the path to the first pose, or 0 without a pose."""
    if observation is None:
        return np.zeros(batch)
    s = path.project(observation.x, observation.y).s
    return np.broadcast_to(s, (batch,)).astype(float)


@dataclass(frozen=True, kw_only=True)
class AttitudeLawParams:
    """Parameters of the attitude law (6.2) with the frame velocity (4.7)."""

    kappa: float = param(4.0, unit="1/m", symbol="kappa", source="(6.2); kappa = 4 in §6.6; plausible range chosen",
                         doc="attitude error gain", gt=0.0, le=100.0)
    kappa_x: float = param(1.0, unit="1/m", symbol="kappa_x", source="(4.7); kappa_x = 1 in §7.5, §8.5; plausible "
                           "range chosen", doc="longitudinal gain of the frame velocity", gt=0.0, le=100.0)
    approach_gain: float = param(DEFAULT_APPROACH_GAIN, unit="1/m", symbol="k", source="(4.10); plausible range chosen",
                                 doc="gain of delta(l) = -pi/2 tanh(k l)", gt=0.0, le=100.0)

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True, kw_only=True)
class SoetantoParams:
    """Gains of Theorem 1 (2.12) (Soetanto et al.). The thesis gives no values; these
    converge smoothly for a walker at 0.5-1.5 m/s (see tests/control/test_laws.py)."""

    kappa1: float = param(1.0, unit="1/s", symbol="kappa_1", source="(2.12); plausible range chosen",
                          doc="frame velocity gain on l_x", gt=0.0, le=100.0)
    kappa2: float = param(2.0, unit="1/s", symbol="kappa_2", source="(2.12); plausible range chosen",
                          doc="attitude error gain", gt=0.0, le=100.0)
    kappa3: float = param(1.0, unit="1/m^2", symbol="kappa_3", source="(2.12), (2.13); plausible range chosen",
                          doc="lateral error gain (weights (2.13))", gt=0.0, le=100.0)
    approach_gain: float = param(DEFAULT_APPROACH_GAIN, unit="1/m", symbol="k", source="(4.10); plausible range chosen",
                                 doc="gain of delta(l) = -pi/2 tanh(k l)", gt=0.0, le=100.0)

    def __post_init__(self) -> None:
        validate(self)


class FrameTerms(NamedTuple):
    """Walker coordinates in the dynamic frame at ``s`` and the attitude error.

    ``l_x``, ``l_y`` [m], ``theta_tilde`` [rad] (:func:`~sharewalk.geometry.frenet.frame_coordinates`),
    the path curvature ``curvature`` = c(s) [1/m] and ``curvature_rate`` = dc/ds [1/m^2],
    ``delta``, ``ddelta``, ``d2delta`` = delta(l_y), delta'(l_y), delta''(l_y) of the
    approaching angle, and ``e_theta = theta~ - delta`` wrapped as in §2.2.5.
    """

    l_x: FloatArray
    l_y: FloatArray
    theta_tilde: FloatArray
    curvature: FloatArray
    delta: FloatArray
    ddelta: FloatArray
    e_theta: FloatArray
    curvature_rate: FloatArray
    d2delta: FloatArray


def frame_terms_reference(s_samples: FloatArray, table: FloatArray, last: int, s: FloatArray, x: FloatArray,
                          y: FloatArray, theta: FloatArray, k: float) -> tuple[FloatArray, ...]:
    """The nine :class:`FrameTerms` arrays in numpy (the reference of the kernel
    :data:`frame_terms_kernel`): the pose in the frame at ``s`` (2.10), ``delta(l_y) =
    -pi/2 tanh(k l_y)`` (4.10) with its two derivatives, and ``e_theta``."""
    f = frenet.frame_coordinates_of(PathPoint(*sampled.evaluate_reference(s_samples, table, last, s)), x, y, theta)
    delta, ddelta, d2delta = approach_module.tanh_terms(f.l_y, k)
    return (f.l_x, f.l_y, f.theta_tilde, f.kappa, delta, ddelta, wrap_angle(f.theta_tilde - delta), f.dkappa,
            d2delta)


@jitable
def frame_point(s_samples: FloatArray, table: FloatArray, last: int, s: float, x: float, y: float, theta: float,
                k: float) -> tuple[float, float, float, float, float, float, float, float, float]:
    """:func:`frame_terms_reference` for one walker (the scalar form other kernels call)."""
    xd, yd, thd, c, dc = sampled.point(s_samples, table, last, s)
    cs = math.cos(thd)
    sn = math.sin(thd)
    ex = x - xd
    ey = y - yd
    l_y = ey * cs - ex * sn
    theta_tilde = sampled.wrap(theta - thd)
    t = math.tanh(k * l_y)
    sech2 = 1.0 - t * t
    delta = -0.5 * math.pi * t
    return (ex * cs + ey * sn, l_y, theta_tilde, c, delta, -0.5 * math.pi * k * sech2,
            sampled.wrap(theta_tilde - delta), dc, math.pi * k * k * sech2 * t)


def _frame_example() -> tuple[object, ...]:
    s, table, last, _ = sampled._evaluate_example()
    return s, table, last, np.array([0.1, 1.0]), np.array([0.2, 1.0]), np.array([0.1, -0.3]), np.array([0.2, 3.0]), 0.5


@kernel("control.frame_terms", frame_terms_reference, example=_frame_example, parallel=True, batch_arg=3)
def frame_terms_kernel(s_samples: FloatArray, table: FloatArray, last: int, s: FloatArray, x: FloatArray,
                       y: FloatArray, theta: FloatArray, k: float) -> tuple[FloatArray, ...]:
    n = len(s)
    out = np.empty((9, n))
    for j in prange(n):
        r = frame_point(s_samples, table, last, s[j], x[j], y[j], theta[j], k)
        for m in range(9):
            out[m, j] = r[m]
    return out


def frame_terms(path: Path, s: FloatArray, obs: Observation, approach: TanhApproach) -> FrameTerms:
    """``(l_x, l_y, theta~)`` of the pose in the frame at ``s`` (the coordinates (2.10)
    integrates), ``c(s)``, ``dc/ds``, ``delta(l_y)`` with its two derivatives and ``e_theta
    = theta~ - delta``. ``s`` must lie in [0, L] (controllers keep it there).

    ``dc/ds`` comes from :meth:`Path.evaluate_clamped` (each clothoid piece has a constant
    sharpness; at a joint it is the next piece's).
    """
    s_samples, table, last, _, _ = path.arrays
    s, x, y, theta = as_batch(s, obs.x, obs.y, obs.theta)
    return FrameTerms(*frame_terms_kernel(s_samples, table, last, s, x, y, theta, approach.k))


def gamma_term(curvature: FloatArray, xi_dot: FloatArray, lateral: FloatArray, ddelta: FloatArray) -> FloatArray:
    """``gamma = c xi_dot + delta'(l_y) lateral`` [1/m] of (5.6) and (7.11), with ``lateral =
    sin(theta~) - c xi_dot l_x`` the ``l_y`` rate of (2.10) per unit speed
    (:func:`~sharewalk.geometry.frenet.lateral_rate` with ``v = 1``, ``s_dot = xi_dot``):
    ``theta~_dot - delta_dot = omega - v gamma`` along (4.7)."""
    return curvature * xi_dot + ddelta * lateral


class AttitudeTerms(NamedTuple):
    """:class:`FrameTerms` plus ``xi_dot`` of (4.7) and ``gamma`` of (5.6)."""

    frame: FrameTerms
    xi_dot: FloatArray
    gamma: FloatArray


def attitude_terms(path: Path, s: FloatArray, obs: Observation, approach: TanhApproach,
                   kappa_x: float) -> AttitudeTerms:
    """``xi_dot = cos(theta~) + kappa_x l_x`` (4.7) and
    ``gamma = c xi_dot + (-c xi_dot l_x + sin(theta~)) delta'(l_y)`` (5.6)."""
    f = frame_terms(path, s, obs, approach)
    xi_dot = frame_velocity(f.theta_tilde, f.l_x, kappa_x)
    lateral = lateral_rate(f.curvature, f.l_x, f.theta_tilde, 1.0, xi_dot)
    return AttitudeTerms(f, xi_dot, gamma_term(f.curvature, xi_dot, lateral, f.ddelta))


def frame_signals(s: FloatArray, f: FrameTerms) -> dict[str, FloatArray]:
    """The dynamic-frame quantities every frame-owning strategy logs."""
    return {"s": s, "l_x": f.l_x, "l_y": f.l_y, "theta_tilde": f.theta_tilde, "e_theta": f.e_theta}


class AttitudeLaw(ControllerBase):
    """Law (6.2): ``omega* = v (gamma - kappa e_theta)``, Theorem 5.

    Along (2.10) it gives ``d/dt (e_theta^2 / 2) = -v kappa e_theta^2``: ``e_theta`` decays
    as ``exp(-kappa * integral of v dt)``, and a still walker (``v = 0``) never rotates.
    The frame moves with (4.7), ``s_dot = v (cos(theta~) + kappa_x l_x)``.
    """

    actuators: tuple[str, ...] = ()
    imposes_omega = True

    def __init__(self, path: Path, params: AttitudeLawParams | None = None,
                 geometry: WalkerGeometry | None = None) -> None:
        del geometry  # the one constructor shape; this strategy needs no walker geometry
        self.path = path
        self.params = params or AttitudeLawParams()
        self.approach = TanhApproach(k=self.params.approach_gain)

    def init(self, batch: int, observation: Observation | None = None) -> FrameState:
        return FrameState(initial_abscissa(self.path, batch, observation))

    def step(self, state: FrameState, obs: Observation, dt: float) -> tuple[FrameState, Command]:
        p = self.params
        s_samples, table, last, length, _ = self.path.arrays
        s, x, y, theta, v = as_batch(state.s, obs.x, obs.y, obs.theta, obs.v)
        omega, authority, curvature, s_next, l_x, l_y, theta_tilde, e_theta = attitude_step(
            s_samples, table, last, length, s, x, y, theta, v, p.kappa, p.kappa_x, self.approach.k, dt)
        command = Command(authority=authority, omega=omega, curvature=curvature,
                          signals={"s": state.s, "l_x": l_x, "l_y": l_y, "theta_tilde": theta_tilde, "e_theta": e_theta})
        return FrameState(s_next), command


def attitude_step_reference(s_samples: FloatArray, table: FloatArray, last: int, length: float, s: FloatArray,
                            x: FloatArray, y: FloatArray, theta: FloatArray, v: FloatArray, kappa: float,
                            kappa_x: float, k: float, dt: float) -> tuple[FloatArray, ...]:
    """One step of law (6.2) in numpy (the reference of :data:`attitude_step`): the guards
    of :func:`sanitize`, the terms (4.7), (5.6), ``omega* = v (gamma - kappa e_theta)``,
    :func:`guarded`, and the frame abscissa advanced by ``v xi_dot dt``. Returns
    ``(omega, authority, curvature, s_next, l_x, l_y, theta~, e_theta)``."""
    obs, valid = sanitize(Observation(0.0, x, y, theta, v, np.zeros_like(v)))
    f = FrameTerms(*frame_terms_reference(s_samples, table, last, s, obs.x, obs.y, obs.theta, k))
    xi_dot = frame_velocity(f.theta_tilde, f.l_x, kappa_x)
    lateral = lateral_rate(f.curvature, f.l_x, f.theta_tilde, 1.0, xi_dot)
    curvature = gamma_term(f.curvature, xi_dot, lateral, f.ddelta) - kappa * f.e_theta
    omega, authority, curvature = guarded(obs.v * curvature, np.ones_like(curvature), valid, curvature)
    s_next = np.minimum(np.maximum(s + obs.v * xi_dot * dt, 0.0), length)
    s_next = np.where(np.isfinite(s_next), s_next, s)  # advance_abscissa
    return omega, authority, curvature, s_next, f.l_x, f.l_y, f.theta_tilde, f.e_theta


@jitable
def observation_ok(x: float, y: float, theta: float, v: float) -> bool:
    """One walker's pose and speed pass :func:`~sharewalk.control.base.sanitize`'s limits."""
    return (abs(x) <= MAX_COORDINATE and abs(y) <= MAX_COORDINATE and abs(v) <= MAX_SPEED
            and abs(theta) <= _MAX_FLOAT)


def _attitude_example() -> tuple[object, ...]:
    s, table, last, _ = sampled._evaluate_example()
    return (s, table, last, 2.0, np.array([0.1, 1.0]), np.array([0.2, 1.0]), np.array([0.1, -0.3]),
            np.array([0.2, 3.0]), np.array([0.5, 1.0]), 4.0, 1.0, 0.5, 0.007)


@kernel("control.attitude_step", attitude_step_reference, example=_attitude_example, parallel=True,
        batch_arg=4)
def attitude_step(s_samples: FloatArray, table: FloatArray, last: int, length: float, s: FloatArray, x: FloatArray,
                  y: FloatArray, theta: FloatArray, v: FloatArray, kappa: float, kappa_x: float, k: float,
                  dt: float) -> tuple[FloatArray, ...]:
    n = len(s)
    out = np.empty((8, n))
    for j in prange(n):
        ok = observation_ok(x[j], y[j], theta[j], v[j])
        xj, yj, thj, vj = (x[j], y[j], theta[j], v[j]) if ok else (0.0, 0.0, 0.0, 0.0)
        l_x, l_y, tt, c, _d, dd, e, _dc, _d2 = frame_point(s_samples, table, last, s[j], xj, yj, thj, k)
        xi_dot = math.cos(tt) + kappa_x * l_x
        lateral = -c * xi_dot * l_x + 1.0 * math.sin(tt)
        curvature = c * xi_dot + dd * lateral - kappa * e
        omega = vj * curvature
        if ok and math.isfinite(omega) and math.isfinite(curvature):
            out[0, j] = omega
            out[1, j] = 1.0
            out[2, j] = curvature
        else:
            out[0, j] = 0.0
            out[1, j] = 0.0
            out[2, j] = 0.0
        out[3, j] = sampled.advance(s[j], vj * xi_dot, dt, length)
        out[4, j] = l_x
        out[5, j] = l_y
        out[6, j] = tt
        out[7, j] = e
    return out


class SoetantoLaw(ControllerBase):
    """Theorem 1 (2.12) of Soetanto et al.:

    ``s_dot = v cos(theta~) + kappa_1 l_x``,
    ``omega = c s_dot + delta_dot - kappa_3 l_y v (sin theta~ - sin delta)/(theta~ - delta)
    - kappa_2 (theta~ - delta)``,

    with the Lyapunov function (2.13) ``V = (l_x^2 + l_y^2)/2 + (theta~ - delta)^2 /
    (2 kappa_3)`` non-increasing. Unlike (6.2) it rotates a still walker (``kappa_2``
    term), which users dislike (§6.4) and which is singular for front steering (§7.6.1).
    """

    actuators: tuple[str, ...] = ()
    imposes_omega = True

    def __init__(self, path: Path, params: SoetantoParams | None = None,
                 geometry: WalkerGeometry | None = None) -> None:
        del geometry  # the one constructor shape; this strategy needs no walker geometry
        self.path = path
        self.params = params or SoetantoParams()
        self.approach = TanhApproach(k=self.params.approach_gain)

    def init(self, batch: int, observation: Observation | None = None) -> FrameState:
        return FrameState(initial_abscissa(self.path, batch, observation))

    def step(self, state: FrameState, obs: Observation, dt: float) -> tuple[FrameState, Command]:
        p = self.params
        obs, valid = sanitize(obs)
        f = frame_terms(self.path, state.s, obs, self.approach)
        v = obs.v
        e = f.e_theta
        s_dot = v * np.cos(f.theta_tilde) + p.kappa1 * f.l_x
        delta_dot = f.ddelta * lateral_rate(f.curvature, f.l_x, f.theta_tilde, v, s_dot)  # (2.10)
        # (sin(delta + e) - sin(delta)) / e = cos(delta + e/2) sinc(e/2), finite at e = 0
        ratio = np.cos(f.delta + 0.5 * e) * np.sinc(0.5 * e / np.pi)
        omega = f.curvature * s_dot + delta_dot - p.kappa3 * f.l_y * v * ratio - p.kappa2 * e
        omega, authority, _ = guarded(omega, np.ones_like(omega), valid)
        s_next = advance_abscissa(self.path, state.s, s_dot, dt)
        return FrameState(s_next), Command(authority=authority, omega=omega,
                                           signals=frame_signals(state.s, f))


def lyapunov_soetanto(l_x: FloatArray, l_y: FloatArray, e: FloatArray, kappa3: float) -> FloatArray:
    """The Lyapunov function (2.13)."""
    return 0.5 * (l_x**2 + l_y**2) + 0.5 * e**2 / kappa3
