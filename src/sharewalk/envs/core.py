"""The batched core of the Gymnasium environments: B walkers of one scenario, each in its
own episode, stepped together by one numpy step.

The agent takes the place of the strategy: at every step it gives the robot's command for
the scenario's walker, and the core runs what :func:`sharewalk.sim.simulate_walkers` runs
around a controller (the simulated user, who feels the bracelets; the plant; the static
Frenet frame of the true pose; clearance, collisions and arrival), with the same parts
and the same stop rules. Each walker has its own clock, seeds and statistics, so any
walker can start a new episode while the others go on, and walker ``i`` of a batch is
exactly a single environment reset with the same seed (:mod:`sharewalk.envs.rows`).

Actions, by what the walker can do (its :class:`~sharewalk.contract.WalkerPlant`
attributes, never its name):

* walkers that impose an angular velocity (``unicycle``, ``diff_drive``): ``[a, u]``, the
  robot's share of the authority ``a`` in [0, 1] (the blend ``omega = a omega_robot + (1 -
  a) omega_user`` of the plant) and the turning rate it asks for, ``omega_robot = u
  omega_max`` with ``u`` in [-1, 1] (a normalized action, as learning libraries prefer);
* walkers with rear brakes (``braked``): ``[brake, bracelet]``, each 0, 1 or 2 for -1, 0,
  +1: the brake command of (5.1) (-1 block the right wheel, +1 the left) and the bracelet
  cue of §5.4 (+1 left, "turn left"; -1 right), felt after the bracelets' lag of §3.1. The
  robot holds the authority while a brake acts, as in the braking guidance.

A non-finite or out-of-range action releases the walker for that step (authority 0,
brakes and bracelets off) and is counted (``info["invalid_action"]``): nothing
non-finite reaches an actuator.

Observation (float32, :data:`OBSERVATION_FIELDS`): the Frenet errors ``l_y`` [m],
``e_theta`` and ``theta_tilde`` [rad] of the static frame (§2.2, (4.10)), the measured
``v`` [m/s] and ``omega`` [rad/s], the path curvature at the closest point [1/m], the
progress ``s / L``, the clearance to the obstacles [m] (at most ``clearance_cap``), the
robot's authority in the last step, the brake and bracelet states (-1, 0, +1) and the
time ``t / duration``.

Reward (:class:`RewardParams`), at every plant step of length ``dt``::

    r = -dt (w_l |l_y| + w_a a) - w_h [hand-over] - w_c [collision] + w_g [arrival]

from the thesis's metrics: the accuracy ``mean |l_y|`` (Tables 5.1 and 5.3, Fig 6.5), the
robot's share of the authority (the robot acts "only as much as needed": §1, §6.8), the
user-to-robot hand-overs (``interventions``, the braking actions of Table 5.1), the
contacts with obstacles (Table 5.3) and reaching the goal (``completed``). Its integral
over an episode is ``-(mean |l_y| + w_a mean a) T - w_h interventions - ...``: the
episode's metrics, in ``info["episode"]`` at its end, are those of the simulator.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import kernels
from .._params import param, validate
from ..contract import Command
from ..devices import BRACELET_LAG_S
from ..geometry.path import Projection
from ..kernels import as_batch
from ..sim.loop import monitor_errors, static_frame
from ..sim.scenario import Scenario
from .rows import replace_rows, stack_rows

FloatArray = NDArray[np.float64]

#: Names of the observation's components, in order (units in the module docstring).
OBSERVATION_FIELDS = ("l_y", "e_theta", "theta_tilde", "v", "omega", "curvature", "progress", "clearance",
                      "authority", "brake", "bracelet", "time")

#: Bounds of the observation's components (``clearance`` up to ``clearance_cap``): the
#: observation is clipped to them, so a walker far off its path sees the bound.
OBSERVATION_BOUNDS = {"l_y": (-100.0, 100.0), "e_theta": (-math.pi, math.pi), "theta_tilde": (-math.pi, math.pi),
                      "v": (-5.0, 5.0), "omega": (-10.0, 10.0), "curvature": (-100.0, 100.0), "progress": (0.0, 1.0),
                      "clearance": (-5.0, None), "authority": (0.0, 1.0), "brake": (-1.0, 1.0),
                      "bracelet": (-1.0, 1.0), "time": (0.0, 1.0)}


def observation_bounds(clearance_cap: float) -> tuple[list[float], list[float]]:
    """Lower and upper bounds of the observation, in the order of :data:`OBSERVATION_FIELDS`."""
    bounds = [OBSERVATION_BOUNDS[n] for n in OBSERVATION_FIELDS]
    return [lo for lo, _ in bounds], [clearance_cap if hi is None else hi for _, hi in bounds]


#: The two kinds of action (module docstring).
OMEGA_ACTIONS, BRAKE_ACTIONS = "omega", "brake"


@dataclass(frozen=True, kw_only=True)
class RewardParams:
    """Weights of the reward (module docstring); each term is a metric of the thesis."""

    lateral_weight: float = param(1.0, unit="1/(m s)", symbol="w_l",
                                  source="accuracy: mean |l_y| (Tables 5.1, 5.3, Fig 6.5); weight chosen",
                                  doc="cost of the lateral error |l_y| per second", ge=0.0, le=1e3)
    authority_weight: float = param(0.2, unit="1/s", symbol="w_a",
                                    source="the robot's share of the authority (§1, §6.8); weight chosen",
                                    doc="cost of the robot's authority a per second", ge=0.0, le=1e3)
    handover_weight: float = param(0.05, unit="", symbol="w_h",
                                   source="interventions, the braking actions of Table 5.1; weight chosen",
                                   doc="cost of each user-to-robot hand-over", ge=0.0, le=1e3)
    collision_penalty: float = param(10.0, unit="", symbol="w_c", source="contacts (Table 5.3); chosen",
                                     doc="cost of a collision with an obstacle", ge=0.0, le=1e6)
    goal_bonus: float = param(10.0, unit="", symbol="w_g", source="completed runs; chosen",
                              doc="reward for reaching the end of the path within sim.goal_tolerance_m",
                              ge=0.0, le=1e6)


@dataclass(frozen=True, kw_only=True)
class EnvParams:
    """The environment's own settings (``[env]`` of a scenario file)."""

    frame_skip: int = param(1, unit="", symbol="", source="chosen",
                            doc="plant steps of sim.dt_s per action (1: the thesis's 7 ms control period; "
                                "10: the agent acts every 70 ms, its command held)", ge=1, le=10_000)
    omega_max: float = param(1.5, unit="rad/s", symbol="", source="chosen (about 86 deg/s)",
                             doc="largest turning rate the agent may ask for (walkers that impose omega)",
                             gt=0.0, le=10.0)
    clearance_cap: float = param(5.0, unit="m", symbol="", source="chosen",
                                 doc="observed clearance beyond this (and without obstacles) is this", gt=0.0,
                                 le=1e3)
    reward: RewardParams = field(default_factory=RewardParams)

    def __post_init__(self) -> None:
        validate(self)


class EnvConfigError(ValueError):
    """A scenario the environment cannot run; ``key`` names the scenario key."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(f"{key}: {message}")
        self.key = key


def action_kind(scenario: Scenario) -> str:
    """:data:`OMEGA_ACTIONS` or :data:`BRAKE_ACTIONS` for the scenario's walker (module
    docstring); an :class:`EnvConfigError` for what the environment does not run."""
    walker = scenario.walker
    if walker.has_steering_column:
        raise EnvConfigError("vehicle.model", f"{walker.name!r}: walkers with a steering column take steering-motor "
                             "commands, which SharedControl-v0 does not offer; expected unicycle, diff_drive or braked")
    if scenario.estimator is not None:
        raise EnvConfigError("localization.model", "the environment observes the true pose; expected \"truth\"")
    if scenario.faults is not None and scenario.faults.any:
        raise EnvConfigError("faults", "fault injection is not available in the environment; remove [faults]")
    if walker.imposes_omega:
        return OMEGA_ACTIONS
    if "brake" in walker.actuators:
        return BRAKE_ACTIONS
    raise EnvConfigError("vehicle.model", f"{walker.name!r} neither imposes a turning rate nor has brakes")


@dataclass
class _Walkers:
    """The per-walker arrays of the core (batch-first)."""

    plant: Any
    user: Any
    t: FloatArray
    steps: NDArray[np.int64]
    v: FloatArray
    omega: FloatArray
    actuated: FloatArray
    proj: Projection
    theta_tilde: FloatArray
    e_theta: FloatArray
    clearance: FloatArray
    authority: FloatArray
    brake: FloatArray
    bracelet: FloatArray  # the bracelets' state: what the user feels
    cue_history: FloatArray  # (B, lag steps): bracelet commands in flight, a ring per walker
    cue_slot: NDArray[np.int64]  # each walker's position in its ring
    command_history: FloatArray  # (B, delay steps, 3): authority, omega, brake in flight (actuation delay)
    command_slot: NDArray[np.int64]
    # episode statistics
    sum_abs_l_y: FloatArray
    sum_authority: FloatArray
    robot_steps: NDArray[np.int64]
    handovers: NDArray[np.int64]
    min_clearance: FloatArray
    collided: NDArray[np.bool_]
    completed: NDArray[np.bool_]
    done: NDArray[np.bool_]
    invalid_actions: NDArray[np.int64]


def _through_ring(history: FloatArray, slot: NDArray[np.int64], rows: NDArray[np.intp], values: FloatArray
                  ) -> FloatArray:
    """What walkers ``rows`` sent one ring length ago (their ring of ``history``: ``(B, L,
    ...)``, position ``slot``), storing ``values`` in its place and moving on."""
    at = slot[rows]
    out = history[rows, at].copy()
    history[rows, at] = values
    slot[rows] = (at + 1) % history.shape[1]
    return out


class SharedControlCore:
    """``batch`` walkers of ``scenario`` driven by an agent (module docstring).

    ``reset(rows, seeds)`` starts new episodes for some walkers (each from its own seed);
    ``step(action)`` advances every walker not done by ``frame_skip`` plant steps and
    returns ``(observation, reward, terminated, truncated, info)`` as ``(B, ...)`` arrays.
    """

    def __init__(self, scenario: Scenario, batch: int = 1, params: EnvParams | None = None) -> None:
        if batch < 1:
            raise ValueError("batch: expected at least one walker")
        kernels.activate()  # an episode is many steps: the compiled kernels pay off (as in the simulator)
        self.scenario = scenario
        self.batch = int(batch)
        self.params = params or EnvParams()
        self.kind = action_kind(scenario)
        self.dt = scenario.settings.dt
        self.max_steps = scenario.settings.steps
        self.lag_steps = max(1, math.ceil((BRACELET_LAG_S - 1e-12) / self.dt))
        #: The actuation delay in steps (``[sim] actuation_delay_s``): commands act that many
        #: steps later, the walker passive before; the bracelets have their own lag instead.
        self.delay_steps = scenario.settings.delay_steps
        self._w: _Walkers | None = None
        #: The action that leaves the walker alone: authority 0 (or brakes and bracelets off).
        self._bounds = tuple(np.array(b) for b in observation_bounds(self.params.clearance_cap))
        self._idle = np.array([1.0, 1.0]) if self.kind == BRAKE_ACTIONS else np.zeros(2)

    # ------------------------------------------------------------ episodes
    def _fresh(self, seeds: list[int]) -> _Walkers:
        """New walkers, one per seed: each made as a batch of one, then stacked."""
        sc = self.scenario
        n = len(seeds)
        pose = np.asarray(sc.pose, dtype=float).reshape(1, 3)
        one_t, one_z = np.zeros(1), np.zeros(1)
        plants, users = [], []
        for seed in seeds:
            ps = sc.walker.init(pose, seed=int(seed), walker_offset=0)
            users.append(sc.user.init(1, int(seed), sc.walker.observe(ps, one_t, one_z, one_z), walker_offset=0))
            plants.append(ps)
        plant, user = stack_rows(plants), stack_rows(users)
        proj = sc.path.project(plant.x, plant.y)
        theta_tilde, e_theta = monitor_errors(*as_batch(plant.theta, proj.theta_d, proj.l_y),
                                              sc.monitor_approach_gain)
        clearance = self._clearance(plant, n)
        def z() -> FloatArray:
            return np.zeros(n)

        def zi() -> NDArray[np.int64]:
            return np.zeros(n, dtype=np.int64)

        def no() -> NDArray[np.bool_]:
            return np.zeros(n, dtype=bool)

        return _Walkers(plant=plant, user=user, t=z(), steps=zi(), v=z(), omega=z(), actuated=z(), proj=proj,
                        theta_tilde=theta_tilde, e_theta=e_theta, clearance=clearance, authority=z(), brake=z(),
                        bracelet=z(), cue_history=np.zeros((n, self.lag_steps)), cue_slot=zi(),
                        command_history=np.zeros((n, self.delay_steps, 3)), command_slot=zi(), sum_abs_l_y=z(),
                        sum_authority=z(), robot_steps=zi(), handovers=zi(), min_clearance=clearance.copy(),
                        collided=no(), completed=no(), done=no(), invalid_actions=zi())

    def _clearance(self, plant: Any, n: int) -> FloatArray:
        world = self.scenario.world
        if world is None:
            return np.full(n, np.inf)
        return world.clearance(self.scenario.walker.geometry, plant)

    def reset(self, rows: NDArray[np.intp] | None, seeds: list[int]) -> None:
        """New episodes for walkers ``rows`` (all when ``None``), walker ``rows[i]`` from
        ``seeds[i]`` (the root seed of its user's and sensors' random streams)."""
        fresh = self._fresh(seeds)
        if rows is None or self._w is None:
            if len(seeds) != self.batch:
                raise ValueError(f"{len(seeds)} seeds for {self.batch} walkers")
            self._w = fresh
            return
        rows = np.asarray(rows, dtype=np.intp)
        w = self._w
        for f in dataclasses.fields(w):
            setattr(w, f.name, replace_rows(getattr(w, f.name), rows, getattr(fresh, f.name), self.batch))

    # ------------------------------------------------------------ commands
    def command(self, action: Any) -> tuple[Command, FloatArray, NDArray[np.bool_]]:
        """The command of an action of the batch, the bracelet commands and which actions
        were invalid (released instead)."""
        b = self.batch
        a = np.asarray(action, dtype=float).reshape(b, 2)  # (an unreadable action is an error, not a release)
        if self.kind == OMEGA_ACTIONS:
            om = self.params.omega_max
            bad = ~np.isfinite(a).all(axis=1) | (a[:, 0] < 0.0) | (a[:, 0] > 1.0) | (np.abs(a[:, 1]) > 1.0)
            auth = np.where(bad, 0.0, a[:, 0])
            omega = np.where(bad, 0.0, a[:, 1] * om)
            return Command(authority=auth, omega=omega), np.zeros(b), bad
        bad = ~np.isin(a, (0.0, 1.0, 2.0)).all(axis=1)
        brake = np.where(bad, 0.0, a[:, 0] - 1.0)
        bracelet = np.where(bad, 0.0, a[:, 1] - 1.0)
        return Command(authority=np.abs(brake), omega=np.zeros(b), actuators={"brake": brake}), bracelet, bad

    # ------------------------------------------------------------ steps
    def step(self, action: Any, hold: NDArray[np.bool_] | None = None
             ) -> tuple[FloatArray, FloatArray, NDArray[np.bool_], NDArray[np.bool_], dict]:
        """One action of every walker; walkers ``hold`` (and those whose episode is over)
        do not move: their action is ignored."""
        w = self._w
        if w is None:
            raise RuntimeError("reset the environment before stepping it")
        moving = ~w.done if hold is None else ~w.done & ~hold
        command, bracelet_cmd, bad = self.command(np.where(moving[:, None], action, self._idle))
        w.invalid_actions += bad & moving
        reward = np.zeros(self.batch)
        terminated = np.zeros(self.batch, dtype=bool)
        truncated = np.zeros(self.batch, dtype=bool)
        for _ in range(self.params.frame_skip):
            active = moving & ~w.done
            if not active.any():
                break
            reward += self._plant_step(command, bracelet_cmd, active, terminated, truncated)
        return self.observation(), reward, terminated, truncated, self.info(terminated | truncated, bad)

    def _plant_step(self, command: Command, bracelet_cmd: FloatArray, active: NDArray[np.bool_],
                    terminated: NDArray[np.bool_], truncated: NDArray[np.bool_]) -> FloatArray:
        sc, w, dt, rw = self.scenario, self._w, self.dt, self.params.reward
        # the bracelets: a command is felt lag_steps later (the device's lag, §3.1)
        felt = {"brake": w.brake, "bracelet": w.bracelet}  # the devices' state after the last step
        moving = np.flatnonzero(active)
        w.bracelet = w.bracelet.copy()
        w.bracelet[moving] = _through_ring(w.cue_history, w.cue_slot, moving, bracelet_cmd[moving])
        if self.delay_steps:  # the command of delay_steps ago acts now (passive before)
            sent = np.stack([command.authority, command.omega, command.actuators.get("brake", command.omega * 0.0)],
                            axis=1)
            due = np.zeros((self.batch, 3))
            due[moving] = _through_ring(w.command_history, w.command_slot, moving, sent[moving])
            command = Command(authority=due[:, 0], omega=due[:, 1],
                              actuators={"brake": due[:, 2]} if "brake" in command.actuators else {})
        everyone = bool(active.all())  # (the common case: no masking)

        def pick(new: Any, old: Any) -> Any:
            return new if everyone else np.where(active, new, old)

        obs = sc.walker.observe(w.plant, w.t, w.v, w.omega, w.actuated)
        user, intent = sc.user.step(w.user, obs, dt, felt)
        intent = intent.masked(active)
        auth = pick(command.authority, 0.0)
        applied = command if everyone else Command(
            authority=auth, omega=command.omega,
            actuators={k: np.where(active, v, 0.0) for k, v in command.actuators.items()})
        # a walker whose episode is over gets no intent and no command: it stands still
        w.plant, motion = sc.walker.step(w.plant, intent, applied, dt)
        w.user = user
        w.t = pick(w.t + dt, w.t)
        w.steps = w.steps + active
        w.v = pick(motion.v if motion.v_meas is None else motion.v_meas, w.v)
        w.omega = pick(motion.omega if motion.omega_meas is None else motion.omega_meas, w.omega)
        if motion.actuated is not None:
            w.actuated = pick(motion.actuated, w.actuated)
        if "brake" in applied.actuators:
            w.brake = pick(applied.actuators["brake"], w.brake)
        # the static frame of the new pose, tracked (a global search every few steps, as the loop)
        st = sc.settings
        p = w.proj
        *rows, theta_tilde, e_theta = static_frame(*sc.path.arrays, *as_batch(
            w.plant.x, w.plant.y, w.plant.theta, p.s, p.x_d, p.y_d, p.theta_d, p.curvature),
            sc.monitor_approach_gain)
        proj = Projection(*rows)
        check = np.flatnonzero(active & (w.steps % st.global_projection_every == 0))
        if len(check):
            glob = sc.path.project(w.plant.x[check], w.plant.y[check])
            jump = np.zeros(self.batch, dtype=bool)
            jump[check] = glob.distance < proj.distance[check] - st.JUMP_MARGIN
            if jump.any():
                full = [np.asarray(p_).copy() for p_ in proj]
                for arr, g in zip(full, glob, strict=True):
                    arr[check] = np.where(jump[check], g, arr[check])
                proj = Projection(*full)
                theta_tilde, e_theta = monitor_errors(*as_batch(w.plant.theta, proj.theta_d, proj.l_y),
                                                      sc.monitor_approach_gain)
        w.proj = proj if everyone else Projection(*(pick(new, old) for old, new in zip(w.proj, proj, strict=True)))
        w.theta_tilde = pick(theta_tilde, w.theta_tilde)
        w.e_theta = pick(e_theta, w.e_theta)
        w.clearance = pick(self._clearance(w.plant, self.batch), w.clearance)
        # statistics and reward of the step
        robot = active & (auth > 0.0)
        handover = robot & (w.authority <= 0.0)
        w.authority = pick(auth, w.authority)
        abs_l_y = np.abs(w.proj.l_y)
        w.sum_abs_l_y += pick(abs_l_y, 0.0)
        w.sum_authority += auth  # (0 where inactive)
        w.robot_steps += robot
        w.handovers += handover
        w.min_clearance = pick(np.minimum(w.min_clearance, w.clearance), w.min_clearance)
        hit = active & (w.clearance <= 0.0) & ~w.collided
        w.collided |= hit
        finished = np.zeros(self.batch, dtype=bool)
        if st.stop_at_path_end:
            finished = active & (w.proj.s >= sc.path.length - 1e-9)
        arrived = finished & (w.proj.distance <= st.goal_tolerance)
        w.completed |= arrived
        stop = finished | (hit if st.stop_on_collision else np.zeros(self.batch, dtype=bool))
        out_of_time = active & ~stop & (w.steps >= self.max_steps)
        terminated |= stop
        truncated |= out_of_time
        w.done |= stop | out_of_time
        r = -dt * (rw.lateral_weight * abs_l_y + rw.authority_weight * auth)
        r -= rw.handover_weight * handover + rw.collision_penalty * hit
        r += rw.goal_bonus * arrived
        return pick(r, 0.0)

    # ------------------------------------------------------------ what the agent sees
    def observation(self) -> NDArray[np.float32]:
        w, sc = self._w, self.scenario
        out = np.empty((self.batch, len(OBSERVATION_FIELDS)))
        for i, col in enumerate((w.proj.l_y, w.e_theta, w.theta_tilde, w.v, w.omega, w.proj.curvature,
                                 w.proj.s / sc.path.length, w.clearance, w.authority, w.brake, w.bracelet,
                                 w.t / sc.settings.duration)):
            out[:, i] = col
        low, high = self._bounds
        return np.clip(out, low, high, out=out).astype(np.float32)

    def info(self, ended: NDArray[np.bool_], bad: NDArray[np.bool_]) -> dict[str, Any]:
        """Per-walker arrays of the step, and the episode's metrics where it ended."""
        w = self._w
        info = {"t_s": w.t.copy(), "l_y_m": w.proj.l_y.copy(), "authority": w.authority.copy(),
                "invalid_action": bad.copy(), "ended": ended.copy()}
        if ended.any():
            info["episode"] = self.episode_metrics()
        return info

    def episode_metrics(self) -> dict[str, NDArray[Any]]:
        """The metrics of each walker's episode so far (names and units of
        :mod:`sharewalk.metrics`): ``duration_s``, ``mean_abs_lateral_error_m``,
        ``robot_authority_fraction``, ``mean_robot_authority``, ``interventions``,
        ``collisions`` (0 or 1), ``min_clearance_m``, ``completed``, ``invalid_actions``."""
        w = self._w
        steps = np.maximum(w.steps, 1)
        started = w.steps > 0
        return {"duration_s": w.steps * self.dt,
                "mean_abs_lateral_error_m": np.where(started, w.sum_abs_l_y / steps, np.nan),
                "robot_authority_fraction": np.where(started, w.robot_steps / steps, np.nan),
                "mean_robot_authority": np.where(started, w.sum_authority / steps, np.nan),
                "interventions": w.handovers.copy(), "collisions": w.collided.astype(np.int64),
                "min_clearance_m": w.min_clearance.copy(), "completed": w.completed.copy(),
                "invalid_actions": w.invalid_actions.copy()}


__all__ = ["EnvParams", "RewardParams", "SharedControlCore", "EnvConfigError", "OBSERVATION_FIELDS",
           "OMEGA_ACTIONS", "BRAKE_ACTIONS", "action_kind"]
