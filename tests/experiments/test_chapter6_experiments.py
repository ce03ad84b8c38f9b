"""Chapter-6 experiments at reduced size: the ordering of Fig 6.5 and the population run."""

import json
import math

import pytest

from sharewalk.cli import main
from sharewalk.experiments import EXPERIMENTS, run_experiment, write_experiment

pytestmark = pytest.mark.slow  # whole experiments (tens of seconds): left out by -m 'not slow'


@pytest.fixture(scope="module")
def controllers():
    return run_experiment("passivity-controllers", runs=2, seed=0)


def test_fig_6_5_ordering(controllers):
    """§6.6, Fig 6.5: law (6.2) alone follows the path with zero steady-state error; the
    hysteresis (6.3) follows it with a tolerance; the full automaton (6.11) with a higher
    one: steady |l_y| of controller 1 < 2 < 3, all bounded."""
    lat = {r["controller"]: r["steady_abs_l_y_m"] for r in controllers.rows}
    assert lat["controller 1"] < 0.02
    assert lat["controller 1"] < lat["controller 2"] < lat["controller 3"]
    assert max(r["max_steady_abs_l_y_m"] for r in controllers.rows) < 1.0
    assert controllers.summary["ordering_1_lt_2_lt_3"] and controllers.summary["all_bounded"]
    windows = {r["controller"]: r["robot_in_control_percent"] for r in controllers.rows}
    assert windows["controller 1"] == 100.0 and windows["controller 3"] < 100.0


def test_passivity_users_population(tmp_path):
    """§6.7 with Table 6.2: the robot never commands a wheel past the user's pace; it
    acts less for cooperative users than for drifting and uncooperative ones."""
    exp = EXPERIMENTS["passivity-users"]
    res = exp.run(runs=1, seed=0, duration=25.0)
    by = {r["user"]: r for r in res.rows}
    assert set(by) == {"cooperative", "drifting", "uncooperative", "drifting, adaptive thresholds",
                       "uncooperative, adaptive thresholds", "drifting, chapter-5 pace"}
    assert res.summary["never_pulled"]
    assert by["cooperative"]["robot_in_control_percent"] < by["drifting"]["robot_in_control_percent"]
    assert by["cooperative"]["robot_in_control_percent"] < by["uncooperative"]["robot_in_control_percent"]
    assert by["drifting"]["robot_windows"] >= 1
    files = write_experiment(res, tmp_path)
    assert {"trajectories.png", "errors.png", "wheels.png"} <= {f.name for f in files}
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["table_6_2"]["alpha"] == 0.37
    # issue 13 part 5: no NaN or null in the summary where the table has a number
    measured = [r["worst_measured_wheel_ratio"] for r in res.rows]
    assert res.rows[-1]["user"] == "drifting, chapter-5 pace"
    finite = [m for m in measured[:-1] if math.isfinite(m)]
    assert finite and summary["worst_measured_ratio_steady_pace"] == pytest.approx(max(finite))
    assert summary["worst_measured_ratio_chapter5_pace"] == pytest.approx(measured[-1])
    # and the check against the user's true pace flags exactly the rows above its tolerance
    tol = summary["true_pace_tolerance"]
    assert summary["faster_than_the_user"] == [r["user"] for r in res.rows
                                               if r["worst_settled_wheel_ratio"] > 1 + tol]
    settled = [r["worst_settled_wheel_ratio"] for r in res.rows if math.isfinite(r["worst_settled_wheel_ratio"])]
    assert settled and all(s <= m + 1e-12 for s, m in zip(settled, [r["worst_measured_wheel_ratio"] for r in res.rows
                                                                    if math.isfinite(r["worst_settled_wheel_ratio"])],
                                                       strict=True))
    assert summary["never_faster_than_the_user"] == (not summary["faster_than_the_user"])
    _check_adaptive_rows(res, summary)


def _check_adaptive_rows(res, summary):
    """Issue 13 part 6: the drifting and uncooperative users with adaptive thresholds, a
    contact column and the summary block comparing them with the fixed thresholds."""
    by = {r["user"]: r for r in res.rows}
    assert {"runs_with_contact_percent", "min_clearance_m"} <= set(res.columns)
    for r in res.rows:
        assert 0.0 <= r["runs_with_contact_percent"] <= 100.0 and math.isfinite(r["min_clearance_m"])
    kinds = ("drifting", "uncooperative")
    block = summary["adaptive_vs_fixed"]
    assert set(block) == set(kinds) == set(summary["adaptive_fewer_contacts"])
    for kind in kinds:
        for variant, row in (("fixed", by[kind]), ("adaptive", by[kind + ", adaptive thresholds"])):
            assert block[kind][variant] == {"contacts_percent": row["runs_with_contact_percent"],
                                            "mean_abs_l_y_m": row["mean_abs_l_y_m"],
                                            "robot_in_control_percent": row["robot_in_control_percent"],
                                            "robot_windows": row["robot_windows"],
                                            "min_clearance_m": row["min_clearance_m"]}
        assert summary["adaptive_fewer_contacts"][kind] == (block[kind]["adaptive"]["contacts_percent"]
                                                            < block[kind]["fixed"]["contacts_percent"])
    # measured: the lab routes keep at least 0.60 m from the tables, above the 0.518 m
    # (margin 0.35 m + l_o(15 deg) = 0.168 m) where the factor starts to shrink the Table 6.2
    # thresholds, so r(s) = 1 on every route: the adaptive runs are the fixed ones and have
    # no fewer contacts, which the summary says with its cause
    adaptive = summary["adaptive_thresholds"]
    assert adaptive["scaled_below_clearance_m"] == pytest.approx(0.35 + 0.16824, abs=1e-4)
    assert all(r["min_m"] > adaptive["scaled_below_clearance_m"] and r["share_scaled_down"] == 0.0
               for r in adaptive["routes"].values())
    assert summary["adaptive_identical_to_fixed"] == {k: True for k in kinds}
    assert summary["adaptive_fewer_contacts"] == {k: False for k in kinds}
    assert adaptive["note"].startswith("no fewer contacts: r(s) = 1 along every route")
    shares = summary["contact_steps_robot_in_control"]
    assert all(s is None or 0.0 <= s <= 1.0 for s in shares.values())


def test_the_summary_takes_the_largest_finite_ratio():
    """max() over rows starting with NaN (a user without robot window) gave NaN (null)."""
    from sharewalk.experiments.chapter6 import _largest

    assert _largest([float("nan"), 1.162, 0.9]) == 1.162
    assert _largest([float("nan"), None]) is None


def test_passivity_experiment_from_the_cli(tmp_path, capsys):
    code = main(["experiment", "passivity-controllers", "--runs", "1", "--out", str(tmp_path), "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["experiment"] == "passivity-controllers" and out["ordering_1_lt_2_lt_3"]
    assert (tmp_path / "trajectories.png").exists()
