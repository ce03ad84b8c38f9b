"""Chapter-5 experiments at reduced size: the trends of Table 5.1 and Fig 5.7."""

import json
import math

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
    assert [r["theta_q2_deg"] for r in rows] == [20, 30, 40]
    actions = [r["braking_actions"] for r in rows]
    mean_time = [r["mean_braking_time_s"] for r in rows]
    assert actions[0] > actions[1] > actions[2]
    assert mean_time[0] < mean_time[1] < mean_time[2]
    lat = [r["mean_abs_l_m"] for r in rows]
    assert lat[0] < lat[1] < lat[2]  # a smaller theta_q2 follows the path better
    for r in rows:
        assert r["max_abs_l_m"] < r["l_o_m"] + 0.1  # 100 ms delay margin
    assert thresholds.summary["trend_actions_fall"] and thresholds.summary["trend_mean_braking_time_rises"]


@pytest.mark.slow
def test_table_5_1_trends_with_the_delay_compensated():
    """Issue 13: with (5.9) in the Smith reading the trends of Table 5.1 hold too, and the
    narrow band (20 deg) no longer re-triggers: fewer actions and less braking time than
    uncompensated."""
    comp = run_experiment("braking-thresholds-compensated", runs=8, seed=0)
    assert comp.summary["compensation"] == "smith" and comp.summary["delay_compensation_s"] == 0.1
    rows = comp.rows
    actions = [r["braking_actions"] for r in rows]
    mean_time = [r["mean_braking_time_s"] for r in rows]
    assert actions[0] > actions[1] > actions[2]
    assert mean_time[0] < mean_time[1] < mean_time[2]
    assert comp.summary["trend_actions_fall"] and comp.summary["trend_mean_braking_time_rises"]
    plain = run_experiment("braking-thresholds", runs=8, seed=0)
    assert plain.summary["compensation"] == "none"
    assert rows[0]["braking_actions"] < plain.rows[0]["braking_actions"]
    assert rows[0]["braking_time_s"] < plain.rows[0]["braking_time_s"]


def test_braking_thresholds_options():
    from sharewalk.experiments.chapter5 import braking_thresholds

    with pytest.raises(ValueError, match="compensation"):
        braking_thresholds(1, 0, compensation="exact")


@pytest.mark.slow
def test_delay_compensation_brings_the_delayed_run_closer_to_ideal():
    r = run_experiment("delay-compensation", runs=6, seed=1)
    by = {row["case"]: row for row in r.rows}
    e = {k: v["mean_abs_e_theta_deg"] for k, v in by.items()}
    assert abs(e["compensated"] - e["ideal"]) < abs(e["delayed"] - e["ideal"])
    assert by["compensated"]["braking_actions"] < by["delayed"]["braking_actions"]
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
    assert "| theta_q2_deg [deg] |" in (tmp_path / "table.md").read_text()


@pytest.mark.slow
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
    assert combined["mean_abs_l_y_m"] == pytest.approx(braking["mean_abs_l_y_m"], rel=0.25)
    assert combined["mean_abs_l_y_m"] < 0.5 * haptic["mean_abs_l_y_m"]
    # the bracelets are on for a larger share of time in haptic-only guidance (Fig 5.17b)
    assert haptic["bracelets_active_percent"] > combined["bracelets_active_percent"]
    assert braking["bracelets_interventions"] == 0 and haptic["brakes_interventions"] == 0
    assert comparison.summary["runs_per_strategy"] == 8 * 3


@pytest.mark.xfail(strict=True, reason="not reproduced: the simulated users react too slowly for the cue at "
                   "30 deg to prevent the brakes at 40 deg; the thesis's participants halved the braking "
                   "(Table 5.3). See the closing note of issue 3.")
@pytest.mark.slow
def test_guidance_comparison_combined_brakes_less_often(comparison):
    by = {r["strategy"]: r for r in comparison.rows}
    assert by["braking_haptic"]["brakes_interventions"] < 0.8 * by["braking"]["brakes_interventions"]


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
    actions = combined["brakes_interventions"] * comparison.summary["runs_per_strategy"]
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
            assert side[name][variant]["contacts_percent"] == row["runs_with_contact_percent"]
            assert side[name][variant]["mean_abs_l_y_m"] == row["mean_abs_l_y_m"]
            assert side[name][variant]["brakes_actions"] == row["brakes_interventions"]
            assert side[name][variant]["bracelets_active_percent"] == row["bracelets_active_percent"]
        assert summary["adaptive_fewer_contacts"][name] == (
            by[name + "_adaptive"]["runs_with_contact_percent"] < by[name]["runs_with_contact_percent"])
    for name in ("braking", "braking_haptic"):
        fixed, adaptive = by[name], by[name + "_adaptive"]
        assert summary["adaptive_fewer_contacts"][name]
        assert adaptive["runs_with_contact_percent"] < 0.5 * fixed["runs_with_contact_percent"]
        assert adaptive["mean_abs_l_y_m"] < fixed["mean_abs_l_y_m"]
        assert adaptive["brakes_interventions"] > fixed["brakes_interventions"]  # the price: more braking
    assert by["haptic_adaptive"]["brakes_interventions"] == 0
    routes = summary["adaptive_thresholds"]["routes"]
    assert set(routes) == set(summary["routes"])
    assert all(0.0 < r["brake_scale_mean"] <= 1.0 and r["min_m"] > 0.0 for r in routes.values())


def test_the_table_5_1_note_says_which_numbers_are_not_reached():
    from sharewalk.experiments.chapter5 import _table_5_1_note

    assert "twice" in _table_5_1_note("none", 0.1) and "compensated" in _table_5_1_note("none", 0.1)
    assert "15 %" in _table_5_1_note("smith", 0.1) and "slip 11" in _table_5_1_note("smith", 0.1)


# ------------------------------------------------------------ experiment options (issue 13 part 2)
def test_parse_settings_nests_dotted_keys_and_reads_toml_values():
    from sharewalk.cli import CommandLineError, parse_settings

    got = parse_settings(["user.haptic.turn_rate_dps=30", "user.sigma_radps = 0.2", "speed.mean_mps=1",
                          "user.haptic.spread=0.1", "user.name=plain words"])
    assert got == {"user": {"haptic": {"turn_rate_dps": 30, "spread": 0.1}, "sigma_radps": 0.2, "name": "plain words"},
                   "speed": {"mean_mps": 1}}
    for bad in ("user", "user.=3", "turn_rate_dps"):
        with pytest.raises(CommandLineError, match="OPTION.KEY=VALUE"):
            parse_settings([bad])


def err_of(capsys):
    return " ".join(capsys.readouterr().err.split())  # the console wraps long lines


def test_experiment_settings_errors_exit_2_naming_the_key(capsys):
    assert main(["experiment", "guidance-comparison", "--set", "user.haptic.turn_rate_dps=500"]) == 2
    err = err_of(capsys)
    assert "--set: user.haptic.turn_rate_dps" in err and "180" in err and "Traceback" not in err
    assert main(["experiment", "guidance-comparison", "--set", "user.haptic.turn_rat_dps=20"]) == 2
    assert "user.haptic.turn_rat_dps: unknown key" in err_of(capsys)
    assert main(["experiment", "guidance-comparison", "--set", "walker.mass=3"]) == 2
    assert "expected one of ['speed', 'user']" in err_of(capsys)
    assert main(["experiment", "delay-compensation", "--set", "user.sigma_radps=0.1"]) == 2
    assert "no options" in err_of(capsys)
    assert main(["experiment", "guidance-comparison", "--set", "user.haptic=3"]) == 2
    assert "user.haptic" in err_of(capsys)


def test_experiment_settings_build_the_options():
    """``--set`` items become the experiment's options: the keys asked for change, the rest
    stays at the fitted population."""
    from sharewalk.cli import parse_settings
    from sharewalk.experiments.base import build_options
    from sharewalk.experiments.chapter5 import FITTED_HAPTIC_RESPONSE

    exp = EXPERIMENTS["guidance-comparison"]
    options = build_options(exp, parse_settings(["user.haptic.turn_rate_dps=33", "speed.mean_mps=0.7"]))
    assert options["user"].haptic.turn_rate == pytest.approx(math.radians(33)) and options["speed"].mean == 0.7
    assert options["user"].haptic.lean_step == FITTED_HAPTIC_RESPONSE.lean_step
    assert options["speed"].amplitude == exp.defaults()["speed"].amplitude
    assert build_options(exp, None)["user"].haptic == FITTED_HAPTIC_RESPONSE


@pytest.mark.slow
def test_experiment_settings_change_the_simulated_users(capsys, tmp_path):
    """``--set`` reaches the experiment: the population and the pace it reports are the
    ones asked for, the rest stays at the fitted population."""
    from sharewalk.experiments.chapter5 import FITTED_HAPTIC_RESPONSE

    assert main(["experiment", "guidance-comparison", "--runs", "1", "--out", str(tmp_path), "--json",
                 "--set", "user.haptic.turn_rate_dps=33", "--set", "speed.mean_mps=0.7"]) == 0
    summary = json.loads(capsys.readouterr().out)
    pop = summary["user_population"]
    assert pop["turn_rate"] == pytest.approx(math.radians(33)) and pop["speed_mean_mps"] == 0.7
    assert pop["turn_rate_growth"] == pytest.approx(FITTED_HAPTIC_RESPONSE.turn_rate_growth)
    assert pop["fitted"] is False
    assert summary["options"]["user"]["haptic"]["turn_rate_dps"] == pytest.approx(33)


# ------------------------------------------------------------ the fitted haptic user (issue 13 part 2)
HELD_OUT_USERS = 20


@pytest.fixture(scope="module")
def held_out_haptic():
    """The fitted population on held-out users (root seed HELD_OUT_SEED; the fit used FIT_SEED)."""
    from sharewalk.experiments.chapter5 import FIT_SEED, HELD_OUT_SEED, LAB_SPEED, guidance_row, guidance_runs, participants

    assert HELD_OUT_SEED != FIT_SEED
    per = guidance_runs(["haptic"], participants(), LAB_SPEED, HELD_OUT_USERS, HELD_OUT_SEED)
    return guidance_row("haptic", per["haptic"])


def within_thesis_uncertainty(row, target):
    """The simulated value is within HAPTIC_FIT_TOLERANCE_SE standard errors of the thesis's
    estimate (Table 5.3 over its 15 participants)."""
    from sharewalk.experiments.chapter5 import HAPTIC_FIT_TOLERANCE_SE, haptic_fit_z

    return abs(haptic_fit_z(row)[target]) <= HAPTIC_FIT_TOLERANCE_SE


@pytest.mark.slow
@pytest.mark.parametrize("target", ["std_abs_l_y_m", "bracelets_active_percent"])
def test_fitted_haptic_user_reproduces_the_haptic_row_on_held_out_users(held_out_haptic, target):
    """§5.5.1, Table 5.3, haptic guidance: "std |l_y| 0.27 m", "% time active controller
    45.95". The fitted user, on users the fit did not see, within two standard errors of
    the thesis's estimates."""
    assert within_thesis_uncertainty(held_out_haptic, target)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="not reproduced: the fit trades the mean |l_y| (0.43 m on held-out users, "
                   "2.3 standard errors below the thesis's 0.59 m) for the bracelets' active time, which no "
                   "parameters of the model bring below about 50 % on the lab routes. See the haptic-user-fit "
                   "summary and the closing note of issue 13.")
def test_fitted_haptic_user_reproduces_the_mean_lateral_error(held_out_haptic):
    """§5.5.1, Table 5.3, haptic guidance: "Average |l_y| 0.59 m"."""
    assert within_thesis_uncertainty(held_out_haptic, "mean_abs_l_y_m")


@pytest.mark.slow
def test_the_fit_improves_on_the_original_user(held_out_haptic):
    """The original user (constant 25 deg/s turns) is more than four standard errors off on
    every target; the fitted one is closer on each."""
    from sharewalk.experiments.chapter5 import (
        HELD_OUT_SEED,
        LAB_SPEED,
        guidance_row,
        guidance_runs,
        haptic_fit_loss,
        haptic_fit_z,
        participants,
    )
    from sharewalk.users import HapticResponse

    per = guidance_runs(["haptic"], participants(HapticResponse(spread=0.3)), LAB_SPEED, HELD_OUT_USERS,
                        HELD_OUT_SEED, keep_log=False)
    original = guidance_row("haptic", per["haptic"])
    zo, zf = haptic_fit_z(original), haptic_fit_z(held_out_haptic)
    assert all(abs(zf[k]) < abs(zo[k]) for k in zo)
    assert haptic_fit_loss(held_out_haptic) < 0.25 * haptic_fit_loss(original)


def test_the_fitted_user_is_the_one_the_experiments_use():
    from sharewalk.experiments import EXPERIMENTS
    from sharewalk.experiments.chapter5 import FITTED_HAPTIC_RESPONSE, participants

    assert EXPERIMENTS["guidance-comparison"].defaults()["user"].haptic == FITTED_HAPTIC_RESPONSE
    assert participants().haptic.turn_rate_growth == FITTED_HAPTIC_RESPONSE.turn_rate_growth


@pytest.mark.slow
def test_haptic_user_fit_experiment_at_reduced_size():
    """The fit's machinery on a small problem: two grid points and a few Nelder-Mead steps;
    the best evaluation is the fitted user, the held-out rows sit beside the thesis's, and
    the braking and combined rows are reported as predictions."""
    from sharewalk.experiments.chapter5 import haptic_user_fit

    grid = {"turn_rate": (math.radians(25.0), math.radians(45.0)), "turn_rate_growth": (0.0,), "lean_step": (0.0,)}
    r = haptic_user_fit(runs=2, seed=0, fit_users=3, refine_evaluations=4, grid=grid)
    fit = r.summary["fit"]
    assert 2 < fit["evaluations"] <= 2 + 4 + 1
    assert fit["loss"] <= min(fit["grid_losses"])
    assert set(r.summary["predictions"]) == {"braking", "braking_haptic"}
    users = {(row["strategy"], row["user"]) for row in r.rows}
    assert ("haptic", "thesis (Table 5.3)") in users and ("braking_haptic", "fitted") in users
    assert set(r.summary["reproduced"]) | set(r.summary["not_reproduced"]) == set(r.summary["fit"]["targets"])
    assert "standard errors" in r.summary["thesis_note"] and "predicted" in r.summary["thesis_note"].lower()
    for row in r.rows:
        assert all(v == v for v in row.values() if isinstance(v, float))  # no NaN


def test_brake_onsets_after_a_side_flip_on_a_synthetic_log():
    import numpy as np

    from sharewalk.experiments.chapter5 import brake_onsets_after_a_flip

    # walker 0: left cue, right cue (a flip), then a brake: counted, flipped
    # walker 1: left cue, pause, left cue, brake: counted, not flipped; an earlier brake with one cue: not counted
    cue = np.zeros((12, 2))
    brake = np.zeros((12, 2))
    cue[1:3, 0], cue[3:8, 0], brake[5:7, 0] = 1, -1, -1
    cue[0:2, 1], brake[1, 1], cue[4:9, 1], brake[7:9, 1] = 1, 1, 1, 1
    log = {"act.brake": brake, "act.bracelet": cue, "active": np.ones((12, 2))}
    assert brake_onsets_after_a_flip(log) == (2, 1)
