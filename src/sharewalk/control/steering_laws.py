"""The pure laws of variable stiffness front steering (thesis chapter 7): functions of arrays.

The walker is the car-like model (7.1) on the dynamic Frenet frame (2.10): the user
pushes with ``v >= 0``, the robot steers the virtual front wheel ``phi``. Its motors work
either in *velocity-tracking* mode (``phi_dot = u_v``, the robot is stiff) or in
*torque-tracking* mode (``J phi_ddot = u_tau + user torque``, (7.8), compliant).

* :func:`steering_reference`: the backstepping terms of (7.11) (``xi_dot``, ``xi_ddot``,
  ``gamma``, ``phi_d``, ``phi_d_dot``). ``phi_d = atan(d (gamma - kappa_theta e_theta))``
  does not depend on ``v`` (Remark 1), so ``phi_d_dot`` does not depend on ``dv/dt``.
  ``xi_ddot`` and ``phi_d_dot`` are derived with sympy in ``tools/derive_steering.py``
  (slip 5 of the spec index: the printed ``xi_ddot`` drops a ``kappa_x``) and written out
  here as the chain rule along (7.1) + (2.10); the frame quantities (``xi_dot`` of (4.7),
  its derivative, the rates (2.10)) are those of :mod:`sharewalk.geometry.frenet`.
* :func:`steering_rate`: the three steering-rate laws, ``"full"`` (7.10), ``"guarded"``
  (7.13) and ``"simple"`` (7.14); :func:`eta_term` is ``eta`` of (7.11).
* :func:`cycloidal_gain` (7.16) and :func:`steering_torque` (7.15): the virtual
  spring-damper of the compliant mode.
* :func:`lyapunov_v` (7.20) and :func:`stiffness_mode` (7.19): the hybrid switch.

Each also exists for one walker on floats (``*_point``: :func:`steering_reference_point`,
:func:`eta_point`, :func:`lyapunov_point`, :func:`steering_rate_point`,
:func:`cycloidal_gain_point`, :func:`steering_torque_point`, :func:`stiffness_mode_point`),
the same arithmetic in the same order, marked :func:`~sharewalk.kernels.jitable` for the
compiled step of :mod:`sharewalk.control.stiffness` (tested equal to these numpy laws in
``tests/control/test_strategy_kernels.py``).

The controllers built on them are in :mod:`sharewalk.control.stiffness` (chapter 7) and
:mod:`sharewalk.control.steering_experiments` (§7.6.1).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry.angles import wrap_angle
from ..geometry.frenet import dynamic_frame_rates, frame_velocity, frame_velocity_rate, lateral_rate
from ..geometry.sampled import wrap
from ..kernels import jitable
from .approach import TanhApproach
from .hybrid import hysteresis
from .laws import gamma_term

FloatArray = NDArray[np.float64]

__all__ = [
    "ETA_COS_FLOOR", "U_V_LAWS", "UNDECIDED", "SteeringReference", "approach_terms", "cycloidal_gain", "eta_term",
    "frame_velocity", "lyapunov_v", "steering_rate", "steering_reference", "steering_torque", "stiffness_mode",
    "cycloidal_gain_point", "eta_point", "lyapunov_point", "steering_rate_point", "steering_reference_point",
    "steering_torque_point", "stiffness_mode_point",
]

#: u_v laws: (7.10) compensates ``v eta`` always, (7.13) only when it destabilises, (7.14) never.
U_V_LAWS = ("full", "guarded", "simple")
#: Floor of ``|cos(phi) cos(phi_d)|`` in ``eta`` (7.11), which is singular where ``phi`` or
#: ``phi_d`` reaches 90 deg (§7.4.1). The floor only acts within about 3 deg of 90 deg
#: (``cos(88.2 deg)^2 = 1e-3``), where the thesis itself warns that compensating ``v eta``
#: worsens the behaviour; it keeps ``eta`` (and so ``u_v``) finite for any finite input.
ETA_COS_FLOOR = 1e-3
#: ``q`` of a controller that has not yet seen an observation: the first step decides it.
UNDECIDED = -1.0


def approach_terms(l_y: ArrayLike, k: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(delta, d delta/dl, d^2 delta/dl^2)`` of (4.10), ``delta = -(pi/2) tanh(k l)``
    [rad, rad/m, rad/m^2]: :meth:`TanhApproach.derivatives <sharewalk.control.approach.TanhApproach.derivatives>`
    for the gain ``k``."""
    return TanhApproach(k=k).derivatives(l_y)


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
    xi_dot = frame_velocity(theta_tilde, l_x, kappa_x)
    s_dot = v * xi_dot
    # (2.10) with omega = v tan(phi) / d of (7.1); its l_y row as v times the rate per unit
    # speed that gamma uses (the same value, rounded as in gamma)
    l_x_dot, _, theta_dot = dynamic_frame_rates(c, l_x, l_y, theta_tilde, v, v * np.tan(phi) / d, s_dot)
    lateral = lateral_rate(c, l_x, theta_tilde, 1.0, xi_dot)
    l_y_dot = v * lateral
    xi_ddot = frame_velocity_rate(theta_tilde, theta_dot, l_x_dot, kappa_x)
    gamma = gamma_term(c, xi_dot, lateral, ddelta)
    lateral_dot = (np.cos(theta_tilde) * theta_dot - dc * s_dot * xi_dot * l_x - c * xi_ddot * l_x
                   - c * xi_dot * l_x_dot)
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


# ---------------------------------------------------------------- one walker, on floats
@jitable
def steering_reference_point(l_x: float, l_y: float, theta_tilde: float, phi: float, v: float, c: float, dc: float,
                             delta: float, ddelta: float, d2delta: float, kappa_x: float, kappa_theta: float,
                             front_distance: float) -> tuple[float, float, float, float, float, float, float]:
    """:func:`steering_reference` for one walker: the fields of :class:`SteeringReference`
    as a tuple of floats (the same operations in the same order)."""
    d = front_distance
    cos_t = math.cos(theta_tilde)
    sin_t = math.sin(theta_tilde)
    xi_dot = cos_t + kappa_x * l_x  # (4.7)
    s_dot = v * xi_dot
    l_x_dot = -s_dot * (1.0 - c * l_y) + v * cos_t  # (2.10) with omega = v tan(phi) / d
    theta_dot = v * math.tan(phi) / d - c * s_dot
    lateral = -c * xi_dot * l_x + 1.0 * sin_t
    l_y_dot = v * lateral
    xi_ddot = -sin_t * theta_dot + kappa_x * l_x_dot
    gamma = c * xi_dot + ddelta * lateral
    lateral_dot = cos_t * theta_dot - dc * s_dot * xi_dot * l_x - c * xi_ddot * l_x - c * xi_dot * l_x_dot
    gamma_dot = dc * s_dot * xi_dot + c * xi_ddot + d2delta * l_y_dot * lateral + ddelta * lateral_dot
    e_theta = wrap(theta_tilde - delta)
    e_theta_dot = theta_dot - ddelta * l_y_dot
    curvature = gamma - kappa_theta * e_theta
    w = d * curvature
    inv = 1.0 / math.hypot(1.0, w)
    return (xi_dot, xi_ddot, gamma, e_theta, curvature, math.atan(w),
            d * (gamma_dot - kappa_theta * e_theta_dot) * inv * inv)


@jitable
def eta_point(e_theta: float, e_phi: float, phi: float, phi_d: float, front_distance: float) -> float:
    """:func:`eta_term` for one walker."""
    cc = math.cos(phi) * math.cos(phi_d)
    if cc < 0.0:
        cc = -ETA_COS_FLOOR if cc > -ETA_COS_FLOOR else cc
    else:
        cc = ETA_COS_FLOOR if cc < ETA_COS_FLOOR else cc  # a NaN stays NaN, as in np.maximum
    return 4.0 * e_theta * math.cos(0.5 * e_phi) / (front_distance * cc)


@jitable
def lyapunov_point(e_theta: float, e_phi: float) -> float:
    """:func:`lyapunov_v` for one walker."""
    return 0.5 * e_theta * e_theta + 1.0 - math.cos(0.5 * e_phi)


@jitable
def steering_rate_point(law: float, phi_d_dot: float, e_phi: float, e_theta: float, eta: float, v: float,
                        kappa_phi: float, kappa_theta: float, m_phi: float) -> float:
    """:func:`steering_rate` for one walker, the law as its index in :data:`U_V_LAWS` (0
    ``"full"``, 1 ``"guarded"``, 2 ``"simple"``)."""
    sin_half = math.sin(0.5 * e_phi)
    base = phi_d_dot - kappa_phi * sin_half
    if law == 2.0:
        return base
    if law == 0.0:
        return base - v * eta
    destabilising = 0.5 * eta * sin_half - (kappa_theta / m_phi) * e_theta * e_theta > 0.0
    return base - (v * eta if destabilising else 0.0)


@jitable
def cycloidal_gain_point(e_theta: float, theta_max: float, gain_max: float) -> float:
    """:func:`cycloidal_gain` for one walker."""
    r = abs(e_theta) / theta_max
    r = r if (r < 1.0 or r != r) else 1.0  # np.minimum: a NaN stays NaN
    g = r - math.sin(2.0 * math.pi * r) / (2.0 * math.pi)
    return gain_max * min(max(g, 0.0), 1.0)


@jitable
def steering_torque_point(phi: float, phi_rate: float, phi_d: float, phi_d_dot: float, kappa_p: float,
                          kappa_v: float) -> float:
    """:func:`steering_torque` for one walker."""
    return -kappa_p * (phi - phi_d) - kappa_v * (phi_rate - phi_d_dot)


@jitable
def stiffness_mode_point(q: float, V: float, v_in: float, v_out: float) -> float:
    """:func:`stiffness_mode` for one walker."""
    if q < 0.0:
        return 1.0 if V >= v_in else 0.0
    if q < 0.5 and V >= v_out:
        return 1.0
    if q > 0.5 and V <= v_in:
        return 0.0
    return q
