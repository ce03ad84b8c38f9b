"""Chapter-5 experiments at reduced size: the trends of Table 5.1 and Fig 5.7."""

import json

import pytest

from sharewalk.cli import main
from sharewalk.experiments import EXPERIMENTS, run_experiment, write_experiment


@pytest.fixture(scope="module")
def thresholds():
    return run_experiment("braking-thresholds", runs=8, seed=0)


@pytest.mark.slow
def test_table_5_1_trends(thresholds):
    """§5.3.2, Table 5.1: as theta_q2 grows, braking actions fall and the mean braking time
    rises; the errors stay within the critical distances l_o (Fig 5.9)."""
    rows = thresholds.rows
    assert [r["theta_q2 [deg]"] for r in rows] == [20, 30, 40]
    actions = [r["braking actions"] for r in rows]
    mean_time = [r["mean braking time [s]"] for r in rows]
    assert actions[0] > actions[1] > actions[2]
    assert mean_time[0] < mean_time[1] < mean_time[2]
    lat = [r["mean |l| [m]"] for r in rows]
    assert lat[0] < lat[1] < lat[2]  # a smaller theta_q2 follows the path better
    for r in rows:
        assert r["max |l| [m]"] < r["l_o [m]"] + 0.1  # 100 ms delay margin
    assert thresholds.summary["trend_actions_fall"] and thresholds.summary["trend_mean_braking_time_rises"]


@pytest.mark.slow
def test_table_5_1_trends_with_the_delay_compensated():
    """Issue 13: with (5.9) in the Smith reading the trends of Table 5.1 hold too, and the
    narrow band (20 deg) no longer re-triggers: fewer actions and less braking time than
    uncompensated."""
    comp = run_experiment("braking-thresholds-compensated", runs=8, seed=0)
    assert comp.summary["compensation"] == "smith" and comp.summary["delay_compensation_s"] == 0.1
    rows = comp.rows
    actions = [r["braking actions"] for r in rows]
    mean_time = [r["mean braking time [s]"] for r in rows]
    assert actions[0] > actions[1] > actions[2]
    assert mean_time[0] < mean_time[1] < mean_time[2]
    assert comp.summary["trend_actions_fall"] and comp.summary["trend_mean_braking_time_rises"]
    plain = run_experiment("braking-thresholds", runs=8, seed=0)
    assert plain.summary["compensation"] == "none"
    assert rows[0]["braking actions"] < plain.rows[0]["braking actions"]
    assert rows[0]["braking time [s]"] < plain.rows[0]["braking time [s]"]


def test_braking_thresholds_options():
    from sharewalk.experiments.chapter5 import braking_thresholds

    with pytest.raises(ValueError, match="compensation"):
        braking_thresholds(1, 0, compensation="exact")


@pytest.mark.slow
def test_delay_compensation_brings_the_delayed_run_closer_to_ideal():
    r = run_experiment("delay-compensation", runs=6, seed=1)
    by = {row["case"]: row for row in r.rows}
    e = {k: v["mean |e_theta| [deg]"] for k, v in by.items()}
    assert abs(e["compensated"] - e["ideal"]) < abs(e["delayed"] - e["ideal"])
    assert by["compensated"]["braking actions"] < by["delayed"]["braking actions"]
    assert by["compensated"]["prediction"] == "smith" and by["compensated (literal)"]["prediction"] == "literal"
    # §5.3.2's under- vs overestimated delay: checked and reported, not asserted (it holds
    # only in part, see the summary's note and issue 13)
    checks = r.summary["under_vs_over"]
    assert set(checks) == {"30 %", "50 %"}
    assert all(isinstance(c["thesis_claim_holds"], bool) for c in checks.values())
    assert "§5.3.2" in r.summary["under_vs_over_note"]


@pytest.mark.slow
def test_experiment_outputs(thresholds, tmp_path):
    files = write_experiment(thresholds, tmp_path)
    names = {f.name for f in files}
    assert {"table.csv", "table.md", "summary.json", "lateral_error.png"} <= names
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["experiment"] == "braking-thresholds" and len(summary["rows"]) == 3
    assert "| theta_q2 [deg] |" in (tmp_path / "table.md").read_text()


def test_cli_experiment_list_and_errors(capsys, tmp_path):
    assert main(["experiment", "--list"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in EXPERIMENTS)
    assert main(["experiment", "no-such-thing"]) == 2
    assert "no-such-thing" in capsys.readouterr().err
    assert main(["experiment", "delay-compensation", "--runs", "0"]) == 2
    assert main(["experiment", "delay-compensation", "--runs", "2", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["experiment"] == "delay-compensation" and (tmp_path / "table.csv").exists()


@pytest.fixture(scope="module")
def comparison():
    return run_experiment("guidance-comparison", runs=8, seed=0)


@pytest.mark.slow
def test_guidance_comparison_lateral_error_table_5_3(comparison):
    """Table 5.3: combined guidance keeps |l_y| close to braking only (within 25 %) and well
    below haptic only (less than half)."""
    by = {r["strategy"]: r for r in comparison.rows}
    braking, haptic, combined = by["braking"], by["haptic"], by["braking_haptic"]
    assert combined["mean |l_y| [m]"] == pytest.approx(braking["mean |l_y| [m]"], rel=0.25)
    assert combined["mean |l_y| [m]"] < 0.5 * haptic["mean |l_y| [m]"]
    # the bracelets are on for a larger share of time in haptic-only guidance (Fig 5.17b)
    assert haptic["bracelets active [%]"] > combined["bracelets active [%]"]
    assert braking["bracelets interventions"] == 0 and haptic["brakes interventions"] == 0
    assert comparison.summary["runs_per_strategy"] == 8 * 3


@pytest.mark.xfail(strict=True, reason="not reproduced: the simulated users react too slowly for the cue at "
                   "30 deg to prevent the brakes at 40 deg; the thesis's participants halved the braking "
                   "(Table 5.3). See the closing note of issue 3.")
@pytest.mark.slow
def test_guidance_comparison_combined_brakes_less_often(comparison):
    by = {r["strategy"]: r for r in comparison.rows}
    assert by["braking_haptic"]["brakes interventions"] < 0.8 * by["braking"]["brakes interventions"]


def test_bracelet_lead_times_on_a_synthetic_log():
    """Issue 13 part 2: the time from the latest bracelet onset to each brake onset."""
    import numpy as np

    from sharewalk.experiments.chapter5 import bracelet_lead_times, lead_time_summary

    t = np.arange(10) * 0.1
    # walker 0: bracelet from row 1, brake from row 4 (0.3 s later), released, braked again at row 8
    # walker 1: a brake at row 2 with no bracelet before; the bracelet starts at row 3
    brake = np.zeros((10, 2))
    cue = np.zeros((10, 2))
    cue[1:6, 0] = 1
    brake[4:6, 0] = -1
    brake[8:, 0] = 1
    brake[2:4, 1] = 1
    cue[3:, 1] = -1
    log = {"t": np.tile(t[:, None], (1, 2)), "act.brake": brake, "act.bracelet": cue, "active": np.ones((10, 2))}
    leads, without = bracelet_lead_times(log)
    assert np.allclose(leads, [0.3, 0.7]) and without == 1
    s = lead_time_summary(leads, without, 0.5, 0.1)
    assert s["brake_onsets"] == 3 and s["share_below_reaction"] == 0.5 and s["median"] == pytest.approx(0.5)


@pytest.mark.slow
def test_guidance_comparison_reports_the_lead_times(comparison):
    lead = comparison.summary["bracelet_to_brake_lead_s"]
    combined = next(r for r in comparison.rows if r["strategy"] == "braking_haptic")
    actions = combined["brakes interventions"] * comparison.summary["runs_per_strategy"]
    # onsets from released brakes: at most the braking actions (which count wheel-to-wheel switches too)
    assert 0 < lead["brake_onsets"] <= round(actions) + 1e-9
    assert 0.0 <= lead["share_below_reaction"] <= 1.0 and lead["p10"] <= lead["median"] <= lead["p90"]


@pytest.mark.slow
def test_guidance_comparison_adaptive_thresholds(comparison):
    """Issue 13 part 6: each strategy also runs with thresholds adapted to the routes'
    clearance; the summary sets fixed and adaptive side by side. On these routes (clearance
    about 0.6-1.4 m) the adaptive brakes keep the walkers off the tables far more often;
    the bracelets alone cannot (the users ignore or misread cues), so only the strategies
    with brakes are asserted."""
    by = {r["strategy"]: r for r in comparison.rows}
    base = ["braking", "haptic", "braking_haptic"]
    assert list(by) == base + [b + "_adaptive" for b in base]
    summary = comparison.summary
    side = summary["adaptive_vs_fixed"]
    assert set(side) == set(base) == set(summary["adaptive_fewer_contacts"])
    for name in base:
        for variant, row in (("fixed", by[name]), ("adaptive", by[name + "_adaptive"])):
            assert side[name][variant]["contacts_percent"] == row["runs with contact [%]"]
            assert side[name][variant]["mean_abs_l_y_m"] == row["mean |l_y| [m]"]
            assert side[name][variant]["brakes_actions"] == row["brakes interventions"]
            assert side[name][variant]["bracelets_active_percent"] == row["bracelets active [%]"]
        assert summary["adaptive_fewer_contacts"][name] == (
            by[name + "_adaptive"]["runs with contact [%]"] < by[name]["runs with contact [%]"])
    for name in ("braking", "braking_haptic"):
        fixed, adaptive = by[name], by[name + "_adaptive"]
        assert summary["adaptive_fewer_contacts"][name]
        assert adaptive["runs with contact [%]"] < 0.5 * fixed["runs with contact [%]"]
        assert adaptive["mean |l_y| [m]"] < fixed["mean |l_y| [m]"]
        assert adaptive["brakes interventions"] > fixed["brakes interventions"]  # the price: more braking
    assert by["haptic_adaptive"]["brakes interventions"] == 0
    routes = summary["adaptive_thresholds"]["routes"]
    assert set(routes) == set(summary["routes"])
    assert all(0.0 < r["brake_scale_mean"] <= 1.0 and r["min_m"] > 0.0 for r in routes.values())


def test_the_table_5_1_note_says_which_numbers_are_not_reached():
    from sharewalk.experiments.chapter5 import _table_5_1_note

    assert "twice" in _table_5_1_note("none", 0.1) and "compensated" in _table_5_1_note("none", 0.1)
    assert "15 %" in _table_5_1_note("smith", 0.1) and "slip 11" in _table_5_1_note("smith", 0.1)
