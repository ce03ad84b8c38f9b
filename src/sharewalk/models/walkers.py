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

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._params import param, validate
from ..contract import Command, Observation
from ..noise import RandomStream, plant_seeds
from .geometry import WalkerGeometry
from .kinematics import (
    ackermann_angles,
    braked_angular_velocity,
    unicycle_step,
    unicycle_to_wheels,
    wheels_to_unicycle,
)
from .motors import MotorParams, SteeringMotors, SteeringState

FloatArray = NDArray[np.float64]


class UserIntent(NamedTuple):
    """What a (simulated) person does at one step: forward velocity ``v`` [m/s] and the
    angular velocity ``omega`` [rad/s] they steer with while they hold the authority;
    ``torque`` [N m] is the torque a person applies to a steering column (§7.5), for
    users who act on it directly (``None``: the walker derives it from ``omega``)."""

    v: FloatArray
    omega: FloatArray
    torque: FloatArray | None = None

    def masked(self, active: NDArray[np.bool_]) -> UserIntent:
        """The intent with every quantity zero where ``active`` is false (a stopped walker);
        itself when every walker is active and every quantity already a ``(B,)`` float array."""
        if active.all() and all(a is None or (type(a) is np.ndarray and a.dtype == np.float64
                                              and a.shape == active.shape) for a in self):
            return self
        return UserIntent(*(None if a is None else np.where(active, a, 0.0) for a in self))


class WalkerState(NamedTuple):
    """Pose of the rear-axle midpoint ``(x, y)`` [m], yaw ``theta`` [rad] (unwrapped) and
    the virtual steering angle ``phi`` [rad] (zero for walkers without steering)."""

    x: FloatArray
    y: FloatArray
    theta: FloatArray
    phi: FloatArray


class Motion(NamedTuple):
    """What the walker actually did during a step: ``v`` [m/s], ``omega`` [rad/s], and
    hardware quantities (wheel speeds, steering angles) keyed by name for logging.

    ``v_meas`` and ``omega_meas`` are what the walker's own sensors (encoders) measured,
    when they differ from the truth; the controller sees them. ``None``: exact sensing.
    ``actuated`` is the drives' feedback, 1 where the walker's own motors moved it during
    the step (``None`` for walkers without drive motors).
    """

    v: FloatArray
    omega: FloatArray
    extras: dict[str, FloatArray]
    v_meas: FloatArray | None = None
    omega_meas: FloatArray | None = None
    actuated: FloatArray | None = None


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
    #: Commands realised by motors modelled inside the plant (no separate device object).
    motor_commands: tuple[str, ...] = ()
    #: Whether the robot can impose an angular velocity.
    imposes_omega = True
    #: Whether the walker has a steering column (steering encoders, a torque a user can push).
    has_steering_column = False
    #: Figure kinds its logs support beyond the trajectory and errors (``sharewalk.viz``).
    plots: tuple[str, ...] = ()
    #: Parameter dataclass of the walker's hardware (motors, sensors), or ``None``; its
    #: keys join ``[vehicle]`` in scenario files.
    hardware_params: type | None = None

    def __init__(self, geometry: WalkerGeometry | None = None, hardware: Any = None) -> None:
        self.geometry = geometry or WalkerGeometry()
        if hardware is None and self.hardware_params is not None:
            hardware = self.hardware_params()
        self.hardware = hardware

    def init(self, pose: NDArray[np.float64], seed: int | np.random.SeedSequence = 0,
             walker_offset: int = 0) -> Any:
        """State at the poses ``(B, 3)``; ``seed`` and ``walker_offset`` seed the walker's
        sensor noise (walker ``i`` gets its own stream, as the users do)."""
        return initial_state(pose)

    def observe(self, state: Any, t: float, v: FloatArray, omega: FloatArray,
                actuated: FloatArray | None = None) -> Observation:
        """What the walker's sensors tell a controller at time ``t``: the pose (the truth;
        a localization replaces it), the measured ``v``, ``omega`` and the drives'
        ``actuated`` feedback (walkers with a steering column add ``phi``, ``phi_rate``)."""
        return Observation(t, state.x, state.y, state.theta, v, omega, actuated=actuated)

    def hold_command(self, batch: int) -> Command | None:
        """The command that stops the walker whatever its user does; ``None``: this walker
        cannot (the robot of the base walker only imposes ``omega``, at the user's ``v``)."""
        return None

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


@dataclass(frozen=True, kw_only=True)
class DiffDriveHardware:
    """Rear-wheel motors and encoders of the ``"diff_drive"`` walker (chapter 6).

    The thesis gives neither (slip 11 of the spec index); the values are those of a
    small hub-motor walker with a velocity-controlled driver and quadrature encoders.
    """

    motor_time_constant: float = param(
        0.08, unit="s", symbol="tau_m", source="chosen: closed-loop velocity response of a hub-motor driver",
        doc="first-order lag of each wheel speed behind its command", gt=0.0, le=2.0)
    encoder_noise: float = param(
        0.0063, unit="m/s", symbol="sigma_enc", source="chosen: 1024-line quadrature encoder on the 0.1 m wheel, "
        "speed over one 7 ms period has resolution 0.022 m/s, std = resolution / sqrt(12)",
        doc="standard deviation of each wheel's measured rim speed", ge=0.0, le=1.0)

    def __post_init__(self) -> None:
        validate(self)


class DiffDriveState(NamedTuple):
    """:class:`WalkerState` plus the rear wheel speeds [rad/s] and the encoder noise.

    **Not a pure value**: ``noise`` is the walker's encoder-noise stream
    (:class:`~sharewalk.noise.RandomStream`), advanced by every step, so stepping the same
    saved state twice draws different encoder noise (the rest of the step is pure). To
    replay a run, ``init`` again with the same seed.
    """

    x: FloatArray
    y: FloatArray
    theta: FloatArray
    phi: FloatArray
    wheel_right: FloatArray
    wheel_left: FloatArray
    noise: Any


#: Motor commands of the differential drive: wheel speed references [rad/s].
MOTOR_RIGHT, MOTOR_LEFT = "motor_right", "motor_left"


class DiffDriveWalker(Walker):
    """Model ``"diff_drive"``: rear wheels with velocity-controlled motors, (2.1)-(2.2).

    * Motors off (authority 0): the walker is passive, the person's own ``(v, omega)``
      moves it and the wheels roll along (2.2).
    * Motors on (authority > 0): each wheel speed follows its reference through a
      first-order lag of time constant ``motor_time_constant`` (exact discretisation).
      The references are the command's ``"motor_right"``/``"motor_left"`` [rad/s] when
      present (simulated passivity, chapter 6), otherwise those of ``(v_user, omega*)``
      for the laws that impose an angular velocity at the user's speed.

    The encoders measure each wheel speed with Gaussian noise (``encoder_noise`` [m/s] at
    the rim); the measured ``v``, ``omega`` of (2.2) are what the controller sees. Logged:
    true ``wheel_right``/``wheel_left``, measured ``enc_right``/``enc_left``, the
    references ``ref_right``/``ref_left`` (0 with the motors off) and ``motors_on``.
    """

    name = "diff_drive"
    actuators = (MOTOR_RIGHT, MOTOR_LEFT)
    motor_commands = (MOTOR_RIGHT, MOTOR_LEFT)
    hardware_params = DiffDriveHardware
    plots = ("wheels",)

    def init(self, pose: NDArray[np.float64], seed: int | np.random.SeedSequence = 0,
             walker_offset: int = 0) -> DiffDriveState:
        st = initial_state(pose)
        z = np.zeros_like(st.x)
        return DiffDriveState(st.x, st.y, st.theta, st.phi, z, z.copy(),
                              RandomStream(plant_seeds(seed, len(z), walker_offset)))

    def hold_command(self, batch: int) -> Command:
        """The motors on, both wheels' references 0: the walker stops (within a few motor
        time constants) whatever its user pushes."""
        z = np.zeros(batch)
        return Command(authority=np.ones(batch), omega=z, actuators={MOTOR_RIGHT: z, MOTOR_LEFT: z.copy()})

    def step(self, state: DiffDriveState, intent: UserIntent, command: Command,
             dt: float) -> tuple[DiffDriveState, Motion]:
        g, hw = self.geometry, self.hardware
        r, b = g.wheel_radius, g.axle_length
        user_r, user_l = unicycle_to_wheels(intent.v, intent.omega, r, b)
        on = command.authority > 0.0
        ref_r = command.actuators.get(MOTOR_RIGHT)
        ref_l = command.actuators.get(MOTOR_LEFT)
        if ref_r is None or ref_l is None:
            robot = command.omega if command.curvature is None else command.curvature * intent.v
            ref_r, ref_l = unicycle_to_wheels(intent.v, _blend(command.authority, robot, intent.omega), r, b)
        ref_r = np.where(np.isfinite(ref_r), ref_r, 0.0)
        ref_l = np.where(np.isfinite(ref_l), ref_l, 0.0)
        lag = 1.0 - math.exp(-dt / hw.motor_time_constant)
        w_r = np.where(on, state.wheel_right + lag * (ref_r - state.wheel_right), user_r)
        w_l = np.where(on, state.wheel_left + lag * (ref_l - state.wheel_left), user_l)
        v, omega = wheels_to_unicycle(w_r, w_l, r, b)
        x, y, th = unicycle_step(state.x, state.y, state.theta, v, omega, dt)
        if hw.encoder_noise > 0.0:
            scale = hw.encoder_noise / r
            enc_r = w_r + scale * state.noise.next()
            enc_l = w_l + scale * state.noise.next()
        else:
            enc_r, enc_l = w_r, w_l
        extras = {"wheel_right": w_r, "wheel_left": w_l, "enc_right": enc_r, "enc_left": enc_l,
                  "ref_right": np.where(on, ref_r, 0.0), "ref_left": np.where(on, ref_l, 0.0),
                  "motors_on": on.astype(float)}
        new = DiffDriveState(x, y, th, state.phi, w_r, w_l, state.noise)
        return new, Motion(v, omega, extras, *wheels_to_unicycle(enc_r, enc_l, r, b), actuated=extras["motors_on"])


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


@dataclass(frozen=True, kw_only=True)
class FrontSteeringHardware:
    """Steering motors of the ``"front_steering"`` walker and how a person steers it.

    ``[vehicle.motor]`` holds the motor constants (:class:`~sharewalk.models.motors.MotorParams`).
    A simulated user who chooses an angular velocity (``drift``, ``follow``...) steers the
    column with their hands as a spring-damper towards the angle that realises it,
    ``tau = K_h (atan(d omega_user / v) - phi) - B_h phi_dot``; users that act with a torque
    (``steer_torque_*``, §7.5) apply theirs directly.
    """

    motor: MotorParams = dataclasses.field(default_factory=MotorParams)
    hand_stiffness: float = param(10.0, unit="N m/rad", symbol="K_h", source="chosen: the -10 (phi - phi_d) of "
                                  "the cooperative user of §7.5; plausible range chosen", doc="how firmly a person holds "
                                  "the steering towards the angle they want", ge=0.0, le=500.0)
    hand_damping: float = param(0.5, unit="N m s/rad", symbol="B_h", source="chosen (value and plausible range)",
                                doc="damping of the person's hands on the steering", ge=0.0, le=50.0)
    position_gain: float = param(10.0, unit="1/s", symbol="", source="chosen (§7.6.1: the motors track a "
                                 "given steering angle)", doc="steering-angle loop of strategies that ask for an "
                                 "angle or a curvature: rate = gain (phi_ref - phi), velocity tracking (plausible "
                                 "range chosen)", gt=0.0, le=200.0)
    standstill_friction: float = param(0.0, unit="N m", symbol="T_0", source="chosen (§7.6.1: 'the steering "
                                       "wheels cannot be instantaneously turned'); 0 = none, the default",
                                       doc="extra Coulomb steering torque of each front wheel while the walker "
                                           "stands still: a tyre that does not roll scrubs on the floor when "
                                           "steered. It fades linearly with the forward speed, T_0 (1 - |v| / "
                                           "v_0) for |v| < v_0, and adds to the motors' coulomb_friction "
                                           "(plausible range chosen)", ge=0.0, le=50.0)
    standstill_speed: float = param(0.1, unit="m/s", symbol="v_0", source="chosen",
                                    doc="forward speed at which the standstill friction has faded out "
                                        "(plausible range chosen)", gt=0.0, le=3.0)

    def __post_init__(self) -> None:
        validate(self)

    def standstill_torque(self, v: FloatArray) -> FloatArray:
        """The extra Coulomb steering torque of each wheel [N m] at forward speeds ``v`` [m/s]."""
        return self.standstill_friction * np.clip(1.0 - np.abs(v) / self.standstill_speed, 0.0, 1.0)


#: Levels of the standstill friction per unit of ``standstill_friction``: the torque is
#: rounded to 1/``_STANDSTILL_LEVELS`` of it (one set of motor constants per level).
_STANDSTILL_LEVELS = 100


class FrontSteeringState(NamedTuple):
    """Pose, virtual steering angle ``phi`` [rad], its rate ``v_phi`` [rad/s] and the
    steering motors' state (:class:`~sharewalk.models.motors.SteeringState`)."""

    x: FloatArray
    y: FloatArray
    theta: FloatArray
    phi: FloatArray
    v_phi: FloatArray
    motors: SteeringState


#: Steering commands of the front-steering walker (thesis q, u_v, u_tau, current limit).
STEER_MODE, STEER_RATE, STEER_TORQUE, STEER_CURRENT_LIMIT = (
    "steer_mode", "steer_rate", "steer_torque", "steer_current_limit")


class FrontSteeringWalker(Walker):
    """Model ``"front_steering"``: car-like walker (7.1) steered by two motorized front
    wheels with the Ackermann geometry (2.4)/(2.6), pushed by the user.

    The steering column is simulated with its motors (:class:`~sharewalk.models.motors.SteeringMotors`:
    PMSMs with field-oriented control, velocity or torque tracking, friction) and the
    user's torque. What the motors do depends on the command:

    * ``"steer_mode"``/``"steer_rate"``/``"steer_torque"`` (the chapter-7 strategies):
      velocity tracking of ``u_v`` when the mode is 1, torque tracking of ``u_tau`` when
      it is 0, with the current limit ``"steer_current_limit"`` [A] if given;
    * otherwise, with authority: the angle of the requested curvature (or ``omega / v``),
      ``phi_ref = atan(d c)``, tracked in velocity mode by ``position_gain``;
    * without authority: torque mode with no torque (the motors are passive).

    The yaw rate is ``v tan(phi) / d`` with the mean steering angle over the step. The
    virtual angle stops at the motors' inelastic end stops ``|phi| <= max_steering``: an
    angle beyond them is not reachable. With ``standstill_friction`` > 0 (default 0) the
    wheels of a still walker steer only against that extra friction torque
    (:meth:`FrontSteeringHardware.standstill_torque`).
    Logged: ``phi``, ``phi_left``/``phi_right`` (2.4), ``phi_rate``, the measured motor
    q-currents ``i_right``/``i_left`` [A] (for (7.23)), their commands
    ``i_ref_right``/``i_ref_left``, the motor mode ``steer_mode`` and ``user_torque``.
    The steering encoders are exact (``has_steering_column``: the controller observes
    ``phi`` and ``phi_rate``).
    """

    name = "front_steering"
    actuators = (STEER_MODE, STEER_RATE, STEER_TORQUE, STEER_CURRENT_LIMIT)
    motor_commands = actuators
    hardware_params = FrontSteeringHardware
    has_steering_column = True
    plots = ("steering", "currents")

    def __init__(self, geometry: WalkerGeometry | None = None, hardware: Any = None) -> None:
        super().__init__(geometry, hardware)
        self.motors = SteeringMotors.from_geometry(self.geometry, self.hardware.motor)
        self._still_motors: dict[int, SteeringMotors] = {0: self.motors}

    def _motors_step(self, state: SteeringState, v: FloatArray, mode: Any, rate: Any, torque: Any,
                     tau_user: FloatArray, dt: float, limit: Any) -> SteeringState:
        """The motors' step, with the standstill friction of the hardware if any: walkers
        at the same (rounded) friction level step together with the motor friction raised
        by it (``coulomb_friction + T_0 (1 - |v| / v_0)``, the motors' own implicit
        friction). Without standstill friction this is exactly ``self.motors.step``."""
        hw = self.hardware
        if hw.standstill_friction <= 0.0:
            return self.motors.step(state, mode, rate, torque, tau_user, dt, current_limit=limit)
        levels = np.rint(_STANDSTILL_LEVELS * hw.standstill_torque(v) / hw.standstill_friction).astype(np.int64)
        if np.all(levels == 0):
            return self.motors.step(state, mode, rate, torque, tau_user, dt, current_limit=limit)
        batch = len(v)

        def part(x: Any, idx: NDArray[np.int64]) -> Any:
            if x is None:
                return None
            a = np.asarray(x, dtype=float)
            return a[idx] if a.ndim >= 1 and a.shape[0] == batch else a

        out = [np.array(np.asarray(f, dtype=float), copy=True) for f in state]
        for level in np.unique(levels):
            idx = np.flatnonzero(levels == level)
            motors = self._still_motors.get(int(level))
            if motors is None:
                extra = hw.standstill_friction * int(level) / _STANDSTILL_LEVELS
                params = dataclasses.replace(hw.motor, coulomb_friction=hw.motor.coulomb_friction + extra)
                motors = self._still_motors[int(level)] = SteeringMotors.from_geometry(self.geometry, params)
            sub = SteeringState(*(np.asarray(f)[idx] for f in state))
            m = motors.step(sub, part(mode, idx), part(rate, idx), part(torque, idx), tau_user[idx], dt,
                            current_limit=part(limit, idx))
            for k, f in enumerate(m):
                out[k][idx] = f
        return SteeringState(*out)

    def init(self, pose: NDArray[np.float64], seed: int | np.random.SeedSequence = 0,
             walker_offset: int = 0) -> FrontSteeringState:
        st = initial_state(pose)
        m = self.motors.init(len(st.x))
        return FrontSteeringState(st.x, st.y, st.theta, m.phi, m.v_phi, m)

    def observe(self, state: Any, t: float, v: FloatArray, omega: FloatArray,
                actuated: FloatArray | None = None) -> Observation:
        return Observation(t, state.x, state.y, state.theta, v, omega, phi=state.phi, phi_rate=state.v_phi,
                           actuated=actuated)

    def user_torque(self, state: FrontSteeringState, intent: UserIntent) -> FloatArray:
        """The user's torque on the steering column [N m]: theirs, or the hand model."""
        if intent.torque is not None:
            return np.where(np.isfinite(intent.torque), intent.torque, 0.0)
        hw, d = self.hardware, self.geometry.front_distance
        moving = intent.v > 1e-6
        wanted = np.where(moving, np.arctan2(d * intent.omega, np.where(moving, intent.v, 1.0)), state.phi)
        wanted = np.clip(wanted, -self.geometry.max_steering, self.geometry.max_steering)
        return hw.hand_stiffness * (wanted - state.phi) - hw.hand_damping * state.v_phi

    def step(self, state: FrontSteeringState, intent: UserIntent, command: Command,
             dt: float) -> tuple[FrontSteeringState, Motion]:
        g, hw = self.geometry, self.hardware
        v = intent.v
        batch = len(v)
        zeros = np.zeros(batch)
        act = command.actuators
        limit = act.get(STEER_CURRENT_LIMIT)
        if STEER_MODE in act:  # the mode decides, not the (gradual) authority
            mode = act[STEER_MODE]
            rate = act.get(STEER_RATE, zeros)
            torque = act.get(STEER_TORQUE, zeros)
        else:
            on = command.authority > 0.5
            moving = np.abs(v) > 1e-9
            if command.curvature is not None:
                curv = command.curvature
            else:
                curv = np.where(moving, command.omega / np.where(moving, v, 1.0), np.sign(command.omega) * 1e9)
            phi_ref = np.clip(np.arctan(g.front_distance * np.where(np.isfinite(curv), curv, 0.0)),
                              -g.max_steering, g.max_steering)
            mode = on.astype(float)
            rate = np.where(on, hw.position_gain * (phi_ref - state.phi), 0.0)
            torque = zeros
        tau_user = self.user_torque(state, intent)
        m = self._motors_step(state.motors, v, mode, rate, torque, tau_user, dt, limit)
        phi = m.phi
        omega = v * np.tan(0.5 * (state.phi + phi)) / g.front_distance
        x, y, th = unicycle_step(state.x, state.y, state.theta, v, omega, dt)
        phi_l, phi_r = ackermann_angles(phi, g.front_distance, g.front_track)
        extras = {"phi": phi, "phi_left": phi_l, "phi_right": phi_r, "phi_rate": m.v_phi,
                  "i_right": m.i_r, "i_left": m.i_l, "i_ref_right": m.i_qd[:, 0], "i_ref_left": m.i_qd[:, 1],
                  "steer_mode": np.asarray(mode, dtype=float) * np.ones(batch), "user_torque": tau_user}
        return FrontSteeringState(x, y, th, phi, m.v_phi, m), Motion(v, omega, extras)


WALKERS: dict[str, type[Walker]] = {
    cls.name: cls for cls in (UnicycleWalker, DiffDriveWalker, BrakedWalker, FrontSteeringWalker)
}
