"""Reactive re-planning around predicted people (thesis §3.3; issue 21 item 3).

§3.3: the reactive planner of [20] "modifies on-line the path ... to avoid unexpected
obstacles that are not present in the map (e.g., other humans), by generating local
modifications still considering user's comfort. This reactive planner is very reliable
to avoid collisions with pedestrians, since it is based on an accurate model to predict
the human motion [32]." The experiment ``reactive-replanning`` puts one walker with each
strategy of chapters 5-7 across the real recordings of :mod:`.chapter9_people` (ETH, UCY
zara01 and univ) and compares re-planning off, re-planning with the constant-velocity
predictor and with the social-force predictor
(:class:`~sharewalk.planning.reactive.ReactiveReplanner`).

Choices the thesis leaves open, kept here:

* **Route**: per recording, the centre line of :func:`~.chapter9_people.crossing_route`
  (across the people's main flow through the centre of the area they occupy, ``L`` =
  ``replay.route_length``, 14 m): a straight path from its start to its goal, the
  walker starting on it, heading along it.
* **Windows**: ``runs`` per recording, the midpoints of ``runs`` equal slices of the
  recording's span minus the run's duration (``replay.duration``, 30 s): window ``k``
  starts at ``t_start + (k + 1/2) (t_end - duration - t_start) / runs``. Each window is a
  batch-1 run (re-planning gives the walker its own path). The people ignore the walker
  (replayed), or with option ``crowd.reactive`` those present at the window's start walk
  to their own last recorded positions and avoid the walker and each other.
* **Pairing**: every strategy and mode replays the same windows with the same noise
  (``seed``, child stream ``walker_offset`` = the window's index over all recordings),
  so strategies and modes are compared on the same people and the same users.
* **Strategies** (:func:`strategy_setups`), each on the walker and with the user of its
  chapter's experiments: ``braking``, ``haptic``, ``braking_haptic`` (§5.5 thresholds,
  :func:`~.chapter5.guidance_strategies`) on the :class:`~sharewalk.models.walkers.BrakedWalker`
  with the fitted haptic-responsive participants (:func:`~.chapter5.participants`) at the
  lab pace (:data:`~.chapter5.LAB_SPEED`) and the 100 ms actuation delay of §5.3.2;
  ``simulated_passivity`` (Table 6.2 parameters) on the
  :class:`~sharewalk.models.walkers.DiffDriveWalker` with a drifting user at the older
  adults' pace (:data:`~.chapter6.PASSIVITY_SPEED`); ``variable_stiffness`` (§7.5
  parameters) on the :class:`~sharewalk.models.walkers.FrontSteeringWalker` with the
  cooperative steering-torque user at the pace of §7.5. ``controller_for(path)`` builds
  the same strategy, same parameters, for a re-planned path.
* **Modes**: ``off`` (no re-planner), ``constant_velocity`` and ``social_force`` (the
  ``replanning`` option, its ``enabled`` and ``predictor`` set per mode).
* **Per run**: a *contact* is at least one step with the footprint disc within
  ``person_radius`` (0.25 m) of a person's centre (``pedestrian_collisions > 0``, every
  step); the minimum distance is ``min_pedestrian_distance_m`` (footprint centre to a
  person's centre, every step; none when nobody was there); the time to goal is the run's
  duration when it completed (the end of the last path reached within
  ``goal_tolerance``); ``mean_abs_l_y_m`` is measured from the path in force (the
  re-planned one after a re-plan); the added comfort cost is ``J`` (the planner's
  :func:`~sharewalk.planning.fitting.comfort_cost` with its ``jerk_weight``, [1/m]) of
  the final path minus the original's (0 for a straight original).
* **Claims** (summary ``claims``): the thesis's "very reliable to avoid collisions"
  read as (1) re-planning, with either predictor, has no more contact windows than
  re-planning off for every strategy, and fewer pooled over all strategies
  (``replanning_lowers_contacts_*``); (2) with re-planning no window has a contact
  (``replanning_contact_free_*``: "very reliable"); "an accurate model to predict" as
  (3) the social-force predictor has fewer contact windows than the constant-velocity
  one pooled over strategies (``social_force_beats_constant_velocity``). None is tuned
  to hold.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from .._params import param, validate
from ..geometry.path import Path
from ..people import ReplayedPeople, load_recording
from ..planning.fitting import comfort_cost
from ..planning.params import PlannerParams
from ..planning.reactive import ReactiveReplanner, ReplanningParams
from ..sim.crowds import reactive_people
from ..sim.loop import SimSettings, simulate_walkers
from ..sim.result import Result
from ..users.user import SimulatedUser
from .base import NO_PROGRESS, ExperimentResult, Progress, register
from .chapter9_people import RECORDINGS, ReplayOptions, crossing_route, pedestrians_dir

STRATEGIES = ("braking", "haptic", "braking_haptic", "simulated_passivity", "variable_stiffness")
MODES = ("off", "constant_velocity", "social_force")
#: The strategy whose windows are drawn (trajectories, animation).
FIGURE_STRATEGY = "braking_haptic"
DEFAULT_WINDOWS = 4

THESIS_REPLANNING = ("The planner [20] modifies on-line the path generated via [19] to avoid unexpected obstacles "
                     "that are not present in the map (e.g., other humans), by generating local modifications still "
                     "considering user's comfort. This reactive planner is very reliable to avoid collisions with "
                     "pedestrians, since it is based on an accurate model to predict the human motion [32] (§3.3).")

@dataclass(frozen=True, kw_only=True)
class CrowdOptions:
    """Option ``crowd``: who the walker meets."""

    reactive: bool = param(False, unit="", source="chosen (§9.4's social force for the people)",
                           doc="false: the recording replayed as it was (its people ignore the walker); true: the "
                               "people present at the window's start walk to their own last recorded positions at "
                               "their median speed and avoid the walker and each other (sharewalk.people."
                               "ReactivePeople)")

    def __post_init__(self) -> None:
        validate(self)


COLUMNS = ["recording", "strategy", "mode", "windows", "collision_rate", "min_distance_median_m", "min_distance_min_m",
           "replans_mean", "waits_mean", "wait_time_mean_s", "added_length_mean_m", "added_comfort_cost_mean",
           "time_to_goal_median_s", "goal_reached", "mean_abs_l_y_m"]
#: Units the column names cannot carry (:func:`~.base.column_unit`).
UNITS = {"added_comfort_cost_mean": "1/m"}


@dataclass(frozen=True)
class StrategySetup:
    """One strategy of chapters 5-7 with the walker and the user of its chapter.

    Attributes
    ----------
    chapter : int
    walker : Walker
        The plant.
    user_for : callable
        ``user_for(path)``: the simulated user on the original path.
    controller_for : callable
        ``controller_for(path)``: the strategy built for ``path`` (the original or a
        re-planned one), always with the same parameters.
    actuation_delay : float
        [s], as the chapter's experiments.
    """

    chapter: int
    walker: Any
    user_for: Callable[[Path], SimulatedUser]
    controller_for: Callable[[Path], Any]
    actuation_delay: float = 0.0


def strategy_setups() -> dict[str, StrategySetup]:
    """The strategies of :data:`STRATEGIES` on their walkers and users (module docstring)."""
    from ..control.passivity import PassivityParams, SimulatedPassivity
    from ..control.stiffness import StiffnessParams, VariableStiffness
    from ..models.walkers import BrakedWalker, DiffDriveWalker, FrontSteeringWalker
    from ..users.steer_torque import SteerTorqueCooperative
    from ..users.steering import DriftSteering
    from .chapter5 import DELAY_S, LAB_SPEED, guidance_strategies, participants
    from .chapter6 import PASSIVITY_SPEED
    from .chapter7 import SECTION_7_5_SPEED

    braked = BrakedWalker()
    steering = participants()
    guidances = guidance_strategies()
    setups = {name: StrategySetup(5, braked, lambda p: SimulatedUser(p, LAB_SPEED, steering), guidances[name], DELAY_S)
              for name in ("braking", "haptic", "braking_haptic")}
    diff = DiffDriveWalker()
    passivity = PassivityParams()
    setups["simulated_passivity"] = StrategySetup(
        6, diff, lambda p: SimulatedUser(p, PASSIVITY_SPEED, DriftSteering()),
        lambda p: SimulatedPassivity(p, passivity, axle_length=diff.geometry.axle_length,
                                     wheel_radius=diff.geometry.wheel_radius))
    front = FrontSteeringWalker()
    d = front.geometry.front_distance
    stiffness = StiffnessParams()
    setups["variable_stiffness"] = StrategySetup(
        7, front, lambda p: SimulatedUser(p, SECTION_7_5_SPEED, SteerTorqueCooperative(front_distance=d)),
        lambda p: VariableStiffness(p, stiffness, front_distance=d))
    return setups


def window_starts(t_start: float, t_end: float, duration: float, windows: int) -> np.ndarray:
    """The windows' start times [s, recording time]: midpoints of ``windows`` equal slices
    of ``[t_start, t_end - duration]`` (module docstring)."""
    last = max(t_end - duration, t_start)
    return t_start + (np.arange(windows) + 0.5) * (last - t_start) / windows


def path_comfort_cost(path: Path, jerk_weight: float) -> float:
    """``J`` [1/m] of ``path``'s clothoid pieces (:func:`~sharewalk.planning.fitting.comfort_cost`)."""
    return comfort_cost(path.pieces, jerk_weight)


def _finite(v: Any) -> float | None:
    return float(v) if v is not None and math.isfinite(float(v)) else None


def run_record(r: Result, original: Path, jerk_weight: float) -> dict[str, Any]:
    """The per-run values of the table (module docstring) from one batch-1 run."""
    m = r.metrics
    completed = bool(m["completed"])
    return {"contact": int(m["pedestrian_collisions"]) > 0, "contact_pairs": int(m["pedestrian_collisions"]),
            "encounters": int(m["pedestrian_encounters"]),
            "min_distance_m": _finite(m["min_pedestrian_distance_m"]),
            "replans": int(m.get("replans", 0)), "waits": int(m.get("waits", 0)),
            "wait_time_s": _finite(m.get("wait_time_s")),
            "added_length_m": float(m.get("added_length_m", 0.0)),
            "added_comfort_cost": path_comfort_cost(r.path, jerk_weight) - path_comfort_cost(original, jerk_weight),
            "completed": completed, "time_to_goal_s": float(m["duration_s"]) if completed else None,
            "mean_abs_l_y_m": _finite(m["mean_abs_lateral_error_m"])}


def _pct(values: Sequence[float | None], q: float) -> float | None:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.percentile(v, q)) if v else None


def _mean(values: Sequence[float | None]) -> float | None:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.mean(v)) if v else None


def table_row(recording: str, strategy: str, mode: str, records: list[dict[str, Any]]) -> dict[str, Any]:
    """One row of the table over the windows' records."""
    return {"recording": recording, "strategy": strategy, "mode": mode, "windows": len(records),
            "collision_rate": float(np.mean([w["contact"] for w in records])),
            "min_distance_median_m": _pct([w["min_distance_m"] for w in records], 50),
            "min_distance_min_m": _pct([w["min_distance_m"] for w in records], 0),
            "replans_mean": float(np.mean([w["replans"] for w in records])),
            "waits_mean": float(np.mean([w["waits"] for w in records])),
            "wait_time_mean_s": _mean([w["wait_time_s"] for w in records]),
            "added_length_mean_m": float(np.mean([w["added_length_m"] for w in records])),
            "added_comfort_cost_mean": float(np.mean([w["added_comfort_cost"] for w in records])),
            "time_to_goal_median_s": _pct([w["time_to_goal_s"] for w in records], 50),
            "goal_reached": float(np.mean([w["completed"] for w in records])),
            "mean_abs_l_y_m": _mean([w["mean_abs_l_y_m"] for w in records])}


def pooled(records: dict[tuple[str, str, str], list[dict[str, Any]]], strategies: Sequence[str],
           recordings: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Per strategy and mode, over every recording's windows: the contact windows, their
    rate and, against ``off`` on the same windows, the windows whose contact re-planning
    avoided and those where it brought one (paired)."""
    out: dict[str, dict[str, Any]] = {}
    for s in strategies:
        out[s] = {}
        off = [w["contact"] for rec in recordings for w in records[(rec, s, "off")]]
        for mode in MODES:
            c = [w["contact"] for rec in recordings for w in records[(rec, s, mode)]]
            entry = {"windows": len(c), "contact_windows": int(sum(c)), "collision_rate": float(np.mean(c)),
                     "min_distance_min_m": _pct([w["min_distance_m"] for rec in recordings
                                                 for w in records[(rec, s, mode)]], 0)}
            if mode != "off":
                entry.update({"lowered": entry["contact_windows"] < int(sum(off)),
                              "not_worse": entry["contact_windows"] <= int(sum(off)),
                              "avoided": int(sum(a and not b for a, b in zip(off, c, strict=True))),
                              "brought": int(sum(b and not a for a, b in zip(off, c, strict=True)))})
            out[s][mode] = entry
    return out


def claims_of(pool: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """The thesis's claims against the pooled contacts (module docstring)."""
    claims: dict[str, dict[str, Any]] = {}
    total = {mode: sum(p[mode]["contact_windows"] for p in pool.values()) for mode in MODES}
    windows = sum(p["off"]["windows"] for p in pool.values())
    per = {mode: ", ".join(f"{s} {p[mode]['contact_windows']}" for s, p in pool.items()) for mode in MODES}
    for mode in MODES[1:]:
        claims[f"replanning_lowers_contacts_{mode}"] = {
            "thesis": "the reactive planner is very reliable to avoid collisions with pedestrians",
            "measured": f"contact windows with re-planning ({mode}): {per[mode]} (total {total[mode]}); off: "
                        f"{per['off']} (total {total['off']}), of {windows} windows",
            "criterion": "for every strategy no more contact windows than off, and fewer in total",
            "reproduced": all(p[mode]["not_worse"] for p in pool.values()) and total[mode] < total["off"]}
        claims[f"replanning_contact_free_{mode}"] = {
            "thesis": "very reliable to avoid collisions with pedestrians",
            "measured": f"{total[mode]} contact windows of {windows} with re-planning ({mode})",
            "criterion": "no window with a contact",
            "reproduced": total[mode] == 0}
    claims["social_force_beats_constant_velocity"] = {
        "thesis": "reliable since it is based on an accurate model to predict the human motion [32]",
        "measured": f"contact windows: social force {total['social_force']} ({per['social_force']}), constant "
                    f"velocity {total['constant_velocity']} ({per['constant_velocity']})",
        "criterion": "fewer contact windows with the social-force predictor than the constant-velocity one, in total",
        "reproduced": total["social_force"] < total["constant_velocity"]}
    return claims


@register("reactive-replanning", "One walker per strategy of chapters 5-7 crossing real pedestrians (ETH, UCY "
          "zara01 and univ) over many time windows, re-planning off, with the constant-velocity and with the "
          "social-force predictor (§3.3)", "§3.3 (reactive planner [20], [32])", default_runs=DEFAULT_WINDOWS,
          options={"replay": ReplayOptions, "replanning": ReplanningParams, "crowd": CrowdOptions}, columns=COLUMNS)
def reactive_replanning(runs: int, seed: int, replay: ReplayOptions | None = None,
                        replanning: ReplanningParams | None = None, crowd: CrowdOptions | None = None,
                        recordings: Sequence[str] = tuple(RECORDINGS),
                        strategies: Sequence[str] = STRATEGIES, progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """Each strategy of ``strategies`` crossing each recording of ``recordings`` over
    ``runs`` windows, in each mode of :data:`MODES` (module docstring).

    Parameters
    ----------
    runs : int
        Windows per recording (each a batch-1 run per strategy and mode).
    seed : int
        Root seed of the users' noise (the same for every strategy and mode).
    replay : ReplayOptions, optional
        Option ``replay``: the recordings' folder, the run's duration, the route's
        length and the logging rate.
    replanning : ReplanningParams, optional
        Option ``replanning``: the re-planner's parameters; ``enabled`` and ``predictor``
        are set per mode.
    recordings, strategies : sequence of str
        Subsets of :data:`~.chapter9_people.RECORDINGS` and :data:`STRATEGIES`.
    progress : Progress
    """
    opts = replay or ReplayOptions()
    reactive = (crowd or CrowdOptions()).reactive

    def people_at(rec: Any, t0: float) -> Any:
        """The people of a window: replayed, or reacting (option ``crowd``)."""
        return reactive_people(rec, t0, None, None) if reactive else ReplayedPeople(rec, [t0])

    rp_base = replanning or ReplanningParams()
    unknown = [s for s in strategies if s not in STRATEGIES] + [r for r in recordings if r not in RECORDINGS]
    if unknown:
        raise ValueError(f"unknown strategies or recordings {unknown}; expected of {list(STRATEGIES)} and "
                         f"{list(RECORDINGS)}")
    base = pedestrians_dir(opts)
    windows = max(int(runs), 1)
    progress.expect(len(recordings) * windows * len(strategies) * len(MODES))
    setups = strategy_setups()
    jerk_weight = PlannerParams().jerk_weight
    fields = {k: v for k, v in dataclasses.asdict(rp_base).items() if k not in ("enabled", "predictor")}
    records: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    routes: dict[str, Any] = {}
    drawn: dict[str, dict[str, Any]] = {}  # recording -> the figure window's runs (FIGURE_STRATEGY)
    timing: dict[str, float] = {s: 0.0 for s in strategies}
    offset = 0
    for name in recordings:
        rec = load_recording(base / RECORDINGS[name])
        route = crossing_route(rec, opts.route_length)
        heading = math.radians(route["heading_deg"])
        original = Path.from_waypoints([route["start_m"], route["goal_m"]], start_heading=heading)
        pose = np.array([[*route["start_m"], heading]])
        starts = window_starts(rec.t_start, rec.t_end, opts.duration, windows)
        routes[name] = {"recording": str(base / RECORDINGS[name]), "start_m": route["start_m"],
                        "goal_m": route["goal_m"], "heading_deg": route["heading_deg"],
                        "span_s": [rec.t_start, rec.t_end], "window_starts_s": starts.tolist()}
        kept: dict[int, dict[str, Result]] = {}
        for k, t0 in enumerate(starts):
            for strategy in strategies:
                setup = setups[strategy]
                settings = SimSettings(duration=opts.duration, actuation_delay=setup.actuation_delay,
                                       log_every=opts.log_every)
                for mode in MODES:
                    replanner = None
                    if mode != "off":
                        params = ReplanningParams(**fields, enabled=True, predictor=mode)
                        replanner = ReactiveReplanner(params, setup.controller_for, geometry=setup.walker.geometry,
                                                      person_radius=settings.person_radius)
                    keep = strategy == FIGURE_STRATEGY
                    t_run = time.perf_counter()
                    r = simulate_walkers(original, setup.walker, setup.user_for(original),
                                         setup.controller_for(original), pose, settings, seed=seed,
                                         walker_offset=offset + k, crowd=people_at(rec, float(t0)),
                                         replanner=replanner, keep_log=keep,
                                         info={"strategy": strategy, "mode": mode, "recording": name, "window": k},
                                         progress=progress.simulation(1))
                    timing[strategy] += time.perf_counter() - t_run
                    w = {"window": k, "start_s": float(t0), **run_record(r, original, jerk_weight)}
                    records.setdefault((name, strategy, mode), []).append(w)
                    if keep:
                        kept.setdefault(k, {})[mode] = r
        offset += windows
        if kept:  # the window drawn: the closest call without re-planning
            off = records[(name, FIGURE_STRATEGY, "off")]
            pick = min(kept, key=lambda k: math.inf if off[k]["min_distance_m"] is None else off[k]["min_distance_m"])
            drawn[name] = {"window": pick, "start_s": float(starts[pick]), "original": original,
                           "runs": kept[pick], "walker": setups[FIGURE_STRATEGY].walker}

    rows = [table_row(name, s, mode, records[(name, s, mode)]) for name in recordings for s in strategies
            for mode in MODES]
    pool = pooled(records, strategies, recordings)
    claims = claims_of(pool)
    reproduced = {k: v["reproduced"] for k, v in claims.items()}
    main = [k for k in reproduced if k.startswith("replanning_lowers_contacts_")]
    summary = {
        "thesis": THESIS_REPLANNING, "windows_per_recording": windows, "duration_s": opts.duration,
        "route_length_m": opts.route_length, "strategies": list(strategies), "modes": list(MODES),
        "routes": routes, "pooled": pool,
        "pooled_collision_rate": {s: {m: p[m]["collision_rate"] for m in MODES} for s, p in pool.items()},
        "replanning_lowered_collision_rate": {s: {m: p[m]["lowered"] for m in MODES[1:]} for s, p in pool.items()},
        "per_window": {f"{r}/{s}/{m}": v for (r, s, m), v in records.items()},
        "simulation_wall_time_s": timing, "claims": claims, "claims_reproduced": reproduced,
        "reproduced": all(reproduced[k] for k in main),
        "reason": "; ".join(f"{k}: {'yes' if v else 'NO'}" for k, v in reproduced.items()),
        "figure_windows": {n: {"window": d["window"], "start_s": d["start_s"]} for n, d in drawn.items()},
        "crowd": {"reactive": reactive},
        "notes": [("the people avoid the walker and each other (option crowd.reactive)" if reactive else
                   "the people ignore the walker (replayed; option crowd.reactive = true: they react)")
                  + "; the scenes' static obstacles are not modelled",
                  "the simulated user keeps the original path; a wait (no safe detour) holds the diff-drive walker of "
                  "simulated_passivity with its motors (wait_time_mean_s); the braked and front-steering walkers "
                  "cannot stop their users, so for them a wait is counted, not enacted (sharewalk.planning.reactive)",
                  "mean_abs_l_y_m is measured from the path in force (re-planned after a re-plan)",
                  "added_comfort_cost_mean is J(final path) - J(original) [1/m], the planner's comfort cost"]}

    figures: dict[str, Callable[[], Any]] = {}

    def window_fig(name: str) -> Callable[[], Any]:
        def build():
            from ..viz.replanning import plot_replanning_window

            d = drawn[name]
            return plot_replanning_window(d["runs"], d["original"], geometry=d["walker"].geometry,
                                          title=f"{name}, window {d['window']} (t0 = {d['start_s']:.1f} s), "
                                                f"{FIGURE_STRATEGY}")
        return build

    for name in drawn:
        figures[f"trajectories_{name}"] = window_fig(name)

    def bars():
        from ..viz.replanning import plot_collision_rates

        return plot_collision_rates(summary["pooled_collision_rate"],
                                    title=f"windows with a pedestrian contact ({', '.join(recordings)}; "
                                          f"{windows} windows each)")

    figures["collision_rate"] = bars
    animations: dict[str, Callable[[FsPath], FsPath]] = {}
    if drawn:
        first = next(iter(drawn))
        anim_mode = "social_force"

        def animation(path: FsPath) -> FsPath:
            from ..viz.replanning import animate_replanning

            d = drawn[first]
            return animate_replanning(d["runs"][anim_mode], path, d["original"], geometry=d["walker"].geometry,
                                      title=f"{first}, window {d['window']}, {FIGURE_STRATEGY}, re-planning "
                                            f"({anim_mode})")

        animations[f"animation_{first}"] = animation
    runs_out = {f"{n}_window{d['window']}_{m}": r for n, d in drawn.items() for m, r in d["runs"].items()}
    return ExperimentResult("reactive-replanning", "Re-planning around predicted pedestrians (§3.3)", rows, COLUMNS,
                            summary, figures, animations, runs=runs_out, units=UNITS)
