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
    (and phi_2 to its 45 deg saturation); after a one-step restart the proposed law
    deviates least from the path. With a 0.5 m/s^2 stop and restart the phi_1/phi_2
    penalty is negligible, and the standstill steering friction (below or above the
    motors' torque) does not bring it back (what the summary says is not reproduced)."""
    res = EXPERIMENTS["steering-singularity"].run(runs=1, seed=0, duration=19.0)
    by = {(r["restart"], r["steering"]): r for r in res.rows}
    step, gradual = "one-step restart", "0.5 m/s^2 restart"
    below, above = (f"0.5 m/s^2 restart, standstill friction {t} N m" for t in (5, 12))
    assert {v for v, _ in by} == {step, gradual, below, above}
    for variant in (step, gradual, below, above):
        assert by[variant, "phi_d"]["max |phi_ref| in the stop [deg]"] < 1.0
        assert by[variant, "phi_1"]["max |phi_ref| in the stop [deg]"] == pytest.approx(90.0, abs=1.0)
        assert by[variant, "phi_2"]["max |phi_ref| in the stop [deg]"] == pytest.approx(45.0, abs=0.5)
        assert by[variant, "phi_1"]["backwards after restart [m]"] == 0.0  # never back, unlike Fig 7.10
    # the wheel at its end stop (60 deg), not beyond, without or with a friction the motors overcome
    for variant in (step, gradual, below):
        assert by[variant, "phi_1"]["max |phi| in the stop [deg]"] == pytest.approx(60.0, abs=0.01)
    assert by[above, "phi_1"]["max |phi| in the stop [deg]"] < 10.0  # stuck near straight
    extra = {k: r["extra |l_y| after restart [m]"] for k, r in by.items()}
    e_theta = {k: r["max |e_theta| after restart [deg]"] for k, r in by.items()}
    # one-step restart: centimetres and degrees, phi_d least
    assert extra[step, "phi_d"] < 0.001 < 0.02 < extra[step, "phi_2"] < extra[step, "phi_1"]
    assert e_theta[step, "phi_d"] < 0.1 < 3.0 < e_theta[step, "phi_2"] < e_theta[step, "phi_1"]
    # 0.5 m/s^2: below 1 mm and 0.5 deg, with and without the standstill friction
    for variant in (gradual, below, above):
        for law in ("phi_1", "phi_2"):
            assert extra[variant, law] < 0.001 and e_theta[variant, law] < 0.5
    s = res.summary
    assert s["phi_d_bounded_in_stop"] and s["phi_1_near_90_in_stop"] and s["phi_d_deviates_least"]
    assert s["penalty_only_with_one_step_restart"] and not s["standstill_friction_restores_penalty"]
    assert s["extra_l_y_after_restart_m"][step]["phi_1"] == pytest.approx(extra[step, "phi_1"], abs=1e-5)
    assert s["velocity_mode_torque_per_wheel_nm"] == pytest.approx(9.36)
    assert 5.0 < s["velocity_mode_torque_per_wheel_nm"] < 12.0  # the two frictions straddle it
    assert s["reproduced"] and s["not_reproduced"]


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
