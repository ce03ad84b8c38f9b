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

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..contract import Command, Observation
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
    the brakes and the steering were engaged."""

    a: FloatArray
    omega: FloatArray
    v: FloatArray
    braking: NDArray[np.bool_]
    steering: NDArray[np.bool_]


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
        brake = np.asarray(act.get("brake", np.zeros(b)), dtype=float)
        a_robot = np.asarray(act.get("brake_accel", np.zeros(b)), dtype=float)
        steer = np.asarray(act.get("steer", np.zeros(b)), dtype=float)
        omega_robot = np.asarray(command.omega, dtype=float)
        valid = np.isfinite(brake) & np.isfinite(a_robot) & np.isfinite(steer) & np.isfinite(omega_robot)
        braking = valid & (brake > 0.5)
        steering = valid & (steer > 0.5)
        a_user = np.maximum(np.nan_to_num(np.asarray(intent.a, dtype=float), nan=0.0, posinf=0.0, neginf=0.0), 0.0)
        omega_user = np.nan_to_num(np.asarray(intent.omega, dtype=float), nan=0.0, posinf=0.0, neginf=0.0)
        v = state.v
        # braking: never below zero speed, never backwards (a_robot = 0 once v <= 0)
        a_brake = np.where(v > 0.0, np.maximum(np.minimum(a_robot, 0.0), -v / dt), 0.0)
        a = np.where(braking, a_brake, a_user)
        omega = np.where(steering, np.where(valid, omega_robot, 0.0), omega_user)
        v_next = np.maximum(v + a * dt, 0.0)
        x, y, theta = unicycle_step(state.x, state.y, state.theta, 0.5 * (v + v_next), omega, dt)
        return AccelState(x, y, theta, v_next), AccelMotion(a, omega, v_next, braking, steering)

    def observe(self, state: AccelState, t: float, omega: FloatArray | None = None) -> Observation:
        """The controller's view: the true pose and speed (and the last ``omega``)."""
        w = np.zeros_like(state.v) if omega is None else omega
        return Observation(t=t, x=state.x, y=state.y, theta=state.theta, v=state.v, omega=w)
