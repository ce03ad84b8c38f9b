"""Scenario files: validation with key paths, defaults in one place."""

import copy
import math
from pathlib import Path as FsPath

import pytest

import sharewalk
from sharewalk.control import AttitudeLawParams
from sharewalk.sim.scenario import ScenarioError, config_model, parse_scenario

ROOT = FsPath(__file__).resolve().parents[2]

BASE = {
    "sim": {"dt_s": 0.007, "duration_s": 2.0, "seed": 1},
    "path": {"waypoints": [[0, 0], [4, 1], [8, 0], [12, 2]]},
    "vehicle": {"model": "unicycle", "pose": [0.0, 0.3, 5.0], "axle_length_m": 0.56, "wheel_radius_m": 0.1},
    "user": {"model": "drift", "speed": {"profile": "constant", "mean_mps": 0.8}},
    "controller": {"strategy": "path_following"},
}


def with_(**changes):
    d = copy.deepcopy(BASE)
    for key, value in changes.items():
        sec, _, name = key.partition("__")
        if value is None:
            d[sec].pop(name, None)
        else:
            d[sec][name] = value
    return d


def problems(data):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data, source="x.toml")
    return info.value


def test_base_scenario_parses_with_thesis_defaults():
    sc = parse_scenario(copy.deepcopy(BASE))
    assert sc.settings.dt == 0.007 and sc.seed == 1
    assert sc.pose[2] == pytest.approx(math.radians(5.0))
    assert sc.controller.params == AttitudeLawParams()
    assert sc.controller.params.kappa == 4.0  # §6.6


@pytest.mark.parametrize("changes, key, expected", [
    ({"sim__dt_s": 0.0}, "sim.dt_s", "greater than or equal to 0.0001"),
    ({"sim__dt_s": -0.1}, "sim.dt_s", "greater than or equal to 0.0001"),
    ({"sim__dt_s": "fast"}, "sim.dt_s", "valid number"),
    ({"sim__seed": 1.5}, "sim.seed", "integer"),
    ({"controller__no_such_key": 1}, "controller.no_such_key", "unknown key"),
    ({"controller__kappa": -1.0}, "controller.kappa", "greater than 0"),
    ({"controller__kappa": True}, "controller.kappa", "valid number"),
    ({"controller__strategy": "telepathy"}, "controller.strategy", "expected one of"),
    ({"controller__law": "magic"}, "controller.law", "expected one of"),
    ({"path__waypoints": [[0, 0]]}, "path.waypoints", "at least 2"),
    ({"path__waypoints": [[0, 0], [0, "a"]]}, "path.waypoints[1][1]", "valid number"),
    ({"vehicle__model": "hovercraft"}, "vehicle.model", "expected one of"),
    ({"vehicle__pose": [0, 0]}, "vehicle.pose", "theta_deg"),
    ({"vehicle__axle_length_m": 0}, "vehicle.axle_length_m", "greater than 0"),
    ({"user__model": None}, "user.model", "missing"),
    ({"user__sigma_radps": -1.0}, "user.sigma_radps", "greater than or equal"),
])
def test_invalid_values_name_the_key_path(changes, key, expected):
    err = problems(with_(**changes))
    assert any(k == key and expected in msg for k, msg in err.problems), err.problems
    assert str(err).startswith("x.toml: ")


def test_speed_profile_errors_are_nested():
    d = with_()
    d["user"]["speed"] = {"profile": "oscillating", "mean_mps": 0.5, "amplitude_mps": 0.8}
    err = problems(d)
    assert ("user.speed.amplitude_mps", pytest.approx) and any(k == "user.speed.amplitude_mps" for k, _ in err.problems)


def test_unknown_section_and_all_problems_at_once():
    d = with_(sim__dt_s=-1.0, controller__kappa=0.0)
    d["extra"] = {}
    err = problems(d)
    keys = [k for k, _ in err.problems]
    assert {"extra", "sim.dt_s", "controller.kappa"} <= set(keys)


def test_braked_walker_cannot_take_path_following():
    err = problems(with_(vehicle__model="braked"))
    assert any(k == "controller.strategy" and "braked" in m for k, m in err.problems)


def test_degree_keys_are_generated_from_radian_fields():
    model = config_model(sharewalk.models.WalkerGeometry)
    assert "max_steering_deg" in model.model_fields
    assert model.model_fields["max_steering_deg"].default == pytest.approx(60.0)


def test_load_scenario_reports_toml_errors(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("[sim\ndt_s = 1")
    with pytest.raises(ScenarioError, match="broken.toml: invalid TOML"):
        sharewalk.load_scenario(f)
    with pytest.raises(ScenarioError, match="cannot read"):
        sharewalk.load_scenario(tmp_path / "missing.toml")


@pytest.mark.parametrize("path", sorted((ROOT / "scenarios").glob("*.toml")), ids=lambda p: p.stem)
def test_example_scenarios_run(path):
    sc = sharewalk.load_scenario(path)
    short = sc.replace(settings=sc.settings.__class__(dt=sc.settings.dt, duration=3.0))
    r = sharewalk.simulate(short)
    assert r.metrics["duration_s"] > 0


def test_simulated_passivity_scenario_keys_and_metrics():
    """Issue 4 contract: vehicle "diff_drive" with motor_time_constant_s and
    encoder_noise_mps, strategy "simulated_passivity" with the Table 6.2 keys, and the
    chapter-6 metrics."""
    d = with_(vehicle__model="diff_drive", vehicle__motor_time_constant_s=0.05, vehicle__encoder_noise_mps=0.0,
              controller__strategy="simulated_passivity", controller__alpha=0.5, controller__omega_threshold_radps=0.1,
              controller__theta_q1_deg=6.0, controller__theta_q2_deg=12.0, controller__robot_window_s=1.5,
              controller__user_window_max_s=3.0, controller__adaptive_user_window=False, controller__a1=1.0,
              controller__a2=1.0, controller__a3=1.0, controller__kappa=3.0, controller__kappa_x=1.0,
              controller__approach_gain=1.0, sim__duration_s=6.0)
    sc = parse_scenario(d)
    assert sc.walker.hardware.motor_time_constant == 0.05 and sc.walker.hardware.encoder_noise == 0.0
    p = sc.controller.params
    assert (p.alpha, p.robot_window, p.user_window_max, p.adaptive_user_window) == (0.5, 1.5, 3.0, False)
    assert p.theta_q2 == pytest.approx(math.radians(12.0)) and p.omega_threshold == 0.1
    assert sc.controller.axle_length == sc.walker.geometry.axle_length  # b of (2.2), slip 2
    m = sharewalk.simulate(sc).metrics
    for key in ("robot_time_fraction", "robot_windows", "max_wheel_speed_ratio", "mean_speed_ratio",
                "speed_estimate_rmse_mps"):
        assert key in m
    assert m["max_wheel_speed_ratio"] <= 1.0 + 1e-9


@pytest.mark.parametrize(("changes", "key", "expected"), [
    ({"vehicle__motor_time_constant_s": 0.0}, "vehicle.motor_time_constant_s", "greater than 0"),
    ({"vehicle__encoder_noise_mps": "x"}, "vehicle.encoder_noise_mps", "valid number"),
    ({"controller__alpha": 1.5}, "controller.alpha", "less than or equal"),
    ({"controller__theta_q1_deg": 20.0}, "controller.theta_q2_deg", "greater than theta_q1_deg"),
    ({"controller__adaptive_user_window": 1}, "controller.adaptive_user_window", "valid boolean"),
])
def test_simulated_passivity_bad_values_name_the_key(changes, key, expected):
    d = with_(vehicle__model="diff_drive", controller__strategy="simulated_passivity", **changes)
    err = problems(d)
    assert any(k == key and expected in msg for k, msg in err.problems), err.problems


def test_motor_keys_belong_to_the_diff_drive_only():
    err = problems(with_(vehicle__motor_time_constant_s=0.1))
    assert any(k == "vehicle.motor_time_constant_s" and "unknown key" in m for k, m in err.problems)
    err = problems(with_(vehicle__model="braked", controller__strategy="simulated_passivity"))
    assert any(k == "controller.strategy" and "motor_right" in m for k, m in err.problems)


def _front(**changes):
    d = with_(vehicle__model="front_steering", controller__strategy="variable_stiffness", sim__duration_s=3.0)
    for key, value in changes.items():
        sec, _, name = key.partition("__")
        d[sec][name] = value
    return d


def test_variable_stiffness_scenario_keys_and_metrics():
    """Issue 5 contract: vehicle "front_steering" with front_distance_m, front_track_m and
    [vehicle.motor]; strategies "variable_stiffness"/"rigid_steering" with the §7.5 keys;
    the steering-torque users; the chapter-7 metrics."""
    d = _front(vehicle__front_distance_m=0.65, vehicle__front_track_m=0.45,
               vehicle__motor={"n_g": 30.0, "current_limit_a": 1.5, "coulomb_friction": 0.1},
               controller__kappa_x=1.0, controller__kappa_theta=2.0, controller__kappa_phi=10.0,
               controller__m_phi=2.0, controller__u_v_law="simple", controller__kappa_p_max=2.0,
               controller__kappa_v_max=0.2, controller__stiffness_theta_deg=60.0, controller__v_in=0.1,
               controller__v_out=0.5, controller__current_limit_a=1.0, controller__approach_gain=0.5,
               user__model="steer_torque_constant", user__torque_nm=0.4)
    sc = parse_scenario(d)
    assert sc.walker.geometry.front_distance == 0.65 and sc.walker.hardware.motor.n_g == 30.0
    assert sc.walker.hardware.motor.current_limit == 1.5
    assert sc.controller.front_distance == 0.65
    p = sc.controller.params
    assert (p.u_v_law, p.v_in, p.v_out, p.current_limit) == ("simple", 0.1, 0.5, 1.0)
    assert p.stiffness_theta == pytest.approx(math.radians(60.0))
    m = sharewalk.simulate(sc).metrics
    for key in ("cooperation_index_a2", "rigid_time_fraction", "rigid_activations", "max_steering_deg",
                "mean_kappa_p"):
        assert key in m
    rigid = parse_scenario(_front(controller__strategy="rigid_steering", user__model="steer_torque_straighten",
                                  user__gain_nm_per_rad=5.0))
    assert sharewalk.simulate(rigid).metrics["rigid_time_fraction"] == 1.0


@pytest.mark.parametrize(("changes", "key", "expected"), [
    ({"vehicle__motor": {"n_g": -1.0}}, "vehicle.motor.n_g", "greater than 0"),
    ({"vehicle__motor": {"R_s": "a"}}, "vehicle.motor.R_s", "valid number"),
    ({"vehicle__motor": {"warp": 1}}, "vehicle.motor.warp", "unknown key"),
    ({"controller__v_out": 0.1}, "controller.v_out", "greater than v_in"),
    ({"controller__u_v_law": "magic"}, "controller.u_v_law", "full"),
    ({"controller__stiffness_theta_deg": 120.0}, "controller.stiffness_theta_deg", "less than or equal"),
    ({"user__model": "steer_torque_cooperative", "user__gain_nm_per_rad": -2.0}, "user.gain_nm_per_rad",
     "greater than or equal"),
])
def test_variable_stiffness_bad_values_name_the_key(changes, key, expected):
    err = problems(_front(**changes))
    assert any(k == key and expected in msg for k, msg in err.problems), err.problems


def test_steering_torque_users_need_a_steering_column():
    err = problems(with_(user__model="steer_torque_constant"))
    assert any(k == "user.model" and "front_steering" in m for k, m in err.problems)
    err = problems(with_(controller__strategy="variable_stiffness"))
    assert any(k == "controller.strategy" and "steer_mode" in m for k, m in err.problems)


def test_the_cooperative_user_steers_the_walker_they_push():
    """The cooperative user's phi_d assumes the vehicle's front distance unless the file
    says otherwise."""
    sc = parse_scenario(_front(vehicle__front_distance_m=0.9, user__model="steer_torque_cooperative"))
    assert sc.user.steering.front_distance == 0.9
    sc = parse_scenario(_front(vehicle__front_distance_m=0.9, user__model="steer_torque_cooperative",
                               user__front_distance_m=0.7))
    assert sc.user.steering.front_distance == 0.7
