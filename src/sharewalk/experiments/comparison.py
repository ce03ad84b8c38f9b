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
  fed to a :class:`~sharewalk.metrics.comfort.ComfortWriter` (no log kept).
* **Rows**: per map and strategy, and pooled over both maps (``map = "all"``). Means over
  the runs (person x route); ``max_abs_l_y_m`` is the mean of each run's maximum and
  ``worst_abs_l_y_m`` the largest; ``min_clearance_m`` the mean of each run's minimum and
  ``worst_clearance_m`` the smallest.
* **Orderings** (summary ``orderings``), on the pooled rows of the five strategies of
  Table 10.1: haptic the most comfortable (lowest ``discomfort_index``) and the least
  accurate (largest mean ``|l_y|``); braking the least comfortable of the mechanical
  guidances (braking, braking + haptic, simulated passivity, variable stiffness); variable
  stiffness the most gradual (fewest sharp hand-overs per minute among them). Each
  verdict is the computed comparison; when one fails, the summary names the strategy that
  beat it, the numbers and the comfort part that makes the difference. Nothing is tuned.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._params import param, validate
from ..errors import InputError
from ..metrics.comfort import COMFORT_UNITS, ComfortParams, ComfortWriter
from ..users.population import PopulationParams, PopulationUser, trait_table
from .base import NO_PROGRESS, SETTINGS_SOURCE, ExperimentResult, Progress, register, std_column

D = math.radians

#: Planned routes per map: (start place, start heading [rad], goal place).
ROUTES = {
    "lab": (("home", 0.0, "corner_ne"), ("corner_se", math.pi, "corner_nw"), ("corner_nw", 0.0, "corner_se")),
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

    out = []
    for name in maps:
        m = load_bundled_map(name)
        world = World(m.obstacle_polygons())
        for start, heading, goal in ROUTES[name][:per_map]:
            x, y = m.places[start]
            path = plan_path(m, start=(x, y, heading), goal=goal).path
            path.set_clearance(*clearance_profile(path, world))
            out.append({"map": name, "label": f"{start}->{goal}", "path": path, "pose": (x, y, heading),
                        "world": world, "length_m": float(path.length)})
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
    writer = ComfortWriter(SimSettings().dt, comfort)
    settings = SimSettings(duration=duration, actuation_delay=setup.delay, log_every=1, stop_on_collision=False)
    r = simulate_walkers(path, walker, user, setup.controller_for(path), np.tile(route["pose"], (users, 1)),
                         settings, seed=seed, world=route["world"], keep_log=False, writers=[writer],
                         progress=progress, info=info)
    per = [{**dict(m), **c} for m, c in zip(r.per_walker, writer.metrics(), strict=True)]
    return per, r


def _values(records: list[dict[str, Any]], key: str, scale: float = 1.0) -> np.ndarray:
    return np.array([scale * float(m[key]) for m in records if m.get(key) is not None], dtype=float)


def _mean(records: list[dict[str, Any]], key: str, scale: float = 1.0) -> float | None:
    v = _values(records, key, scale)
    return float(v.mean()) if len(v) else None


def _std(records: list[dict[str, Any]], key: str, scale: float = 1.0) -> float | None:
    v = _values(records, key, scale)
    return float(v.std(ddof=1)) if len(v) > 1 else (0.0 if len(v) else None)


#: Comfort parts averaged into the table (the per-walker keys of sharewalk.metrics.comfort).
COMFORT_COLUMNS = ("discomfort_index", "intent_mismatch", "intervention_share", "jerk_share", "intent_mismatch_mps",
                   "speed_mismatch_mps",
                   "turn_mismatch_radps", "interventions_per_min", "handovers_per_min", "cue_onsets_per_min",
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
                           "worst_abs_l_y_m": float(_values(records, "max_abs_lateral_error_m").max()),
                           "runs_with_contact_percent": 100.0 * float(np.mean([m["collisions"] > 0
                                                                               for m in records])),
                           "min_clearance_m": _mean(records, "min_clearance_m"),
                           "worst_clearance_m": float(_values(records, "min_clearance_m").min())}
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


def orderings(by: dict[str, dict[str, Any]], explanations: dict[str, str] | None = None
              ) -> dict[str, dict[str, Any]]:
    """The thesis's orderings on the pooled rows ``by`` (strategy -> row), each with its
    verdict, the numbers and, when it fails, the likely cause (with ``explanations`` of
    the strategy that comes out extreme instead, by name). Orderings whose strategies
    were not all run are left out."""
    checks = {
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
    out: dict[str, dict[str, Any]] = {}
    for name, (claimed, among, key, largest, thesis) in checks.items():
        if not all(s in by for s in among):
            continue
        best, strict = _extreme(by, among, key, largest)
        holds = best == claimed and strict
        entry: dict[str, Any] = {
            "thesis": thesis, "strategy": claimed, "among": list(among), "column": key,
            "criterion": f"{claimed} has the strictly {'largest' if largest else 'smallest'} {key} of {list(among)}",
            "measured": {s: by[s][key] for s in among}, "extreme": best, "holds": bool(holds)}
        if not holds:
            entry["likely_cause"] = likely_cause(by, claimed, best, key, strict)
            if best != claimed and best in (explanations or {}):
                entry["likely_cause"] += "; " + explanations[best]
        out[name] = entry
    return out


def likely_cause(by: dict[str, dict[str, Any]], claimed: str, best: str, key: str, strict: bool) -> str:
    """Why an ordering fails: the strategy that beat the claimed one and, for the
    comfort index, the part that makes most of the difference."""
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
            text += (f": sharp hand-overs {a['handovers_per_min']:.3g} vs {b['handovers_per_min']:.3g} per minute, "
                     f"cue onsets {a['cue_onsets_per_min']:.3g} vs {b['cue_onsets_per_min']:.3g} per minute")
        elif part == "peak_jerk":
            text += (f": peak jerk {a['peak_jerk_mps3']:.3g} vs {b['peak_jerk_mps3']:.3g} m/s^3 (one event per run, "
                     "the sharpest jolt: a brake lock, a motor window opening, a rigid-mode switch)")
        else:
            text += (f": turning-rate mismatch {a['turn_mismatch_radps']:.3g} vs {b['turn_mismatch_radps']:.3g} "
                     f"rad/s, speed mismatch {a['speed_mismatch_mps']:.3g} vs {b['speed_mismatch_mps']:.3g} m/s")
    elif key == "handovers_per_min":
        text += (f"; sharp hand-overs (the robot's share jumping by at least half within one step): {claimed} "
                 f"{a[key]:.3g}, {best} {b[key]:.3g} per minute; robot share {a['robot_share_percent']:.3g} % vs "
                 f"{b['robot_share_percent']:.3g} %")
    elif key == "mean_abs_l_y_m":
        text += (f"; {best} leaves the person further from the path: robot share {b['robot_share_percent']:.3g} % "
                 f"(against {a['robot_share_percent']:.3g} %), runs with a contact "
                 f"{b['runs_with_contact_percent']:.3g} % (against {a['runs_with_contact_percent']:.3g} %), "
                 f"completed {b['completed_percent']:.3g} %")
    return text


def table_10_1(by: dict[str, dict[str, Any]], order: dict[str, dict[str, Any]]) -> tuple[list[dict[str, Any]], str]:
    """Table 10.1 with the numbers beside the thesis's words: rows and Markdown."""
    present = [s for s in TABLE_STRATEGIES if s in by]

    def rank(key: str, largest_first: bool) -> dict[str, int]:
        ordered = sorted(present, key=lambda s: by[s][key], reverse=largest_first)
        return {s: ordered.index(s) + 1 for s in present}

    comfort_rank = rank("discomfort_index", False)
    accuracy_rank = rank("mean_abs_l_y_m", False)
    safety_rank = rank("runs_with_contact_percent", False)
    gradual_rank = rank("handovers_per_min", False)
    rows = []
    for s in present:
        r = by[s]
        adv, dis = TABLE_10_1[s]
        rows.append({"strategy": THESIS_PRINTED[s], "thesis_advantages": adv, "thesis_disadvantages": dis,
                     "discomfort_index": r["discomfort_index"], "comfort_rank": comfort_rank[s],
                     "mean_abs_l_y_m": r["mean_abs_l_y_m"], "accuracy_rank": accuracy_rank[s],
                     "runs_with_contact_percent": r["runs_with_contact_percent"], "safety_rank": safety_rank[s],
                     "handovers_per_min": r["handovers_per_min"], "graduality_rank": gradual_rank[s],
                     "robot_share_percent": r["robot_share_percent"], "actuators": r["actuators"],
                     "actuator_units": r["actuator_units"]})
    n = len(present)
    lines = ["# Table 10.1 in numbers", "",
             f"The thesis's words (Table 10.1) beside the measured values, pooled over every route and person; "
             f"ranks 1..{n} among the five strategies (1 = most comfortable / accurate / safe / gradual).", "",
             "| strategy | advantages (thesis) | disadvantages (thesis) | discomfort index (rank) | mean \\|l_y\\| [m] "
             "(rank) | runs with contact [%] (rank) | sharp hand-overs [1/min] (rank) | robot share [%] | "
             "actuators |", "|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        lines.append(f"| {row['strategy']} | {row['thesis_advantages']} | {row['thesis_disadvantages']} | "
                     f"{row['discomfort_index']:.3g} ({row['comfort_rank']}) | {row['mean_abs_l_y_m']:.3g} "
                     f"({row['accuracy_rank']}) | {row['runs_with_contact_percent']:.3g} ({row['safety_rank']}) | "
                     f"{row['handovers_per_min']:.3g} ({row['graduality_rank']}) | {row['robot_share_percent']:.3g} | "
                     f"{row['actuators']} ({row['actuator_units']}) |")
    if order:
        lines += ["", "Orderings the thesis states:", ""]
        for name, o in order.items():
            verdict = "holds" if o["holds"] else "does NOT hold"
            measured = ", ".join(f"{k} {v:.3g}" for k, v in o["measured"].items())
            lines.append(f"- `{name}` {verdict}: {o['criterion']} ({measured})"
                         + (f". Likely cause: {o['likely_cause']}" if not o["holds"] else ""))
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
    import time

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

    explanations = {
        "variable_stiffness": (f"the people's grip on the column (K_h {pop.hand_stiffness:g} N m/rad nominal, "
                               f"+-{100 * pop.spread:g} %) is stiffer than the compliant steering's largest stiffness "
                               f"kappa_p_max {StiffnessParams().kappa_p_max:g} N m/rad of (7.16), so a drifting person "
                               "overpowers the compliance until V of (7.20) reaches v_out and the rigid mode takes "
                               "over (a sharp hand-over)"),
        "braking_haptic": ("the bracelets' cues make the people turn (fitted turn rate 45 deg/s and lean) and the "
                           "brakes then act on the overshoot: the cue onsets add to the brakes' hand-overs "
                           "(guidance-comparison's brake_onsets_after_a_side_flip)"),
    }
    order = orderings(pooled, explanations)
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
                                         "reaction_time + peak_jerk * jerk_window^2 / mean intended speed "
                                         "(sharewalk.metrics.comfort)",
                           "params": {"handle_forward_m": cp.handle_forward, "handle_half_width_m": cp.handle_half_width,
                                      "jerk_window_s": cp.jerk_window, "sharp_handover": cp.sharp_handover,
                                      "reaction_time_s": cp.reaction_time},
                           "parts_pooled": {s: comfort_parts(r) for s, r in pooled.items()}},
        "plain_walker_baselines": baselines,
        "hardware": {s: {"vehicle": setups[s].vehicle, "actuation_delay_s": setups[s].delay,
                         "actuators": list(setups[s].actuators)} for s in strategies},
        "population": trait_table(PopulationUser(routes[0]["path"], pop).traits(users, seed)),
        "simulation_wall_time_s": timing, "walker_steps": walker_steps,
        "walker_steps_per_s": steps / sim_time if sim_time > 0 else None,
        "notes": ["the people are the same in every strategy (paired); they never see the obstacles",
                  "haptic runs on the braked walker with its brakes unused (the bracelets are its only actuators)",
                  "none is the braked walker with no guidance: every comfort part is 0 by definition",
                  "plain_walker_baselines: the comfort parts of each plant with no guidance (the front-steering "
                  "column lags the person's hands, so part of variable_stiffness's mismatch and jerk is the "
                  "column's own)",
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
