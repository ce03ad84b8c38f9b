"""Experiments of thesis chapter 9 with moving people: the shapes of the limit cycle
(§9.7, Fig 9.11), the scripted humans of §9.8.3 (Figs 9.25-9.30) and real recordings
(ETH, UCY zara01 and univ: the "real scenario" of §9.8.3).

Choices the thesis leaves open, kept here:

* **Fig 9.11** (``limit-cycle-shapes``): one walker from (-8, 0) heading east to the
  single waypoint (8, 0), a cooperative user at 1 m/s, past a person standing at
  (0, 0.15) (:data:`SHAPES_OBSTACLE`; off the line so that (9.19) decides the rotation).
  One run per shape (circle, ellipse, oval of
  :class:`~sharewalk.group.params.LimitCycleParams`), and one without limit cycles for
  reference. "The avoidance starts" where the footprint centre's lateral deviation
  first exceeds :data:`DEVIATION_M`; "the last part of the manoeuvre" is after the
  footprint centre has passed the person's x.
* **§9.8.3's scripted humans** (``pedestrian-crossing``): two cooperative walkers side by
  side 1.2 m apart at x = 0 heading east to the waypoint (20, 0) (:data:`PAIR_START`).
  Each person is timed from a run without people (the time ``T(x)`` the walkers'
  footprint centres reach x) so that it reaches the walkers' path when they do
  (:func:`scenarios`): head-on single (1.2 m/s on the centre line), head-on pair (two
  people 0.8 m apart), crossing single (from the south at right angles, 1.2 m/s),
  crossing pair (one from the south at x = 9, one from the north at x = 11: offset in
  time), overtaking (0.5 m/s the walkers' way, caught at x = 10), a still person at
  (10, 0) and a person going back and forth across the path (1 m/s, 6 m, x = 10,
  crossing the centre line when the walkers reach it). Every scenario with the limit
  cycles on and off; the scenarios are stacked groups of one batch (a crowd giving each
  group its own people, :class:`GroupScriptedPeople`). "Which side": at the closest
  approach of a walker and a person (within ``ENCOUNTER_M`` = 3 m), the walker passes on
  the *left* of the person when the person is on its right (``h x (p_person -
  p_walker) < 0``, ``h`` the walker's heading); "behind": ``(p_walker - p_person) .
  v_person < 0`` then (as ``passed_behind_fraction`` of :mod:`sharewalk.group.sim`).
  Braking episodes: the times the brake is engaged (the log's ``brake`` rising above 0.5).
* **Real recordings** (``pedestrian-replay``): per recording, the walkers' route crosses
  the people's main flow at right angles through the centre of the area they occupy:
  the principal direction ``u`` of the annotated velocities (faster than 0.3 m/s) and
  the median of the positions ``c``; the route goes from ``c - L/2 r`` to ``c + L/2 r``
  (``r`` perpendicular to ``u``, ``L`` = 14 m), the walkers start side by side 1.2 m
  apart. Windows start evenly between the recording's start and its end minus the
  run's duration (30 s). The people ignore the walkers (the thesis's cautious
  default); the reactive variant (:class:`~sharewalk.group.people.ReactivePeople`) is
  not run (too slow today). Per window, a contact is a footprint centre within the
  footprint radius plus the person radius (0.4 + 0.25 m) of a person at a logged row
  (``log_every`` = 4 steps, 28 ms), the minimum distance is the logged
  ``ctrl.nearest_person``; the exact counts over every step are in the summary
  (``pedestrian_collisions`` pairs, ``min_pedestrian_distance_m``).

The runs are deterministic (``seed`` is not used; ``runs`` is the replay's windows per
recording).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
import warnings
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from .._params import param, validate
from ..errors import InputError
from ..group.controller import SocialForceController
from ..group.params import CohesionParams, ForceParams, GroupOptions, GroupUserParams, LimitCycleParams, SocialForceParams
from ..group.sim import ENCOUNTER_M, GroupSimSettings, simulate_group
from ..group.users import GroupUsers
from ..people import ReplayedPeople, ScriptedPeople, ScriptedPerson, TimeState, load_recording
from ..sim.result import Result
from .base import NO_PROGRESS, ExperimentResult, Progress, register

USER_SPEED = 1.0
SHAPES = ("circle", "ellipse", "oval")
SHAPES_START = (-8.0, 0.0, 0.0)
SHAPES_GOAL = (8.0, 0.0)
SHAPES_OBSTACLE = (0.0, 0.15)
SHAPES_DURATION = 30.0
#: "The avoidance starts": the lateral deviation of the footprint centre first exceeds this [m].
DEVIATION_M = 0.05

PAIR_SPACING = 1.2
PAIR_START = ((0.0, -0.6, 0.0), (0.0, 0.6, 0.0))
PAIR_GOAL = (20.0, 0.0)
CROSSING_DURATION = 40.0
PERSON_SPEED = 1.2
#: Scenario name -> (kind, thesis figure).
SCENARIOS = {
    "head-on single": ("head-on", "Fig 9.25 (2nd), Fig 9.27 left"),
    "head-on pair": ("head-on", "Fig 9.27 right"),
    "crossing single": ("crossing", "Fig 9.28"),
    "crossing pair": ("crossing", "Figs 9.29-9.30"),
    "overtaking": ("overtaking", "Fig 9.25 (1st)"),
    "still person": ("still", "Fig 9.25 (3rd)"),
    "back and forth": ("back-and-forth", "Fig 9.25 (4th)"),
}

RECORDINGS = {"eth": "eth/obsmat.txt", "zara01": "ucy/zara01/obsmat.txt", "univ": "ucy/univ/students003.txt"}
DEFAULT_PEDESTRIANS = "/work/shared/data/pedestrians"
PEDESTRIANS_ENV = "SHAREWALK_PEDESTRIANS"
DEFAULT_WINDOWS = 50

THESIS_SHAPES = ("Figure 9.11 shows the trajectory of the vehicle to avoid a point-shaped obstacle with a limit cycle "
                 "of three shapes (circle, ellipse, and oval). Notice that using the ellipse or the oval, the avoidance "
                 "maneuver starts at larger distance from the obstacle. Moreover the oval limit cycle maintains the "
                 "robot further from the obstacle with respect to the ellipse in the last part of the maneuver "
                 "(§9.7.2).")
THESIS_CROSSING = {
    "overtaking": "the robots execute an overtaking maneuver. Notice that vehicle 1 passes on the right of the "
                  "obstacle, while vehicle 2 passes on its left",
    "head-on single": "the obstacle is moving towards the vehicles, that again split to pass one on the left and one "
                      "on the right (Fig 9.25); they perform a split maneuver by passing the obstacle on different "
                      "sides (Fig 9.27 left)",
    "head-on pair": "the two users avoid a collision with two approaching humans by passing both on the same side "
                    "(Fig 9.27 right)",
    "still person": "the obstacle is still. Both vehicle turn right since a smaller modification of their headings "
                    "is required",
    "back and forth": "When vehicle 1 is approaching, the obstacle is moving up, then the term f3 commands to deviate "
                      "on the right to precautionary pass behind the obstacle. Afterwards, vehicle 2 approaches the "
                      "same obstacle which has inverted its velocity, then the term f3 commands to deviate on the left",
    "crossing single": "the robots precautionary pass behind the human (dominant effect of the term f3) (Fig 9.28)",
    "crossing pair": "the vehicles are going to pass behind the first human ... the braking maneuver is enabled ... "
                     "the vehicles deviate their trajectories to pass behind the second human (Figs 9.29-9.30)",
}
THESIS_REPLAY = ("The dynamic collision avoidance strategy based on oval limit cycles has been tested also by "
                 "simulating the interaction with humans moving in a real scenario recorded at ETH. The simulations "
                 "are precautionary still based on uncooperative obstacles since the obstacles neglect the presence "
                 "of the walkers ... The overall strategy is successfully tested by simulations ... in the presence "
                 "of moving uncooperative obstacle following real human trajectories (§9.8.3, §9.9).")


@dataclass(frozen=True, kw_only=True)
class ReplayOptions:
    """``replay``: where the recordings are and how the walkers cross them."""

    data_dir: str = param("", unit="", source="chosen",
                          doc=f"folder of the pedestrian recordings (eth/, ucy/); empty: ${PEDESTRIANS_ENV} or "
                              f"{DEFAULT_PEDESTRIANS}")
    duration: float = param(30.0, unit="s", source="chosen (a 14 m crossing at 1 m/s with slack)",
                            doc="simulated time of a window", gt=1.0, le=600.0)
    route_length: float = param(14.0, unit="m", source="chosen (12-16 m across the occupied area)",
                                doc="length of the walkers' route", gt=1.0, le=100.0)
    log_every: int = param(4, unit="", source="chosen (28 ms; the people's log is (T, G, P))",
                           doc="log one step in this many", ge=1, le=100)

    def __post_init__(self) -> None:
        validate(self)


OPTIONS = {"controller": SocialForceParams, "forces": ForceParams, "cohesion": CohesionParams,
           "users": GroupUserParams, "group": GroupOptions, "limit_cycle": LimitCycleParams}


# ------------------------------------------------------------------ people per group
class GroupScriptedPeople:
    """Scripted people, a different set for each group (``people_by_group[g]``): the
    scenarios of one batch side by side. Columns beyond a group's people are NaN."""

    def __init__(self, people_by_group: list[list[ScriptedPerson]]) -> None:
        self.sources = [ScriptedPeople(p) for p in people_by_group]
        self.size = max((s.size for s in self.sources), default=0)

    def init(self, groups: int) -> TimeState:
        if groups != len(self.sources):
            raise ValueError(f"groups: {groups} groups but {len(self.sources)} people sets")
        return TimeState(0.0, int(groups))

    def step(self, state: TimeState, t: float, dt: float, walkers_xy: Any, group_size: int) -> TimeState:
        return TimeState(float(t) + float(dt), state.groups)

    def observe(self, state: TimeState) -> np.ndarray:
        out = np.full((len(self.sources), self.size, 4), np.nan)
        for g, s in enumerate(self.sources):
            if s.size:
                out[g, : s.size] = s.at(state.t)
        return out


# ------------------------------------------------------------------ helpers
def _controller(waypoints: Any, n: int, limit_cycle: LimitCycleParams, controller: SocialForceParams | None,
                forces: ForceParams | None, cohesion: CohesionParams | None, group: GroupOptions | None
                ) -> SocialForceController:
    return SocialForceController(waypoints, n, params=controller, forces=forces, cohesion=cohesion, options=group,
                                 limit_cycle=limit_cycle)


def _lc_info(lc: LimitCycleParams) -> dict[str, Any]:
    from ..viz.group import limit_cycle_info

    return limit_cycle_info(lc)


def _t(r: Result) -> np.ndarray:
    return np.asarray(r.log["t"][:, 0], dtype=float)


def _arrivals(r: Result, cols: range) -> list[float | None]:
    arrived = np.nan_to_num(r.log["ctrl.arrived"]) > 0.5
    t = _t(r)
    out: list[float | None] = []
    for i in cols:
        k = np.flatnonzero(arrived[:, i])
        out.append(float(t[k[0]]) if len(k) else None)
    return out


def _rising(flag: np.ndarray) -> int:
    f = np.asarray(flag, dtype=bool)
    return int(np.count_nonzero(f[1:] & ~f[:-1]) + (1 if len(f) and f[0] else 0))


def encounters(r: Result, g: int) -> list[dict[str, Any]]:
    """Per walker of group ``g`` and person met (closest approach within ``ENCOUNTER_M``):
    the distance, the time, the side (the walker passes on the "left"/"right" of the
    person) and whether it was behind the person (module docstring)."""
    n = int(r.info["group_size"])
    people = r.info["people"]
    px, py = np.asarray(people["x"])[:, g], np.asarray(people["y"])[:, g]
    pvx, pvy = np.asarray(people["vx"])[:, g], np.asarray(people["vy"])[:, g]
    rows = min(len(px), len(_t(r)))
    t = _t(r)[:rows]
    act = (r.log["active"] > 0.5)[:rows]
    out = []
    for i in range(g * n, (g + 1) * n):
        fx, fy, th = r.log["ctrl.force_x"][:rows, i], r.log["ctrl.force_y"][:rows, i], r.log["theta"][:rows, i]
        for j in range(px.shape[1]):
            dx, dy = px[:, j] - fx, py[:, j] - fy
            d = np.where(act[:, i] & np.isfinite(dx) & np.isfinite(dy), np.hypot(dx, dy), np.inf)
            k = int(np.argmin(d))
            if not d[k] < ENCOUNTER_M:
                continue
            cross = math.cos(th[k]) * dy[k] - math.sin(th[k]) * dx[k]
            behind = (-dx[k]) * pvx[k, j] + (-dy[k]) * pvy[k, j] < 0.0
            moving = math.hypot(pvx[k, j], pvy[k, j]) > 1e-6
            out.append({"walker": i - g * n + 1, "person": j + 1, "distance_m": float(d[k]), "t_s": float(t[k]),
                        "side": "left" if cross < 0.0 else "right", "behind": bool(behind) if moving else None})
    return out


# ------------------------------------------------------------------ limit-cycle-shapes
SHAPES_COLUMNS = ["shape", "avoidance_start_x_m", "distance_to_obstacle_then_m",
                  "min_distance_after_x0_m", "min_distance_m", "max_lateral_deviation_m", "side",
                  "time_to_goal_s", "robot_percent"]


def _shape_run(lc: LimitCycleParams, controller: SocialForceParams | None, forces: ForceParams | None,
               cohesion: CohesionParams | None, users: GroupUserParams | None, group: GroupOptions | None,
               duration: float, progress: Progress = NO_PROGRESS) -> Result:
    ctrl = _controller([SHAPES_GOAL], 1, lc, controller, forces, cohesion, group)
    crowd = ScriptedPeople([ScriptedPerson.constant(SHAPES_OBSTACLE, (0.0, 0.0))])
    return simulate_group(ctrl, GroupUsers(["cooperative"], USER_SPEED, users), [SHAPES_START],
                          GroupSimSettings(duration=duration), crowd=crowd,
                          info={"limit_cycle": _lc_info(lc), "footprint_radius": ctrl.geometry.footprint_radius},
                          progress=progress.simulation(1))


def shape_row(name: str, r: Result) -> dict[str, Any]:
    act = r.log["active"][:, 0] > 0.5
    fx, fy = r.log["ctrl.force_x"][act, 0], r.log["ctrl.force_y"][act, 0]
    ox, oy = SHAPES_OBSTACLE
    d = np.hypot(fx - ox, fy - oy)
    dev = np.abs(fy - fy[0])
    k = np.flatnonzero(dev > DEVIATION_M)
    after = fx > ox
    arrival = _arrivals(r, range(1))[0]
    side = None
    if len(d):
        m = int(np.argmin(d))
        side = "above (left)" if fy[m] > oy else "below (right)"
    return {"shape": name, "avoidance_start_x_m": float(fx[k[0]]) if len(k) else None,
            "distance_to_obstacle_then_m": float(d[k[0]]) if len(k) else None,
            "min_distance_after_x0_m": float(d[after].min()) if after.any() else None,
            "min_distance_m": float(d.min()) if len(d) else None, "max_lateral_deviation_m": float(dev.max()),
            "side": side, "time_to_goal_s": arrival, "robot_percent": 100.0 * r.metrics["mode_fractions"]["robot"]}


@register("limit-cycle-shapes", "One walker past a point obstacle with circular, elliptic and oval limit cycles "
          "(§9.7.2, Fig 9.11)", "§9.7.2, Fig 9.11", default_runs=1, options=dict(OPTIONS), columns=SHAPES_COLUMNS)
def limit_cycle_shapes(runs: int, seed: int, controller: SocialForceParams | None = None,
                       forces: ForceParams | None = None, cohesion: CohesionParams | None = None,
                       users: GroupUserParams | None = None, group: GroupOptions | None = None,
                       limit_cycle: LimitCycleParams | None = None, duration: float = SHAPES_DURATION,
                       progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """Fig 9.11: one walker from (-8, 0) to (8, 0) past a person standing at (0, 0.15),
    once per shape of the limit cycle (the other constants from ``limit_cycle``) and once
    without (reference). Per run: where the avoidance starts (lateral deviation above 5
    cm) and the distance to the obstacle then, the smallest distance after passing it and
    overall, the time to the goal."""
    base = limit_cycle or LimitCycleParams()
    fields = dataclasses.asdict(base)
    results: dict[str, Result] = {}
    progress.expect(len(SHAPES) + 1)  # one walker per shape, and one without limit cycles
    for shape in SHAPES:
        lc = LimitCycleParams(**{**fields, "shape": shape, "enabled": True})
        results[shape] = _shape_run(lc, controller, forces, cohesion, users, group, duration, progress)
    results["none (social force only)"] = _shape_run(LimitCycleParams(**{**fields, "enabled": False}), controller,
                                                     forces, cohesion, users, group, duration, progress)
    rows = [shape_row(name, r) for name, r in results.items()]
    by = {row["shape"]: row for row in rows}
    c, e, o = by["circle"], by["ellipse"], by["oval"]

    def earlier(a: dict[str, Any], b: dict[str, Any]) -> bool:
        xa, xb = a["avoidance_start_x_m"], b["avoidance_start_x_m"]
        return xa is not None and (xb is None or xa < xb)

    starts = (f"avoidance starts at x = {e['avoidance_start_x_m']} m (ellipse), "
              f"{o['avoidance_start_x_m']} m (oval), {c['avoidance_start_x_m']} m (circle); distance to "
              f"the obstacle then {e['distance_to_obstacle_then_m']}, {o['distance_to_obstacle_then_m']}, "
              f"{c['distance_to_obstacle_then_m']} m")
    claims = {
        "ellipse_and_oval_start_earlier": {
            "thesis": "using the ellipse or the oval, the avoidance maneuver starts at larger distance from the "
                      "obstacle",
            "measured": starts,
            "criterion": f"the lateral deviation exceeds {DEVIATION_M * 100:g} cm at a smaller x (farther before the "
                         "obstacle) with the ellipse and with the oval than with the circle",
            "reproduced": bool(earlier(e, c) and earlier(o, c))},
        "oval_farther_in_last_part": {
            "thesis": "the oval limit cycle maintains the robot further from the obstacle with respect to the ellipse "
                      "in the last part of the maneuver",
            "measured": f"smallest distance to the obstacle after passing x = 0: oval "
                        f"{o['min_distance_after_x0_m']} m, ellipse {e['min_distance_after_x0_m']} m",
            "criterion": "oval's smallest distance after x = 0 larger than the ellipse's",
            "reproduced": bool(o["min_distance_after_x0_m"] is not None
                               and e["min_distance_after_x0_m"] is not None
                               and o["min_distance_after_x0_m"] > e["min_distance_after_x0_m"])},
    }
    reproduced = {k: v["reproduced"] for k, v in claims.items()}
    summary = {"thesis": THESIS_SHAPES, "start": list(SHAPES_START), "goal_m": list(SHAPES_GOAL),
               "obstacle_m": list(SHAPES_OBSTACLE), "deviation_threshold_m": DEVIATION_M,
               "curves": {name: r.info["limit_cycle"] for name, r in results.items()},
               "claims": claims, "claims_reproduced": reproduced, "reproduced": all(reproduced.values()),
               "reason": "; ".join(f"{k}: {'yes' if v else 'NO'}" for k, v in reproduced.items()),
               "pedestrian_collisions": {name: r.metrics["pedestrian_collisions"] for name, r in results.items()},
               "deterministic": "one run per shape; runs and seed are not used"}

    def shapes_fig():
        from ..viz.group import plot_limit_cycle_shapes
        return plot_limit_cycle_shapes({k: results[k] for k in SHAPES}, obstacle_xy=SHAPES_OBSTACLE)

    def group_fig(name: str):
        def build():
            from ..viz.group import plot_group
            return plot_group(results[name], title=f"{name} limit cycle", instants=[0.0, 7.0, 10.0])
        return build

    def animation(path: FsPath) -> FsPath:
        from ..viz.group import animate_group
        return animate_group(results["oval"], path, title="oval limit cycle past a still person (Fig 9.11)")

    figures = {"shapes": shapes_fig, **{f"group_{k}": group_fig(k) for k in SHAPES}}
    return ExperimentResult("limit-cycle-shapes", "Circle, ellipse and oval limit cycles (Fig 9.11)", rows,
                            SHAPES_COLUMNS, summary, figures, {"animation_oval": animation}, runs=results)


# ------------------------------------------------------------------ pedestrian-crossing
def _calibration(controller: SocialForceParams | None, forces: ForceParams | None, cohesion: CohesionParams | None,
                 users: GroupUserParams | None, group: GroupOptions | None, duration: float,
                 progress: Progress = NO_PROGRESS) -> Result:
    """The pair's run without people: ``T(x)``."""
    ctrl = _controller([PAIR_GOAL], 2, LimitCycleParams(), controller, forces, cohesion, group)
    return simulate_group(ctrl, GroupUsers(["cooperative"] * 2, USER_SPEED, users), PAIR_START,
                          GroupSimSettings(duration=duration), progress=progress.simulation(len(PAIR_START)))


def reach_time(r: Result, x: float) -> float:
    """When the mean footprint centre of the pair first reaches ``x``."""
    t = _t(r)
    act = r.log["active"] > 0.5
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        mx = np.nanmean(np.where(act, r.log["ctrl.force_x"], np.nan), axis=1)
    k = np.flatnonzero(mx >= x)
    if not len(k):
        raise ValueError(f"the walkers never reach x = {x:g} m")
    k = int(k[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (x - mx[k - 1]) / (mx[k] - mx[k - 1]) * (t[k] - t[k - 1]))


def scenarios(T: Any) -> dict[str, list[ScriptedPerson]]:
    """The scripted people of each scenario, timed by ``T(x)`` (module docstring)."""
    v = PERSON_SPEED
    t10 = T(10.0)
    r = t10 % 12.0  # back and forth: period 6 s at 1 m/s, on the centre line at t10
    if r < 6.0:
        bf = ScriptedPerson.back_and_forth((10.0, -r), (0.0, 1.0), 6.0)
    else:
        bf = ScriptedPerson.back_and_forth((10.0, -(12.0 - r)), (0.0, 1.0), 6.0)
    return {
        "head-on single": [ScriptedPerson.constant((10.0 + v * t10, 0.0), (-v, 0.0))],
        "head-on pair": [ScriptedPerson.constant((10.0 + v * t10, -0.4), (-v, 0.0)),
                         ScriptedPerson.constant((10.0 + v * t10, 0.4), (-v, 0.0))],
        "crossing single": [ScriptedPerson.constant((10.0, -v * t10), (0.0, v))],
        "crossing pair": [ScriptedPerson.constant((9.0, -v * T(9.0)), (0.0, v)),
                          ScriptedPerson.constant((11.0, v * T(11.0)), (0.0, -v))],
        "overtaking": [ScriptedPerson.constant((10.0 - 0.5 * t10, 0.0), (0.5, 0.0))],
        "still person": [ScriptedPerson.constant((10.0, 0.0), (0.0, 0.0))],
        "back and forth": [bf],
    }


CROSSING_COLUMNS = ["scenario", "limit_cycles", "walker_1_passes", "walker_2_passes", "behind_w1_w2",
                    "passed_behind_fraction", "braking_episodes", "mode_1_3_entries", "min_distance_to_people_m",
                    "pedestrian_collisions", "walker_collisions", "min_walker_distance_m", "time_to_goal_s",
                    "robot_percent"]


def _sides(enc: list[dict[str, Any]], w: int) -> str:
    mine = [e for e in enc if e["walker"] == w]
    return ", ".join(f"{e['side']} of P{e['person']}" for e in mine) or "-"


def crossing_row(name: str, on: bool, r: Result, g: int) -> dict[str, Any]:
    n = int(r.info["group_size"])
    cols = range(g * n, (g + 1) * n)
    radius = float(r.info["footprint_radius"])
    contact = radius + float(r.info["people"]["radius_m"])
    enc = encounters(r, g)
    act = r.log["active"] > 0.5
    near_all = []
    for i in cols:
        near_all.append(np.where(act[:, i], r.log["ctrl.nearest_person"][:, i], np.inf))
    dmin = float(np.min(near_all))
    contacts = sum(1 for e in enc if e["distance_m"] < contact)
    behind = [e["behind"] for e in enc if e["behind"] is not None]
    brakes = sum(_rising((r.log["brake"][:, i] > 0.5) & act[:, i]) for i in cols)
    modes = np.nan_to_num(r.log["mode"]).astype(int)
    entries = sum(_rising(np.isin(modes[:, i], (1, 2, 3)) & act[:, i]) for i in cols)
    nw = np.where(act[:, cols.start:cols.stop], r.log["ctrl.nearest_walker"][:, cols.start:cols.stop], np.inf)
    arrivals = _arrivals(r, cols)
    robot = np.isin(modes[:, cols.start:cols.stop], (1, 3)) & act[:, cols.start:cols.stop]
    return {"scenario": name, "limit_cycles": "on" if on else "off", "walker_1_passes": _sides(enc, 1),
            "walker_2_passes": _sides(enc, 2),
            "behind_w1_w2": ", ".join(
                f"w{e['walker']}P{e['person']}:{'behind' if e['behind'] else 'front'}" for e in enc
                if e["behind"] is not None) or "-",
            "passed_behind_fraction": float(np.mean(behind)) if behind else None,
            "braking_episodes": int(brakes), "mode_1_3_entries": int(entries),
            "min_distance_to_people_m": dmin if math.isfinite(dmin) else None, "pedestrian_collisions": contacts,
            "walker_collisions": int(np.any(nw < 2.0 * radius)), "min_walker_distance_m": float(nw.min()),
            "time_to_goal_s": max(arrivals) if all(a is not None for a in arrivals) else None,
            "robot_percent": 100.0 * float(robot.sum()) / max(float(act[:, cols.start:cols.stop].sum()), 1.0),
            "_encounters": enc}


@register("pedestrian-crossing", "Two walkers meeting scripted humans: head-on, crossing, overtaking, still, back "
          "and forth, limit cycles on and off (§9.8.3, Figs 9.25-9.30)", "§9.8.3, Figs 9.25-9.30", default_runs=1,
          options=dict(OPTIONS), columns=CROSSING_COLUMNS)
def pedestrian_crossing(runs: int, seed: int, controller: SocialForceParams | None = None,
                        forces: ForceParams | None = None, cohesion: CohesionParams | None = None,
                        users: GroupUserParams | None = None, group: GroupOptions | None = None,
                        limit_cycle: LimitCycleParams | None = None, duration: float = CROSSING_DURATION,
                        only: tuple[str, ...] | None = None, progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """§9.8.3 with scripted humans: the scenarios of :data:`SCENARIOS` (``only``: a subset),
    each a group of one batch, with the limit cycles on and off (module docstring)."""
    base = limit_cycle or LimitCycleParams()
    fields = dataclasses.asdict(base)
    names = [k for k in SCENARIOS if only is None or k in only]
    progress.expect(len(PAIR_START) * (1 + 2 * len(names)))  # the calibration, then every scenario on and off
    cal = _calibration(controller, forces, cohesion, users, group, duration, progress)
    people = scenarios(lambda x: reach_time(cal, x))
    results: dict[str, Result] = {}
    rows: list[dict[str, Any]] = []
    for on in (True, False):
        lc = LimitCycleParams(**{**fields, "enabled": on})
        ctrl = _controller([PAIR_GOAL], 2, lc, controller, forces, cohesion, group)
        crowd = GroupScriptedPeople([people[k] for k in names])
        pose = [p for _ in names for p in PAIR_START]
        r = simulate_group(ctrl, GroupUsers(["cooperative"] * len(pose), USER_SPEED, users), pose,
                           GroupSimSettings(duration=duration), crowd=crowd,
                           info={"limit_cycle": _lc_info(lc), "footprint_radius": ctrl.geometry.footprint_radius,
                                 "scenarios": names}, progress=progress.simulation(len(pose)))
        key = "on" if on else "off"
        results[key] = r
        for g, name in enumerate(names):
            rows.append(crossing_row(name, on, r, g))
    by = {(row["scenario"], row["limit_cycles"]): row for row in rows}
    claims: dict[str, Any] = {}
    # no collision with scripted people, limit cycles on
    on_rows = [row for row in rows if row["limit_cycles"] == "on"]
    claims["no_collision_with_scripted_people"] = {
        "thesis": "the collision does not occur only if the vehicles avoid the obstacles ... the strategy is "
                  "successfully tested (§9.8.3)",
        "measured": {row["scenario"]: row["pedestrian_collisions"] for row in on_rows},
        "criterion": "no walker-person contact (footprint centre within 0.65 m of a person) in any scenario, "
                     "limit cycles on",
        "reproduced": all(row["pedestrian_collisions"] == 0 for row in on_rows)}

    def sides(row: dict[str, Any], w: int, person: int = 1) -> str | None:
        for e in row["_encounters"]:
            if e["walker"] == w and e["person"] == person:
                return e["side"]
        return None

    if ("head-on single", "on") in by:
        row = by[("head-on single", "on")]
        s1, s2 = sides(row, 1), sides(row, 2)
        claims["head_on_single_split"] = {
            "thesis": THESIS_CROSSING["head-on single"], "measured": f"walker 1 passes {s1}, walker 2 {s2}",
            "criterion": "the two walkers pass the person on different sides",
            "reproduced": bool(s1 is not None and s2 is not None and s1 != s2)}
    if ("head-on pair", "on") in by:
        row = by[("head-on pair", "on")]
        s = {(w, p): sides(row, w, p) for w in (1, 2) for p in (1, 2)}
        # the side of the pair as a whole: a walker passing both people on the same side keeps that side
        keep = [s[(w, 1)] for w in (1, 2) if s[(w, 1)] is not None and s[(w, 1)] == s[(w, 2)]]
        same = len(keep) == 2 and keep[0] == keep[1]
        claims["head_on_pair_same_side"] = {
            "thesis": THESIS_CROSSING["head-on pair"],
            "measured": f"walker 1: {row['walker_1_passes']}; walker 2: {row['walker_2_passes']}",
            "criterion": "both walkers pass both people on one and the same side",
            "reproduced": bool(same)}
    for name in ("crossing single", "crossing pair"):
        if (name, "on") in by:
            row = by[(name, "on")]
            claims[f"{name.replace(' ', '_')}_behind"] = {
                "thesis": THESIS_CROSSING[name],
                "measured": f"passed behind fraction {row['passed_behind_fraction']} ({row['behind_w1_w2']}); "
                            f"braking episodes {row['braking_episodes']}",
                "criterion": "every walker passes behind every person it meets (passed behind fraction 1)",
                "reproduced": row["passed_behind_fraction"] == 1.0}
    if ("crossing pair", "on") in by:
        row = by[("crossing pair", "on")]
        claims["crossing_pair_braking"] = {
            "thesis": "the braking maneuver is enabled by the automaton ... the vehicles decelerate (Fig 9.29)",
            "measured": f"brake engaged {row['braking_episodes']} times, entries into modes 1-3 "
                        f"{row['mode_1_3_entries']}",
            "criterion": "at least one braking episode", "reproduced": row["braking_episodes"] > 0}
    if ("overtaking", "on") in by:
        row = by[("overtaking", "on")]
        s1, s2 = sides(row, 1), sides(row, 2)
        claims["overtaking_either_side"] = {
            "thesis": THESIS_CROSSING["overtaking"], "measured": f"walker 1 passes {s1}, walker 2 {s2}",
            "criterion": "walker 1 passes on the right of the person, walker 2 on its left",
            "reproduced": bool(s1 == "right" and s2 == "left")}
    if ("still person", "on") in by:
        row = by[("still person", "on")]
        s1, s2 = sides(row, 1), sides(row, 2)
        claims["still_both_right"] = {
            "thesis": THESIS_CROSSING["still person"], "measured": f"walker 1 passes {s1}, walker 2 {s2}",
            "criterion": "both walkers pass on the right of the person (the person at (10, 0), on the centre line "
                         "between them: the thesis's placement is not given)",
            "reproduced": bool(s1 == "right" and s2 == "right")}
    if ("back and forth", "on") in by:
        row = by[("back and forth", "on")]
        claims["back_and_forth_behind"] = {
            "thesis": THESIS_CROSSING["back and forth"],
            "measured": f"{row['behind_w1_w2']}; walker 1 passes {sides(row, 1)}, walker 2 {sides(row, 2)}",
            "criterion": "every walker passes behind the person as it meets it",
            "reproduced": row["passed_behind_fraction"] == 1.0}
    reproduced = {k: v["reproduced"] for k, v in claims.items()}
    comparison = {name: {"min distance on/off [m]": [by[(name, "on")]["min_distance_to_people_m"],
                                                       by[(name, "off")]["min_distance_to_people_m"]],
                         "collisions on/off": [by[(name, "on")]["pedestrian_collisions"],
                                               by[(name, "off")]["pedestrian_collisions"]],
                         "time to goal on/off [s]": [by[(name, "on")]["time_to_goal_s"],
                                                     by[(name, "off")]["time_to_goal_s"]]}
                  for name in names}
    summary = {"thesis": THESIS_CROSSING, "start": [list(p) for p in PAIR_START], "goal_m": list(PAIR_GOAL),
               "duration_s": duration, "person_speed_mps": PERSON_SPEED,
               "reach_times_s": {f"x={x:g}": reach_time(cal, x) for x in (9.0, 10.0, 11.0)},
               "people": {k: [{"kind": p.kind, "start": list(p.start), "velocity": list(p.velocity),
                               "period_s": p.period_s} for p in people[k]] for k in names},
               "encounters": {f"{row['scenario']} / {row['limit_cycles']}": row["_encounters"] for row in rows},
               "on_vs_off": comparison, "claims": claims, "claims_reproduced": reproduced,
               "reproduced": all(reproduced.values()),
               "reason": "; ".join(f"{k}: {'yes' if v else 'NO'}" for k, v in reproduced.items()),
               "deterministic": "one run per scenario and setting; runs and seed are not used"}
    table = [{k: v for k, v in row.items() if not k.startswith("_")} for row in rows]

    def group_fig(key: str, g: int, name: str):
        def build():
            from ..viz.group import plot_group, select_group
            sub = select_group(results[key], g)
            enc = [e["t_s"] for e in by[(name, key)]["_encounters"]]
            instants = sorted({0.0, *(round(x, 1) for x in enc[:2])}) if enc else None
            return plot_group(sub, instants=instants, title=f"{name}, limit cycles {key} ({SCENARIOS[name][1]})")
        return build

    def modes_fig(g: int, name: str):
        def build():
            from ..viz.group import plot_group_modes, select_group
            return plot_group_modes(select_group(results["on"], g), title=f"{name}, limit cycles on: modes")
        return build

    figures: dict[str, Any] = {}
    for g, name in enumerate(names):
        slug = name.replace(" ", "_")
        for key in ("on", "off"):
            figures[f"group_{slug}_{key}"] = group_fig(key, g, name)
        figures[f"modes_{slug}_on"] = modes_fig(g, name)
    pick = names.index("crossing pair") if "crossing pair" in names else 0

    def animation(path: FsPath) -> FsPath:
        from ..viz.group import animate_group, select_group
        return animate_group(select_group(results["on"], pick), path,
                             title=f"{names[pick]}, limit cycles on (§9.8.3)")

    return ExperimentResult("pedestrian-crossing", "Two walkers and scripted humans (Figs 9.25-9.30)", table,
                            CROSSING_COLUMNS, summary, figures, {f"animation_{names[pick].replace(' ', '_')}": animation},
                            runs=results)


# ------------------------------------------------------------------ pedestrian-replay
def pedestrians_dir(options: ReplayOptions | None = None) -> FsPath:
    """The recordings' folder: ``replay.data_dir``, else ``$SHAREWALK_PEDESTRIANS``, else
    :data:`DEFAULT_PEDESTRIANS`; an :class:`~sharewalk.errors.InputError` naming it when
    it or a recording is missing."""
    given = (options.data_dir if options is not None else "") or os.environ.get(PEDESTRIANS_ENV, "") \
        or DEFAULT_PEDESTRIANS
    path = FsPath(given)
    if not path.is_dir():
        raise InputError([("replay.data_dir", f"the pedestrian recordings' folder {str(path)!r} does not exist "
                                              f"(set --set replay.data_dir=... or ${PEDESTRIANS_ENV})")], str(path))
    missing = [str(path / rel) for rel in RECORDINGS.values() if not (path / rel).is_file()]
    if missing:
        raise InputError([("replay.data_dir", f"missing recording {m!r}") for m in missing], str(path))
    return path


def crossing_route(recording: Any, length: float) -> dict[str, Any]:
    """The walkers' route across the people's main flow (module docstring)."""
    vel, pos = [], []
    for i in range(recording.pedestrians):
        t, xy = recording.track(i)
        pos.append(xy)
        if len(t) > 1:
            vel.append(np.diff(xy, axis=0) / np.diff(t)[:, None])
    v = np.vstack(vel)
    p = np.vstack(pos)
    v = v[np.hypot(v[:, 0], v[:, 1]) > 0.3]
    w, u = np.linalg.eigh(v.T @ v / max(len(v), 1))
    flow = u[:, -1]
    r = np.array([-flow[1], flow[0]])
    c = np.median(p, axis=0)
    start, goal = c - 0.5 * length * r, c + 0.5 * length * r
    heading = math.atan2(r[1], r[0])
    side = np.array([-r[1], r[0]]) * PAIR_SPACING / 2.0
    poses = [[*(start - side), heading], [*(start + side), heading]]
    return {"flow_direction": flow.tolist(), "flow_share": float(w[-1] / max(w.sum(), 1e-12)),
            "centre_m": c.tolist(), "start_m": start.tolist(), "goal_m": goal.tolist(), "heading_deg":
            math.degrees(heading), "poses": poses}


REPLAY_COLUMNS = ["recording", "limit_cycles", "windows", "collision_rate", "contact_pairs_every_step",
                  "min_distance_median_m", "min_distance_p10_m", "min_distance_min_m", "time_to_goal_median_s",
                  "time_to_goal_p90_s", "goal_reached", "passed_behind_fraction", "robot_percent", "braking_percent",
                  "contacts_walker_stopped_percent", "contacts_person_behind_percent"]


def _pct(values: list[float], q: float) -> float | None:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.percentile(v, q)) if v else None


def replay_windows(r: Result, windows: int, contact: float) -> list[dict[str, Any]]:
    act = r.log["active"] > 0.5
    near = np.where(act, r.log["ctrl.nearest_person"], np.inf)
    arrivals = _arrivals(r, range(r.batch))
    out = []
    for g in range(windows):
        d = float(near[:, 2 * g:2 * g + 2].min())
        out.append({"window": g, "min_distance_m": d if math.isfinite(d) else None, "contact": bool(d < contact),
                    "arrivals_s": arrivals[2 * g:2 * g + 2]})
    return out


#: A walker slower than this at a contact was (nearly) standing: the person walked into it [m/s].
STOPPED_MPS = 0.2


def contact_kinds(r: Result, contact: float) -> dict[str, Any]:
    """Per walker with a contact (at a logged row), its first one: was the walker
    (nearly) stopped (``v < STOPPED_MPS``), was the person behind it (bearing from its
    heading beyond 90 deg)? The people ignore the walkers and a walker cannot speed up
    (``a_robot <= 0``): a person walking into a stopped walker is the limit §9.8.3 names."""
    people = r.info["people"]
    px, py = np.asarray(people["x"]), np.asarray(people["y"])
    rows = min(len(px), len(_t(r)))
    act = (r.log["active"] > 0.5)[:rows]
    n = int(r.info["group_size"])
    hits = stopped = behind = 0
    for i in range(r.batch):
        g = i // n
        dx = px[:rows, g] - r.log["ctrl.force_x"][:rows, i, None]
        dy = py[:rows, g] - r.log["ctrl.force_y"][:rows, i, None]
        with np.errstate(invalid="ignore"):
            d = np.where(act[:, i, None] & np.isfinite(dx), np.hypot(dx, dy), np.inf)
        hit = np.argwhere(d < contact)
        if not len(hit):
            continue
        k, j = hit[0]
        hits += 1
        stopped += int(r.log["v"][k, i] < STOPPED_MPS)
        bearing = math.atan2(dy[k, j], dx[k, j]) - r.log["theta"][k, i]
        behind += int(math.cos(bearing) < 0.0)
    return {"walkers_with_contact": hits, "walker_stopped": stopped, "person_behind": behind}


@register("pedestrian-replay", "Two walkers crossing real pedestrians (ETH, UCY zara01 and univ) over many time "
          "windows, limit cycles on and off (§9.8.3)", "§9.8.3 (ETH scenario)", default_runs=DEFAULT_WINDOWS,
          options={**OPTIONS, "replay": ReplayOptions}, columns=REPLAY_COLUMNS)
def pedestrian_replay(runs: int, seed: int, controller: SocialForceParams | None = None,
                      forces: ForceParams | None = None, cohesion: CohesionParams | None = None,
                      users: GroupUserParams | None = None, group: GroupOptions | None = None,
                      limit_cycle: LimitCycleParams | None = None, replay: ReplayOptions | None = None,
                      recordings: tuple[str, ...] = tuple(RECORDINGS),
                      progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """Two cooperative walkers crossing each recording of :data:`RECORDINGS` over ``runs``
    time windows (stacked groups: one simulation per recording and limit-cycle setting);
    per recording and setting: the share of windows with a contact, the distribution of
    the smallest distance to people and of the time to the goal, the passed-behind
    fraction, the robot's share (module docstring)."""
    opts = replay or ReplayOptions()
    base = pedestrians_dir(opts)
    windows = max(int(runs), 1)
    progress.expect(len(recordings) * 2 * len(PAIR_START) * windows)  # limit cycles on and off, two walkers a window
    lc_base = limit_cycle or LimitCycleParams()
    fields = dataclasses.asdict(lc_base)
    rows: list[dict[str, Any]] = []
    results: dict[str, Result] = {}
    per_window: dict[str, list[dict[str, Any]]] = {}
    routes: dict[str, Any] = {}
    timing: dict[str, float] = {}
    kinds: dict[str, dict[str, Any]] = {}

    for name in recordings:
        rec = load_recording(base / RECORDINGS[name])
        route = crossing_route(rec, opts.route_length)
        last = rec.t_end - opts.duration
        starts = np.linspace(rec.t_start, max(last, rec.t_start), windows)
        routes[name] = {**route, "recording": str(base / RECORDINGS[name]), "span_s": [rec.t_start, rec.t_end],
                        "window_starts_s": starts.tolist()}
        for on in (True, False):
            lc = LimitCycleParams(**{**fields, "enabled": on})
            ctrl = _controller([route["goal_m"]], 2, lc, controller, forces, cohesion, group)
            crowd = ReplayedPeople(rec, starts)
            pose = route["poses"] * windows
            t0 = time.perf_counter()
            r = simulate_group(ctrl, GroupUsers(["cooperative"] * len(pose), USER_SPEED, users), pose,
                               GroupSimSettings(duration=opts.duration, log_every=opts.log_every), crowd=crowd,
                               info={"limit_cycle": _lc_info(lc), "footprint_radius": ctrl.geometry.footprint_radius,
                                     "recording": name, "window_starts_s": starts.tolist()},
                               progress=progress.simulation(len(pose)))
            key = f"{name}_{'on' if on else 'off'}"
            timing[key] = time.perf_counter() - t0
            results[key] = r
            contact = ctrl.geometry.footprint_radius + float(r.info["people"]["radius_m"])
            wins = replay_windows(r, windows, contact)
            per_window[key] = wins
            kinds[key] = contact_kinds(r, contact)
            dists = [w["min_distance_m"] for w in wins]
            times = [a for w in wins for a in w["arrivals_s"] if a is not None]
            m = r.metrics
            rows.append({"recording": name, "limit_cycles": "on" if on else "off", "windows": windows,
                         "collision_rate": float(np.mean([w["contact"] for w in wins])),
                         "contact_pairs_every_step": int(m["pedestrian_collisions"]),
                         "min_distance_median_m": _pct(dists, 50), "min_distance_p10_m": _pct(dists, 10),
                         "min_distance_min_m": _pct(dists, 0), "time_to_goal_median_s": _pct(times, 50),
                         "time_to_goal_p90_s": _pct(times, 90), "goal_reached": m["goal_reached_fraction"],
                         "passed_behind_fraction": m["passed_behind_fraction"],
                         "robot_percent": 100.0 * m["mode_fractions"]["robot"],
                         "braking_percent": 100.0 * m["mode_fractions"]["braking"],
                         "contacts_walker_stopped_percent": 100.0 * kinds[key]["walker_stopped"]
                         / max(kinds[key]["walkers_with_contact"], 1),
                         "contacts_person_behind_percent": 100.0 * kinds[key]["person_behind"]
                         / max(kinds[key]["walkers_with_contact"], 1)})
    by = {(row["recording"], row["limit_cycles"]): row for row in rows}
    claims: dict[str, Any] = {}
    for name in recordings:
        on, off = by[(name, "on")], by[(name, "off")]
        claims[f"{name}_no_collision"] = {
            "thesis": "the strategy is successfully tested in the presence of moving uncooperative obstacles "
                      "following real human trajectories",
            "measured": f"collision rate {on['collision_rate']:.3f} with limit cycles ({off['collision_rate']:.3f} "
                        f"without) over {windows} windows; smallest distance {on['min_distance_min_m']} m",
            "criterion": "no window with a walker-person contact, limit cycles on",
            "reproduced": on["collision_rate"] == 0.0}
        claims[f"{name}_lc_not_worse"] = {
            "thesis": "(implicit) the limit cycles improve the avoidance over the social force alone",
            "measured": f"collision rate on {on['collision_rate']:.3f} vs off {off['collision_rate']:.3f}; median "
                        f"min distance on {on['min_distance_median_m']} vs off {off['min_distance_median_m']} m",
            "criterion": "collision rate with limit cycles not above the one without",
            "reproduced": on["collision_rate"] <= off["collision_rate"]}
    reproduced = {k: v["reproduced"] for k, v in claims.items()}
    summary = {"thesis": THESIS_REPLAY, "windows_per_recording": windows, "duration_s": opts.duration,
               "route_length_m": opts.route_length, "routes": routes, "per_window": per_window,
               "exact_metrics": {k: {m: r.metrics[m] for m in ("pedestrian_collisions", "pedestrian_encounters",
                                                              "min_pedestrian_distance_m", "passed_behind_fraction",
                                                              "collisions", "goal_reached_fraction")}
                                 for k, r in results.items()},
               "simulation_wall_time_s": timing, "contact_kinds": kinds,
               "contact_kinds_note": f"per walker with a contact, its first one: walker slower than {STOPPED_MPS:g} "
                                     "m/s (the person walked into a standing walker), person behind the walker",
               "reactive_variant": "not run: ReactivePeople is too slow today for these batches",
               "people_ignore_walkers": True, "claims": claims, "claims_reproduced": reproduced,
               "reproduced": all(reproduced.values()),
               "reason": "; ".join(f"{k}: {'yes' if v else 'NO'}" for k, v in reproduced.items()),
               "notes": ["static obstacles of the scenes (ETH's map.png) are not modelled",
                         "passed_behind_fraction counts standing people (no velocity) as 'in front'",
                         "a window's contact and minimum distance are read from the logged rows (every "
                         "replay.log_every steps); 'contact_pairs_every_step' counts over every step"]}

    def hist_fig(name: str):
        def build():
            from ..viz.group import plot_distance_histogram
            samples = {f"limit cycles {k}": [w["min_distance_m"] for w in per_window[f"{name}_{k}"]]
                       for k in ("on", "off")}
            return plot_distance_histogram(samples, contact_m=0.65,
                                           title=f"{name}: smallest distance to people per window")
        return build

    def worst(name: str) -> int:
        d = [w["min_distance_m"] if w["min_distance_m"] is not None else np.inf for w in per_window[f"{name}_on"]]
        return int(np.argmin(d))

    def group_fig(name: str, key: str):
        def build():
            from ..viz.group import plot_group, select_group
            g = worst(name)
            return plot_group(select_group(results[f"{name}_{key}"], g),
                              title=f"{name}, window {g} (closest call with limit cycles), limit cycles {key}")
        return build

    def modes_fig(name: str):
        def build():
            from ..viz.group import plot_group_modes, select_group
            g = worst(name)
            return plot_group_modes(select_group(results[f"{name}_on"], g), title=f"{name}, window {g}: modes")
        return build

    figures: dict[str, Any] = {}
    for name in recordings:
        figures[f"histogram_{name}"] = hist_fig(name)
        figures[f"group_{name}_on"] = group_fig(name, "on")
        figures[f"group_{name}_off"] = group_fig(name, "off")
        figures[f"modes_{name}_on"] = modes_fig(name)
    first = recordings[0]

    def animation(path: FsPath) -> FsPath:
        from ..viz.group import animate_group, select_group
        g = worst(first)
        return animate_group(select_group(results[f"{first}_on"], g), path,
                             title=f"{first}, window {g}, limit cycles on")

    return ExperimentResult("pedestrian-replay", "Two walkers crossing real pedestrians (ETH, UCY)", rows,
                            REPLAY_COLUMNS, summary, figures, {f"animation_{first}": animation}, runs=results)
