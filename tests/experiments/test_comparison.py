"""``strategy-comparison`` (issue 20; Table 10.1 and §10.2) at reduced size: the five
strategies of Table 10.1 and the plain rollator, on one lab route with three people.
The thesis's orderings are checked and reported: the test checks that the summary's
verdicts are the comparisons of its own rows, not that they hold."""

import json

import pandas as pd
import pytest

from sharewalk.errors import InputError
from sharewalk.experiments import EXPERIMENTS, run_experiment, write_experiment
from sharewalk.experiments.comparison import (
    ALL_STRATEGIES,
    COLUMNS,
    MECHANICAL,
    TABLE_10_1,
    TABLE_STRATEGIES,
    TAKEOVERS,
    competition_ranks,
    orderings,
    table_10_1,
    table_row,
)

SMALL = {"comparison": {"maps": ["lab"], "routes_per_map": 1,
                        "strategies": ["none", *TABLE_STRATEGIES]}}
USERS = 3


@pytest.fixture(scope="module")
def small():
    seen = []
    result = run_experiment("strategy-comparison", runs=USERS, seed=0, settings=SMALL,
                            progress=lambda done, total: seen.append((done, total)))
    return result, seen


def test_registered_with_columns_and_options():
    exp = EXPERIMENTS["strategy-comparison"]
    assert list(exp.columns) == COLUMNS and exp.default_runs >= 30
    assert set(exp.options) == {"comparison", "population", "comfort"}
    assert set(exp.defaults()["comparison"].strategies) == set(ALL_STRATEGIES)
    assert set(exp.defaults()["comparison"].maps) == {"lab", "department"}


@pytest.mark.slow
def test_rows_progress_and_the_plain_rollator(small):
    result, seen = small
    by = {r["strategy"]: r for r in result.rows}
    assert set(by) == {"none", *TABLE_STRATEGIES} and all(r["map"] == "lab" for r in result.rows)
    assert all(r["runs"] == USERS for r in result.rows)
    vehicles = {s: by[s]["vehicle"] for s in by}
    assert vehicles["variable_stiffness"] == "front_steering" and vehicles["simulated_passivity"] == "diff_drive"
    assert vehicles["braking"] == vehicles["haptic"] == "braked"
    # the plain rollator does what its person wants: every comfort part is 0
    assert by["none"]["discomfort_index"] == 0.0 and by["none"]["peak_jerk_mps3"] == 0.0
    assert by["none"]["actuator_units"] == 0 and by["braking_haptic"]["actuator_units"] == 4
    # the bracelets never take the authority; the brakes do
    assert by["haptic"]["handovers_per_min"] == 0.0 and by["haptic"]["cue_onsets_per_min"] > 0.0
    assert by["braking"]["handovers_per_min"] > 0.0 and by["braking"]["robot_share_percent"] > 0.0
    # progress: walker-runs, ending at the total (strategies and the plain diff-drive and front-steering walkers)
    assert seen[-1][0] == pytest.approx(seen[-1][1]) == (len(by) + 2) * USERS
    assert set(result.summary["plain_walker_baselines"]) == {"braked", "diff_drive", "front_steering"}
    assert result.summary["plain_walker_baselines"]["braked"]["discomfort_index"] == 0.0


def _recomputed(by, strategy, among, key, largest):
    values = {s: by[s][key] for s in among}
    others = [values[s] for s in among if s != strategy]
    return all(values[strategy] > v for v in others) if largest else all(values[strategy] < v for v in others)


@pytest.mark.slow
def test_the_orderings_are_reported_truthfully(small):
    """§10.1 / Table 10.1: haptic the most comfortable and least accurate, braking the
    least comfortable of the mechanical guidances, variable stiffness the most gradual.
    Each verdict must be the comparison of the rows; a failing one names its cause."""
    result, _ = small
    by = {r["strategy"]: r for r in result.rows}
    order = result.summary["orderings"]
    expected = {
        "haptic_most_comfortable": _recomputed(by, "haptic", TABLE_STRATEGIES, "discomfort_index", False),
        "haptic_least_accurate": _recomputed(by, "haptic", TABLE_STRATEGIES, "mean_abs_l_y_m", True),
        "braking_least_comfortable_mechanical": _recomputed(by, "braking", MECHANICAL, "discomfort_index", True),
        "variable_stiffness_most_gradual": _recomputed(by, "variable_stiffness", MECHANICAL, "handovers_per_min",
                                                       False),
    }
    assert {k: v["holds"] for k, v in order.items()} == expected
    assert result.summary["orderings_hold"] == expected
    assert result.summary["failing_orderings"] == [k for k, v in expected.items() if not v]
    for entry in order.values():
        assert entry["measured"] == {s: by[s][entry["column"]] for s in entry["among"]}
        if not entry["holds"]:
            assert entry["extreme"] in entry["why"] and entry["strategy"] in entry["why"]
            for h in entry["hypotheses"]:
                assert set(h) >= {"hypothesis", "premise", "premise_holds", "check", "verdict"}
        else:
            assert "why" not in entry and "hypotheses" not in entry
        if entry["column"] == "discomfort_index":
            for part, v in entry["by_part"].items():
                column = {"intent_mismatch": "intent_mismatch", "interventions": "intervention_share",
                          "peak_jerk": "jerk_share"}[part]
                assert v["holds"] == _recomputed(by, entry["strategy"], entry["among"], column,
                                                 entry["criterion"].count("largest") > 0)
    # haptic's people follow its cues and its brakes stay off: the comfort verdict is definitional
    assert by["haptic"]["intent_mismatch"] == 0.0 and by["haptic"]["peak_jerk_mps3"] == 0.0
    assert order["haptic_most_comfortable"]["definitional"].startswith("definitional")
    assert order["haptic_least_accurate"]["definitional"] is None
    print("orderings at reduced size:", {k: v["holds"] for k, v in order.items()})


def test_a_verdict_follows_the_numbers():
    """The verdicts on made-up rows: flipping one number flips the verdict."""
    base = {s: {"discomfort_index": 1.0 + i, "mean_abs_l_y_m": 0.1 * (i + 1), "handovers_per_min": 10.0 - i,
                "intent_mismatch": 0.1, "intervention_share": 0.2, "jerk_share": 0.3 + i,
                "turn_mismatch_radps": 0.1, "speed_mismatch_mps": 0.0, "peak_jerk_mps3": 50.0,
                "cue_onsets_per_min": 0.0, "sharp_releases_per_min": 1.0, "robot_share_percent": 10.0,
                "runs_with_contact_percent": 0.0,
                "completed_percent": 100.0}
            for i, s in enumerate(TABLE_STRATEGIES)}
    calls = []
    out = orderings(base, {"haptic_least_accurate": lambda e: calls.append(e["extreme"]) or []})
    assert not out["haptic_most_comfortable"]["holds"]  # braking (1.0) is below haptic (2.0)
    assert "jerk" in out["haptic_most_comfortable"]["why"]
    assert out["haptic_most_comfortable"]["hypotheses"] == []  # no fixed text: only checks give causes
    assert calls == ["variable_stiffness"]  # a check is asked only about its own ordering
    assert out["haptic_most_comfortable"]["definitional"] is None  # haptic has a jerk part here
    base["haptic"]["discomfort_index"] = 0.5
    assert orderings(base)["haptic_most_comfortable"]["holds"]
    assert orderings(base)["variable_stiffness_most_gradual"]["holds"]  # 10 - 4 is the fewest
    base["braking"]["handovers_per_min"] = base["variable_stiffness"]["handovers_per_min"]  # a tie is no ordering
    assert not orderings(base)["variable_stiffness_most_gradual"]["holds"]


@pytest.mark.slow
def test_written_outputs_carry_table_10_1(small, tmp_path):
    result, _ = small
    files = {p.name for p in write_experiment(result, tmp_path)}
    assert {"table.csv", "table.md", "summary.json", "radar.png", "table10_1.md"} <= files
    md = (tmp_path / "table10_1.md").read_text()
    for words in TABLE_10_1.values():
        assert words[0] in md and words[1] in md
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["table_10_1_markdown"] == md
    assert [r["thesis_disadvantages"] for r in summary["table_10_1"]] == [TABLE_10_1[s][1] for s in TABLE_STRATEGIES]
    assert summary["units"]["handovers_per_min"] == "1/min" and summary["units"]["peak_jerk_mps3"] == "m/s^3"
    table = pd.read_csv(tmp_path / "table.csv", header=[0, 1])
    assert [c[0] for c in table.columns] == COLUMNS


def test_bad_options_are_input_errors():
    with pytest.raises(InputError, match="comparison.maps"):
        run_experiment("strategy-comparison", runs=1, settings={"comparison": {"maps": ["moon"]}})
    with pytest.raises(InputError, match="comparison.strategies"):
        run_experiment("strategy-comparison", runs=1, settings={"comparison": {"strategies": ["teleport"]}})
    with pytest.raises(InputError, match="pace"):
        run_experiment("strategy-comparison", runs=1, settings={"population": {"pace_mean_mps": -1.0}})


def test_graduality_is_ranked_among_the_mechanical_guidances_with_ties_sharing():
    """Table 10.1's graduality: haptic never holds the authority (no rank); ties share."""
    assert competition_ranks({"a": 1.0, "b": 2.0, "c": 2.0, "d": 3.0}) == {"a": 1, "b": 2, "c": 2, "d": 4}
    by = {s: {"discomfort_index": 1.0, "mean_abs_l_y_m": 0.2, "runs_with_contact_percent": 10.0,
              "handovers_per_min": float(i), "robot_share_percent": 5.0, "actuators": "x", "actuator_units": 2}
          for i, s in enumerate(TABLE_STRATEGIES)}
    by["haptic"]["handovers_per_min"] = 0.0
    by["simulated_passivity"]["handovers_per_min"] = by["braking_haptic"]["handovers_per_min"]
    rows, md = table_10_1(by, {})
    ranks = {r["strategy"]: r["graduality_rank"] for r in rows}
    assert ranks == {"Braking": 1, "Haptic": None, "Braking + haptic": 2, "Simulated passivity": 2,
                     "Variable stiffness": 4}
    assert all(r["comfort_rank"] == 1 for r in rows)  # all equal: all first


def test_a_row_of_runs_without_values_has_no_worst():
    from sharewalk.experiments.comparison import strategy_setups

    records = [{"mean_abs_lateral_error_m": None, "max_abs_lateral_error_m": None, "min_clearance_m": None,
                "collisions": 0, "completed": False}]
    row = table_row("lab", "none", strategy_setups()["none"], records)
    assert row["worst_abs_l_y_m"] is None and row["worst_clearance_m"] is None


@pytest.mark.slow
def test_comfort_counts_agree_with_the_device_counters(small):
    """§5.5.1 counts the times the brakes or bracelets are activated: the comfort metric's
    hand-overs on the braked walker are core's braking_actions, its cue onsets core's
    haptic_activations; core's interventions are kept apart (robot_takeovers)."""
    result, _ = small
    for strategy in ("braking", "braking_haptic", "haptic"):
        for m in result.runs["records"][("lab", strategy)]:
            minutes = m["duration_s"] / 60.0
            assert round(m["handovers_per_min"] * minutes) == m.get("braking_actions", 0)
            assert round(m["cue_onsets_per_min"] * minutes) == m.get("haptic_activations", 0)
            assert "interventions" not in m and TAKEOVERS in m


def test_every_strategy_meets_the_same_people(monkeypatch):
    """Paired comparison (issue 20): every strategy's batch draws the same people from the
    same seed, on every plant."""
    from sharewalk.users import population

    seen = []
    init = population.PopulationUser.init

    def spy(self, batch, seed=0, observation=None, walker_offset=0):
        state = init(self, batch, seed, observation, walker_offset)
        seen.append((self.plant, seed, walker_offset, state.traits.pace_mean.copy(), state.traits.response.sigma.copy()))
        return state

    monkeypatch.setattr(population.PopulationUser, "init", spy)
    run_experiment("strategy-comparison", runs=2, seed=7,
                   settings={"comparison": {"maps": ["lab"], "routes_per_map": 1, "duration_s": 0.3,
                                            "strategies": ["none", "haptic", "simulated_passivity",
                                                           "variable_stiffness"]}})
    plants = {s[0] for s in seen}
    assert plants >= {"braked", "diff_drive", "front_steering"}
    for _plant, seed, offset, pace, sigma in seen:
        assert (seed, offset) == (7, 0)
        assert (pace == seen[0][3]).all() and (sigma == seen[0][4]).all()


def test_the_radar_leaves_a_missing_value_out_and_has_no_merit_of_robot_share():
    import numpy as np

    from sharewalk.viz.comparison import RADAR_AXES, radar_values

    keys = [k for k, _ in RADAR_AXES]
    assert "robot_share_percent" not in keys  # a larger robot share is no worse, nor better
    rows = [{k: 2.0 for k in keys}, {**{k: 1.0 for k in keys}, "peak_jerk_mps3": None}]
    v = radar_values(rows)
    j = keys.index("peak_jerk_mps3")
    assert np.isnan(v[1, j]) and v[0, j] == 1.0  # missing is not "0 = best"
    assert np.allclose(np.delete(v[1], j), 0.5)
