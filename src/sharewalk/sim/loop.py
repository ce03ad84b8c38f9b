"""The fixed-step simulation loop: walker plant + simulated user + controller.

At every step ``k`` (time ``t = k dt``):

1. the static Frenet frame of the true pose is computed (closest point, for metrics and
   end-of-path detection) and walkers that reached the end or collided stop;
2. the user perceives the true pose and the cues of the devices (the actuator commands
   applied in the previous step, e.g. a vibrating bracelet) and decides ``(v, omega)``;
3. the controller observes the pose (truth, or an estimator's with its covariance) and
   the measured velocities of the previous step and returns its command; hybrid jumps
   happen inside its ``step``, so they are evaluated every step;
4. the command goes through an optional pure actuation delay;
5. the walker plant integrates one step.

Everything is batch-first: ``pose`` is ``(B, 3)`` and every logged array is ``(T, B)``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._params import param, validate
from ..control.approach import DEFAULT_APPROACH_GAIN, TanhApproach
from ..control.base import Command, Controller, Observation
from ..geometry.angles import angle_diff
from ..geometry.path import Path
from ..models.walkers import Walker
from .result import Result, compute_metrics
from .world import World

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class SimSettings:
    """Rates and stopping rules of a simulation."""

    dt: float = param(0.007, unit="s", symbol="T_s", source="§3.2 (the FriWalk's 7 ms control period)",
                      doc="control and integration step", gt=0.0, le=0.1)
    duration: float = param(60.0, unit="s", symbol="", source="chosen", doc="maximum simulated time",
                            gt=0.0)
    actuation_delay: float = param(0.0, unit="s", symbol="Delta tau", source="§5.3 (100 ms in §5.3.2)",
                                   doc="pure delay between a command and its actuation", ge=0.0, le=5.0)
    log_every: int = param(1, unit="", symbol="", source="chosen",
                           doc="log one step in this many (metrics use the logged steps)", ge=1)
    goal_tolerance: float = param(1.0, unit="m", symbol="", source="chosen",
                                  doc="distance to the path end that counts as arrival", gt=0.0)
    stop_at_path_end: bool = param(True, unit="", doc="stop a walker when it reaches the path end")
    stop_on_collision: bool = param(True, unit="", doc="stop a walker when it collides")
    global_projection_every: int = param(
        25, unit="", symbol="", source="chosen",
        doc="steps between global closest-point searches of the logged static frame "
            "(in between it is tracked locally, a few cm per step)", ge=1)

    def __post_init__(self) -> None:
        validate(self)

    @property
    def steps(self) -> int:
        return int(math.ceil(self.duration / self.dt - 1e-9))

    @property
    def delay_steps(self) -> int:
        return int(round(self.actuation_delay / self.dt))


def simulate_walkers(path: Path, walker: Walker, user: Any, controller: Controller,
                     pose: ArrayLike2D, settings: SimSettings | None = None, *,
                     seed: int | np.random.SeedSequence = 0, world: World | None = None,
                     monitor_approach_gain: float = DEFAULT_APPROACH_GAIN,
                     walker_offset: int = 0, estimator: Any = None,
                     progress: Callable[[float], None] | None = None,
                     info: dict[str, Any] | None = None) -> Result:
    """Simulate a batch of walkers on one path.

    Parameters
    ----------
    path : Path
        The path the controller (and a ``follow`` user) follows.
    walker, user, controller
        Plant, simulated user and strategy objects.
    pose : (B, 3) array
        Initial poses ``[x, y, theta]`` [m, m, rad].
    settings : SimSettings
        Step, duration, actuation delay, logging and stop rules.
    seed : int
        Root seed; walker ``i`` uses the child stream ``i + walker_offset``.
    world : World, optional
        Obstacles for clearance and collisions.
    monitor_approach_gain : float
        ``k`` of the approaching angle used for the logged static-frame ``e_theta``.
    estimator : optional
        A pose estimator (``init(batch, pose, seed, walker_offset)``, ``step(state, motion,
        dt)``, ``observe(state, t, v, omega)``) whose estimate and covariance the
        controller sees instead of the truth (e.g.
        :class:`~sharewalk.localization.OdometryEstimator`). Users always see the truth.
    progress : callable, optional
        Called with the simulated fraction in [0, 1] about a hundred times per run.
    """
    settings = settings or SimSettings()
    pose = np.asarray(pose, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(pose)):
        raise ValueError("initial poses must be finite")
    batch = len(pose)
    dt = settings.dt
    state = walker.init(pose)
    monitor = TanhApproach(k=monitor_approach_gain)

    def observe(t: float, st: Any, v: FloatArray, omega: FloatArray) -> Observation:
        return Observation(t, st.x, st.y, st.theta, v, omega)

    zeros = np.zeros(batch)
    obs0 = observe(0.0, state, zeros, zeros)
    user_state = user.init(batch, seed, obs0, walker_offset=walker_offset)
    est_state = None if estimator is None else estimator.init(batch, pose, seed, walker_offset)
    ctrl_state = controller.init(batch, obs0 if estimator is None else estimator.observe(est_state, 0.0, zeros, zeros))
    delay: deque[Command] = deque()
    passive = Command.passive(batch)
    cues: dict[str, FloatArray] = {}

    active = np.ones(batch, dtype=bool)
    completed = np.zeros(batch, dtype=bool)
    collided = np.zeros(batch, dtype=bool)
    min_clearance = np.full(batch, np.inf)
    v_meas = zeros.copy()
    omega_meas = zeros.copy()
    log = _Log(settings.steps, settings.log_every, batch)
    report_every = max(1, settings.steps // 100)

    s_static = path.project(state.x, state.y).s
    for k in range(settings.steps):
        t = k * dt
        if k % settings.global_projection_every == 0:
            proj = path.project(state.x, state.y)
        else:
            proj = path.project_near(state.x, state.y, s_static)
        s_static = proj.s
        clearance = world.clearance(walker.geometry, state) if world is not None else None
        if settings.stop_at_path_end:
            arrived = active & (proj.s >= path.length - 1e-9) & (proj.distance <= settings.goal_tolerance)
            completed |= arrived
            active &= ~arrived
        if clearance is not None:
            min_clearance = np.where(active, np.minimum(min_clearance, clearance), min_clearance)
            hit = active & (clearance <= 0.0)
            collided |= hit
            if settings.stop_on_collision:
                active &= ~hit
        if not active.any():
            break

        obs_true = observe(t, state, v_meas, omega_meas)
        user_state, intent = user.step(user_state, obs_true, dt, cues)
        intent = type(intent)(np.where(active, intent.v, 0.0), np.where(active, intent.omega, 0.0))
        obs_ctrl = obs_true if est_state is None else estimator.observe(est_state, t, v_meas, omega_meas)
        ctrl_state, command = controller.step(ctrl_state, obs_ctrl, dt)
        applied = command
        if settings.delay_steps:
            delay.append(command)
            applied = delay.popleft() if len(delay) > settings.delay_steps else passive
        new_state, motion = walker.step(state, intent, applied, dt)

        if log.wants(k):
            theta_tilde = angle_diff(state.theta, proj.theta_d)
            row = {
                "t": np.full(batch, t), "x": state.x, "y": state.y, "theta": state.theta,
                "v": motion.v, "omega": motion.omega, "s": proj.s, "l_y": proj.l,
                "distance": proj.distance, "theta_tilde": theta_tilde,
                "e_theta": angle_diff(theta_tilde, monitor.delta(proj.l)),
                "authority": command.authority, "active": active.astype(float),
                "v_user": intent.v, "omega_user": intent.omega,
            }
            if clearance is not None:
                row["clearance"] = clearance
            for key, val in motion.extras.items():
                row[key] = val
            for key, val in command.signals.items():
                row["ctrl." + key] = val
            for key, val in applied.actuators.items():
                row["act." + key] = val
            if est_state is not None:
                row["est.x"], row["est.y"], row["est.theta"] = obs_ctrl.x, obs_ctrl.y, obs_ctrl.theta
                if obs_ctrl.covariance is not None:
                    row["est.sigma_xy"] = np.sqrt(obs_ctrl.covariance[:, 0, 0] + obs_ctrl.covariance[:, 1, 1])
                    row["est.sigma_theta"] = np.sqrt(obs_ctrl.covariance[:, 2, 2])
            log.append(row)
        if est_state is not None:
            est_state = estimator.step(est_state, motion, dt)
        cues = applied.actuators  # what the devices do now, felt by the user next step
        state = new_state
        v_meas, omega_meas = motion.v, motion.omega
        if progress is not None and k % report_every == 0:
            progress(k / settings.steps)
    else:
        proj = path.project(state.x, state.y)
        if settings.stop_at_path_end:
            completed |= active & (proj.s >= path.length - 1e-9) & (proj.distance <= settings.goal_tolerance)
    if progress is not None:
        progress(1.0)

    arrays = log.arrays()
    meta = dict(info or {})
    meta.setdefault("thresholds", getattr(controller, "plot_thresholds", {}))
    metrics, per_walker = compute_metrics(arrays, path_length=path.length, dt=dt * settings.log_every,
                                          completed=completed, collided=collided,
                                          min_clearance=min_clearance if world is not None else None)
    return Result(log=arrays, metrics=metrics, per_walker=per_walker, path=path, world=world,
                  settings=settings, info=meta)


ArrayLike2D = Sequence[Sequence[float]] | NDArray[np.float64]


class _Log:
    """Preallocated (T, B) columns filled row by row."""

    def __init__(self, steps: int, every: int, batch: int) -> None:
        self.every = every
        self.capacity = steps // every + 1
        self.batch = batch
        self.cols: dict[str, FloatArray] = {}
        self.n = 0

    def wants(self, k: int) -> bool:
        return k % self.every == 0

    def append(self, row: dict[str, FloatArray]) -> None:
        for key, val in row.items():
            col = self.cols.get(key)
            if col is None:
                col = self.cols[key] = np.full((self.capacity, self.batch), np.nan)
            col[self.n] = val
        self.n += 1

    def arrays(self) -> dict[str, FloatArray]:
        return {k: v[: self.n] for k, v in self.cols.items()}
