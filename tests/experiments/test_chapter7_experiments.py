"""Chapter-7 experiments at reduced size: the users of §7.5 (Figs 7.7-7.8), the steering
singularity (Fig 7.10) and the cooperation index (Table 7.1)."""

import json

import numpy as np
import pytest

from sharewalk.experiments import EXPERIMENTS, write_experiment

pytestmark = pytest.mark.slow  # whole experiments (tens of seconds): left out by -m 'not slow'


@pytest.fixture(scope="module")
def users():
    return EXPERIMENTS["stiffness-users"].run(runs=1, seed=0, duration=32.0)


def test_section_7_5_users(users):
    """§7.5: the rigid controller rejects the constant torque and follows the path; with
    variable stiffness the uncooperative user ends parallel to the path, V stays bounded
    and the motors never return to the rigid mode after the first hand-over; the
    cooperative user's stiffness kappa_p tends to 0."""
    by = {r["user"]: r for r in users.rows}
    assert by["rigid"]["end |l_y| [m]"] < 0.05 and by["rigid"]["rigid time [%]"] == 100.0
    unc = by["uncooperative"]
    assert unc["rigid activations"] == 1
    assert unc["max V after hand-over"] < 0.75
    assert unc["end |l_y| [m]"] > 0.3 and unc["end |l_y| std [m]"] < 0.1  # parallel, off the path
    assert by["cooperative"]["end kappa_p"] < 0.05 and by["cooperative"]["end |l_y| [m]"] < 0.05
    assert by["uncooperative"]["mean kappa_p"] > 10 * by["cooperative"]["mean kappa_p"]
    assert all(users.summary[k] for k in ("rigid_follows_the_path", "uncooperative_parallel",
                                          "uncooperative_single_rigid_phase", "uncooperative_V_bounded",
                                          "cooperative_kappa_p_to_zero"))


def test_users_figures(users, tmp_path):
    files = write_experiment(users, tmp_path)
    assert {"trajectories.png", "kappa_p.png", "steering.png"} <= {f.name for f in files}
    assert json.loads((tmp_path / "summary.json").read_text())["parameters"]["V_out"] == 0.75


def test_steering_singularity():
    """§7.6.1: while the user stands still, phi_d stays bounded while phi_1 goes to 90 deg
    (and phi_2 to its 45 deg saturation); after the restart the proposed law deviates
    least from the path."""
    res = EXPERIMENTS["steering-singularity"].run(runs=1, seed=0, duration=19.0)
    by = {r["steering"]: r for r in res.rows}
    assert by["phi_d"]["max |phi_ref| in the stop [deg]"] < 5.0
    assert by["phi_1"]["max |phi_ref| in the stop [deg]"] == pytest.approx(90.0, abs=1.0)
    assert by["phi_2"]["max |phi_ref| in the stop [deg]"] == pytest.approx(45.0, abs=0.5)
    assert by["phi_1"]["max |phi| in the stop [deg]"] > 55.0  # the wheel is at its stop
    extra = {k: r["extra |l_y| after restart [m]"] for k, r in by.items()}
    assert extra["phi_d"] < extra["phi_2"] < extra["phi_1"]
    assert res.summary["phi_d_bounded_in_stop"] and res.summary["phi_1_near_90_in_stop"]
    assert res.summary["phi_d_deviates_least"]


def test_cooperation_index():
    """§7.6.2, Table 7.1: cooperative runs have I_c at least ten times the uncooperative
    ones; the uncooperative runs cost more current the harder the user pushes."""
    res = EXPERIMENTS["cooperation-index"].run(runs=1, seed=0, duration=20.0)
    unc = [r["I_c [A^-2]"] for r in res.rows if r["behaviour"] == "uncooperative"]
    coop = [r["I_c [A^-2]"] for r in res.rows if r["behaviour"] == "cooperative"]
    assert len(unc) == len(coop) == 3
    assert min(coop) >= 10 * max(unc)
    assert unc[0] > unc[1] > unc[2]  # 0.8, 1.0, 1.2 N m
    assert res.summary["cooperative_at_least_ten_times"]
    assert np.isfinite(res.summary["min_cooperative_over_max_uncooperative"])
