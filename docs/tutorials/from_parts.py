"""Build a controller, a walker and a user from parts, and simulate 100 users at once.

The simulated-passivity strategy of thesis chapter 6 on the differential-drive walker:
its motors steer the walker towards the path but never pull the user (the wheels never
turn faster than the user's pace). Each of the 100 walkers has its own seeded noise.
"""

import numpy as np

from sharewalk.control import PassivityParams, SimulatedPassivity
from sharewalk.geometry import Path
from sharewalk.models import DiffDriveWalker
from sharewalk.sim import SimSettings, simulate_walkers
from sharewalk.users import ConstantSpeed, DriftSteering, SimulatedUser

path = Path.from_waypoints([(0, 0), (8, 2), (16, -2), (24, 0)])  # a clothoid spline
walker = DiffDriveWalker()  # motor lag 80 ms, encoder noise 6.3 mm/s
controller = SimulatedPassivity(path, PassivityParams(), walker.geometry)  # every controller: (path, params, geometry)
user = SimulatedUser(path, ConstantSpeed(mean=0.9), DriftSteering(bias=0.3))  # a user drifting off the path

batch = 100
poses = np.tile([0.0, 1.0, 0.5], (batch, 1))  # x [m], y [m], theta [rad] of every walker
result = simulate_walkers(path, walker, user, controller, poses, SimSettings(duration=12.0), seed=1)

print("walkers simulated:", result.batch)
print(f"mean |l_y|: {result.metrics['mean_abs_lateral_error_m']:.3f} m")
ratio = result.metrics["max_wheel_speed_ratio"]
print(f"max wheel speed ratio: {ratio:.6f}")  # 1.0 (to rounding): never above the user's pace
assert ratio <= 1.0 + 1e-6, ratio

# Per-walker metrics: one row per simulated user.
errors = np.array([w["mean_abs_lateral_error_m"] for w in result.per_walker])
print(f"per-walker mean |l_y|: from {errors.min():.3f} to {errors.max():.3f} m over {len(errors)} users")
