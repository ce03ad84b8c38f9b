"""Simulate a scenario from Python and read its metrics.

The scenario is the table a TOML file holds (here a dict, so the script needs no file):
the same keys, units and defaults as `sharewalk run` reads. Run it with
`python docs/tutorials/simulate_scenario.py`; it writes `trajectory.png` in the current folder.
"""

import sharewalk

scenario_table = {
    "sim": {"duration_s": 20.0, "seed": 3, "batch": 20},  # 20 simulated users at once
    "path": {"waypoints": [[0, 0], [4, 1], [8, 0], [12, 2]]},  # a G1 clothoid spline through them
    "vehicle": {"model": "unicycle", "pose": [0.0, 0.5, 10.0]},  # x [m], y [m], theta [deg]
    "user": {"model": "drift", "speed": {"profile": "oscillating", "mean_mps": 1.0, "amplitude_mps": 0.3}},
    "controller": {"strategy": "path_following", "law": "attitude", "kappa": 4.0},  # law (6.2)
}

# The same users without guidance: a plain rollator.
alone_table = {**scenario_table, "controller": {"strategy": "none"}}

guided = sharewalk.simulate(sharewalk.parse_scenario(scenario_table, source="guided"))
alone = sharewalk.simulate(sharewalk.parse_scenario(alone_table, source="alone"))

for name, result in (("guided", guided), ("alone", alone)):
    m = result.metrics
    print(f"{name:>6}: completed {m['completed']:.2f}, mean |l_y| {m['mean_abs_lateral_error_m']:.3f} m, "
          f"robot authority {m['robot_authority_fraction']:.2f}")

# The per-step log: (T, B) arrays by column, e.g. the lateral error l_y of the Frenet frame.
print("log columns include l_y:", "l_y" in guided.log, "shape", guided.log["l_y"].shape)

assert guided.metrics["mean_abs_lateral_error_m"] < alone.metrics["mean_abs_lateral_error_m"]

figure = guided.plot("trajectory")  # a matplotlib Figure
figure.savefig("trajectory.png", dpi=60)
print("wrote trajectory.png")
