"""Fixtures of the sweep tests: small sweep files next to a copy-free scenario path."""

import textwrap
from pathlib import Path

import pytest

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.fixture
def write_sweep(tmp_path):
    """``write_sweep(body, name="sweep.toml")``: a sweep file in ``tmp_path`` whose
    ``scenario`` is the braking scenario of §5.3.2 (``scenario = ...`` is prepended
    unless the body sets it)."""

    def write(body: str, name: str = "sweep.toml") -> Path:
        body = textwrap.dedent(body)
        if "scenario =" not in body:
            body = f'scenario = "{SCENARIOS / "braking_section_5_3_2.toml"}"\n' + body
        path = tmp_path / name
        path.write_text(body, encoding="utf-8")
        return path

    return write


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


@pytest.fixture
def tiny(write_sweep):
    """The path of the :data:`TINY` sweep file."""
    return write_sweep(TINY)
