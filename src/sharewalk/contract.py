"""The contract between the parts of a simulation or of a robot's control loop.

The loop (:func:`sharewalk.sim.simulate_walkers`, or a robot's 7 ms loop) needs a few
things from each part; they are declared here, as :class:`typing.Protocol` classes, and
nowhere found by ``getattr`` or by the name of a vehicle:

* a :class:`Controller` (every strategy) turns an :class:`Observation` into a
  :class:`Command`;
* a :class:`WalkerPlant` combines the user's intent with the command and reports what it
  measured (:meth:`WalkerPlant.observe` builds the observation its sensors give);
* a :class:`User` (a simulated person) decides what they do from the truth and the cues
  they feel;
* an :class:`Estimator` (localization) gives the pose the controller sees;
* a :class:`GroupController` guides groups of walkers together (chapter 9);
* a :class:`Replanner` changes a walker's path while it runs (§3.3), handing the
  strategy the new path through its :class:`FrameCarrying` state.

Parts may inherit the small base classes that hold the defaults (:class:`ControllerBase`)
or declare every attribute themselves; :mod:`sharewalk.testing` checks any of them, the
way Gymnasium's ``check_env`` checks an environment.

This module is the bottom of the package: ``models``, ``users``, ``control`` and ``sim``
all import it, and it imports nothing of theirs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class Observation(NamedTuple):
    """What a controller sees at one control step (batch-first arrays, SI units).

    ``x``, ``y`` [m] and ``theta`` [rad] are the pose used for control: the truth in
    simulation, or an estimator's output (then ``covariance`` holds the (B, 3, 3) pose
    covariance of (3.1)). ``v`` [m/s] and ``omega`` [rad/s] are the measured forward and
    angular velocities (odometry). Walkers with a steering column also report the
    measured virtual steering angle ``phi`` [rad] and its rate ``phi_rate`` [rad/s]
    (steering encoders, (7.1) and (7.8)); they are ``None`` for other walkers.
    ``actuated`` is 1 where the walker's drive motors moved it during the last step (the
    drives' own feedback, which lags the commands by any actuation delay), ``None`` when
    the walker has no such motors or before the first step. ``people`` is what a group
    controller perceives of the people around (chapter 9): ``(G, P, 4)`` rows ``[x, y,
    vx, vy]`` [m, m/s] of the people near each group, NaN rows for nobody; ``None``:
    nobody is perceived.
    """

    t: float
    x: FloatArray
    y: FloatArray
    theta: FloatArray
    v: FloatArray
    omega: FloatArray
    covariance: FloatArray | None = None
    phi: FloatArray | None = None
    phi_rate: FloatArray | None = None
    actuated: FloatArray | None = None
    people: FloatArray | None = None


@dataclass(frozen=True, slots=True)
class Command:
    """What a controller asks of the walker at one step.

    Attributes
    ----------
    authority : (B,) float in [0, 1]
        Share of the control authority the robot takes (sharp allocation: 0 or 1). With
        authority 0 the walker is passive and the user alone moves it.
    omega : (B,) float
        Requested angular velocity [rad/s], meaningful where ``authority > 0`` for
        walkers that can impose it (unicycle, differential drive).
    curvature : (B,) float or None
        Requested path curvature ``omega / v`` [1/m] when the law is linear in ``v``
        (law (6.2)); steering walkers use it to avoid the ``v -> 0`` singularity.
    actuators : mapping of name to (B,) array
        Device commands (for example ``"brake"``: -1 right wheel blocked, 0 free, +1
        left wheel blocked), for walkers and devices that consume them.
    signals : mapping of name to (B,) array
        Internal quantities worth logging (``e_theta``, ``l_y``, hybrid states ``q``...).
    """

    authority: FloatArray
    omega: FloatArray
    curvature: FloatArray | None = None
    actuators: Mapping[str, FloatArray] = field(default_factory=dict)
    signals: Mapping[str, FloatArray] = field(default_factory=dict)

    @staticmethod
    def passive(batch: int, devices: tuple[str, ...] = ()) -> Command:
        """The command of an inactive robot: no authority, no request, every named device
        (brakes, bracelets...) released."""
        z = np.zeros(batch)
        return Command(authority=z, omega=z, actuators={name: z for name in devices})


@runtime_checkable
class Controller(Protocol):
    """Structural type of every strategy: ``init(batch, observation=None) -> state`` and
    ``step(state, observation, dt) -> (state, Command)``, plus what the loop must know.

    Attributes
    ----------
    actuators : tuple of str
        Device commands the strategy emits that the walker consumes (``"brake"``,
        ``"motor_right"``...): a walker lacking one cannot run the strategy.
    cues : tuple of str
        Device commands the *user* feels (``"bracelet"``): they skip the walker's
        actuation delay and reach the simulated user.
    imposes_omega : bool
        Whether the strategy requests an angular velocity the walker must impose.
    step_metrics : tuple of str
        Per-step metric accumulators the loop runs for it (``"passivity"``, ``"steering"``:
        :func:`sharewalk.metrics.core.step_metric_classes`).
    plot_thresholds : mapping of str to float
        Thresholds drawn on the error plots (name -> value [rad]).
    approach_gain : float or None
        ``k`` of its approaching angle (4.10), used for the logged static-frame ``e_theta``
        (``None``: the loop's default, :data:`sharewalk.control.approach.DEFAULT_APPROACH_GAIN`).
    """

    actuators: tuple[str, ...]
    cues: tuple[str, ...]
    imposes_omega: bool
    step_metrics: tuple[str, ...]
    plot_thresholds: Mapping[str, float]
    approach_gain: float | None

    def init(self, batch: int, observation: Observation | None = None) -> Any: ...

    def step(self, state: Any, observation: Observation, dt: float) -> tuple[Any, Command]: ...


@runtime_checkable
class GroupController(Controller, Protocol):
    """A controller of groups of walkers (thesis chapter 9, :mod:`sharewalk.group`): the
    batch axis holds groups of ``group_size`` walkers in consecutive blocks (groups
    stacked for Monte Carlo do not feel each other), and ``arrived(state)`` says which
    walkers have reached the goal ((B,) bool): the loop stops them there. ``waypoints``
    ((K, 2) [m]) is the group's route, ``geometry`` the walkers' dimensions (a
    :class:`~sharewalk.models.geometry.WalkerGeometry`: its footprint decides contacts)."""

    group_size: int
    waypoints: FloatArray
    geometry: Any

    def arrived(self, state: Any) -> NDArray[np.bool_]: ...


@runtime_checkable
class FrameCarrying(Protocol):
    """The state of a path-following strategy: a named tuple whose field ``s`` is the
    abscissa of its dynamic Frenet frame (2.10) [m], so that a re-planner can hand it a
    new path (:meth:`Replanner.retarget`) by remapping ``s``. Every registered strategy's
    state is one."""

    s: FloatArray

    def _replace(self, **changes: Any) -> Any: ...


@runtime_checkable
class Replanner(Protocol):
    """What the single-walker loop needs from a re-planner (thesis §3.3,
    :class:`~sharewalk.planning.reactive.ReactiveReplanner`): ``init(people)`` (the
    columns of the crowd), ``step(state, t, pose, v, s, people, path) -> (state, new path
    or None)`` at every control step (it keeps its own schedule), ``retarget(controller,
    state, old_path, new_path) -> (controller, state)`` to hand the strategy the new path,
    ``waiting(state)`` (no detour is safe: the loop holds a walker that can stop its user,
    :meth:`WalkerPlant.hold_command`), and its ``metrics(state)`` and ``info(state)``."""

    def init(self, people: int) -> Any: ...

    def step(self, state: Any, t: float, pose: tuple[float, float, float], v: float, s: float,
             people: FloatArray | None, path: Any) -> tuple[Any, Any]: ...

    def retarget(self, controller: Any, state: Any, old_path: Any, new_path: Any) -> tuple[Any, Any]: ...

    def waiting(self, state: Any) -> bool: ...

    def metrics(self, state: Any) -> dict[str, Any]: ...

    def info(self, state: Any) -> dict[str, Any]: ...


class ControllerBase:
    """Defaults of the :class:`Controller` attributes: no devices, no cues, no imposed
    ``omega``, no step metrics, no thresholds; ``approach_gain`` from the strategy's
    ``params`` when they have one (else ``None``)."""

    actuators: tuple[str, ...] = ()
    cues: tuple[str, ...] = ()
    imposes_omega: bool = False
    step_metrics: tuple[str, ...] = ()
    params: Any = None

    @property
    def plot_thresholds(self) -> Mapping[str, float]:
        return {}

    @property
    def approach_gain(self) -> float | None:
        gain = getattr(self.params, "approach_gain", None)  # a params field, declared or not
        return None if gain is None else float(gain)


@runtime_checkable
class WalkerPlant(Protocol):
    """Structural type of a walker plant (:mod:`sharewalk.models.walkers`).

    ``init(pose, seed, walker_offset) -> state``; ``step(state, intent, command, dt) ->
    (state, motion)``; ``observe(state, t, v, omega, actuated)`` is the observation its
    own sensors give a controller (the pose comes from the localization in a real loop);
    ``plots`` names the figure kinds its logs support (``"wheels"``, ``"steering"``).
    """

    name: str
    actuators: tuple[str, ...]
    motor_commands: tuple[str, ...]
    imposes_omega: bool
    has_steering_column: bool
    plots: tuple[str, ...]

    def init(self, pose: Any, seed: Any = 0, walker_offset: int = 0) -> Any: ...

    def step(self, state: Any, intent: Any, command: Command, dt: float) -> tuple[Any, Any]: ...

    def observe(self, state: Any, t: float, v: FloatArray, omega: FloatArray,
                actuated: FloatArray | None = None) -> Observation: ...

    def hold_command(self, batch: int) -> Command | None:
        """The command that stops the walker whatever its user does (a re-planner's
        wait), or ``None`` for a walker that cannot stop its user (brakes that block one
        wheel at a time, steering motors, a passive rollator)."""
        ...


@runtime_checkable
class User(Protocol):
    """Structural type of a simulated person: ``init(batch, seed, observation,
    walker_offset)`` and ``step(state, observation, dt, cues) -> (state, intent)``;
    ``acts_on`` is ``"omega"`` (they steer the walker's turning) or ``"torque"`` (they
    push a steering column, §7.5)."""

    acts_on: str

    def init(self, batch: int, seed: Any, observation: Observation, walker_offset: int = 0) -> Any: ...

    def step(self, state: Any, observation: Observation, dt: float,
             cues: Mapping[str, FloatArray]) -> tuple[Any, Any]: ...


@runtime_checkable
class Estimator(Protocol):
    """Structural type of a localization: ``init(batch, pose, seed, walker_offset)``,
    ``step(state, motion, dt, truth)`` (``truth``: the true pose ``(x, y, theta)`` after
    the step, for simulated absolute sensors; an estimator without one ignores it),
    ``observe(state, t, v, omega)`` (the pose the controller sees, with its covariance)
    and ``walker_counts(state)`` (per-walker counts of its own for the metrics, e.g.
    landmark readings; ``{}`` if none). Its events (e.g. landmark readings) are log
    columns: ``no_events(batch)`` gives a row without any (``{}``: the estimator has
    none), ``events(state) -> (made, columns)`` this step's, for the walkers ``made``
    (B,) bool; ``info()`` holds what figures need of it (e.g. ``landmarks``)."""

    def init(self, batch: int, pose: Any, seed: Any, walker_offset: int = 0) -> Any: ...

    def step(self, state: Any, motion: Any, dt: float, truth: Any = None) -> Any: ...

    def walker_counts(self, state: Any) -> dict[str, Any]: ...

    def no_events(self, batch: int) -> dict[str, FloatArray]: ...

    def events(self, state: Any) -> tuple[Any, dict[str, FloatArray]]: ...

    def info(self) -> dict[str, Any]: ...

    def observe(self, state: Any, t: float, v: FloatArray, omega: FloatArray) -> Observation: ...
