"""``Result.to_frame()``: the log in long format, one row per logged step and walker
(issue 18 item 3), checked value for value against ``result.log``."""

import sys

import numpy as np
import pandas as pd
import pytest

from sharewalk.geometry.path import Path
from sharewalk.sim.result import Result


def hand_made(rows=4, walkers=3):
    """A result whose log is known: every column a distinct pattern, NaN and float32 included."""
    t = np.tile(np.arange(rows)[:, None] * 0.007, (1, walkers))
    x = np.arange(rows * walkers, dtype=float).reshape(rows, walkers)
    log = {"t": t, "x": x, "y": -x, "ctrl.q": (x % 2 == 0).astype(float), "act.brake": np.full((rows, walkers), np.nan),
           "active": np.ones((rows, walkers)), "e_theta": x.astype(np.float32) / 10}
    return Result(log=log, metrics={}, per_walker=[{}] * walkers, path=Path.from_waypoints([(0, 0), (5, 0)]))


def check_frame(result):
    frame = result.to_frame()
    rows, walkers = result.log["t"].shape
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == ["row", "walker", *result.log]
    assert len(frame) == rows * walkers
    np.testing.assert_array_equal(frame["row"], np.repeat(np.arange(rows), walkers))
    np.testing.assert_array_equal(frame["walker"], np.tile(np.arange(walkers), rows))
    for name, values in result.log.items():
        assert frame[name].dtype == values.dtype, name
        np.testing.assert_array_equal(frame[name].to_numpy(), values.reshape(-1), err_msg=name)
    k, i = rows // 2, walkers - 1  # a cell, by its row and walker
    cell = frame[(frame["row"] == k) & (frame["walker"] == i)]
    assert len(cell) == 1 and cell["x"].item() == result.log["x"][k, i]
    return frame


def test_long_format_matches_the_log():
    frame = check_frame(hand_made())
    assert frame["act.brake"].isna().all()


def test_a_run_without_a_log_says_so():
    r = Result(log={}, metrics={}, per_walker=[{}], path=Path.from_waypoints([(0, 0), (5, 0)]))
    with pytest.raises(ValueError, match="keep_log=False"):
        r.to_frame()


def test_without_pandas_the_error_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas fails
    with pytest.raises(ImportError, match=r'pip install "sharewalk\[data\]"'):
        hand_made().to_frame()


@pytest.mark.slow
def test_a_simulated_run():
    from sharewalk.control.laws import AttitudeLaw, AttitudeLawParams
    from sharewalk.models.walkers import UnicycleWalker
    from sharewalk.sim.loop import SimSettings, simulate_walkers
    from sharewalk.users.speed import ConstantSpeed
    from sharewalk.users.steering import DriftSteering
    from sharewalk.users.user import SimulatedUser

    path = Path.from_waypoints([(0, 0), (4, 1), (8, 0)])
    r = simulate_walkers(path, UnicycleWalker(), SimulatedUser(path, ConstantSpeed(mean=0.8), DriftSteering()),
                         AttitudeLaw(path, AttitudeLawParams()), np.tile([0.0, 0.3, 0.0], (3, 1)),
                         SimSettings(duration=2.0), seed=1)
    frame = check_frame(r)
    assert any(c.startswith("ctrl.") for c in frame.columns)


@pytest.mark.slow
def test_a_group_run():
    from sharewalk.experiments.chapter9 import run_group

    r = run_group([[8.0, 0.0]], [[0.0, 0.0, 0.0], [0.0, 1.0, 0.3], [-1.0, -1.0, 0.0]], ["cooperative"] * 3, 1.5,
                  map_name=None, dt=0.05)
    frame = check_frame(r)
    assert frame["walker"].max() == 2 and "ctrl.force_x" in frame.columns
