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
from .base import NO_PROGRESS, ExperimentResult, Progress, register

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


#: The table of ``stiffness-users``.
STIFFNESS_USERS_COLUMNS = ["user", "mean_abs_l_y_m", "end_abs_l_y_m", "end_l_y_std_m", "end_abs_e_theta_deg",
                           "rigid_time_percent", "rigid_activations", "max_v_after_handover", "mean_kappa_p",
                           "end_kappa_p", "i_c_a2", "max_abs_phi_deg", "completed"]


@register("stiffness-users", "Rigid and variable-stiffness steering with the users of §7.5 (Figs 7.7-7.8)",
          "Figs 7.7-7.8", default_runs=1, columns=STIFFNESS_USERS_COLUMNS)
def stiffness_users(runs: int, seed: int, duration: float = 40.0, progress: Progress = NO_PROGRESS) -> ExperimentResult:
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
    users = section_7_5_users()
    batch = max(runs, 1)
    progress.expect(len(users) * batch)
    for label, (steering, strategy) in users.items():
        r = simulate_walkers(path, walker, SimulatedUser(path, SECTION_7_5_SPEED, steering),
                             strategy(path, params, front_distance=d), np.tile(FIG_7_7_POSE, (batch, 1)),
                             SimSettings(duration=duration), seed=seed, info={"strategy": label},
                             progress=progress.simulation(batch))
        results[label] = r
        w, m = r.walker(0), r.per_walker[0]
        q = w["ctrl.q"]
        first_handover = int(np.argmax(q < 0.5)) if np.any(q < 0.5) else len(q)
        after = w["ctrl.V"][first_handover:]
        rows.append({
            "user": label,
            "mean_abs_l_y_m": m["mean_abs_lateral_error_m"],
            "end_abs_l_y_m": float(np.mean(np.abs(_tail(w, "l_y", 10.0)))),
            "end_l_y_std_m": float(np.std(_tail(w, "l_y", 10.0))),
            "end_abs_e_theta_deg": float(np.degrees(np.mean(np.abs(_tail(w, "ctrl.e_theta", 10.0))))),
            "rigid_time_percent": 100.0 * m["rigid_time_fraction"],
            "rigid_activations": m["rigid_activations"],
            "max_v_after_handover": float(after.max()) if len(after) else float("nan"),
            "mean_kappa_p": m["mean_kappa_p"],
            "end_kappa_p": float(np.mean(_tail(w, "ctrl.kappa_p", 5.0))),
            "i_c_a2": m["cooperation_index_a2"],
            "max_abs_phi_deg": m["max_steering_deg"],
            "completed": m["completed"],
        })
    by = {r["user"]: r for r in rows}
    unc = by["uncooperative"]
    summary = {
        "rigid_follows_the_path": bool(by["rigid"]["end_abs_l_y_m"] < 0.05),
        "uncooperative_parallel": bool(unc["end_l_y_std_m"] < 0.1 and unc["end_abs_l_y_m"] > 0.1),
        "uncooperative_single_rigid_phase": bool(unc["rigid_activations"] <= 1),
        "uncooperative_V_bounded": bool(unc["max_v_after_handover"] < params.v_out),
        "cooperative_kappa_p_to_zero": bool(by["cooperative"]["end_kappa_p"] < 0.05),
        "uncooperative_torque_nm": UNCOOPERATIVE_TORQUE,
        "path_waypoints_m": [list(p) for p in FIG_7_7_WAYPOINTS],
        "initial_pose_deg": [FIG_7_7_POSE[0], FIG_7_7_POSE[1], 80.0],
        "parameters": {"kappa_x": params.kappa_x, "kappa_theta": params.kappa_theta, "kappa_phi": params.kappa_phi,
                       "m_phi": params.m_phi, "u_v_law": params.u_v_law, "kappa_p_max": params.kappa_p_max,
                       "kappa_v_max": params.kappa_v_max, "Theta_deg": math.degrees(params.stiffness_theta),
                       "V_in": params.v_in, "V_out": params.v_out},
    }

    def trajectories():
        from ..viz.experiments import plot_overlaid_trajectories
        return plot_overlaid_trajectories(path, {n: r.walker(0) for n, r in results.items()}, start=FIG_7_7_POSE)

    def stiffness():
        from ..viz.steering import plot_stiffness
        return plot_stiffness({n: r.walker(0) for n, r in results.items() if n != "rigid"})

    def steering():
        from ..viz.steering import plot_steering
        return plot_steering({n: r.walker(0) for n, r in results.items()})

    return ExperimentResult("stiffness-users", "Variable stiffness with the simulated users of §7.5", rows,
                            STIFFNESS_USERS_COLUMNS, summary,
                            {"trajectories": trajectories, "kappa_p": stiffness, "steering": steering})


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
        "max_abs_phi_ref_in_stop_deg": float(np.degrees(np.max(np.abs(w["ctrl.phi_ref"][during])))),
        "max_abs_phi_in_stop_deg": float(np.degrees(np.max(np.abs(w["phi"][during])))),
        "max_abs_l_y_after_restart_m": float(np.max(np.abs(w["l_y"][after]))),
        "mean_abs_l_y_after_restart_m": float(np.mean(np.abs(w["l_y"][after]))),
        "max_abs_e_theta_after_restart_deg": float(np.degrees(np.max(np.abs(w["e_theta"][after])))),
        "backwards_after_restart_m": float(max(0.0, s[after][0] - np.min(s[after]))) if after.any() else 0.0,
        "l_y_at_stop_m": float(w["l_y"][during][0]),
        "t_stop_s": t0,
    }
    row["extra_abs_l_y_after_restart_m"] = row["max_abs_l_y_after_restart_m"] - abs(row["l_y_at_stop_m"])
    return row


#: The table of ``steering-singularity``.
STEERING_SINGULARITY_COLUMNS = [
    "restart", "steering", "t_stop_s", "l_y_at_stop_m", "max_abs_phi_ref_in_stop_deg", "max_abs_phi_in_stop_deg",
    "max_abs_l_y_after_restart_m", "extra_abs_l_y_after_restart_m", "mean_abs_l_y_after_restart_m",
    "max_abs_e_theta_after_restart_deg", "backwards_after_restart_m"]


@register("steering-singularity", "Steering singularity at a stop: phi_d against phi_1 and phi_2 (Fig 7.10)",
          "Fig 7.10", default_runs=1, columns=STEERING_SINGULARITY_COLUMNS)
def steering_singularity(runs: int, seed: int, duration: float = 22.0,
                         progress: Progress = NO_PROGRESS) -> ExperimentResult:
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
    batch = max(runs, 1)
    laws = len(singularity_controllers(path, FrontSteeringWalker().geometry.front_distance))
    progress.expect(len(SINGULARITY_VARIANTS) * laws * batch)
    for variant, (speed, friction) in SINGULARITY_VARIANTS.items():
        walker = FrontSteeringWalker(hardware=FrontSteeringHardware(standstill_friction=friction))
        d = walker.geometry.front_distance
        user = SimulatedUser(path, speed, SteerTorqueConstant(torque_nm=0.0))
        for label, ctrl in singularity_controllers(path, d).items():
            r = simulate_walkers(path, walker, user, ctrl, np.tile(SINGULARITY_POSE, (batch, 1)),
                                 SimSettings(duration=duration), seed=seed, info={"strategy": label},
                                 progress=progress.simulation(batch))
            logs[variant, label] = r.walker(0)
            rows.append({"restart": variant, "steering": label, **_singularity_row(logs[variant, label], stop)})
    by = {(r["restart"], r["steering"]): r for r in rows}
    step, gradual = "one-step restart", "0.5 m/s^2 restart"
    frictions = [v for v in SINGULARITY_VARIANTS if "friction" in v]

    def extra(variant: str, law: str) -> float:
        return by[variant, law]["extra_abs_l_y_after_restart_m"]

    def penalty(variant: str) -> dict[str, float]:
        return {law: round(extra(variant, law), 5) for law in ("phi_d", "phi_1", "phi_2")}

    def e_theta(variant: str) -> dict[str, float]:
        return {law: round(by[variant, law]["max_abs_e_theta_after_restart_deg"], 3)
                for law in ("phi_d", "phi_1", "phi_2")}

    friction_free = FrontSteeringWalker().hardware.motor
    summary = {
        # the run of Fig 7.10, one-step restart
        "phi_d_bounded_in_stop": bool(by[step, "phi_d"]["max_abs_phi_ref_in_stop_deg"] < 45.0),
        "phi_1_near_90_in_stop": bool(by[step, "phi_1"]["max_abs_phi_ref_in_stop_deg"] > 85.0),
        "phi_d_deviates_least": bool(extra(step, "phi_d") < min(extra(step, "phi_1"), extra(step, "phi_2"))),
        # every variant
        "extra_l_y_after_restart_m": {v: penalty(v) for v in SINGULARITY_VARIANTS},
        "max_e_theta_after_restart_deg": {v: e_theta(v) for v in SINGULARITY_VARIANTS},
        "max_phi_in_stop_deg": {v: {law: round(by[v, law]["max_abs_phi_in_stop_deg"], 2)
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
            "forward (backwards_after_restart_m is 0)",
        ],
        "stop_m_s": list(SINGULARITY_STOP), "restart_acceleration_mps2": SINGULARITY_SPEED.acceleration,
        "gradual_acceleration_mps2": SINGULARITY_GRADUAL_SPEED.acceleration,
        "gradual_deceleration_mps2": SINGULARITY_GRADUAL_SPEED.deceleration,
        "standstill_friction_nm": list(SINGULARITY_STANDSTILL_FRICTION),
        "velocity_mode_torque_per_wheel_nm": friction_free.velocity_current_limit * friction_free.torque_per_amp,
        "initial_pose": list(SINGULARITY_POSE),
        "max_steering_deg": math.degrees(FrontSteeringWalker().geometry.max_steering),
    }

    def runs_of(variant: str) -> dict[str, dict[str, np.ndarray]]:
        return {law: w for (v, law), w in logs.items() if v == variant}

    def trajectories(variant: str = step):
        from ..viz.experiments import plot_overlaid_trajectories
        return plot_overlaid_trajectories(path, runs_of(variant), start=SINGULARITY_POSE)

    def angles(variant: str = step):
        from ..viz.steering import plot_reference_angles
        return plot_reference_angles(runs_of(variant), stop=(by[variant, "phi_d"]["t_stop_s"], stop))

    return ExperimentResult("steering-singularity", "Steering singularity at a stop (§7.6.1)", rows,
                            STEERING_SINGULARITY_COLUMNS, summary,
                            {"trajectories": trajectories, "steering": angles,
                             "trajectories_gradual": lambda: trajectories(gradual),
                             "steering_gradual": lambda: angles(gradual)})


#: Table 7.1 of the thesis: cooperation index [A^-2] of three uncooperative and three
#: cooperative tests.
TABLE_7_1 = {"uncooperative": (0.267, 0.234, 0.232), "cooperative": (5.096, 6.566, 4.573)}
#: The simulated "testers" of Table 7.1, one scalar each, fitted to the thesis's I_c by
#: :func:`fit_cooperation_testers` (seed 0, the default 40 s, the walker starting on the
#: path; reproduce with ``python -c "from sharewalk.experiments.chapter7 import
#: fit_cooperation_testers as f; print(f(report=True))"``, about 3 minutes):
#:
#: * ``"uncooperative"``: the constant counter-clockwise torque [N m] of
#:   :class:`~sharewalk.users.steer_torque.SteerTorqueConstant` (pushing away from the path);
#: * ``"cooperative"``: the steering ``bias`` [rad] of
#:   :class:`~sharewalk.users.steer_torque.SteerTorqueCooperative`, the -10 (phi - phi_d) of
#:   §7.5 aiming at ``phi_d + bias`` (counter-clockwise, the side the uncooperative testers
#:   push to), with no reaction lag and no grip noise: the ideal user of §7.5 needs no help
#:   at all (I_c ~ 3e11 A^-2), and a person is not ideal.
#:
#: The testers are deterministic: the seed does not change I_c.
#:
#: The fit (seed 0) reaches the cooperative row within 1 %: biases 0.651107, 0.625360 and
#: 0.663345 rad (37.3, 35.8, 38.0 deg) give 5.077, 6.506 and 4.535 A^-2. It does not reach
#: the uncooperative row: the I_c of a constant torque is discontinuous
#: (:data:`UNCOOPERATIVE_GAP`), 0.378 A^-2 up to 1.792754 N m (two rigid phases), then
#: 0.10-0.175 A^-2 (12 rigid phases and more), and the thesis's 0.232-0.267 fall in the
#: gap. The uncooperative testers are the nearest branch of each (in log I_c), at a torque
#: away from its edges so that the value does not hang on the 7th digit: test 1 the branch
#: below the gap (1.78 N m, 0.383 A^-2), tests 2-3 the branch above it (1.797 N m,
#: 0.174 A^-2, between the edges 1.79276 and 1.8044 N m).
COOPERATION_TESTERS = {"uncooperative": (1.78, 1.797, 1.797), "cooperative": (0.651107, 0.625360, 0.663345)}
#: The gap of the uncooperative I_c found by the fit: (torque [N m] at which it opens,
#: I_c just below [A^-2], I_c of the branch just above [A^-2]).
UNCOOPERATIVE_GAP = (1.792754, 0.3782, 0.1748)
#: Relative error on I_c at which the fit stops (1 %), and within which a row counts as
#: reproduced.
COOPERATION_FIT_TOLERANCE = 0.01
#: Brackets of the fit: torque [N m] and bias [rad] (chosen: from a torque the free column
#: barely feels to far beyond the rigid regime; from a 3 deg to a 69 deg bias).
COOPERATION_FIT_BRACKETS = {"uncooperative": (0.5, 4.0), "cooperative": (0.05, 1.2)}
#: Biases [rad] of the sensitivity runs of (7.16) (below the fitted ones; the fitted
#: testers are evaluated as well).
SENSITIVITY_BIASES = (0.1, 0.2, 0.4)
#: Small-error exponent of I_c in the cooperative bias (the docstring of
#: :func:`cooperation_index`): kappa_p ~ |e_theta|^3, e_theta ~ bias, e_phi ~ bias.
SENSITIVITY_EXPONENT = -8.0


def cooperation_tester(behaviour: str, value: float) -> SteerTorqueConstant | SteerTorqueCooperative:
    """The simulated tester of Table 7.1: ``"uncooperative"`` pushes with the constant torque
    ``value`` [N m]; ``"cooperative"`` steers towards ``phi_d + value`` (``value`` the bias,
    rad)."""
    if behaviour == "uncooperative":
        return SteerTorqueConstant(torque_nm=value)
    if behaviour == "cooperative":
        return SteerTorqueCooperative(bias=value)
    raise ValueError(f"behaviour must be 'uncooperative' or 'cooperative', got {behaviour!r}")


def _cooperation_setup() -> tuple[Path, FrontSteeringWalker, tuple[float, float, float]]:
    path = Path.from_waypoints(FIG_7_7_WAYPOINTS)
    start = path.evaluate(np.array([0.0]))
    return path, FrontSteeringWalker(), (float(start.x[0]), float(start.y[0]), float(start.theta[0]))


def _cooperation_run(behaviour: str, value: float, runs: int, seed: int, duration: float, label: str = "",
                     progress: Progress = NO_PROGRESS) -> Result:
    path, walker, pose = _cooperation_setup()
    return simulate_walkers(path, walker, SimulatedUser(path, SECTION_7_5_SPEED, cooperation_tester(behaviour, value)),
                            VariableStiffness(path, StiffnessParams(), front_distance=walker.geometry.front_distance),
                            np.tile(pose, (max(runs, 1), 1)), SimSettings(duration=duration), seed=seed,
                            info={"strategy": label or f"{behaviour} {value:g}"},
                            progress=progress.simulation(max(runs, 1)))


def cooperation_index_of(behaviour: str, value: float, seed: int = 0, duration: float = 40.0,
                         progress: Progress = NO_PROGRESS) -> float:
    """I_c (7.23) [A^-2] of one run of the tester ``cooperation_tester(behaviour, value)``
    (one walker-run reported to ``progress``)."""
    return float(_cooperation_run(behaviour, value, 1, seed, duration,
                                  progress=progress).per_walker[0]["cooperation_index_a2"])


def _fit_one(behaviour: str, target: float, bracket: tuple[float, float], seed: int, duration: float,
             rel_tol: float, max_iter: int) -> dict[str, Any]:
    """Bisection in log(value) on log I_c, which falls as the tester's imperfection grows."""
    evaluations: list[tuple[float, float]] = []

    def ic(value: float) -> float:
        out = cooperation_index_of(behaviour, value, seed, duration)
        evaluations.append((value, out))
        return out

    lo, hi = bracket
    ic_lo, ic_hi = ic(lo), ic(hi)
    fit: dict[str, Any] = {"target": target, "bracket": list(bracket), "evaluations": evaluations}
    if not ic_lo > target > ic_hi:
        fit.update(value=None, I_c=None, reached=False,
                   cause=f"no sign change: I_c = {ic_lo:.4g} at {lo:g} and {ic_hi:.4g} at {hi:g} for the target "
                         f"{target:g}")
        return fit
    for _ in range(max_iter):
        mid = math.sqrt(lo * hi)
        value = ic(mid)
        if abs(math.log(value / target)) <= math.log1p(rel_tol):
            break
        if value > target:
            lo, ic_lo = mid, value
        else:
            hi, ic_hi = mid, value
        if hi / lo - 1.0 < 1e-9:
            break
    best_value, best_ic = min(evaluations, key=lambda e: abs(math.log(e[1] / target)))
    reached = abs(math.log(best_ic / target)) <= math.log1p(rel_tol)
    fit.update(value=best_value, I_c=best_ic, reached=reached)
    if not reached:
        fit["cause"] = (f"I_c jumps from {ic_lo:.4g} at {lo:.9g} to {ic_hi:.4g} at {hi:.9g} across the target "
                        f"{target:g}: not reached within the tolerance")
    return fit


def fit_cooperation_testers(seed: int = 0, duration: float = 40.0, rel_tol: float = COOPERATION_FIT_TOLERANCE,
                            max_iter: int = 40, which: tuple[tuple[str, int], ...] | None = None,
                            report: bool = False) -> dict[str, list[dict[str, Any]]]:
    """Fit the testers of :data:`COOPERATION_TESTERS` to Table 7.1: per test (``which``:
    ``(behaviour, index 0-2)`` pairs, default all six) the torque or bias in
    :data:`COOPERATION_FIT_BRACKETS` whose I_c (7.23) matches the thesis's to ``rel_tol``
    (bisection in log(value) on log I_c; one 40 s run per evaluation, seed ``seed``).
    Returns, per behaviour, one dict per fitted test: ``target``, ``value`` (None if the
    bracket does not hold the target), ``I_c``, ``reached``, ``cause`` (when not) and every
    ``evaluations`` (value, I_c). ``report`` prints a line per test as it goes."""
    which = which or tuple((b, k) for b in TABLE_7_1 for k in range(3))
    out: dict[str, list[dict[str, Any]]] = {}
    for behaviour, k in which:
        fit = _fit_one(behaviour, TABLE_7_1[behaviour][k], COOPERATION_FIT_BRACKETS[behaviour], seed, duration,
                       rel_tol, max_iter)
        fit["test"] = k
        out.setdefault(behaviour, []).append(fit)
        if report:
            print(behaviour, k, fit["value"], fit["I_c"], fit["target"], fit["reached"], fit.get("cause", ""),
                  flush=True)
    return out


def cycloid_exponent(x: float) -> float:
    """Local exponent ``d ln kappa / d ln x`` of the cycloidal gain (7.16) at
    ``x = |e_theta| / Theta`` in (0, 1): 3 as x -> 0 (``kappa ~ (2 pi^2 / 3) x^3``)."""
    if x < 1e-3:  # the series, (2 pi^2/3) x^3 - (2 pi^4/15) x^5
        return 3.0 - 2.0 * (math.pi * x) ** 2 / 5.0
    y = 2.0 * math.pi * x
    return x * (1.0 - math.cos(y)) / (x - math.sin(y) / (2.0 * math.pi))


def biased_steady_state(bias: float, params: StiffnessParams | None = None, gain: float = 10.0,
                        front_distance: float = 0.6) -> dict[str, float]:
    """Steady state of the biased cooperative user on a straight (the docstring of
    :func:`cooperation_index`): ``phi = 0``, the column torques balance,
    ``gain (phi_d + bias) + kappa_p(e_theta) phi_d = 0``, and ``tan(phi_d) = -d kappa_theta
    e_theta`` (7.11). Returns ``e_theta`` [rad], ``phi_d`` [rad], ``kappa_p`` [N m/rad], the
    robot's torque ``u_tau`` [N m] and the local exponent ``d ln I_c / d ln bias`` of
    ``I_c ~ u_tau^-2``."""
    p = params or StiffnessParams()

    def state(b: float) -> tuple[float, float, float, float]:
        phi_d = -b
        for _ in range(200):  # contraction: kappa_p << gain
            e_theta = -math.tan(phi_d) / (front_distance * p.kappa_theta)
            x = min(abs(e_theta) / p.stiffness_theta, 1.0)
            kappa_p = p.kappa_p_max * (x - math.sin(2.0 * math.pi * x) / (2.0 * math.pi))
            phi_d = -gain * b / (gain + kappa_p)
        return e_theta, phi_d, kappa_p, kappa_p * abs(phi_d)

    e_theta, phi_d, kappa_p, u = state(bias)
    h = 1e-4
    slope = -2.0 * (math.log(state(bias * (1 + h))[3]) - math.log(state(bias * (1 - h))[3])) / (
        math.log1p(h) - math.log1p(-h))
    return {"e_theta": e_theta, "phi_d": phi_d, "kappa_p": kappa_p, "u_tau": u, "exponent": slope}


#: The table of ``cooperation-index``.
COOPERATION_INDEX_COLUMNS = ["behaviour", "test", "user", "i_c_a2", "thesis_i_c_a2", "relative_error",
                             "mean_abs_l_y_m", "mean_abs_e_theta_deg", "rigid_time_percent", "rigid_activations",
                             "completed"]


@register("cooperation-index", "Cooperation index (7.23) of cooperative and uncooperative users (Table 7.1)",
          "Table 7.1", default_runs=1, columns=COOPERATION_INDEX_COLUMNS)
def cooperation_index(runs: int, seed: int, duration: float = 40.0, progress: Progress = NO_PROGRESS
                      ) -> ExperimentResult:
    """§7.6.2, Table 7.1: variable stiffness with the §7.5 parameters on the path of Fig 7.7,
    the walker starting on the path, with the six fitted testers of
    :data:`COOPERATION_TESTERS` (three uncooperative: constant counter-clockwise torques;
    three cooperative: the -10 (phi - phi_d) user of §7.5 with a steering bias). I_c of
    (7.23) per run, integrated over the closest-point abscissa; the rows give the
    simulated and the thesis's I_c and the relative error, the summary both rows, the
    min-cooperative / max-uncooperative ratio (thesis 17.1) and what is not reproduced.

    Sensitivity of (7.16) near zero error (``sensitivity_7_16`` of the summary). With
    ``x = |e_theta| / Theta``, ``x - sin(2 pi x) / (2 pi) = (2 pi^2 / 3) x^3 - (2 pi^4 / 15)
    x^5 + ...``: both gains are cubic in the attitude error, ``kappa_p ~ kappa_p_bar
    (2 pi^2 / 3) (|e_theta| / Theta)^3``. A cooperative user with a bias ``b`` (aiming at
    ``phi_d + b``) settles, on a straight, at ``phi = 0`` with the column torques balanced,
    ``g (phi_d + b) + kappa_p phi_d = 0`` (``g`` = 10 N m/rad), so ``phi_d = -g b / (g +
    kappa_p) ~ -b``, and (7.11) with ``gamma = 0`` gives ``e_theta = tan(b) / (d kappa_theta)
    ~ b / (d kappa_theta)`` and ``e_phi ~ b``. The robot's torque (7.15) is then ``kappa_p
    |e_phi| ~ kappa_p_bar (2 pi^2 / 3) (b / (d kappa_theta Theta))^3 b``, of order ``b^4``;
    the currents are proportional to it, ``integral of i^2 ~ b^8`` and ``I_c ~ b^-8``
    (:data:`SENSITIVITY_EXPONENT`): halving the error multiplies I_c by 256, which is why
    a nearly ideal simulated user gives I_c of 1e5-1e11 A^-2. The local exponent
    :func:`biased_steady_state` of this steady state falls below 8 in magnitude as
    ``x`` grows (the cycloid's ``x^5`` term) and as ``kappa_p`` stops being small against
    ``g``; and at small ``b`` the steering error the friction of the column leaves while
    the wheels turn in the corners (``e0``, independent of ``b``: the torque is ``kappa_p(b)
    (b + e0)``) brings the exponent towards ``predicted + 2`` (-6 near zero; at ``b = 0``
    I_c stays finite, about 3e11 A^-2). The summary gives the log-log slopes measured
    between the runs of :data:`SENSITIVITY_BIASES` and the fitted cooperative testers
    against the predicted local exponents at their geometric midpoints, and whether they
    lie in that bracket. Checked (seed 0): from 0.05 to 0.1 to 0.2 rad the slope is -5.8,
    -6.8 with the default 0.2 N m Coulomb friction per wheel, -7.6, -7.8 with 0.05 N m and
    -7.93, -7.92 with 0.01 N m, against the predicted -7.99, -7.97 (the slow test
    ``test_sensitivity_without_friction`` repeats the last)."""
    path, walker, pose = _cooperation_setup()
    tol = COOPERATION_FIT_TOLERANCE
    rows, results = [], {}
    testers = sum(len(values) for values in COOPERATION_TESTERS.values())
    progress.expect(testers * max(runs, 1) + len(SENSITIVITY_BIASES))  # the sensitivity runs: one walker each
    for behaviour, values in COOPERATION_TESTERS.items():
        for k, value in enumerate(values, start=1):
            label = f"{behaviour} {k}"
            r = _cooperation_run(behaviour, value, runs, seed, duration, label, progress=progress)
            results[label] = r
            m = r.per_walker[0]
            thesis = TABLE_7_1[behaviour][k - 1]
            ic = float(m["cooperation_index_a2"])
            rows.append({"behaviour": behaviour, "test": f"test {len(rows) + 1}",
                         "user": (f"torque {value:.4f} N m" if behaviour == "uncooperative"
                                  else f"bias {math.degrees(value):.2f} deg"),
                         "i_c_a2": ic, "thesis_i_c_a2": thesis, "relative_error": ic / thesis - 1.0,
                         "mean_abs_l_y_m": m["mean_abs_lateral_error_m"],
                         "mean_abs_e_theta_deg": float(np.degrees(np.mean(np.abs(r.walker(0)["ctrl.e_theta"])))),
                         "rigid_time_percent": 100.0 * m["rigid_time_fraction"],
                         "rigid_activations": m["rigid_activations"], "completed": m["completed"]})
    unc_rows = [r for r in rows if r["behaviour"] == "uncooperative"]
    coop_rows = [r for r in rows if r["behaviour"] == "cooperative"]
    unc = [r["i_c_a2"] for r in unc_rows]
    coop = [r["i_c_a2"] for r in coop_rows]
    ratio = min(coop) / max(unc)
    thesis_ratio = min(TABLE_7_1["cooperative"]) / max(TABLE_7_1["uncooperative"])
    within = {b: [abs(r["relative_error"]) <= tol for r in rows if r["behaviour"] == b] for b in TABLE_7_1}

    # sensitivity of (7.16): the small biases and the fitted cooperative testers
    biases = [*SENSITIVITY_BIASES, *COOPERATION_TESTERS["cooperative"]]
    ics = [cooperation_index_of("cooperative", b, seed, duration, progress=progress) for b in SENSITIVITY_BIASES] + coop
    order = np.argsort(biases)
    b_sorted, ic_sorted = np.asarray(biases)[order], np.asarray(ics)[order]
    pairs = [(i, i + 1) for i in range(len(b_sorted) - 1) if b_sorted[i + 1] > b_sorted[i] * 1.05]
    d = walker.geometry.front_distance
    slopes = []
    for i, j in pairs:
        predicted = biased_steady_state(float(np.sqrt(b_sorted[i] * b_sorted[j])), front_distance=d)["exponent"]
        measured = float(np.log(ic_sorted[j] / ic_sorted[i]) / np.log(b_sorted[j] / b_sorted[i]))
        slopes.append({"bias_rad": [float(b_sorted[i]), float(b_sorted[j])], "measured": measured,
                       "predicted": predicted, "bracket": [predicted, predicted + 2.0],
                       "within_bracket": bool(predicted <= measured <= predicted + 2.0)})
    overall = float(np.polyfit(np.log(b_sorted), np.log(ic_sorted), 1)[0])
    sensitivity = {
        "predicted_exponent_small_error": SENSITIVITY_EXPONENT,
        "gain_near_zero": "kappa_p = kappa_p_bar (2 pi^2/3) (|e_theta|/Theta)^3 + O(|e_theta|^5)",
        "bias_rad": [float(b) for b in b_sorted], "I_c": [float(v) for v in ic_sorted],
        "local_slopes": slopes, "least_squares_slope": overall,
        "bracket": ("the torque is kappa_p(b) (b + e0), e0 the steering error the column's friction leaves "
                    "whatever the bias: the slope lies between the pure-bias exponent (predicted) and predicted + 2 "
                    "(e0 dominating)"),
        "all_within_bracket": bool(all(sl["within_bracket"] for sl in slopes)),
        "steady_state_e_theta_deg": [math.degrees(biased_steady_state(float(b), front_distance=d)["e_theta"])
                                     for b in b_sorted],
        "ideal_user": "I_c -> infinity as the bias -> 0 (finite in simulation: the column's friction)",
    }

    reproduced, not_reproduced = [], []
    for b, name in (("uncooperative", "torque"), ("cooperative", "bias")):
        ok = [r["test"] for r, w in zip([r for r in rows if r["behaviour"] == b], within[b], strict=True) if w]
        bad = [f"{r['test']} ({r['i_c_a2']:.4g} against {r['thesis_i_c_a2']:g})"
               for r, w in zip([r for r in rows if r["behaviour"] == b], within[b], strict=True) if not w]
        if ok:
            reproduced.append(f"{b} I_c of Table 7.1 within {100 * tol:g} % for {', '.join(ok)} with a fitted "
                              f"{name} (COOPERATION_TESTERS)")
        if bad:
            cause = (f"a constant torque cannot reach it: I_c falls from {UNCOOPERATIVE_GAP[1]:g} to "
                     f"{UNCOOPERATIVE_GAP[2]:g} A^-2 and below at {UNCOOPERATIVE_GAP[0]:g} N m, where the rigid phases "
                     "multiply from 2 to 12 (the thesis value is inside the gap; UNCOOPERATIVE_GAP)"
                     if b == "uncooperative" else "the fit did not reach it (fit_cooperation_testers)")
            not_reproduced.append(f"{b} I_c not within {100 * tol:g} % for {', '.join(bad)}: {cause}")
    unc_rigid = [r["rigid_activations"] for r in unc_rows]
    if max(unc_rigid[:2]) > 0 or unc_rows[2]["rigid_time_percent"] > 5.0:
        not_reproduced.append(
            "the uncooperative testers reach currents like the thesis's only with the rigid velocity-tracking "
            f"mode: {unc_rigid} activations, {[round(r['rigid_time_percent'], 1) for r in unc_rows]} % of the time, "
            "whereas in the thesis q stays 0 in tests 1-2 and is 'rarely' 1 in test 3")
    if not all(r["completed"] for r in coop_rows):
        not_reproduced.append("a fitted cooperative tester ends the path farther than the goal tolerance from it")
    if any(r["rigid_activations"] for r in coop_rows):
        not_reproduced.append("a fitted cooperative tester triggers the rigid mode, never used by the thesis's")
    coop_e = [round(r["mean_abs_e_theta_deg"], 1) for r in coop_rows]
    unc_e = [round(r["mean_abs_e_theta_deg"], 1) for r in unc_rows]
    note = (f"the thesis's cooperative currents take a large bias of the simulated cooperative user, "
            f"{[round(math.degrees(v), 1) for v in COOPERATION_TESTERS['cooperative']]} deg, which leaves it "
            f"{[round(r['mean_abs_l_y_m'], 2) for r in coop_rows]} m from the path on average with a mean |e_theta| "
            f"of {coop_e} deg (uncooperative: {unc_e} deg); the thesis gives no distances (Figs 7.15-7.16 are "
            "lost) but says the cooperative attitude errors are 'considerably smaller'. The model's currents are "
            "those of (7.15) alone (no drive losses, no measurement noise), and the tester's imperfection is one "
            "constant bias: with (7.16) cubic near zero, the currents of a person who is off by a little more or "
            "less change I_c by the 8th power (sensitivity_7_16). The uncooperative testers stay "
            f"{[round(r['mean_abs_l_y_m'], 2) for r in unc_rows]} m from the path on average; 'completed' "
            f"{[bool(r['completed']) for r in unc_rows]} says whether they cross its end within the goal tolerance")
    summary = {
        "uncooperative_I_c": unc, "cooperative_I_c": coop,
        "thesis_table_7_1": {k: list(v) for k, v in TABLE_7_1.items()},
        "relative_error": {b: [r["relative_error"] for r in rows if r["behaviour"] == b] for b in TABLE_7_1},
        "fit_tolerance": tol, "within_fit_tolerance": within,
        "min_cooperative_over_max_uncooperative": ratio, "thesis_ratio": thesis_ratio,
        "ratio_relative_error": ratio / thesis_ratio - 1.0,
        "cooperative_at_least_ten_times": bool(ratio >= 10.0),
        "fitted_testers": {"uncooperative_torque_nm": list(COOPERATION_TESTERS["uncooperative"]),
                           "cooperative_bias_rad": list(COOPERATION_TESTERS["cooperative"]),
                           "cooperative_bias_deg": [math.degrees(v) for v in COOPERATION_TESTERS["cooperative"]],
                           "fit": "fit_cooperation_testers(seed=0), duration 40 s; the testers are deterministic"},
        "sensitivity_7_16": sensitivity,
        "cooperative_attitude_error_smaller": bool(max(coop_e) < min(unc_e)),
        "reproduced": reproduced, "not_reproduced": not_reproduced, "note": note,
        "seed": seed, "duration_s": duration,
    }
    examples = {"uncooperative": results["uncooperative 3"], "cooperative": results["cooperative 1"]}

    def currents():  # Figs 7.14 and 7.17
        from ..viz.steering import plot_currents
        return plot_currents({n: r.walker(0) for n, r in examples.items()})

    def trajectories():
        from ..viz.experiments import plot_overlaid_trajectories
        return plot_overlaid_trajectories(path, {n: r.walker(0) for n, r in results.items()}, start=pose)

    return ExperimentResult("cooperation-index", "Cooperation index of cooperative and uncooperative users", rows,
                            COOPERATION_INDEX_COLUMNS, summary, {"currents": currents, "trajectories": trajectories})
