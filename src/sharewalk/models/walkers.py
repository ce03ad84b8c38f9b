"""Walker plants: pure step functions of (state, user intent, robot command, dt).

Each plant combines what the user does (:class:`UserIntent`: the forward velocity they
push with and the turning they try) with what the robot commands
(:class:`~sharewalk.control.base.Command`) according to the walker's hardware:

* ``"unicycle"``: an ideal walker whose angular velocity the robot can impose (2.1);
* ``"diff_drive"``: rear wheels driven by velocity-controlled motors, (2.1)-(2.2);
* ``"braked"``: rear wheels with on/off brakes, ``omega in {-v/R, 0, v/R}`` (5.1);
* ``"front_steering"``: steered front wheels, (2.3)-(2.5), with Ackermann wheels (2.4).

The forward velocity is always the user's (the walker is passive in the sense of §4.1).
The plant owns the integration (RK2 of §3.2); nothing is mutated in place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._params import ParameterError, param, validate
from ..control.base import Command
from .kinematics import (
    ackermann_angles,
    braked_angular_velocity,
    unicycle_step,
    unicycle_to_wheels,
)

FloatArray = NDArray[np.float64]


class UserIntent(NamedTuple):
    """What a (simulated) person does at one step: forward velocity ``v`` [m/s] and the
    angular velocity ``omega`` [rad/s] they steer with while they hold the authority."""

    v: FloatArray
    omega: FloatArray


class WalkerState(NamedTuple):
    """Pose of the rear-axle midpoint ``(x, y)`` [m], yaw ``theta`` [rad] (unwrapped) and
    the virtual steering angle ``phi`` [rad] (zero for walkers without steering)."""

    x: FloatArray
    y: FloatArray
    theta: FloatArray
    phi: FloatArray


class Motion(NamedTuple):
    """What the walker actually did during a step: ``v`` [m/s], ``omega`` [rad/s], and
    hardware quantities (wheel speeds, steering angles) keyed by name for logging."""

    v: FloatArray
    omega: FloatArray
    extras: dict[str, FloatArray]


@dataclass(frozen=True, kw_only=True)
class WalkerGeometry:
    """Dimensions of the walker. The thesis gives no FriWalk dimensions; these are those
    of a typical rollator (slip 11 of the spec index: plausible, documented, one place)."""

    axle_length: float = param(0.56, unit="m", symbol="b", source="(2.2)",
                               doc="distance between the rear wheels", gt=0.0)
    wheel_radius: float = param(0.1, unit="m", symbol="r", source="(2.2)",
                                doc="rear wheel radius", gt=0.0)
    front_distance: float = param(0.6, unit="m", symbol="d", source="(2.3)",
                                  doc="rear axle to virtual front wheel", gt=0.0)
    front_track: float = param(0.5, unit="m", symbol="w", source="(2.4)",
                               doc="distance between the front wheels", gt=0.0)
    max_steering: float = param(math.radians(60.0), unit="rad", symbol="phi_max", source="chosen",
                                doc="steering angle limit of the virtual front wheel", gt=0.0,
                                lt=math.pi / 2)
    footprint_radius: float = param(0.4, unit="m", symbol="", source="chosen",
                                    doc="radius of the disc that covers walker and user", gt=0.0)
    footprint_offset: float = param(0.2, unit="m", symbol="", source="chosen",
                                    doc="footprint centre ahead of the rear axle", ge=0.0)

    def __post_init__(self) -> None:
        validate(self)
        if self.front_track / 2 >= self.front_distance / math.tan(self.max_steering):
            raise ParameterError("max_steering", "the inner front wheel would pass 90 degrees: "
                                 "reduce max_steering or front_track")

    @property
    def semi_axle(self) -> float:
        """``R = b / 2`` [m] (§5.2)."""
        return 0.5 * self.axle_length

    def footprint_centre(self, state: WalkerState) -> tuple[FloatArray, FloatArray]:
        """Centre [m] of the footprint disc used for clearance and collisions."""
        return (state.x + self.footprint_offset * np.cos(state.theta),
                state.y + self.footprint_offset * np.sin(state.theta))


def initial_state(pose: NDArray[np.float64]) -> WalkerState:
    """Walker state at the poses ``(B, 3)`` = ``[x, y, theta]``, steering straight."""
    pose = np.asarray(pose, dtype=float).reshape(-1, 3)
    return WalkerState(pose[:, 0].copy(), pose[:, 1].copy(), pose[:, 2].copy(),
                       np.zeros(len(pose)))


def _blend(authority: FloatArray, robot: FloatArray, user: FloatArray) -> FloatArray:
    return user + authority * (robot - user)


class Walker:
    """Base walker: a unicycle whose ``omega`` the robot imposes with its authority.

    ``omega = a omega_robot + (1 - a) omega_user`` with ``a`` the command's authority (0
    or 1 for sharp allocation) and ``v`` the user's. When the command carries a curvature
    (laws linear in ``v``, such as (6.2)), ``omega_robot = curvature * v`` with the ``v``
    of this very step, so a still walker never turns even if the controller measured a
    non-zero speed one step earlier.
    """

    name = "unicycle"
    #: Device commands this walker consumes.
    actuators: tuple[str, ...] = ()
    #: Whether the robot can impose an angular velocity.
    imposes_omega = True

    def __init__(self, geometry: WalkerGeometry | None = None) -> None:
        self.geometry = geometry or WalkerGeometry()

    def init(self, pose: NDArray[np.float64]) -> WalkerState:
        return initial_state(pose)

    def step(self, state: WalkerState, intent: UserIntent, command: Command,
             dt: float) -> tuple[WalkerState, Motion]:
        v = intent.v
        robot = command.omega if command.curvature is None else command.curvature * v
        omega = _blend(command.authority, robot, intent.omega)
        x, y, th = unicycle_step(state.x, state.y, state.theta, v, omega, dt)
        return WalkerState(x, y, th, state.phi), Motion(v, omega, self._extras(v, omega))

    def _extras(self, v: FloatArray, omega: FloatArray) -> dict[str, FloatArray]:
        return {}


class UnicycleWalker(Walker):
    """Model ``"unicycle"``: (2.1) with an ideal angular-velocity actuator."""


class DiffDriveWalker(Walker):
    """Model ``"diff_drive"``: rear wheels with velocity-controlled motors, (2.1)-(2.2).

    In robot control the wheels realise ``(v_user, omega*)`` exactly (ideal motors); in
    user control they roll freely. Wheel speeds ``wheel_right``/``wheel_left`` [rad/s]
    are reported for logging.
    """

    name = "diff_drive"

    def _extras(self, v: FloatArray, omega: FloatArray) -> dict[str, FloatArray]:
        g = self.geometry
        wr, wl = unicycle_to_wheels(v, omega, g.wheel_radius, g.axle_length)
        return {"wheel_right": wr, "wheel_left": wl}


class BrakedWalker(Walker):
    """Model ``"braked"``: passive walker with on/off rear brakes (5.1).

    The ``"brake"`` actuator command ``sigma`` in {-1, 0, +1} blocks the right wheel,
    nothing, or the left wheel; a blocked wheel makes the walker turn about it with
    ``omega = sigma v / R``. With no brake applied the user steers freely, so the angular
    velocity only ever takes the values {-v/R, omega_user, +v/R}.
    """

    name = "braked"
    actuators = ("brake",)
    imposes_omega = False

    def step(self, state: WalkerState, intent: UserIntent, command: Command,
             dt: float) -> tuple[WalkerState, Motion]:
        v = intent.v
        sigma = command.actuators.get("brake")
        if sigma is None:
            omega = intent.omega
            sigma = np.zeros_like(v)
        else:
            sigma = np.sign(sigma)
            omega = np.where(sigma != 0.0, braked_angular_velocity(sigma, v, self.geometry.semi_axle),
                             intent.omega)
        x, y, th = unicycle_step(state.x, state.y, state.theta, v, omega, dt)
        return WalkerState(x, y, th, state.phi), Motion(v, omega, {"brake": sigma})


class FrontSteeringWalker(Walker):
    """Model ``"front_steering"``: car-like walker steered by its front wheels, (2.3).

    In robot control the virtual wheel is set to ``phi = atan(d * curvature)`` (the
    command's curvature, or ``omega / v`` for laws not linear in ``v``), saturated at
    ``max_steering``: an ideal position-controlled steering (motor dynamics come with
    the variable-stiffness strategy). In user control the front wheels act as casters
    and align with the user's motion, ``phi = atan(d omega_user / v)``; when the walker
    stands still the wheels keep their angle. The Ackermann wheel angles (2.4) are
    logged as ``phi_left``/``phi_right``.
    """

    name = "front_steering"

    def step(self, state: WalkerState, intent: UserIntent, command: Command,
             dt: float) -> tuple[WalkerState, Motion]:
        g = self.geometry
        v = intent.v
        moving = np.abs(v) > 1e-9
        safe_v = np.where(moving, v, 1.0)
        if command.curvature is not None:
            robot_curv = command.curvature
        else:
            robot_curv = np.where(moving, command.omega / safe_v, np.sign(command.omega) * 1e9)
        phi_robot = np.arctan(g.front_distance * robot_curv)
        phi_user = np.where(moving, np.arctan(g.front_distance * intent.omega / safe_v), state.phi)
        phi = np.clip(np.where(command.authority > 0.5, phi_robot, phi_user),
                      -g.max_steering, g.max_steering)
        omega = v * np.tan(phi) / g.front_distance
        x, y, th = unicycle_step(state.x, state.y, state.theta, v, omega, dt)
        phi_l, phi_r = ackermann_angles(phi, g.front_distance, g.front_track)
        return WalkerState(x, y, th, phi), Motion(v, omega, {"phi": phi, "phi_left": phi_l,
                                                             "phi_right": phi_r})


WALKERS: dict[str, type[Walker]] = {
    cls.name: cls for cls in (UnicycleWalker, DiffDriveWalker, BrakedWalker, FrontSteeringWalker)
}
