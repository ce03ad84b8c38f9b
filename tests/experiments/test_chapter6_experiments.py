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
    lat = {r["controller"]: r["steady |l_y| [m]"] for r in controllers.rows}
    assert lat["controller 1"] < 0.02
    assert lat["controller 1"] < lat["controller 2"] < lat["controller 3"]
    assert max(r["max steady |l_y| [m]"] for r in controllers.rows) < 1.0
    assert controllers.summary["ordering_1_lt_2_lt_3"] and controllers.summary["all_bounded"]
    windows = {r["controller"]: r["robot in control [%]"] for r in controllers.rows}
    assert windows["controller 1"] == 100.0 and windows["controller 3"] < 100.0


def test_passivity_users_population(tmp_path):
    """§6.7 with Table 6.2: the robot never commands a wheel past the user's pace; it
    acts less for cooperative users than for drifting and uncooperative ones."""
    exp = EXPERIMENTS["passivity-users"]
    res = exp.run(runs=1, seed=0, duration=25.0)
    by = {r["user"]: r for r in res.rows}
    assert set(by) == {"cooperative", "drifting", "uncooperative", "drifting, chapter-5 pace"}
    assert res.summary["never_pulled"]
    assert by["cooperative"]["robot in control [%]"] < by["drifting"]["robot in control [%]"]
    assert by["cooperative"]["robot in control [%]"] < by["uncooperative"]["robot in control [%]"]
    assert by["drifting"]["robot windows"] >= 1
    files = write_experiment(res, tmp_path)
    assert {"trajectories.png", "errors.png", "wheels.png"} <= {f.name for f in files}
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["table_6_2"]["alpha"] == 0.37
    # issue 13 part 5: no NaN or null in the summary where the table has a number
    measured = [r["worst measured wheel ratio"] for r in res.rows]
    finite = [m for m in measured[:-1] if math.isfinite(m)]
    assert finite and summary["worst_measured_ratio_steady_pace"] == pytest.approx(max(finite))
    assert summary["worst_measured_ratio_chapter5_pace"] == pytest.approx(measured[-1])
    # and the check against the user's true pace flags exactly the rows above its tolerance
    tol = summary["true_pace_tolerance"]
    assert summary["faster_than_the_user"] == [r["user"] for r in res.rows
                                               if r["worst settled wheel ratio"] > 1 + tol]
    settled = [r["worst settled wheel ratio"] for r in res.rows if math.isfinite(r["worst settled wheel ratio"])]
    assert settled and all(s <= m + 1e-12 for s, m in zip(settled, [r["worst measured wheel ratio"] for r in res.rows
                                                                    if math.isfinite(r["worst settled wheel ratio"])],
                                                       strict=True))
    assert summary["never_faster_than_the_user"] == (not summary["faster_than_the_user"])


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
