"""The ``reactive-replanning`` experiment (§3.3, issue 21 item 3) at reduced size: one
walker per strategy of chapters 5-7 crossing the recordings, re-planning off and with
either predictor. The runs need the shared pedestrian recordings (skipped without)."""

import math

import numpy as np
import pytest

from helpers import pedestrian_data
from sharewalk.experiments import EXPERIMENTS
from sharewalk.experiments.base import build_options
from sharewalk.experiments.chapter9_people import RECORDINGS, ReplayOptions
from sharewalk.experiments.replanning import COLUMNS, MODES, STRATEGIES, reactive_replanning, window_starts
from sharewalk.planning.reactive import ReplanningParams

DATA = pedestrian_data()
HAVE_DATA = all((DATA / rel).is_file() for rel in RECORDINGS.values())
needs_data = pytest.mark.skipif(not HAVE_DATA, reason=f"the shared pedestrian recordings are missing ({DATA})")
#: Reduced size: 20 s windows (the 14 m crossing takes about 18 s without detours).
SHORT = ReplayOptions(data_dir=str(DATA), duration=20.0)


def test_registered_with_options():
    exp = EXPERIMENTS["reactive-replanning"]
    assert list(exp.columns) == COLUMNS
    defaults = exp.defaults()
    assert isinstance(defaults["replanning"], ReplanningParams) and isinstance(defaults["replay"], ReplayOptions)
    opts = build_options(exp, {"replanning": {"margin_m": 0.5}, "replay": {"duration_s": 25.0}})
    assert opts["replanning"].margin == 0.5 and opts["replay"].duration == 25.0


def test_window_starts_spread_over_the_recording():
    s = window_starts(0.0, 130.0, 30.0, 4)
    assert np.allclose(s, [12.5, 37.5, 62.5, 87.5])
    assert window_starts(5.0, 20.0, 30.0, 2).tolist() == [5.0, 5.0]  # shorter than a window: all at the start


def test_unknown_strategy_is_refused():
    with pytest.raises(ValueError, match="nowhere"):
        reactive_replanning(runs=1, seed=0, replay=SHORT, strategies=("nowhere",))


@pytest.fixture(scope="module")
def small():
    if not HAVE_DATA:
        pytest.skip(f"the shared pedestrian recordings are missing ({DATA})")
    return reactive_replanning(runs=1, seed=0, replay=SHORT, recordings=("univ",))


@needs_data
@pytest.mark.slow
def test_table_columns_and_finite_numbers(small):
    assert small.columns == COLUMNS
    assert small.units["added_comfort_cost_mean"] == "1/m" and small.units["min_distance_min_m"] == "m"
    assert [(r["strategy"], r["mode"]) for r in small.rows] == [(s, m) for s in STRATEGIES for m in MODES]
    for row in small.rows:
        assert set(row) == set(COLUMNS)
        assert row["windows"] == 1 and 0.0 <= row["collision_rate"] <= 1.0 and 0.0 <= row["goal_reached"] <= 1.0
        for c in COLUMNS[3:]:
            v = row[c]
            assert v is None or (isinstance(v, float | int) and math.isfinite(v)), (c, v)
        if row["mode"] == "off":
            assert row["replans_mean"] == 0 and row["added_length_mean_m"] == 0 and row["added_comfort_cost_mean"] == 0
    claims = small.summary["claims"]
    assert set(claims) == {"replanning_lowers_contacts_constant_velocity", "replanning_contact_free_constant_velocity",
                           "replanning_lowers_contacts_social_force", "replanning_contact_free_social_force",
                           "social_force_beats_constant_velocity"}
    assert all(isinstance(c["reproduced"], bool) for c in claims.values())
    assert set(small.summary["pooled_collision_rate"]) == set(STRATEGIES)


@needs_data
@pytest.mark.slow
def test_figures_and_animation(small, tmp_path):
    assert set(small.figures) == {"trajectories_univ", "collision_rate"}
    for build in small.figures.values():
        fig = build()
        assert fig.axes
    runs = small.runs
    assert any(r.info.get("replan_events") for r in runs.values())  # the drawn window re-planned
    (write,) = small.animations.values()
    out = write(tmp_path / "anim")
    assert out.exists() and out.stat().st_size > 1000 and out.suffix in (".mp4", ".gif")


@pytest.fixture(scope="module")
def paired():
    if not HAVE_DATA:
        pytest.skip(f"the shared pedestrian recordings are missing ({DATA})")
    return reactive_replanning(runs=2, seed=0, replay=SHORT, strategies=("braking_haptic",))


@needs_data
@pytest.mark.slow
def test_replanning_no_more_contacts_than_off_braking_haptic(paired):
    """On the same windows (2 per recording), re-planning with either predictor has no
    more windows with a pedestrian contact than re-planning off (braking_haptic, in
    aggregate over the recordings)."""
    pool = paired.summary["pooled"]["braking_haptic"]
    off = pool["off"]["contact_windows"]
    for mode in MODES[1:]:
        assert pool[mode]["windows"] == pool["off"]["windows"] == 6
        assert pool[mode]["contact_windows"] <= off, (mode, pool[mode], pool["off"])


@needs_data
@pytest.mark.slow
def test_reactive_people_avoid_the_walker():
    """Option crowd.reactive: the people of the window react (they walk to their own last
    recorded positions and avoid the walker), reported in the summary; with re-planning
    off, a walker among reacting people has no more contacts than among replayed ones."""
    from sharewalk.experiments.replanning import CrowdOptions

    kw = dict(runs=1, seed=0, replay=SHORT, recordings=("eth",), strategies=("braking_haptic",))
    replayed = reactive_replanning(**kw)
    reacting = reactive_replanning(**kw, crowd=CrowdOptions(reactive=True))
    assert reacting.summary["crowd"] == {"reactive": True} and replayed.summary["crowd"] == {"reactive": False}
    off = {r["mode"]: r for r in reacting.rows}["off"]
    assert off["collision_rate"] <= {r["mode"]: r for r in replayed.rows}["off"]["collision_rate"]
