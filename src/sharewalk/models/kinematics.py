"""Walker kinematics of thesis §2.1 as pure, vectorized functions.

Conventions: the reference point is the midpoint of the rear axle, ``theta`` is the yaw
[rad], ``v`` the forward velocity [m/s] and ``omega`` the angular velocity [rad/s],
positive counter-clockwise.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def unicycle_rates(theta: ArrayLike, v: ArrayLike, omega: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Right-hand side of the unicycle (2.1): ``(x_dot, y_dot, theta_dot)``."""
    theta = np.asarray(theta, dtype=float)
    v = np.asarray(v, dtype=float)
    return v * np.cos(theta), v * np.sin(theta), np.asarray(omega, dtype=float) + 0.0 * v


def unicycle_step(x: FloatArray, y: FloatArray, theta: FloatArray, v: FloatArray,
                  omega: FloatArray, dt: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One step of (2.1) with the second-order Runge-Kutta scheme of §3.2:

    ``x+ = x + v T cos(theta + omega T / 2)``, ``y+ = y + v T sin(theta + omega T / 2)``,
    ``theta+ = theta + omega T``. The heading is left unwrapped (continuous).
    """
    mid = theta + 0.5 * omega * dt
    ds = v * dt
    return x + ds * np.cos(mid), y + ds * np.sin(mid), theta + omega * dt


def wheels_to_unicycle(omega_right: ArrayLike, omega_left: ArrayLike, wheel_radius: float,
                       axle_length: float) -> tuple[FloatArray, FloatArray]:
    """(2.2): rear wheel angular velocities [rad/s] to ``(v, omega)``."""
    wr = np.asarray(omega_right, dtype=float)
    wl = np.asarray(omega_left, dtype=float)
    return wheel_radius * (wr + wl) / 2.0, wheel_radius * (wr - wl) / axle_length


def unicycle_to_wheels(v: ArrayLike, omega: ArrayLike, wheel_radius: float,
                       axle_length: float) -> tuple[FloatArray, FloatArray]:
    """Inverse of (2.2): ``(omega_right, omega_left)`` [rad/s] realising ``(v, omega)``."""
    v = np.asarray(v, dtype=float)
    half = 0.5 * axle_length * np.asarray(omega, dtype=float)
    return (v + half) / wheel_radius, (v - half) / wheel_radius


def braked_angular_velocity(sigma: ArrayLike, v: ArrayLike, semi_axle: float) -> FloatArray:
    """(5.1): ``omega = sigma v / R`` with ``sigma`` in {-1, 0, +1} and ``R = b/2``.

    ``sigma = +1`` blocks the left wheel and turns left (counter-clockwise), ``-1`` blocks
    the right wheel and turns right (slip 3 of the spec index: follow (5.1)).
    """
    return np.asarray(sigma, dtype=float) * np.asarray(v, dtype=float) / semi_axle


def front_steering_yaw_rate(v: ArrayLike, phi: ArrayLike, front_distance: float) -> FloatArray:
    """(2.3): ``theta_dot = v tan(phi) / d`` for the virtual front wheel angle ``phi``."""
    return np.asarray(v, dtype=float) * np.tan(np.asarray(phi, dtype=float)) / front_distance


def ackermann_angles(phi: ArrayLike, front_distance: float,
                     front_track: float) -> tuple[FloatArray, FloatArray]:
    """(2.4): left and right wheel angles ``(phi_l, phi_r)`` [rad] for the virtual ``phi``.

    With ``y_icr = d / tan(phi)``: ``phi_l = atan(d / (y_icr - w/2))`` and
    ``phi_r = atan(d / (y_icr + w/2))``, written here in the equivalent form
    ``atan2(d sin phi, d cos phi -+ (w/2) sin phi)``, which is regular at ``phi = 0``
    (straight ahead, ICR at infinity) and valid for ``|phi| < pi/2``.
    """
    phi = np.asarray(phi, dtype=float)
    d, hw = front_distance, 0.5 * front_track
    sp, cp = np.sin(phi), np.cos(phi)
    return np.arctan2(d * sp, d * cp - hw * sp), np.arctan2(d * sp, d * cp + hw * sp)


def ackermann_rates(phi: ArrayLike, phi_dot: ArrayLike, front_distance: float,
                    front_track: float) -> tuple[FloatArray, FloatArray]:
    """(2.6): wheel steering rates ``(phi_l_dot, phi_r_dot)`` [rad/s].

    The printed (2.6) is undefined at ``phi = 0``; differentiating the regular form of
    (2.4) gives ``d phi_{l,r} / d phi = d^2 / (d^2 sin^2 phi + (d cos phi -+ (w/2) sin
    phi)^2)``, which equals (2.6) for ``phi != 0`` and tends to 1 (so the rates tend to
    ``phi_dot``) as ``phi -> 0``, without a conditional.
    """
    phi = np.asarray(phi, dtype=float)
    phi_dot = np.asarray(phi_dot, dtype=float)
    d, hw = front_distance, 0.5 * front_track
    sp, cp = np.sin(phi), np.cos(phi)
    d2 = d * d
    gain_l = d2 / (d2 * sp * sp + (d * cp - hw * sp) ** 2)
    gain_r = d2 / (d2 * sp * sp + (d * cp + hw * sp) ** 2)
    return gain_l * phi_dot, gain_r * phi_dot


def ackermann_rates_printed(phi: ArrayLike, phi_dot: ArrayLike, front_distance: float,
                            front_track: float) -> tuple[FloatArray, FloatArray]:
    """(2.6) exactly as printed (undefined at ``phi = 0``); kept as a test oracle."""
    phi = np.asarray(phi, dtype=float)
    d, hw = front_distance, 0.5 * front_track
    csc2 = 1.0 / np.sin(phi) ** 2
    cot = 1.0 / np.tan(phi)
    out = []
    for sign in (-1.0, 1.0):
        den = d * cot + sign * hw
        out.append(d * d * csc2 * phi_dot / (den**2 * (d * d / den**2 + 1.0)))
    return out[0], out[1]
