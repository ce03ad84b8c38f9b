"""A group of three walkers guided together by the social force controller (thesis chapter 9).

The walkers cross the department map of Fig 8.5 along a route of waypoints; the
controller of each walker gives the authority to its user, to the robot (steering) or to
the brakes, by the automaton of §9.6.
"""

import numpy as np

from sharewalk.group import GroupSimSettings, GroupUsers, ObstacleField, SocialForceController, simulate_group
from sharewalk.planning import load_bundled_map

department = load_bundled_map("department")
route = [[9.8, 7.3], [9.8, 4.2], [6.5, 2.8], [3.8, 4.2], [3.8, 7.3], [1.2, 7.3]]  # waypoints [m]
controller = SocialForceController(route, group_size=3, field=ObstacleField.from_map(department))
users = GroupUsers(["cooperative"] * 3, speeds=1.0)  # or "uncooperative": omega = 0 (§9.8)
poses = [[27.5, 7.3, np.pi], [28.5, 6.7, np.pi], [28.5, 7.9, np.pi]]  # x [m], y [m], theta [rad]

result = simulate_group(controller, users, poses, GroupSimSettings(duration=15.0))

m = result.metrics
print("walkers:", result.batch)
print("collisions:", m["collisions"])
print("mode fractions:", {mode: round(float(f), 2) for mode, f in m["mode_fractions"].items()})
print(f"largest group spread: {m['max_group_spread_m']:.2f} m")
assert m["collisions"] == 0
