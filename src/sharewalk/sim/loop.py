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

The metrics never need the log: at every step the loop adds the step to the running
statistics of the core metrics (:class:`~sharewalk.metrics.core.LogStatistics`, ``O(B)``
memory) and of the strategy's step metrics. Every ``log_every`` steps
(:meth:`SimSettings.log_interval`: unset, every step unless a batch run's log would be
large) it also builds one row of the log (``(B,)`` arrays by column) and hands it to its
writers (:mod:`sharewalk.sim.writers`): by default a
:class:`~sharewalk.sim.writers.MemoryWriter`, whose ``(T, B)`` arrays are
``Result.log`` (none with ``keep_log=False``), and any writers passed in.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import kernels
from .._params import ParameterError, param, validate
from ..contract import Command, Controller, FrameCarrying
from ..control.approach import DEFAULT_APPROACH_GAIN, TanhApproach
from ..devices import device_metric_names, simulated_devices
from ..geometry import sampled
from ..geometry.angles import angle_diff
from ..geometry.path import Path, Projection
from ..kernels import as_batch, jitable, kernel, prange
from ..metrics.core import DeviceCounter, LogStatistics, step_metric_classes
from ..metrics.estimation import EstimationStatistics
from ..models.walkers import Walker
from ..people import ENCOUNTER_M, PERSON_RADIUS_M
from .faults import FaultInjector, FaultParams
from .result import Result, compute_metrics
from .world import World
from .writers import LOG_COLUMNS, LogWriter, MemoryWriter

FloatArray = NDArray[np.float64]


#: Most steps one run may take (about 3.9 h at the 7 ms loop); longer runs are an input
#: error, not a hang.
MAX_STEPS = 2_000_000
#: Walker-rows of per-step log a run keeps when ``log_every`` is unset (about 120 MB of
#: the 15 core columns in float64): a single walker logs every step for 3 h at 7 ms, a
#: batch of 10,000 over 30 s one step in 43 (0.3 s).
AUTO_LOG_ROWS = 1_000_000


@dataclass(frozen=True, kw_only=True)
class SimSettings:
    """Rates and stopping rules of a simulation."""

    dt: float = param(0.007, unit="s", symbol="T_s", source="§3.2 (the FriWalk's 7 ms control period)",
                      doc="control and integration step (plausible range chosen: 0.1 ms to 100 ms)",
                      ge=1e-4, le=0.1)
    duration: float = param(60.0, unit="s", symbol="", source="chosen",
                            doc=f"maximum simulated time (at most {MAX_STEPS:,} steps of dt_s)", gt=0.0, le=86_400.0)
    actuation_delay: float = param(0.0, unit="s", symbol="Delta tau", source="§5.3 (100 ms in §5.3.2)",
                                   doc="pure delay between a command and its actuation", ge=0.0, le=5.0)
    log_every: int | None = param(
        None, unit="", symbol="", source="chosen",
        doc=f"log one step in this many for the per-step log and figures (metrics count every step); "
            f"unset: 1, or the fewest steps that keep the log of a batch run within {AUTO_LOG_ROWS:,} walker-rows",
        ge=1, le=MAX_STEPS)
    log_precision: str = param("float64", unit="", symbol="", source="chosen",
                               doc="float type of the in-memory log (float32 halves it: logs kept for figures)",
                               choices=("float64", "float32"))
    goal_tolerance: float = param(1.0, unit="m", symbol="", source="chosen",
                                  doc="distance to the path end that counts as arrival", gt=0.0, le=100.0)
    stop_at_path_end: bool = param(True, unit="", doc="stop a walker when it passes the normal line at the "
                                                      "path end (completed if within goal_tolerance)")
    stop_on_collision: bool = param(True, unit="", doc="stop a walker when it collides")
    person_radius: float = param(PERSON_RADIUS_M, unit="m", symbol="", source="chosen (a person's body disc)",
                                 doc="with moving people: a walker's footprint within this of a person's centre is "
                                     "a contact (pedestrian_collisions)", gt=0.0, le=2.0)
    global_projection_every: int = param(
        25, unit="", symbol="", source="chosen",
        doc="steps between global closest-point searches of the logged static frame "
            "(in between it is tracked locally, a few cm per step)", ge=1, le=MAX_STEPS)

    #: Jump of the tracked closest point accepted from a global search only when the new
    #: point is closer by more than this [m] (ties, as on closed paths, do not jump).
    JUMP_MARGIN = 0.01

    def __post_init__(self) -> None:
        validate(self)
        if self.steps < 1:
            raise ParameterError("duration", f"{self.duration:g} s is shorter than one step (dt = {self.dt:g} s); "
                                 "expected at least one step")
        if self.steps > MAX_STEPS:
            raise ParameterError("duration", f"{self.duration:g} s at dt = {self.dt:g} s is {self.steps:,} steps; "
                                 f"at most {MAX_STEPS:,} are simulated: shorten duration or raise dt")
        if 0.0 < self.actuation_delay < 0.5 * self.dt:
            raise ParameterError("actuation_delay", f"{self.actuation_delay:g} s is shorter than half a step "
                                 f"(dt = {self.dt:g} s) and would be rounded to no delay")

    def log_bytes(self, batch: int, columns: int = 24) -> int:
        """Memory [bytes] of the in-memory log of ``columns`` float columns for ``batch`` walkers."""
        itemsize = 4 if self.log_precision == "float32" else 8
        return (self.steps // self.log_interval(batch) + 1) * batch * columns * itemsize

    def log_interval(self, batch: int) -> int:
        """Steps between logged rows for ``batch`` walkers: ``log_every``, or when it is
        unset 1 unless the log would pass :data:`AUTO_LOG_ROWS` walker-rows, then the
        fewest steps that keep it within (a batch run does not log every step)."""
        if self.log_every is not None:
            return self.log_every
        return max(1, math.ceil(batch * (self.steps + 1) / AUTO_LOG_ROWS))

    @property
    def steps(self) -> int:
        return int(math.ceil(self.duration / self.dt - 1e-9))

    @property
    def delay_steps(self) -> int:
        """The delay in whole steps (rounded: 100 ms at 7 ms is 14 steps, 98 ms)."""
        return int(round(self.actuation_delay / self.dt))


def simulate_walkers(path: Path, walker: Walker, user: Any, controller: Controller,
                     pose: ArrayLike2D, settings: SimSettings | None = None, *,
                     seed: int | np.random.SeedSequence = 0, world: World | None = None,
                     monitor_approach_gain: float = DEFAULT_APPROACH_GAIN,
                     walker_offset: int = 0, estimator: Any = None,
                     devices: dict[str, Any] | None = None,
                     progress: Callable[[float], None] | None = None,
                     info: dict[str, Any] | None = None,
                     memory_budget: int | None = None, faults: FaultParams | None = None,
                     writers: Sequence[LogWriter] | None = None, keep_log: bool = True,
                     crowd: Any = None, replanner: Any = None) -> Result:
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
        dt, truth=(x, y, theta))``, ``observe(state, t, v, omega)``) whose estimate and
        covariance the controller sees instead of the truth (e.g.
        :class:`~sharewalk.localization.OdometryEstimator`, which ignores ``truth``, or
        :class:`~sharewalk.localization.EkfEstimator`, whose simulated camera reads the
        landmarks at the true pose after the step). Users always see the truth. The log
        gets ``est.x``, ``est.y``, ``est.theta``, with a covariance ``est.sigma_xy``,
        ``est.sigma_theta`` and the position block ``est.P_xx``, ``est.P_xy``,
        ``est.P_yy`` [m^2], the rest of the pose covariance ``est.P_xtheta``, ``est.P_ytheta``
        [m rad] and ``est.P_thetatheta`` [rad^2], and the estimator's own events (its ``events(state)`` of
        :class:`~sharewalk.contract.Estimator`): each walker's latest event since the
        previous logged row (the EKF: its landmark readings, ``est.reading`` 1 accepted,
        -1 rejected by the gate, 0 none, ``est.z_x``, ``est.z_y``, ``est.landmark``). The
        estimator's ``info()`` (the EKF: its ``landmarks``) goes to ``result.info``.
    devices : dict, optional
        Device objects by command name (``"brake"``, ``"bracelet"``) with the interface
        of :mod:`sharewalk.devices`; by default fresh simulated devices for the names the
        controller emits. The walker and the user get the devices' state, not the raw
        commands; the devices are returned in ``result.info["devices"]``.
    progress : callable, optional
        Called with the simulated fraction in [0, 1] about a hundred times per run.
    faults : FaultParams, optional
        Sensor and actuator faults to inject (:mod:`sharewalk.sim.faults`); their counts
        join the metrics (``faults_injected``, ``fault_releases``...).
    memory_budget : int, optional
        Most memory [bytes] the run may need (default :func:`default_memory_budget`). A
        large run is first estimated (:func:`estimate_run_bytes`); beyond the budget it is
        refused with a :class:`ResourceLimitError` before anything big is allocated. The
        estimate counts the in-memory log of ``keep_log`` only, not what ``writers`` keep.
    writers : sequence of LogWriter, optional
        Writers (:mod:`sharewalk.sim.writers`: ``begin``, ``write(row)``, ``end``) that
        receive every logged row, whatever ``keep_log``; e.g.
        :class:`~sharewalk.sim.writers.NpzWriter` streams the log to disk.
    crowd : Crowd, optional
        Moving people (:class:`~sharewalk.people.Crowd`: scripted, replayed or reacting;
        walker ``i`` is group ``i`` of one walker, so a replayed recording gives each
        walker its own window). Controllers see them in ``Observation.people``
        (``(B, P, 4)``); users do not. The metrics add ``min_pedestrian_distance_m``
        (footprint centre to a person's centre), ``pedestrian_collisions`` (walker-person
        pairs closer than the footprint radius plus ``settings.person_radius``) and
        ``pedestrian_encounters`` (pairs within 3 m); ``result.info["people"]`` holds the
        logged ``(T, B, P)`` arrays ``x``, ``y``, ``vx``, ``vy`` (float32, with the log: 16
        bytes per walker, person and logged row).
    replanner : Replanner, optional
        Re-plans the path around the predicted people (§3.3,
        :class:`~sharewalk.planning.reactive.ReactiveReplanner`; needs ``crowd`` and one
        walker: each walker's path becomes its own). Called at every step before the
        static frame; a new path is handed to the strategy (``replanner.retarget``) and
        followed from then on; ``result.path`` is the last one. While it asks the walker to
        wait (``replanner.waiting``), a walker that can stop its user
        (``walker.hold_command``: the diff-drive motors) is held, its strategy's command
        replaced. Its metrics (``replans``, ``added_length_m``, ``waits``) join the run's,
        with ``wait_time_s`` (held; ``None`` for a walker that cannot hold), its ``info()``
        the result's info.
    keep_log : bool
        Keep the log in memory as ``result.log`` (default), one row every
        :meth:`SimSettings.log_interval` steps. With ``False`` no log is kept
        (``result.log`` is ``{}``; ``result.has_log`` is false): memory is ``O(B)``
        whatever the duration. The metrics are the same either way: they accumulate at
        every step.

    Raises
    ------
    ResourceLimitError
        The run would need more memory than ``memory_budget``.
    """
    settings = settings or SimSettings()
    pose = np.asarray(pose, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(pose)):
        raise ValueError("initial poses must be finite")
    kernels.activate()  # a run is many steps: the compiled kernels (backend auto) pay off
    if replanner is not None and (len(pose) != 1 or crowd is None):
        raise ValueError("re-planning gives a walker its own path around the people it predicts: simulate one walker "
                         "(batch 1) with a crowd")
    kwargs = dict(seed=seed, world=world, monitor_approach_gain=monitor_approach_gain, walker_offset=walker_offset,
                  estimator=estimator, devices=devices, progress=progress, info=info, faults=faults,
                  writers=tuple(writers or ()), keep_log=bool(keep_log), crowd=crowd, replanner=replanner)
    budget = default_memory_budget() if memory_budget is None else int(memory_budget)
    if _lower_bound_bytes(settings, len(pose), keep_log) > min(PROBE_THRESHOLD_BYTES, budget / 4):
        need = estimate_run_bytes(path, walker, user, controller, pose, settings, world=world, estimator=estimator,
                                  keep_log=keep_log)
        if need.total > budget:
            raise ResourceLimitError(need, budget, len(pose), settings)
    return _simulate(path, walker, user, controller, pose, settings, **kwargs)


def _simulate(path: Path, walker: Walker, user: Any, controller: Controller, pose: FloatArray,
              settings: SimSettings, *, seed: int | np.random.SeedSequence, world: World | None,
              monitor_approach_gain: float, walker_offset: int, estimator: Any,
              devices: dict[str, Any] | None, progress: Callable[[float], None] | None,
              info: dict[str, Any] | None, faults: FaultParams | None = None,
              writers: tuple[LogWriter, ...] = (), keep_log: bool = True, crowd: Any = None,
              replanner: Any = None) -> Result:
    """The loop of :func:`simulate_walkers`, without the memory check."""
    batch = len(pose)
    injector = FaultInjector(faults, batch, seed, walker_offset) if faults is not None and faults.any else None
    dt = settings.dt
    state = walker.init(pose, seed=seed, walker_offset=walker_offset)
    monitor = TanhApproach(k=monitor_approach_gain)

    actuated: FloatArray | None = None  # the drives' feedback: motors on during the last step
    zeros = np.zeros(batch)
    obs0 = walker.observe(state, 0.0, zeros, zeros)
    user_state = user.init(batch, seed, obs0, walker_offset=walker_offset)
    est_state = None if estimator is None else estimator.init(batch, pose, seed, walker_offset)
    est_stats = None if estimator is None else EstimationStatistics(batch)  # the estimate against the truth
    # the estimator's events (the EKF's landmark readings): each walker's latest since the last logged row
    no_events = {} if estimator is None else estimator.no_events(batch)
    events, events_new = no_events, False
    ctrl_state = controller.init(batch, obs0 if estimator is None else estimator.observe(est_state, 0.0, zeros, zeros))
    delay: deque[Command] = deque()
    names = (*controller.actuators, *controller.cues)
    passive = Command.passive(batch, names)
    if devices is None:  # motors inside the plant model are not separate devices
        devices = simulated_devices(tuple(n for n in names if n not in walker.motor_commands), batch)
    counters = {name: DeviceCounter(batch, device_metric_names(name)) for name in devices}
    step_classes = step_metric_classes()
    accumulators = [step_classes[n](batch, walker, path) for n in controller.step_metrics]
    steps_run = np.zeros(batch, dtype=np.int64)
    cue_names = tuple(controller.cues)
    cues: dict[str, FloatArray] = {}

    active = np.ones(batch, dtype=bool)
    completed = np.zeros(batch, dtype=bool)
    collided = np.zeros(batch, dtype=bool)
    min_clearance = np.full(batch, np.inf)
    v_meas = zeros.copy()
    omega_meas = zeros.copy()
    # the metrics' statistics accumulate at every step, whatever the log's rate
    stats = LogStatistics(batch)
    log = MemoryWriter(dtype=settings.log_precision) if keep_log else None
    sinks = (*((log,) if log is not None else ()), *writers)
    every = settings.log_interval(batch)
    for w in sinks:
        w.begin(batch, settings.steps // every + 1, every)
    report_every = max(1, settings.steps // 100)

    # moving people (walker i is group i of one walker) and the re-planner around them
    crowd_state = crowd.init(batch) if crowd is not None else None
    people = crowd.observe(crowd_state) if crowd is not None else None  # (B, P, 4)
    pair_min = np.full((batch, crowd.size), np.inf) if crowd is not None else None
    people_log: list[FloatArray] = []
    rp_state = replanner.init(crowd.size) if replanner is not None else None
    hold = walker.hold_command(batch) if replanner is not None else None  # how the walker waits, if it can
    held_steps = 0

    proj = path.project(state.x, state.y)
    stop_at_end = settings.stop_at_path_end
    end_s = path.length - 1e-9
    active_f = active.astype(float)  # the "active" column, rebuilt when a walker stops
    n_active = batch
    steps_all = 0  # steps every walker was active (added to steps_run at the end)
    for k in range(settings.steps):
        t = k * dt
        if rp_state is not None and active[0]:  # re-planning around the predicted people (one walker)
            s_frame = ctrl_state.s if isinstance(ctrl_state, FrameCarrying) else proj.s
            rp_state, new_path = replanner.step(rp_state, t, (float(state.x[0]), float(state.y[0]),
                                                              float(state.theta[0])), float(v_meas[0]),
                                                float(np.asarray(s_frame)[0]), people[0], path)
            if new_path is not None:
                controller, ctrl_state = replanner.retarget(controller, ctrl_state, path, new_path)
                path = new_path
                proj = path.project(state.x, state.y)
                end_s = path.length - 1e-9
        # the static frame, tracked continuously; a global search now and then lets it jump
        # to a truly closer branch of the path (never to an equally close one)
        # = path.project_near(state.x, state.y, proj.s), with the logged errors theta~, e_theta
        *rows, theta_tilde, e_theta = static_frame(*path.arrays, *as_batch(
            state.x, state.y, state.theta, proj.s, proj.x_d, proj.y_d, proj.theta_d, proj.curvature), monitor.k)
        proj = Projection(*rows)
        if k % settings.global_projection_every == 0:
            glob = path.project(state.x, state.y)
            jump = glob.distance < proj.distance - settings.JUMP_MARGIN
            if jump.any():
                proj = type(proj)(*(np.where(jump, g, p) for g, p in zip(glob, proj, strict=True)))
                theta_tilde, e_theta = monitor_errors(*as_batch(state.theta, proj.theta_d, proj.l_y), monitor.k)
        clearance = world.clearance(walker.geometry, state) if world is not None else None
        if stop_at_end:
            # past the normal line at the path end, the trial is over; it counts as completed
            # when the walker is within goal_tolerance of the end
            finished = proj.s >= end_s
            if finished.any():
                finished &= active
                completed |= finished & (proj.distance <= settings.goal_tolerance)
                active &= ~finished
                active_f = active.astype(float)
                n_active = int(np.count_nonzero(active))
        if clearance is not None:
            min_clearance = np.where(active, np.minimum(min_clearance, clearance), min_clearance)
            hit = active & (clearance <= 0.0)
            collided |= hit
            if settings.stop_on_collision and hit.any():
                active &= ~hit
                active_f = active.astype(float)
                n_active = int(np.count_nonzero(active))
        if not n_active:
            break

        if people is not None:  # the walkers' closest approach to every person (centre to centre)
            cx, cy = walker.geometry.footprint_centre(state)
            d = np.hypot(people[:, :, 0] - cx[:, None], people[:, :, 1] - cy[:, None])
            pair_min = np.where(active[:, None], np.fmin(pair_min, d), pair_min)
        obs_true = walker.observe(state, t, v_meas, omega_meas, actuated)
        user_state, intent = user.step(user_state, obs_true, dt, cues)
        intent = intent.masked(active)
        if est_state is None:
            obs_ctrl = obs_true
        else:
            obs_ctrl = estimator.observe(est_state, t, v_meas, omega_meas)
            est_stats.update(active, state.x, state.y, state.theta, obs_ctrl.x, obs_ctrl.y, obs_ctrl.theta,
                             obs_ctrl.covariance)
            obs_ctrl = obs_ctrl._replace(phi=obs_true.phi, phi_rate=obs_true.phi_rate, actuated=actuated)
        if injector is not None:
            obs_ctrl = injector.observe(t, obs_ctrl, active, dt)
        if people is not None:
            obs_ctrl = obs_ctrl._replace(people=people)
        ctrl_state, command = controller.step(ctrl_state, obs_ctrl, dt)
        applied = command
        if settings.delay_steps:
            delay.append(command)
            applied = delay.popleft() if len(delay) > settings.delay_steps else passive
            if cue_names:  # the actuation delay is the walker's (brakes); cues have their device lag
                applied = dataclasses.replace(applied, actuators={
                    **applied.actuators, **{n: command.actuators[n] for n in cue_names if n in command.actuators}})
        if devices:
            for name, device in devices.items():
                device.command(applied.actuators.get(name, 0.0), t)
            applied = dataclasses.replace(applied, actuators={**applied.actuators,
                                                              **{n: d.state for n, d in devices.items()}})
            for name, counter in counters.items():
                counter.update(applied.actuators[name], active)
        if hold is not None and active[0] and replanner.waiting(rp_state):  # no safe detour: the walker waits
            applied = hold
            held_steps += 1
        if injector is not None:
            applied = injector.actuate(t, command, applied, active, dt)
        if n_active == batch:  # (the common case: one scalar add, not a masked one)
            steps_all += 1
        else:
            steps_run += active
        if n_active < batch:  # a walker that stopped is released: its motors do nothing more
            applied = dataclasses.replace(applied, authority=np.where(active, applied.authority, 0.0),
                                          actuators={k: np.where(active, v, 0.0) for k, v in applied.actuators.items()})
        new_state, motion = walker.step(state, intent, applied, dt)
        for acc in accumulators:
            acc.update(active, command, applied, motion, intent, proj.s)
        stats.update(active_f, proj.distance, e_theta, applied.authority)

        if sinks and k % every == 0:
            row = {
                "t": np.full(batch, t), "x": state.x, "y": state.y, "theta": state.theta,
                "v": motion.v, "omega": motion.omega, "s": proj.s, "l_y": proj.l_y,
                "distance": proj.distance, "theta_tilde": theta_tilde, "e_theta": e_theta,
                "authority": applied.authority, "active": active_f,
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
                    row["est.P_xx"] = obs_ctrl.covariance[:, 0, 0]
                    row["est.P_xy"] = obs_ctrl.covariance[:, 0, 1]
                    row["est.P_yy"] = obs_ctrl.covariance[:, 1, 1]
                    row["est.P_xtheta"] = obs_ctrl.covariance[:, 0, 2]
                    row["est.P_ytheta"] = obs_ctrl.covariance[:, 1, 2]
                    row["est.P_thetatheta"] = obs_ctrl.covariance[:, 2, 2]
                row.update(events)
            for w in sinks:
                w.write(row)
            if people is not None and keep_log:  # (float32: mm at 100 km; the log of many walkers stays small)
                people_log.append(people.astype(np.float32))
            if events_new:
                events, events_new = no_events, False
        if est_state is not None:  # the true pose after the step, for simulated absolute sensors (landmarks)
            est_state = estimator.step(est_state, motion, dt, truth=(new_state.x, new_state.y, new_state.theta))
            if no_events:
                made, now = estimator.events(est_state)
                if made.any():
                    events = {k: np.where(made, now[k], v) for k, v in events.items()}
                    events_new = True
        cues = applied.actuators  # what the devices do now, felt by the user next step
        if crowd is not None:  # the people move (reactive ones see the walkers' footprint centres)
            crowd_state = crowd.step(crowd_state, t, dt, np.column_stack(walker.geometry.footprint_centre(new_state)), 1)
            people = crowd.observe(crowd_state)
        state = new_state
        actuated = motion.actuated
        v_meas = motion.v if motion.v_meas is None else motion.v_meas
        omega_meas = motion.omega if motion.omega_meas is None else motion.omega_meas
        if progress is not None and k % report_every == 0:
            progress(k / settings.steps)
    else:
        proj = path.track(state.x, state.y, proj)
        if settings.stop_at_path_end:
            completed |= active & (proj.s >= path.length - 1e-9) & (proj.distance <= settings.goal_tolerance)
    if progress is not None:
        progress(1.0)

    steps_run += steps_all
    for w in sinks:
        w.end()
    arrays = log.arrays() if log is not None else {}
    meta = dict(info or {})
    meta.setdefault("thresholds", dict(controller.plot_thresholds))
    meta.setdefault("plots", tuple(walker.plots))
    meta["devices"] = devices
    meta["effective_delay_s"] = settings.delay_steps * dt
    if estimator is not None:  # e.g. the EKF's landmark set, for the figures
        for key, value in estimator.info().items():
            meta.setdefault(key, value)
    if crowd is not None and people_log:
        kept = np.stack(people_log)  # (T, B, P, 4)
        meta["people"] = {"x": kept[..., 0], "y": kept[..., 1], "vx": kept[..., 2], "vy": kept[..., 3],
                          "radius_m": settings.person_radius}
    if replanner is not None:
        meta.update(replanner.info(rp_state))
    metrics, per_walker = compute_metrics(stats, path_length=path.length, dt=dt,
                                          completed=completed, collided=collided,
                                          min_clearance=min_clearance if world is not None else None,
                                          devices=counters, steps=steps_run, step_dt=dt,
                                          step_metrics=accumulators)
    if pair_min is not None:
        metrics.update(pedestrian_pair_metrics(pair_min, walker.geometry.footprint_radius + settings.person_radius))
        for i, m in enumerate(per_walker):
            m.update(pedestrian_pair_metrics(pair_min[i:i + 1], walker.geometry.footprint_radius
                                             + settings.person_radius))
    if replanner is not None:
        waited = {**replanner.metrics(rp_state), "wait_time_s": held_steps * dt if hold is not None else None}
        metrics.update(waited)
        per_walker[0].update(waited)
    if injector is not None:
        metrics.update(injector.metrics())
        for i, m in enumerate(per_walker):
            m.update(injector.walker_metrics(i))
    if est_stats is not None:
        est_stats.set_counts(estimator.walker_counts(est_state))  # an estimator's own counts (EKF readings)
        metrics.update(est_stats.metrics())
        for i, m in enumerate(per_walker):
            m.update(est_stats.walker_metrics(i))
    return Result(log=arrays, metrics=metrics, per_walker=per_walker, path=path, world=world,
                  settings=settings, info=meta)


ArrayLike2D = Sequence[Sequence[float]] | NDArray[np.float64]


def pedestrian_pair_metrics(pair_min: FloatArray, contact_m: float) -> dict[str, Any]:
    """From each walker-person pair's closest approach ``(B, P)`` [m] (centre to centre;
    inf: never both there): ``min_pedestrian_distance_m`` (None without anybody),
    ``pedestrian_collisions`` (pairs closer than ``contact_m``) and
    ``pedestrian_encounters`` (pairs within :data:`~sharewalk.people.ENCOUNTER_M`)."""
    seen = np.isfinite(pair_min)
    return {"min_pedestrian_distance_m": float(pair_min[seen].min()) if seen.any() else None,
            "pedestrian_collisions": int((seen & (pair_min < contact_m)).sum()),
            "pedestrian_encounters": int((seen & (pair_min < ENCOUNTER_M)).sum())}


def monitor_errors_reference(theta: FloatArray, theta_d: FloatArray, l_y: FloatArray, k: float) -> tuple[FloatArray, ...]:
    """The logged static-frame errors: ``theta~ = theta - theta_d`` and ``e_theta = theta~ -
    delta(l_y)`` with ``delta = -pi/2 tanh(k l_y)`` (4.10), both wrapped (§2.2.5)."""
    theta_tilde = angle_diff(theta, theta_d)
    return theta_tilde, angle_diff(theta_tilde, TanhApproach(k=k).delta(l_y))


@jitable
def _monitor_point(theta: float, theta_d: float, l_y: float, k: float) -> tuple[float, float]:
    theta_tilde = sampled.wrap(theta - theta_d)
    return theta_tilde, sampled.wrap(theta_tilde - (-0.5 * math.pi * math.tanh(k * l_y)))


def _monitor_example() -> tuple[object, ...]:
    return np.array([0.1, 3.0]), np.array([-3.0, 0.2]), np.array([0.3, -2.0]), 0.5


@kernel("sim.monitor_errors", monitor_errors_reference, example=_monitor_example, parallel=True)
def monitor_errors(theta: FloatArray, theta_d: FloatArray, l_y: FloatArray, k: float) -> FloatArray:
    n = len(theta)
    out = np.empty((2, n))
    for j in prange(n):
        out[0, j], out[1, j] = _monitor_point(theta[j], theta_d[j], l_y[j], k)
    return out


def static_frame_reference(s_samples: FloatArray, table: FloatArray, last: int, length: float, spacing: float,
                           x: FloatArray, y: FloatArray, theta: FloatArray, s: FloatArray, x_d: FloatArray,
                           y_d: FloatArray, theta_d: FloatArray, curvature: FloatArray, k: float) -> tuple[FloatArray, ...]:
    """The loop's static frame at one step: the rows of :meth:`Path.track` from the previous
    projection ``(s, x_d, y_d, theta_d, curvature)``, then :func:`monitor_errors_reference`
    at the new one (``theta~``, ``e_theta``): ten rows."""
    rows = sampled.track_reference(s_samples, table, last, length, spacing, x, y, s, x_d, y_d, theta_d, curvature,
                                   STATIC_NEWTON_STEPS)
    return (*rows, *monitor_errors_reference(theta, rows[6], rows[1], k))


def _static_frame_example() -> tuple[object, ...]:
    args = sampled._track_example()
    return (*args[:5], args[5], args[6], np.array([0.3, -2.0]), *args[7:12], 0.5)


@kernel("sim.static_frame", static_frame_reference, example=_static_frame_example, parallel=True, batch_arg=5)
def static_frame(s_samples: FloatArray, table: FloatArray, last: int, length: float, spacing: float, x: FloatArray,
                 y: FloatArray, theta: FloatArray, s: FloatArray, x_d: FloatArray, y_d: FloatArray,
                 theta_d: FloatArray, curvature: FloatArray, k: float) -> FloatArray:
    n = len(x)
    out = np.empty((10, n))
    for j in prange(n):
        (out[0, j], out[1, j], out[2, j], out[3, j], out[4, j], out[5, j], out[6, j],
         out[7, j]) = sampled.near_point_from(s_samples, table, last, length, spacing, x[j], y[j], s[j], x_d[j],
                                              y_d[j], theta_d[j], curvature[j], STATIC_NEWTON_STEPS)
        out[8, j], out[9, j] = _monitor_point(theta[j], out[6, j], out[1, j], k)
    return out


#: Newton steps of the loop's static-frame tracking (those of :meth:`Path.project_near`).
STATIC_NEWTON_STEPS = 2

# ---------------------------------------------------------------- memory
#: Share of the machine's available memory (``MemAvailable``) a run may plan to use.
MEMORY_SHARE = 0.6
#: Memory budget where the available memory cannot be read [bytes].
FALLBACK_MEMORY_BUDGET = 8 * 1024**3
#: Runs whose plain lower bound of memory passes this [bytes], or a quarter of the
#: budget, are estimated by probing.
PROBE_THRESHOLD_BYTES = 256 * 1024**2
#: Fewest bytes one walker needs per step (pose, speeds, a few states and their
#: temporaries); the lower bound that decides whether to probe.
_MIN_WALKER_BYTES = 40 * 8
#: Batch sizes of the probe runs: a warm-up (lazy imports and caches), then two whose
#: difference removes the fixed costs.
_PROBE_BATCHES = (16, 128, 1024)
_PROBE_STEPS = 3


def default_memory_budget() -> int:
    """:data:`MEMORY_SHARE` of the memory the system reports available, in bytes
    (:data:`FALLBACK_MEMORY_BUDGET` where ``/proc/meminfo`` cannot be read)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(int(line.split()[1]) * 1024 * MEMORY_SHARE)
    except (OSError, ValueError, IndexError):
        pass
    return FALLBACK_MEMORY_BUDGET


@dataclass(frozen=True)
class MemoryEstimate:
    """Memory [bytes] a run needs: ``log`` (the logged columns over the run, kept in
    memory; 0 for a run with ``keep_log=False``) and ``work`` (states, per-step
    temporaries and the metrics' accumulators of the batch); ``columns`` is the number
    of logged columns kept in memory (0 without a log) and ``per_walker`` the working
    bytes of one walker."""

    log: int
    work: int
    columns: int
    per_walker: float

    @property
    def total(self) -> int:
        return self.log + self.work


class ResourceLimitError(ValueError):
    """A run needs more memory than its budget. ``key`` names the setting to change
    (``"batch"`` when the working arrays alone are too big, else ``"duration"``: the log)."""

    def __init__(self, need: MemoryEstimate, budget: int, batch: int, settings: SimSettings) -> None:
        self.need, self.budget = need, budget
        gib = 1024**3
        if need.work > budget:
            self.key = "batch"
            msg = (f"{batch} walkers need about {need.work / gib:.2f} GiB of working arrays "
                   f"({need.per_walker / 1024:.1f} KiB each), more than the {budget / gib:.1f} GiB available "
                   f"to a run: lower batch (at most about {int(budget // max(need.per_walker, 1.0)):,})")
        else:
            self.key = "duration"
            msg = (f"the log of {batch} walker(s) over {settings.duration:g} s at dt = {settings.dt:g} s "
                   f"({need.columns} columns, one step in {settings.log_every}) would take {need.log / gib:.2f} GiB "
                   f"and the run {need.total / gib:.2f} GiB, more than the {budget / gib:.1f} GiB available to "
                   f"a run: shorten duration, raise log_every or lower batch")
        super().__init__(msg)


def _lower_bound_bytes(settings: SimSettings, batch: int, keep_log: bool = True) -> int:
    log = settings.log_bytes(batch, columns=len(LOG_COLUMNS)) if keep_log else 0
    return log + batch * _MIN_WALKER_BYTES


def estimate_run_bytes(path: Path, walker: Walker, user: Any, controller: Controller, pose: ArrayLike2D,
                       settings: SimSettings, *, world: World | None = None, estimator: Any = None,
                       keep_log: bool = True) -> MemoryEstimate:
    """Estimate the memory of a run from two short probe runs of the same parts.

    The probes simulate :data:`_PROBE_STEPS` steps of small batches (copies of the first
    pose, fresh simulated devices) under ``tracemalloc``: after a warm-up run, the
    difference of the peaks of two batch sizes per walker is the working memory of one
    walker (states, random streams, log rows and every temporary of a step), and the
    probe's log gives the real number of columns. The log is counted only when the run
    keeps it in memory (``keep_log``, as :func:`simulate_walkers`); the probes of a run
    without it run without it too (its metrics' accumulators are working memory).
    """
    import tracemalloc

    pose = np.asarray(pose, dtype=float).reshape(-1, 3)
    batch = len(pose)
    probe_settings = dataclasses.replace(settings, duration=_PROBE_STEPS * settings.dt, log_every=1)
    peaks = []
    columns = len(LOG_COLUMNS) if keep_log else 0
    was_tracing = tracemalloc.is_tracing()
    if not was_tracing:
        tracemalloc.start()
    try:
        for b in _PROBE_BATCHES:
            tracemalloc.reset_peak()
            base, _ = tracemalloc.get_traced_memory()
            res = _simulate(path, walker, user, controller, np.tile(pose[0], (b, 1)), probe_settings, seed=0,
                            world=world, monitor_approach_gain=DEFAULT_APPROACH_GAIN, walker_offset=0,
                            estimator=estimator, devices=None, progress=None, info=None, keep_log=keep_log)
            peaks.append(tracemalloc.get_traced_memory()[1] - base)
            columns = max(columns, len(res.log))
            del res
    finally:
        if not was_tracing:
            tracemalloc.stop()
    per_walker = max((peaks[2] - peaks[1]) / (_PROBE_BATCHES[2] - _PROBE_BATCHES[1]), float(_MIN_WALKER_BYTES))
    log = settings.log_bytes(batch, columns=columns) if keep_log else 0
    return MemoryEstimate(log=int(log), work=int(per_walker * batch), columns=columns, per_walker=per_walker)
