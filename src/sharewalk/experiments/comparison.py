"""Table 10.1 in numbers: every strategy on the same routes and people (issue 20).

The thesis ends (§10.1, Table 10.1) with a qualitative comparison of its strategies and
names as future work (§10.2) "a single common comfort metric suitable for all guidance
systems". ``strategy-comparison`` runs every strategy on the same planned routes of the
``lab`` and ``department`` maps with the same simulated people, each strategy on the
walker hardware it needs, and measures accuracy, safety, comfort
(:mod:`sharewalk.metrics.comfort`), authority and cost side by side.

Choices, kept here:

* **People** (:mod:`sharewalk.users.population`): ``runs`` people (default 30), person
  ``i`` the child stream ``i`` of the root ``seed`` on every route and with every strategy
  (``walker_offset`` 0), so the comparison is paired: the same traits and the same drift
  realisation, expressed on the braked, diff-drive or front-steering walker.
* **Routes** (:data:`ROUTES`): the three lab routes of ``guidance-comparison``
  (:data:`~.chapter5.LAB_ROUTES`) and two department routes through a door and along a
  corridor, planned from the start pose (§3.3); the walker starts on the path.
* **Strategies** (:data:`STRATEGY_SETUPS`), each with its chapter's parameters and
  hardware: ``none`` (the plain rollator: the braked walker, brakes never used);
  ``path_following`` (law (6.2) on the diff-drive walker, the robot alone); ``braking``,
  ``haptic``, ``braking_haptic`` (the §5.5.1 thresholds on the braked walker with the
  100 ms actuation delay of §5.3.2) and their ``_adaptive`` variants of braking and
  braking + haptic (``adaptive_thresholds = true``, the route's clearance profile from the
  map); ``simulated_passivity`` (Table 6.2 defaults, diff drive); ``variable_stiffness``
  (§7.5 defaults, front steering); ``probabilistic`` (§8.5 defaults, diff drive, truth
  localization: the sharp hysteresis of Remark 2).
* **Runs**: at most ``comparison.duration`` (60 s), ending past the path's end; a walker
  that touches an obstacle walks on (the people do not see the tables,
  ``stop_on_collision`` off, as ``guidance-comparison``), contacts counted. Every step is
  fed to a :class:`~sharewalk.metrics.comfort.ComfortWriter` (no log kept); core's
  ``interventions`` is renamed ``robot_takeovers`` in the records (:data:`TAKEOVERS`), the
  comfort metric's interventions being §5.5.1's device activations.
* **Rows**: per map and strategy, and pooled over both maps (``map = "all"``). Means over
  the runs (person x route); ``max_abs_l_y_m`` is the mean of each run's maximum and
  ``worst_abs_l_y_m`` the largest; ``min_clearance_m`` the mean of each run's minimum and
  ``worst_clearance_m`` the smallest.
* **Orderings** (summary ``orderings``, :data:`ORDERINGS`), on the pooled rows of the five
  strategies of Table 10.1: haptic the most comfortable (lowest ``discomfort_index``) and
  the least accurate (largest mean ``|l_y|``); braking the least comfortable of the
  mechanical guidances (braking, braking + haptic, simulated passivity, variable
  stiffness); variable stiffness the most gradual (fewest hand-overs per minute among
  them). Each verdict is the computed comparison, given for the comfort orderings part by
  part too (``by_part``: the jerk part is one sample per run). ``haptic_most_comfortable``
  holds by construction whenever haptic's intent mismatch and jerk are 0 (its people
  follow the cues in their intent and its brakes stay off), and says so
  (``definitional``). When one fails, ``why`` names the strategy that beat it and the
  numbers, and ``hypotheses`` the candidate causes with their premises checked on the
  numbers; the grip hypothesis for variable stiffness's accuracy is tested by a rerun
  with every grip below ``kappa_p_max`` (``probes``). Nothing is tuned.
* **Table 10.1**: competition ranks (ties share a rank); graduality among the mechanical
  guidances only (haptic never holds the authority).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._params import param, validate
from ..errors import InputError
from ..metrics.comfort import COMFORT_UNITS, ComfortParams, ComfortWriter
from ..users.population import PopulationParams, PopulationUser, trait_table
from .base import NO_PROGRESS, SETTINGS_SOURCE, ExperimentResult, Progress, register, std_column
from .chapter5 import LAB_ROUTES

#: Planned routes per map: (start place, start heading [rad], goal place); the lab's are
#: guidance-comparison's (:data:`.chapter5.LAB_ROUTES`, planned by :func:`.chapter5.lab_routes`).
ROUTES = {
    "lab": LAB_ROUTES,
    "department": (("room_b", math.pi / 2, "office"), ("crossing", 0.0, "hall")),
}
#: The five strategies of Table 10.1, in its order.
TABLE_STRATEGIES = ("braking", "haptic", "braking_haptic", "simulated_passivity", "variable_stiffness")
#: The mechanical guidances (the walker's own actuators act on the motion).
MECHANICAL = ("braking", "braking_haptic", "simulated_passivity", "variable_stiffness")
#: Every strategy of the experiment, in the table's order.
ALL_STRATEGIES = ("none", "path_following", *TABLE_STRATEGIES, "probabilistic", "braking_adaptive",
                  "braking_haptic_adaptive")

#: Table 10.1 of the thesis: strategy -> (advantages, disadvantages).
TABLE_10_1 = {
    "braking": ("cheapness, reliability", "comfort"),
    "haptic": ("comfort, versatility", "safety"),
    "braking_haptic": ("cheapness, comfort, reliability", "sharp authority allocation"),
    "simulated_passivity": ("potentialities of active actuation", "sharp authority allocation"),
    "variable_stiffness": ("graduality, comfort, accuracy", "front motors required"),
}
THESIS_PRINTED = {"braking": "Braking", "haptic": "Haptic", "braking_haptic": "Braking + haptic",
                  "simulated_passivity": "Simulated passivity", "variable_stiffness": "Variable stiffness"}


@dataclass(frozen=True)
class StrategySetup:
    """One strategy on its hardware: the plant's name, the controller for a path, the
    actuation delay [s] and the actuators it uses (cost proxy: each a pair)."""

    vehicle: str
    controller_for: Callable[[Any], Any]
    delay: float
    actuators: tuple[str, ...]
    adaptive: bool = False


def strategy_setups() -> dict[str, StrategySetup]:
    """Every strategy of :data:`ALL_STRATEGIES` (module docstring)."""
    from ..control.laws import AttitudeLaw, AttitudeLawParams
    from ..control.passivity import PassivityParams, SimulatedPassivity
    from ..control.probabilistic import ProbabilisticParams, ProbabilisticSharing
    from ..control.stiffness import StiffnessParams, VariableStiffness
    from ..control.strategies import UserOnly
    from ..models.geometry import WalkerGeometry
    from .chapter5 import ADAPTIVE_SUFFIX, DELAY_S, adaptive_guidance_strategies, guidance_strategies

    g = WalkerGeometry()
    five = guidance_strategies()
    adaptive = adaptive_guidance_strategies()
    return {
        "none": StrategySetup("braked", lambda p: UserOnly(p), DELAY_S, ()),
        "path_following": StrategySetup("diff_drive", lambda p: AttitudeLaw(p, AttitudeLawParams(), g), 0.0,
                                        ("rear motors",)),
        "braking": StrategySetup("braked", five["braking"], DELAY_S, ("brakes",)),
        "haptic": StrategySetup("braked", five["haptic"], DELAY_S, ("bracelets",)),
        "braking_haptic": StrategySetup("braked", five["braking_haptic"], DELAY_S, ("brakes", "bracelets")),
        "simulated_passivity": StrategySetup(
            "diff_drive", lambda p: SimulatedPassivity(p, PassivityParams(), axle_length=g.axle_length,
                                                       wheel_radius=g.wheel_radius), 0.0, ("rear motors",)),
        "variable_stiffness": StrategySetup(
            "front_steering", lambda p: VariableStiffness(p, StiffnessParams(), front_distance=g.front_distance),
            0.0, ("front steering motors",)),
        "probabilistic": StrategySetup("diff_drive", lambda p: ProbabilisticSharing(p, ProbabilisticParams(), g),
                                       0.0, ("rear motors",)),
        "braking_adaptive": StrategySetup("braked", adaptive["braking" + ADAPTIVE_SUFFIX], DELAY_S, ("brakes",),
                                          adaptive=True),
        "braking_haptic_adaptive": StrategySetup("braked", adaptive["braking_haptic" + ADAPTIVE_SUFFIX], DELAY_S,
                                                 ("brakes", "bracelets"), adaptive=True),
    }


@dataclass(frozen=True, kw_only=True)
class ComparisonOptions:
    """Option ``comparison``: what is compared."""

    maps: tuple[str, ...] = param(tuple(ROUTES), unit="", source="issue 20 (lab and department)",
                                  doc=f"maps whose routes are walked, of {list(ROUTES)}")
    strategies: tuple[str, ...] = param(ALL_STRATEGIES, unit="", source="issue 20 (and chapter 8, adaptive "
                                        "thresholds)", doc=f"strategies compared, of {list(ALL_STRATEGIES)}")
    users: int | None = param(None, unit="", source="issue 20 (at least 30)",
                              doc="simulated people (unset: --runs, default 30)", ge=1, le=10_000)
    routes_per_map: int | None = param(None, unit="", source="chosen", doc="walk only the first routes of each "
                                       "map (unset: all of them)", ge=1, le=100)
    duration: float = param(60.0, unit="s", source="chosen (the routes take 10-40 s)",
                            doc="longest run", gt=0.0, le=600.0)

    def __post_init__(self) -> None:
        validate(self)


def _walker(vehicle: str) -> Any:
    from ..models.walkers import WALKERS

    return WALKERS[vehicle]()


def plan_routes(maps: Sequence[str], per_map: int | None = None) -> list[dict[str, Any]]:
    """The planned routes of ``maps`` (the first ``per_map`` of each) with their worlds
    and clearance profiles."""
    from ..planning import load_bundled_map, plan_path
    from ..sim.world import World, clearance_profile
    from .chapter5 import lab_routes

    out = []
    for name in maps:
        if name == "lab":  # guidance-comparison's routes, planned as it plans them
            m, planned = lab_routes()
            planned = planned[:per_map]
        else:
            m = load_bundled_map(name)
            planned = []
            for start, heading, goal in ROUTES[name][:per_map]:
                x, y = m.places[start]
                planned.append((f"{start}->{goal}", plan_path(m, start=(x, y, heading), goal=goal).path,
                                (x, y, heading)))
        world = World(m.obstacle_polygons())
        for label, path, pose in planned:
            path.set_clearance(*clearance_profile(path, world))
            out.append({"map": name, "label": label, "path": path, "pose": tuple(pose), "world": world,
                        "length_m": float(path.length)})
    return out


def run_batch(setup: StrategySetup, route: dict[str, Any], users: int, seed: int, population: PopulationParams,
              comfort: ComfortParams, duration: float, progress: Callable[[float], None] | None = None,
              info: dict[str, Any] | None = None) -> tuple[list[dict[str, Any]], Any]:
    """One strategy on one route with ``users`` people (one batched simulation): each
    walker's core metrics merged with its comfort metrics, and the result."""
    from ..sim.loop import SimSettings, simulate_walkers

    walker = _walker(setup.vehicle)
    path = route["path"]
    user = PopulationUser(path, population, plant=walker.name, geometry=walker.geometry)
    settings = SimSettings(duration=duration, actuation_delay=setup.delay, log_every=1, stop_on_collision=False)
    writer = ComfortWriter(settings.dt, comfort)
    r = simulate_walkers(path, walker, user, setup.controller_for(path), np.tile(route["pose"], (users, 1)),
                         settings, seed=seed, world=route["world"], keep_log=False, writers=[writer],
                         progress=progress, info=info)
    per = []
    for m, c in zip(r.per_walker, writer.metrics(), strict=True):
        core = dict(m)
        # core's "interventions" (user-to-robot hand-overs, one at t = 0 if the robot starts in control) under
        # a name of its own: the comfort metric's interventions_per_min are §5.5.1's device activations
        core[TAKEOVERS] = core.pop("interventions", None)
        per.append({**core, **c})
    return per, r


#: The key of core's ``interventions`` in the records (module docstring of sharewalk.metrics.core).
TAKEOVERS = "robot_takeovers"


def _values(records: list[dict[str, Any]], key: str, scale: float = 1.0) -> np.ndarray:
    return np.array([scale * float(m[key]) for m in records if m.get(key) is not None], dtype=float)


def _mean(records: list[dict[str, Any]], key: str, scale: float = 1.0) -> float | None:
    v = _values(records, key, scale)
    return float(v.mean()) if len(v) else None


def _extreme_value(records: list[dict[str, Any]], key: str, pick: Callable[..., Any]) -> float | None:
    v = _values(records, key)
    return float(pick(v)) if len(v) else None


def _std(records: list[dict[str, Any]], key: str, scale: float = 1.0) -> float | None:
    v = _values(records, key, scale)
    return float(v.std(ddof=1)) if len(v) > 1 else (0.0 if len(v) else None)


#: Comfort parts averaged into the table (the per-walker keys of sharewalk.metrics.comfort).
COMFORT_COLUMNS = ("discomfort_index", "intent_mismatch", "intervention_share", "jerk_share", "intent_mismatch_mps",
                   "speed_mismatch_mps",
                   "turn_mismatch_radps", "interventions_per_min", "handovers_per_min", "cue_onsets_per_min",
                   "sharp_releases_per_min",
                   "authority_variation_per_min", "peak_jerk_mps3")

COLUMNS = ["map", "strategy", "vehicle", "runs",
           # accuracy
           "mean_abs_l_y_m", "mean_abs_l_y_std_m", "max_abs_l_y_m", "worst_abs_l_y_m",
           # safety
           "runs_with_contact_percent", "min_clearance_m", "worst_clearance_m",
           # comfort
           "discomfort_index", std_column("discomfort_index"), *COMFORT_COLUMNS[1:],
           # authority
           "robot_share_percent", "robot_time_percent",
           # cost
           "actuators", "actuator_units", "actuator_active_percent",
           "completed_percent"]
UNITS = {**COMFORT_UNITS}


def table_row(map_name: str, strategy: str, setup: StrategySetup, records: list[dict[str, Any]]) -> dict[str, Any]:
    """One row of the table over the runs ``records`` (module docstring)."""
    row: dict[str, Any] = {"map": map_name, "strategy": strategy, "vehicle": setup.vehicle, "runs": len(records),
                           "mean_abs_l_y_m": _mean(records, "mean_abs_lateral_error_m"),
                           "mean_abs_l_y_std_m": _std(records, "mean_abs_lateral_error_m"),
                           "max_abs_l_y_m": _mean(records, "max_abs_lateral_error_m"),
                           "worst_abs_l_y_m": _extreme_value(records, "max_abs_lateral_error_m", max),
                           "runs_with_contact_percent": 100.0 * float(np.mean([m["collisions"] > 0
                                                                               for m in records])),
                           "min_clearance_m": _mean(records, "min_clearance_m"),
                           "worst_clearance_m": _extreme_value(records, "min_clearance_m", min)}
    for key in COMFORT_COLUMNS:
        row[key] = _mean(records, key)
    row[std_column("discomfort_index")] = _std(records, "discomfort_index")
    row["robot_share_percent"] = _mean(records, "mean_robot_authority", 100.0)
    row["robot_time_percent"] = _mean(records, "robot_authority_fraction", 100.0)
    row["actuators"] = " + ".join(setup.actuators) if setup.actuators else "none"
    row["actuator_units"] = 2 * len(setup.actuators)
    active = [max(float(m.get("robot_authority_fraction") or 0.0), float(m.get("haptic_time_fraction") or 0.0))
              for m in records]
    row["actuator_active_percent"] = 100.0 * float(np.mean(active)) if setup.actuators else 0.0
    row["completed_percent"] = 100.0 * float(np.mean([bool(m["completed"]) for m in records]))
    return row


#: The summands of ``discomfort_index`` (sharewalk.metrics.comfort), by part name.
PARTS = {"intent_mismatch": "intent_mismatch", "interventions": "intervention_share", "peak_jerk": "jerk_share"}


def comfort_parts(row: dict[str, Any]) -> dict[str, float]:
    """The three summands of a row's mean ``discomfort_index`` (they add up to it)."""
    return {part: row[key] for part, key in PARTS.items()}


def _extreme(by: dict[str, dict[str, Any]], names: Sequence[str], key: str, largest: bool) -> tuple[str, bool]:
    """The strategy of ``names`` with the largest (or smallest) ``key`` and whether it is
    strictly so (no tie)."""
    vals = {n: by[n][key] for n in names}
    best = (max if largest else min)(vals, key=lambda n: vals[n])
    strict = all((vals[n] < vals[best]) if largest else (vals[n] > vals[best]) for n in names if n != best)
    return best, strict


#: The thesis's orderings: name -> (claimed strategy, among, column, largest, thesis's words).
ORDERINGS = {
    "haptic_most_comfortable": ("haptic", TABLE_STRATEGIES, "discomfort_index", False,
                                "haptic guidance: the followed trajectory is definitely the most comfortable "
                                "(§10.1, Table 10.1: comfort)"),
    "haptic_least_accurate": ("haptic", TABLE_STRATEGIES, "mean_abs_l_y_m", True,
                              "haptic guidance: the control of the motion is totally entrusted to the user "
                              "(§10.1; Table 5.3: the largest |l_y|)"),
    "braking_least_comfortable_mechanical": ("braking", MECHANICAL, "discomfort_index", True,
                                             "braking guidance: the offered comfort is inferior to all the "
                                             "other guidance systems (§10.1, Table 10.1: comfort)"),
    "variable_stiffness_most_gradual": ("variable_stiffness", MECHANICAL, "handovers_per_min", False,
                                        "variable stiffness: a gradual transition of the control authority "
                                        "(§10.1, Table 10.1: graduality)"),
}


def _definitional(name: str, by: dict[str, dict[str, Any]]) -> str | None:
    """Why an ordering holds by construction (``None`` if it does not): haptic's people
    follow its cues in their intent and its walker's brakes stay off, so its intent
    mismatch and jerk are exactly 0 and its index is only its cue onsets' share."""
    if name != "haptic_most_comfortable" or "haptic" not in by:
        return None
    h = by["haptic"]
    if h["intent_mismatch"] == 0.0 and h["jerk_share"] == 0.0:
        return ("definitional: haptic runs on the braked walker with its brakes off and the people's intent is the "
                "one after the cue they follow, so its intent mismatch and peak jerk are exactly 0 and its index "
                f"({h['discomfort_index']:.3g}) is only its cue onsets x T_r / 60 ({h['cue_onsets_per_min']:.3g} per "
                "minute); any strategy that acts on the motion at all scores more. The verdict restates the "
                "metric's definition, it does not measure the bracelets' comfort")
    return None


def orderings(by: dict[str, dict[str, Any]], checks: dict[str, Callable[[dict[str, Any]], list[dict[str, Any]]]]
              | None = None) -> dict[str, dict[str, Any]]:
    """The thesis's orderings (:data:`ORDERINGS`) on the pooled rows ``by`` (strategy ->
    row), each with its verdict, the numbers, the verdict on each part of the comfort index
    (``by_part``, for the comfort orderings: the index's jerk part is one sample per run),
    whether it holds by construction (``definitional``) and, when it fails, ``why`` (the
    strategy that beat it and the numbers) and ``hypotheses``: what ``checks[name](entry)``
    returns, each a candidate cause with its premise checked on the numbers (never fixed
    text). Orderings whose strategies were not all run are left out."""
    out: dict[str, dict[str, Any]] = {}
    for name, (claimed, among, key, largest, thesis) in ORDERINGS.items():
        if not all(s in by for s in among):
            continue
        best, strict = _extreme(by, among, key, largest)
        holds = best == claimed and strict
        entry: dict[str, Any] = {
            "thesis": thesis, "strategy": claimed, "among": list(among), "column": key,
            "criterion": f"{claimed} has the strictly {'largest' if largest else 'smallest'} {key} of {list(among)}",
            "measured": {s: by[s][key] for s in among}, "extreme": best, "holds": bool(holds),
            "definitional": _definitional(name, by)}
        if key == "discomfort_index":
            entry["by_part"] = {}
            for part, column in PARTS.items():
                b, st = _extreme(by, among, column, largest)
                entry["by_part"][part] = {"holds": bool(b == claimed and st), "extreme": b,
                                          "measured": {s: by[s][column] for s in among}}
        if key == "handovers_per_min":  # graduality both ways: the robot letting go at once too
            b, st = _extreme(by, among, "sharp_releases_per_min", largest)
            entry["releases"] = {"holds": bool(b == claimed and st), "extreme": b,
                                 "measured": {s: by[s]["sharp_releases_per_min"] for s in among}}
        if not holds:
            entry["why"] = comparison_text(by, claimed, best, key, strict)
            entry["hypotheses"] = (checks or {}).get(name, lambda e: [])(entry)
        out[name] = entry
    return out


def comparison_text(by: dict[str, dict[str, Any]], claimed: str, best: str, key: str, strict: bool) -> str:
    """The numbers of a failing ordering: the strategy that beat the claimed one and, for
    the comfort index, the part that makes most of the difference (facts, no cause)."""
    if best == claimed and not strict:
        return f"{claimed} ties with another strategy on {key}"
    a, b = by[claimed], by[best]
    text = f"{best} has the more extreme {key} ({b[key]:.4g}, against {claimed}'s {a[key]:.4g})"
    if key == "discomfort_index":
        pa, pb = comfort_parts(a), comfort_parts(b)
        diff = {k: pa[k] - pb[k] for k in pa}
        part = max(diff, key=lambda k: abs(diff[k]))
        text += ("; the part that differs most: " + part + " (parts " + ", ".join(
            f"{k} {pa[k]:.3g} vs {pb[k]:.3g}" for k in pa) + f", {claimed} vs {best})")
        if part == "interventions":
            text += (f": hand-overs {a['handovers_per_min']:.3g} vs {b['handovers_per_min']:.3g} per minute, "
                     f"cue onsets {a['cue_onsets_per_min']:.3g} vs {b['cue_onsets_per_min']:.3g} per minute")
        elif part == "peak_jerk":
            text += (f": peak added jerk {a['peak_jerk_mps3']:.3g} vs {b['peak_jerk_mps3']:.3g} m/s^3 (one sample "
                     "per run, the sharpest jolt)")
        else:
            text += (f": turning-rate mismatch {a['turn_mismatch_radps']:.3g} vs {b['turn_mismatch_radps']:.3g} "
                     f"rad/s, speed mismatch {a['speed_mismatch_mps']:.3g} vs {b['speed_mismatch_mps']:.3g} m/s")
    elif key == "handovers_per_min":
        text += (f"; hand-overs (a brake engaging or switching wheel, the robot's share rising by at least half "
                 f"within one step): {claimed} {a[key]:.3g}, {best} {b[key]:.3g} per minute; robot share "
                 f"{a['robot_share_percent']:.3g} % vs {b['robot_share_percent']:.3g} %")
    elif key == "mean_abs_l_y_m":
        text += (f"; robot share {b['robot_share_percent']:.3g} % (against {a['robot_share_percent']:.3g} %), runs "
                 f"with a contact {b['runs_with_contact_percent']:.3g} % (against "
                 f"{a['runs_with_contact_percent']:.3g} %), completed {b['completed_percent']:.3g} % (against "
                 f"{a['completed_percent']:.3g} %)")
    return text


def competition_ranks(values: dict[str, float], largest_first: bool = False) -> dict[str, int]:
    """Standard competition ranks (1224): equal values share the best rank."""
    return {s: 1 + sum(1 for w in values.values() if (w > v if largest_first else w < v))
            for s, v in values.items()}


def table_10_1(by: dict[str, dict[str, Any]], order: dict[str, dict[str, Any]]) -> tuple[list[dict[str, Any]], str]:
    """Table 10.1 with the numbers beside the thesis's words: rows and Markdown. Ranks are
    competition ranks (ties share one); graduality is ranked among the mechanical
    guidances only (haptic never holds the authority: it has no hand-overs to be gradual
    about)."""
    present = [s for s in TABLE_STRATEGIES if s in by]
    mechanical = [s for s in MECHANICAL if s in by]

    def rank(key: str, among: Sequence[str]) -> dict[str, int]:
        return competition_ranks({s: by[s][key] for s in among})

    comfort_rank = rank("discomfort_index", present)
    accuracy_rank = rank("mean_abs_l_y_m", present)
    safety_rank = rank("runs_with_contact_percent", present)
    gradual_rank = rank("handovers_per_min", mechanical)
    rows = []
    for s in present:
        r = by[s]
        adv, dis = TABLE_10_1[s]
        rows.append({"strategy": THESIS_PRINTED[s], "thesis_advantages": adv, "thesis_disadvantages": dis,
                     "discomfort_index": r["discomfort_index"], "comfort_rank": comfort_rank[s],
                     "mean_abs_l_y_m": r["mean_abs_l_y_m"], "accuracy_rank": accuracy_rank[s],
                     "runs_with_contact_percent": r["runs_with_contact_percent"], "safety_rank": safety_rank[s],
                     "handovers_per_min": r["handovers_per_min"], "graduality_rank": gradual_rank.get(s),
                     "robot_share_percent": r["robot_share_percent"], "actuators": r["actuators"],
                     "actuator_units": r["actuator_units"]})
    n = len(present)
    lines = ["# Table 10.1 in numbers", "",
             f"The thesis's words (Table 10.1) beside the measured values, pooled over every route and person; "
             f"competition ranks among the {n} strategies (1 = most comfortable / accurate / safe; ties share a "
             f"rank); graduality ranked among the {len(mechanical)} mechanical guidances only (1 = fewest "
             "hand-overs; haptic never holds the authority, so it is not ranked).", "",
             "| strategy | advantages (thesis) | disadvantages (thesis) | discomfort index (rank) | mean \\|l_y\\| [m] "
             "(rank) | runs with contact [%] (rank) | hand-overs [1/min] (graduality rank) | robot share [%] | "
             "actuators |", "|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        g = "-" if row["graduality_rank"] is None else row["graduality_rank"]
        lines.append(f"| {row['strategy']} | {row['thesis_advantages']} | {row['thesis_disadvantages']} | "
                     f"{row['discomfort_index']:.3g} ({row['comfort_rank']}) | {row['mean_abs_l_y_m']:.3g} "
                     f"({row['accuracy_rank']}) | {row['runs_with_contact_percent']:.3g} ({row['safety_rank']}) | "
                     f"{row['handovers_per_min']:.3g} ({g}) | {row['robot_share_percent']:.3g} | "
                     f"{row['actuators']} ({row['actuator_units']}) |")
    if order:
        lines += ["", "Orderings the thesis states:", ""]
        for name, o in order.items():
            verdict = "holds" if o["holds"] else "does NOT hold"
            measured = ", ".join(f"{k} {v:.3g}" for k, v in o["measured"].items())
            line = f"- `{name}` {verdict}: {o['criterion']} ({measured})"
            if o.get("definitional"):
                line += f". **By construction** ({o['definitional']})"
            if "releases" in o:
                r = o["releases"]
                line += (". On sharp releases (the share falling by half within a step; " + ", ".join(
                    f"{k} {v:.3g}" for k, v in r["measured"].items()) + ") it "
                    + ("holds" if r["holds"] else f"does not ({r['extreme']})"))
            if "by_part" in o:
                line += ". Part by part: " + ", ".join(
                    f"{part} {'holds' if v['holds'] else 'does not (' + v['extreme'] + ')'}"
                    for part, v in o["by_part"].items())
            if not o["holds"]:
                line += f". Numbers: {o['why']}"
                for h in o.get("hypotheses", []):
                    line += f". Hypothesis ({h['verdict']}): {h['hypothesis']}; check: {h['check']}"
            lines.append(line)
    return rows, "\n".join(lines) + "\n"


@register("strategy-comparison", "Every strategy on the same routes and people, with one comfort metric "
          "(Table 10.1 in numbers)", "Table 10.1 and §10.2", default_runs=30,
          options={"comparison": ComparisonOptions, "population": PopulationParams, "comfort": ComfortParams},
          columns=COLUMNS)
def strategy_comparison(runs: int, seed: int, comparison: ComparisonOptions | None = None,
                        population: PopulationParams | None = None, comfort: ComfortParams | None = None,
                        progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """``runs`` people (or ``comparison.users``) on every route of ``comparison.maps``
    with every strategy of ``comparison.strategies`` (module docstring)."""
    opts = comparison or ComparisonOptions()
    pop = population or PopulationParams()
    cp = comfort or ComfortParams()
    problems = [("comparison.maps", f"unknown map {m!r}; expected some of {list(ROUTES)}")
                for m in opts.maps if m not in ROUTES]
    problems += [("comparison.strategies", f"unknown strategy {s!r}; expected some of {list(ALL_STRATEGIES)}")
                 for s in opts.strategies if s not in ALL_STRATEGIES]
    if not opts.maps:
        problems.append(("comparison.maps", "expected at least one map"))
    if not opts.strategies:
        problems.append(("comparison.strategies", "expected at least one strategy"))
    if problems:
        raise InputError(problems, SETTINGS_SOURCE)
    maps = list(dict.fromkeys(opts.maps))
    strategies = [s for s in ALL_STRATEGIES if s in opts.strategies]
    users = int(opts.users if opts.users is not None else runs)
    routes = plan_routes(maps, opts.routes_per_map)
    setups = strategy_setups()
    vehicles = dict.fromkeys(setups[s].vehicle for s in strategies)
    baseline_runs = sum(1 for v in vehicles if not (v == "braked" and "none" in strategies))
    progress.expect((len(strategies) + baseline_runs) * len(routes) * users)

    records: dict[tuple[str, str], list[dict[str, Any]]] = {}
    timing: dict[str, float] = {s: 0.0 for s in strategies}
    walker_steps: dict[str, float] = {s: 0.0 for s in strategies}
    for strategy in strategies:
        setup = setups[strategy]
        for route in routes:
            t0 = time.perf_counter()
            per, r = run_batch(setup, route, users, seed, pop, cp, opts.duration,
                               progress=progress.simulation(users),
                               info={"strategy": strategy, "route": route["label"], "map": route["map"]})
            timing[strategy] += time.perf_counter() - t0
            walker_steps[strategy] += sum(float(m["duration_s"]) for m in per) / r.settings.dt
            for m in per:
                m["route"] = route["label"]
            records.setdefault((route["map"], strategy), []).extend(per)
    # the plain walker of every plant used: its own share of the comfort parts (a passive steering
    # column lags the person's hands; braked and diff-drive walkers do exactly what they are told)
    baselines: dict[str, dict[str, Any]] = {}
    for vehicle in dict.fromkeys(setups[s].vehicle for s in strategies):
        if vehicle == "braked" and "none" in strategies:
            plain = [w for m in maps for w in records[(m, "none")]]
        else:
            plain = []
            bare = StrategySetup(vehicle, setups["none"].controller_for, 0.0, ())
            key = f"plain_{vehicle}"
            timing[key], walker_steps[key] = 0.0, 0.0
            for route in routes:
                t0 = time.perf_counter()
                per, r = run_batch(bare, route, users, seed, pop, cp, opts.duration,
                                   progress=progress.simulation(users))
                timing[key] += time.perf_counter() - t0
                walker_steps[key] += sum(float(m["duration_s"]) for m in per) / r.settings.dt
                plain.extend(per)
        baselines[vehicle] = {k: _mean(plain, k) for k in COMFORT_COLUMNS}
    rows = [table_row(m, s, setups[s], records[(m, s)]) for m in maps for s in strategies]
    pooled = {s: table_row("all", s, setups[s], [w for m in maps for w in records[(m, s)]]) for s in strategies}
    if len(maps) > 1:
        rows += list(pooled.values())
    from ..control.stiffness import StiffnessParams

    probes: dict[str, Any] = {}

    def grip_probe(entry: dict[str, Any]) -> list[dict[str, Any]]:
        """haptic_least_accurate: is variable stiffness less accurate because the people's
        grip is stiffer than the compliant steering's kappa_p_max? Rerun it with every grip
        below kappa_p_max (same people otherwise) and see."""
        if "variable_stiffness" not in pooled or "haptic" not in pooled:
            return []
        vs, hap = pooled["variable_stiffness"], pooled["haptic"]
        if not vs["mean_abs_l_y_m"] > hap["mean_abs_l_y_m"]:
            return []
        kappa = StiffnessParams().kappa_p_max
        softest = pop.hand_stiffness * (1.0 - pop.spread)
        k_probe = 0.8 * kappa / (1.0 + pop.spread)  # the stiffest person at 80 % of kappa_p_max
        soft = dataclasses.replace(pop, hand_stiffness=k_probe)
        per_probe: list[dict[str, Any]] = []
        t0 = time.perf_counter()
        for route in routes:
            per, r = run_batch(setups["variable_stiffness"], route, users, seed, soft, cp, opts.duration)
            walker_steps["probe_soft_grip"] = walker_steps.get("probe_soft_grip", 0.0) + sum(
                float(m["duration_s"]) for m in per) / r.settings.dt
            per_probe.extend(per)
        timing["probe_soft_grip"] = time.perf_counter() - t0
        row = table_row("all", "variable_stiffness", setups["variable_stiffness"], per_probe)
        probes["variable_stiffness_soft_grip"] = {"hand_stiffness_nm_per_rad": k_probe, **row}
        supported = row["mean_abs_l_y_m"] <= hap["mean_abs_l_y_m"]
        check = (f"variable stiffness rerun with K_h {k_probe:.3g} N m/rad nominal (every person below kappa_p_max "
                 f"{kappa:g}): mean |l_y| {row['mean_abs_l_y_m']:.3g} m (was {vs['mean_abs_l_y_m']:.3g}; haptic "
                 f"{hap['mean_abs_l_y_m']:.3g}), runs with contact {row['runs_with_contact_percent']:.3g} % (was "
                 f"{vs['runs_with_contact_percent']:.3g} %), robot share {row['robot_share_percent']:.3g} % (was "
                 f"{vs['robot_share_percent']:.3g} %), hand-overs {row['handovers_per_min']:.3g} per minute (was "
                 f"{vs['handovers_per_min']:.3g})")
        if not supported:
            check += ("; so the grip is not the cause: with a grip softer than the compliance variable stiffness "
                      "is still less accurate than haptic")
        return [{"strategy": "variable_stiffness",
                 "hypothesis": (f"the people's grip (K_h {pop.hand_stiffness:g} N m/rad nominal, +-"
                                f"{100 * pop.spread:g} %) is stiffer than the compliant steering's largest stiffness "
                                f"kappa_p_max {kappa:g} N m/rad of (7.16), so a drifting person overpowers the "
                                "compliance"),
                 "premise": f"the softest grip {softest:.3g} N m/rad > kappa_p_max {kappa:g} N m/rad",
                 "premise_holds": bool(softest > kappa), "check": check,
                 "verdict": "supported by the probe" if supported else "not supported by the probe"}]

    def cue_overshoot(entry: dict[str, Any]) -> list[dict[str, Any]]:
        """braking_least_comfortable_mechanical: braking + haptic scoring worse than braking
        because the cues make the people turn into more brake actions?"""
        if entry["extreme"] != "braking_haptic":
            return []
        a, b = pooled["braking"], pooled["braking_haptic"]
        more_brakes = b["handovers_per_min"] > a["handovers_per_min"]
        part = max(PARTS, key=lambda k: abs(b[PARTS[k]] - a[PARTS[k]]))
        consistent = more_brakes and part == "interventions"
        return [{"strategy": "braking_haptic",
                 "hypothesis": ("the bracelets' cues make the people turn and the brakes then act on the overshoot, "
                                "so the cue onsets add to more brake actions"),
                 "premise": (f"braking + haptic has more brake actions ({b['handovers_per_min']:.3g} against "
                             f"{a['handovers_per_min']:.3g} per minute) and the interventions are the part that "
                             f"differs most (it is {part})"),
                 "premise_holds": bool(consistent),
                 "check": (f"cue onsets {b['cue_onsets_per_min']:.3g} per minute; interventions part "
                           f"{b['intervention_share']:.3g} vs {a['intervention_share']:.3g}, jerk part "
                           f"{b['jerk_share']:.3g} vs {a['jerk_share']:.3g}, mismatch part {b['intent_mismatch']:.3g}"
                           f" vs {a['intent_mismatch']:.3g}; no counterfactual run"),
                 "verdict": "consistent with the numbers, untested" if consistent else "not supported"}]

    order = orderings(pooled, {"haptic_least_accurate": grip_probe,
                               "braking_least_comfortable_mechanical": cue_overshoot})
    t10_rows, t10_md = table_10_1(pooled, order)
    sim_time = sum(timing.values())
    steps = sum(walker_steps.values())
    summary: dict[str, Any] = {
        "users": users, "maps": maps, "strategies": strategies,
        "routes": [{"map": r["map"], "route": r["label"], "start": list(r["pose"]), "length_m": r["length_m"]}
                   for r in routes],
        "runs_per_strategy": users * len(routes),
        "orderings": order,
        "orderings_hold": {k: v["holds"] for k, v in order.items()},
        "failing_orderings": [k for k, v in order.items() if not v["holds"]],
        "table_10_1": t10_rows, "table_10_1_markdown": t10_md,
        "comfort_metric": {"definition": "discomfort_index = intent_mismatch + interventions_per_min / 60 * "
                                         "reaction_time + peak added jerk * T^2 / mean intended speed, T = "
                                         "round(jerk_window / dt) dt (sharewalk.metrics.comfort)",
                           "jerk_share_is_one_sample": "the jerk part is each run's maximum (one sample per run): "
                                                       "read it as the worst jolt; the orderings' by_part gives "
                                                       "the verdict on each part alone",
                           "params": {"handle_forward_m": cp.handle_forward, "handle_half_width_m": cp.handle_half_width,
                                      "jerk_window_s": cp.jerk_window, "sharp_handover": cp.sharp_handover,
                                      "reaction_time_s": cp.reaction_time, "min_speed_mps": cp.min_speed},
                           "parts_pooled": {s: comfort_parts(r) for s, r in pooled.items()}},
        "plain_walker_baselines": baselines,
        "probes": probes,
        "hardware": {s: {"vehicle": setups[s].vehicle, "actuation_delay_s": setups[s].delay,
                         "actuators": list(setups[s].actuators)} for s in strategies},
        "population": trait_table(PopulationUser(routes[0]["path"], pop).traits(users, seed)),
        "simulation_wall_time_s": timing, "walker_steps": walker_steps,
        "walker_steps_per_s": steps / sim_time if sim_time > 0 else None,
        "notes": ["the people are the same in every strategy (paired); they never see the obstacles",
                  "haptic runs on the braked walker with its brakes unused (the bracelets are its only actuators)",
                  "none is the braked walker with no guidance: every comfort part is 0 by definition",
                  "haptic_most_comfortable is definitional when haptic's intent mismatch and jerk are 0 (its people "
                  "follow the cues in their intent, its brakes stay off): see orderings.haptic_most_comfortable."
                  "definitional",
                  f"{TAKEOVERS} in the records is sharewalk.metrics.core's interventions (user-to-robot hand-overs); "
                  "interventions_per_min is the comfort metric's (brake and bracelet activations, sharp rises of "
                  "the robot's share); handovers_per_min x minutes equals braking_actions on the braked walker "
                  "and cue_onsets_per_min x minutes equals haptic_activations",
                  "hypotheses of failing orderings are checked where a cheap check exists (probes)",
                  "plain_walker_baselines: the comfort parts of each plant with no guidance (the front-steering "
                  "column lags the person's hands, so part of variable_stiffness's mismatch is the column's own; "
                  "its added jerk is about 0)",
                  "probabilistic uses truth localization (Remark 2: the sharp hysteresis on |e_theta|)"],
    }

    figures: dict[str, Callable[[], Any]] = {}

    def radar():
        from ..viz.comparison import plot_comparison_radar

        return plot_comparison_radar(list(pooled.values()), title=f"strategy comparison ({', '.join(maps)}; "
                                                                  f"{users} people)")

    figures["radar"] = radar

    result = ExperimentResult("strategy-comparison", "Every strategy on the same routes and people (Table 10.1 "
                              "in numbers)", rows, COLUMNS, summary, figures, units=UNITS,
                              documents={"table10_1.md": t10_md})
    result.runs["records"] = records
    return result
