"""Chapter-9 experiments: group guidance along the corridor, rooms and doors (§9.8.1,
Figs 9.22-9.23) and the waiting induced by the cohesion force (§9.8.2, Fig 9.24). The
full runs are ``slow``; the figures and the animation are checked on a tiny run."""

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from sharewalk.experiments import EXPERIMENTS, run_experiment
from sharewalk.experiments.base import build_options
from sharewalk.experiments.chapter9 import CORRIDOR_COLUMNS, cohesion_wait, group_corridor, run_group
from sharewalk.group.params import CohesionParams, ForceParams, GroupUserParams, SocialForceParams
from sharewalk.viz.group import animate_group, centroid_distance, plot_group, plot_group_modes


@pytest.fixture(scope="module")
def tiny():
    """Three cooperative walkers in open space, 1.5 s."""
    return run_group([[8.0, 0.0]], [[0.0, 0.0, 0.0], [0.0, 1.0, 0.3], [-1.0, -1.0, 0.0]], ["cooperative"] * 3, 1.5,
                     map_name=None, dt=0.05)


def test_registered_with_options():
    for name in ("group-corridor", "cohesion-wait"):
        exp = EXPERIMENTS[name]
        defaults = exp.defaults()
        assert isinstance(defaults["controller"], SocialForceParams)
        assert isinstance(defaults["forces"], ForceParams)
        assert isinstance(defaults["cohesion"], CohesionParams)
        assert isinstance(defaults["users"], GroupUserParams)
    opts = build_options(EXPERIMENTS["cohesion-wait"], {"cohesion": {"d2_m": 5.0}, "controller": {"theta2_deg": 12}})
    assert opts["cohesion"].d2 == 5.0
    assert math.isclose(math.degrees(opts["controller"].theta2), 12.0)


@pytest.mark.slow
def test_figures_and_gif_of_a_tiny_run(tiny, tmp_path):
    fig = plot_group(tiny, title="tiny")
    assert isinstance(fig, Figure)
    assert isinstance(plot_group(tiny, instants=[0.0, 1.0], forces="components"), Figure)
    assert isinstance(plot_group_modes(tiny), Figure)
    out = animate_group(tiny, tmp_path / "anim.mp4", writer="gif", fps=10)
    assert out.suffix == ".gif" and out.exists() and out.stat().st_size > 0
    out = animate_group(tiny, tmp_path / "anim.mp4", fps=10)
    assert out.suffix in (".mp4", ".gif") and out.exists() and out.stat().st_size > 0


@pytest.fixture(scope="module")
def corridor():
    return group_corridor(runs=1, seed=0)


@pytest.mark.slow
def test_corridor_no_collisions_and_arrivals(corridor):
    assert corridor.columns == CORRIDOR_COLUMNS
    rows = {r["condition"]: r for r in corridor.rows}
    assert set(rows) == {"cooperative", "uncooperative"}
    for condition, row in rows.items():
        assert row["collisions"] == 0, condition
        assert row["min_clearance_m"] > 0.0, condition
        assert row["min_walker_distance_m"] > 0.8, condition  # two footprint radii
        assert row["goal_reached"] == 1.0, condition  # "all reach the end" (§9.8.1)
    summary = corridor.summary
    assert isinstance(summary["reproduced"], bool)
    for claim in summary["claims"].values():
        assert isinstance(claim["reproduced"], bool)
    assert summary["claims"]["uncooperative_robot_takes_steering"]["reproduced"]
    assert {"group_cooperative", "modes_uncooperative"} <= set(corridor.figures)
    assert set(corridor.animations) == {"animation_cooperative"}


@pytest.mark.slow
def test_cohesion_far_walker_waits_then_moves():
    exp = cohesion_wait(runs=1, seed=0)
    r = exp.runs["cohesion"]
    d2 = CohesionParams().d2
    d = centroid_distance(r)
    far = 2
    act = r.log["active"][:, far] > 0.5
    beyond = act & (d[:, far] >= d2)
    assert beyond.sum() > 10  # it starts far from the centroid
    assert np.all(r.log["v"][beyond, far] < 0.05)  # and waits while it is
    k = np.flatnonzero(act & (r.log["v"][:, far] > 0.2))
    assert len(k) and d[k[0], far] < d2  # then it moves, once the others are close
    assert all(row["time_to_goal_s"] is not None for row in exp.rows)  # every walker arrives
    assert r.metrics["collisions"] == 0
    assert exp.summary["reproduced"] is True


@pytest.mark.slow
def test_cohesion_runs_through_run_experiment_with_settings():
    res = run_experiment("cohesion-wait", settings={"users": {"max_accel": 0.6}})
    assert res.summary["options"]["users"]["max_accel"] == 0.6
