"""Variable stiffness front steering (thesis chapter 7) and the steering singularity (§7.6.1).

The walker is the car-like model (7.1) on the dynamic Frenet frame (2.10): the user
pushes with ``v >= 0``, the robot steers the virtual front wheel ``phi``. Its motors work
either in *velocity-tracking* mode (``phi_dot = u_v``, the robot is stiff) or in
*torque-tracking* mode (``J phi_ddot = u_tau + user torque``, (7.8), compliant).

* :func:`steering_reference`: the backstepping terms of (7.11) (``xi_dot``, ``xi_ddot``,
  ``gamma``, ``phi_d``, ``phi_d_dot``). ``phi_d = atan(d (gamma - kappa_theta e_theta))``
  does not depend on ``v`` (Remark 1), so ``phi_d_dot`` does not depend on ``dv/dt``.
  ``xi_ddot`` and ``phi_d_dot`` are derived with sympy in ``tools/derive_steering.py``
  (slip 5 of the spec index: the printed ``xi_ddot`` drops a ``kappa_x``) and written out
  here as the chain rule along (7.1) + (2.10).
* :func:`steering_rate`: the three steering-rate laws, ``"full"`` (7.10), ``"guarded"``
  (7.13) and ``"simple"`` (7.14); :func:`eta_term` is ``eta`` of (7.11).
* :func:`cycloidal_gain` (7.16) and :func:`steering_torque` (7.15): the virtual
  spring-damper of the compliant mode.
* :func:`lyapunov_v` (7.20) and :func:`stiffness_mode` (7.19): the hybrid switch.

Controllers (the contract of :mod:`sharewalk.control.base`):

* :class:`VariableStiffness`: the hybrid controller (7.17)-(7.19);
* :class:`RigidSteering`: the same, always in velocity-tracking mode (the "rigid"
  simulation of §7.5);
* :class:`PositionSteering` and :class:`SingularSteering`: the position loops of the
  §7.6.1 experiment on ``phi_d`` (this chapter), ``phi_1 = atan(d omega°/v)`` and
  ``phi_2 = sat(phi_1)`` (Soetanto's ``omega°`` of (7.21)).

The steering commands travel in ``Command.actuators``: ``steer_mode`` (1 velocity, 0
torque), ``steer_rate`` [rad/s] and ``steer_torque`` [N m]; the variable stiffness
controllers add ``steer_current_limit`` [A] (the saturation of the torque-mode current,
§7.6.2, which they only pass along to the motor model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._params import ParameterError, param, validate
from ..geometry.angles import wrap_angle
from ..geometry.frenet import advance_abscissa
from ..geometry.path import Path
from ..models.motors import TORQUE_MODE_CURRENT_LIMIT
from .approach import DEFAULT_APPROACH_GAIN
from .base import Command, Observation, sanitize
from .hybrid import hysteresis
from .laws import FrameState, FrameTerms, SoetantoLaw, SoetantoParams, frame_signals, initial_abscissa

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
DEG = math.pi / 180.0

#: u_v laws: (7.10) compensates ``v eta`` always, (7.13) only when it destabilises, (7.14) never.
U_V_LAWS = ("full", "guarded", "simple")
#: Floor of ``|cos(phi) cos(phi_d)|`` in ``eta`` (7.11), which is singular where ``phi`` or
#: ``phi_d`` reaches 90 deg (§7.4.1). The floor only acts within about 3 deg of 90 deg
#: (``cos(88.2 deg)^2 = 1e-3``), where the thesis itself warns that compensating ``v eta``
#: worsens the behaviour; it keeps ``eta`` (and so ``u_v``) finite for any finite input.
ETA_COS_FLOOR = 1e-3
#: Steering commands of every controller here; :class:`VariableStiffness` adds ``steer_current_limit``.
STEERING_ACTUATORS = ("steer_mode", "steer_rate", "steer_torque")
#: ``q`` of a controller that has not yet seen an observation: the first step decides it.
UNDECIDED = -1.0


# ---------------------------------------------------------------- pure functions
def approach_terms(l_y: FloatArray, k: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(delta, d delta/dl, d^2 delta/dl^2)`` of (4.10), ``delta = -(pi/2) tanh(k l)``,
    sharing one ``tanh`` [rad, rad/m, rad/m^2]."""
    t = np.tanh(k * l_y)
    sech2 = 1.0 - t * t
    return -0.5 * np.pi * t, -0.5 * np.pi * k * sech2, np.pi * k * k * sech2 * t


def frame_velocity(theta_tilde: FloatArray, l_x: FloatArray, kappa_x: float) -> FloatArray:
    """``xi_dot = cos(theta~) + kappa_x l_x`` of (7.11); the frame moves with ``s_dot = v xi_dot`` (7.10)."""
    return np.cos(theta_tilde) + kappa_x * l_x


class SteeringReference(NamedTuple):
    """The backstepping terms of (7.11), all (B,).

    ``xi_dot`` [-], ``xi_ddot`` [1/s] (its time derivative), ``gamma`` [1/m],
    ``e_theta = theta~ - delta`` [rad] wrapped as in §2.2.5, ``curvature = gamma -
    kappa_theta e_theta = tan(phi_d)/d`` [1/m], ``phi_d`` [rad] and ``phi_d_dot`` [rad/s].
    """

    xi_dot: FloatArray
    xi_ddot: FloatArray
    gamma: FloatArray
    e_theta: FloatArray
    curvature: FloatArray
    phi_d: FloatArray
    phi_d_dot: FloatArray


def steering_reference(l_x: FloatArray, l_y: FloatArray, theta_tilde: FloatArray, phi: FloatArray,
                       v: FloatArray, c: FloatArray, dc: FloatArray, delta: FloatArray, ddelta: FloatArray,
                       d2delta: FloatArray, *, kappa_x: float, kappa_theta: float,
                       front_distance: float) -> SteeringReference:
    """The desired steering angle ``phi_d`` of (7.11) and its time derivative.

    Inputs: frame coordinates ``l_x``, ``l_y`` [m], ``theta~`` [rad]; the measured
    steering angle ``phi`` [rad]; the user's speed ``v`` [m/s]; ``c(s)`` [1/m] and
    ``dc/ds`` [1/m^2] at the frame; ``delta``, ``delta'``, ``delta''`` at ``l_y``.

    ``phi_d_dot`` and ``xi_ddot`` are the chain rule along (7.1) + (2.10) with ``s_dot =
    v xi_dot`` (derived with sympy, ``tools/derive_steering.py``): both are ``v`` times a
    function of the state, so they vanish for a still walker and need no ``dv/dt``.
    """
    d = front_distance
    cos_t, sin_t = np.cos(theta_tilde), np.sin(theta_tilde)
    xi_dot = cos_t + kappa_x * l_x
    s_dot = v * xi_dot
    # (2.10) with omega = v tan(phi) / d of (7.1)
    l_x_dot = -s_dot * (1.0 - c * l_y) + v * cos_t
    lateral = sin_t - c * xi_dot * l_x  # l_y_dot = v * lateral
    l_y_dot = v * lateral
    theta_dot = v * np.tan(phi) / d - c * s_dot
    xi_ddot = -sin_t * theta_dot + kappa_x * l_x_dot  # slip 5: kappa_x multiplies all of l_x_dot
    gamma = c * xi_dot + ddelta * lateral
    lateral_dot = cos_t * theta_dot - dc * s_dot * xi_dot * l_x - c * xi_ddot * l_x - c * xi_dot * l_x_dot
    gamma_dot = dc * s_dot * xi_dot + c * xi_ddot + d2delta * l_y_dot * lateral + ddelta * lateral_dot
    e_theta = wrap_angle(theta_tilde - delta)
    e_theta_dot = theta_dot - ddelta * l_y_dot
    curvature = gamma - kappa_theta * e_theta
    w = d * curvature
    phi_d = np.arctan(w)
    # d/dt atan(w) = w_dot / (1 + w^2), with 1 + w^2 = hypot(1, w)^2 free of overflow
    inv = 1.0 / np.hypot(1.0, w)
    phi_d_dot = d * (gamma_dot - kappa_theta * e_theta_dot) * inv * inv
    return SteeringReference(xi_dot, xi_ddot, gamma, e_theta, curvature, phi_d, phi_d_dot)


def eta_term(e_theta: FloatArray, e_phi: FloatArray, phi: FloatArray, phi_d: FloatArray,
             front_distance: float) -> FloatArray:
    """``eta = 4 e_theta cos(e_phi/2) / (d cos(phi) cos(phi_d))`` of (7.11) [1/m].

    ``|cos(phi) cos(phi_d)|`` is floored at :data:`ETA_COS_FLOOR` (sign kept), so that
    ``eta`` stays finite at 90 deg.
    """
    cc = np.cos(phi) * np.cos(phi_d)
    cc = np.where(cc < 0.0, np.minimum(cc, -ETA_COS_FLOOR), np.maximum(cc, ETA_COS_FLOOR))
    return 4.0 * e_theta * np.cos(0.5 * e_phi) / (front_distance * cc)


def lyapunov_v(e_theta: FloatArray, e_phi: FloatArray) -> FloatArray:
    """``V = e_theta^2/2 + 1 - cos(e_phi/2)`` (7.20), the ``V_2`` of the proof of Theorem 8.

    ``e_phi = phi - phi_d`` is not wrapped: both angles lie in (-90, 90) deg, and the
    wrap would make ``V`` jump.
    """
    return 0.5 * e_theta * e_theta + 1.0 - np.cos(0.5 * e_phi)


def steering_rate(law: str, phi_d_dot: FloatArray, e_phi: FloatArray, e_theta: FloatArray, eta: FloatArray,
                  v: FloatArray, *, kappa_phi: float, kappa_theta: float, m_phi: float) -> FloatArray:
    """The steering rate ``u_v`` [rad/s] of the velocity-tracking mode.

    ``"full"`` (7.10): ``phi_d_dot - kappa_phi sin(e_phi/2) - v eta``, for which
    ``V_2_dot = -v kappa_theta e_theta^2 - kappa_phi/2 sin^2(e_phi/2)`` (Theorem 8);
    ``"guarded"`` (7.13): the ``v eta`` term only where ``eta/2 sin(e_phi/2) >
    kappa_theta/m_phi e_theta^2`` (``max(0, sign(.))``: not at equality);
    ``"simple"`` (7.14): without ``v eta``.
    """
    sin_half = np.sin(0.5 * e_phi)
    base = phi_d_dot - kappa_phi * sin_half
    if law == "simple":
        return base
    if law == "full":
        return base - v * eta
    if law == "guarded":
        destabilising = 0.5 * eta * sin_half - (kappa_theta / m_phi) * e_theta * e_theta > 0.0
        return base - np.where(destabilising, v * eta, 0.0)
    raise ValueError(f"unknown u_v law {law!r}; expected one of {list(U_V_LAWS)}")


def cycloidal_gain(e_theta: FloatArray, theta_max: float, gain_max: float) -> FloatArray:
    """Cycloidal gain (7.16): ``gain_max (r - sin(2 pi r)/(2 pi))`` with ``r = |e_theta|/Theta``.

    ``r`` is saturated at 1: the gain is 0 at ``e_theta = 0``, grows monotonically (its
    slope ``1 - cos(2 pi r)`` is zero at both ends) and stays at ``gain_max`` for
    ``|e_theta| >= Theta``. (Unsaturated, the printed formula would keep growing past
    ``Theta``, to ``2 gain_max`` at ``2 Theta``, so ``gain_max`` would not be the maximum.)
    """
    r = np.minimum(np.abs(e_theta) / theta_max, 1.0)
    return gain_max * np.clip(r - np.sin(2.0 * np.pi * r) / (2.0 * np.pi), 0.0, 1.0)


def steering_torque(phi: FloatArray, phi_rate: FloatArray, phi_d: FloatArray, phi_d_dot: FloatArray,
                    kappa_p: FloatArray, kappa_v: FloatArray) -> FloatArray:
    """``u_tau = -kappa_p (phi - phi_d) - kappa_v (v_phi - phi_d_dot)`` (7.15) [N m]."""
    return -kappa_p * (phi - phi_d) - kappa_v * (phi_rate - phi_d_dot)


def stiffness_mode(q: FloatArray, V: FloatArray, v_in: float, v_out: float) -> FloatArray:
    """One evaluation of the mode automaton (7.19) on ``V`` (7.20).

    Closed jump sets: ``q = 0`` jumps to 1 when ``V >= v_out`` (D_0) and ``q = 1`` to 0
    when ``V <= v_in`` (D_1). An :data:`UNDECIDED` ``q`` (first step) starts in 1 if ``V >=
    v_in`` (the flow set C_1) and in 0 otherwise (C_0), without a jump at that step.
    """
    return np.where(q < 0.0, np.where(V >= v_in, 1.0, 0.0), hysteresis(q, V, v_in, v_out))


# ---------------------------------------------------------------- parameters
def _gain(default: float, unit: str, symbol: str, source: str, doc: str, le: float = 100.0) -> float:
    """A positive gain up to ``le`` (a plausible range chosen, far beyond the thesis' values)."""
    return param(default, unit=unit, symbol=symbol, source=f"{source}; plausible range chosen", doc=doc, gt=0.0,
                 le=le)


def _approach_param() -> float:
    return param(DEFAULT_APPROACH_GAIN, unit="1/m", symbol="k", source="(4.10); plausible range chosen",
                 doc="gain of delta(l) = -pi/2 tanh(k l)", gt=0.0, le=100.0)


@dataclass(frozen=True, kw_only=True)
class StiffnessParams:
    """Variable stiffness steering (7.10)-(7.20); defaults of the simulations of §7.5."""

    kappa_x: float = _gain(1.0, "1/m", "kappa_x", "(7.11); 1 in §7.5", "frame velocity gain")
    kappa_theta: float = _gain(2.0, "1/m", "kappa_theta", "(7.11); 2 in §7.5", "attitude error gain of phi_d")
    kappa_phi: float = _gain(10.0, "1/s", "kappa_phi", "(7.10); 10 in §7.5", "steering error gain of u_v", le=200.0)
    m_phi: float = param(2.0, unit="", symbol="m_phi", source="(7.13); 2 in §7.5; plausible range chosen",
                         doc="safety factor of the guarded u_v law", gt=1.0, le=100.0)
    u_v_law: str = param("guarded", unit="", symbol="u_v", source="(7.10), (7.13), (7.14); (7.13) in §7.5",
                         doc="steering rate law: full (7.10), guarded (7.13) or simple (7.14)", choices=U_V_LAWS)
    kappa_p_max: float = _gain(2.5, "N m/rad", "kappa_p bar", "(7.16); 2.5 in §7.5", "maximum stiffness")
    kappa_v_max: float = _gain(0.1, "N m s/rad", "kappa_v bar", "(7.16); 0.1 in §7.5", "maximum damping", le=10.0)
    stiffness_theta: float = param(70.0 * DEG, unit="rad", symbol="Theta", source="(7.16); 70 deg in §7.5",
                                   doc="attitude error at which the gains reach their maximum", gt=0.0,
                                   le=0.5 * math.pi)
    v_in: float = param(0.14, unit="", symbol="V_in", source="(7.19); 0.14 in §7.5",
                        doc="the robot hands back (torque mode) when V <= V_in (V of (7.20) never exceeds "
                            "pi^2/2 + 2 = 6.9)", gt=0.0, le=10.0)
    v_out: float = param(0.75, unit="", symbol="V_out", source="(7.19); Theta^2/2 = 0.75 in §7.5",
                         doc="the robot takes over (velocity mode) when V >= V_out (V of (7.20) never exceeds "
                             "pi^2/2 + 2 = 6.9)", gt=0.0, le=10.0)
    current_limit: float = param(TORQUE_MODE_CURRENT_LIMIT, unit="A", symbol="", source="§7.6.2",
                                 doc="saturation of the torque-mode motor current the controller sets (the "
                                     "drive never exceeds its own limit, [vehicle.motor] current_limit_a; plausible range "
                                     "chosen as for it)", gt=0.0, le=100.0)
    approach_gain: float = _approach_param()

    def __post_init__(self) -> None:
        validate(self)
        if not self.v_out > self.v_in:
            raise ParameterError("v_out", "v_out must be greater than v_in (hysteresis of (7.19))")


_SOETANTO = SoetantoParams()


@dataclass(frozen=True, kw_only=True)
class SingularSteeringParams:
    """Steering to Soetanto's ``omega°`` (7.21) through ``phi_1 = atan(d omega°/v)`` (§7.6.1).

    ``kappa_x`` is the ``kappa_1`` of (2.12) (the name (7.21) uses); the gains default to
    those of :class:`~sharewalk.control.laws.SoetantoParams`.
    """

    kappa_x: float = _gain(_SOETANTO.kappa1, "1/s", "kappa_x", "(7.21) (kappa_1 of (2.12))",
                           "frame velocity gain on l_x")
    kappa2: float = _gain(_SOETANTO.kappa2, "1/s", "kappa_2", "(7.21)", "attitude error gain")
    kappa3: float = _gain(_SOETANTO.kappa3, "1/m^2", "kappa_3", "(7.21)", "lateral error gain")
    saturation: float | None = param(None, unit="rad", symbol="L", source="§7.6.1: 45 deg for phi_2",
                                     doc="saturation of the steering reference (none: phi_1, 45 deg: phi_2)",
                                     gt=0.0, le=0.5 * math.pi)
    position_gain: float = _gain(10.0, "1/s", "", "chosen (§7.6.1 gives none)",
                                 "gain of the steering angle loop in velocity mode", le=200.0)
    approach_gain: float = _approach_param()

    def __post_init__(self) -> None:
        validate(self)


# ---------------------------------------------------------------- controllers
class SteeringState(NamedTuple):
    """State of the variable stiffness controllers: the frame abscissa ``s`` [m] and the
    motor mode ``q`` (1 velocity-tracking/rigid, 0 torque-tracking/compliant,
    :data:`UNDECIDED` before the first step)."""

    s: FloatArray
    q: FloatArray


def _check_distance(value: float, name: str) -> float:
    if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ParameterError(name, f"expected a finite value > 0, got {value!r}")
    return float(value)


def _measure(obs: Observation) -> tuple[Observation, BoolArray, FloatArray, FloatArray]:
    """Sanitised observation, mask of valid walkers, measured ``phi`` and ``phi_rate``
    (0 when the walker reports none; a non-finite one invalidates the walker)."""
    obs, valid = sanitize(obs)
    ok = np.ones(np.shape(obs.x), dtype=bool) if valid is None else valid
    zero = np.zeros(np.shape(obs.x))
    out = []
    for a in (obs.phi, obs.phi_rate):
        if a is None:
            out.append(zero)
        else:
            a = np.broadcast_to(np.asarray(a, dtype=float), zero.shape)
            finite = np.isfinite(a)
            ok = ok & finite
            out.append(np.where(finite, a, 0.0))
    return obs, ok, out[0], out[1]


def _frame(path: Path, s: FloatArray, obs: Observation,
           k: float) -> tuple[FrameTerms, FloatArray, FloatArray]:
    """:func:`~sharewalk.control.laws.frame_terms` plus ``dc/ds`` and ``delta''``.

    ``dc/ds`` comes from :meth:`Path.evaluate_clamped` (each clothoid piece has a
    constant sharpness; at a joint it is the next piece's).
    """
    p = path.evaluate_clamped(s)
    c, sn = np.cos(p.theta), np.sin(p.theta)
    ex = obs.x - p.x
    ey = obs.y - p.y
    l_y = ey * c - ex * sn
    theta_tilde = wrap_angle(obs.theta - p.theta)
    delta, ddelta, d2delta = approach_terms(l_y, k)
    f = FrameTerms(ex * c + ey * sn, l_y, theta_tilde, p.kappa, delta, ddelta, wrap_angle(theta_tilde - delta))
    return f, p.dkappa, d2delta


def _all_finite(ok: BoolArray, arrays: list[FloatArray]) -> BoolArray:
    for a in arrays:
        ok = ok & np.isfinite(a)
    return ok


def _zero_where(ok: BoolArray, values: dict[str, FloatArray]) -> dict[str, FloatArray]:
    if ok.all():
        return values
    return {k: np.where(ok, a, 0.0) for k, a in values.items()}


class VariableStiffness:
    """Hybrid variable stiffness steering (7.17)-(7.19), Theorem 9.

    Each step measures ``V`` (7.20) and updates the motor mode ``q`` (:func:`stiffness_mode`):

    * ``q = 1`` (velocity-tracking, stiff): the motors track ``u_v`` (``u_v_law``) and the
      robot holds all the authority (1);
    * ``q = 0`` (torque-tracking, compliant): the motors apply ``u_tau`` (7.15) with the
      cycloidal gains (7.16); the robot's share of the authority is ``kappa_p /
      kappa_p_max`` in [0, 1] (the gradual allocation of §7.2.2).

    The frame moves with ``s_dot = v xi_dot`` (7.10) in both modes. The command requests
    ``omega = v tan(phi_d)/d`` and ``curvature = tan(phi_d)/d``; ``actuators`` carries
    ``steer_mode`` (``q``), ``steer_rate`` (``u_v``, used in velocity mode), ``steer_torque``
    (``u_tau``, used in torque mode) and ``steer_current_limit``. The walker reports the
    measured ``phi`` and ``phi_rate`` (0 if absent). A walker whose observation is not
    finite, or whose commands would not be, gets the passive command (torque mode, no
    torque, authority 0) and keeps its mode for the next step.
    """

    actuators: tuple[str, ...] = (*STEERING_ACTUATORS, "steer_current_limit")
    imposes_omega = True
    step_metrics = ("steering",)
    #: velocity-tracking always (:class:`RigidSteering`)
    rigid = False

    def __init__(self, path: Path, params: StiffnessParams | None, front_distance: float) -> None:
        self.path = path
        self.params = params or StiffnessParams()
        self.front_distance = _check_distance(front_distance, "front_distance")

    @property
    def plot_thresholds(self) -> dict[str, float]:
        """Attitude errors [rad] worth marking: ``Theta``, where the gains (7.16) saturate."""
        return {"Theta": self.params.stiffness_theta}

    def init(self, batch: int, observation: Observation | None = None) -> SteeringState:
        q = np.full(batch, 1.0 if self.rigid else UNDECIDED)
        return SteeringState(initial_abscissa(self.path, batch, observation), q)

    def step(self, state: SteeringState, obs: Observation, dt: float) -> tuple[SteeringState, Command]:
        p = self.params
        d = self.front_distance
        obs, ok, phi, phi_rate = _measure(obs)
        f, dc, d2delta = _frame(self.path, state.s, obs, p.approach_gain)
        v = obs.v
        with np.errstate(over="ignore", invalid="ignore"):
            ref = steering_reference(f.l_x, f.l_y, f.theta_tilde, phi, v, f.kappa, dc, f.delta, f.ddelta, d2delta,
                                     kappa_x=p.kappa_x, kappa_theta=p.kappa_theta, front_distance=d)
            e_phi = phi - ref.phi_d
            eta = eta_term(ref.e_theta, e_phi, phi, ref.phi_d, d)
            V = lyapunov_v(ref.e_theta, e_phi)
            u_v = steering_rate(p.u_v_law, ref.phi_d_dot, e_phi, ref.e_theta, eta, v, kappa_phi=p.kappa_phi,
                                kappa_theta=p.kappa_theta, m_phi=p.m_phi)
            kappa_p = cycloidal_gain(ref.e_theta, p.stiffness_theta, p.kappa_p_max)
            kappa_v = cycloidal_gain(ref.e_theta, p.stiffness_theta, p.kappa_v_max)
            u_tau = steering_torque(phi, phi_rate, ref.phi_d, ref.phi_d_dot, kappa_p, kappa_v)
            omega = v * ref.curvature
        ok = _all_finite(ok, [ref.phi_d, ref.phi_d_dot, ref.curvature, omega, V, u_v, u_tau])
        q = state.q if self.rigid else stiffness_mode(state.q, V, p.v_in, p.v_out)
        q = np.where(ok, q, state.q)  # no jump on an invalid step
        mode = np.where(ok, q, 0.0)
        authority = np.where(mode > 0.5, 1.0, kappa_p / p.kappa_p_max)
        out = _zero_where(ok, {"authority": authority, "omega": omega, "curvature": ref.curvature,
                               "steer_rate": u_v, "steer_torque": u_tau})
        signals = frame_signals(state.s, f)
        signals.update(_zero_where(ok, {"phi_d": ref.phi_d, "phi_d_dot": ref.phi_d_dot, "e_phi": e_phi, "V": V,
                                        "kappa_p": kappa_p, "kappa_v": kappa_v, "u_v": u_v, "u_tau": u_tau}))
        signals["q"] = mode
        signals = _zero_where(_all_finite(np.ones_like(ok), list(signals.values())), signals)
        actuators = {"steer_mode": mode, "steer_rate": out["steer_rate"], "steer_torque": out["steer_torque"],
                     "steer_current_limit": np.full(mode.shape, p.current_limit)}
        s_next = advance_abscissa(self.path, state.s, v * ref.xi_dot, dt)
        command = Command(authority=out["authority"], omega=out["omega"], curvature=out["curvature"],
                          actuators=actuators, signals=signals)
        return SteeringState(s_next, q), command


class RigidSteering(VariableStiffness):
    """Theorem 7: :class:`VariableStiffness` with the velocity-tracking mode always on
    (``q = 1``, authority 1), the "rigid" simulation of §7.5."""

    rigid = True

    @property
    def plot_thresholds(self) -> dict[str, float]:
        return {}


def _position_command(s_next: FloatArray, frame: dict[str, FloatArray], ok: BoolArray, phi: FloatArray,
                      phi_ref: FloatArray, v: FloatArray, gain: float, d: float,
                      extra: dict[str, FloatArray]) -> tuple[FrameState, Command]:
    """Velocity-mode position loop ``steer_rate = gain (phi_ref - phi)`` on a reference angle
    (``frame``: the frame signals; ``extra``: more signals)."""
    with np.errstate(over="ignore", invalid="ignore"):
        curvature = np.tan(phi_ref) / d
        omega = v * curvature
        rate = gain * (phi_ref - phi)
    ok = _all_finite(ok, [curvature, omega, rate, *extra.values()])
    out = _zero_where(ok, {"authority": np.ones_like(phi), "omega": omega, "curvature": curvature,
                           "steer_rate": rate})
    mode = ok.astype(float)
    signals = dict(frame)
    signals.update(_zero_where(ok, {"phi_ref": phi_ref, "e_phi": phi - phi_ref, **extra}))
    signals = _zero_where(_all_finite(np.ones_like(ok), list(signals.values())), signals)
    actuators = {"steer_mode": mode, "steer_rate": out["steer_rate"], "steer_torque": np.zeros_like(phi)}
    return FrameState(s_next), Command(authority=out["authority"], omega=out["omega"], curvature=out["curvature"],
                                       actuators=actuators, signals=signals)


class PositionSteering:
    """Case ``"phi_d"`` of §7.6.1: the motors (velocity mode) track ``phi_d`` of (7.11)
    with ``steer_rate = position_gain (phi_d - phi)`` and no variable stiffness.

    Only ``kappa_x``, ``kappa_theta`` and ``approach_gain`` of the :class:`StiffnessParams`
    are used. ``phi_d`` does not depend on ``v``, so a still walker keeps its wheels.
    """

    actuators: tuple[str, ...] = STEERING_ACTUATORS
    imposes_omega = True
    step_metrics = ("steering",)

    def __init__(self, path: Path, params: StiffnessParams | None, front_distance: float,
                 position_gain: float = 10.0) -> None:
        self.path = path
        self.params = params or StiffnessParams()
        self.front_distance = _check_distance(front_distance, "front_distance")
        self.position_gain = _check_distance(position_gain, "position_gain")

    def init(self, batch: int, observation: Observation | None = None) -> FrameState:
        return FrameState(initial_abscissa(self.path, batch, observation))

    def step(self, state: FrameState, obs: Observation, dt: float) -> tuple[FrameState, Command]:
        p = self.params
        obs, ok, phi, _ = _measure(obs)
        f, dc, d2delta = _frame(self.path, state.s, obs, p.approach_gain)
        with np.errstate(over="ignore", invalid="ignore"):
            ref = steering_reference(f.l_x, f.l_y, f.theta_tilde, phi, obs.v, f.kappa, dc, f.delta, f.ddelta,
                                     d2delta, kappa_x=p.kappa_x, kappa_theta=p.kappa_theta,
                                     front_distance=self.front_distance)
        s_next = advance_abscissa(self.path, state.s, obs.v * ref.xi_dot, dt)
        return _position_command(s_next, frame_signals(state.s, f), ok, phi, ref.phi_d, obs.v, self.position_gain,
                                 self.front_distance, {"phi_d": ref.phi_d, "phi_d_dot": ref.phi_d_dot})


class SingularSteering:
    """Cases ``"phi_1"`` and ``"phi_2"`` of §7.6.1: steering to Soetanto's ``omega°`` (7.21).

    ``phi_1 = atan(d omega°/v)``, computed as ``atan2(d omega°, max(v, 0))`` so that a
    still walker gets exactly ``+-90 deg`` (0 if ``omega° = 0``), the singularity of §7.3;
    with ``saturation`` set, ``phi_2 = sat(phi_1)`` (45 deg in §7.6.1). The motors
    (velocity mode) track it with ``steer_rate = position_gain (phi_ref - phi)``. The
    frame and ``omega°`` are those of :class:`~sharewalk.control.laws.SoetantoLaw`.
    """

    actuators: tuple[str, ...] = STEERING_ACTUATORS
    imposes_omega = True
    step_metrics = ("steering",)

    def __init__(self, path: Path, params: SingularSteeringParams | None, front_distance: float) -> None:
        self.path = path
        self.params = params or SingularSteeringParams()
        self.front_distance = _check_distance(front_distance, "front_distance")
        p = self.params
        self._law = SoetantoLaw(path, SoetantoParams(kappa1=p.kappa_x, kappa2=p.kappa2, kappa3=p.kappa3,
                                                     approach_gain=p.approach_gain))

    def init(self, batch: int, observation: Observation | None = None) -> FrameState:
        return self._law.init(batch, observation)

    def step(self, state: FrameState, obs: Observation, dt: float) -> tuple[FrameState, Command]:
        p = self.params
        d = self.front_distance
        clean, ok, phi, _ = _measure(obs)
        law_state, law_cmd = self._law.step(state, clean, dt)
        omega_c = law_cmd.omega
        with np.errstate(over="ignore", invalid="ignore"):
            phi_1 = np.arctan2(d * omega_c, np.maximum(clean.v, 0.0))
        phi_ref = phi_1 if p.saturation is None else np.clip(phi_1, -p.saturation, p.saturation)
        return _position_command(law_state.s, dict(law_cmd.signals), ok, phi, phi_ref, clean.v, p.position_gain, d,
                                 {"phi_1": phi_1, "omega_soetanto": omega_c})
