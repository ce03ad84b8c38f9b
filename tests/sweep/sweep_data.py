"""Data of the sweep tests (a module of its own: every test folder has a ``conftest``,
so ``from conftest import ...`` can find another folder's under xdist)."""

from pathlib import Path

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

#: A tiny sweep: 2 strategies x 2 thresholds x 2 populations x 2 seeds = 16 runs of 0.5 s.
TINY = """
seeds = [0, 1]
metrics = ["mean_abs_lateral_error_m", "brake_time_fraction"]
[grid]
"sim.duration_s" = [0.5]
"controller.theta_q1_deg" = [20.0]
"controller.strategy" = ["braking", "braking_haptic"]
"controller.theta_q2_deg" = [40.0, 50.0]
[populations.drifting]
user = { model = "drift" }
[populations.straight]
user = { model = "straight" }
"""
