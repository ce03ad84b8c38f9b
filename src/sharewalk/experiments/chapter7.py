"""Experiments of thesis chapter 7: variable-stiffness front steering.

The thesis does not give the simulated path of Fig 7.7 (slip 11 of the spec index):
:data:`FIG_7_7_WAYPOINTS` runs north from (14 m, -8 m), 1 m to the right of the initial
pose (13 m, -7 m, 80 deg) of §7.5, then turns left through a corner of about 4 m radius
and runs west: a straight stretch to show the parallel motion of the uncooperative user
and a corner to show the delay of the "go straight" user. Every run simulates the
steering motors of §7.2.1 (:mod:`sharewalk.models.motors`) and the user's torque on the
steering column.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..control.steering_experiments import PositionSteering, SingularSteering, SingularSteeringParams
from ..control.stiffness import RigidSteering, StiffnessParams, VariableStiffness
from ..geometry.path import Path
from ..models.walkers import FrontSteeringHardware, FrontSteeringWalker
from ..sim.loop import SimSettings, simulate_walkers
from ..sim.result import Result
from ..users.speed import OscillatingSpeed, StopAndGo
from ..users.steer_torque import SteerTorqueConstant, SteerTorqueCooperative, SteerTorqueStraighten
from ..users.user import SimulatedUser
from .base import ExperimentResult, register

D = math.radians

#: The simulated path of Figs 7.7-7.8 (chosen, see the module docstring) [m].
FIG_7_7_WAYPOINTS = ((14.0, -8.0), (14.0, 2.0), (10.0, 7.0), (2.0, 8.0), (-6.0, 8.0))
#: Initial pose of §7.5: (13 m, -7 m, 80 deg).
FIG_7_7_POSE = (13.0, -7.0, D(80.0))
#: Forward speed of §7.5: v(t) = 1 + 0.2 sin(0.6 pi t) m/s.
SECTION_7_5_SPEED = OscillatingSpeed(mean=1.0, amplitude=0.2, frequency=0.3)
#: The uncooperative user's constant counter-clockwise torque [N m] (the thesis gives no
#: value): about 2.5 times the steering friction of the default motors (2 x 0.2 N m), so it
#: turns the free column, and within what the compliant mode can hold at 2 A.
UNCOOPERATIVE_TORQUE = 1.0


def section_7_5_users() -> dict[str, Any]:
    """The users of §7.5 by run label: (steering behaviour, strategy factory)."""
    return {
        "rigid": (SteerTorqueConstant(torque_nm=UNCOOPERATIVE_TORQUE), RigidSteering),
        "uncooperative": (SteerTorqueConstant(torque_nm=UNCOOPERATIVE_TORQUE), VariableStiffness),
        "go straight": (SteerTorqueStraighten(), VariableStiffness),
        "cooperative": (SteerTorqueCooperative(), VariableStiffness),
    }


def _tail(w: dict[str, np.ndarray], key: str, seconds: float) -> np.ndarray:
    t = w["t"]
    return w[key][t >= t[-1] - seconds] if len(t) else w[key]


@register("stiffness-users", "Rigid and variable-stiffness steering with the users of §7.5 (Figs 7.7-7.8)",
          "Figs 7.7-7.8", default_runs=1)
def stiffness_users(runs: int, seed: int, duration: float = 40.0) -> ExperimentResult:
    """§7.5: u_v of (7.13), kappa_x = 1, kappa_theta = 2, kappa_phi = 10, m_phi = 2,
    kappa_p_bar = 2.5, kappa_v_bar = 0.1, Theta = 70 deg, V_out = 0.75, V_in = 0.14 (the
    :class:`StiffnessParams` defaults); v(t) = 1 + 0.2 sin(0.6 pi t); start (13 m, -7 m,
    80 deg) with the steering straight and the motor currents at zero. The users are
    deterministic, so ``runs`` walkers of a batch behave alike (``runs`` is kept for the
    common interface). A run ends when the walker passes the path end (or at
    ``duration``); the "end" figures are over its last 10 s."""
    path = Path.from_waypoints(FIG_7_7_WAYPOINTS)
    walker = FrontSteeringWalker()
    d = walker.geometry.front_distance
    params = StiffnessParams()
    results: dict[str, Result] = {}
    rows = []
    for label, (steering, strategy) in section_7_5_users().items():
        r = simulate_walkers(path, walker, SimulatedUser(path, SECTION_7_5_SPEED, steering),
                             strategy(path, params, front_distance=d), np.tile(FIG_7_7_POSE, (max(runs, 1), 1)),
                             SimSettings(duration=duration), seed=seed, info={"strategy": label})
        results[label] = r
        w, m = r.walker(0), r.per_walker[0]
        q = w["ctrl.q"]
        first_handover = int(np.argmax(q < 0.5)) if np.any(q < 0.5) else len(q)
        after = w["ctrl.V"][first_handover:]
        rows.append({
            "user": label,
            "mean |l_y| [m]": m["mean_abs_lateral_error_m"],
            "end |l_y| [m]": float(np.mean(np.abs(_tail(w, "l_y", 10.0)))),
            "end |l_y| std [m]": float(np.std(_tail(w, "l_y", 10.0))),
            "end |e_theta| [deg]": float(np.degrees(np.mean(np.abs(_tail(w, "ctrl.e_theta", 10.0))))),
            "rigid time [%]": 100.0 * m["rigid_time_fraction"],
            "rigid activations": m["rigid_activations"],
            "max V after hand-over": float(after.max()) if len(after) else float("nan"),
            "mean kappa_p": m["mean_kappa_p"],
            "end kappa_p": float(np.mean(_tail(w, "ctrl.kappa_p", 5.0))),
            "I_c [A^-2]": m["cooperation_index_a2"],
            "max |phi| [deg]": m["max_steering_deg"],
            "completed": m["completed"],
        })
    by = {r["user"]: r for r in rows}
    unc = by["uncooperative"]
    summary = {
        "rigid_follows_the_path": bool(by["rigid"]["end |l_y| [m]"] < 0.05),
        "uncooperative_parallel": bool(unc["end |l_y| std [m]"] < 0.1 and unc["end |l_y| [m]"] > 0.1),
        "uncooperative_single_rigid_phase": bool(unc["rigid activations"] <= 1),
        "uncooperative_V_bounded": bool(unc["max V after hand-over"] < params.v_out),
        "cooperative_kappa_p_to_zero": bool(by["cooperative"]["end kappa_p"] < 0.05),
        "uncooperative_torque_nm": UNCOOPERATIVE_TORQUE,
        "path_waypoints_m": [list(p) for p in FIG_7_7_WAYPOINTS],
        "initial_pose_deg": [FIG_7_7_POSE[0], FIG_7_7_POSE[1], 80.0],
        "parameters": {"kappa_x": params.kappa_x, "kappa_theta": params.kappa_theta, "kappa_phi": params.kappa_phi,
                       "m_phi": params.m_phi, "u_v_law": params.u_v_law, "kappa_p_max": params.kappa_p_max,
                       "kappa_v_max": params.kappa_v_max, "Theta_deg": math.degrees(params.stiffness_theta),
                       "V_in": params.v_in, "V_out": params.v_out},
    }
    columns = ["user", "mean |l_y| [m]", "end |l_y| [m]", "end |l_y| std [m]", "end |e_theta| [deg]",
               "rigid time [%]", "rigid activations", "max V after hand-over", "mean kappa_p", "end kappa_p",
               "I_c [A^-2]", "max |phi| [deg]", "completed"]

    def trajectories():
        from ..viz.experiments import plot_overlaid_trajectories
        return plot_overlaid_trajectories(path, {n: r.walker(0) for n, r in results.items()}, start=FIG_7_7_POSE)

    def stiffness():
        from ..viz.steering import plot_stiffness
        return plot_stiffness({n: r.walker(0) for n, r in results.items() if n != "rigid"})

    def steering():
        from ..viz.steering import plot_steering
        return plot_steering({n: r.walker(0) for n, r in results.items()})

    return ExperimentResult("stiffness-users", "Variable stiffness with the simulated users of §7.5", rows, columns,
                            summary, {"trajectories": trajectories, "kappa_p": stiffness, "steering": steering})


#: §7.6.1: a straight path, the user stops for 5 s and restarts.
SINGULARITY_PATH = ((0.0, 0.0), (30.0, 0.0))
SINGULARITY_POSE = (0.0, 0.5, 0.0)
#: The stop: (distance walked [m], duration [s]); at 0.8 m/s the user stops at t = 7.5 s,
#: when every steering law has brought the walker close to the path.
SINGULARITY_STOP = (6.0, 5.0)
#: The one-step stop and restart (0 <-> 0.8 m/s in one 7 ms step, as the testers of §7.6.1
#: pushed on): the run of Fig 7.10 and of the summary's flags.
SINGULARITY_SPEED = StopAndGo(mean=0.8, stops=(SINGULARITY_STOP,))
#: A person's stop and restart (chosen): 0.5 m/s^2 both ways, also at the start.
SINGULARITY_GRADUAL_SPEED = StopAndGo(mean=0.8, stops=(SINGULARITY_STOP,), acceleration=0.5, deceleration=0.5)
#: Standstill steering friction of each front wheel [N m] tried (chosen): below and above
#: what a velocity-mode drive can give (10 A x 0.936 N m/A, about 9.4 N m per wheel).
SINGULARITY_STANDSTILL_FRICTION = (5.0, 12.0)
#: The variants of the experiment: label -> (speed profile, standstill friction [N m]).
SINGULARITY_VARIANTS = {
    "one-step restart": (SINGULARITY_SPEED, 0.0),
    "0.5 m/s^2 restart": (SINGULARITY_GRADUAL_SPEED, 0.0),
    **{f"0.5 m/s^2 restart, standstill friction {t:g} N m": (SINGULARITY_GRADUAL_SPEED, t)
       for t in SINGULARITY_STANDSTILL_FRICTION},
}
#: Extra |l_y| after the restart [m] below which a penalty is called negligible (2 mm,
#: chosen: a few percent of the 47 mm of the one-step restart).
SINGULARITY_NEGLIGIBLE = 0.002


def singularity_controllers(path: Path, d: float) -> dict[str, Any]:
    """The three steering commands of §7.6.1 (the motors track an angle, no variable
    stiffness): ``phi_d`` of (7.11), ``phi_1 = atan(d omega° / v)`` of (7.21) and
    ``phi_2 = sat_45deg(phi_1)``."""
    return {
        "phi_d": PositionSteering(path, StiffnessParams(), front_distance=d),
        "phi_1": SingularSteering(path, SingularSteeringParams(), front_distance=d),
        "phi_2": SingularSteering(path, SingularSteeringParams(saturation=D(45.0)), front_distance=d),
    }


def _singularity_row(w: dict[str, np.ndarray], stop: float) -> dict[str, Any]:
    t = w["t"]
    t0 = float(t[np.argmax(w["v"] <= 0.0)])  # the stop
    during = (t >= t0 + 0.5) & (t < t0 + stop)
    after = (t >= t0 + stop) & (t < t0 + stop + 6.0)
    s = w["s"]
    row = {
        "max |phi_ref| in the stop [deg]": float(np.degrees(np.max(np.abs(w["ctrl.phi_ref"][during])))),
        "max |phi| in the stop [deg]": float(np.degrees(np.max(np.abs(w["phi"][during])))),
        "max |l_y| after restart [m]": float(np.max(np.abs(w["l_y"][after]))),
        "mean |l_y| after restart [m]": float(np.mean(np.abs(w["l_y"][after]))),
        "max |e_theta| after restart [deg]": float(np.degrees(np.max(np.abs(w["e_theta"][after])))),
        "backwards after restart [m]": float(max(0.0, s[after][0] - np.min(s[after]))) if after.any() else 0.0,
        "l_y at the stop [m]": float(w["l_y"][during][0]),
        "t stop [s]": t0,
    }
    row["extra |l_y| after restart [m]"] = row["max |l_y| after restart [m]"] - abs(row["l_y at the stop [m]"])
    return row


@register("steering-singularity", "Steering singularity at a stop: phi_d against phi_1 and phi_2 (Fig 7.10)",
          "Fig 7.10", default_runs=1)
def steering_singularity(runs: int, seed: int, duration: float = 22.0) -> ExperimentResult:
    """§7.6.1: a straight path, the walker starts 0.5 m beside it, the user walks at
    0.8 m/s, stops after 6 m for 5 s and restarts, without steering (no torque on the
    column). Variants (:data:`SINGULARITY_VARIANTS`): the one-step stop and restart
    (:data:`SINGULARITY_SPEED`), a 0.5 m/s^2 stop and restart
    (:data:`SINGULARITY_GRADUAL_SPEED`), and the latter with the standstill steering
    friction of the front wheels (``FrontSteeringHardware.standstill_friction``) below and
    above the motors' torque. The wheel angle beyond the end stops is not reachable: the
    motors clamp the virtual angle at ``max_steering`` (60 deg; inner wheel 80.9 deg, outer
    45.2 deg) with an inelastic stop. Reported per variant and steering law: the commanded
    and actual steering angles during the stop, and the deviation (``l_y``, ``e_theta``)
    in the 6 s after the restart, also relative to the deviation at the stop; the
    summary states what of Fig 7.10 is and is not reproduced."""
    path = Path.from_waypoints(SINGULARITY_PATH)
    stop = SINGULARITY_STOP[1]
    rows, logs = [], {}
    for variant, (speed, friction) in SINGULARITY_VARIANTS.items():
        walker = FrontSteeringWalker(hardware=FrontSteeringHardware(standstill_friction=friction))
        d = walker.geometry.front_distance
        user = SimulatedUser(path, speed, SteerTorqueConstant(torque_nm=0.0))
        for label, ctrl in singularity_controllers(path, d).items():
            r = simulate_walkers(path, walker, user, ctrl, np.tile(SINGULARITY_POSE, (max(runs, 1), 1)),
                                 SimSettings(duration=duration), seed=seed, info={"strategy": label})
            logs[variant, label] = r.walker(0)
            rows.append({"restart": variant, "steering": label, **_singularity_row(logs[variant, label], stop)})
    by = {(r["restart"], r["steering"]): r for r in rows}
    step, gradual = "one-step restart", "0.5 m/s^2 restart"
    frictions = [v for v in SINGULARITY_VARIANTS if "friction" in v]

    def extra(variant: str, law: str) -> float:
        return by[variant, law]["extra |l_y| after restart [m]"]

    def penalty(variant: str) -> dict[str, float]:
        return {law: round(extra(variant, law), 5) for law in ("phi_d", "phi_1", "phi_2")}

    def e_theta(variant: str) -> dict[str, float]:
        return {law: round(by[variant, law]["max |e_theta| after restart [deg]"], 3)
                for law in ("phi_d", "phi_1", "phi_2")}

    friction_free = FrontSteeringWalker().hardware.motor
    summary = {
        # the run of Fig 7.10, one-step restart
        "phi_d_bounded_in_stop": bool(by[step, "phi_d"]["max |phi_ref| in the stop [deg]"] < 45.0),
        "phi_1_near_90_in_stop": bool(by[step, "phi_1"]["max |phi_ref| in the stop [deg]"] > 85.0),
        "phi_d_deviates_least": bool(extra(step, "phi_d") < min(extra(step, "phi_1"), extra(step, "phi_2"))),
        # every variant
        "extra_l_y_after_restart_m": {v: penalty(v) for v in SINGULARITY_VARIANTS},
        "max_e_theta_after_restart_deg": {v: e_theta(v) for v in SINGULARITY_VARIANTS},
        "max_phi_in_stop_deg": {v: {law: round(by[v, law]["max |phi| in the stop [deg]"], 2)
                                    for law in ("phi_d", "phi_1", "phi_2")} for v in SINGULARITY_VARIANTS},
        "penalty_only_with_one_step_restart": bool(
            min(extra(step, "phi_1"), extra(step, "phi_2")) > 10 * SINGULARITY_NEGLIGIBLE
            and all(max(extra(v, "phi_1"), extra(v, "phi_2")) < SINGULARITY_NEGLIGIBLE
                    for v in SINGULARITY_VARIANTS if v != step)),
        "standstill_friction_restores_penalty": bool(
            any(max(extra(v, "phi_1"), extra(v, "phi_2")) >= SINGULARITY_NEGLIGIBLE for v in frictions)),
        "negligible_extra_l_y_m": SINGULARITY_NEGLIGIBLE,
        "reproduced": [
            "phi_d of (7.11) stays bounded (< 1 deg) while the user stands still; phi_1 is commanded to 90 deg "
            "and phi_2 to its 45 deg saturation",
            "with the one-step restart, phi_1 and then phi_2 deviate from the path after the restart and phi_d "
            "does not (extra |l_y| and |e_theta| in extra_l_y_after_restart_m and max_e_theta_after_restart_deg)",
        ],
        "not_reproduced": [
            "with a person's 0.5 m/s^2 stop and restart the phi_1 and phi_2 penalty is below 1 mm of |l_y| and "
            "0.5 deg of |e_theta|: the steering motors (up to 9.4 N m per wheel) turn the wheels back from the "
            "end stop before the walker has moved; the centimetres of Fig 7.10 appear only with the one-step "
            "restart",
            "the standstill friction does not bring the penalty back: below the motors' torque (5 N m) they "
            "still turn the wheels to the end stop during the stop and back at the restart; above it (12 N m) "
            "the wheels stay near straight during the stop (no penalty at all)",
            "the wheel turned beyond 90 deg by the ground and the walker moving back (s decreasing) when pushed: "
            "the end stops clamp the virtual angle at 60 deg (inner wheel 80.9 deg) and the walker only moves "
            "forward ('backwards after restart' is 0)",
        ],
        "stop_m_s": list(SINGULARITY_STOP), "restart_acceleration_mps2": SINGULARITY_SPEED.acceleration,
        "gradual_acceleration_mps2": SINGULARITY_GRADUAL_SPEED.acceleration,
        "gradual_deceleration_mps2": SINGULARITY_GRADUAL_SPEED.deceleration,
        "standstill_friction_nm": list(SINGULARITY_STANDSTILL_FRICTION),
        "velocity_mode_torque_per_wheel_nm": friction_free.velocity_current_limit * friction_free.torque_per_amp,
        "initial_pose": list(SINGULARITY_POSE),
        "max_steering_deg": math.degrees(FrontSteeringWalker().geometry.max_steering),
    }
    columns = ["restart", "steering", "t stop [s]", "l_y at the stop [m]", "max |phi_ref| in the stop [deg]",
               "max |phi| in the stop [deg]", "max |l_y| after restart [m]", "extra |l_y| after restart [m]",
               "mean |l_y| after restart [m]", "max |e_theta| after restart [deg]", "backwards after restart [m]"]

    def runs_of(variant: str) -> dict[str, dict[str, np.ndarray]]:
        return {law: w for (v, law), w in logs.items() if v == variant}

    def trajectories(variant: str = step):
        from ..viz.experiments import plot_overlaid_trajectories
        return plot_overlaid_trajectories(path, runs_of(variant), start=SINGULARITY_POSE)

    def angles(variant: str = step):
        from ..viz.steering import plot_reference_angles
        return plot_reference_angles(runs_of(variant), stop=(by[variant, "phi_d"]["t stop [s]"], stop))

    return ExperimentResult("steering-singularity", "Steering singularity at a stop (§7.6.1)", rows, columns, summary,
                            {"trajectories": trajectories, "steering": angles,
                             "trajectories_gradual": lambda: trajectories(gradual),
                             "steering_gradual": lambda: angles(gradual)})


#: Table 7.1 of the thesis: cooperation index [A^-2] of three uncooperative and three
#: cooperative tests.
TABLE_7_1 = {"uncooperative": (0.267, 0.234, 0.232), "cooperative": (5.096, 6.566, 4.573)}
#: The three simulated "testers" of each behaviour: torques [N m] pushing away from the
#: path; cooperative users steering towards phi_d with the -10 (phi - phi_d) of §7.5, a
#: 0.5 s reaction and an imperfect grip (random torque of these standard deviations [N m]):
#: a person is not the ideal user of §7.5, who needs no help at all.
COOPERATION_TESTERS = {"uncooperative": (0.8, 1.0, 1.2), "cooperative": (0.3, 0.5, 0.8)}
COOPERATIVE_REACTION_S = 0.5


@register("cooperation-index", "Cooperation index (7.23) of cooperative and uncooperative users (Table 7.1)",
          "Table 7.1", default_runs=1)
def cooperation_index(runs: int, seed: int, duration: float = 40.0) -> ExperimentResult:
    """§7.6.2: variable stiffness with the §7.5 parameters on the path of Fig 7.7, the
    walker starting on the path; three uncooperative testers (constant torques away from
    the path, counter-clockwise) and three cooperative ones (steering towards phi_d with
    three grips). I_c of (7.23) per run, integrated over the closest-point abscissa."""
    path = Path.from_waypoints(FIG_7_7_WAYPOINTS)
    walker = FrontSteeringWalker()
    d = walker.geometry.front_distance
    start = path.evaluate(np.array([0.0]))
    pose = (float(start.x[0]), float(start.y[0]), float(start.theta[0]))
    rows, results = [], {}
    for behaviour, values in COOPERATION_TESTERS.items():
        for k, value in enumerate(values, start=1):
            steering = (SteerTorqueConstant(torque_nm=value) if behaviour == "uncooperative"
                        else SteerTorqueCooperative(reaction_s=COOPERATIVE_REACTION_S, torque_noise_nm=value))
            r = simulate_walkers(path, walker, SimulatedUser(path, SECTION_7_5_SPEED, steering),
                                 VariableStiffness(path, StiffnessParams(), front_distance=d),
                                 np.tile(pose, (max(runs, 1), 1)), SimSettings(duration=duration), seed=seed,
                                 info={"strategy": f"{behaviour} {k}"})
            results[f"{behaviour} {k}"] = r
            m = r.per_walker[0]
            rows.append({"behaviour": behaviour, "test": f"test {len(rows) + 1}",
                         "user": f"{value:g} N m" if behaviour == "uncooperative" else f"grip noise {value:g} N m",
                         "I_c [A^-2]": m["cooperation_index_a2"], "mean |l_y| [m]": m["mean_abs_lateral_error_m"],
                         "rigid time [%]": 100.0 * m["rigid_time_fraction"], "completed": m["completed"],
                         "thesis I_c [A^-2]": TABLE_7_1[behaviour][k - 1]})
    unc = [r["I_c [A^-2]"] for r in rows if r["behaviour"] == "uncooperative"]
    coop = [r["I_c [A^-2]"] for r in rows if r["behaviour"] == "cooperative"]
    ratio = min(coop) / max(unc)
    summary = {
        "min_cooperative_over_max_uncooperative": ratio,
        "cooperative_at_least_ten_times": bool(ratio >= 10.0),
        "thesis_ratio": min(TABLE_7_1["cooperative"]) / max(TABLE_7_1["uncooperative"]),
        "note": ("the simulated cooperative users stay a few cm from the path, where the cycloidal "
                 "stiffness (7.16) is nearly zero, so their currents and 1/I_c are orders of magnitude "
                 "smaller than the thesis's testers'; absolute values also scale with the motors' torque "
                 "per ampere"),
        "thesis_table_7_1": {k: list(v) for k, v in TABLE_7_1.items()},
    }
    columns = ["behaviour", "test", "user", "I_c [A^-2]", "thesis I_c [A^-2]", "mean |l_y| [m]", "rigid time [%]",
               "completed"]
    examples = {"uncooperative": results["uncooperative 2"], "cooperative": results["cooperative 2"]}

    def currents():  # Figs 7.14 and 7.17
        from ..viz.steering import plot_currents
        return plot_currents({n: r.walker(0) for n, r in examples.items()})

    def trajectories():
        from ..viz.experiments import plot_overlaid_trajectories
        return plot_overlaid_trajectories(path, {n: r.walker(0) for n, r in results.items()}, start=pose)

    return ExperimentResult("cooperation-index", "Cooperation index of cooperative and uncooperative users", rows,
                            columns, summary, {"currents": currents, "trajectories": trajectories})
