"""Experiments of thesis chapter 8: probabilistic authority sharing from the localization
covariance (§8.5 simulations, Figs 8.3, 8.4, 8.6; §8.6 corridor, Fig 8.5).

Choices the thesis leaves open (slip 11 of the spec index), kept here:

* **The simulated path of Figs 8.3-8.4** is not given: :data:`LP_WAYPOINTS` is a 41 m
  path along x with a gentle S bend (3 m to the left between x = 10 and 30 m, back by
  x = 40 m), followed at a constant 1 m/s from its start, on the path and aligned with it.
* **The landmark deployment** of [87] ("at least one marker always in the field of
  view") is a square grid (:func:`in_view_grid_spacing`) covering the path's bounding box
  with a :data:`LP_GRID_MARGIN` margin: its spacing keeps a grid point inside the
  inscribed circle of the camera's field-of-view triangle wherever the walker is and
  whatever its heading, so a reading is made at every reading instant (off the path too).
* **The start**: the estimate is drawn around the true start pose with one landmark
  reading's uncertainty (10 cm, 10 deg), ``P0`` accordingly (:data:`LP_INITIAL_STD`).
* **The user** is the neutral one of §8.5, ``omega_user = 0`` (``straight``), on the
  unicycle walker; the encoders' noise is 13 mm per wheel revolution, readings 10 cm and
  10 deg (the defaults of :class:`~sharewalk.localization.EkfParams` and
  :class:`~sharewalk.localization.LandmarkSensorParams`).
* **The attitude error** of the table and of Fig 8.4 is the *true* one of the loop's
  monitor (the logged ``e_theta``: the static Frenet frame of the true pose with the
  approaching angle (4.10) of the same gain as the controller's), not the controller's
  estimate; the path error is the true distance to the path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..control.probabilistic import ProbabilisticParams, ProbabilisticSharing
from ..geometry.path import Path
from ..localization.ekf import EkfEstimator, EkfParams
from ..localization.landmarks import LandmarkCamera, LandmarkSensorParams, grid_landmarks
from ..models.walkers import UnicycleWalker
from ..sim.loop import SimSettings, simulate_walkers
from ..sim.result import Result
from ..users.speed import ConstantSpeed
from ..users.steering import DriftSteering, FollowSteering, StraightSteering
from ..users.user import SimulatedUser
from .base import NO_PROGRESS, ExperimentResult, Progress, register

D = math.radians

#: The simulated path of Figs 8.3-8.4 (chosen, module docstring) [m].
LP_WAYPOINTS = ((0.0, 0.0), (10.0, 0.0), (20.0, 3.0), (30.0, 3.0), (40.0, 0.0))
#: Reading periods Delta t of Figs 8.3-8.4 [s] (0: a reading at every 7 ms step).
LP_PERIODS = (0.0, 1.0, 3.0, 4.0)
#: The user's pace [m/s] (chosen; §8.5 gives none).
LP_SPEED = 1.0
#: Margin of the landmark grid around the path's bounding box [m].
LP_GRID_MARGIN = 3.0
#: Initial uncertainty [m, m, rad]: that of one landmark reading (§8.5).
LP_INITIAL_STD = (0.10, 0.10, D(10.0))
#: The §8.5 controller: kappa_x = 1, kappa = 0.5, p* = 0.9, Gamma_1 = -0.03, Gamma_2 = -0.24.
SIM_PARAMS = ProbabilisticParams(kappa=0.5, kappa_x=1.0, p1=0.9, p2=0.9, gamma1=-0.03, gamma2=-0.24)
#: The §8.6 controller: p_1* = 0.7, p_2* = 0.9, Gamma_1 = -0.004, Gamma_2 = -0.137.
EXP_PARAMS = ProbabilisticParams(kappa=0.5, kappa_x=1.0, p1=0.7, p2=0.9, gamma1=-0.004, gamma2=-0.137)
#: Safety factor of :func:`in_view_grid_spacing` below the geometric limit.
GRID_SAFETY = 0.95
#: The thesis's trend of Fig 8.4 (§8.5), quoted in the summary.
THESIS_TREND = ("the larger Delta t, the larger the attitude error e_theta, since the user is endowed with more "
                "control authority in the presence of large uncertainty. A similar behavior is obtained for the "
                "worst case distance to the path (§8.5, Fig 8.4)")


def in_view_grid_spacing(params: LandmarkSensorParams) -> float:
    """Spacing [m] of a square landmark grid that always has a landmark in the camera's
    field of view: the triangle (apex angle ``camera_fov``, height ``camera_range``)
    contains its inscribed circle, of radius ``r = h sin(a/2) / (1 + sin(a/2))``, and
    every disc of radius ``r`` holds a point of a square grid of spacing ``r sqrt 2``;
    :data:`GRID_SAFETY` of it."""
    half = 0.5 * params.camera_fov
    r = params.camera_range * math.sin(half) / (1.0 + math.sin(half))
    return GRID_SAFETY * math.sqrt(2.0) * r


def period_label(period: float) -> str:
    return f"Delta t = {period:g} s"


def landmark_period_setup(period: float, duration: float | None = None) -> dict[str, Any]:
    """The §8.5 set-up of one reading period: path, walker, user, controller, EKF (with its
    camera and landmark grid), initial pose and settings."""
    path = Path.from_waypoints(LP_WAYPOINTS)
    walker = UnicycleWalker()
    sensor = LandmarkSensorParams(reading_period=float(period))
    pl = path.polyline()
    m = LP_GRID_MARGIN
    landmarks = grid_landmarks((pl[:, 0].min() - m, pl[:, 1].min() - m, pl[:, 0].max() + m, pl[:, 1].max() + m),
                               in_view_grid_spacing(sensor))
    estimator = EkfEstimator(walker.geometry, EkfParams(initial_std=LP_INITIAL_STD),
                             LandmarkCamera(landmarks, sensor))
    if duration is None:  # room for the walkers that wander off before the path end
        duration = 1.5 * path.length / LP_SPEED
    return {"path": path, "walker": walker, "user": SimulatedUser(path, ConstantSpeed(mean=LP_SPEED),
                                                                  StraightSteering()),
            "controller": ProbabilisticSharing(path, SIM_PARAMS), "estimator": estimator, "landmarks": landmarks,
            "pose": tuple(float(v) for v in path.pose(0.0)), "settings": SimSettings(duration=duration)}


def run_period(period: float, runs: int, seed: int, duration: float | None = None,
               progress: Progress = NO_PROGRESS) -> Result:
    """One batch of ``runs`` walkers of :func:`landmark_period_setup` (vectorized)."""
    su = landmark_period_setup(period, duration)
    return simulate_walkers(su["path"], su["walker"], su["user"], su["controller"], np.tile(su["pose"], (runs, 1)),
                            su["settings"], seed=seed, estimator=su["estimator"],
                            info={"strategy": "probabilistic", "reading_period_s": period},
                            progress=progress.simulation(runs))


def on_path_mask(r: Result) -> np.ndarray:
    """(T, B): logged steps of active walkers before the path end (past it the closest
    point is the end point and the distance is not a path error)."""
    log = r.log
    return (log["active"] > 0.5) & (log["s"] < r.path.length - 1e-9)


def _quartiles(values: np.ndarray) -> tuple[float, float, float]:
    q1, med, q3 = np.percentile(np.asarray(values, dtype=float), [25.0, 50.0, 75.0])
    return float(q1), float(med), float(q3)


def non_decreasing(values: list[float]) -> bool:
    return bool(all(b >= a for a, b in zip(values, values[1:], strict=False)))


def period_statistics(r: Result) -> dict[str, Any]:
    """The row of one period and the samples of its box plots (``_abs_e_deg``: |e_theta|
    over time and runs, ``_max_err``: the maximum path error of each run)."""
    mask = on_path_mask(r)
    e = np.degrees(np.abs(r.log["e_theta"][mask]))
    dist = np.where(mask, r.log["distance"], -np.inf).max(axis=0)
    e1, e2, e3 = _quartiles(e)
    d1, d2, d3 = _quartiles(dist)
    per_run = [float(np.median(np.abs(r.log["e_theta"][mask[:, i], i]))) for i in range(r.batch) if mask[:, i].any()]
    q = r.log["ctrl.q"]
    both = mask[1:] & mask[:-1]
    take = both & (q[1:] > 0.5) & (q[:-1] < 0.5)
    back = both & (q[1:] < 0.5) & (q[:-1] > 0.5)
    e_true = np.degrees(np.abs(r.log["e_theta"][1:]))
    e_hat = np.degrees(np.abs(r.log["ctrl.e_theta"][1:]))

    def at(values: np.ndarray, where: np.ndarray) -> float:
        return float(np.median(values[where])) if where.any() else float("nan")

    met = r.metrics
    per = r.per_walker
    return {
        "median_abs_e_theta_deg": e2, "abs_e_theta_q1_deg": e1, "abs_e_theta_q3_deg": e3,
        "median_max_path_error_m": d2, "max_path_error_q1_m": d1, "max_path_error_q3_m": d3,
        "per_run_median_abs_e_theta_mean_deg": math.degrees(float(np.mean(per_run))),
        "per_run_median_abs_e_theta_std_deg": math.degrees(float(np.std(per_run))),
        "robot_in_control_percent": 100.0 * float(met["robot_authority_fraction"]),
        "takeovers_per_run": float(take.sum()) / r.batch,
        "abs_e_theta_at_takeover_deg": at(e_true, take), "abs_e_hat_at_takeover_deg": at(e_hat, take),
        "abs_e_theta_at_handback_deg": at(e_true, back), "abs_e_hat_at_handback_deg": at(e_hat, back),
        "mean_position_error_m": float(met["mean_position_error_m"]),
        "max_position_error_m": float(met["max_position_error_m"]),
        "nees": float(met["nees_mean"]),
        "readings_per_run": float(np.mean([m["landmark_readings"] for m in per])),
        "completed_percent": 100.0 * float(met.get("completed_fraction", float(met["completed"]))),
        "_abs_e_deg": e.astype(np.float32), "_max_err": dist,
    }


LP_COLUMNS = ["reading_period_s", "median_abs_e_theta_deg", "abs_e_theta_q1_deg", "abs_e_theta_q3_deg",
              "per_run_median_abs_e_theta_mean_deg", "per_run_median_abs_e_theta_std_deg",
              "median_max_path_error_m", "max_path_error_q1_m", "max_path_error_q3_m", "robot_in_control_percent",
              "takeovers_per_run", "abs_e_theta_at_takeover_deg", "abs_e_hat_at_takeover_deg",
              "abs_e_theta_at_handback_deg", "abs_e_hat_at_handback_deg", "mean_position_error_m",
              "max_position_error_m", "nees", "readings_per_run", "completed_percent"]


@register("landmark-period", "Probabilistic authority sharing against the landmark reading period (Figs 8.3-8.4)",
          "Figs 8.3-8.4", default_runs=100, columns=LP_COLUMNS)
def landmark_period(runs: int, seed: int, duration: float | None = None, periods: tuple[float, ...] = LP_PERIODS,
                    progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """§8.5: ``runs`` walkers per reading period (one vectorized batch each, the same seed:
    the same encoder and reading noise streams), the §8.5 controller and noise, a neutral
    user (``omega_user = 0``) at 1 m/s on the unicycle walker, landmarks on a grid that
    keeps one always in view (module docstring). ``duration`` defaults to 1.5 times the
    path's walking time. Per period: quartiles of the true ``|e_theta|`` over time and runs
    and of the maximum path error of each run (both before the path end), the robot's
    share of time in control, the EKF's mean position error and NEES."""
    rows: list[dict[str, Any]] = []
    examples: dict[str, dict[str, np.ndarray]] = {}
    landmarks = None
    path = None
    progress.expect(len(periods) * runs)
    for period in periods:
        r = run_period(period, runs, seed, duration, progress=progress)
        row = {"reading_period_s": float(period), **period_statistics(r)}
        rows.append(row)
        w = r.walker(0)
        examples[period_label(period)] = {"x": w["x"], "y": w["y"], "q": w["ctrl.q"]}
        landmarks = r.info["landmarks"]
        path = r.path
        del r
    samples_e = [row.pop("_abs_e_deg") for row in rows]
    samples_d = [row.pop("_max_err") for row in rows]
    med_e = [row["median_abs_e_theta_deg"] for row in rows]
    med_d = [row["median_max_path_error_m"] for row in rows]
    e_ok, d_ok = non_decreasing(med_e), non_decreasing(med_d)
    sensor = LandmarkSensorParams()
    summary: dict[str, Any] = {
        "thesis_trend": THESIS_TREND,
        "median_abs_e_theta_non_decreasing": e_ok,
        "median_max_path_error_non_decreasing": d_ok,
        "trend_reproduced": bool(e_ok and d_ok),
        "periods_s": [float(p) for p in periods],
        "median_abs_e_theta_deg": med_e, "median_max_path_error_m": med_d,
        "attitude_error": "true e_theta of the loop's monitor (static frame of the true pose, approaching angle "
                          "(4.10) with the controller's gain), over the logged steps of every run before the path "
                          "end",
        "path_error": "true distance to the path; its maximum over each run, before the path end",
        "path_waypoints_m": [list(p) for p in LP_WAYPOINTS], "path_length_m": float(path.length) if path else None,
        "v_user_mps": LP_SPEED, "user": "straight (omega_user = 0), unicycle walker",
        "landmarks": int(len(landmarks)) if landmarks is not None else 0,
        "landmark_grid_spacing_m": in_view_grid_spacing(sensor), "landmark_grid_margin_m": LP_GRID_MARGIN,
        "controller": {"kappa": SIM_PARAMS.kappa, "kappa_x": SIM_PARAMS.kappa_x, "p1": SIM_PARAMS.p1,
                       "p2": SIM_PARAMS.p2, "gamma1": SIM_PARAMS.gamma1, "gamma2": SIM_PARAMS.gamma2},
        "noise": {"encoder_m_per_rev": EkfParams().sigma_wheel, "landmark_m": sensor.landmark_noise,
                  "landmark_deg": math.degrees(sensor.landmark_heading_noise)},
        "initial_std": [LP_INITIAL_STD[0], LP_INITIAL_STD[1], math.degrees(LP_INITIAL_STD[2])],
    }
    summary["note"] = _trend_note(rows, e_ok, d_ok)
    def paths():
        from ..viz.chapter8 import plot_period_paths
        return plot_period_paths(path, examples, landmarks)

    def boxes():
        from ..viz.chapter8 import plot_period_boxes
        return plot_period_boxes([f"{p:g} s" for p in periods], samples_e, samples_d)

    return ExperimentResult("landmark-period", "Reading period against attitude and path error (Figs 8.3-8.4)",
                            rows, LP_COLUMNS, summary, {"paths": paths, "boxes": boxes})


def _trend_note(rows: list[dict[str, Any]], e_ok: bool, d_ok: bool) -> str:
    """What the runs show against the thesis's trend, and why (module docstring of the experiment)."""
    share = ", ".join(f"{r['robot_in_control_percent']:.0f} %" for r in rows)
    err = ", ".join(f"{r['mean_position_error_m']:.3f} m" for r in rows)
    take = ", ".join(f"{r['abs_e_theta_at_takeover_deg']:.1f}" for r in rows)
    back = ", ".join(f"{r['abs_e_theta_at_handback_deg']:.1f}" for r in rows)
    spread = ", ".join(f"{r['per_run_median_abs_e_theta_mean_deg']:.1f} +- {r['per_run_median_abs_e_theta_std_deg']:.1f}"
                       for r in rows)
    common = (f" The localization error grows with the period (mean position error {err}); the robot holds the "
              f"authority {share} of the time: with p* = 0.9 and Gamma_1 = -0.03 it hands back as soon as |e_hat| "
              "is about 14 deg, so even with continuous readings it leads only while it corrects (the thesis says "
              "'most of the time' for Delta t = 0 and 1 s). The true |e_theta| at the take-overs is "
              f"{take} deg and at the hand-backs {back} deg (medians over the switches); the per-run medians of "
              f"|e_theta| are {spread} deg (mean +- std over the runs).")
    if e_ok and d_ok:
        return "reproduced: the median |e_theta| and the median maximum path error do not decrease with Delta t." + common
    which = [n for n, ok in (("median |e_theta|", e_ok), ("median maximum path error", d_ok)) if not ok]
    return (f"not reproduced for the {' and the '.join(which)}: it does not grow monotonically with the reading "
            "period. Cause: the pooled |e_theta| of a neutral user (omega_user = 0) is set by the ramps of the "
            "attitude error between the hand-back and take-over thresholds while the user leads (most of the "
            "time, on every period alike); the period changes only where the switches happen, and for small "
            "periods the covariance is too small to move them by more than about a degree, which is the size of "
            "the differences between those periods. Parameters were not tuned." + common)


# ---------------------------------------------------------------- Fig 8.6
#: The reading period of the run of ``reliability-distribution`` [s]: long enough for the
#: covariance to grow visibly between readings.
RD_PERIOD = 4.0


def _pick_instants(w: dict[str, np.ndarray]) -> list[tuple[str, int]]:
    """Rows of the chosen instants: the first take-over (q 0 -> 1) and the following
    hand-back (q 1 -> 0), just after the first landmark reading past 5 s, and just before
    the next one (the longest stretch without a reading)."""
    q = w["ctrl.q"]
    out: list[tuple[str, int]] = []
    up = np.flatnonzero((q[1:] > 0.5) & (q[:-1] < 0.5)) + 1
    down = np.flatnonzero((q[1:] < 0.5) & (q[:-1] > 0.5)) + 1
    if len(up):
        out.append(("robot takes over (q: 0 -> 1)", int(up[0])))
        later = down[down > up[0]]
        if len(later):
            out.append(("robot hands back (q: 1 -> 0)", int(later[0])))
    reading = np.flatnonzero(w["est.reading"] != 0) if "est.reading" in w else np.zeros(0, dtype=int)
    after = reading[w["t"][reading] >= 5.0]
    if len(after):
        out.append(("just after a landmark reading", int(min(after[0] + 1, len(q) - 1))))
        if len(after) > 1:
            out.append((f"just before the next reading ({RD_PERIOD:g} s without one)", int(after[1] - 1)))
    return sorted(out, key=lambda item: item[1])


#: The table of ``reliability-distribution``.
RD_COLUMNS = ["instant", "t_s", "v_mps", "v_dot_mean", "v_dot_std", "e_hat_deg", "e_theta_true_deg", "sigma_xy_m",
              "sigma_theta_deg", "p_gamma1", "p_gamma2", "q"]


@register("reliability-distribution", "Distribution of the Lyapunov rate V_dot at chosen instants (Fig 8.6)",
          "Fig 8.6", default_runs=1, columns=RD_COLUMNS)
def reliability_distribution(runs: int, seed: int, duration: float | None = None, period: float = RD_PERIOD,
                             progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """The Gaussian pdf of ``V_dot`` (mean ``vdot_mean``, std ``vdot_std`` of (8.7), the
    strategy's logged signals) at chosen instants (:func:`_pick_instants`) of one walker of
    the §8.5 set-up with reading period ``period``; ``runs`` walkers are simulated, the
    first is shown (the thesis shows one run)."""
    progress.expect(max(1, runs))
    r = run_period(period, max(1, runs), seed, duration, progress=progress)
    w = r.walker(0)
    rows = []
    for label, row in _pick_instants(w):
        v = float(w["v"][row])
        rows.append({"instant": label, "t_s": float(w["t"][row]), "v_mps": v,
                     "v_dot_mean": float(w["ctrl.vdot_mean"][row]), "v_dot_std": float(w["ctrl.vdot_std"][row]),
                     "e_hat_deg": math.degrees(float(w["ctrl.e_theta"][row])),
                     "e_theta_true_deg": math.degrees(float(w["e_theta"][row])),
                     "sigma_xy_m": float(w["est.sigma_xy"][row]),
                     "sigma_theta_deg": math.degrees(float(w["est.sigma_theta"][row])),
                     "p_gamma1": float(w["ctrl.p_gamma1"][row]), "p_gamma2": float(w["ctrl.p_gamma2"][row]),
                     "q": float(w["ctrl.q"][row])})
    v_ref = float(np.median(w["v"])) if len(w["v"]) else LP_SPEED
    p = SIM_PARAMS
    summary = {"reading_period_s": period, "instants": len(rows),
               "thresholds": {"v Gamma_1": v_ref * p.gamma1, "v Gamma_2": v_ref * p.gamma2, "p1": p.p1, "p2": p.p2},
               "note": "V_dot ~ N(vdot_mean, vdot_std^2) by (8.7) with Xi = kappa G + H and the pose covariance "
                       "mapped into the Frenet frame (control/probabilistic.py); p_Gamma = Pr(V_dot < v Gamma)"}

    def pdfs():
        from ..viz.chapter8 import plot_vdot_distributions
        return plot_vdot_distributions([{"label": f"{row['instant']}, t = {row['t_s']:.2f} s",
                                         "mean": row["v_dot_mean"], "std": row["v_dot_std"]} for row in rows],
                                       {"v Gamma_1": v_ref * p.gamma1, "v Gamma_2": v_ref * p.gamma2})

    def timeline():
        from ..viz.chapter8 import plot_reliability_run
        return plot_reliability_run(w, [{"label": row["instant"], "t": row["t_s"]} for row in rows],
                                    {"p_1*": p.p1} if p.p1 == p.p2 else {"p_1*": p.p1, "p_2*": p.p2})

    return ExperimentResult("reliability-distribution", "V_dot distributions at chosen instants (Fig 8.6)", rows,
                            RD_COLUMNS, summary, {"pdfs": pdfs, "timeline": timeline})


# ---------------------------------------------------------------- §8.6, Fig 8.5
#: The map of §8.6 and the walker's start in a room (``room_a``, facing its door) [m, m, rad].
CORRIDOR_MAP = "department"
CORRIDOR_START = (3.2, 2.5, math.pi / 2)
#: The goal: down the corridor past the crossing of the two corridors.
CORRIDOR_GOAL = "entrance"
#: The three landmarks of §8.6 among the map's: #1 in the room before its door, #2 at the
#: start of the corridor, #3 before the crossing (the map's first three).
CORRIDOR_LANDMARKS = (0, 1, 2)
#: The user's pace [m/s] (chosen: an older adult's).
CORRIDOR_SPEED = 0.8
#: The walker starts lost (a kidnapped robot, sub-path A): std of its initial estimate [m, m, rad].
CORRIDOR_INITIAL_STD = (2.0, 2.0, D(45.0))


@dataclass(frozen=True, kw_only=True)
class CorridorSteering:
    """A user who roughly follows the corridor: steers towards the planned path as law
    (6.2) with a gentle gain (:class:`~sharewalk.users.steering.FollowSteering`, on the
    true pose: the person sees the corridor) plus a low-pass filtered white noise on
    ``omega`` (:class:`~sharewalk.users.steering.DriftSteering`), the two turning rates
    added. Chosen values (§8.6 gives none)."""

    acts_on = "omega"

    follow: FollowSteering = field(default_factory=lambda: FollowSteering(kappa=0.5))
    drift: DriftSteering = field(default_factory=lambda: DriftSteering(sigma=0.15, tau=1.0))

    def init(self, batch: int, path: Path, noise: Any, obs: Any) -> tuple[Any, Any]:
        return self.follow.init(batch, path, noise, obs), self.drift.init(batch, path, noise, obs)

    def step(self, state: tuple[Any, Any], obs: Any, dt: float, noise: Any, cues: Any = None
             ) -> tuple[tuple[Any, Any], np.ndarray]:
        fs, w_follow = self.follow.step(state[0], obs, dt, noise, cues)
        ds, w_drift = self.drift.step(state[1], obs, dt, noise, cues)
        return (fs, ds), w_follow + w_drift


def corridor_setup(duration: float | None = None) -> dict[str, Any]:
    """The §8.6 set-up: the department map, the planned path from ``room_a`` to the
    entrance, the three landmarks, the §8.6 controller, the walker starting lost."""
    from ..planning import load_bundled_map, plan_path

    m = load_bundled_map(CORRIDOR_MAP)
    plan = plan_path(m, start=CORRIDOR_START, goal=CORRIDOR_GOAL)
    path = plan.path
    landmarks = np.asarray(m.landmarks)[list(CORRIDOR_LANDMARKS)]
    walker = UnicycleWalker()
    sensor = LandmarkSensorParams(reading_period=0.0)  # sparse landmarks: read whenever one is in view
    estimator = EkfEstimator(walker.geometry, EkfParams(initial_std=CORRIDOR_INITIAL_STD),
                             LandmarkCamera(landmarks, sensor))
    if duration is None:
        duration = 1.4 * path.length / CORRIDOR_SPEED
    return {"map": m, "plan": plan, "path": path, "landmarks": landmarks, "walker": walker,
            "user": SimulatedUser(path, ConstantSpeed(mean=CORRIDOR_SPEED), CorridorSteering()),
            "controller": ProbabilisticSharing(path, EXP_PARAMS), "estimator": estimator,
            "pose": CORRIDOR_START, "settings": SimSettings(duration=duration)}


def _stretches(path: Path, landmarks: np.ndarray) -> list[tuple[str, float, float]]:
    """Stretches of the path between the landmarks' closest points: ``(label, s0, s1)``."""
    s_lm = np.sort(np.asarray(path.project(landmarks[:, 0], landmarks[:, 1]).s, dtype=float))
    edges = [0.0, *s_lm.tolist(), path.length]
    names = ["start to #1 (room)", "#1 to #2 (door)", "#2 to #3 (corridor)", "#3 to the goal (no landmark)"]
    return [(names[k] if k < len(names) else f"stretch {k + 1}", edges[k], edges[k + 1])
            for k in range(len(edges) - 1)]


#: The table of ``corridor-landmarks``.
CORRIDOR_LANDMARKS_COLUMNS = ["stretch", "from_s_m", "to_s_m", "robot_leads_percent", "takeovers_per_run", "mean_sigma_xy_m",
                    "mean_position_error_m", "mean_distance_to_path_m", "time_per_run_s"]


@register("corridor-landmarks", "Probabilistic authority sharing in a corridor with three landmarks (Fig 8.5)",
          "§8.6, Fig 8.5", default_runs=10, columns=CORRIDOR_LANDMARKS_COLUMNS)
def corridor_landmarks(runs: int, seed: int, duration: float | None = None,
                       progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """§8.6 in simulation: from a room of the ``department`` map through the corridor past
    the crossing, landmarks only at the three decision points, the §8.6 controller
    (kappa_x = 1, kappa = 0.5, p1* = 0.7, p2* = 0.9, Gamma_1 = -0.004, Gamma_2 = -0.137),
    the walker starting lost (:data:`CORRIDOR_INITIAL_STD`), a user who roughly follows
    the corridor (:class:`CorridorSteering`). ``runs`` walkers (the figures show the one
    whose robot took over most often); per stretch between the
    landmarks: the share of time the robot leads, the position uncertainty and error, the
    true distance to the path. Walls do not stop the simulated walkers (the figure shows
    where they would touch)."""
    progress.expect(runs)
    su = corridor_setup(duration)
    path = su["path"]
    r = simulate_walkers(path, su["walker"], su["user"], su["controller"], np.tile(su["pose"], (runs, 1)),
                         su["settings"], seed=seed, estimator=su["estimator"],
                         info={"strategy": "probabilistic", "map": CORRIDOR_MAP}, progress=progress.simulation(runs))
    log = r.log
    active = log["active"] > 0.5
    err = np.hypot(log["est.x"] - log["x"], log["est.y"] - log["y"])
    rows = []
    for label, s0, s1 in _stretches(path, su["landmarks"]):
        inside = active & (log["s"] >= s0) & (log["s"] < s1 if s1 < path.length else log["s"] <= s1)
        n = int(inside.sum())

        def mean(values: np.ndarray, where: np.ndarray = inside, n: int = n) -> float:
            return float(values[where].mean()) if n else float("nan")

        rows.append({"stretch": label, "from_s_m": s0, "to_s_m": s1,
                     "robot_leads_percent": 100.0 * mean((log["ctrl.q"] > 0.5).astype(float)),
                     "takeovers_per_run": float(((log["ctrl.q"][1:] > 0.5) & (log["ctrl.q"][:-1] < 0.5)
                                                  & inside[1:]).sum()) / runs,
                     "mean_sigma_xy_m": mean(log["est.sigma_xy"]), "mean_position_error_m": mean(err),
                     "mean_distance_to_path_m": mean(log["distance"]),
                     "time_per_run_s": n * su["settings"].dt * su["settings"].log_interval(runs) / runs})
    per = r.per_walker
    summary = {"map": CORRIDOR_MAP, "start": list(CORRIDOR_START), "goal": CORRIDOR_GOAL,
               "path_length_m": path.length, "landmarks_m": su["landmarks"].tolist(),
               "v_user_mps": CORRIDOR_SPEED,
               "initial_std": [CORRIDOR_INITIAL_STD[0], CORRIDOR_INITIAL_STD[1],
                               math.degrees(CORRIDOR_INITIAL_STD[2])],
               "controller": {"kappa": EXP_PARAMS.kappa, "kappa_x": EXP_PARAMS.kappa_x, "p1": EXP_PARAMS.p1,
                              "p2": EXP_PARAMS.p2, "gamma1": EXP_PARAMS.gamma1, "gamma2": EXP_PARAMS.gamma2},
               "robot_in_control_percent": 100.0 * float(r.metrics["robot_authority_fraction"]),
               "completed_percent": 100.0 * float(r.metrics.get("completed_fraction", 0.0)),
               "readings_per_run": float(np.mean([m["landmark_readings"] for m in per])),
               "mean_position_error_m": float(r.metrics["mean_position_error_m"]),
               # runs the robot, on a wrong estimate, led more than 1 m off the planned path (sub-path G of §8.6)
               "runs_off_path_over_1m": int((np.where(active, log["distance"], 0.0).max(axis=0) > 1.0).sum()),
               "user": "follows the planned path as (6.2) with kappa = 0.5 plus drift (sigma 0.15 rad/s, tau 1 s)"}
    # the figures show the walker whose robot took over most often (walker 0 on a tie)
    q_log = log["ctrl.q"]
    switches = ((q_log[1:] > 0.5) & (q_log[:-1] < 0.5) & active[1:]).sum(axis=0)
    shown = int(np.argmax(switches))
    summary["figure_walker"] = shown
    w = r.walker(shown)
    walls = su["map"].obstacle_polygons(include_walls=True)
    marks = np.unique(np.concatenate([np.searchsorted(w["t"], np.arange(0.0, w["t"][-1], 5.0)),
                                      np.flatnonzero(np.diff((w["ctrl.q"] > 0.5).astype(int)) != 0)]))
    marks = marks[marks < len(w["t"])]

    def trajectory():
        from ..viz.chapter8 import plot_corridor_run
        return plot_corridor_run(path, w, su["landmarks"], walls, [int(k) for k in marks])

    def reliability():
        from ..viz.chapter8 import plot_reliability_run
        return plot_reliability_run(w, [], {"p_1*": EXP_PARAMS.p1, "p_2*": EXP_PARAMS.p2})

    return ExperimentResult("corridor-landmarks", "Corridor with three landmarks (§8.6, Fig 8.5)", rows,
                            CORRIDOR_LANDMARKS_COLUMNS, summary, {"trajectory": trajectory, "reliability": reliability})
