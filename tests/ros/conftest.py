"""Runs shared by the tests of sharewalk.ros: written once per session through the CLI."""

import json

import numpy as np
import pytest

from sharewalk.cli import main

#: The braking and haptic guidance of chapter 5 on the braked walker, with the 100 ms
#: actuation delay of §5.3.2: brakes (delayed), bracelets (their own lag), hybrid states.
BRAKED = """
[sim]
dt_s = 0.007
duration_s = 3.0
seed = 1
actuation_delay_s = 0.1
[path]
waypoints = [[0, 0], [4, 1], [8, 0], [12, 2]]
[vehicle]
model = "braked"
pose = [0.0, 0.3, 5.0]
[user]
model = "drift"
[user.speed]
profile = "constant"
mean_mps = 0.8
[controller]
strategy = "braking_haptic"
[map]
obstacles = [[[2, 2], [3, 2], [3, 3], [2, 3]]]
"""

#: Path following on the unicycle with dead-reckoning localization, two walkers; the start
#: heading 365 deg (> 180 deg: its quaternion gives 5 deg, the log 365 deg).
ESTIMATED = """
[sim]
dt_s = 0.007
duration_s = 1.0
seed = 5
batch = 2
[path]
waypoints = [[0, 0], [4, 1], [8, 0]]
[vehicle]
model = "unicycle"
pose = [0.0, 0.3, 365.0]
[user]
model = "drift"
[user.speed]
profile = "constant"
mean_mps = 0.8
[controller]
strategy = "path_following"
[localization]
model = "odometry"
"""


def _run(folder, text, name, fmt):
    folder.mkdir(parents=True, exist_ok=True)
    scenario = folder / f"{name}.toml"
    scenario.write_text(text)
    out = folder / name
    assert main(["run", str(scenario), "--out", str(out), "--json", "--export", fmt]) == 0
    with np.load(out / "log.npz") as data:
        log = {k: data[k] for k in data.files}
    metrics = json.loads((out / "metrics.json").read_text())
    return scenario, out, log, metrics


@pytest.fixture(scope="session")
def braked_run(tmp_path_factory):
    """(scenario file, run folder with run.mcap, log, metrics) of :data:`BRAKED`."""
    return _run(tmp_path_factory.mktemp("braked"), BRAKED, "braked", "mcap")


@pytest.fixture(scope="session")
def estimated_run(tmp_path_factory):
    """(scenario file, run folder with run_bag/, log, metrics) of :data:`ESTIMATED`,
    through the Python API (no figures)."""
    from sharewalk.io.outputs import write_outputs
    from sharewalk.ros.export import export_run
    from sharewalk.sim.scenario import load_scenario, simulate

    folder = tmp_path_factory.mktemp("estimated")
    scenario = folder / "estimated.toml"
    scenario.write_text(ESTIMATED)
    parsed = load_scenario(scenario)
    result = simulate(parsed)
    out = folder / "estimated"
    write_outputs(out, {parsed.strategy: result}, figures=False)
    assert export_run(out, "rosbag2", result=result, scenario=parsed) == out / "run_bag"
    return scenario, out, result.log, result.metrics
