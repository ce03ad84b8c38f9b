"""Snapshot the metrics of every example scenario and every experiment at reduced size.

    python tools/metrics_snapshot.py OUT.json            # write a snapshot
    python tools/metrics_snapshot.py OUT.json --compare BEFORE.json [--tol 1e-12]
    python tools/metrics_snapshot.py OUT.json --compare BEFORE.json --renamed-columns  # BEFORE from before issue 18

Used to check that a refactor or a speed-up leaves results unchanged: take a snapshot
before, one after, and compare (exit 1 and a list of differences if any differ by more
than ``--tol``, relative to the larger magnitude).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Issue 18: the experiments' old column names and their new snake_case ones with the unit last
#: (``--renamed-columns`` reads a snapshot taken before the rename with the new names).
RENAMED_COLUMNS = {
    'I_c [A^-2]': 'i_c_a2',
    'NEES': 'nees',
    'V_dot mean': 'v_dot_mean',
    'V_dot std': 'v_dot_std',
    'avoidance starts at x [m]': 'avoidance_start_x_m',
    'backwards after restart [m]': 'backwards_after_restart_m',
    'behind (w1, w2)': 'behind_w1_w2',
    'bracelets active [%]': 'bracelets_active_percent',
    'bracelets active [%] std': 'bracelets_active_std_percent',
    'bracelets interventions': 'bracelets_interventions',
    'bracelets interventions std': 'bracelets_interventions_std',
    'brakes active [%]': 'brakes_active_percent',
    'brakes active [%] std': 'brakes_active_std_percent',
    'brakes interventions': 'brakes_interventions',
    'brakes interventions std': 'brakes_interventions_std',
    'braking [%]': 'braking_percent',
    'braking actions': 'braking_actions',
    'braking actions std': 'braking_actions_std',
    'braking episodes': 'braking_episodes',
    'braking time [s]': 'braking_time_s',
    'braking time [s] std': 'braking_time_std_s',
    'collision rate': 'collision_rate',
    'compensation [s]': 'compensation_s',
    'completed [%]': 'completed_percent',
    'contact pairs (every step)': 'contact_pairs_every_step',
    'contacts: person behind [%]': 'contacts_person_behind_percent',
    'contacts: walker stopped [%]': 'contacts_walker_stopped_percent',
    'delay [s]': 'delay_s',
    'distance to centroid then [m]': 'distance_to_centroid_then_m',
    'distance to obstacle then [m]': 'distance_to_obstacle_then_m',
    'driven while standing [m]': 'driven_while_standing_m',
    'e_hat [deg]': 'e_hat_deg',
    'e_theta true [deg]': 'e_theta_true_deg',
    'end kappa_p': 'end_kappa_p',
    'end |e_theta| [deg]': 'end_abs_e_theta_deg',
    'end |l_y| [m]': 'end_abs_l_y_m',
    'end |l_y| std [m]': 'end_l_y_std_m',
    'extra |l_y| after restart [m]': 'extra_abs_l_y_after_restart_m',
    'from s [m]': 'from_s_m',
    'goal reached': 'goal_reached',
    'group time to goal [s]': 'group_time_to_goal_s',
    'initial distance to centroid [m]': 'initial_distance_to_centroid_m',
    'l_o [m]': 'l_o_m',
    'l_y at the stop [m]': 'l_y_at_stop_m',
    'limit cycles': 'limit_cycles',
    'max V after hand-over': 'max_v_after_handover',
    'max group spread [m]': 'max_group_spread_m',
    'max lateral deviation [m]': 'max_lateral_deviation_m',
    'max path error q1 [m]': 'max_path_error_q1_m',
    'max path error q3 [m]': 'max_path_error_q3_m',
    'max position error [m]': 'max_position_error_m',
    'max speed while farther than d2 [m/s]': 'max_speed_farther_than_d2_mps',
    'max steady |l_y| [m]': 'max_steady_abs_l_y_m',
    'max |e_theta| after restart [deg]': 'max_abs_e_theta_after_restart_deg',
    'max |l_y| after restart [m]': 'max_abs_l_y_after_restart_m',
    'max |l| [m]': 'max_abs_l_m',
    'max |l| [m] std': 'max_abs_l_std_m',
    'max |phi_ref| in the stop [deg]': 'max_abs_phi_ref_in_stop_deg',
    'max |phi| [deg]': 'max_abs_phi_deg',
    'max |phi| in the stop [deg]': 'max_abs_phi_in_stop_deg',
    'mean braking time [s]': 'mean_braking_time_s',
    'mean braking time [s] std': 'mean_braking_time_std_s',
    'mean distance to path [m]': 'mean_distance_to_path_m',
    'mean kappa_p': 'mean_kappa_p',
    'mean position error [m]': 'mean_position_error_m',
    'mean sigma_xy [m]': 'mean_sigma_xy_m',
    'mean speed ratio': 'mean_speed_ratio',
    'mean speed ratio std': 'mean_speed_ratio_std',
    'mean speed while farther than d2 [m/s]': 'mean_speed_farther_than_d2_mps',
    'mean |e_theta| [deg]': 'mean_abs_e_theta_deg',
    'mean |e_theta| [deg] std': 'mean_abs_e_theta_std_deg',
    'mean |l_y| [m]': 'mean_abs_l_y_m',
    'mean |l_y| [m] std': 'mean_abs_l_y_std_m',
    'mean |l_y| after restart [m]': 'mean_abs_l_y_after_restart_m',
    'mean |l| [m]': 'mean_abs_l_m',
    'mean |l| [m] std': 'mean_abs_l_std_m',
    'median max path error [m]': 'median_max_path_error_m',
    'median |e_theta| [deg]': 'median_abs_e_theta_deg',
    'min clearance [m]': 'min_clearance_m',
    'min distance [m]': 'min_distance_m',
    'min distance after x = 0 [m]': 'min_distance_after_x0_m',
    'min distance median [m]': 'min_distance_median_m',
    'min distance min [m]': 'min_distance_min_m',
    'min distance p10 [m]': 'min_distance_p10_m',
    'min distance to people [m]': 'min_distance_to_people_m',
    'min walker distance [m]': 'min_walker_distance_m',
    'mode 1-3 entries': 'mode_1_3_entries',
    'passed behind fraction': 'passed_behind_fraction',
    'pedestrian collisions': 'pedestrian_collisions',
    'per-run median |e_theta| mean [deg]': 'per_run_median_abs_e_theta_mean_deg',
    'per-run median |e_theta| std [deg]': 'per_run_median_abs_e_theta_std_deg',
    'progress [m]': 'progress_m',
    'reading period [s]': 'reading_period_s',
    'readings per run': 'readings_per_run',
    'relative error': 'relative_error',
    'rigid activations': 'rigid_activations',
    'rigid time [%]': 'rigid_time_percent',
    'robot [%]': 'robot_percent',
    'robot in control [%]': 'robot_in_control_percent',
    'robot in control [%] std': 'robot_in_control_std_percent',
    'robot leads [%]': 'robot_leads_percent',
    'robot windows': 'robot_windows',
    'robot windows std': 'robot_windows_std',
    'runs with contact [%]': 'runs_with_contact_percent',
    'sigma_theta [deg]': 'sigma_theta_deg',
    'sigma_xy [m]': 'sigma_xy_m',
    'starts moving [s]': 'starts_moving_s',
    'std |l_y| [m]': 'std_abs_l_y_m',
    'steady |e_theta| [deg]': 'steady_abs_e_theta_deg',
    'steady |l_y| [m]': 'steady_abs_l_y_m',
    'steady |l_y| std': 'steady_abs_l_y_std_m',
    't [s]': 't_s',
    't stop [s]': 't_stop_s',
    'take-overs per run': 'takeovers_per_run',
    'thesis I_c [A^-2]': 'thesis_i_c_a2',
    'thesis actions': 'thesis_braking_actions',
    'thesis mean [s]': 'thesis_mean_braking_time_s',
    'thesis time [s]': 'thesis_braking_time_s',
    'theta_q2 [deg]': 'theta_q2_deg',
    'time farther than d2 [s]': 'time_farther_than_d2_s',
    'time per run [s]': 'time_per_run_s',
    'time to goal [s]': 'time_to_goal_s',
    'time to goal median [s]': 'time_to_goal_median_s',
    'time to goal p90 [s]': 'time_to_goal_p90_s',
    'to s [m]': 'to_s_m',
    'user [%]': 'user_percent',
    'v [m/s]': 'v_mps',
    'v_user estimate rmse [m/s]': 'v_user_estimate_rmse_mps',
    'v_user estimate rmse [m/s] std': 'v_user_estimate_rmse_std_mps',
    'walker 1 passes': 'walker_1_passes',
    'walker 2 passes': 'walker_2_passes',
    'walker collisions': 'walker_collisions',
    'worst measured wheel ratio': 'worst_measured_wheel_ratio',
    'worst settled wheel ratio': 'worst_settled_wheel_ratio',
    'worst wheel speed ratio': 'worst_wheel_speed_ratio',
    '|e_hat| at hand-back [deg]': 'abs_e_hat_at_handback_deg',
    '|e_hat| at take-over [deg]': 'abs_e_hat_at_takeover_deg',
    '|e_theta| at hand-back [deg]': 'abs_e_theta_at_handback_deg',
    '|e_theta| at take-over [deg]': 'abs_e_theta_at_takeover_deg',
    '|e_theta| q1 [deg]': 'abs_e_theta_q1_deg',
    '|e_theta| q3 [deg]': 'abs_e_theta_q3_deg',
}


def snapshot(experiments: bool) -> dict:
    import sharewalk
    from sharewalk.experiments import EXPERIMENTS
    from sharewalk.io.outputs import json_ready

    out: dict = {"scenarios": {}, "experiments": {}}
    for f in sorted((ROOT / "scenarios").glob("*.toml")):
        sc = sharewalk.load_scenario(f)
        out["scenarios"][f.stem] = json_ready(sharewalk.simulate(sc).metrics)
        print("scenario", f.stem, file=sys.stderr)
    if experiments:
        for name, exp in EXPERIMENTS.items():
            res = exp.run(runs=1, seed=0)
            summary = {k: v for k, v in res.summary.items() if k != "wall_time_s"}
            out["experiments"][name] = json_ready({"rows": res.rows, "summary": summary})
            print("experiment", name, file=sys.stderr)
    return out


def renamed(value):
    """``value`` with every dict key of :data:`RENAMED_COLUMNS` renamed (a snapshot's rows and the
    summary tables keyed by column, such as Table 5.3's)."""
    if isinstance(value, dict):
        return {RENAMED_COLUMNS.get(k, k): renamed(v) for k, v in value.items()}
    if isinstance(value, list):
        return [renamed(v) for v in value]
    return value


def differences(a, b, tol: float, where: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in {'after' if k not in a else 'before'}")
            else:
                out += differences(a[k], b[k], tol, f"{where}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True)) for d in differences(x, y, tol, f"{where}[{i}]")]
    if isinstance(a, float) or isinstance(b, float):
        if a is None or b is None:
            return [] if a is b else [f"{where}: {a!r} != {b!r}"]
        x, y = float(a), float(b)
        if math.isnan(x) and math.isnan(y):
            return []
        if abs(x - y) > tol * max(1.0, abs(x), abs(y)):
            return [f"{where}: {x!r} != {y!r}"]
        return []
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--compare", default=None)
    ap.add_argument("--tol", type=float, default=1e-12)
    ap.add_argument("--no-experiments", action="store_true")
    ap.add_argument("--renamed-columns", action="store_true",
                    help="BEFORE was taken before issue 18: read its experiment columns with the new names")
    args = ap.parse_args()
    snap = snapshot(not args.no_experiments)
    Path(args.out).write_text(json.dumps(snap, indent=1, sort_keys=True) + "\n")
    if args.compare:
        before = json.loads(Path(args.compare).read_text())
        if args.renamed_columns:
            before["experiments"] = renamed(before.get("experiments", {}))
        diffs = differences(before, snap, args.tol)
        for d in diffs:
            print(d)
        print(f"{len(diffs)} differences (tol {args.tol:g})")
        return 1 if diffs else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
