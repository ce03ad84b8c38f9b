"""Public contract checkers, as Gymnasium ships ``check_env``: check a strategy or a walker
plant of your own the way sharewalk checks its own.

    from sharewalk.testing import check_controller, check_walker
    check_controller(MyStrategy(path, MyParams()))      # raises ContractError if broken
    check_walker(MyWalker())

:func:`check_controller` checks what the loop and a robot rely on (:mod:`sharewalk.contract`):
the declared attributes; commands of the batch's shape, finite, with authority in
[0, 1] and only declared devices; parameters left unchanged; determinism; a batch of N
equal to N single walkers; and that an invalid observation (NaN, infinity, an impossible
reading) releases the walker. :func:`check_walker` checks a plant: shapes, finite
motion, determinism from the same seed, and that a released walker moves as its user.
:func:`check_registered_strategies` runs :func:`check_controller` over every strategy
of the registry (:data:`sharewalk.control.registry.STRATEGIES`).
:func:`check_group_controller` checks a controller of a group of walkers (chapter 9): the
same rules, with groups stacked on the batch axis (a batch of G groups equals G runs of
one group) and its ``arrived(state)``; :func:`check_registered_group_strategies` runs it
over :data:`sharewalk.group.scenario.GROUP_STRATEGIES`.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .contract import Command, Observation

__all__ = ["ContractError", "check_controller", "check_group_controller", "check_registered_group_strategies",
           "check_registered_strategies", "check_walker", "random_observation"]


class ContractError(AssertionError):
    """A part breaks the contract of :mod:`sharewalk.contract`; the message says how."""


def _fail(what: str, message: str) -> None:
    raise ContractError(f"{what}: {message}")


def random_observation(batch: int, seed: int = 0, scale: float = 10.0, steering: bool = True) -> Observation:
    """Random observations of ``batch`` walkers around the origin (with steering encoders
    when ``steering``: strategies without a steering column ignore them)."""
    rng = np.random.default_rng(seed)
    extra = dict(phi=rng.uniform(-1.2, 1.2, batch), phi_rate=rng.uniform(-3, 3, batch)) if steering else {}
    return Observation(0.0, rng.uniform(-scale, scale, batch), rng.uniform(-scale, scale, batch),
                       rng.uniform(-np.pi, np.pi, batch), rng.uniform(0.0, 1.5, batch), rng.uniform(-1, 1, batch),
                       **extra)


def _single(obs: Observation, i: int) -> Observation:
    return obs._replace(**{k: np.array([v[i]]) for k, v in obs._asdict().items() if isinstance(v, np.ndarray)})


def _run(controller: Any, obs: Observation, steps: int, dt: float) -> tuple[Any, list[Command]]:
    state = controller.init(len(obs.x), obs)
    out = []
    for k in range(steps):
        state, cmd = controller.step(state, obs._replace(t=k * dt), dt)
        out.append(cmd)
    return state, out


def _check_attributes(controller: Any, name: str) -> None:
    for attr, kind in (("actuators", tuple), ("cues", tuple), ("step_metrics", tuple), ("imposes_omega", bool)):
        if not hasattr(controller, attr):
            _fail(name, f"missing attribute {attr!r} of the Controller protocol (inherit "
                        "sharewalk.contract.ControllerBase for the defaults)")
        if not isinstance(getattr(controller, attr), kind):
            _fail(name, f"{attr} must be a {kind.__name__}, got {type(getattr(controller, attr)).__name__}")
    if not isinstance(getattr(controller, "plot_thresholds", None), Mapping):
        _fail(name, "plot_thresholds must be a mapping of name to threshold [rad]")
    gain = getattr(controller, "approach_gain", "missing")
    if gain == "missing" or not (gain is None or (isinstance(gain, float) and np.isfinite(gain) and gain > 0)):
        _fail(name, f"approach_gain must be None or a positive float, got {gain!r}")
    for method in ("init", "step"):
        if not callable(getattr(controller, method, None)):
            _fail(name, f"missing method {method}()")


def _check_command(cmd: Any, batch: int, controller: Any, name: str, step: int, finite_signals: bool = True) -> None:
    where = f"{name}, step {step}"
    if not isinstance(cmd, Command):
        _fail(where, f"step() must return (state, Command), got a {type(cmd).__name__}")
    for field in ("authority", "omega"):
        value = np.asarray(getattr(cmd, field))
        if value.shape != (batch,):
            _fail(where, f"command.{field} has shape {value.shape}, expected ({batch},) (one per walker)")
        if not np.all(np.isfinite(value)):
            _fail(where, f"command.{field} is not finite: {value}")
    if not np.all((cmd.authority >= 0.0) & (cmd.authority <= 1.0)):
        _fail(where, f"command.authority must lie in [0, 1], got {cmd.authority}")
    if cmd.curvature is not None:
        c = np.asarray(cmd.curvature)
        if c.shape != (batch,) or not np.all(np.isfinite(c)):
            _fail(where, f"command.curvature must be ({batch},) finite values, got {c}")
    declared = set(controller.actuators) | set(controller.cues)
    undeclared = set(cmd.actuators) - declared
    if undeclared:
        _fail(where, f"commands devices {sorted(undeclared)} it does not declare in actuators or cues")
    for kind, table in (("actuator", cmd.actuators), ("signal", cmd.signals)):
        for key, value in table.items():
            value = np.asarray(value)
            if value.shape != (batch,):
                _fail(where, f"{kind} {key!r} has shape {value.shape}, expected ({batch},)")
            if (kind == "actuator" or finite_signals) and not np.all(np.isfinite(value)):
                _fail(where, f"{kind} {key!r} is not finite: {value}")


def _check_commands_and_determinism(controller: Any, obs: Observation, cmds: list[Command], params_before: Any,
                                    name: str, steps: int, dt: float, finite_signals: bool) -> None:
    """Every command of a run well formed, the parameters unchanged, and a second run from
    the same observations identical."""
    for k, cmd in enumerate(cmds):
        _check_command(cmd, len(obs.x), controller, name, k, finite_signals=finite_signals)
    if getattr(controller, "params", None) != params_before:
        _fail(name, "step() changed the controller's parameters (they must be frozen)")
    _, again = _run(controller, obs, steps, dt)
    for k, (a, b) in enumerate(zip(cmds, again, strict=True)):
        if not (np.array_equal(a.omega, b.omega) and np.array_equal(a.authority, b.authority)):
            _fail(name, f"two runs from the same observations differ at step {k}: not deterministic")


def check_controller(controller: Any, *, batch: int = 5, steps: int = 20, dt: float = 0.007,
                     observation: Observation | None = None, name: str | None = None) -> None:
    """Check a strategy object against the :class:`~sharewalk.contract.Controller`
    contract; raise :class:`ContractError` naming the first broken rule.

    ``observation`` (a batch) defaults to :func:`random_observation`; the same observation
    is fed ``steps`` times (its ``t`` advancing), so windows and timers run.
    """
    name = name or type(controller).__name__
    _check_attributes(controller, name)
    obs = observation if observation is not None else random_observation(batch)
    batch = len(obs.x)
    params_before = copy.deepcopy(getattr(controller, "params", None))
    try:
        state1, cmds1 = _run(controller, obs, steps, dt)
    except ContractError:
        raise
    except Exception as exc:  # a crash on a valid observation breaks the contract too
        raise ContractError(f"{name}: init()/step() raised {type(exc).__name__}: {exc}") from exc
    _check_commands_and_determinism(controller, obs, cmds1, params_before, name, steps, dt, finite_signals=True)
    for i in range(batch):
        _, one = _run(controller, _single(obs, i), steps, dt)
        for k, (b, s) in enumerate(zip(cmds1, one, strict=True)):
            same = np.allclose(b.omega[i], s.omega[0], rtol=0, atol=1e-12) and b.authority[i] == s.authority[0]
            for key in b.actuators:
                same = same and np.allclose(b.actuators[key][i], s.actuators[key][0], rtol=0, atol=1e-12)
            if not same:
                _fail(name, f"walker {i} of a batch differs from the same walker alone at step {k}: "
                            "a batch of N must equal N single runs")
    # an invalid observation releases the walker
    bad = obs._replace(x=np.where(np.arange(batch) % 2 == 0, np.nan, obs.x),
                       v=np.where(np.arange(batch) % 3 == 1, np.inf, obs.v))
    invalid = (np.arange(batch) % 2 == 0) | (np.arange(batch) % 3 == 1)
    state = controller.init(batch, obs)
    try:
        state, cmd = controller.step(state, bad, dt)
    except Exception as exc:
        raise ContractError(f"{name}: step() raised {type(exc).__name__} on a NaN observation: {exc}") from exc
    _check_command(cmd, batch, controller, name, 0)
    if np.any(cmd.authority[invalid] != 0.0):
        _fail(name, "an invalid observation (NaN or infinite) must release the walker (authority 0)")
    for key, value in cmd.actuators.items():
        if not key.endswith("_limit") and np.any(np.asarray(value)[invalid] != 0.0):
            _fail(name, f"an invalid observation must release the walker: actuator {key!r} is not 0")


def check_walker(walker: Any, *, batch: int = 4, steps: int = 10, dt: float = 0.007,
                 name: str | None = None) -> None:
    """Check a walker plant against :class:`~sharewalk.contract.WalkerPlant`; raise
    :class:`ContractError` naming the first broken rule."""
    from .models.walkers import UserIntent

    name = name or type(walker).__name__
    for attr, kind in (("name", str), ("actuators", tuple), ("motor_commands", tuple), ("imposes_omega", bool),
                       ("has_steering_column", bool), ("plots", tuple)):
        if not isinstance(getattr(walker, attr, None), kind):
            _fail(name, f"attribute {attr!r} must be a {kind.__name__} (WalkerPlant protocol)")
    rng = np.random.default_rng(0)
    pose = np.column_stack([rng.uniform(-5, 5, batch), rng.uniform(-5, 5, batch), rng.uniform(-3, 3, batch)])
    intent = UserIntent(rng.uniform(0.2, 1.2, batch), rng.uniform(-0.5, 0.5, batch))
    z = np.zeros(batch)
    released = Command(authority=z, omega=z, actuators={a: z for a in walker.actuators})

    def run() -> list[Any]:
        state = walker.init(pose, seed=1)
        motions = []
        for k in range(steps):
            obs = walker.observe(state, k * dt, z, z)
            if not isinstance(obs, Observation) or np.shape(obs.x) != (batch,):
                _fail(name, f"observe() must return an Observation of {batch} walkers")
            if walker.has_steering_column and (obs.phi is None or obs.phi_rate is None):
                _fail(name, "a walker with a steering column must observe phi and phi_rate")
            state, motion = walker.step(state, intent, released, dt)
            for field in ("v", "omega"):
                value = np.asarray(getattr(motion, field))
                if value.shape != (batch,) or not np.all(np.isfinite(value)):
                    _fail(name, f"motion.{field} must be {batch} finite values, got {value}")
            for key, value in motion.extras.items():
                if np.shape(value) != (batch,):
                    _fail(name, f"motion extra {key!r} has shape {np.shape(value)}, expected ({batch},)")
            motions.append(motion)
        return motions

    first, second = run(), run()
    for k, (a, b) in enumerate(zip(first, second, strict=True)):
        if not (np.array_equal(a.v, b.v) and np.array_equal(a.omega, b.omega)):
            _fail(name, f"two runs from the same seed differ at step {k}: not deterministic")
    if not np.allclose(first[-1].v, intent.v, rtol=0, atol=1e-9):
        _fail(name, "a released walker (authority 0) must move at its user's forward speed")
    hold = walker.hold_command(batch)
    if hold is not None:  # the command of a re-planner's wait must stop the walker whatever its user does
        state = walker.init(pose, seed=1)
        for _ in range(int(round(HOLD_WITHIN_S / dt))):
            state, motion = walker.step(state, intent, hold, dt)
        if not np.all(np.abs(motion.v) < HOLD_SPEED_MPS):
            _fail(name, f"hold_command() must stop the walker within {HOLD_WITHIN_S:g} s (|v| < {HOLD_SPEED_MPS:g} "
                        f"m/s) whatever its user does; got v = {motion.v}")


#: A walker's hold command (:meth:`~sharewalk.contract.WalkerPlant.hold_command`) stops it
#: within this time [s] ...
HOLD_WITHIN_S = 1.0
#: ... to below this speed [m/s].
HOLD_SPEED_MPS = 0.05


def check_registered_strategies(report: Callable[[str], None] | None = None) -> None:
    """:func:`check_controller` on every registered strategy, built with its default
    parameters for each of its vehicles' geometry."""
    from .control.registry import STRATEGIES
    from .geometry.path import Path
    from .models.walkers import WALKERS

    path = Path.from_waypoints([[0, 0], [4, 2], [8, -1], [12, 1]])
    for spec in STRATEGIES.values():
        for variant in spec.variants():
            walker = WALKERS[spec.vehicles[0]]()
            check_controller(spec.build(path, None, walker.geometry, variant), name=f"strategy {spec.name!r} {variant}")
            if report is not None:
                report(f"{spec.name} {variant}: ok")


def check_group_controller(controller: Any, *, groups: int = 3, steps: int = 20, dt: float = 0.007,
                           observation: Observation | None = None, name: str | None = None) -> None:
    """Check a group strategy (a controller of ``controller.group_size`` walkers per
    group, groups stacked on the batch axis) against the
    :class:`~sharewalk.contract.Controller` contract; raise :class:`ContractError` naming
    the first broken rule: the declared attributes; commands of the batch's shape with
    finite actuators, authority in [0, 1] and only declared devices (signals may be
    infinite: a distance to nothing); ``arrived(state)`` a (B,) bool array; parameters
    left unchanged; determinism; a batch of G groups equal to G single groups; an invalid
    observation releasing that walker."""
    name = name or type(controller).__name__
    _check_attributes(controller, name)
    n = int(controller.group_size)
    obs = observation if observation is not None else random_observation(groups * n, scale=3.0, steering=False)
    batch = len(obs.x)
    if batch % n:
        _fail(name, f"the observation holds {batch} walkers, not a whole number of groups of {n}")
    params_before = copy.deepcopy(getattr(controller, "params", None))
    try:
        state, cmds1 = _run(controller, obs, steps, dt)
        arrived = controller.arrived(state)
    except ContractError:
        raise
    except Exception as exc:
        raise ContractError(f"{name}: init()/step()/arrived() raised {type(exc).__name__}: {exc}") from exc
    if not (isinstance(arrived, np.ndarray) and arrived.dtype == bool and arrived.shape == (batch,)):
        _fail(name, f"arrived(state) must be a ({batch},) bool array")
    _check_commands_and_determinism(controller, obs, cmds1, params_before, name, steps, dt, finite_signals=False)
    for g in range(batch // n):
        part = slice(g * n, g * n + n)
        one_obs = obs._replace(**{k: v[part] for k, v in obs._asdict().items() if isinstance(v, np.ndarray)})
        _, one = _run(controller, one_obs, steps, dt)
        for k, (b, s) in enumerate(zip(cmds1, one, strict=True)):
            same = np.allclose(b.omega[part], s.omega, rtol=0, atol=1e-12) and np.array_equal(b.authority[part],
                                                                                                s.authority)
            for key in b.actuators:
                same = same and np.allclose(b.actuators[key][part], s.actuators[key], rtol=0, atol=1e-12)
            if not same:
                _fail(name, f"group {g} of a batch differs from the same group alone at step {k}: "
                            "a batch of G groups must equal G single groups")
    bad = obs._replace(x=np.where(np.arange(batch) % 2 == 0, np.nan, obs.x))
    invalid = np.arange(batch) % 2 == 0
    state = controller.init(batch, obs)
    try:
        state, cmd = controller.step(state, bad, dt)
    except Exception as exc:
        raise ContractError(f"{name}: step() raised {type(exc).__name__} on a NaN observation: {exc}") from exc
    _check_command(cmd, batch, controller, name, 0, finite_signals=False)
    if np.any(cmd.authority[invalid] != 0.0):
        _fail(name, "an invalid observation (NaN) must release the walker (authority 0)")
    for key in controller.actuators:
        if np.any(np.asarray(cmd.actuators[key])[invalid] != 0.0):
            _fail(name, f"an invalid observation must release the walker: actuator {key!r} is not 0")


def check_registered_group_strategies(report: Callable[[str], None] | None = None) -> None:
    """:func:`check_group_controller` on every group strategy
    (:data:`sharewalk.group.scenario.GROUP_STRATEGIES`) with its default parameters, in
    open space and among the obstacles of the bundled ``department`` map."""
    from .group.controller import SocialForceController
    from .group.field import ObstacleField
    from .group.scenario import GROUP_STRATEGIES
    from .planning import load_bundled_map

    field = ObstacleField.from_map(load_bundled_map("department"))
    rng = np.random.default_rng(5)
    n = 3
    inside = Observation(0.0, rng.uniform(1.0, 29.0, 3 * n), rng.uniform(6.6, 8.0, 3 * n),
                         rng.uniform(-np.pi, np.pi, 3 * n), rng.uniform(0.0, 1.2, 3 * n), np.zeros(3 * n))
    for strategy, params in GROUP_STRATEGIES.items():
        for where, f, obs in (("open space", None, None), ("department", field, inside)):
            controller = SocialForceController([[2.0, 1.0], [12.0, 7.3]], n, params=params(), field=f)
            check_group_controller(controller, observation=obs, name=f"group strategy {strategy!r} ({where})")
            if report is not None:
                report(f"{strategy} ({where}): ok")
