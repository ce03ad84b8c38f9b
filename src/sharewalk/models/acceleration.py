"""The walker of thesis chapter 9: a unicycle with acceleration input (9.1) and the
working modes of §9.2.1.

``x' = v cos(theta)``, ``y' = v sin(theta)``, ``theta' = omega``, ``v' = a`` with

* ``a = a_robot <= 0`` while the brakes are engaged (``0`` once ``v <= 0``: the brakes
  stop the walker, never push it backwards), whatever the user does; otherwise
  ``a = a_user >= 0``: the user pushes, the walker never pulls (9.2);
* ``omega = omega_robot`` while the steering actuators are engaged, ``omega_user``
  otherwise (9.3).

The speed never goes negative. The batch axis holds the walkers of a group, and groups
stacked for Monte Carlo; the plant treats each walker alone.

A command that is not finite (a broken controller) releases that walker: brakes and
steering disengaged, the user in control, as a fault must.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..contract import Command, Observation
from ..kernels import kernel, prange
from .geometry import WalkerGeometry
from .kinematics import unicycle_step

FloatArray = NDArray[np.float64]


class AccelState(NamedTuple):
    """Rear-axle midpoint ``(x, y)`` [m], yaw ``theta`` [rad] (unwrapped), forward speed
    ``v`` [m/s] (>= 0)."""

    x: FloatArray
    y: FloatArray
    theta: FloatArray
    v: FloatArray


class AccelIntent(NamedTuple):
    """What the person does: the acceleration ``a`` [m/s^2] they push with (negative
    values are taken as 0: a person behind a rollator pushes it, §9.2.1) and the turning
    rate ``omega`` [rad/s] they steer with."""

    a: FloatArray
    omega: FloatArray


class AccelMotion(NamedTuple):
    """What the walker did during a step: the applied acceleration ``a`` [m/s^2], the
    applied ``omega`` [rad/s], the speed ``v`` at the end of the step [m/s], and whether
    the brakes and the steering were engaged (1.0) or not (0.0)."""

    a: FloatArray
    omega: FloatArray
    v: FloatArray
    braking: FloatArray
    steering: FloatArray


def acceleration_step_reference(x: FloatArray, y: FloatArray, theta: FloatArray, v: FloatArray, a_user: FloatArray,
                                omega_user: FloatArray, brake: FloatArray, a_robot: FloatArray, steer: FloatArray,
                                omega_robot: FloatArray, dt: float) -> FloatArray:
    """Rows ``x, y, theta, v, a, omega, braking, steering`` after one step (module
    docstring): the modes of (9.2)-(9.3), the speed integrated by Euler and clipped at
    0, the pose by the RK2 scheme of §3.2 with the step's mean speed."""
    valid = np.isfinite(brake) & np.isfinite(a_robot) & np.isfinite(steer) & np.isfinite(omega_robot)
    braking = valid & (brake > 0.5)
    steering = valid & (steer > 0.5)
    a_user = np.where(np.isfinite(a_user) & (a_user > 0.0), a_user, 0.0)
    omega_user = np.where(np.isfinite(omega_user), omega_user, 0.0)
    # braking: never below zero speed, never backwards (a_robot = 0 once v <= 0)
    a_brake = np.where(v > 0.0, np.maximum(np.minimum(a_robot, 0.0), -v / dt), 0.0)
    a = np.where(braking, a_brake, a_user)
    omega = np.where(steering, omega_robot, omega_user)
    v_next = np.maximum(v + a * dt, 0.0)
    xn, yn, thn = unicycle_step(x, y, theta, 0.5 * (v + v_next), omega, dt)
    return np.stack([xn, yn, thn, v_next, a, omega, braking.astype(float), steering.astype(float)])


def _step_example() -> tuple[object, ...]:
    n = 8
    z = np.zeros(n)
    nan = float("nan")
    return (z.copy(), z.copy(), np.linspace(-3, 3, n), np.array([0.0, 0.5, 1.0, 0.01, 2.0, 0.3, 0.0, 1.2]),
            np.array([0.4, -1.0, nan, 2.0, 0.1, np.inf, 0.2, 0.0]), np.array([0.1, nan, 0.3, -0.2, 0.0, 1.0, 2.0, 0.5]),
            np.array([0.0, 1.0, 1.0, 1.0, nan, 0.0, 1.0, 0.0]), np.array([-1.0, -2.0, 0.5, -9.0, -1.0, 0.0, -1.0, nan]),
            np.array([0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0]), np.array([0.5, -0.3, 0.2, nan, 0.1, 0.0, 0.7, 0.2]), 0.01)


@kernel("models.acceleration_step", acceleration_step_reference, example=_step_example, parallel=True, batch_arg=0)
def acceleration_step(x: FloatArray, y: FloatArray, theta: FloatArray, v: FloatArray, a_user: FloatArray,
                      omega_user: FloatArray, brake: FloatArray, a_robot: FloatArray, steer: FloatArray,
                      omega_robot: FloatArray, dt: float) -> FloatArray:
    n = len(x)
    out = np.empty((8, n))
    for j in prange(n):
        valid = (math.isfinite(brake[j]) and math.isfinite(a_robot[j]) and math.isfinite(steer[j])
                 and math.isfinite(omega_robot[j]))
        braking = valid and brake[j] > 0.5
        steering = valid and steer[j] > 0.5
        au = a_user[j] if (math.isfinite(a_user[j]) and a_user[j] > 0.0) else 0.0
        wu = omega_user[j] if math.isfinite(omega_user[j]) else 0.0
        vj = v[j]
        if braking:
            a = max(min(a_robot[j], 0.0), -vj / dt) if vj > 0.0 else 0.0
        else:
            a = au
        w = omega_robot[j] if steering else wu
        vn = max(vj + a * dt, 0.0)
        mid = theta[j] + 0.5 * w * dt
        ds = 0.5 * (vj + vn) * dt
        out[0, j] = x[j] + ds * math.cos(mid)
        out[1, j] = y[j] + ds * math.sin(mid)
        out[2, j] = theta[j] + w * dt
        out[3, j] = vn
        out[4, j] = a
        out[5, j] = w
        out[6, j] = 1.0 if braking else 0.0
        out[7, j] = 1.0 if steering else 0.0
    return out


#: Read-only zero commands by batch size (a device a command leaves out is released).
_ZEROS: dict[int, FloatArray] = {}


def _batch(a: object, b: int) -> FloatArray:
    if type(a) is np.ndarray and a.dtype == np.float64 and a.shape == (b,) and a.flags.c_contiguous:
        return a
    arr = np.ascontiguousarray(a, dtype=float)
    return arr if arr.shape == (b,) else np.broadcast_to(arr, (b,)).copy()


class AccelerationWalker:
    """The chapter-9 walker: braked rear wheels and motorized steering (§9.2.1).

    Commands: ``actuators["brake"]`` (> 0.5: engaged), ``actuators["brake_accel"]``
    (``a_robot`` [m/s^2], clipped to ``<= 0``), ``actuators["steer"]`` (> 0.5: the robot
    imposes ``command.omega``)."""

    name = "acceleration"
    actuators: tuple[str, ...] = ("brake", "brake_accel", "steer")
    imposes_omega = True

    def __init__(self, geometry: WalkerGeometry | None = None) -> None:
        self.geometry = geometry or WalkerGeometry()

    def init(self, pose: ArrayLike, speed: ArrayLike = 0.0) -> AccelState:
        """State at the poses ``(B, 3)`` = ``[x, y, theta]`` and speeds ``(B,)`` or scalar."""
        p = np.asarray(pose, dtype=float).reshape(-1, 3)
        v = np.broadcast_to(np.asarray(speed, dtype=float), (len(p),)).copy()
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(v)) and np.all(v >= 0.0)):
            raise ValueError("expected finite poses and speeds >= 0")
        return AccelState(p[:, 0].copy(), p[:, 1].copy(), p[:, 2].copy(), v)

    def step(self, state: AccelState, intent: AccelIntent, command: Command, dt: float
             ) -> tuple[AccelState, AccelMotion]:
        b = len(state.x)
        act = command.actuators
        z = _ZEROS.get(b)
        if z is None:
            z = _ZEROS.setdefault(b, np.zeros(b))
        out = acceleration_step(state.x, state.y, state.theta, state.v, _batch(intent.a, b), _batch(intent.omega, b),
                                _batch(act.get("brake", z), b), _batch(act.get("brake_accel", z), b),
                                _batch(act.get("steer", z), b), _batch(command.omega, b), float(dt))
        return AccelState(out[0], out[1], out[2], out[3]), AccelMotion(out[4], out[5], out[3], out[6], out[7])

    def observe(self, state: AccelState, t: float, omega: FloatArray | None = None) -> Observation:
        """The controller's view: the true pose and speed (and the last ``omega``)."""
        w = np.zeros_like(state.v) if omega is None else omega
        return Observation(t=t, x=state.x, y=state.y, theta=state.theta, v=state.v, omega=w)
