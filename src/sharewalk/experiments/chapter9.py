"""Experiments of thesis chapter 9: group guidance by social forces (§9.8.1 standard
navigation, Figs 9.22-9.23; §9.8.2 the cohesion force, Fig 9.24).

Choices the thesis leaves open, kept here:

* **The route of Figs 9.22-9.23** on the ``department`` map (:data:`CORRIDOR_WAYPOINTS`):
  from the east end of the corridor (y 6.1-8.5 m) west along it, south through room_b's
  door (x 9.0-10.6 m, the *first door*), west through the door in the divider (y
  2.0-3.6 m at x = 6.5 m, the *second door*) into room_a, north through room_a's door
  (x 3.0-4.6 m, the *third door*) back to the corridor, west to its end. The walkers
  start in a "V" at the east end, heading west (:data:`CORRIDOR_START`).
* **The users** are those of §9.8 (:class:`~sharewalk.group.users.GroupUsers`): all three
  cooperative, or all three uncooperative, at 1 m/s.
* **The cohesion run of Fig 9.24** (:data:`COHESION_START`): walkers 1 and 2 side by side
  at x = 22 m, vehicle 3 8 m ahead at x = 14 m (in the crossing with the north-south
  corridor: 5.3 m from the centroid, beyond ``d2`` = 4 m, "much further" as the thesis
  says), all heading west; the only waypoint is the west end of the corridor.
* **What the thesis's words are measured by** (the summaries' ``claims``): "parallel in
  the corridor" by the lateral spread (largest minus smallest y of the walkers) along the
  corridor before the first door; "single line through the doors" by the times the
  walkers cross each door (one at a time: never two in the doorway together); "waiting
  at the first door because h_per . h_tot < 0" by the time each walker spends within
  :data:`DOOR_NEAR` of the first door with ``F_per . F_tot < 0`` and the time it stands
  still there (v < :data:`STILL_SPEED`); "close to the walls" by the mean clearance of
  the footprint to the walls along the first corridor stretch; "the robot takes the
  steering" by the share of time in modes I and III and the interventions.

The runs are deterministic (``runs`` and ``seed`` are not used: one run per condition).
"""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ..group.controller import SocialForceController
from ..group.field import ObstacleField
from ..group.params import CohesionParams, ForceParams, GroupOptions, GroupUserParams, SocialForceParams
from ..group.sim import GroupSimSettings, simulate_group
from ..group.users import GroupUsers
from ..sim.result import Result
from .base import NO_PROGRESS, ExperimentResult, Progress, register

CORRIDOR_MAP = "department"
#: Corridor -> room_b's door -> room_a through the divider's door -> room_a's door -> corridor west [m].
CORRIDOR_WAYPOINTS = ((9.8, 7.3), (9.8, 6.0), (9.8, 4.2), (6.5, 2.8), (3.8, 4.2), (3.8, 6.0), (3.8, 7.3), (1.2, 7.3))
#: The start: a "V" at the east end of the corridor, heading west [m, m, rad].
CORRIDOR_START = ((27.5, 7.3, math.pi), (28.5, 6.7, math.pi), (28.5, 7.9, math.pi))
CORRIDOR_DURATION = 90.0
#: The corridor's walls (y of its south and north faces) [m].
CORRIDOR_Y = (6.1, 8.5)
#: The doors: (label, centre, axis the walkers cross: "y" a door in an east-west wall).
DOORS = (("first door (room_b)", (9.8, 6.0), "y"), ("second door (divider)", (6.5, 2.8), "x"),
         ("third door (room_a)", (3.8, 6.0), "y"))
#: Half width of a doorway along its crossing axis (the wall is 0.2 m thick; a footprint 0.8 m) [m].
DOORWAY_HALF = 0.5
#: "Near the first door": the footprint centre within this of the door's centre, before it has crossed [m].
DOOR_NEAR = 3.0
#: A walker slower than this stands still (waits) [m/s].
STILL_SPEED = 0.1
#: The first corridor stretch (before turning to the first door): the footprint centre east of this [m].
CORRIDOR_EAST_X = 12.0
USER_SPEED = 1.0
CONDITIONS = ("cooperative", "uncooperative")

#: Fig 9.24: walkers 1 and 2 behind, vehicle 3 far ahead, all heading west [m, m, rad].
COHESION_START = ((22.0, 6.8, math.pi), (22.0, 7.8, math.pi), (14.0, 7.3, math.pi))
COHESION_WAYPOINTS = ((1.0, 7.3),)
COHESION_DURATION = 60.0
#: "Starts moving": the first speed above this [m/s].
MOVING_SPEED = 0.2
#: "Stays near zero" while far (the test of §9.8.2) [m/s].
WAIT_SPEED = 0.05

THESIS_CORRIDOR = {
    "cooperative": "They travel along the corridor in parallel trajectories up to the first door ... vehicle 2 "
                   "(which is closer to the door) enters first, while vehicles 1 and 3 wait since the condition "
                   "h_per . h_tot < 0 ... is triggered ... they cross the two rooms and the second and third doors "
                   "in approximately single line. Once in the corridor, the motion continues in single line "
                   "(§9.8.1, Fig 9.22).",
    "uncooperative": "the users move very close to the walls in the corridors since they push the vehicles towards "
                     "the wall up to a point where the control authority is taken from the robot to steer the "
                     "trajectories away ... the control strategy finally manages to steer the vehicles at the end "
                     "of the corridor (§9.8.1, Fig 9.23).",
}
THESIS_COHESION = ("vehicle 3 is much further than vehicles 1 and 2 ... the condition h_per . h_tot < 0 is triggered "
                   "... then vehicle 3 brakes (i.e., its velocity remains zero) while orienting its heading towards "
                   "the waypoint ... vehicles 1 and 2 are allowed to move forward. The motion of vehicle 3 starts "
                   "only when vehicle 1 and 2 are sufficiently close (§9.8.2, Fig 9.24).")

OPTIONS = {"controller": SocialForceParams, "forces": ForceParams, "cohesion": CohesionParams,
           "users": GroupUserParams, "group": GroupOptions}


# ------------------------------------------------------------------ runs
def run_group(waypoints: Any, pose: Any, models: list[str], duration: float, *, map_name: str | None = CORRIDOR_MAP,
              controller: SocialForceParams | None = None, forces: ForceParams | None = None,
              cohesion: CohesionParams | None = None, users: GroupUserParams | None = None,
              group: GroupOptions | None = None, dt: float | None = None, info: dict[str, Any] | None = None,
              progress: Progress = NO_PROGRESS) -> Result:
    """One group run: the walkers at ``pose`` with the users ``models`` on ``map_name``
    (``None``: open space) along ``waypoints``, reported to ``progress`` (one walker-run per
    walker)."""
    from ..planning import load_bundled_map
    from ..sim.world import World

    field = world = None
    if map_name is not None:
        m = load_bundled_map(map_name)
        field = ObstacleField.from_map(m)
        world = World(m.obstacle_polygons())
    ctrl = SocialForceController(waypoints, len(pose), params=controller, forces=forces, cohesion=cohesion,
                                 options=group, field=field)
    people = GroupUsers(models, USER_SPEED, users)
    settings = GroupSimSettings(duration=duration) if dt is None else GroupSimSettings(duration=duration, dt=dt)
    return simulate_group(ctrl, people, pose, settings, world=world,
                          info={"map": map_name, "footprint_radius": ctrl.geometry.footprint_radius,
                                "users": list(models), **(info or {})}, progress=progress.simulation(len(pose)))


def _t(r: Result) -> np.ndarray:
    return np.asarray(r.log["t"][:, 0], dtype=float)


def _row_dt(r: Result) -> float:
    t = _t(r)
    return float(t[1] - t[0]) if len(t) > 1 else 0.0


def arrival_times(r: Result) -> list[float | None]:
    """Per walker, the time it arrived (``ctrl.arrived`` first set), ``None`` if never."""
    out: list[float | None] = []
    arrived = np.nan_to_num(r.log["ctrl.arrived"]) > 0.5
    t = _t(r)
    for i in range(r.batch):
        k = np.flatnonzero(arrived[:, i])
        if len(k):
            out.append(float(t[k[0]]))
        elif r.log["active"][-1, i] < 0.5 and not _collided(r, i):
            # left the group at the last logged step (arrival is checked before logging)
            out.append(float(t[np.flatnonzero(r.log["active"][:, i] > 0.5)[-1]] + _row_dt(r)))
        else:
            out.append(None)
    return out


def _collided(r: Result, i: int) -> bool:
    radius = float(r.info["footprint_radius"])
    act = r.log["active"][:, i] > 0.5
    clear = r.log["ctrl.obstacle_distance"][act, i] - radius
    gap = r.log["ctrl.nearest_walker"][act, i] - 2.0 * radius
    return bool((clear < 0).any() or (gap < 0).any())


def door_crossings(r: Result) -> dict[str, list[float | None]]:
    """Per door, the time each walker's footprint centre crosses it (the first time it is
    past the door's line, after the previous door)."""
    log = r.log
    t = _t(r)
    act = log["active"] > 0.5
    out: dict[str, list[float | None]] = {}
    start = np.zeros(r.batch, dtype=int)
    for label, (dx, dy), axis in DOORS:
        times: list[float | None] = []
        for i in range(r.batch):
            px, py = log["ctrl.force_x"][:, i], log["ctrl.force_y"][:, i]
            near = act[:, i] & (np.abs((px - dx) if axis == "y" else (py - dy)) < 1.0)
            past = (py < dy) if (axis == "y" and label.startswith("first")) else (
                (px < dx) if axis == "x" else (py > dy))
            k = np.flatnonzero(near & past & (np.arange(len(t)) >= start[i]))
            if len(k):
                times.append(float(t[k[0]]))
                start[i] = k[0]
            else:
                times.append(None)
        out[label] = times
    return out


def _single_file(times: list[float | None], gap: float) -> bool | None:
    known = sorted(x for x in times if x is not None)
    if len(known) < 2:
        return None
    return bool(np.all(np.diff(known) >= gap))


def corridor_statistics(r: Result) -> dict[str, Any]:
    """The measured counterparts of the thesis's words (module docstring) for one run."""
    log = r.log
    act = log["active"] > 0.5
    radius = float(r.info["footprint_radius"])
    dt = _row_dt(r)
    px, py = log["ctrl.force_x"], log["ctrl.force_y"]
    in_corridor = act & (py > CORRIDOR_Y[0]) & (py < CORRIDOR_Y[1])
    east = in_corridor & (px > CORRIDOR_EAST_X)
    all_east = east.all(axis=1)
    ys = np.where(east, py, 0.0)
    spread = np.where(all_east, ys.max(axis=1) - ys.min(axis=1), np.nan)
    clearance = np.where(east, log["ctrl.obstacle_distance"] - radius, np.nan)
    crossings = door_crossings(r)
    first_label, (dx, dy), _ = DOORS[0]
    first = crossings[first_label]
    t = _t(r)
    near = act & (np.hypot(px - dx, py - dy) < DOOR_NEAR)
    before = np.column_stack([t < (first[i] if first[i] is not None else np.inf) for i in range(r.batch)])
    near &= before
    opposite = (log["ctrl.F_per_x"] * log["ctrl.F_tot_x"] + log["ctrl.F_per_y"] * log["ctrl.F_tot_y"]) < 0.0
    braking_mode = np.isin(np.nan_to_num(log["mode"]).astype(int), (1, 2))
    still = log["v"] < STILL_SPEED
    per_opposite = ((near & opposite).sum(axis=0) * dt).tolist()
    per_braking = ((near & braking_mode).sum(axis=0) * dt).tolist()
    per_still = ((near & still & (t[:, None] > 1.0)).sum(axis=0) * dt).tolist()
    robot_mode = np.nan_to_num(log["mode"]).astype(int) == 3
    per_robot = ((near & robot_mode).sum(axis=0) * dt).tolist()
    order = [int(i) + 1 for i in np.argsort([x if x is not None else np.inf for x in first])]
    # the last corridor stretch (after the third door): how far apart the walkers' lanes are
    third = crossings[DOORS[2][0]]
    lanes = []
    for i in range(r.batch):
        if third[i] is None:
            continue
        on = act[:, i] & (t >= third[i]) & (py[:, i] > CORRIDOR_Y[0] + 0.4) & (px[:, i] < DOORS[2][1][0] - 0.5)
        if on.any():
            lanes.append(float(np.mean(py[on, i])))
    gap = 2.0 * radius / USER_SPEED
    # where (the mean x of the walkers) the lateral spread first falls below a footprint radius
    with np.errstate(invalid="ignore"):
        merged = np.flatnonzero(all_east & (spread < radius) & (t > 2.0))
    merge_x = float(np.mean(px[merged[0]])) if len(merged) else None
    return {
        "corridor_merge_x_m": merge_x,
        "corridor_lateral_spread_median_m": float(np.nanmedian(spread)) if np.isfinite(spread).any() else None,
        "corridor_lateral_spread_max_m": float(np.nanmax(spread)) if np.isfinite(spread).any() else None,
        "corridor_mean_wall_clearance_m": float(np.nanmean(clearance)) if np.isfinite(clearance).any() else None,
        "corridor_min_wall_clearance_m": float(np.nanmin(clearance)) if np.isfinite(clearance).any() else None,
        "door_crossing_times_s": crossings,
        "door_single_file": {label: _single_file(times, gap) for label, times in crossings.items()},
        "single_file_gap_s": gap,
        "first_door_order": order,
        "first_door_opposite_forces_s": per_opposite,
        "first_door_braking_mode_s": per_braking,
        "first_door_braking_mode_steps": [int(v) for v in (near & braking_mode).sum(axis=0)],
        "first_door_still_s": per_still,
        "first_door_robot_mode_s": per_robot,
        "last_corridor_mean_y_m": lanes,
        "last_corridor_lane_spread_m": float(max(lanes) - min(lanes)) if len(lanes) > 1 else None,
    }


def corridor_row(condition: str, r: Result) -> dict[str, Any]:
    m = r.metrics
    modes = m["mode_fractions"]
    return {"condition": condition, "collisions": int(m["collisions"]), "min_clearance_m": m["min_clearance_m"],
            "min_walker_distance_m": m["min_walker_distance_m"], "goal_reached": m["goal_reached_fraction"],
            "time_to_goal_s": m["time_to_goal_s"], "group_time_to_goal_s": m["group_time_to_goal_s"],
            "user_percent": 100.0 * modes["user"], "robot_percent": 100.0 * modes["robot"],
            "braking_percent": 100.0 * modes["braking"], "max_group_spread_m": m["max_group_spread_m"],
            "interventions": int(m["interventions"])}


CORRIDOR_COLUMNS = ["condition", "collisions", "min_clearance_m", "min_walker_distance_m", "goal_reached",
                    "time_to_goal_s", "group_time_to_goal_s", "user_percent", "robot_percent", "braking_percent",
                    "max_group_spread_m", "interventions"]


def _corridor_claims(stats: dict[str, dict[str, Any]], rows: dict[str, dict[str, Any]]) -> dict[str, Any]:
    co, un = stats.get("cooperative"), stats.get("uncooperative")
    claims: dict[str, Any] = {}
    if co is not None:
        spread = co["corridor_lateral_spread_median_m"]
        parallel = spread is not None and spread >= 0.8
        claims["cooperative_parallel_in_corridor"] = {
            "thesis": "parallel trajectories along the corridor up to the first door",
            "measured": f"median lateral spread of the three walkers along the corridor (x > {CORRIDOR_EAST_X:g} m) "
                        f"{spread:.2f} m (max {co['corridor_lateral_spread_max_m']:.2f} m)",
            "criterion": "median spread >= 0.8 m (one footprint diameter: not in file)",
            "merge_x_m": co["corridor_merge_x_m"],
            "reproduced": bool(parallel),
            "note": ("" if parallel else
                     "the walkers start side by side but merge into a file (spread below a footprint radius) at "
                     f"x = {co['corridor_merge_x_m'] or float('nan'):.1f} m, before the first door (x = 9.8 m): "
                     "the attraction to the same waypoint brings them to the corridor's axis and F_h only keeps "
                     "them apart along it")}
        files = co["door_single_file"]
        known = [v for v in files.values() if v is not None]
        claims["cooperative_single_line_through_doors"] = {
            "thesis": "they enter the first room one by one and cross the doors in approximately single line",
            "measured": {"door_crossing_times_s": co["door_crossing_times_s"], "one_at_a_time": files,
                         "last_corridor_lane_spread_m": co["last_corridor_lane_spread_m"]},
            "criterion": f"at every door, consecutive crossings at least {co['single_file_gap_s']:.1f} s apart "
                         "(a footprint diameter at 1 m/s)",
            "reproduced": bool(known and all(known))}
        waits = co["first_door_opposite_forces_s"]
        followers = [w for k, w in enumerate(waits) if k + 1 != co["first_door_order"][0]]
        waited = sum(1 for w in followers if w >= 0.5)
        claims["cooperative_wait_at_first_door"] = {
            "thesis": "the vehicle closest to the door enters first, the others wait since h_per . h_tot < 0",
            "measured": {"first_through": co["first_door_order"][0], "order": co["first_door_order"],
                         "time_with_h_per_dot_h_tot_below_0_s": waits,
                         "time_in_braking_mode_s": co["first_door_braking_mode_s"],
                         "braking_mode_logged_steps": co["first_door_braking_mode_steps"],
                         "time_standing_still_s": co["first_door_still_s"],
                         "time_in_robot_mode_s": co["first_door_robot_mode_s"]},
            "criterion": f"both followers spend >= 0.5 s with h_per . h_tot < 0 within {DOOR_NEAR:g} m of the "
                         "first door before crossing it",
            "reproduced": waited == len(followers) and len(followers) > 0,
            "note": ("" if waited == len(followers) else
                     f"only {waited} of the {len(followers)} followers met h_per . h_tot < 0 for 0.5 s or more near "
                     "the first door; per walker, near the door: h_per . h_tot < 0 for "
                     + ", ".join(f"{w:.2f}" for w in waits) + " s, braking mode (h_per . h_tot < 0 or "
                     "|F_tot| < F_bar) for " + ", ".join(f"{w:.2f}" for w in co["first_door_braking_mode_s"])
                     + " s, in robot mode (III) for " + ", ".join(f"{w:.2f}" for w in co["first_door_robot_mode_s"])
                     + " s, standing still for " + ", ".join(f"{w:.2f}" for w in co["first_door_still_s"])
                     + " s: the followers queue behind the first walker in robot mode (the repulsion of the walker "
                     "ahead turns h_tot more than Theta_2 from their heading: the robot brakes and reorients), "
                     "rarely by the local-minimum condition (the repulsion seldom reverses the total force with "
                     "the default forces; with a longer-range repulsion, --set forces.r_h_m=0.5 --set "
                     "forces.u0_h=14, one follower waits 2.7 s with h_per . h_tot < 0)")}
    if un is not None:
        all_there = rows["uncooperative"]["goal_reached"] == 1.0
        claims["uncooperative_all_reach_the_end"] = {
            "thesis": "the control strategy finally manages to steer the vehicles at the end of the corridor",
            "measured": f"goal reached fraction {rows['uncooperative']['goal_reached']:.2f}, collisions "
                        f"{rows['uncooperative']['collisions']}",
            "reproduced": bool(all_there and rows["uncooperative"]["collisions"] == 0)}
    if co is not None and un is not None:
        cu, cc = un["corridor_mean_wall_clearance_m"], co["corridor_mean_wall_clearance_m"]
        claims["uncooperative_close_to_walls"] = {
            "thesis": "the uncooperative users move very close to the walls in the corridors",
            "measured": f"mean footprint clearance to the walls in the corridor (x > {CORRIDOR_EAST_X:g} m): "
                        f"uncooperative {cu:.2f} m (min {un['corridor_min_wall_clearance_m']:.2f} m), cooperative "
                        f"{cc:.2f} m (min {co['corridor_min_wall_clearance_m']:.2f} m)",
            "criterion": "uncooperative mean clearance below the cooperative one",
            "reproduced": bool(cu < cc),
            "note": "" if cu < cc else ("the walls' repulsion (and its vortex) steers both kinds of user equally "
                                        "in the corridor: the robot takes the steering before an uncooperative "
                                        "user gets closer to the wall than a cooperative one")}
        ru, rc = rows["uncooperative"]["robot_percent"], rows["cooperative"]["robot_percent"]
        iu, ic = rows["uncooperative"]["interventions"], rows["cooperative"]["interventions"]
        claims["uncooperative_robot_takes_steering"] = {
            "thesis": "the control authority is taken by the robot to steer the trajectories away from the walls",
            "measured": f"robot in control {ru:.1f} % (uncooperative) vs {rc:.1f} % (cooperative); interventions "
                        f"{iu} vs {ic}",
            "criterion": "more robot control and more interventions with the uncooperative users",
            "reproduced": bool(ru > rc and iu > ic)}
    return claims


@register("group-corridor", "Group guidance along corridor, rooms and doors, cooperative and uncooperative users "
          "(§9.8.1, Figs 9.22-9.23)", "§9.8.1, Figs 9.22-9.23", default_runs=1,
          options={k: v for k, v in OPTIONS.items()}, columns=CORRIDOR_COLUMNS)
def group_corridor(runs: int, seed: int, controller: SocialForceParams | None = None,
                   forces: ForceParams | None = None, cohesion: CohesionParams | None = None,
                   users: GroupUserParams | None = None, group: GroupOptions | None = None,
                   duration: float = CORRIDOR_DURATION, conditions: tuple[str, ...] = CONDITIONS,
                   dt: float | None = None, progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """§9.8.1: three walkers on the ``department`` map along :data:`CORRIDOR_WAYPOINTS`
    (corridor, first door into room_b, second door into room_a, third door back to the
    corridor), once with cooperative and once with uncooperative users. Per condition:
    collisions, clearances, arrivals, the modes' shares, the group's spread; the summary
    checks each claim of the thesis against what the runs show (module docstring)."""
    rows: list[dict[str, Any]] = []
    by: dict[str, dict[str, Any]] = {}
    stats: dict[str, dict[str, Any]] = {}
    results: dict[str, Result] = {}
    progress.expect(len(conditions) * len(CORRIDOR_START))
    for condition in conditions:
        r = run_group(CORRIDOR_WAYPOINTS, CORRIDOR_START, [condition] * 3, duration, controller=controller,
                      forces=forces, cohesion=cohesion, users=users, group=group, dt=dt,
                      info={"condition": condition}, progress=progress)
        results[condition] = r
        row = corridor_row(condition, r)
        rows.append(row)
        by[condition] = row
        stats[condition] = corridor_statistics(r)
        stats[condition]["arrival_times_s"] = arrival_times(r)
    claims = _corridor_claims(stats, by)
    reproduced = {k: v["reproduced"] for k, v in claims.items()}
    summary: dict[str, Any] = {
        "thesis": {c: THESIS_CORRIDOR[c] for c in conditions},
        "map": CORRIDOR_MAP, "waypoints_m": [list(p) for p in CORRIDOR_WAYPOINTS],
        "start": [[p[0], p[1], math.degrees(p[2])] for p in CORRIDOR_START], "duration_s": duration,
        "user_speed_mps": USER_SPEED, "measured": stats, "claims": claims, "claims_reproduced": reproduced,
        "reproduced": bool(reproduced) and all(reproduced.values()),
        "reason": "; ".join(f"{k}: {'yes' if v else 'NO'}" for k, v in reproduced.items()),
        "deterministic": "one run per condition; runs and seed are not used",
    }

    figures: dict[str, Any] = {}
    for condition, r in results.items():
        title = f"{condition} users (Fig {'9.22' if condition == 'cooperative' else '9.23'})"

        def group_fig(r: Result = r, title: str = title):
            from ..viz.group import plot_group
            return plot_group(r, title=title)

        def modes_fig(r: Result = r, title: str = title):
            from ..viz.group import plot_group_modes
            return plot_group_modes(r, title=title)

        figures[f"group_{condition}"] = group_fig
        figures[f"modes_{condition}"] = modes_fig
    animations = {}
    if "cooperative" in results:
        def animation(path: FsPath, r: Result = results["cooperative"]) -> FsPath:
            from ..viz.group import animate_group
            return animate_group(r, path, title="cooperative users (§9.8.1)")

        animations["animation_cooperative"] = animation
    out = ExperimentResult("group-corridor", "Group guidance, cooperative and uncooperative users (Figs 9.22-9.23)",
                           rows, CORRIDOR_COLUMNS, summary, figures, animations, runs=results)
    return out


# ------------------------------------------------------------------ cohesion
def cohesion_statistics(r: Result, d2: float) -> list[dict[str, Any]]:
    """Per walker: when it starts moving, its distance to the centroid then, its speeds
    while farther than ``d2`` from the centroid, when it arrives."""
    from ..viz.group import centroid_distance

    t = _t(r)
    act = r.log["active"] > 0.5
    v = r.log["v"]
    d = centroid_distance(r)
    arrivals = arrival_times(r)
    rows = []
    for i in range(r.batch):
        moving = np.flatnonzero(act[:, i] & (v[:, i] > MOVING_SPEED))
        k = int(moving[0]) if len(moving) else None
        far = act[:, i] & (d[:, i] >= d2)
        rows.append({"walker": i + 1, "initial_distance_to_centroid_m": float(d[0, i]),
                     "starts_moving_s": float(t[k]) if k is not None else None,
                     "distance_to_centroid_then_m": float(d[k, i]) if k is not None else None,
                     "time_farther_than_d2_s": float(far.sum() * _row_dt(r)),
                     "mean_speed_farther_than_d2_mps": float(v[far, i].mean()) if far.any() else None,
                     "max_speed_farther_than_d2_mps": float(v[far, i].max()) if far.any() else None,
                     "time_to_goal_s": arrivals[i]})
    return rows


COHESION_COLUMNS = ["walker", "initial_distance_to_centroid_m", "starts_moving_s", "distance_to_centroid_then_m",
                    "time_farther_than_d2_s", "mean_speed_farther_than_d2_mps",
                    "max_speed_farther_than_d2_mps", "time_to_goal_s"]


@register("cohesion-wait", "Waiting induced by the cohesion force along the corridor (§9.8.2, Fig 9.24)",
          "§9.8.2, Fig 9.24", default_runs=1, options={k: v for k, v in OPTIONS.items()}, columns=COHESION_COLUMNS)
def cohesion_wait(runs: int, seed: int, controller: SocialForceParams | None = None,
                  forces: ForceParams | None = None, cohesion: CohesionParams | None = None,
                  users: GroupUserParams | None = None, group: GroupOptions | None = None,
                  duration: float = COHESION_DURATION, dt: float | None = None,
                  progress: Progress = NO_PROGRESS) -> ExperimentResult:
    """§9.8.2: three cooperative walkers along the corridor going west, vehicle 3 far
    ahead (:data:`COHESION_START`). Its cohesion force points back, against the
    waypoint's attraction: ``h_per . h_tot < 0``, it brakes and waits while 1 and 2 walk
    on, and moves when they are close. Per walker: when it starts moving and how far from
    the centroid it is then, its speed while farther than ``d2``, its arrival."""
    coh = cohesion or CohesionParams()
    progress.expect(len(COHESION_START))
    r = run_group(COHESION_WAYPOINTS, COHESION_START, ["cooperative"] * 3, duration, controller=controller,
                  forces=forces, cohesion=coh, users=users, group=group, dt=dt, info={"condition": "cohesion"},
                  progress=progress)
    rows = cohesion_statistics(r, coh.d2)
    far = rows[2]
    log = r.log
    opposite = (log["ctrl.F_per_x"][:, 2] * log["ctrl.F_tot_x"][:, 2]
                + log["ctrl.F_per_y"][:, 2] * log["ctrl.F_tot_y"][:, 2]) < 0.0
    waited = far["max_speed_farther_than_d2_mps"]
    waits = waited is not None and waited < WAIT_SPEED and far["time_farther_than_d2_s"] > 0.0
    moves = far["starts_moving_s"] is not None
    front_move = all(rw["starts_moving_s"] is not None and rw["starts_moving_s"] < (far["starts_moving_s"]
                     or np.inf) for rw in rows[:2])
    all_goal = all(rw["time_to_goal_s"] is not None for rw in rows)
    claims = {
        "vehicle_3_waits": {"thesis": "vehicle 3 brakes (its velocity remains zero) while far ahead",
                            "measured": f"max speed {waited} m/s over {far['time_farther_than_d2_s']:.1f} s farther "
                                        f"than d2 = {coh.d2:g} m from the centroid; h_per . h_tot < 0 for "
                                        f"{float(opposite.sum() * _row_dt(r)):.1f} s",
                            "criterion": f"speed < {WAIT_SPEED:g} m/s while farther than d2",
                            "reproduced": bool(waits)},
        "vehicles_1_2_move_on": {"thesis": "vehicles 1 and 2 are allowed to move forward",
                                 "measured": f"start moving at {rows[0]['starts_moving_s']} s and "
                                             f"{rows[1]['starts_moving_s']} s, vehicle 3 at {far['starts_moving_s']} s",
                                 "reproduced": bool(front_move)},
        "vehicle_3_moves_when_close": {"thesis": "the motion of vehicle 3 starts only when vehicles 1 and 2 are "
                                                 "sufficiently close",
                                       "measured": f"starts at {far['starts_moving_s']} s, "
                                                   f"{far['distance_to_centroid_then_m']} m from the centroid "
                                                   f"(initially {far['initial_distance_to_centroid_m']:.2f} m)",
                                       "reproduced": bool(moves and far["distance_to_centroid_then_m"] < coh.d2)},
        "all_reach_the_goal": {"measured": [rw["time_to_goal_s"] for rw in rows], "reproduced": bool(all_goal)},
    }
    reproduced = {k: v["reproduced"] for k, v in claims.items()}
    summary = {"thesis": THESIS_COHESION, "map": CORRIDOR_MAP, "start": [[p[0], p[1], math.degrees(p[2])]
                                                                        for p in COHESION_START],
               "waypoints_m": [list(p) for p in COHESION_WAYPOINTS], "duration_s": duration,
               "cohesion": {"d1_m": coh.d1, "d2_m": coh.d2, "f_max": coh.f_max}, "claims": claims,
               "claims_reproduced": reproduced, "reproduced": all(reproduced.values()),
               "reason": "; ".join(f"{k}: {'yes' if v else 'NO'}" for k, v in reproduced.items()),
               "metrics": {k: r.metrics[k] for k in ("collisions", "min_clearance_m", "min_walker_distance_m",
                                                     "goal_reached_fraction", "mode_fractions",
                                                     "max_group_spread_m")},
               "deterministic": "one run; runs and seed are not used"}
    start3 = far["starts_moving_s"]
    t_end = float(_t(r)[-1])
    late = [rw["time_to_goal_s"] for rw in rows[:2] if rw["time_to_goal_s"] is not None]
    third = min(late) - 3.0 if late else t_end
    instants = [0.0, start3 if start3 is not None else 0.5 * t_end, third]
    if instants[2] <= instants[1]:
        instants[2] = instants[1] + 5.0

    def group_fig():
        from ..viz.group import plot_group
        return plot_group(r, instants=instants, title="cohesion: vehicle 3 waits (Fig 9.24)")

    def speeds_fig():
        from ..viz.group import plot_group_speeds
        return plot_group_speeds(r, coh.d1, coh.d2, title="speeds and distances to the centroid")

    def modes_fig():
        from ..viz.group import plot_group_modes
        return plot_group_modes(r, title="modes (cohesion)")

    def animation(path: FsPath) -> FsPath:
        from ..viz.group import animate_group
        return animate_group(r, path, title="cohesion: vehicle 3 waits (§9.8.2)")

    summary["figure_instants_s"] = instants
    out = ExperimentResult("cohesion-wait", "Waiting induced by the cohesion force (Fig 9.24)", rows,
                           COHESION_COLUMNS, summary, {"group": group_fig, "speeds": speeds_fig, "modes": modes_fig},
                           {"animation": animation}, runs={"cohesion": r})
    return out
