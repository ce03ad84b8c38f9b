"""Small closed-loop drivers shared by the tests (no simulator involved), and a TOML writer."""

import json
import math

import numpy as np

from sharewalk.control import Observation
from sharewalk.models import unicycle_step


def closed_loop(law, path, pose, v_of_t, t_end, dt=0.007, state=None):
    """Integrate the unicycle under ``law`` with the user's speed ``v_of_t``.

    Returns a dict of (T,) arrays: t, x, y, theta, v, omega and the law's signals.
    """
    x, y, th = (np.array([float(c)]) for c in pose)
    obs = Observation(0.0, x, y, th, np.array([v_of_t(0.0)]), np.zeros(1))
    state = law.init(1, obs) if state is None else state
    rows = []
    for k in range(int(round(t_end / dt))):
        t = k * dt
        v = np.array([v_of_t(t)])
        obs = Observation(t, x, y, th, v, np.zeros(1))
        state, cmd = law.step(state, obs, dt)
        row = {"t": t, "x": x[0], "y": y[0], "theta": th[0], "v": v[0], "omega": cmd.omega[0]}
        row.update({k2: float(v2[0]) for k2, v2 in cmd.signals.items()})
        rows.append(row)
        x, y, th = unicycle_step(x, y, th, v, cmd.omega, dt)
    out = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    out["final"] = (x, y, th, state)
    return out


def toml_value(v) -> str:
    """A TOML value for a Python bool, number (NaN and infinity too), string, list or dict."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, (int, str)):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(d: dict, prefix: str = "") -> str:
    """A scenario dict as TOML text: scalars first, then one table per nested dict."""
    out = "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in d.items() if not isinstance(v, dict))
    for k, v in d.items():
        if isinstance(v, dict):
            out += f"\n[{prefix}{json.dumps(k)}]\n" + to_toml(v, f"{prefix}{json.dumps(k)}.")
    return out


def run_speed(profile, t_end, dt=0.007, batch=1):
    """The speeds ``(steps, batch)`` of a speed profile stepped from t = 0 to ``t_end``, and
    its last state."""
    state = profile.init(batch)
    out = []
    for k in range(int(round(t_end / dt))):
        state, v = profile.step(state, k * dt, dt, batch)
        out.append(v.copy())
    return np.array(out), state


def clearance_lists():
    """Hypothesis strategy: clearance profiles [m] of 2-30 samples, finite or infinite (open
    space), for the property tests of the adaptive thresholds."""
    from hypothesis import strategies as st

    return st.lists(st.one_of(st.floats(min_value=0.0, max_value=20.0), st.just(math.inf)), min_size=2, max_size=30)


def assert_adaptive_refused_without_obstacles(data):
    """A scenario (as a dict with a ``[map]``) asking for adaptive thresholds is refused,
    naming ``controller.adaptive_thresholds``, once its map is replaced by bare waypoints."""
    import pytest

    from sharewalk.sim.scenario import ScenarioError, parse_scenario

    del data["map"]
    data["path"] = {"waypoints": [[0.0, 0.0], [5.0, 0.0]]}
    data["vehicle"]["pose"] = [0.0, 0.0, 0.0]
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    assert any(k == "controller.adaptive_thresholds" for k, _ in info.value.problems)


#: A small unicycle scenario (two drifting walkers, 3 s on a gentle curve) with its
#: ``[localization]`` section left to fill in: ``SMALL_SCENARIO.format(localization=...)``.
SMALL_SCENARIO = """
[sim]
duration_s = 3.0
seed = 2
batch = 2
[path]
waypoints = [[0, 0], [4, 0.5], [8, 0]]
[vehicle]
model = "unicycle"
pose = [0.0, 0.2, 0.0]
[user]
model = "drift"
[controller]
strategy = "path_following"
{localization}
"""


def pedestrian_data():
    """The shared pedestrian recordings (not committed): ``$SHAREWALK_PEDESTRIANS``, else
    ``../shared/data/pedestrians`` beside the checkout, else ``/work/shared/data/pedestrians``
    (a clone elsewhere, as CI's, still finds them); the first that exists, else the last."""
    import os
    from pathlib import Path

    candidates = [os.environ.get("SHAREWALK_PEDESTRIANS", ""),
                  str(Path(__file__).resolve().parents[2] / "shared/data/pedestrians"),
                  "/work/shared/data/pedestrians"]
    found = [Path(c) for c in candidates if c and Path(c).is_dir()]
    return found[0] if found else Path(candidates[-1])
