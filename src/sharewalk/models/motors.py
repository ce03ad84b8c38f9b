"""Front steering motors of thesis §7.2.1: two PMSMs on one virtual steering axis.

Each front steering wheel of the walker is driven by a permanent magnet synchronous
motor (PMSM) through a gearbox of ratio ``n_g``. Its dq model is (7.2); the drive applies
the field-oriented decoupling (7.3)-(7.4) and closes PI current loops on the decoupled
dynamics (7.5)-(7.6): ``i_d -> 0`` and ``i_q -> i_q,d``. The wheel torque is (7.7),
``tau_w = 3/2 n_g n_p K_e i_q``. The thesis gives no motor constants (slip 11 of the spec
index): :class:`MotorParams` holds those of a real motor and gearhead, with sources.

Mechanics
---------
The two wheels are slaved to the virtual steering angle ``phi`` by the Ackermann relations
(2.4): their angles are ``phi_i(phi)`` and their rates ``phi_i_dot = r_i(phi) phi_dot`` with
``r_i = d phi_i / d phi`` (2.6), the gains of :func:`~sharewalk.models.kinematics.ackermann_rates`
(:func:`ackermann_gains`). The kinetic energy is ``T = 1/2 J_v(phi) v_phi^2`` with ``J_v =
sum_i r_i^2 J_eq`` and ``J_eq = J_w + n_g^2 J_m`` (7.2); by virtual work the generalised
force on ``phi`` is ``Q = sum_i r_i (tau_w,i - tau_f,i) + tau_user``, and Lagrange's
equation reads::

    J_v(phi) dv_phi/dt = Q - 1/2 J_v'(phi) v_phi^2,      dphi/dt = v_phi.

The quadratic term (the inertia seen by the axis changes with ``phi``) keeps the kinetic
energy of the free axis constant; it is small (``J_v`` grows by 7 % from 0 to 60 deg with
the default geometry). With the currents held at zero the axis is a passive inertia with
friction; in torque mode it is the augmented model (7.8), ``dv_phi/dt = u_tau / J_v``, plus
the user's torque and friction.

Friction ``tau_f`` acts between each wheel and the floor at the wheel's own steering rate
``v_w,i = r_i v_phi``: ``tau_f(v_w) = T_c tanh(v_w / v_s) + b v_w`` (Coulomb smoothed by
``tanh``, plus viscous). The gearhead's own friction and efficiency are neglected.

Wheels are ordered ``[right, left]`` along the last axis of every ``(B, 2)`` array;
``phi > 0`` turns left (counter-clockwise, (2.3)), where the left wheel is the inner one.

Working modes (thesis ``q``)
----------------------------
* ``mode = 1``, velocity tracking (Fig. 7.3): each drive's saturated PI speed loop tracks
  its wheel's reference ``r_i(phi) rate_ref`` (2.6) and outputs ``i_q,d`` clipped at
  :attr:`MotorParams.velocity_current_limit`. The wheel references follow the Ackermann
  relation at every drive sample: two rigidly coupled speed loops whose references
  disagreed with the linkage (e.g. held over the 7 ms period while ``phi`` moves) would
  slowly wind their integrators against each other. Anti-windup by clamping (conditional
  integration): the integrator stops while the output is saturated in the direction of the
  error, and is bounded by the limit. At an end stop a reference pointing into the stop is
  replaced by zero and an integral term pushing into it is cleared (the drive's software
  limit), so the loop holds the wheel at the stop instead of pushing into it.
* ``mode = 0``, torque tracking (Fig. 7.2): once per control period, from the measured
  ``phi``, the virtual torque ``torque_ref`` is split between the wheels with the least
  currents, ``tau_w,d,i = torque_ref r_i / sum_j r_j^2`` (this satisfies ``sum_i r_i
  tau_w,d,i = torque_ref`` and minimises ``i_r^2 + i_l^2``, the integrand of the
  cooperation index (7.23)); (7.7) is inverted to ``i_q,d`` and each ``|i_q,d|`` is clipped
  at :attr:`MotorParams.current_limit` (2 A, §7.6.2). When one wheel saturates the other
  takes the rest of the torque, up to its own limit.
* Mode switches are bumpless: while in torque mode the speed-loop integrator tracks the
  torque-mode current command, so on a switch to velocity mode the integral action starts
  from the current already applied and only the proportional part acts on the new error.

(§7.2.1 says the auxiliary input ``v'_d`` acts on the quadrature current error; it is
``v'_q`` by (7.5), while ``v'_d`` drives ``i_d`` to zero.)

Numerics
--------
A control period ``dt`` is split into :attr:`MotorParams.substeps` drive samples of ``h =
dt / substeps`` (default 28: 250 us at the 7 ms loop of §3). At each sample the drive
reads the currents and speeds, runs the speed loop and the current PI loops with the
decoupling (7.3)-(7.4), limits the amplitude of ``(nu_d, nu_q)`` to ``V_max`` and holds
the voltage over the sample (ZOH). The ``R-L`` current dynamics of (7.2) are integrated
exactly over the sample (exponential of ``-R_s h / L``), with the speed and the coupling
terms held at their sample values, so the decoupling is exact as assumed in the thesis.
The current PI gains are placed in discrete time (:meth:`MotorParams.current_gains`): the
integral zero cancels the discrete plant pole and the proportional gain puts the
closed-loop pole at ``exp(-2 pi f_c h)``. The sampled current response is then exactly
that of a first-order lag of bandwidth :attr:`MotorParams.current_bandwidth` whatever
``h`` (no overshoot, so a commanded current is never exceeded while the voltage does not
saturate), and the gains tend to the continuous ``K_p = L omega_c``, ``K_i = R_s omega_c``
as ``h -> 0``; this is why few samples suffice. The mechanics take a semi-implicit Euler
step (friction linearised implicitly: stable for any ``h``) and then ``v *= sqrt(J_v(phi) /
J_v(phi+))``, which keeps ``1/2 J_v v^2`` of the free axis exactly. Against 560 samples per
period, 28 samples deviate by about 0.05 % in ordinary manoeuvres and by at most 0.4 % of
the peak rate and 1 % of the peak current in violent, voltage-saturated velocity steps
(the coarser sample sees less of the voltage saturation); halving ``h`` changes results
by a fraction of a percent (tested).

The step is the kernel ``motors.step`` of :mod:`sharewalk.kernels`: the vectorized numpy
reference :func:`steering_step_reference` and the per-walker loop :func:`steering_step`
that numba compiles (a few microseconds per walker and period instead of ~1.4 ms of numpy
calls at a batch of one); they agree to 1e-12 (``tests/models/test_motors_kernel.py``).
:meth:`SteeringMotors.step` computes the constants of a period once per ``dt`` and calls
the kernel.

End stops: ``|phi| <= max_steering``. When a sample would carry ``phi`` past a stop, ``phi``
is clamped to it and ``v_phi`` is set to zero (an inelastic stop); a torque pulling away
from the stop lets the axis leave it.

Limits of validity: the current limit holds while the voltage does not saturate, i.e.
while the back-EMF ``n_g n_p K_e v_w`` (0.624 V per rad/s of wheel rate) stays below
``V_max`` (wheel rates below about 22 rad/s). Faster, a back-driven motor's current is no
longer controlled (as on the real drive).

Guards: non-finite references (``rate_ref``, ``torque_ref``, ``tau_user``) are treated as
zero, a non-finite ``mode`` as torque mode (the compliant one), and every reference is
bounded by ``+-1e6`` (a numerical guard, orders of magnitude beyond anything physical),
so that finite inputs never produce NaN or inf.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._params import ParameterError, param, validate
from ..kernels import kernel
from .geometry import WalkerGeometry
from .kinematics import ackermann_angles

FloatArray = NDArray[np.float64]

_REF_BOUND = 1e6  # numerical guard on every reference (see the module docstring)
_SIDES = np.array([1.0, -1.0])  # [right, left]: sign of w/2 in the regular form of (2.4)
_SIDES.flags.writeable = False
#: Walkers the compiled step advances together, drive sample by drive sample.
_BLOCK = 32

# The defaults below are those of a maxon EC 45 flat, 50 W, 24 V winding (maxon catalogue,
# "EC 45 flat Ø43.5 mm, brushless, 50 Watt"): terminal resistance 0.942 ohm and terminal
# inductance 0.363 mH phase to phase, torque constant 36.0 mNm/A, rotor inertia 135 g cm^2,
# 8 pole pairs, nominal (max. continuous) current 2.52 A, stall current 26 A, with a maxon
# GP 42 C planetary gearhead 26:1 (2 stages; the 53:1 three-stage version makes the steering axis
# four times heavier, n_g^2 J_m, and the compliant mode of §7.5 then swings instead of settling).
_DATASHEET_MOTOR = "datasheet maxon EC 45 flat 50 W 24 V"
_DATASHEET_GEAR = "datasheet maxon GP 42 C 26:1"


#: Torque-mode current saturation of §7.6.2 ("a safe saturation of 2A") [A].
TORQUE_MODE_CURRENT_LIMIT = 2.0


@dataclass(frozen=True, kw_only=True)
class MotorParams:
    """Constants of ONE steering wheel's PMSM, gearhead, drive and floor friction.

    Phase values for the dq model (7.2) come from the datasheet's phase-to-phase values of
    the star-connected winding: ``R_s = R_tt / 2``, ``L_d = L_q = L_tt / 2`` (surface
    magnets: no saliency, so the reluctance term of (7.2) vanishes). ``K_e`` follows the
    thesis' convention ``tau_m = 3/2 n_p K_e i_q``, i.e. ``K_e = k_t / (1.5 n_p)`` for the
    datasheet torque constant ``k_t``; the torque per ampere at the wheel is then
    ``n_g k_t = 0.936 N m / A`` (:attr:`torque_per_amp`).
    """

    R_s: float = param(0.471, unit="ohm", symbol="R_s", source=f"(7.2); {_DATASHEET_MOTOR}",
                       doc="phase resistance, half the 0.942 ohm terminal resistance (range: small PMSM drives, "
                           "10 mOhm to 20 ohm, with margin; plausible range chosen)", ge=1e-3, le=100.0)
    L_d: float = param(0.1815e-3, unit="H", symbol="L_d", source=f"(7.2); {_DATASHEET_MOTOR}",
                       doc="direct-axis inductance, half the 0.363 mH terminal inductance (range: small PMSM drives, "
                           "10 uH to 100 mH, with margin; plausible range chosen)", ge=1e-6, le=1.0)
    L_q: float = param(0.1815e-3, unit="H", symbol="L_q", source=f"(7.2); {_DATASHEET_MOTOR}",
                       doc="quadrature-axis inductance (= L_d: surface magnets; plausible range chosen as for L_d)",
                       ge=1e-6, le=1.0)
    n_p: int = param(8, unit="", symbol="n_p", source=f"(7.2); {_DATASHEET_MOTOR}",
                     doc="permanent-magnet pole pairs (plausible range chosen)", ge=1, le=50)
    K_e: float = param(0.036 / 12.0, unit="V s/rad", symbol="K_e", source=f"(7.2), (7.7); {_DATASHEET_MOTOR}",
                       doc="back-EMF constant (flux linkage) with motor torque 3/2 n_p K_e i_q: "
                           "k_t / (1.5 n_p) for k_t = 36.0 mNm/A (plausible range chosen)", gt=0.0, le=1.0)
    J_m: float = param(135e-7, unit="kg m^2", symbol="J_m", source=f"(7.2); {_DATASHEET_MOTOR}",
                       doc="rotor inertia, 135 g cm^2 (the gearhead's own inertia is neglected; plausible range "
                           "chosen, up to 100 000 g cm^2)", gt=0.0, le=0.01)
    n_g: float = param(26.0, unit="", symbol="n_g", source=f"(7.2); {_DATASHEET_GEAR}",
                       doc="gear ratio (motor turns per wheel turn; plausible range chosen, up to 5000:1)", gt=0.0,
                       le=5000.0)
    J_w: float = param(0.005, unit="kg m^2", symbol="J_w", source="(7.2); chosen",
                       doc="inertia of the steering wheel and its fork about the steering axis "
                           "(a 0.5 kg, 0.1 m radius caster wheel and its fork; plausible range chosen)", ge=0.0, le=1.0)
    V_max: float = param(24.0 / math.sqrt(3.0), unit="V", symbol="V_max", source="§7.2.1; chosen",
                         doc="amplitude limit of the dq voltage (nu_d, nu_q): the 24 V supply under "
                             "space-vector modulation, 24 / sqrt(3) (plausible range chosen)", gt=0.0, le=1000.0)
    current_bandwidth: float = param(1500.0, unit="Hz", symbol="f_c", source="§7.2.1; chosen",
                                     doc="closed-loop bandwidth of the d and q PI current loops "
                                         "(pole placement; see current_gains; plausible range chosen)", gt=0.0,
                                     le=20000.0)
    speed_bandwidth: float = param(12.0, unit="Hz", symbol="f_v", source="Fig. 7.3; chosen",
                                   doc="natural frequency of the PI speed loop (pole placement on J_eq; "
                                       "see speed_gains; plausible range chosen)", gt=0.0, le=1000.0)
    speed_damping: float = param(1.0, unit="", symbol="zeta_v", source="Fig. 7.3; chosen",
                                 doc="damping ratio of the PI speed loop (plausible range chosen)", gt=0.0, le=10.0)
    current_limit: float = param(TORQUE_MODE_CURRENT_LIMIT, unit="A", symbol="i_max", source="§7.6.2",
                                 doc="the drive's torque-mode limit of |i_q,d| ('a safe saturation of 2A'); "
                                     "a controller may set a lower one (plausible range chosen)", gt=0.0, le=100.0)
    velocity_current_limit: float = param(10.0, unit="A", symbol="i_max,v", source=f"§7.6.2; {_DATASHEET_MOTOR}",
                                          doc="velocity-mode limit of |i_q,d| (what the driver allows): "
                                              "about 4x the 2.52 A nominal current, within the 15 A peak "
                                              "of a maxon ESCON 50/5 servo controller (plausible range chosen)", gt=0.0,
                                          le=100.0)
    coulomb_friction: float = param(0.2, unit="N m", symbol="T_c", source="chosen",
                                    doc="Coulomb steering torque between each wheel and the floor (plausible range "
                                        "chosen)", ge=0.0, le=50.0)
    viscous_friction: float = param(0.1, unit="N m s/rad", symbol="b", source="chosen",
                                    doc="viscous steering friction of each wheel (plausible range chosen)", ge=0.0,
                                    le=50.0)
    friction_velocity: float = param(0.02, unit="rad/s", symbol="v_s", source="chosen",
                                     doc="smoothing velocity of the Coulomb friction, T_c tanh(v_w / v_s) (plausible "
                                         "range chosen)", gt=0.0, le=10.0)
    substeps: int = param(28, unit="", symbol="", source="chosen",
                          doc="drive samples per control period (28 at dt = 7 ms: 250 us; see the module "
                              "docstring, Numerics); at most 1000 (7 us at 7 ms, finer than any real drive, and the "
                              "run time grows with it: range chosen)", ge=1, le=1000)

    def __post_init__(self) -> None:
        validate(self)
        for name in ("n_p", "substeps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ParameterError(name, f"expected an integer, got {value!r}")

    @property
    def equivalent_inertia(self) -> float:
        """``J_eq = J_w + n_g^2 J_m`` [kg m^2] of one motor-wheel system (7.2)."""
        return self.J_w + self.n_g**2 * self.J_m

    @property
    def torque_per_amp(self) -> float:
        """``3/2 n_g n_p K_e`` [N m / A]: wheel torque per ampere of ``i_q`` (7.7)."""
        return 1.5 * self.n_g * self.n_p * self.K_e

    def speed_gains(self) -> tuple[float, float]:
        """``(K_p,v, K_i,v)`` [A s/rad, A/rad] of the speed loop, wheel rate error to
        ``i_q,d``: pole placement on ``J_eq dv/dt = n_g k_t i_q``, ``K_p = 2 zeta omega_n J_eq /
        (n_g k_t)`` and ``K_i = omega_n^2 J_eq / (n_g k_t)`` with ``omega_n = 2 pi f_v``."""
        w_n = 2.0 * math.pi * self.speed_bandwidth
        scale = self.equivalent_inertia / self.torque_per_amp
        return 2.0 * self.speed_damping * w_n * scale, w_n * w_n * scale

    def current_gains(self, h: float) -> tuple[float, float, float, float]:
        """Discrete PI gains ``(kp_d, ki_d, kp_q, ki_q)`` of the current loops at sample ``h`` [s].

        ``v'_k = kp e_k + z_k`` and ``z_{k+1} = z_k + ki e_k`` (``ki`` is the increment per
        sample, in V/A). With the exact ZOH plant ``i_{k+1} = a i_k + (1 - a) / R_s v'_k``,
        ``a = exp(-R_s h / L)``: ``ki = kp (1 - a)`` cancels the pole ``a``, and ``kp = (1 -
        exp(-omega_c h)) R_s / (1 - a)`` places the closed-loop pole at ``exp(-omega_c h)``.
        As ``h -> 0``, ``kp -> L omega_c`` and ``ki / h -> R_s omega_c``.
        """
        wc = 2.0 * math.pi * self.current_bandwidth
        one_minus_pole = -math.expm1(-wc * h)  # 1 - exp(-omega_c h), accurate for small h
        out = []
        for L in (self.L_d, self.L_q):
            one_minus_a = -math.expm1(-self.R_s * h / L)
            kp = one_minus_pole * self.R_s / one_minus_a
            out += [kp, kp * one_minus_a]
        return out[0], out[1], out[2], out[3]


def wheel_torque(params: MotorParams, i_q: ArrayLike, i_d: ArrayLike = 0.0) -> FloatArray:
    """Torque [N m] of a motor on its wheel: (7.7) plus the reluctance term of (7.2).

    ``tau_w = 3/2 n_g n_p (K_e i_q + (L_d - L_q) i_d i_q)``; with ``i_d = 0`` or ``L_d = L_q``
    this is (7.7), ``3/2 n_g n_p K_e i_q``.
    """
    i_q = np.asarray(i_q, dtype=float)
    i_d = np.asarray(i_d, dtype=float)
    p = params
    return 1.5 * p.n_g * p.n_p * (p.K_e * i_q + (p.L_d - p.L_q) * i_d * i_q)


def ackermann_gains(phi: ArrayLike, front_distance: float, front_track: float) -> FloatArray:
    """``r_i = d phi_i / d phi`` of (2.6) for the wheels ``[right, left]``, shape ``(..., 2)``.

    The regular form of :func:`~sharewalk.models.kinematics.ackermann_rates` (its gains at
    ``phi_dot = 1``), ``d^2 / (d^2 sin^2 phi + (d cos phi +- (w/2) sin phi)^2)`` with ``+`` for
    the right wheel, written for a stacked wheel axis because the step evaluates it at every
    drive sample.
    """
    d = front_distance
    return _ackermann_gains(np.asarray(phi, dtype=float)[..., None], d, d * d, (0.5 * front_track) * _SIDES)


def _ackermann_gains(phi: FloatArray, d: float, dd: float, sides: FloatArray) -> FloatArray:
    """:func:`ackermann_gains` of ``phi`` ``(..., 1)`` with ``dd = d * d`` and ``sides = (w/2) [1, -1]``."""
    sp = np.sin(phi)
    den = dd * sp * sp + (d * np.cos(phi) + sides * sp) ** 2
    return dd / den


class SteeringState(NamedTuple):
    """State of the steering system of ``B`` walkers; wheel arrays are ``(B, 2)`` = ``[right, left]``.

    ``phi`` [rad] and ``v_phi`` [rad/s]: virtual steering angle and rate. ``i_d``, ``i_q``
    [A]: measured dq currents. ``int_d``, ``int_q`` [V]: integral terms of the d and q
    current PI loops. ``speed_int`` [A]: integral term of the speed loops. ``i_qd`` [A]: the
    last commanded q current of each drive. ``torque`` [N m]: the motors' torque on the
    virtual axis, ``sum_i r_i tau_w,i``, at the end of the step.
    """

    phi: FloatArray
    v_phi: FloatArray
    i_d: FloatArray
    i_q: FloatArray
    int_d: FloatArray
    int_q: FloatArray
    speed_int: FloatArray
    i_qd: FloatArray
    torque: FloatArray

    @property
    def i_r(self) -> FloatArray:
        """Measured q current [A] of the right motor (``i_r`` of (7.23))."""
        return self.i_q[:, 0]

    @property
    def i_l(self) -> FloatArray:
        """Measured q current [A] of the left motor (``i_l`` of (7.23))."""
        return self.i_q[:, 1]


def _reference(x: FloatArray) -> FloatArray:
    """The guard on a reference: non-finite values are zero, all bounded by ``+-_REF_BOUND``."""
    return np.clip(np.where(np.isfinite(x), x, 0.0), -_REF_BOUND, _REF_BOUND)


def _split_torque(torque_ref: FloatArray, r: FloatArray, lim: Any, k_t: float) -> FloatArray:
    """Least-currents split of :meth:`SteeringMotors.torque_currents`, ``lim`` a float or ``(B, 1)``."""
    g = torque_ref / k_t
    i = r * (g / np.sum(r * r, axis=1))[:, None]
    ic = np.clip(i, -lim, lim)
    free = np.where(np.abs(i) < lim, r, 0.0)
    spare = np.sum(free * free, axis=1)
    rest = (g - np.sum(r * ic, axis=1)) / np.where(spare > 0.0, spare, 1.0)
    return np.clip(ic + free * rest[:, None], -lim, lim)


# ------------------------------------------------------------------ the step: numpy reference and kernel
# Both take the state arrays, the inputs (all (B,) float64: mode, rate_ref, torque_ref, tau_user and
# the controller's current limit, NaN where none is set) and the constants of one control period
# (SteeringMotors._constants: floats, in this order). They return the fields of the new SteeringState.
def steering_step_reference(phi: FloatArray, v_phi: FloatArray, i_d: FloatArray, i_q: FloatArray,
                            int_d: FloatArray, int_q: FloatArray, speed_int: FloatArray, mode: FloatArray,
                            rate_ref: FloatArray, torque_ref: FloatArray, tau_user: FloatArray,
                            current_limit: FloatArray, substeps: float, h: float, kp_d: float, ki_d: float,
                            kp_q: float, ki_q: float, a_d: float, a_q: float, m_d: float, m_q: float,
                            inv_R: float, G: float, L_d: float, L_q: float, K_e: float, k_t: float,
                            k_rel: float, k_w: float, dL: float, kpv: float, kiv_h: float, lim_v: float,
                            i_max: float, T_c: float, b_v: float, v_s: float, J_eq: float, V_max: float,
                            stop: float, d: float, w: float) -> tuple[FloatArray, ...]:
    """One control period of :meth:`SteeringMotors.step`, vectorized over the batch (numpy)."""
    with np.errstate(invalid="ignore"):
        velocity = (mode > 0.5)[:, None]  # a NaN mode is torque mode
        req = np.where(np.isfinite(current_limit) & (current_limit >= 0.0), current_limit, i_max)
    lim = np.minimum(req, i_max)[:, None]
    rate_ref = _reference(rate_ref)
    tau_user = _reference(tau_user)
    dd, sides = d * d, (0.5 * w) * _SIDES  # constants of the Ackermann gains (same numbers)

    v = v_phi
    z_d, z_q, s = int_d, int_q, speed_int
    r = _ackermann_gains(phi[:, None], d, dd, sides)
    J = J_eq * (r[:, 0] ** 2 + r[:, 1] ** 2)
    # references of the two drives for this control period
    i_t = _split_torque(_reference(torque_ref), r, lim, k_t)
    i_t_track = np.minimum(np.maximum(i_t, -lim_v), lim_v)
    i_qd = i_t
    for _ in range(int(substeps)):
        w_wheel = r * v[:, None]
        w_e = G * w_wheel
        # speed loops (Fig. 7.3), clamping anti-windup; software limit at the end stops
        at_stop = np.abs(phi) >= stop
        if at_stop.any():
            ref = np.where(at_stop & (phi * rate_ref > 0.0), 0.0, rate_ref)
            s = np.where(at_stop[:, None] & (s * phi[:, None] > 0.0), 0.0, s)
        else:
            ref = rate_ref
        e = r * (ref - v)[:, None]
        u = kpv * e + s
        i_v = np.minimum(np.maximum(u, -lim_v), lim_v)
        s_v = np.where((i_v != u) & (e * u > 0.0), s, s + kiv_h * e)
        s_v = np.minimum(np.maximum(s_v, -lim_v), lim_v)
        # velocity or torque tracking (Fig. 7.2); in torque mode the integrator tracks i_q,d
        i_qd = np.where(velocity, i_v, i_t)
        s = np.where(velocity, s_v, i_t_track)
        # current PI loops on (7.5) with the decoupling (7.3)-(7.4), saturated at V_max
        e_d = -i_d
        e_q = i_qd - i_q
        c_d = w_e * (L_q * i_q)  # cross-coupling and back-EMF terms of (7.2)
        c_q = w_e * (L_d * i_d + K_e)
        nu_d = kp_d * e_d + z_d - c_d
        nu_q = kp_q * e_q + z_q + c_q
        amp2 = nu_d * nu_d + nu_q * nu_q
        saturated = amp2 > V_max * V_max
        if saturated.any():
            scale = V_max / np.sqrt(np.maximum(amp2, V_max * V_max))  # exactly 1 where not saturated
            nu_d = nu_d * scale
            nu_q = nu_q * scale
            z_d = np.where(saturated, z_d, z_d + ki_d * e_d)
            z_q = np.where(saturated, z_q, z_q + ki_q * e_q)
        else:
            z_d = z_d + ki_d * e_d
            z_q = z_q + ki_q * e_q
        # exact R-L response of (7.2) over the sample, voltage and speed held: the current
        # relaxes towards i_inf; the torque uses its exact mean over the sample
        q_inf = (nu_q - c_q) * inv_R
        q_off = i_q - q_inf
        tau_w = k_t * (q_inf + m_q * q_off)  # (7.7)
        d_inf = (nu_d + c_d) * inv_R
        d_off = i_d - d_inf
        if k_rel != 0.0:
            tau_w = tau_w + k_rel * (d_inf + m_d * d_off) * (q_inf + m_q * q_off)
        i_d = d_inf + a_d * d_off
        i_q = q_inf + a_q * q_off
        # mechanics of the virtual axis by virtual work, friction linearised implicitly
        th = np.tanh(w_wheel / v_s)
        fric = T_c * th + b_v * w_wheel
        damp = (r * r) * ((T_c / v_s) * (1.0 - th * th) + b_v)
        q = r * (tau_w - fric)
        v = v + h * (q[:, 0] + q[:, 1] + tau_user) / (J + h * (damp[:, 0] + damp[:, 1]))
        phi_free = phi + h * v
        phi = np.minimum(np.maximum(phi_free, -stop), stop)
        hit = np.abs(phi_free) >= stop
        if hit.any():
            v = np.where(hit & (phi_free * v > 0.0), 0.0, v)
        # Ackermann gains at the new angle; 1/2 J_v v^2 of the free axis is kept
        r = _ackermann_gains(phi[:, None], d, dd, sides)
        J_new = J_eq * (r[:, 0] ** 2 + r[:, 1] ** 2)
        v = v * np.sqrt(J / J_new)
        J = J_new
    tau_end = k_w * (K_e * i_q + dL * i_d * i_q) * r  # wheel_torque(params, i_q, i_d) * r
    return phi, v, i_d, i_q, z_d, z_q, s, i_qd, tau_end[:, 0] + tau_end[:, 1]


def _step_example() -> tuple[Any, ...]:
    batch = 3
    sm = SteeringMotors()
    state = sm.init(batch, np.array([-0.4, 0.1, 1.0]))
    inputs = (np.array([1.0, 0.0, 1.0]), np.full(batch, 0.3), np.full(batch, 0.5), np.array([0.2, -0.1, 0.0]),
              np.full(batch, np.nan))
    return (*state[:7], *inputs, *sm._constants(0.007))


@kernel("motors.step", steering_step_reference, example=_step_example)
def steering_step(phi: FloatArray, v_phi: FloatArray, i_d: FloatArray, i_q: FloatArray, int_d: FloatArray,
                  int_q: FloatArray, speed_int: FloatArray, mode: FloatArray, rate_ref: FloatArray,
                  torque_ref: FloatArray, tau_user: FloatArray, current_limit: FloatArray, substeps: float,
                  h: float, kp_d: float, ki_d: float, kp_q: float, ki_q: float, a_d: float, a_q: float, m_d: float,
                  m_q: float, inv_R: float, G: float, L_d: float, L_q: float, K_e: float, k_t: float,
                  k_rel: float, k_w: float, dL: float, kpv: float, kiv_h: float, lim_v: float, i_max: float,
                  T_c: float, b_v: float, v_s: float, J_eq: float, V_max: float, stop: float, d: float,
                  w: float) -> tuple[FloatArray, ...]:
    """:func:`steering_step_reference` as loops over the walkers (wheel index 0 right, 1 left).

    The walkers go through the drive samples in blocks of :data:`_BLOCK`: sample by sample,
    each walker of the block in turn, its state kept in the output arrays between samples.
    A walker's arithmetic is that of a batch of one; the block only lets the processor
    overlap the (serially dependent) samples of several walkers, 20 % faster at B = 1,000.
    """
    batch = phi.shape[0]
    n = int(substeps)
    # the new state, also the state of the walkers between drive samples
    phi_o = np.empty(batch)
    v_o = np.empty(batch)
    id_o = np.empty((batch, 2))
    iq_o = np.empty((batch, 2))
    zd_o = np.empty((batch, 2))
    zq_o = np.empty((batch, 2))
    s_o = np.empty((batch, 2))
    iqd_o = np.empty((batch, 2))
    torque_o = np.empty(batch)
    # per walker of a block: Ackermann gains r_i, J_v, guarded references, torque-mode currents
    r_k = np.empty((_BLOCK, 2))
    J_k = np.empty(_BLOCK)
    rate_k = np.empty(_BLOCK)
    user_k = np.empty(_BLOCK)
    vel_k = np.empty(_BLOCK, dtype=np.bool_)
    it_k = np.empty((_BLOCK, 2))
    tt_k = np.empty((_BLOCK, 2))
    dd = d * d
    hw = 0.5 * w
    v2 = V_max * V_max
    tc_vs = T_c / v_s
    for lo in range(0, batch, _BLOCK):
        hi = min(lo + _BLOCK, batch)
        for b in range(lo, hi):
            k = b - lo
            # guards of the references and of the controller's current limit
            vel_k[k] = mode[b] > 0.5  # a NaN mode is torque mode
            lim = current_limit[b]
            if not (math.isfinite(lim) and lim >= 0.0):
                lim = i_max
            lim = min(lim, i_max)
            x = rate_ref[b]
            rate_k[k] = min(max(x, -_REF_BOUND), _REF_BOUND) if math.isfinite(x) else 0.0
            x = tau_user[b]
            user_k[k] = min(max(x, -_REF_BOUND), _REF_BOUND) if math.isfinite(x) else 0.0
            x = torque_ref[b]
            tq = min(max(x, -_REF_BOUND), _REF_BOUND) if math.isfinite(x) else 0.0
            # Ackermann gains (ackermann_gains) and J_v
            p = phi[b]
            sp = math.sin(p)
            dc = d * math.cos(p)
            base = dd * sp * sp
            t0 = dc + hw * sp
            t1 = dc + (-hw) * sp
            r0 = dd / (base + t0 * t0)
            r1 = dd / (base + t1 * t1)
            r_k[k, 0] = r0
            r_k[k, 1] = r1
            J_k[k] = J_eq * (r0 * r0 + r1 * r1)
            # torque mode: least-currents split, the rest to the wheel that does not saturate
            g = tq / k_t
            gs = g / (r0 * r0 + r1 * r1)
            i0 = r0 * gs
            i1 = r1 * gs
            c0 = min(max(i0, -lim), lim)
            c1 = min(max(i1, -lim), lim)
            f0 = r0 if abs(i0) < lim else 0.0
            f1 = r1 if abs(i1) < lim else 0.0
            spare = f0 * f0 + f1 * f1
            rest = (g - (r0 * c0 + r1 * c1)) / (spare if spare > 0.0 else 1.0)
            it0 = min(max(c0 + f0 * rest, -lim), lim)
            it1 = min(max(c1 + f1 * rest, -lim), lim)
            it_k[k, 0] = it0
            it_k[k, 1] = it1
            tt_k[k, 0] = min(max(it0, -lim_v), lim_v)
            tt_k[k, 1] = min(max(it1, -lim_v), lim_v)
            phi_o[b] = p
            v_o[b] = v_phi[b]
            for j in range(2):
                id_o[b, j] = i_d[b, j]
                iq_o[b, j] = i_q[b, j]
                zd_o[b, j] = int_d[b, j]
                zq_o[b, j] = int_q[b, j]
                s_o[b, j] = speed_int[b, j]
                iqd_o[b, j] = it_k[k, j]
        for _ in range(n):
            for b in range(lo, hi):
                k = b - lo
                p = phi_o[b]
                v = v_o[b]
                r0 = r_k[k, 0]
                r1 = r_k[k, 1]
                id0 = id_o[b, 0]
                id1 = id_o[b, 1]
                iq0 = iq_o[b, 0]
                iq1 = iq_o[b, 1]
                zd0 = zd_o[b, 0]
                zd1 = zd_o[b, 1]
                zq0 = zq_o[b, 0]
                zq1 = zq_o[b, 1]
                s0 = s_o[b, 0]
                s1 = s_o[b, 1]
                ww0 = r0 * v  # wheel rates
                ww1 = r1 * v
                we0 = G * ww0  # electrical rates
                we1 = G * ww1
                # speed loops, clamping anti-windup; software limit at the end stops
                ref = rate_k[k]
                if abs(p) >= stop:
                    if p * ref > 0.0:
                        ref = 0.0
                    if s0 * p > 0.0:
                        s0 = 0.0
                    if s1 * p > 0.0:
                        s1 = 0.0
                dv = ref - v
                e0 = r0 * dv
                e1 = r1 * dv
                u0 = kpv * e0 + s0
                u1 = kpv * e1 + s1
                iv0 = min(max(u0, -lim_v), lim_v)
                iv1 = min(max(u1, -lim_v), lim_v)
                if vel_k[k]:
                    sv0 = s0 if (iv0 != u0 and e0 * u0 > 0.0) else s0 + kiv_h * e0
                    sv1 = s1 if (iv1 != u1 and e1 * u1 > 0.0) else s1 + kiv_h * e1
                    s0 = min(max(sv0, -lim_v), lim_v)
                    s1 = min(max(sv1, -lim_v), lim_v)
                    iqd0 = iv0
                    iqd1 = iv1
                else:  # torque mode: the integrator tracks i_q,d
                    s0 = tt_k[k, 0]
                    s1 = tt_k[k, 1]
                    iqd0 = it_k[k, 0]
                    iqd1 = it_k[k, 1]
                # current PI loops with the decoupling, saturated at V_max
                ed0 = -id0
                ed1 = -id1
                eq0 = iqd0 - iq0
                eq1 = iqd1 - iq1
                cd0 = we0 * (L_q * iq0)
                cd1 = we1 * (L_q * iq1)
                cq0 = we0 * (L_d * id0 + K_e)
                cq1 = we1 * (L_d * id1 + K_e)
                nd0 = kp_d * ed0 + zd0 - cd0
                nd1 = kp_d * ed1 + zd1 - cd1
                nq0 = kp_q * eq0 + zq0 + cq0
                nq1 = kp_q * eq1 + zq1 + cq1
                amp2 = nd0 * nd0 + nq0 * nq0
                if amp2 > v2:
                    scale = V_max / math.sqrt(amp2)
                    nd0 = nd0 * scale
                    nq0 = nq0 * scale
                else:
                    zd0 = zd0 + ki_d * ed0
                    zq0 = zq0 + ki_q * eq0
                amp2 = nd1 * nd1 + nq1 * nq1
                if amp2 > v2:
                    scale = V_max / math.sqrt(amp2)
                    nd1 = nd1 * scale
                    nq1 = nq1 * scale
                else:
                    zd1 = zd1 + ki_d * ed1
                    zq1 = zq1 + ki_q * eq1
                # exact R-L response over the sample; the torque is its mean over the sample
                qi0 = (nq0 - cq0) * inv_R
                qi1 = (nq1 - cq1) * inv_R
                qo0 = iq0 - qi0
                qo1 = iq1 - qi1
                tw0 = k_t * (qi0 + m_q * qo0)
                tw1 = k_t * (qi1 + m_q * qo1)
                di0 = (nd0 + cd0) * inv_R
                di1 = (nd1 + cd1) * inv_R
                do0 = id0 - di0
                do1 = id1 - di1
                if k_rel != 0.0:
                    tw0 = tw0 + k_rel * (di0 + m_d * do0) * (qi0 + m_q * qo0)
                    tw1 = tw1 + k_rel * (di1 + m_d * do1) * (qi1 + m_q * qo1)
                # mechanics of the virtual axis, friction linearised implicitly
                th0 = math.tanh(ww0 / v_s)
                th1 = math.tanh(ww1 / v_s)
                fr0 = T_c * th0 + b_v * ww0
                fr1 = T_c * th1 + b_v * ww1
                dm0 = (r0 * r0) * (tc_vs * (1.0 - th0 * th0) + b_v)
                dm1 = (r1 * r1) * (tc_vs * (1.0 - th1 * th1) + b_v)
                q0 = r0 * (tw0 - fr0)
                q1 = r1 * (tw1 - fr1)
                J = J_k[k]
                v = v + h * (q0 + q1 + user_k[k]) / (J + h * (dm0 + dm1))
                p_free = p + h * v
                p = min(max(p_free, -stop), stop)
                if abs(p_free) >= stop and p_free * v > 0.0:
                    v = 0.0
                # Ackermann gains at the new angle; 1/2 J_v v^2 of the free axis is kept
                sp = math.sin(p)
                dc = d * math.cos(p)
                base = dd * sp * sp
                t0 = dc + hw * sp
                t1 = dc + (-hw) * sp
                r0 = dd / (base + t0 * t0)
                r1 = dd / (base + t1 * t1)
                J_new = J_eq * (r0 * r0 + r1 * r1)
                v = v * math.sqrt(J / J_new)
                # store the walker's state
                phi_o[b] = p
                v_o[b] = v
                r_k[k, 0] = r0
                r_k[k, 1] = r1
                J_k[k] = J_new
                id_o[b, 0] = di0 + a_d * do0
                id_o[b, 1] = di1 + a_d * do1
                iq_o[b, 0] = qi0 + a_q * qo0
                iq_o[b, 1] = qi1 + a_q * qo1
                zd_o[b, 0] = zd0
                zd_o[b, 1] = zd1
                zq_o[b, 0] = zq0
                zq_o[b, 1] = zq1
                s_o[b, 0] = s0
                s_o[b, 1] = s1
                iqd_o[b, 0] = iqd0
                iqd_o[b, 1] = iqd1
        for b in range(lo, hi):  # the motors' torque on the virtual axis, wheel_torque(params, i_q, i_d) r
            k = b - lo
            torque_o[b] = (k_w * (K_e * iq_o[b, 0] + dL * id_o[b, 0] * iq_o[b, 0]) * r_k[k, 0]
                           + k_w * (K_e * iq_o[b, 1] + dL * id_o[b, 1] * iq_o[b, 1]) * r_k[k, 1])
    return phi_o, v_o, id_o, iq_o, zd_o, zq_o, s_o, iqd_o, torque_o


def _batch_array(x: ArrayLike, shape: tuple[int, ...]) -> FloatArray:
    """``x`` broadcast to a writable C-contiguous float64 array of ``shape``: ``x`` itself when
    it is one already (the compiled kernel is specialised for that one array type)."""
    if type(x) is np.ndarray:
        if x.dtype == np.float64 and x.shape == shape:
            flags = x.flags
            if flags.c_contiguous and flags.writeable:
                return x
    elif isinstance(x, float | int):
        return np.full(shape, x, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return np.array(np.broadcast_to(np.asarray(x, dtype=np.float64), shape))


class SteeringMotors:
    """The two steering motors of a front-steering walker on one virtual axis (§7.2.1).

    ``front_distance`` ``d``, ``front_track`` ``w`` and ``max_steering`` default to those
    of :class:`~sharewalk.models.walkers.WalkerGeometry` and are validated by it.
    """

    def __init__(self, params: MotorParams | None = None, front_distance: float | None = None,
                 front_track: float | None = None, max_steering: float | None = None) -> None:
        given = {"front_distance": front_distance, "front_track": front_track, "max_steering": max_steering}
        geometry = WalkerGeometry(**{k: float(v) for k, v in given.items() if v is not None})
        self.params = params if params is not None else MotorParams()
        self.front_distance = geometry.front_distance
        self.front_track = geometry.front_track
        self.max_steering = geometry.max_steering
        self._cache: tuple[Any, ...] | None = None  # (params, (dt, geometry), constants)

    @classmethod
    def from_geometry(cls, geometry: WalkerGeometry, params: MotorParams | None = None) -> SteeringMotors:
        return cls(params, geometry.front_distance, geometry.front_track, geometry.max_steering)

    def gains(self, phi: ArrayLike) -> FloatArray:
        """Ackermann gains ``r_i(phi)``, ``(B, 2)`` = ``[right, left]``."""
        return ackermann_gains(phi, self.front_distance, self.front_track)

    def wheel_angles(self, state: SteeringState) -> FloatArray:
        """Wheel steering angles (2.4) [rad], ``(B, 2)`` = ``[right, left]``."""
        phi_l, phi_r = ackermann_angles(state.phi, self.front_distance, self.front_track)
        return np.stack((phi_r, phi_l), axis=-1)

    def wheel_rates(self, state: SteeringState) -> FloatArray:
        """Wheel steering rates ``r_i v_phi`` (2.6) [rad/s], ``(B, 2)`` = ``[right, left]``."""
        return self.gains(state.phi) * state.v_phi[:, None]

    def virtual_inertia(self, phi: ArrayLike) -> FloatArray:
        """``J_v(phi) = sum_i r_i^2 J_eq`` [kg m^2]: the inertia of the virtual axis."""
        return self.params.equivalent_inertia * np.sum(self.gains(phi) ** 2, axis=-1)

    def init(self, batch: int, phi0: ArrayLike = 0.0) -> SteeringState:
        """At rest at ``phi0`` [rad] (clipped to the end stops), all currents zero."""
        phi = np.broadcast_to(np.asarray(phi0, dtype=float), (batch,)).copy()
        if not np.all(np.isfinite(phi)):
            raise ValueError("phi0 must be finite")
        phi = np.clip(phi, -self.max_steering, self.max_steering)
        z = np.zeros((batch, 2))
        return SteeringState(phi, np.zeros(batch), z, z.copy(), z.copy(), z.copy(), z.copy(), z.copy(),
                             np.zeros(batch))

    def torque_currents(self, torque_ref: FloatArray, r: FloatArray,
                        current_limit: ArrayLike | None = None) -> FloatArray:
        """Torque-mode ``i_q,d`` ``(B, 2)`` for the virtual torque ``torque_ref`` ``(B,)``.

        Least-currents split ``i_i = r_i g / sum r_j^2`` with ``g = torque_ref / (3/2 n_g n_p
        K_e)``, clipped at ``current_limit``; the torque a saturated wheel cannot give is
        handed to the other one, also clipped. ``current_limit`` ``(B,)`` [A], when given,
        is the limit the controller sets (never above :attr:`MotorParams.current_limit`).
        """
        p = self.params
        lim: Any = p.current_limit
        if current_limit is not None:
            with np.errstate(invalid="ignore"):
                req = np.broadcast_to(np.asarray(current_limit, dtype=float), (len(torque_ref),))
            req = np.where(np.isfinite(req) & (req >= 0.0), req, p.current_limit)
            lim = np.minimum(req, p.current_limit)[:, None]
        return _split_torque(torque_ref, r, lim, p.torque_per_amp)

    def step(self, state: SteeringState, mode: ArrayLike, rate_ref: ArrayLike, torque_ref: ArrayLike,
             tau_user: ArrayLike, dt: float, current_limit: ArrayLike | None = None) -> SteeringState:
        """Advance one control period ``dt`` [s] with ``substeps`` drive samples.

        ``mode`` ``(B,)``: 1 velocity tracking, 0 torque tracking (thesis ``q``).
        ``rate_ref`` [rad/s]: virtual steering rate reference (velocity mode).
        ``torque_ref`` [N m]: torque reference on the virtual wheel (torque mode).
        ``tau_user`` [N m]: the user's torque on the virtual steering axis.
        ``current_limit`` [A]: torque-mode current limit set by the controller (optional;
        capped at :attr:`MotorParams.current_limit`).

        In torque mode the wheel currents are set once per control period from the measured
        ``phi`` (:meth:`torque_currents`), as the 7 ms controller commands the drives; in
        velocity mode each drive tracks ``r_i(phi) rate_ref`` (2.6) at every sample. The
        returned state is new; ``state`` is not modified.
        """
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be a positive finite number, got {dt!r}")
        batch = len(state.phi)
        one, two = (batch,), (batch, 2)
        arrays = [_batch_array(x, one) for x in state[:2]] + [_batch_array(x, two) for x in state[2:7]]
        arrays += [_batch_array(x, one) for x in (mode, rate_ref, torque_ref, tau_user,
                                                   np.nan if current_limit is None else current_limit)]  # NaN: none
        return SteeringState(*steering_step(*arrays, *self._constants(dt)))

    def _constants(self, dt: float) -> tuple[float, ...]:
        """The constants of one control period ``dt`` (the kernel's float arguments, from
        ``substeps`` to ``w``), computed once per ``dt``, parameters and geometry."""
        p = self.params
        key = (dt, self.front_distance, self.front_track, self.max_steering)
        cached = self._cache
        if cached is not None and cached[0] is p and cached[1] == key:
            return cached[2]
        n = p.substeps
        h = dt / n
        kp_d, ki_d, kp_q, ki_q = p.current_gains(h)
        R_s, L_d, L_q = p.R_s, p.L_d, p.L_q
        a_d, a_q = math.exp(-R_s * h / L_d), math.exp(-R_s * h / L_q)
        m_d, m_q = (1.0 - a_d) * L_d / (R_s * h), (1.0 - a_q) * L_q / (R_s * h)  # mean of exp over h
        G = p.n_g * p.n_p  # electrical rad/s per wheel rad/s
        k_rel = 1.5 * G * (L_d - L_q)
        k_w = 1.5 * p.n_g * p.n_p  # wheel_torque = k_w (K_e i_q + (L_d - L_q) i_d i_q)
        kpv, kiv = p.speed_gains()
        consts = (float(n), h, kp_d, ki_d, kp_q, ki_q, a_d, a_q, m_d, m_q, 1.0 / R_s, float(G), L_d, L_q, p.K_e,
                  p.torque_per_amp, k_rel, k_w, L_d - L_q, kpv, kiv * h, p.velocity_current_limit,
                  p.current_limit, p.coulomb_friction, p.viscous_friction, p.friction_velocity,
                  p.equivalent_inertia, p.V_max, self.max_steering, self.front_distance, self.front_track)
        self._cache = (p, key, tuple(float(c) for c in consts))
        return self._cache[2]
