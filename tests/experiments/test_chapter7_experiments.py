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
    assert by["rigid"]["end_abs_l_y_m"] < 0.05 and by["rigid"]["rigid_time_percent"] == 100.0
    unc = by["uncooperative"]
    assert unc["rigid_activations"] == 1
    assert unc["max_v_after_handover"] < 0.75
    assert unc["end_abs_l_y_m"] > 0.3 and unc["end_l_y_std_m"] < 0.1  # parallel, off the path
    assert by["cooperative"]["end_kappa_p"] < 0.05 and by["cooperative"]["end_abs_l_y_m"] < 0.05
    assert by["uncooperative"]["mean_kappa_p"] > 10 * by["cooperative"]["mean_kappa_p"]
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
        assert by[variant, "phi_d"]["max_abs_phi_ref_in_stop_deg"] < 1.0
        assert by[variant, "phi_1"]["max_abs_phi_ref_in_stop_deg"] == pytest.approx(90.0, abs=1.0)
        assert by[variant, "phi_2"]["max_abs_phi_ref_in_stop_deg"] == pytest.approx(45.0, abs=0.5)
        assert by[variant, "phi_1"]["backwards_after_restart_m"] == 0.0  # never back, unlike Fig 7.10
    # the wheel at its end stop (60 deg), not beyond, without or with a friction the motors overcome
    for variant in (step, gradual, below):
        assert by[variant, "phi_1"]["max_abs_phi_in_stop_deg"] == pytest.approx(60.0, abs=0.01)
    assert by[above, "phi_1"]["max_abs_phi_in_stop_deg"] < 10.0  # stuck near straight
    extra = {k: r["extra_abs_l_y_after_restart_m"] for k, r in by.items()}
    e_theta = {k: r["max_abs_e_theta_after_restart_deg"] for k, r in by.items()}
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


#: The fit of COOPERATION_TESTERS ran on seed 0; the tests run on seeds it did not use.
HELD_OUT_SEED = 3


@pytest.fixture(scope="module")
def cooperation():
    return EXPERIMENTS["cooperation-index"].run(runs=1, seed=HELD_OUT_SEED)


def _numbers(x):
    """Every leaf of a JSON-like structure."""
    if isinstance(x, dict):
        for v in x.values():
            yield from _numbers(v)
    elif isinstance(x, (list, tuple)):
        for v in x:
            yield from _numbers(v)
    else:
        yield x


def test_cooperation_index_table(cooperation):
    """§7.6.2, Table 7.1 on a held-out seed: the fitted cooperative testers reproduce the
    thesis's I_c within the fit's tolerance; the rows and the summary agree; the ratio of
    the summary is min(cooperative) / max(uncooperative) and the thesis's is 17.1."""
    from sharewalk.experiments.chapter7 import COOPERATION_FIT_TOLERANCE, COOPERATION_TESTERS, TABLE_7_1

    res = cooperation
    rows = {b: [r for r in res.rows if r["behaviour"] == b] for b in TABLE_7_1}
    assert [len(v) for v in rows.values()] == [3, 3]
    s = res.summary
    for b, thesis in TABLE_7_1.items():
        ic = [r["i_c_a2"] for r in rows[b]]
        assert s[f"{b}_I_c"] == ic
        assert [r["thesis_i_c_a2"] for r in rows[b]] == list(thesis)
        for r, t, within in zip(rows[b], thesis, s["within_fit_tolerance"][b], strict=True):
            assert r["relative_error"] == pytest.approx(r["i_c_a2"] / t - 1.0)
            assert within == (abs(r["relative_error"]) <= COOPERATION_FIT_TOLERANCE)
    for r, t in zip(rows["cooperative"], TABLE_7_1["cooperative"], strict=True):
        assert r["i_c_a2"] == pytest.approx(t, rel=COOPERATION_FIT_TOLERANCE)
        assert r["rigid_activations"] == 0  # the thesis: the torque mode is always active
    unc = [r["i_c_a2"] for r in rows["uncooperative"]]
    coop = [r["i_c_a2"] for r in rows["cooperative"]]
    assert s["min_cooperative_over_max_uncooperative"] == pytest.approx(min(coop) / max(unc))
    assert s["thesis_ratio"] == pytest.approx(4.573 / 0.267)
    assert s["cooperative_at_least_ten_times"] == (min(coop) >= 10 * max(unc))
    # the harder push costs more current
    torques = COOPERATION_TESTERS["uncooperative"]
    assert all(unc[i] >= unc[j] for i in range(3) for j in range(3) if torques[i] < torques[j])
    # what is not within the tolerance is said so, test by test
    missing = [r["test"] for b in TABLE_7_1 for r, w in zip(rows[b], s["within_fit_tolerance"][b], strict=True)
               if not w]
    text = " ".join(s["not_reproduced"])
    assert all(t in text for t in missing)
    assert bool(s["reproduced"]) == (len(missing) < 6)
    # no NaN, no null where the table has numbers
    for v in _numbers(s):
        assert v is not None
        if isinstance(v, float):
            assert np.isfinite(v)
    for r in res.rows:
        assert all(v is not None for v in r.values())
    json.dumps(s, allow_nan=False)


def test_cooperation_figures(cooperation, tmp_path):
    paths = write_experiment(cooperation, tmp_path)
    assert {p.name for p in paths} >= {"table.csv", "summary.json", "currents.png", "trajectories.png"}


def test_cooperation_testers_are_deterministic(cooperation):
    """The fitted testers have no random input: a seed the fit did not use gives the same
    I_c as the fit's seed 0 (to rounding)."""
    from sharewalk.experiments.chapter7 import cooperation_index_of

    row = cooperation.rows[4]
    assert cooperation.summary["seed"] == HELD_OUT_SEED
    assert cooperation_index_of("cooperative", cooperation.summary["fitted_testers"]["cooperative_bias_rad"][1],
                                seed=0) == pytest.approx(row["i_c_a2"], rel=1e-9)


def test_sensitivity_of_the_cycloidal_gain(cooperation):
    """(7.16) is cubic near zero, so I_c of a biased cooperative user ~ bias^-8: the
    steady-state model gives -8 at small biases and less at large ones (the cycloid
    saturates); the slopes measured between the runs lie between the predicted exponent
    and predicted + 2 (the friction's bias-independent steering error)."""
    from sharewalk.experiments.chapter7 import SENSITIVITY_EXPONENT, biased_steady_state, cycloid_exponent

    assert SENSITIVITY_EXPONENT == -8.0
    assert cycloid_exponent(1e-4) == pytest.approx(3.0, abs=1e-6)
    assert cycloid_exponent(0.01) == pytest.approx(3.0, abs=1e-3)
    assert cycloid_exponent(0.5) == pytest.approx(2.0)  # x (1 - cos pi) / (x - 0) = 2
    assert biased_steady_state(1e-3)["exponent"] == pytest.approx(-8.0, abs=1e-3)
    ss = biased_steady_state(0.1)
    assert ss["e_theta"] == pytest.approx(np.tan(-ss["phi_d"]) / (0.6 * 2.0))
    assert ss["u_tau"] == pytest.approx(ss["kappa_p"] * -ss["phi_d"])
    assert 10.0 * (ss["phi_d"] + 0.1) + ss["kappa_p"] * ss["phi_d"] == pytest.approx(0.0, abs=1e-12)
    sens = cooperation.summary["sensitivity_7_16"]
    assert sens["predicted_exponent_small_error"] == -8.0
    ic = sens["I_c"]
    assert all(a > b for a, b in zip(ic, ic[1:], strict=False))  # I_c falls as the bias grows
    assert len(sens["local_slopes"]) >= 3
    for sl in sens["local_slopes"]:
        assert sl["predicted"] <= sl["measured"] <= sl["predicted"] + 2.0
        assert sl["within_bracket"]
    assert sens["all_within_bracket"]


def test_sensitivity_without_friction():
    """With the column's Coulomb friction 20 times smaller the friction's steering error
    goes, and the slope from 0.1 to 0.2 rad comes to the pure-bias exponent of the steady
    state (-7.97) within 0.2, closer than with the default friction."""
    from sharewalk.control.stiffness import StiffnessParams, VariableStiffness
    from sharewalk.experiments.chapter7 import (
        FIG_7_7_WAYPOINTS,
        SECTION_7_5_SPEED,
        biased_steady_state,
        cooperation_index_of,
        cooperation_tester,
    )
    from sharewalk.geometry import Path
    from sharewalk.models.motors import MotorParams
    from sharewalk.models.walkers import FrontSteeringHardware, FrontSteeringWalker
    from sharewalk.sim.loop import SimSettings, simulate_walkers
    from sharewalk.users.user import SimulatedUser

    path = Path.from_waypoints(FIG_7_7_WAYPOINTS)
    start = path.evaluate(np.array([0.0]))
    pose = np.array([[start.x[0], start.y[0], start.theta[0]]])
    walker = FrontSteeringWalker(hardware=FrontSteeringHardware(motor=MotorParams(coulomb_friction=0.01)))

    def ic(b):
        r = simulate_walkers(path, walker, SimulatedUser(path, SECTION_7_5_SPEED, cooperation_tester("cooperative", b)),
                             VariableStiffness(path, StiffnessParams(), front_distance=0.6), pose,
                             SimSettings(duration=40.0), seed=0)
        return r.per_walker[0]["cooperation_index_a2"]

    predicted = biased_steady_state(np.sqrt(0.1 * 0.2))["exponent"]
    low = np.log(ic(0.2) / ic(0.1)) / np.log(2.0)
    default = np.log(cooperation_index_of("cooperative", 0.2) / cooperation_index_of("cooperative", 0.1)) / np.log(2.0)
    assert abs(low - predicted) < 0.2
    assert abs(low - predicted) < abs(default - predicted)


def test_fit_of_a_cooperative_tester():
    """fit_cooperation_testers reproduces the stored bias of test 5 (bisection on log I_c);
    a bracket that does not hold the target is reported, not papered over."""
    from sharewalk.experiments.chapter7 import COOPERATION_TESTERS, TABLE_7_1, _fit_one, fit_cooperation_testers

    fit = fit_cooperation_testers(which=(("cooperative", 1),))["cooperative"][0]
    assert fit["reached"]
    assert fit["value"] == pytest.approx(COOPERATION_TESTERS["cooperative"][1], abs=1e-6)
    assert fit["I_c"] == pytest.approx(TABLE_7_1["cooperative"][1], rel=0.01)
    values = [v for v, _ in fit["evaluations"]]
    assert min(values) >= 0.05 and max(values) <= 1.2
    bad = _fit_one("cooperative", 5.096, (0.05, 0.1), seed=0, duration=40.0, rel_tol=0.01, max_iter=5)
    assert not bad["reached"] and bad["value"] is None and "no sign change" in bad["cause"]
    assert len(bad["evaluations"]) == 2
