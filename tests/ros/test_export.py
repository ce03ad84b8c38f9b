"""sharewalk export: bags of standard messages, read back with independent readers.

MCAP files written by rosbags are read with ``mcap`` and its ROS 2 decoder
(``mcap_ros2``); rosbag2 folders with rosbags' own reader (and their MCAP storage with
``mcap`` too). Topics, counts, stamps and decoded values are checked against log.npz.
"""

import json
import math

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from sharewalk.cli import main
from sharewalk.ros import export
from sharewalk.ros.messages import EPOCH_NS, STORE, typestore

pytestmark = pytest.mark.slow


def read_mcap(file, topics=None):
    """{topic: [(log_time, publish_time, decoded)]} and the summary, with mcap + mcap_ros2."""
    out = {}
    with open(file, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for schema, channel, message, decoded in reader.iter_decoded_messages(topics=topics):
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            out.setdefault(channel.topic, []).append((message.log_time, message.publish_time, decoded))
    return out, summary


def stamps(log, i=0):
    active = log["active"][:, i] > 0.5
    return EPOCH_NS + np.round(log["t"][active, i] * 1e9).astype(np.int64), active


def yaw(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y ** 2 + q.z ** 2))


def test_mcap_topics_counts_and_stamps_match_the_log(braked_run):
    _, out, log, _ = braked_run
    messages, summary = read_mcap(out / "run.mcap")
    want, active = stamps(log)
    n = int(active.sum())
    types = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert types["/odom"] == "nav_msgs/msg/Odometry" and types["/plan"] == "nav_msgs/msg/Path"
    assert types["/cmd_vel"] == types["/cmd_vel/user"] == "geometry_msgs/msg/Twist"
    assert types["/map_markers"] == "visualization_msgs/msg/MarkerArray"
    assert types["/tf"] == types["/tf_static"] == "tf2_msgs/msg/TFMessage"
    assert types["/authority"] == types["/actuators/brake"] == types["/actuators/bracelet"] == "std_msgs/msg/Float64"
    assert "/odom/estimate" not in types  # no estimator ran
    assert {t: len(v) for t, v in messages.items() if t not in ("/plan", "/map_markers", "/tf_static")} == {
        t: n for t in messages if t not in ("/plan", "/map_markers", "/tf_static")}
    assert len(messages["/plan"]) == len(messages["/map_markers"]) == len(messages["/tf_static"]) == 1
    for topic in ("/odom", "/tf", "/authority", "/actuators/brake", "/cmd_vel/user"):
        log_times = np.array([lt for lt, _, _ in messages[topic]])
        np.testing.assert_array_equal(log_times, want)
    header = np.array([d.header.stamp.sec * 10**9 + d.header.stamp.nanosec for _, _, d in messages["/odom"]])
    np.testing.assert_array_equal(header, want)
    assert want[0] == EPOCH_NS == 1_704_067_200 * 10**9  # 2024-01-01T00:00:00Z, the documented epoch


def test_mcap_decoded_values_match_the_log(braked_run):
    _, out, log, _ = braked_run
    messages, _ = read_mcap(out / "run.mcap")
    _, active = stamps(log)
    odom = [d for _, _, d in messages["/odom"]]
    x = np.array([d.pose.pose.position.x for d in odom])
    theta = np.array([yaw(d.pose.pose.orientation) for d in odom])
    np.testing.assert_allclose(x, log["x"][active, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array([d.pose.pose.position.y for d in odom]), log["y"][active, 0], atol=1e-9)
    np.testing.assert_allclose(np.angle(np.exp(1j * (theta - log["theta"][active, 0]))), 0.0, atol=1e-9)
    assert all(abs(math.hypot(d.pose.pose.orientation.z, d.pose.pose.orientation.w) - 1) < 1e-12 for d in odom)
    assert {d.header.frame_id for d in odom} == {"odom"} and {d.child_frame_id for d in odom} == {"base_link"}
    np.testing.assert_allclose([d.twist.twist.linear.x for d in odom], log["v"][active, 0], atol=1e-9)
    np.testing.assert_allclose([d.twist.twist.angular.z for d in odom], log["omega"][active, 0], atol=1e-9)
    authority = np.array([d.data for _, _, d in messages["/authority"]])
    np.testing.assert_allclose(authority, log["authority"][active, 0], atol=1e-9)
    assert authority.max() == 1.0  # the robot took over at least once: the check is not vacuous
    brake = np.array([d.data for _, _, d in messages["/actuators/brake"]])
    np.testing.assert_array_equal(brake, log["act.brake"][active, 0])
    user = [d for _, _, d in messages["/cmd_vel/user"]]
    np.testing.assert_allclose([d.angular.z for d in user], log["omega_user"][active, 0], atol=1e-9)
    tf = [d.transforms for _, _, d in messages["/tf"]]
    assert all(len(t) == 1 and t[0].header.frame_id == "odom" and t[0].child_frame_id == "base_link" for t in tf)
    np.testing.assert_allclose([t[0].transform.translation.x for t in tf], log["x"][active, 0], atol=1e-9)
    static = messages["/tf_static"][0][2].transforms
    assert [(s.header.frame_id, s.child_frame_id) for s in static] == [("map", "odom")]
    plan = messages["/plan"][0][2]
    assert plan.header.frame_id == "map" and len(plan.poses) > 10
    assert plan.poses[0].pose.position.x == pytest.approx(0.0, abs=1e-9)
    assert plan.poses[-1].pose.position.x == pytest.approx(12.0, abs=1e-6)
    markers = messages["/map_markers"][0][2].markers
    obstacle = [mk for mk in markers if mk.ns == "obstacles"]
    assert len(obstacle) == 1 and len(obstacle[0].points) == 5  # a closed square outline
    assert {(p.x, p.y) for p in obstacle[0].points} == {(2, 2), (3, 2), (3, 3), (2, 3)}


def test_export_is_reproducible_and_the_cli_writes_rosbag2(braked_run, tmp_path, capsys):
    _, out, log, _ = braked_run
    again = tmp_path / "again" / "run.mcap"  # (the file's name is in its rosbag2 metadata record)
    assert main(["export", str(out), "--format", "mcap", "--out", str(again)]) == 0
    assert again.read_bytes() == (out / "run.mcap").read_bytes()  # the fixed epoch: byte-for-byte
    (tmp_path / "again" / "run.mcap").unlink()
    (tmp_path / "again").rmdir()
    capsys.readouterr()
    bag = tmp_path / "bag"
    assert main(["export", str(out), "--format", "rosbag2", "--out", str(bag), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["store"] == STORE == "ros2_jazzy" and report["topics"]["/odom"]["count"] == int(
        (log["active"][:, 0] > 0.5).sum())
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert conns["/odom"].msgtype == "nav_msgs/msg/Odometry"
        assert reader.message_count == report["messages"]
        odom = [(ts, typestore().deserialize_cdr(raw, c.msgtype)) for c, ts, raw in
                reader.messages(connections=[conns["/odom"]])]
    want, active = stamps(log)
    np.testing.assert_array_equal([ts for ts, _ in odom], want)
    np.testing.assert_allclose([yaw(o.pose.pose.orientation) for _, o in odom],
                               np.angle(np.exp(1j * log["theta"][active, 0])), atol=1e-9)
    inner = list(bag.glob("*.mcap"))
    assert len(inner) == 1  # the rosbag2 storage is MCAP, readable by mcap too
    messages, _ = read_mcap(inner[0], topics=["/authority"])
    np.testing.assert_allclose([d.data for _, _, d in messages["/authority"]], log["authority"][active, 0], atol=1e-9)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_batch_runs_get_one_namespace_per_walker_and_the_estimate(estimated_run):
    _, out, log, _ = estimated_run
    from rosbags.rosbag2 import Reader

    with Reader(out / "run_bag") as reader:
        conns = {c.topic: c for c in reader.connections}
        got = {t: [] for t in ("/walker_0/odom", "/walker_1/odom/estimate", "/tf", "/tf_static")}
        for c, ts, raw in reader.messages(connections=[conns[t] for t in got]):
            got[c.topic].append((ts, typestore().deserialize_cdr(raw, c.msgtype)))
    assert "/odom" not in conns and "/walker_1/authority" in conns
    want0, active0 = stamps(log, 0)
    np.testing.assert_array_equal([ts for ts, _ in got["/walker_0/odom"]], want0)
    assert got["/walker_0/odom"][0][1].header.frame_id == "walker_0/odom"
    assert got["/walker_0/odom"][0][1].child_frame_id == "walker_0/base_link"
    _, active1 = stamps(log, 1)
    est = [o for _, o in got["/walker_1/odom/estimate"]]
    assert est[0].header.frame_id == "map"
    np.testing.assert_allclose([o.pose.pose.position.x for o in est], log["est.x"][active1, 1], atol=1e-9)
    # the estimate's covariance, row-major over (x, y, z, roll, pitch, yaw)
    cov = np.array([o.pose.covariance for o in est])
    np.testing.assert_allclose(cov[:, 0], log["est.P_xx"][active1, 1], atol=1e-12)
    np.testing.assert_allclose(cov[:, 1], log["est.P_xy"][active1, 1], atol=1e-12)
    np.testing.assert_allclose(cov[:, 7], log["est.P_yy"][active1, 1], atol=1e-12)
    np.testing.assert_array_equal(cov[:, 6], cov[:, 1])  # symmetric
    # the full pose covariance: x-yaw, y-yaw (both halves) and the yaw variance as logged, no sqrt
    for i, j, col in ((0, 5, "est.P_xtheta"), (1, 5, "est.P_ytheta"), (5, 5, "est.P_thetatheta")):
        np.testing.assert_array_equal(cov[:, 6 * i + j], log[col][active1, 1], err_msg=col)
        np.testing.assert_array_equal(cov[:, 6 * j + i], log[col][active1, 1], err_msg=col)
    assert np.abs(cov[:, 5]).max() > 0 and np.abs(cov[:, 11]).max() > 0  # (the cross terms are not all 0)
    z = [6 * i + j for i in range(6) for j in range(6) if i in (2, 3, 4) or j in (2, 3, 4)]
    assert not cov[:, z].any()  # z, roll, pitch: not estimated
    assert cov[-1, 0] > 0  # dead reckoning grows uncertain
    assert sorted(tr.child_frame_id for tr in got["/tf"][1][1].transforms) == ["walker_0/base_link",
                                                                               "walker_1/base_link"]
    assert [(s.header.frame_id, s.child_frame_id) for s in got["/tf_static"][0][1].transforms] == [
        ("map", "walker_0/odom"), ("map", "walker_1/odom")]


def test_static_topics_are_offered_reliable_transient_local_keep_last_1(estimated_run, braked_run):
    """tf2 and RViz subscribe /tf_static (and a map) transient-local: ros2 bag play must
    offer it so, which it reads from metadata.yaml (rosbag2) or the channel (MCAP)."""
    from rosbags.interfaces import QosDurability, QosHistory, QosReliability
    from rosbags.rosbag2 import Reader
    from ruamel.yaml import YAML

    _, out, _, _ = estimated_run
    meta = YAML(typ="safe").load((out / "run_bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    offered = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
               for t in meta["topics_with_message_count"]}
    for topic in ("/tf_static", "/plan", "/map_markers"):
        (qos,) = offered[topic]
        assert (qos["history"], qos["depth"], qos["reliability"], qos["durability"]) == ("keep_last", 1, "reliable",
                                                                                "transient_local"), topic
    assert offered["/tf"] == [] and offered["/walker_0/odom"] == []  # the streams: as recorded (none)
    for bag in (out / "run_bag", braked_run[1] / "run.mcap"):
        with Reader(bag) as reader:
            conns = {c.topic: c for c in reader.connections}
        (qos,) = conns["/tf_static"].ext.offered_qos_profiles
        assert qos.durability == QosDurability.TRANSIENT_LOCAL and qos.reliability == QosReliability.RELIABLE
        assert qos.history == QosHistory.KEEP_LAST and qos.depth == 1


def test_a_bad_run_description_exits_2_naming_the_key(braked_run, tmp_path, capsys):
    _, out, _, _ = braked_run
    good = json.loads((out / "run.json").read_text())
    cases = {
        "landmarks": {"landmarks": [[1.0]]},
        "obstacles[0]": {"obstacles": [[["a", 1], [2, 2], [3, 3]]]},
        "walls[0]": {"walls": [[[0, 0], [1, 0], [1]]]},
        "path": {"path": {**good["path"], "x_m": ["a", "b"]}},
        "replans[0]": {"replans": [{"t_s": 1.0, "x_m": [0, 1], "y_m": [0], "theta_rad": [0, 0]}]},
    }
    folder = tmp_path / "bad"
    folder.mkdir()
    (folder / "log.npz").write_bytes((out / "log.npz").read_bytes())
    for key, change in cases.items():
        (folder / "run.json").write_text(json.dumps({**good, **change}))
        assert main(["export", str(folder)]) == 2, key
        err = capsys.readouterr().err
        assert str(folder / "run.json") in err and key in err and "Traceback" not in err, (key, err)
    assert sorted(p.name for p in folder.iterdir()) == ["log.npz", "run.json"]


def test_experiment_runs_named_alike_get_their_own_bags(braked_run, tmp_path):
    from sharewalk.experiments.base import ExperimentResult
    from sharewalk.sim.scenario import load_scenario, simulate

    result = simulate(load_scenario(braked_run[0]))
    kept = ExperimentResult("kept", "t", [], [], {}, runs={"a/b": result, "a_b": result, "A b": result})
    files = export.export_experiment(kept, tmp_path, "mcap")
    assert [f.name for f in files] == ["a_b.mcap", "a_b-2.mcap", "A_b-3.mcap"]
    assert all(f.is_file() for f in files)


def test_a_failure_mid_write_leaves_nothing(braked_run, tmp_path, monkeypatch):
    _, out, _, _ = braked_run
    calls = {"n": 0}
    serialize = export.m.Builder.serialize

    def failing(self, msg):
        calls["n"] += 1
        if calls["n"] > 50:
            raise OSError(28, "No space left on device")
        return serialize(self, msg)

    monkeypatch.setattr(export.m.Builder, "serialize", failing)
    for fmt, name in (("mcap", "x.mcap"), ("rosbag2", "x_bag")):
        calls["n"] = 0
        assert main(["export", str(out), "--format", fmt, "--out", str(tmp_path / name)]) == 2
    assert list(tmp_path.iterdir()) == []


def test_folders_a_bag_cannot_be_written_from_exit_2(braked_run, tmp_path, capsys):
    _, out, _, _ = braked_run
    plain = tmp_path / "plain"
    plain.mkdir()
    for f in ("log.npz", "metrics.json"):
        (plain / f).write_bytes((out / f).read_bytes())
    assert main(["export", str(plain)]) == 2
    err = capsys.readouterr().err
    assert str(plain) in err and "run.json" in err
    desc = json.loads((out / "run.json").read_text())
    desc.pop("path")
    (plain / "run.json").write_text(json.dumps(desc))
    assert main(["export", str(plain)]) == 2
    err = capsys.readouterr().err
    assert str(plain / "run.json") in err and "path: missing" in err
    (plain / "run.json").write_text((out / "run.json").read_text())
    (plain / "log.npz").write_bytes(b"not a zip")
    assert main(["export", str(plain)]) == 2
    assert str(plain / "log.npz") in capsys.readouterr().err
    assert sorted(p.name for p in plain.iterdir()) == ["log.npz", "metrics.json", "run.json"]
    assert main(["run", str(braked_run[0]), "--out", str(tmp_path / "r"), "--no-log", "--export", "mcap"]) == 2
    assert "--no-log" in capsys.readouterr().err


def test_experiment_export_writes_the_kept_runs_or_refuses(braked_run, tmp_path):
    from sharewalk.errors import InputError
    from sharewalk.experiments.base import ExperimentResult
    from sharewalk.sim.scenario import load_scenario, simulate

    empty = ExperimentResult("metrics-only", "t", [], [], {}, runs={})
    with pytest.raises(InputError, match="keeps no run with a per-step log"):
        export.export_experiment(empty, tmp_path, "mcap")
    records = ExperimentResult("records", "t", [], [], {}, runs={"records": [{"strategy": "none"}]})
    with pytest.raises(InputError, match="keeps no run with a per-step log"):  # (strategy-comparison's)
        export.export_experiment(records, tmp_path, "mcap")
    result = simulate(load_scenario(braked_run[0]))
    kept = ExperimentResult("kept", "t", [], [], {}, runs={"guided run": result})
    files = export.export_experiment(kept, tmp_path, "mcap")
    assert files == [tmp_path / "bags" / "guided_run.mcap"]
    messages, _ = read_mcap(files[0], topics=["/authority"])
    assert len(messages["/authority"]) == int((result.log["active"][:, 0] > 0.5).sum())


@pytest.mark.slow
def test_a_plain_run_folder_exports_as_run_export_does(braked_run, tmp_path):
    """Every single run writes run.json: `sharewalk export RUN_DIR` needs no --export at run time."""
    scenario, out, _, _ = braked_run
    plain = tmp_path / "plain"
    assert main(["run", str(scenario), "--out", str(plain), "--json"]) == 0
    assert (plain / "run.json").read_text() == (out / "run.json").read_text()
    assert main(["export", str(plain), "--format", "mcap"]) == 0
    assert (plain / "run.mcap").read_bytes() == (out / "run.mcap").read_bytes()
