"""Experiments of thesis chapter 6: simulated passivity with motorized rear wheels.

The thesis does not give the simulated path of Fig 6.5 (slip 11 of the spec index):
:data:`FIG_6_5_WAYPOINTS` is a 60 m path with two gentle bends, starting 5 m to the left
of the initial pose (5 m, -5 m, 0) of §6.6, so the walker first has to approach it and
then follow straight and curved stretches.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..control.approach import DEFAULT_APPROACH_GAIN, TanhApproach
from ..control.guidance import adaptive_threshold_scale
from ..control.laws import AttitudeLaw, AttitudeLawParams
from ..control.passivity import PassivityParams, SimulatedPassivity
from ..geometry.path import Path
from ..models.walkers import DiffDriveWalker
from ..sim.loop import SimSettings, simulate_walkers
from ..sim.result import Result
from ..sim.world import World, clearance_profile
from ..users.speed import ConstantSpeed, OscillatingSpeed
from ..users.steering import DriftSteering, FollowSteering, PersistentSteering
from ..users.user import SimulatedUser
from .base import NO_PROGRESS, ExperimentResult, Progress, register, std_column
from .chapter5 import LAB_ROUTES, LAB_SPEED, lab_routes, mean_std

D = math.radians

#: The simulated path of Fig 6.5 (chosen, see the module docstring) [m].
FIG_6_5_WAYPOINTS = ((0.0, 0.0), (15.0, 0.0), (25.0, 4.0), (35.0, 4.0), (45.0, 0.0), (60.0, 0.0))
#: Initial pose of §6.6: (5 m, -5 m, 0 deg).
FIG_6_5_POSE = (5.0, -5.0, 0.0)
#: Pace of the simulated older adults of ``passivity-users``: 0.8 +- 0.1 m/s at 0.2 Hz.
#: Simulated passivity assumes the pace is about constant over a robot window (T_R = 2 s);
#: with the faster swing of chapter 5 (:data:`LAB_SPEED`, +-0.3 m/s at 0.3 Hz) the robot
#: would drive on at a pace the user has left (reported by ``max_measured_wheel_speed_ratio``).
PASSIVITY_SPEED = OscillatingSpeed(mean=0.8, amplitude=0.1, frequency=0.2)
#: Steady state of Fig 6.5: the second half of the run [s].
STEADY_AFTER_S = 30.0


#: Measured wheel speed over the user's true pace, once the motors settled in a robot
#: window (``max_settled_wheel_speed_ratio``), above which a walker counts as faster than
#: its user in the ``passivity-users`` summary: the encoders' noise (0.0063 m/s at the
#: rim, three sigma 2.7 % of a 0.7 m/s pace) stays below it. (In the first motor time
#: constants of a window the wheels still follow the user's own turning, whose outer
#: wheel is faster than the user: ``worst_measured_wheel_ratio`` includes those steps.)
TRUE_PACE_TOLERANCE = 0.05


def _largest(values: Any) -> float | None:
    """The largest finite value (``None`` when there is none: no robot window at all);
    ``max`` over a list that starts with NaN would be NaN."""
    finite = [float(v) for v in values if v is not None and math.isfinite(v)]
    return max(finite) if finite else None


def fig_6_5_controllers(path: Path, geometry: Any) -> dict[str, Any]:
    """The three controllers of §6.6 with the approaching angle (4.10):

    1. law (6.2) always on, kappa = 4;
    2. hysteresis (6.3) with theta_q1 = 5 deg, theta_q2 = 20 deg (no time windows);
    3. the full automaton (6.11) with T_R = T_U = 1 s (not adaptive) and alpha = 1.
    """
    b, r = geometry.axle_length, geometry.wheel_radius
    # (6.2) as printed: no curvature limit (inner_wheel_forward off), as for controller 1
    common = dict(kappa=4.0, approach_gain=DEFAULT_APPROACH_GAIN, theta_q1=D(5), theta_q2=D(20), alpha=1.0,
                  inner_wheel_forward=False)
    return {
        "controller 1": AttitudeLaw(path, AttitudeLawParams(kappa=4.0, approach_gain=DEFAULT_APPROACH_GAIN)),
        "controller 2": SimulatedPassivity(path, PassivityParams(time_windows=False, **common),
                                           axle_length=b, wheel_radius=r),
        "controller 3": SimulatedPassivity(path, PassivityParams(robot_window=1.0, user_window_max=1.0,
                                                                 adaptive_user_window=False, **common),
                                           axle_length=b, wheel_radius=r),
    }


def steady_mask(result: Result, after: float, i: int) -> np.ndarray:
    """Logged steps of walker ``i`` after ``after`` seconds and before the path end (past
    it the closest point is the end point and the distance is not a path error)."""
    log = result.log
    return (log["active"][:, i] > 0.5) & (log["t"][:, i] >= after) & (log["s"][:, i] < result.path.length - 1e-9)


def steady_mean(result: Result, after: float, key: str) -> list[float]:
    """Mean of ``|log[key]|`` of each walker over its steady steps (:func:`steady_mask`)."""
    out = []
    for i in range(result.batch):
        keep = steady_mask(result, after, i)
        out.append(float(np.abs(result.log[key][keep, i]).mean()) if keep.any() else float("nan"))
    return out


#: The table of ``passivity-controllers``.
PASSIVITY_CONTROLLERS_COLUMNS = ["controller", "steady_abs_l_y_m", "steady_abs_l_y_std_m", "max_steady_abs_l_y_m",
                                 "steady_abs_e_theta_deg", "progress_m", "robot_in_control_percent", "robot_windows"]


@register("passivity-controllers", "Law (6.2), hysteresis (6.3) and simulated passivity (6.11) (Fig 6.5)",
          "Fig 6.5", default_runs=5, columns=PASSIVITY_CONTROLLERS_COLUMNS)
def passivity_controllers(runs: int, seed: int, duration: float = 60.0,
                          progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """§6.6: v_user = 1 m/s from (5 m, -5 m, 0) on the diff-drive walker (encoder noise,
    motor lag); the user keeps the walker's last turning rate (``persistent``), i.e.
    ``omega_user`` equals the last ``omega*``. ``runs`` noise seeds per controller;
    steady state is the second half of the run, before the path end. Also reported: the
    steady attitude error and how far along the path each walker got (a walker that
    oscillates around the path progresses slowly)."""
    path = Path.from_waypoints(FIG_6_5_WAYPOINTS)
    walker = DiffDriveWalker()
    user = SimulatedUser(path, ConstantSpeed(mean=1.0), PersistentSteering())
    after = min(STEADY_AFTER_S, duration / 2)
    results: dict[str, Result] = {}
    rows = []
    controllers = fig_6_5_controllers(path, walker.geometry)
    progress.expect(len(controllers) * runs)
    for name, controller in controllers.items():
        r = simulate_walkers(path, walker, user, controller, np.tile(FIG_6_5_POSE, (runs, 1)),
                             SimSettings(duration=duration, stop_at_path_end=False), seed=seed,
                             info={"strategy": name}, progress=progress.simulation(runs))
        results[name] = r
        steady = steady_mean(r, after, "distance")
        m, s = mean_std(steady)
        reached = [float(r.log["s"][r.log["active"][:, i] > 0.5, i][-1]) for i in range(r.batch)]
        rows.append({"controller": name, "steady_abs_l_y_m": m, "steady_abs_l_y_std_m": s,
                     "max_steady_abs_l_y_m": float(np.max(steady)),
                     "steady_abs_e_theta_deg": float(np.degrees(np.mean(steady_mean(r, after, "e_theta")))),
                     "progress_m": float(np.mean(reached)),
                     "robot_in_control_percent": 100.0 * r.metrics["robot_authority_fraction"],
                     "robot_windows": r.metrics.get("robot_windows", r.metrics["interventions"])})
    steady_means = [row["steady_abs_l_y_m"] for row in rows]
    summary = {
        "ordering_1_lt_2_lt_3": bool(steady_means[0] < steady_means[1] < steady_means[2]),
        "all_bounded": bool(all(row["max_steady_abs_l_y_m"] < 1.0 for row in rows)),
        "path_length_m": path.length,
        "steady_after_s": after,
        "path_waypoints_m": [list(p) for p in FIG_6_5_WAYPOINTS],
        "initial_pose": list(FIG_6_5_POSE),
        "v_user_mps": 1.0,
    }

    def figure():
        from ..viz.experiments import plot_overlaid_trajectories
        return plot_overlaid_trajectories(path, {n: r.walker(0) for n, r in results.items()}, start=FIG_6_5_POSE)

    return ExperimentResult("passivity-controllers", "Three controllers of §6.6 (Fig 6.5)", rows,
                            PASSIVITY_CONTROLLERS_COLUMNS, summary, {"trajectories": figure})


#: Suffix of the rows whose users walk with thresholds that adapt to free space (issue 13 part 6).
ADAPTIVE_SUFFIX = ", adaptive thresholds"
#: The user kinds of ``passivity-users`` that also run with adaptive thresholds.
ADAPTIVE_USERS = ("drifting", "uncooperative")
#: Columns of the fixed-versus-adaptive comparison of the summary (row column -> key).
ADAPTIVE_COLUMNS = {"runs_with_contact_percent": "contacts_percent", "mean_abs_l_y_m": "mean_abs_l_y_m",
                    "robot_in_control_percent": "robot_in_control_percent", "robot_windows": "robot_windows",
                    "min_clearance_m": "min_clearance_m"}


def passivity_users() -> dict[str, Any]:
    """The simulated population of ``passivity-users``: steering behaviours by name.

    * cooperative: steers towards the path as (6.2) with gentle gains (``follow``);
    * drifting: low-pass filtered white noise on omega (``drift``, §5.3.2);
    * uncooperative: keeps veering, drift around a 0.25 rad/s bias (a 4 m radius turn).
    """
    return {"cooperative": FollowSteering(), "drifting": DriftSteering(),
            "uncooperative": DriftSteering(sigma=0.1, bias=0.25)}


#: The table of ``passivity-users``.
PASSIVITY_USERS_COLUMNS = [
    "user", "mean_abs_l_y_m", "mean_abs_l_y_std_m", "robot_in_control_percent", "robot_in_control_std_percent",
    "robot_windows", "robot_windows_std", "worst_wheel_speed_ratio", "worst_measured_wheel_ratio",
    "worst_settled_wheel_ratio", "mean_speed_ratio", "v_user_estimate_rmse_mps", "driven_while_standing_m",
    "runs_with_contact_percent", "min_clearance_m", "completed_percent"]


@register("passivity-users", "Simulated passivity with Table 6.2 over cooperative, drifting and uncooperative "
          "users (Figs 6.6-6.8)", "Table 6.2, Figs 6.6-6.8", default_runs=10, columns=PASSIVITY_USERS_COLUMNS)
def passivity_users_experiment(runs: int, seed: int, duration: float = 60.0,
                               progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """``runs`` simulated users of each kind on every lab route (§6.7: paths planned in
    the arena with three tables), the full automaton with the Table 6.2 parameters, a steady
    older adult's pace (:data:`PASSIVITY_SPEED`). A last row repeats the drifting users
    with the faster swing of chapter 5 (:data:`LAB_SPEED`) to show what a pace that
    changes within a robot window does to the never-pulling guarantee. Contacts with the tables do not stop
    a run (the simulated people do not see them); each row counts the runs with a contact.

    Issue 13 part 6: the drifting and uncooperative users (:data:`ADAPTIVE_USERS`) also
    walk with ``adaptive_thresholds`` on (rows ``<kind>, adaptive thresholds``: the same
    people, same noise, so the comparison is paired), each route's clearance profile
    computed once from the lab map. The summary's ``adaptive_vs_fixed`` puts contacts,
    mean ``|l_y|``, robot time and windows and the minimum clearance side by side,
    ``adaptive_fewer_contacts`` says per kind whether the adaptive variant had strictly
    fewer runs with a contact, and ``adaptive_thresholds`` gives the routes' clearance and
    factor ``r(s)`` (with ``note``, the reason when nothing changed)."""
    populations = len(passivity_users()) + len(ADAPTIVE_USERS) + 1  # the last: drifting users, chapter-5 pace
    progress.expect(populations * len(LAB_ROUTES) * runs)
    lab, routes = lab_routes()
    world = World(lab.obstacle_polygons())
    walker = DiffDriveWalker()
    params = PassivityParams()
    adaptive = PassivityParams(adaptive_thresholds=True)
    route_clearance = {}
    for label, path, _ in routes:  # the free space along each route, once (read by the adaptive rows only)
        s_grid, clearance = clearance_profile(path, world)
        path.set_clearance(s_grid, clearance)
        scale = adaptive_threshold_scale(clearance, adaptive.theta_q2, margin=adaptive.lateral_margin,
                                         k=adaptive.approach_gain, floor=adaptive.adaptive_floor)
        route_clearance[label] = {"min_m": float(clearance.min()), "median_m": float(np.median(clearance)),
                                  "scale_min": float(scale.min()), "scale_mean": float(scale.mean()),
                                  "share_scaled_down": float(np.mean(scale < 1.0)),
                                  "share_at_floor": float(np.mean(scale <= adaptive.adaptive_floor
                                                                  / adaptive.theta_q2))}
    rows, examples = [], {}
    users = passivity_users()
    population = [(kind, steering, PASSIVITY_SPEED, params) for kind, steering in users.items()]
    population += [(kind + ADAPTIVE_SUFFIX, users[kind], PASSIVITY_SPEED, adaptive) for kind in ADAPTIVE_USERS]
    population.append(("drifting, chapter-5 pace", users["drifting"], LAB_SPEED, params))
    for kind, steering, pace, kind_params in population:
        per: list[dict[str, Any]] = []
        contact_steps = robot_contact_steps = 0
        for label, path, pose in routes:
            controller = SimulatedPassivity(path, kind_params, axle_length=walker.geometry.axle_length,
                                            wheel_radius=walker.geometry.wheel_radius)
            r = simulate_walkers(path, walker, SimulatedUser(path, pace, steering), controller,
                                 np.tile(pose, (runs, 1)), SimSettings(duration=duration, stop_on_collision=False),
                                 seed=seed, world=world, info={"strategy": "simulated_passivity", "route": label},
                                 progress=progress.simulation(runs))
            per.extend(r.per_walker)
            touching = (np.asarray(r.log["clearance"]) <= 0.0) & (np.asarray(r.log["active"]) > 0.5)
            contact_steps += int(touching.sum())
            robot_contact_steps += int((touching & (np.asarray(r.log["authority"]) > 0.5)).sum())
            if label == routes[0][0] and pace is PASSIVITY_SPEED and kind in users:
                examples[kind] = r
        row: dict[str, Any] = {"user": kind}
        for column, key, scale in (("mean_abs_l_y_m", "mean_abs_lateral_error_m", 1.0),
                                   ("robot_in_control_percent", "robot_time_fraction", 100.0),
                                   ("robot_windows", "robot_windows", 1.0),
                                   ("mean_speed_ratio", "mean_speed_ratio", 1.0),
                                   ("v_user_estimate_rmse_mps", "speed_estimate_rmse_mps", 1.0)):
            vals = [scale * m[key] for m in per if m[key] is not None]  # None: no robot window
            row[column], row[std_column(column)] = mean_std(vals) if vals else (float("nan"), float("nan"))
        for column, key in (("worst_wheel_speed_ratio", "max_wheel_speed_ratio"),
                            ("worst_measured_wheel_ratio", "max_measured_wheel_speed_ratio"),
                            ("worst_settled_wheel_ratio", "max_settled_wheel_speed_ratio")):
            vals = [m[key] for m in per if m[key] is not None]
            row[column] = float(max(vals)) if vals else float("nan")
        row["driven_while_standing_m"] = float(np.mean([m["robot_distance_user_still_m"] for m in per]))
        row["runs_with_contact_percent"] = 100.0 * float(np.mean([m["collisions"] > 0 for m in per]))
        row["min_clearance_m"] = float(np.mean([m["min_clearance_m"] for m in per]))
        row["completed_percent"] = 100.0 * float(np.mean([m["completed"] for m in per]))
        row["_per"] = per
        row["_contact_steps"] = (contact_steps, robot_contact_steps)
        rows.append(row)
    steady = [r for (_, _, pace, _), r in zip(population, rows, strict=True) if pace is PASSIVITY_SPEED]
    chapter5 = [r for (_, _, pace, _), r in zip(population, rows, strict=True) if pace is not PASSIVITY_SPEED]
    by = {r["user"]: r for r in rows}
    summary = {
        "users_per_kind": runs, "routes": [r[0] for r in routes],
        # the guarantee as the controller sees it: commanded wheel speeds over its estimate
        "never_pulled": bool(all(not r["worst_wheel_speed_ratio"] > 1.0 + 1e-9 for r in rows)),
        # and as the person feels it: measured wheel speeds over their true pace
        "worst_measured_ratio_steady_pace": _largest(r["worst_measured_wheel_ratio"] for r in steady),
        "worst_measured_ratio_chapter5_pace": _largest(r["worst_measured_wheel_ratio"] for r in chapter5),
        # the robot's own doing: measured over true pace once the motors settled in a window
        "worst_settled_ratio_steady_pace": _largest(r["worst_settled_wheel_ratio"] for r in steady),
        "worst_settled_ratio_chapter5_pace": _largest(r["worst_settled_wheel_ratio"] for r in chapter5),
        "true_pace_tolerance": TRUE_PACE_TOLERANCE,
        "faster_than_the_user": [r["user"] for r in rows
                                 if r["worst_settled_wheel_ratio"] > 1.0 + TRUE_PACE_TOLERANCE],
        "never_faster_than_the_user": bool(all(not r["worst_settled_wheel_ratio"] > 1.0 + TRUE_PACE_TOLERANCE
                                               for r in rows)),
        "table_6_2": {"alpha": params.alpha, "Omega_radps": params.omega_threshold,
                      "theta_q1_deg": math.degrees(params.theta_q1), "theta_q2_deg": math.degrees(params.theta_q2),
                      "T_R_s": params.robot_window, "T_U_max_s": params.user_window_max,
                      "a1": params.a1, "a2": params.a2, "a3": params.a3},
        "pace": {"mean_mps": PASSIVITY_SPEED.mean, "amplitude_mps": PASSIVITY_SPEED.amplitude,
                 "frequency_hz": PASSIVITY_SPEED.frequency},
        "chapter5_pace": {"mean_mps": LAB_SPEED.mean, "amplitude_mps": LAB_SPEED.amplitude,
                          "frequency_hz": LAB_SPEED.frequency},
    }
    # issue 13 part 6: fixed against adaptive thresholds, per user kind (paired users)
    summary["adaptive_vs_fixed"] = {
        kind: {variant: {key: by[row_name][column] for column, key in ADAPTIVE_COLUMNS.items()}
               for variant, row_name in (("fixed", kind), ("adaptive", kind + ADAPTIVE_SUFFIX))}
        for kind in ADAPTIVE_USERS}
    summary["adaptive_fewer_contacts"] = {
        kind: bool(by[kind + ADAPTIVE_SUFFIX]["runs_with_contact_percent"] < by[kind]["runs_with_contact_percent"])
        for kind in ADAPTIVE_USERS}
    # the same people with the same noise: identical runs where r(s) = 1 along the whole route
    summary["adaptive_identical_to_fixed"] = {
        kind: _same_metrics(by[kind]["_per"], by[kind + ADAPTIVE_SUFFIX]["_per"]) for kind in ADAPTIVE_USERS}
    # where the contacts happen: the share of the steps in contact with a table spent with the robot in control
    summary["contact_steps_robot_in_control"] = {
        r["user"]: (r["_contact_steps"][1] / r["_contact_steps"][0] if r["_contact_steps"][0] else None)
        for r in rows}
    summary["adaptive_thresholds"] = _adaptive_summary(adaptive, route_clearance, summary, walker.geometry)
    for row in rows:
        del row["_per"], row["_contact_steps"]
    kinds = list(examples)

    def trajectories():
        from ..viz.plots import plot_trajectory
        return plot_trajectory([examples[k] for k in kinds], kinds, walkers=4)

    def errors():  # Fig 6.7: e_theta with p, q and the thresholds, last 30 s
        from ..viz.plots import plot_errors
        return plot_errors([examples[k] for k in kinds], kinds)

    def wheels():  # Fig 6.8
        from ..viz.plots import plot_wheel_speeds
        return plot_wheel_speeds([examples[k] for k in kinds], kinds, last=30.0)

    return ExperimentResult("passivity-users", "Simulated passivity over a population of simulated users", rows,
                            PASSIVITY_USERS_COLUMNS, summary,
                            {"trajectories": trajectories, "errors": errors, "wheels": wheels})


def _same_metrics(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> bool:
    """Whether two lists of per-walker metrics are equal, value for value (NaN equal to NaN)."""
    def same(x: Any, y: Any) -> bool:
        if isinstance(x, float) and isinstance(y, float):
            return x == y or (math.isnan(x) and math.isnan(y))
        return bool(x == y)

    return len(a) == len(b) and all(m.keys() == n.keys() and all(same(m[k], n[k]) for k in m)
                                    for m, n in zip(a, b, strict=True))


def _adaptive_summary(params: PassivityParams, route_clearance: dict[str, Any], summary: dict[str, Any],
                      geometry: Any) -> dict[str, Any]:
    """The settings of the adaptive thresholds, the routes' clearance and factor ``r(s)``,
    and ``note``: why the adaptive rows have no fewer contacts, when they have not."""
    approach = TanhApproach(k=params.approach_gain)
    # r(s) < 1 only where c(s) - m < l_o(theta_q2) (no widening: the configured thresholds are the maximum)
    onset = params.lateral_margin + approach.critical_distance(params.theta_q2)
    out: dict[str, Any] = {"lateral_margin_m": params.lateral_margin, "floor_deg": math.degrees(params.adaptive_floor),
                           "approach_gain_per_m": params.approach_gain, "clearance_spacing_m": 0.1,
                           "critical_distance_fixed_m": approach.critical_distance(params.theta_q2),
                           "scaled_below_clearance_m": onset, "routes": route_clearance}
    fewer = summary["adaptive_fewer_contacts"]
    if all(fewer.values()):
        out["note"] = "the adaptive thresholds had fewer runs with a contact for every user kind"
        return out
    smallest = min(r["min_m"] for r in route_clearance.values())
    shares = {k: summary["contact_steps_robot_in_control"][k] for k in ADAPTIVE_USERS}
    where = "; ".join(f"{k}: {100.0 * s:.0f} % with the robot in control, {100.0 * (1.0 - s):.0f} % with the user"
                      for k, s in shares.items() if s is not None) or "no contact at all"
    where = "steps in contact with a table (fixed thresholds): " + where
    if all(r["share_scaled_down"] == 0.0 for r in route_clearance.values()):
        out["note"] = (f"no fewer contacts: r(s) = 1 along every route, the adaptive thresholds are the fixed ones "
                       f"(identical runs: {all(summary['adaptive_identical_to_fixed'].values())}). The thresholds "
                       f"shrink only where the clearance of the path is below m + |delta^-1(theta_q2)| = "
                       f"{onset:.3f} m (theta_q2 = {math.degrees(params.theta_q2):g} deg of Table 6.2 with "
                       f"k = {params.approach_gain:g} 1/m already gives l_o = "
                       f"{approach.critical_distance(params.theta_q2):.3f} m), and the routes keep at least "
                       f"{smallest:.3f} m (and they widen nowhere). The contacts come from the excursions the "
                       "time windows allow (the robot takes over only when a user window ends) and from the "
                       f"walker's footprint (radius {geometry.footprint_radius:g} m, {geometry.footprint_offset:g} m "
                       f"ahead of the axle) against a margin of {params.lateral_margin:g} m; {where}")
    else:
        out["note"] = ("no fewer contacts for " + ", ".join(k for k, v in fewer.items() if not v) + ": the smaller "
                       "thresholds make the robot required (q = 1) sooner, but it takes over only when a user "
                       f"window (T_U of (6.12)) ends; {where}")
    return out
