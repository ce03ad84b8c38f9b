"""sharewalk replay: a strategy run offline over a bag's odometry; round trips and bad bags."""

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer

from sharewalk.cli import main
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
    assert got["agreement_authority"] == 1.0
    code, _, err = replay(capsys, out / "run_bag", scenario, tmp_path / "q", "--walker", "7")
    assert code == 2 and "/walker_7/odom" in err and "no odometry topic" in err


def write_bag(folder, items, extra=None):
    """A rosbag2 folder (MCAP storage) of ``(topic, type, stamp, message)`` items."""
    b = Builder()
    conns = {}
    with Writer(folder, version=9, storage_plugin=StoragePlugin.MCAP) as w:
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
