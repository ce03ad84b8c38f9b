"""Experiments of thesis chapter 5: braking guidance, delay compensation, haptic and
combined guidance.

The thesis does not give the simulated path of Figs 5.7 and 5.9 (slip 11 of the spec
index); :data:`FIG_5_7_WAYPOINTS` is a gentle S curve, about 30 m long, that starts near
the initial pose (1.3 m, 8 m, 0) of §5.3.2 and meets the local condition (5.5) with a
wide margin (|c| < 0.3 1/m against 1/R = 3.6 1/m).

The simulated participants of ``guidance-comparison`` (issue 13 part 2) are fitted to the
haptic-only row of Table 5.3 (``haptic-user-fit``, :func:`fit_haptic_user`): the richer
user of :mod:`sharewalk.users.haptic` with its turn rate, the growth of the turn with the
vibration time and the lean learned from the bracelets' history fitted, its reaction
times, drift and population spread at their documented values. The loss is a chi-square
against the thesis's estimates and their standard errors over its 15 participants
(:data:`HAPTIC_FIT_STANDARD_ERRORS`). The fit gives 45 deg/s, no growth and a lean of
34.5 deg/s; on held-out users the std of ``|l_y|`` and the bracelets' active time are
within two standard errors of the thesis's, the mean ``|l_y|`` is not (0.43 m against
0.59 m): no parameters of the model bring the active time below about 50 % on the lab
routes, whose bends a person who knows the path only through the cues meets late, so the
fit trades the mean ``|l_y|`` for it. The braking and combined rows are then predictions.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..control.approach import TanhApproach
from ..control.guidance import BrakingGuidance, BrakingParams
from ..geometry.path import Path
from ..models.walkers import BrakedWalker
from ..sim.loop import SimSettings, simulate_walkers
from ..sim.result import Result
from ..users.haptic import HapticResponse, HapticResponsiveSteering
from ..users.speed import OscillatingSpeed
from ..users.steering import DriftSteering
from ..users.user import SimulatedUser
from .base import NO_PROGRESS, ExperimentResult, Progress, register, std_column

FloatArray = NDArray[np.float64]

D = math.radians

#: The simulated path of Figs 5.7 and 5.9 (chosen, see the module docstring) [m].
FIG_5_7_WAYPOINTS = ((0.0, 7.5), (6.0, 8.5), (12.0, 6.5), (18.0, 8.0), (24.0, 7.5), (30.0, 8.0))
#: Initial pose of §5.3.2: (1.3 m, 8 m, 0 deg).
FIG_5_7_POSE = (1.3, 8.0, 0.0)
#: Actuation delay of §5.3.2 [s] (rounded to 14 steps of 7 ms, 98 ms).
DELAY_S = 0.1
#: Table 5.1 of the thesis: theta_q2 [deg] -> (braking actions, braking time [s], mean [s]).
TABLE_5_1 = {20: (29, 2.20, 0.08), 30: (19, 2.46, 0.13), 40: (12, 1.87, 0.16)}


def _section_5_3_2_user(path: Path) -> SimulatedUser:
    """The user of §5.3.2: oscillating speed (1 +- 0.5 m/s, 0.3 Hz) and drift."""
    return SimulatedUser(path, OscillatingSpeed(mean=1.0, amplitude=0.5, frequency=0.3), DriftSteering())


def _braking_batch(path: Path, params: BrakingParams, runs: int, seed: int, delay: float,
                   duration: float = 60.0, progress: Progress = NO_PROGRESS) -> Result:
    return simulate_walkers(path, BrakedWalker(), _section_5_3_2_user(path), BrakingGuidance(path, params),
                            np.tile(FIG_5_7_POSE, (runs, 1)), SimSettings(duration=duration, actuation_delay=delay),
                            seed=seed, info={"strategy": "braking"}, progress=progress.simulation(runs))


def mean_std(values: list[float]) -> tuple[float, float]:
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1)) if len(a) > 1 else 0.0


def _stat_row(result: Result, keys: dict[str, str]) -> dict[str, Any]:
    row: dict[str, Any] = {}
    for column, key in keys.items():
        m, s = mean_std([w[key] for w in result.per_walker])
        row[column] = m
        row[std_column(column)] = s
    return row


#: The readings of the delay compensation an experiment can use: ``"none"`` (no
#: compensation) or a :data:`~sharewalk.control.guidance.DELAY_PREDICTIONS` reading of (5.9).
COMPENSATIONS = ("none", "smith", "literal")


def _braking_params(q2_deg: float, compensation: str, estimate_s: float) -> BrakingParams:
    if compensation not in COMPENSATIONS:
        raise ValueError(f"compensation: expected one of {list(COMPENSATIONS)}, got {compensation!r}")
    if compensation == "none":
        return BrakingParams(theta_q1=D(5), theta_q2=D(q2_deg))
    return BrakingParams(theta_q1=D(5), theta_q2=D(q2_deg), delay_compensation=estimate_s,
                         delay_prediction=compensation)


#: The table of ``braking-thresholds`` (and ``braking-thresholds-compensated``).
BRAKING_THRESHOLDS_COLUMNS = [
    "theta_q2_deg", "l_o_m", "braking_actions", "braking_actions_std", "braking_time_s", "braking_time_std_s",
    "mean_braking_time_s", "mean_braking_time_std_s", "mean_abs_l_m", "max_abs_l_m", "thesis_braking_actions",
    "thesis_braking_time_s", "thesis_mean_braking_time_s"]


@register("braking-thresholds", "Braking guidance for three upper thresholds (Table 5.1, Fig 5.9)",
          "Table 5.1 and Fig 5.9", default_runs=30, columns=BRAKING_THRESHOLDS_COLUMNS)
def braking_thresholds(runs: int, seed: int, delay_s: float = DELAY_S, compensation: str = "none",
                       name: str = "braking-thresholds", progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """theta_q1 = 5 deg, theta_q2 in {20, 30, 40} deg, a ``delay_s`` (100 ms) actuation
    delay, the oscillating, drifting user of §5.3.2, ``runs`` seeds per threshold.

    ``compensation``: ``"none"`` (the registered ``braking-thresholds``), ``"smith"`` (the
    registered ``braking-thresholds-compensated``: (5.9) over the brake commands in
    flight, with the delay estimated right) or ``"literal"`` ((5.9) as printed, with the
    measured omega). The literal reading predicts with the measured omega, which right
    after a release is still the braking rate v/R for the delay, so it shifts the predicted
    error by about Delta tau v / R (20-30 deg at 1-1.5 m/s); with theta_q2 - theta_q1 =
    15 deg that shift spans the whole hysteresis band and re-triggers the brakes (issue 13;
    see ``sharewalk.control.guidance``)."""
    path = Path.from_waypoints(FIG_5_7_WAYPOINTS)
    approach = TanhApproach(k=0.5)
    rows, results = [], {}
    keys = {"braking_actions": "braking_actions", "braking_time_s": "braking_time_s",
            "mean_braking_time_s": "mean_braking_time_s", "mean_abs_l_m": "mean_abs_lateral_error_m",
            "max_abs_l_m": "max_abs_lateral_error_m"}
    progress.expect(3 * runs)
    for q2 in (20, 30, 40):
        params = _braking_params(q2, compensation, delay_s)
        r = _braking_batch(path, params, runs, seed, delay_s, progress=progress)
        results[q2] = r
        row = {"theta_q2_deg": q2, "l_o_m": approach.critical_distance(D(q2))}
        row.update(_stat_row(r, keys))
        ref = TABLE_5_1[q2]
        row.update({"thesis_braking_actions": ref[0], "thesis_braking_time_s": ref[1], "thesis_mean_braking_time_s": ref[2]})
        rows.append(row)
    actions = [r["braking_actions"] for r in rows]
    mean_time = [r["mean_braking_time_s"] for r in rows]
    summary = {
        "trend_actions_fall": bool(actions[0] > actions[1] > actions[2]),
        "trend_mean_braking_time_rises": bool(mean_time[0] < mean_time[1] < mean_time[2]),
        "path_waypoints_m": [list(p) for p in FIG_5_7_WAYPOINTS],
        "initial_pose": [1.3, 8.0, 0.0],
        "delay_s": delay_s,
        "compensation": compensation,
        "delay_compensation_s": 0.0 if compensation == "none" else delay_s,
        # what Table 5.1 gives and we do not reach: the ratios, and why
        "actions_over_thesis": [r["braking_actions"] / r["thesis_braking_actions"] for r in rows],
        "mean_braking_time_over_thesis": [r["mean_braking_time_s"] / r["thesis_mean_braking_time_s"] for r in rows],
        "thesis_note": _table_5_1_note(compensation, delay_s),
    }

    def figure():
        from ..viz.experiments import plot_lateral_with_critical_distances
        return plot_lateral_with_critical_distances(
            {f"theta_q2 = {q2} deg": (results[q2].walker(0), approach.critical_distance(D(q2))) for q2 in results})

    title = "Braking guidance for theta_q2 in {20, 30, 40} deg"
    if compensation != "none":
        title += f", delay compensated ({compensation})"
    return ExperimentResult(name, title, rows, BRAKING_THRESHOLDS_COLUMNS, summary, {"lateral_error": figure})


@register("braking-thresholds-compensated", "Table 5.1 with the 100 ms delay compensated by (5.9) (Smith reading)",
          "Table 5.1 and Fig 5.9 (compensated)", default_runs=30, columns=BRAKING_THRESHOLDS_COLUMNS)
def braking_thresholds_compensated(runs: int, seed: int, progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """:func:`braking_thresholds` with ``compensation="smith"`` (the experiment CLI takes no
    options, so the variant is a registered experiment of its own)."""
    return braking_thresholds(runs, seed, compensation="smith", name="braking-thresholds-compensated",
                              progress=progress)


def _table_5_1_note(compensation: str, delay_s: float) -> str:
    """What the ``braking-thresholds`` summary says of Table 5.1's numbers, and why."""
    note = ("The trends of Table 5.1 are the check; its counts are not: the thesis does not give its simulated "
            "user's drift (slip 11), so the braking actions depend on the DriftSteering defaults chosen here. ")
    if compensation != "none" or delay_s == 0.0:
        return note + ("The mean braking times, set by the thresholds and the braked walker (5.1), are within "
                       "about 15 % of the thesis's.")
    return note + (f"With the {delay_s * 1000:g} ms delay uncompensated each braking lasts about twice the "
                   "thesis's: Table 5.1 (Fig 5.9) was run with the delay compensated, as "
                   "braking-thresholds-compensated does.")


#: Cases of ``delay-compensation``: name -> (actual delay [s], estimated delay [s], reading).
DELAY_CASES = {
    "ideal": (0.0, 0.0, "none"),
    "delayed": (DELAY_S, 0.0, "none"),
    "compensated": (DELAY_S, DELAY_S, "smith"),
    "compensated (literal)": (DELAY_S, DELAY_S, "literal"),
    "underestimated (-30 %)": (DELAY_S, 0.7 * DELAY_S, "smith"),
    "overestimated (+30 %)": (DELAY_S, 1.3 * DELAY_S, "smith"),
    "underestimated (-50 %)": (DELAY_S, 0.5 * DELAY_S, "smith"),
    "overestimated (+50 %)": (DELAY_S, 1.5 * DELAY_S, "smith"),
}


def _under_vs_over_note(checks: dict[str, dict[str, bool]]) -> str:
    claim = ("§5.3.2: underestimating the delay gives fewer braking actions of longer duration than "
             "overestimating it. ")
    if all(c["thesis_claim_holds"] for c in checks.values()):
        return claim + "Reproduced at every margin tried."
    failed = ", ".join(f"{m} ({', '.join(k for k in ('fewer_actions', 'longer_mean_braking') if not c[k])} "
                       "fails)" for m, c in checks.items() if not c["thesis_claim_holds"])
    return (claim + f"Not reproduced at every margin: {failed}. An overestimated delay counts commands that "
            "already acted as still in flight, predicts turning that does not happen and can re-trigger long "
            "brakings.")


#: The table of ``delay-compensation``.
DELAY_COMPENSATION_COLUMNS = [
    "case", "delay_s", "compensation_s", "prediction", "mean_abs_l_m", "mean_abs_l_std_m", "max_abs_l_m",
    "max_abs_l_std_m", "braking_actions", "braking_actions_std", "braking_time_s", "mean_braking_time_s",
    "mean_abs_e_theta_deg", "mean_abs_e_theta_std_deg"]


@register("delay-compensation", "Ideal, delayed and compensated braking guidance (Fig 5.7)", "Fig 5.7",
          default_runs=30, columns=DELAY_COMPENSATION_COLUMNS)
def delay_compensation(runs: int, seed: int, progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """theta_q1 = 5 deg, theta_q2 = 40 deg (§5.3.2): no delay; a 100 ms delay; the same
    delay compensated by (5.9), in the Smith reading (the default) and the literal one; and
    the delay under- and overestimated by 30 % and 50 % (Smith reading).

    §5.3.2 reports that underestimating the delay gives fewer braking actions of longer
    duration than overestimating it; the summary checks both halves of that claim for each
    pair (``under_vs_over``)."""
    path = Path.from_waypoints(FIG_5_7_WAYPOINTS)
    rows, results = [], {}
    keys = {"mean_abs_l_m": "mean_abs_lateral_error_m", "max_abs_l_m": "max_abs_lateral_error_m",
            "braking_actions": "braking_actions", "braking_time_s": "braking_time_s",
            "mean_braking_time_s": "mean_braking_time_s", "mean_abs_e_theta_deg": "mean_abs_attitude_error_deg"}
    progress.expect(len(DELAY_CASES) * runs)
    for name, (delay, comp, reading) in DELAY_CASES.items():
        r = _braking_batch(path, _braking_params(40, reading, comp), runs, seed, delay, progress=progress)
        results[name] = r
        rows.append({"case": name, "delay_s": delay, "compensation_s": comp, "prediction": reading,
                     **_stat_row(r, keys)})
    by = {r["case"]: r for r in rows}
    dist = {k: r["mean_abs_e_theta_deg"] for k, r in by.items()}
    lat = {k: r["mean_abs_l_m"] for k, r in by.items()}
    under_vs_over = {}
    for pct in (30, 50):
        under, over = by[f"underestimated (-{pct} %)"], by[f"overestimated (+{pct} %)"]
        fewer = under["braking_actions"] < over["braking_actions"]
        longer = under["mean_braking_time_s"] > over["mean_braking_time_s"]
        under_vs_over[f"{pct} %"] = {"fewer_actions": bool(fewer), "longer_mean_braking": bool(longer),
                                     "thesis_claim_holds": bool(fewer and longer)}
    summary = {
        "compensated_closer_to_ideal_attitude": bool(abs(dist["compensated"] - dist["ideal"])
                                                     < abs(dist["delayed"] - dist["ideal"])),
        "compensated_closer_to_ideal_lateral": bool(abs(lat["compensated"] - lat["ideal"])
                                                    < abs(lat["delayed"] - lat["ideal"])),
        "effective_delay_s": results["delayed"].info["effective_delay_s"],
        "under_vs_over": under_vs_over,
        "under_vs_over_note": _under_vs_over_note(under_vs_over),
    }
    shown = ("ideal", "delayed", "compensated")

    def figure():
        from ..viz.experiments import plot_trajectories_with_excerpt
        return plot_trajectories_with_excerpt(path, {n: results[n].walker(0) for n in shown}, excerpt_m=8.0)

    return ExperimentResult("delay-compensation", "Ideal, delayed (100 ms) and compensated braking", rows,
                            DELAY_COMPENSATION_COLUMNS, summary, {"trajectories": figure})


# ------------------------------------------------------------------ guidance comparison
#: Routes through the lab arena (start place, start heading [rad], goal place).
LAB_ROUTES = (("home", 0.0, "corner_ne"), ("corner_se", math.pi, "corner_nw"), ("corner_nw", 0.0, "corner_se"))
#: Table 5.3 of the thesis (experiments with older adults).
TABLE_5_3 = {
    "braking": {"mean_abs_l_y_m": 0.24, "std_abs_l_y_m": 0.10, "brakes_interventions": 20.30,
                "brakes_active_percent": 21.22},
    "haptic": {"mean_abs_l_y_m": 0.59, "std_abs_l_y_m": 0.27, "bracelets_interventions": 7.0,
               "bracelets_active_percent": 45.95},
    "braking_haptic": {"mean_abs_l_y_m": 0.25, "std_abs_l_y_m": 0.06, "brakes_interventions": 10.67,
                       "bracelets_interventions": 8.35, "brakes_active_percent": 12.59, "bracelets_active_percent": 24.71},
}
#: The simulated participants: drifting walkers who respond to the bracelets, with a
#: population spread of 30 % on reaction time, turn rate, drift and probabilities, and
#: the slower walking-like speed of older adults with a rollator (0.8 +- 0.3 m/s, 0.3 Hz).
LAB_SPEED = OscillatingSpeed(mean=0.8, amplitude=0.3, frequency=0.3)


def lab_routes():
    """Planned paths through the lab arena and their start poses (§5.5: paths from the
    planner of [19] in an arena with three tables)."""
    from ..planning import load_bundled_map, plan_path

    lab = load_bundled_map("lab")
    routes = []
    for start_place, heading, goal in LAB_ROUTES:
        x, y = lab.places[start_place]
        plan = plan_path(lab, start=(x, y, heading), goal=goal)
        routes.append((f"{start_place}->{goal}", plan.path, (x, y, heading)))
    return lab, routes


def guidance_strategies() -> dict[str, Any]:
    """The three guidances of §5.5 with the thresholds of §5.5.1."""
    from ..control.guidance import BrakingHapticGuidance, BrakingHapticParams, HapticGuidance, HapticParams

    return {
        "braking": lambda p: BrakingGuidance(p, BrakingParams(theta_q1=D(20), theta_q2=D(40))),
        "haptic": lambda p: HapticGuidance(p, HapticParams(haptic_theta_q1=D(20), haptic_theta_q2=D(30))),
        "braking_haptic": lambda p: BrakingHapticGuidance(p, BrakingHapticParams(
            theta_q1=D(20), theta_q2=D(40), haptic_theta_q1=D(20), haptic_theta_q2=D(30))),
    }


#: Suffix of the strategies whose thresholds adapt to free space (issue 13 part 6).
ADAPTIVE_SUFFIX = "_adaptive"


def adaptive_guidance_strategies() -> dict[str, Any]:
    """The three guidances of :func:`guidance_strategies` with ``adaptive_thresholds`` on
    (issue 13 part 6: the configured thresholds scaled down where the route's clearance
    profile is small, default margin and floor; see :mod:`sharewalk.control.guidance`).
    The route must carry its clearance profile (:meth:`Path.set_clearance`); without one
    they are the fixed strategies."""
    from ..control.guidance import BrakingHapticGuidance, BrakingHapticParams, HapticGuidance, HapticParams

    on = {"adaptive_thresholds": True}
    return {
        "braking" + ADAPTIVE_SUFFIX: lambda p: BrakingGuidance(p, BrakingParams(theta_q1=D(20), theta_q2=D(40), **on)),
        "haptic" + ADAPTIVE_SUFFIX: lambda p: HapticGuidance(p, HapticParams(haptic_theta_q1=D(20),
                                                                             haptic_theta_q2=D(30), **on)),
        "braking_haptic" + ADAPTIVE_SUFFIX: lambda p: BrakingHapticGuidance(p, BrakingHapticParams(
            theta_q1=D(20), theta_q2=D(40), haptic_theta_q1=D(20), haptic_theta_q2=D(30), **on)),
    }


#: Columns of the fixed-versus-adaptive comparison of the summary (row column -> key).
ADAPTIVE_COLUMNS = {"runs_with_contact_percent": "contacts_percent", "mean_abs_l_y_m": "mean_abs_l_y_m",
                    "brakes_interventions": "brakes_actions", "bracelets_interventions": "bracelets_actions",
                    "brakes_active_percent": "brakes_active_percent", "bracelets_active_percent": "bracelets_active_percent",
                    "min_clearance_m": "min_clearance_m"}


def bracelet_lead_times(log: dict[str, Any]) -> tuple[FloatArray, int]:
    """For every brake onset of a combined-guidance log (``act.brake`` from 0 to a wheel,
    while the walker is active): the time [s] since the latest bracelet onset
    (``act.bracelet`` from 0 to a side) at or before it, on the same walker; and the number
    of brake onsets with no bracelet onset before them. Times come from the log's ``t``,
    so they have the log's resolution (every step unless the log is decimated)."""
    t = np.asarray(log["t"])[:, 0]
    brake = np.asarray(log["act.brake"]) != 0.0
    cue = np.asarray(log["act.bracelet"]) != 0.0
    active = np.asarray(log["active"]) > 0.5
    leads: list[float] = []
    without = 0
    for i in range(brake.shape[1]):
        b_on = np.flatnonzero(brake[1:, i] & ~brake[:-1, i] & active[1:, i]) + 1
        c_on = np.flatnonzero(np.concatenate(([cue[0, i]], cue[1:, i] & ~cue[:-1, i])))
        for k in b_on:
            before = c_on[c_on <= k]
            if len(before):
                leads.append(float(t[k] - t[before[-1]]))
            else:
                without += 1
    return np.asarray(leads, dtype=float), without


def brake_onsets_after_a_flip(log: dict[str, Any]) -> tuple[int, int]:
    """Of the brake onsets of a combined-guidance log (as :func:`bracelet_lead_times`) that
    have at least two bracelet onsets before them on the same walker: how many, and how
    many of them come when the latest bracelet side differs from the one before it (the
    walker's error crossed over, e.g. a turn on a cue that overshot)."""
    brake = np.asarray(log["act.brake"]) != 0.0
    cue = np.asarray(log["act.bracelet"])
    active = np.asarray(log["active"]) > 0.5
    counted = flipped = 0
    for i in range(brake.shape[1]):
        b_on = np.flatnonzero(brake[1:, i] & ~brake[:-1, i] & active[1:, i]) + 1
        c = cue[:, i]
        starts = np.flatnonzero(np.concatenate(([c[0] != 0], (c[1:] != 0) & (c[1:] != c[:-1]))))
        for k in b_on:
            before = starts[starts <= k]
            if len(before) >= 2:
                counted += 1
                flipped += int(c[before[-1]] != c[before[-2]])
    return counted, flipped


def lead_time_summary(leads: FloatArray, without: int, reaction: float, row_interval: float) -> dict[str, Any]:
    """Count, quantiles [s] and the share below the user's ``reaction`` [s] of the
    bracelet-to-brake lead times (:func:`bracelet_lead_times`)."""
    out: dict[str, Any] = {"brake_onsets": int(len(leads) + without), "without_bracelet_before": int(without),
                           "reaction_s": float(reaction), "log_interval_s": float(row_interval)}
    if len(leads):
        p10, median, p90 = np.percentile(leads, [10, 50, 90])
        out.update(median=float(median), p10=float(p10), p90=float(p90),
                   share_below_reaction=float(np.mean(leads < reaction)))
    else:
        out.update(median=None, p10=None, p90=None, share_below_reaction=None)
    return out


#: The fitted turn rate [deg/s], its growth [deg/s^2] and lean [deg/s] (:data:`FITTED_HAPTIC_RESPONSE`).
FIT_TURN_RATE_DPS, FIT_GROWTH_DPS2, FIT_LEAN_DPS = 45.0, 0.0, 34.5
#: The row of Table 5.3 the haptic user is fitted to, and the targets of the fit.
HAPTIC_FIT_TARGETS = {k: TABLE_5_3["haptic"][k] for k in ("mean_abs_l_y_m", "std_abs_l_y_m", "bracelets_active_percent")}
#: Participants of the thesis's second study (Table 5.2: 6 males, 9 females), who ran Table 5.3.
TABLE_5_3_PARTICIPANTS = 15
#: Standard errors of the thesis's haptic-only estimates, from the spread Table 5.3 gives
#: across participants (std |l_y| 0.27 m; std % time active 18.60) and their number ``n``:
#: ``s / sqrt(n)`` for the means, ``s / sqrt(2 (n - 1))`` for the standard deviation
#: (normal approximation). The fit weighs each target by it, and a fitted quantity counts
#: as reproduced within two of them (the thesis's own 95 % uncertainty).
HAPTIC_FIT_STANDARD_ERRORS = {
    "mean_abs_l_y_m": TABLE_5_3["haptic"]["std_abs_l_y_m"] / math.sqrt(TABLE_5_3_PARTICIPANTS),
    "std_abs_l_y_m": TABLE_5_3["haptic"]["std_abs_l_y_m"] / math.sqrt(2.0 * (TABLE_5_3_PARTICIPANTS - 1)),
    "bracelets_active_percent": 18.60 / math.sqrt(TABLE_5_3_PARTICIPANTS)}
#: A fitted quantity is reproduced when within this many standard errors of the thesis's.
HAPTIC_FIT_TOLERANCE_SE = 2.0
#: The fitted parameters of :class:`~sharewalk.users.haptic.HapticResponse`, each with its
#: search interval [SI]: the initial turn rate, its growth with the vibration time and the
#: lean learned from the bracelets' history (the reaction times, the drift and the spread
#: stay at their documented values).
HAPTIC_FIT_BOUNDS = {"turn_rate": (math.radians(5.0), math.radians(90.0)),
                     "turn_rate_growth": (0.0, math.radians(180.0)),
                     "lean_step": (0.0, math.radians(45.0))}
#: Root seeds of the fit's users and of the held-out users that test it.
FIT_SEED, HELD_OUT_SEED = 1000, 0
#: The richer haptic user before the fit: the documented reactions and spread of
#: :mod:`sharewalk.users.haptic` (a 0.35 s simple reaction to a bracelet stopping).
HAPTIC_FIT_START = HapticResponse(spread=0.3, release_reaction=0.35)
#: The fitted population (``sharewalk experiment haptic-user-fit`` reproduces the values:
#: :func:`fit_haptic_user` from :data:`HAPTIC_FIT_START`, 20 users per route of root seed
#: :data:`FIT_SEED`). The simulated participants of ``guidance-comparison``.
FITTED_HAPTIC_RESPONSE = HapticResponse(spread=0.3, release_reaction=0.35, turn_rate=math.radians(FIT_TURN_RATE_DPS),
                                        turn_rate_growth=math.radians(FIT_GROWTH_DPS2),
                                        lean_step=math.radians(FIT_LEAN_DPS))


def participants(haptic: HapticResponse = FITTED_HAPTIC_RESPONSE) -> HapticResponsiveSteering:
    """The simulated participants: drifting users (§5.3.2) who respond to the bracelets."""
    return HapticResponsiveSteering(haptic=haptic)


def guidance_runs(names: list[str], steering: Any, speed: Any, runs: int, seed: int, *, routes: Any = None,
                  world: Any = None, on_result: Any = None, keep_log: bool = True,
                  progress: Progress = NO_PROGRESS) -> dict[str, list[dict[str, Any]]]:
    """Every guidance of ``names`` (:func:`guidance_strategies`, or the adaptive ones) on
    every lab route with ``runs`` users of ``steering`` and ``speed``; the per-walker
    metrics per strategy. ``on_result(name, label, result)`` sees each batch;
    ``keep_log=False`` keeps no per-step log (metrics only). Each batch reports to
    ``progress``; the caller has declared them (``len(names) * len(routes) * runs``
    walker-runs)."""
    from ..sim.world import World

    if routes is None:
        lab, routes = lab_routes()
        world = World(lab.obstacle_polygons())
    makers = {**guidance_strategies(), **adaptive_guidance_strategies()}
    per: dict[str, list[dict[str, Any]]] = {}
    for name in names:
        per[name] = []
        for label, path, pose in routes:
            r = simulate_walkers(path, BrakedWalker(), SimulatedUser(path, speed, steering), makers[name](path),
                                 np.tile(pose, (runs, 1)),
                                 SimSettings(duration=60.0, actuation_delay=DELAY_S, stop_on_collision=False),
                                 seed=seed, world=world, info={"strategy": name, "route": label},
                                 keep_log=keep_log, progress=progress.simulation(runs))
            per[name].extend(r.per_walker)
            if on_result is not None:
                on_result(name, label, r)
    return per


def guidance_row(name: str, ms: list[dict[str, Any]]) -> dict[str, Any]:
    """The Table 5.3 columns (and the safety ones) of one strategy's runs."""
    row: dict[str, Any] = {"strategy": name}
    for column, key, scale in (("mean_abs_l_y_m", "mean_abs_lateral_error_m", 1.0),
                               ("brakes_interventions", "braking_actions", 1.0),
                               ("bracelets_interventions", "haptic_activations", 1.0),
                               ("brakes_active_percent", "brake_time_fraction", 100.0),
                               ("bracelets_active_percent", "haptic_time_fraction", 100.0)):
        values = [scale * m.get(key, 0.0) for m in ms]
        row[column], row[std_column(column)] = mean_std(values)
    row["std_abs_l_y_m"] = row.pop("mean_abs_l_y_std_m")
    row["runs_with_contact_percent"] = 100.0 * float(np.mean([m["collisions"] > 0 for m in ms]))
    row["min_clearance_m"] = float(np.mean([m["min_clearance_m"] for m in ms]))
    row["completed_percent"] = 100.0 * float(np.mean([m["completed"] for m in ms]))
    return row


def haptic_fit_z(row: dict[str, Any]) -> dict[str, float]:
    """Each fitted quantity of ``row`` minus the thesis's, in standard errors of the
    thesis's estimate (:data:`HAPTIC_FIT_STANDARD_ERRORS`)."""
    return {k: float((row[k] - v) / HAPTIC_FIT_STANDARD_ERRORS[k]) for k, v in HAPTIC_FIT_TARGETS.items()}


def haptic_fit_loss(row: dict[str, Any]) -> float:
    """The fit's loss: the sum of the squared :func:`haptic_fit_z` (a chi-square with three
    degrees of freedom if the simulated population were the thesis's)."""
    return float(sum(z * z for z in haptic_fit_z(row).values()))


#: The coarse grid of the fit's first stage [SI] (:func:`fit_haptic_user`).
HAPTIC_FIT_GRID = {"turn_rate": tuple(math.radians(v) for v in (30.0, 45.0, 60.0)),
                   "turn_rate_growth": tuple(math.radians(v) for v in (0.0, 10.0, 30.0)),
                   "lean_step": tuple(math.radians(v) for v in (0.0, 15.0, 30.0))}


def fit_haptic_user(users: int = 20, seed: int = FIT_SEED, start: HapticResponse = HAPTIC_FIT_START,
                    grid: dict[str, tuple[float, ...]] | None = None, refine_evaluations: int = 25,
                    progress: Progress = NO_PROGRESS) -> dict[str, Any]:
    """Fit :data:`HAPTIC_FIT_BOUNDS` of the haptic user to the haptic-only row of Table 5.3
    (:data:`HAPTIC_FIT_TARGETS`, loss :func:`haptic_fit_loss`), on ``users`` users per lab
    route drawn from root seed ``seed``, with common random numbers (the same users at
    every evaluation, so the loss is a deterministic function of the parameters; it is
    still a rough one, each run's outcome changing by jumps). Two stages: every point of
    ``grid`` (:data:`HAPTIC_FIT_GRID`), then Nelder-Mead from the best one, on the
    parameters scaled to [0, 1] within their bounds (clipped), a simplex of 0.1, at most
    ``refine_evaluations`` evaluations. Returns the best :class:`HapticResponse` evaluated,
    its row on the fit's users, the loss and every evaluation. ``progress`` is told of the
    most evaluations at the start, and of those Nelder-Mead did not need at the end."""
    import dataclasses
    import itertools

    from scipy.optimize import minimize

    from ..sim.world import World

    lab, routes = lab_routes()
    world = World(lab.obstacle_polygons())
    names = list(HAPTIC_FIT_BOUNDS)
    lo = np.array([HAPTIC_FIT_BOUNDS[n][0] for n in names])
    hi = np.array([HAPTIC_FIT_BOUNDS[n][1] for n in names])
    evaluations: list[dict[str, Any]] = []
    points = list(itertools.product(*((grid or HAPTIC_FIT_GRID)[n] for n in names)))
    per_evaluation = users * len(routes)
    expected = [len(points) + max(refine_evaluations, 0)]
    progress.expect(expected[0] * per_evaluation)

    def response(u: FloatArray) -> HapticResponse:
        values = lo + np.clip(u, 0.0, 1.0) * (hi - lo)
        return dataclasses.replace(start, **{n: float(v) for n, v in zip(names, values, strict=True)})

    def loss(u: FloatArray, stage: str) -> float:
        h = response(u)
        if len(evaluations) >= expected[0]:  # Nelder-Mead may pass maxfev within its last iteration
            expected[0] += 1
            progress.expect(per_evaluation)
        per = guidance_runs(["haptic"], participants(h), LAB_SPEED, users, seed, routes=routes, world=world,
                            keep_log=False, progress=progress)
        row = guidance_row("haptic", per["haptic"])
        value = haptic_fit_loss(row)
        evaluations.append({"stage": stage, **{n: float(getattr(h, n)) for n in names}, "loss": value,
                            **{k: row[k] for k in HAPTIC_FIT_TARGETS}})
        return value

    for point in points:
        loss((np.array(point) - lo) / (hi - lo), "grid")
    best_grid = min(evaluations, key=lambda e: e["loss"])
    u0 = (np.array([best_grid[n] for n in names]) - lo) / (hi - lo)
    if refine_evaluations > 0:
        simplex = np.vstack([u0] + [np.clip(u0 + 0.1 * np.eye(len(names))[i] * (1 if u0[i] < 0.9 else -1), 0.0, 1.0)
                                    for i in range(len(names))])
        minimize(loss, u0, args=("refine",), method="Nelder-Mead",
                 options={"maxfev": refine_evaluations, "initial_simplex": simplex})
    progress.cancel((expected[0] - len(evaluations)) * per_evaluation)  # Nelder-Mead converged sooner
    best = min(evaluations, key=lambda e: e["loss"])
    fitted = dataclasses.replace(start, **{n: best[n] for n in names})
    return {"fitted": fitted, "loss": best["loss"], "row": {k: best[k] for k in HAPTIC_FIT_TARGETS},
            "evaluations": evaluations, "users_per_route": users, "seed": seed,
            "parameters": {n: best[n] for n in names}}


#: The table of ``guidance-comparison``.
GUIDANCE_COMPARISON_COLUMNS = [
    "strategy", "mean_abs_l_y_m", "std_abs_l_y_m", "brakes_interventions", "brakes_interventions_std",
    "bracelets_interventions", "bracelets_interventions_std", "brakes_active_percent", "brakes_active_std_percent",
    "bracelets_active_percent", "bracelets_active_std_percent", "runs_with_contact_percent", "min_clearance_m",
    "completed_percent"]


@register("guidance-comparison", "Braking, haptic and combined guidance in the lab arena (Table 5.3, Fig 5.17)",
          "Table 5.3 and Fig 5.17", default_runs=30,
          options={"user": participants, "speed": lambda: LAB_SPEED}, columns=GUIDANCE_COMPARISON_COLUMNS)
def guidance_comparison(runs: int, seed: int, user: HapticResponsiveSteering | None = None,
                        speed: OscillatingSpeed | None = None, progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """``runs`` simulated users, each on every lab route with each guidance; user ``i`` is
    the same person (same traits, same noise) in every run, so the comparison is paired.
    The users are the fitted population (:data:`FITTED_HAPTIC_RESPONSE`, issue 13 part 2)
    unless ``user`` (option ``user``: the ``[user]`` keys of ``haptic_responsive``) and
    ``speed`` (option ``speed``: ``[user.speed]`` of the oscillating profile) say otherwise.

    The simulated people do not see the tables, so a walker that touches one walks on
    (``stop_on_collision`` off): every run covers the whole route, as in the thesis's
    experiments, and contacts are reported as a safety figure of their own.

    Issue 13 part 6: each strategy also runs with thresholds that adapt to free space
    (``<name>_adaptive``, :func:`adaptive_guidance_strategies`), on the same users; each
    route's clearance profile is computed once from the lab map. The summary's
    ``adaptive_vs_fixed`` puts contacts, mean ``|l_y|``, actions and active time side by
    side and ``adaptive_fewer_contacts`` says, per strategy, whether the adaptive variant
    had strictly fewer runs with a contact."""
    from ..control.guidance import BrakingParams as _Defaults
    from ..control.guidance import adaptive_threshold_scale
    from ..sim.world import World, clearance_profile

    strategies = [*guidance_strategies(), *adaptive_guidance_strategies()]
    progress.expect(len(strategies) * len(LAB_ROUTES) * runs)
    steering = user if user is not None else participants()
    pace = speed if speed is not None else LAB_SPEED
    lab, routes = lab_routes()
    world = World(lab.obstacle_polygons())
    defaults = _Defaults()
    route_clearance = {}
    for label, path, _ in routes:
        s_grid, clearance = clearance_profile(path, world)
        path.set_clearance(s_grid, clearance)
        scale = adaptive_threshold_scale(clearance, D(40), margin=defaults.lateral_margin, k=defaults.approach_gain,
                                         floor=defaults.adaptive_floor)
        route_clearance[label] = {"min_m": float(clearance.min()), "median_m": float(np.median(clearance)),
                                  "brake_scale_mean": float(scale.mean()),
                                  "share_scaled_down": float(np.mean(scale < 1.0)),
                                  "share_at_floor": float(np.mean(scale <= defaults.adaptive_floor / D(40)))}
    examples: dict[str, Result] = {}
    leads: list[FloatArray] = []
    no_cue_before = 0
    row_interval = 0.0
    flips = [0, 0]

    def seen(name: str, label: str, r: Result) -> None:
        nonlocal no_cue_before, row_interval
        if label == routes[0][0]:
            examples[name] = r
        if name == "braking_haptic":
            lead, without = bracelet_lead_times(r.log)
            leads.append(lead)
            no_cue_before += without
            row_interval = float(r.log["t"][1, 0] - r.log["t"][0, 0]) if len(r.log["t"]) > 1 else 0.0
            counted, flipped = brake_onsets_after_a_flip(r.log)
            flips[0] += counted
            flips[1] += flipped

    per = guidance_runs(strategies, steering, pace, runs, seed, routes=routes, world=world, on_result=seen,
                        progress=progress)
    rows = [guidance_row(name, ms) for name, ms in per.items()]
    by = {r["strategy"]: r for r in rows}
    summary = {
        "users": runs, "routes": [r[0] for r in routes], "runs_per_strategy": runs * len(routes),
        "combined_vs_braking_lateral_ratio": by["braking_haptic"]["mean_abs_l_y_m"] / by["braking"]["mean_abs_l_y_m"],
        "combined_vs_haptic_lateral_ratio": by["braking_haptic"]["mean_abs_l_y_m"] / by["haptic"]["mean_abs_l_y_m"],
        "combined_vs_braking_brake_ratio": (by["braking_haptic"]["brakes_interventions"]
                                            / max(by["braking"]["brakes_interventions"], 1e-12)),
        "thesis_table_5_3": TABLE_5_3,
        "user_population": {"drift_sigma_radps": steering.sigma, "drift_tau_s": steering.tau,
                            **{k: getattr(steering.haptic, k) for k in ("reaction", "release_reaction", "turn_rate",
                                                                        "turn_rate_growth", "max_turn_rate",
                                                                        "lean_step", "lean_memory",
                                                                        "comply_probability", "confuse_probability",
                                                                        "spread")},
                            "fitted": steering.haptic == FITTED_HAPTIC_RESPONSE,
                            "speed_mean_mps": pace.mean, "speed_amplitude_mps": pace.amplitude},
        "delay_s": DELAY_S,
        # issue 13 part 2: how long before a brake onset the bracelets had started (combined
        # guidance); a brake that lands sooner than the user's reaction cannot have been
        # avoided by the bracelets
        # brakes that come when the bracelets' side just flipped: the error crossed over
        "brake_onsets_after_a_side_flip": {"counted": flips[0], "after_a_flip": flips[1],
                                           "share": flips[1] / flips[0] if flips[0] else None},
        "bracelet_to_brake_lead_s": lead_time_summary(np.concatenate(leads) if leads else np.zeros(0), no_cue_before,
                                                      steering.haptic.reaction, row_interval),
    }
    # issue 13 part 6: fixed against adaptive thresholds, per strategy (paired users)
    summary["adaptive_vs_fixed"] = {
        name: {variant: {key: by[row_name][column] for column, key in ADAPTIVE_COLUMNS.items()}
               for variant, row_name in (("fixed", name), ("adaptive", name + ADAPTIVE_SUFFIX))}
        for name in guidance_strategies()}
    summary["adaptive_fewer_contacts"] = {
        name: bool(by[name + ADAPTIVE_SUFFIX]["runs_with_contact_percent"] < by[name]["runs_with_contact_percent"])
        for name in guidance_strategies()}
    summary["adaptive_thresholds"] = {"lateral_margin_m": defaults.lateral_margin,
                                      "floor_deg": math.degrees(defaults.adaptive_floor),
                                      "approach_gain_per_m": defaults.approach_gain, "clearance_spacing_m": 0.1,
                                      "routes": route_clearance}
    names = list(per)

    def bars():
        from ..viz.experiments import plot_guidance_bars
        # the figure reads the devices' columns by their printed names ("brakes interventions", "brakes active [%]")
        printed = [{"strategy": r["strategy"],
                    **{f"{device} {label}{std}": r[f"{device}_{column}"]
                       for device in ("brakes", "bracelets")
                       for label, column in (("interventions", "interventions"), ("active [%]", "active_percent"))
                       for std in ("", " std")}} for r in rows]
        return plot_guidance_bars(printed, names)

    def trajectories():
        from ..viz.plots import plot_trajectory
        return plot_trajectory([examples[n] for n in names], names, walkers=4)

    return ExperimentResult("guidance-comparison", "Braking, haptic and combined guidance (simulated participants)",
                            rows, GUIDANCE_COMPARISON_COLUMNS, summary, {"interventions": bars,
                                                                         "trajectories": trajectories})


#: The Table 5.3 columns compared, per strategy.
TABLE_5_3_COLUMNS = {"braking": ("mean_abs_l_y_m", "std_abs_l_y_m", "brakes_interventions", "brakes_active_percent"),
                     "haptic": ("mean_abs_l_y_m", "std_abs_l_y_m", "bracelets_interventions", "bracelets_active_percent"),
                     "braking_haptic": ("mean_abs_l_y_m", "std_abs_l_y_m", "brakes_interventions",
                                        "bracelets_interventions", "brakes_active_percent", "bracelets_active_percent")}


def relative_error(value: float, reference: float) -> float:
    return float((value - reference) / reference)


def _haptic_fit_note(summary: dict[str, Any]) -> str:
    """What the fit reproduces and predicts, and why the rest differs (from the numbers)."""
    held = summary["held_out"]
    z = held["standard_errors_off"]
    pred = summary["predictions"]
    ratio = summary["combined_vs_braking_brake_ratio"]
    missed = ", ".join(f"{k} ({z[k]:+.1f} standard errors)" for k in summary["not_reproduced"]) or "nothing"
    return (f"On held-out users the fitted haptic user is within {held['tolerance_standard_errors']:g} standard errors "
            f"of the thesis's haptic row except for {missed}: no turn rate, growth or lean brings the bracelets' "
            "active time below about 50 % on the lab routes (the person knows the path only through the cues and "
            "meets every bend late), so the chi-square fit trades the mean |l_y| for it. Predicted without "
            f"refitting: braking-only |l_y| {pred['braking']['mean_abs_l_y_m']['simulated']:.2f} m (thesis 0.24) but "
            f"brakes active {pred['braking']['brakes_active_percent']['simulated']:.1f} % (thesis 21.2); combined "
            f"brakes active {pred['braking_haptic']['brakes_active_percent']['simulated']:.1f} % and bracelets active "
            f"{pred['braking_haptic']['bracelets_active_percent']['simulated']:.1f} % (thesis 12.6 and 24.7), but the "
            f"combined guidance brakes {ratio['fitted']:.2f} times as often as braking alone (thesis "
            f"{ratio['thesis']:.2f}): the fitted users' bracelet turns are brisk (45 deg/s and a lean), so their cue "
            "cycles are shorter, and most brakes come just after the bracelets' side flipped, i.e. after a turn "
            "overshot (guidance-comparison: brake_onsets_after_a_side_flip). Intervention counts are per run: "
            "the lab routes here take about 15 s, the thesis's runs are not timed, so only the active-time shares "
            "compare.")


#: The table of ``haptic-user-fit``.
HAPTIC_USER_FIT_COLUMNS = ["strategy", "user", "mean_abs_l_y_m", "std_abs_l_y_m", "brakes_interventions",
                           "bracelets_interventions", "brakes_active_percent", "bracelets_active_percent",
                           "completed_percent"]


@register("haptic-user-fit", "The haptic user fitted to Table 5.3's haptic-only row, predicting the braking and "
          "combined rows", "Table 5.3", default_runs=30, columns=HAPTIC_USER_FIT_COLUMNS)
def haptic_user_fit(runs: int, seed: int, fit_users: int = 20, refine_evaluations: int = 25,
                    grid: dict[str, tuple[float, ...]] | None = None,
                    progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """Issue 13 part 2: fit the haptic user (:func:`fit_haptic_user`) to the haptic-only
    row of Table 5.3 on ``fit_users`` users per route of root seed ``FIT_SEED + seed``, then
    run the three guidances with ``runs`` held-out users per route (root seed
    ``HELD_OUT_SEED + seed``): the haptic row tests the fit, the braking and combined rows
    are predictions (nothing refitted). The original user (constant 25 deg/s turns) runs
    on the same held-out users for comparison."""
    progress.expect(2 * len(guidance_strategies()) * len(LAB_ROUTES) * runs)  # the held-out runs, two user kinds
    fit = fit_haptic_user(users=fit_users, seed=FIT_SEED + seed, grid=grid, refine_evaluations=refine_evaluations,
                          progress=progress)
    fitted: HapticResponse = fit["fitted"]
    users = {"original": participants(HapticResponse(spread=0.3)), "fitted": participants(fitted)}
    held: dict[str, dict[str, dict[str, Any]]] = {}
    for who, steering in users.items():
        per = guidance_runs(list(guidance_strategies()), steering, LAB_SPEED, runs, HELD_OUT_SEED + seed,
                            keep_log=False, progress=progress)
        held[who] = {name: guidance_row(name, ms) for name, ms in per.items()}
    rows: list[dict[str, Any]] = []
    for name, columns in TABLE_5_3_COLUMNS.items():
        rows.append({"strategy": name, "user": "thesis (Table 5.3)", **TABLE_5_3[name]})
        for who in users:
            rows.append({"strategy": name, "user": who, **{c: held[who][name][c] for c in columns},
                         "completed_percent": held[who][name]["completed_percent"]})
    haptic = held["fitted"]["haptic"]
    errors = {k: relative_error(haptic[k], v) for k, v in HAPTIC_FIT_TARGETS.items()}
    z = haptic_fit_z(haptic)
    within = {k: bool(abs(z[k]) <= HAPTIC_FIT_TOLERANCE_SE) for k in HAPTIC_FIT_TARGETS}
    predictions = {name: {c: {"simulated": held["fitted"][name][c], "thesis": TABLE_5_3[name][c],
                              "relative_error": relative_error(held["fitted"][name][c], TABLE_5_3[name][c])}
                          for c in TABLE_5_3_COLUMNS[name]}
                   for name in ("braking", "braking_haptic")}
    constants = {n: float(getattr(FITTED_HAPTIC_RESPONSE, n)) for n in HAPTIC_FIT_BOUNDS}
    summary = {
        "fit": {"targets": HAPTIC_FIT_TARGETS, "parameters_si": fit["parameters"],
                "parameters_deg": {n: math.degrees(v) for n, v in fit["parameters"].items()},
                "loss": fit["loss"], "row_on_fit_users": fit["row"], "evaluations": len(fit["evaluations"]),
                "grid_losses": [e["loss"] for e in fit["evaluations"] if e["stage"] == "grid"],
                "users_per_route": fit_users, "root_seed": FIT_SEED + seed,
                "start": {n: float(getattr(HAPTIC_FIT_START, n)) for n in HAPTIC_FIT_BOUNDS}},
        "held_out": {"users_per_route": runs, "root_seed": HELD_OUT_SEED + seed,
                     "haptic_row": {k: haptic[k] for k in HAPTIC_FIT_TARGETS}, "relative_errors": errors,
                     "standard_errors_off": z, "loss": haptic_fit_loss(haptic),
                     "thesis_standard_errors": HAPTIC_FIT_STANDARD_ERRORS,
                     "tolerance_standard_errors": HAPTIC_FIT_TOLERANCE_SE, "within_tolerance": within},
        "reproduced": [k for k, ok in within.items() if ok],
        "not_reproduced": [k for k, ok in within.items() if not ok],
        "predictions": predictions,
        "combined_vs_braking_brake_ratio": {
            "fitted": held["fitted"]["braking_haptic"]["brakes_interventions"]
            / max(held["fitted"]["braking"]["brakes_interventions"], 1e-12),
            "original": held["original"]["braking_haptic"]["brakes_interventions"]
            / max(held["original"]["braking"]["brakes_interventions"], 1e-12),
            "thesis": TABLE_5_3["braking_haptic"]["brakes_interventions"] / TABLE_5_3["braking"]["brakes_interventions"]},
        "constants": {"FITTED_HAPTIC_RESPONSE": constants,
                      "largest_relative_difference": max(abs(fit["parameters"][n] - v) / max(abs(v), 1e-12)
                                                         for n, v in constants.items())},
    }
    summary["thesis_note"] = _haptic_fit_note(summary)
    def convergence():
        from ..viz.experiments import plot_fit_evaluations
        return plot_fit_evaluations(fit["evaluations"], HAPTIC_FIT_TARGETS)

    return ExperimentResult("haptic-user-fit", "Haptic user fitted to Table 5.3 (haptic only), predicting the "
                            "other rows", rows, HAPTIC_USER_FIT_COLUMNS, summary, {"fit": convergence})
