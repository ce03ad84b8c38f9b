"""sharewalk replay: a strategy run offline over a bag's odometry; round trips and bad bags."""

import copy
import json
import re

import numpy as np
import pyarrow.parquet as pq
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer

from sharewalk.cli import main
from sharewalk.ros import export
from sharewalk.ros.export import bag_messages
from sharewalk.ros.messages import Builder

pytestmark = pytest.mark.slow


def replay(capsys, bag, scenario, out, *extra):
    capsys.readouterr()
    code = main(["replay", str(bag), "--scenario", str(scenario), "--out", str(out), "--json", *extra])
    captured = capsys.readouterr()
    return code, (json.loads(captured.out) if code == 0 else None), captured.err


@pytest.mark.parametrize("bag", ["run.mcap", "run_bag"])
def test_an_exported_run_replays_to_the_commands_it_applied(braked_run, tmp_path, capsys, bag):
    """§5.3.2: the braking and haptic guidance with the 100 ms actuation delay."""
    scenario, out, log, metrics = braked_run
    if bag == "run_bag":
        assert main(["export", str(out), "--format", "rosbag2"]) == 0
    code, got, err = replay(capsys, out / bag, scenario, tmp_path / "r")
    assert code == 0, err
    table = pq.read_table(tmp_path / "r" / "replay.parquet")
    assert table.schema.field("t").metadata[b"unit"] == b"s" and table.schema.field("l_y").metadata[b"unit"] == b"m"
    t = {k: table.column(k).to_numpy() for k in table.column_names}
    active = log["active"][:, 0] > 0.5
    np.testing.assert_array_equal(t["applied_authority"], log["authority"][active, 0])  # exactly
    np.testing.assert_array_equal(t["applied.brake"], log["act.brake"][active, 0])
    np.testing.assert_array_equal(t["applied.bracelet"], log["act.bracelet"][active, 0])
    np.testing.assert_array_equal(t["ctrl.q"], log["ctrl.q"][active, 0])  # the hybrid state too
    np.testing.assert_allclose(t["theta"], log["theta"][active, 0], rtol=0, atol=1e-12)
    assert np.any(t["applied.brake"] != 0) and np.any(t["applied.bracelet"] != 0)
    # what was commanded reaches the brakes 14 steps (0.098 s of 0.1 s at 7 ms) later
    delay = round(0.1 / 0.007)
    np.testing.assert_array_equal(t["applied.brake"][delay:], t["cmd.brake"][:-delay])
    assert not np.array_equal(t["applied.brake"], t["cmd.brake"])
    assert got["agreement_authority"] == got["agreement_actuators_brake"] == 1.0
    assert got["max_abs_diff_actuators_bracelet"] == 0.0
    for key in ("robot_authority_fraction", "interventions", "braking_actions", "haptic_activations",
                "mean_abs_lateral_error_m", "max_abs_lateral_error_m", "mean_abs_attitude_error_deg"):
        assert got[key] == pytest.approx(metrics[key], rel=1e-9, abs=1e-12), key
    assert json.loads((tmp_path / "r" / "metrics.json").read_text())["units"]["x"] == "m"


def test_another_strategy_replays_over_the_same_walk(braked_run, tmp_path, capsys):
    scenario, out, log, metrics = braked_run
    code, got, err = replay(capsys, out / "run.mcap", scenario, tmp_path / "r", "--strategy", "braking",
                            "--table", "csv")
    assert code == 0, err
    assert got["strategy"] == "braking" and "haptic_activations" not in got
    assert got["mean_abs_lateral_error_m"] == pytest.approx(metrics["mean_abs_lateral_error_m"], rel=1e-9)
    header = (tmp_path / "r" / "replay.csv").read_text().splitlines()[0]
    assert header.startswith("t [s],x [m],y [m],theta [rad]") and "applied.brake" in header
    code, none, _ = replay(capsys, out / "run.mcap", scenario, tmp_path / "n", "--strategy", "none")
    assert code == 0 and none["robot_authority_fraction"] == 0.0 and none["agreement_authority"] < 1.0
    code, _, err = replay(capsys, out / "run.mcap", scenario, tmp_path / "x", "--strategy", "nope")
    assert code == 2 and "--strategy" in err and not (tmp_path / "x").exists()


def test_a_batch_walker_replays_from_its_estimate(estimated_run, tmp_path, capsys):
    scenario, out, log, _ = estimated_run
    code, got, err = replay(capsys, out / "run_bag", scenario, tmp_path / "r", "--walker", "1")
    assert code == 0, err
    assert got["odometry_topic"] == "/walker_1/odom/estimate"
    assert got["messages"] == int((log["active"][:, 1] > 0.5).sum())
    # path following always hands the robot all authority: compare what depends on the pose seen
    t = pq.read_table(tmp_path / "r" / "replay.parquet").to_pydict()
    active = log["active"][:, 1] > 0.5
    np.testing.assert_allclose(t["theta"], log["est.theta"][active, 1], rtol=0, atol=1e-12)  # 365 deg, not 5
    for col in ("ctrl.l_y", "ctrl.theta_tilde", "ctrl.e_theta", "ctrl.s"):
        np.testing.assert_allclose(t[col], log[col][active, 1], rtol=0, atol=1e-9, err_msg=col)
    assert log["est.theta"][0, 1] > np.pi and np.ptp(t["ctrl.theta_tilde"]) > 0.1  # (not vacuous: they move)
    code, _, err = replay(capsys, out / "run_bag", scenario, tmp_path / "q", "--walker", "7")
    assert code == 2 and "/walker_7/odom" in err and "no odometry topic" in err


def write_bag(folder, items, extra=None, storage=StoragePlugin.MCAP):
    """A rosbag2 folder (MCAP storage) of ``(topic, type, stamp, message)`` items."""
    b = Builder()
    conns = {}
    with Writer(folder, version=9, storage_plugin=storage) as w:
        if extra is not None:
            extra(w)
        for topic, kind, ns, msg in items:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, kind, typestore=b.store)
            w.write(conns[topic], ns, b.serialize(msg))
    return folder


def exported(braked_run):
    _, out, log, _ = braked_run
    desc = json.loads((out / "run.json").read_text())
    return list(bag_messages(log, desc))


def test_bad_bags_exit_2_naming_the_file_and_topic_and_write_nothing(braked_run, tmp_path, capsys):
    scenario, out, _, _ = braked_run
    items = exported(braked_run)
    cases = {}
    cases["no odometry"] = (write_bag(tmp_path / "no_odom", [i for i in items if i[0] != "/odom"]),
                            "/odom", "no odometry topic")
    cases["no path"] = (write_bag(tmp_path / "no_plan", [i for i in items if i[0] != "/plan"]), "/plan",
                        "missing planned path")

    def custom(w):
        c = w.add_connection("/walker_status", "acme_msgs/msg/Status", msgdef="float64 value",
                             rihs01="RIHS01_" + "0" * 64)
        w.write(c, items[0][2], b"\x00\x01\x00\x00" + bytes(8))

    cases["unknown type"] = (write_bag(tmp_path / "unknown", items, custom), "/walker_status",
                             "unknown message type 'acme_msgs/msg/Status'")
    odom = [i for i in items if i[0] == "/odom"]
    swapped = [i for i in items if i[0] != "/odom"] + odom[:10] + [odom[11], odom[10]] + odom[12:]
    cases["written out of order"] = (write_bag(tmp_path / "order", swapped), "/odom", "non-monotonic stamps")
    b = Builder()
    back = odom[:10] + [(t, k, ns, b.odometry(ns - 10**9, "odom", "base_link", 0.0, 0.3, 0.1, 0.0, 0.0))
                        for t, k, ns, _ in odom[10:11]] + odom[11:]
    cases["header stamps back"] = (write_bag(tmp_path / "header", [i for i in items if i[0] != "/odom"] + back),
                                   "/odom", "non-monotonic header stamps")
    auth = [i for i in items if i[0] == "/authority"]
    cases["commands out of order"] = (write_bag(tmp_path / "auth", [i for i in items if i[0] != "/authority"]
                                                + auth[:5] + [auth[6], auth[5]] + auth[7:]),
                                      "/authority", "non-monotonic stamps")
    cases["sqlite3 out of order"] = (write_bag(tmp_path / "sqlite", swapped, storage=StoragePlugin.SQLITE3),
                                     "/odom", "non-monotonic stamps")

    def with_covariance(name, index, value):
        odometry = copy.deepcopy(odom)
        for _, _, _, msg in odometry[3:]:
            msg.pose.covariance[index] = value
        return write_bag(tmp_path / name, [i for i in items if i[0] != "/odom"] + odometry)

    cases["NaN covariance"] = (with_covariance("nan", 35, np.nan), "/odom", "non-finite pose covariance")
    cases["negative variance"] = (with_covariance("neg", 7, -1e-3), "/odom", "negative variance")
    cases["asymmetric covariance"] = (with_covariance("asym", 5, 1e-3), "/odom", "asymmetric pose covariance")
    data = (out / "run.mcap").read_bytes()
    (tmp_path / "truncated.mcap").write_bytes(data[: len(data) // 2])
    cases["truncated"] = (tmp_path / "truncated.mcap", "", "truncated or damaged")
    (tmp_path / "empty.mcap").write_bytes(b"")
    cases["empty file"] = (tmp_path / "empty.mcap", "", "cannot read the bag")
    for name, (bag, topic, message) in cases.items():
        target = tmp_path / f"out_{name.replace(' ', '_')}"
        code, _, err = replay(capsys, bag, scenario, target)
        assert code == 2, name
        assert str(bag) in err and topic in err and message in err, (name, err)
        assert "Traceback" not in err and not target.exists(), name


def test_the_order_check_reads_the_files_metadata_lists(braked_run, tmp_path, capsys):
    """A file beside the bag that metadata.yaml does not list is no part of it; an
    in-order sqlite3 rosbag2 replays as its MCAP twin does."""
    scenario, out, _, _ = braked_run
    items = exported(braked_run)
    bag = write_bag(tmp_path / "bag", items)
    odom = [i for i in items if i[0] == "/odom"]
    stray = write_bag(tmp_path / "stray", odom[:3] + [odom[4], odom[3]])
    (bag / "notes.mcap").write_bytes(next(stray.glob("*.mcap")).read_bytes())
    code, got, err = replay(capsys, bag, scenario, tmp_path / "r")
    assert code == 0, err
    code, lite, err = replay(capsys, write_bag(tmp_path / "lite", items, storage=StoragePlugin.SQLITE3), scenario,
                             tmp_path / "s")
    assert code == 0, err
    assert lite["agreement_authority"] == got["agreement_authority"] == 1.0


def test_a_probabilistic_run_replays_from_its_full_covariance(tmp_path, capsys):
    """§8 (the probabilistic approach of chapter 8 over the EKF): the strategy reads the
    pose covariance, x-yaw and y-yaw included; the replay over the estimate topic gives
    the covariance-derived signals of the run."""
    text = (ROOT / "scenarios" / "probabilistic_open.toml").read_text()
    scenario = tmp_path / "probabilistic.toml"
    scenario.write_text(re.sub(r"duration_s = [0-9.]+", "duration_s = 2.0", text, count=1))
    from sharewalk.ros.export import export_run
    from sharewalk.sim.scenario import load_scenario, simulate

    parsed = load_scenario(scenario)
    result = simulate(parsed)
    export_run(tmp_path / "run", "mcap", result=result, scenario=parsed)
    code, got, err = replay(capsys, tmp_path / "run" / "run.mcap", scenario, tmp_path / "r")
    assert code == 0 and got["odometry_topic"] == "/odom/estimate", err
    t = pq.read_table(tmp_path / "r" / "replay.parquet").to_pydict()
    active = result.log["active"][:, 0] > 0.5
    log = {k: v[active, 0] for k, v in result.log.items()}
    assert np.abs(log["est.P_xtheta"]).max() > 0  # the cross terms are there to be lost
    np.testing.assert_array_equal(t["applied_authority"], log["authority"])
    for col in ("ctrl.q", "ctrl.p_gamma1", "ctrl.p_gamma2", "ctrl.vdot_std", "ctrl.l_y", "ctrl.theta_tilde"):
        np.testing.assert_allclose(t[col], log[col], rtol=0, atol=1e-12, err_msg=col)
    assert np.ptp(t["ctrl.p_gamma1"]) > 0.01  # (the reliability moves: the check is not vacuous)


def test_a_replanned_run_writes_each_path_and_is_refused(tmp_path, capsys):
    """§3.3: a re-planned walk has each adopted path on /plan when it was adopted; the
    replay refuses it (exit 2): it would not reproduce the path switches."""
    text = (ROOT / "scenarios" / "replanning_crossing.toml").read_text()
    scenario = tmp_path / "crossing.toml"
    scenario.write_text(re.sub(r"duration_s = [0-9.]+", "duration_s = 6.0", text, count=1))
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from sharewalk.io.run_description import stamp_ns
    from sharewalk.ros.export import export_run
    from sharewalk.sim.scenario import load_scenario, simulate

    parsed = load_scenario(scenario)
    result = simulate(parsed)
    events = [e for e in result.info["replan_events"] if e["kind"] == "replan"]
    assert len(events) == 1
    bag = export_run(tmp_path / "run", "mcap", result=result, scenario=parsed)
    with open(bag, "rb") as f:
        plans = [(msg.log_time, d) for _, _, msg, d in make_reader(f, decoder_factories=[DecoderFactory()])
                 .iter_decoded_messages(topics=["/plan"])]
    assert [ns for ns, _ in plans] == [stamp_ns(0.0), stamp_ns(events[0]["t"])]
    for (_, msg), path in zip(plans, (parsed.path, events[0]["path"]), strict=True):
        np.testing.assert_allclose([p.pose.position.x for p in msg.poses], path.samples.x, atol=1e-12)
        np.testing.assert_allclose([p.pose.position.y for p in msg.poses], path.samples.y, atol=1e-12)
    assert np.abs(events[0]["path"].samples.y).max() > 0.5  # (a detour: another path than the first)
    code, _, err = replay(capsys, bag, scenario, tmp_path / "r")
    assert code == 2 and "/plan" in err and "re-planned during the run" in err and str(bag) in err, err
    assert not (tmp_path / "r").exists()
    from sharewalk.errors import InputError
    from sharewalk.experiments.base import ExperimentResult

    with pytest.raises(InputError, match="re-planned during the run: the path at t = 0"):  # (no scenario there)
        export.export_experiment(ExperimentResult("x", "t", [], [], {}, runs={"crossing": result}), tmp_path, "mcap")


def test_a_walk_on_another_path_is_refused(braked_run, tmp_path, capsys):
    scenario, out, _, _ = braked_run
    other = tmp_path / "other.toml"
    other.write_text(scenario.read_text().replace("[12, 2]", "[12, 6]"))
    code, _, err = replay(capsys, out / "run.mcap", other, tmp_path / "r")
    assert code == 2 and "/plan" in err and str(other) in err and not (tmp_path / "r").exists()


ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name, exact, close", [
    ("simulated_passivity_lab", ("applied_authority", "applied.motor_right", "applied.motor_left"), ()),
    ("variable_stiffness_section_7_5", ("applied.steer_mode",), ("applied_authority", "applied.steer_rate",
                                                                 "applied.steer_torque")),
])
def test_hidden_walker_sensors_come_from_the_hardware_topics(tmp_path, capsys, name, exact, close):
    """The diff-drive's encoders and drive feedback (§6, passivity) and the steering
    column's angle and rate (§7.5, variable stiffness) replay from P/hardware/*."""
    text = (ROOT / "scenarios" / f"{name}.toml").read_text()
    scenario = tmp_path / f"{name}.toml"
    scenario.write_text(__import__("re").sub(r"duration_s = [0-9.]+", "duration_s = 4.0", text, count=1))
    from sharewalk.ros.export import export_run
    from sharewalk.sim.scenario import load_scenario, simulate

    out = tmp_path / "run"
    parsed = load_scenario(scenario)
    result = simulate(parsed)
    export_run(out, "mcap", result=result, scenario=parsed)
    code, got, err = replay(capsys, out / "run.mcap", scenario, tmp_path / "r")
    assert code == 0, err
    t = pq.read_table(tmp_path / "r" / "replay.parquet").to_pydict()
    log = {k: v[result.log["active"][:, 0] > 0.5, 0] for k, v in result.log.items()}
    recorded = {"applied_authority": log["authority"],
                **{f"applied.{k[4:]}": log[k] for k in log if k.startswith("act.")}}
    for col in exact:
        np.testing.assert_array_equal(t[col], recorded[col], err_msg=col)
    for col in close:
        np.testing.assert_allclose(t[col], recorded[col], rtol=0, atol=1e-10, err_msg=col)
    # without the walker's own sensors the replay does not match: they matter
    items = [i for i in list(bag_messages({k: v[:, None] for k, v in log.items()},
                                          json.loads((out / "run.json").read_text())))
             if not i[0].startswith("/hardware/")]
    code, blind, err = replay(capsys, write_bag(tmp_path / "blind", items), scenario, tmp_path / "b")
    assert code == 0, err
    blind_t = pq.read_table(tmp_path / "b" / "replay.parquet").to_pydict()
    assert any(not np.allclose(blind_t[c], recorded[c], rtol=0, atol=1e-10) for c in (*exact, *close))
