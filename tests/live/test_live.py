"""The live Foxglove view (issue 17, part 4): a WebSocket client on loopback speaks the
Foxglove WebSocket protocol to a server started on port 0, subscribes to every channel
and checks the schemas, the encodings, the message counts against the log steps played,
the timestamps, and the decoded content against the log."""

from __future__ import annotations

import json
import math
import socket
import threading
import time

import numpy as np
import pytest
from live_client import Descriptors, receive

from sharewalk.errors import InputError
from sharewalk.live import LiveServer, PortInUseError, layout_path
from sharewalk.live.channels import (
    EVENTS_TOPIC,
    MAP_TOPIC,
    PER_STEP_TOPICS,
    SCENE_TOPIC,
    SIGNAL_FIELDS,
    SIGNALS_TOPIC,
    SIM_EPOCH_NS,
    TF_TOPIC,
    TOPICS,
    base_frame,
    log_time_ns,
)
from sharewalk.live.layout import layout_topics, load_layout
from sharewalk.live.scene import ROBOT_RGBA, USER_RGBA

pytestmark = pytest.mark.slow  # every test here runs a simulation or a server (> 0.35 s)


def _demo(duration_s: float, batch: int):
    from sharewalk.sim.scenario import parse_scenario, read_scenario_file, simulate

    data = read_scenario_file("scenarios/demo_lab_guidance.toml")
    data["sim"]["duration_s"] = duration_s
    scenario = parse_scenario(data, source="scenarios/demo_lab_guidance.toml")
    return scenario, simulate(scenario, batch=batch)


@pytest.fixture(scope="module")
def demo():
    """The bundled demo (braked walker, brakes and bracelets, the lab map), 2 s, 2 walkers."""
    return _demo(2.0, 2)


@pytest.fixture(scope="module")
def group():
    """Two walkers among scripted people (§9.8.3), 6 s: the third person enters at 5 s."""
    from sharewalk.group.scenario import parse_group_scenario, simulate_group_scenario
    from sharewalk.sim.scenario import read_scenario_file

    data = read_scenario_file("scenarios/group/group_pedestrians_scripted.toml")
    data["sim"]["duration_s"] = 6.0
    scenario = parse_group_scenario(data, source="group_pedestrians_scripted.toml")
    return scenario, simulate_group_scenario(scenario)


def _serve(result, scenario, *, speed: float):
    """A server on port 0 playing in a thread once a client subscribed; returns the
    server, the thread and a dict the thread fills (rows played, wall-clock seconds)."""
    live = LiveServer(result, scenario, port=0, speed=speed).start()
    out: dict = {}

    def run() -> None:
        if live.wait_for_client(20.0, settle_s=0.1):
            start = time.monotonic()
            out["played"] = live.play()
            out["wall_s"] = time.monotonic() - start

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return live, thread, out


def _session(result, scenario, speed: float):
    live, thread, out = _serve(result, scenario, speed=speed)
    try:
        got = receive(live.url, set(TOPICS), until_topic=SIGNALS_TOPIC, until_count=live.run.rows)
        thread.join(20.0)
    finally:
        live.close()
    return live, got, out


@pytest.fixture(scope="module")
def demo_session(demo):
    scenario, result = demo
    return (*_session(result, scenario, speed=20.0), result)


def test_server_info_and_advertised_schemas(demo_session):
    live, got, _, _ = demo_session
    assert live.host == "127.0.0.1"
    assert got.server_info["op"] == "serverInfo" and "time" in got.server_info["capabilities"]
    assert set(got.channels) == set(TOPICS)
    for topic, schema_name in TOPICS.items():
        channel = got.channels[topic]
        assert channel["schemaName"] == schema_name
        if topic == SIGNALS_TOPIC:
            assert (channel["encoding"], channel["schemaEncoding"]) == ("json", "jsonschema")
            schema = json.loads(channel["schema"])
            fields = schema["properties"]["walkers"]["items"]["properties"]
            assert {"l_y_m", "e_theta_rad", "v_mps", "omega_radps", "authority", "brake", "bracelet"} <= set(fields)
        else:
            assert (channel["encoding"], channel["schemaEncoding"]) == ("protobuf", "protobuf")


def test_counts_match_the_log_steps_and_timestamps_increase(demo_session):
    """2 s at speed 20: every logged step played, one message per step on each per-step
    topic, stamped with the simulated time on the documented epoch."""
    live, got, out, result = demo_session
    rows = result.log["t"].shape[0]
    assert out["played"] == rows == live.run.rows
    for topic in PER_STEP_TOPICS:
        stamps = [t for t, _ in got.messages[topic]]
        assert len(stamps) == rows
        assert np.all(np.diff(stamps) > 0)
        assert stamps[0] == SIM_EPOCH_NS + round(result.log["t"][0, 0] * 1e9)
        assert stamps[-1] == log_time_ns(result.log["t"][-1, 0])
    assert got.count(EVENTS_TOPIC) == len(live.run.events) > 0
    assert got.count(MAP_TOPIC) >= 1
    stamps = {log_time_ns(t) for t in result.log["t"][:, 0]}  # the server's clock follows the simulated time
    assert len(got.times) > rows // 2 and set(got.times) <= stamps and np.all(np.diff(got.times) > 0)
    # paced: 2 s of simulated time at 20x is about 0.1 s (a loose lower bound only)
    duration = float(result.log["t"][-1, 0] - result.log["t"][0, 0])
    assert out["wall_s"] >= 0.8 * duration / 20.0


def test_signals_decode_to_the_log(demo_session):
    _, got, _, result = demo_session
    k = 120
    msg = json.loads(got.messages[SIGNALS_TOPIC][k][1])
    assert msg["t_s"] == pytest.approx(result.log["t"][k, 0])
    assert [w["walker"] for w in msg["walkers"]] == [0, 1]
    for i, w in enumerate(msg["walkers"]):
        for name in ("l_y_m", "e_theta_rad", "v_mps", "omega_radps", "authority", "brake", "bracelet"):
            assert w[name] == pytest.approx(float(result.log[SIGNAL_FIELDS[name][0]][k, i]))


def test_scene_and_frames_decode_to_the_log(demo_session):
    """The footprint is coloured by who holds the authority, in each walker's base_link;
    /tf carries map -> base_link at the logged pose (REP-105)."""
    _, got, _, result = demo_session
    scene = Descriptors(got.channels[SCENE_TOPIC]["schema"])
    tf = Descriptors(got.channels[TF_TOPIC]["schema"])
    robot = result.log["authority"] > 0
    rows = [int(np.argmax(~robot[:, 0]))] + ([int(np.argmax(robot[:, 0]))] if robot[:, 0].any() else [])
    for k in rows:
        update = scene.decode(got.messages[SCENE_TOPIC][k][1], "foxglove.SceneUpdate")
        walkers = {e["id"]: e for e in update["entities"] if e["id"].startswith("walker/")}
        assert set(walkers) == {"walker/0", "walker/1"}
        w0 = walkers["walker/0"]
        assert w0["frame_id"] == base_frame(0, 2) == "walker_0/base_link"
        colour = w0["cylinders"][0]["color"]
        expected = ROBOT_RGBA if robot[k, 0] else USER_RGBA
        assert (colour["r"], colour["g"], colour["b"]) == pytest.approx(expected[:3])
        transforms = tf.decode(got.messages[TF_TOPIC][k][1], "foxglove.FrameTransforms")["transforms"]
        assert [t["child_frame_id"] for t in transforms] == ["walker_0/base_link", "walker_1/base_link"]
        for i, t in enumerate(transforms):
            assert t["parent_frame_id"] == "map"
            assert t["translation"].get("x", 0.0) == pytest.approx(result.log["x"][k, i])
            assert t["translation"].get("y", 0.0) == pytest.approx(result.log["y"][k, i])
            yaw = 2 * math.atan2(t["rotation"].get("z", 0.0), t["rotation"].get("w", 0.0))
            assert math.remainder(yaw - result.log["theta"][k, i], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_map_holds_walls_obstacles_landmarks_and_path(demo_session, demo):
    scenario, result = demo
    _, got, _, _ = demo_session
    update = Descriptors(got.channels[MAP_TOPIC]["schema"]).decode(got.messages[MAP_TOPIC][0][1],
                                                                   "foxglove.SceneUpdate")
    ids = {e["id"]: e for e in update["entities"]}
    assert {"map/obstacles", "map/walls", "map/path", "map/places"} <= set(ids)
    assert all(e["frame_id"] == "map" for e in ids.values())
    # the lab's three tables, not the wall strips of its boundary
    assert len(ids["map/obstacles"]["triangles"]) == len(scenario.map_data.obstacles) == 3
    path = ids["map/path"]["lines"][0]["points"]
    assert len(path) == len(result.path.polyline())
    places = {t["text"] for t in ids["map/places"]["texts"]}
    assert places == set(scenario.map_data.places)


def test_layout_is_valid_and_names_advertised_topics(demo_session):
    """The bundled layout (package data) parses, its panels all have a configuration and
    every topic and signal it names is advertised."""
    _, got, _, _ = demo_session
    layout = json.loads(layout_path().read_text(encoding="utf-8"))
    assert layout == load_layout()

    def panels(node):
        return [node] if isinstance(node, str) else panels(node["first"]) + panels(node["second"])

    ids = panels(layout["layout"])
    assert set(ids) == set(layout["configById"])
    assert any(i.startswith("3D!") for i in ids) and sum(i.startswith("Plot!") for i in ids) >= 2
    topics = layout_topics(layout)
    assert {SCENE_TOPIC, MAP_TOPIC, SIGNALS_TOPIC} <= topics <= set(got.channels)
    schema = json.loads(got.channels[SIGNALS_TOPIC]["schema"])
    advertised = set(schema["properties"]["walkers"]["items"]["properties"])
    for config in layout["configById"].values():
        for series in config.get("paths", []):
            field = series["value"].rsplit(".", 1)[1]
            assert field in SIGNAL_FIELDS
            if field not in ("steer_mode", "mode"):  # not logged by a braked walker
                assert field in advertised


def test_group_run_people_and_one_entity_per_walker(group):
    """A group run (chapter 9) with scripted people: one footprint per walker, the people
    as entities, the crossing person only once it entered (t >= 5 s)."""
    scenario, result = group
    live, got, out = _session(result, scenario, speed=math.inf)
    rows = result.log["t"].shape[0]
    assert out["played"] == rows and all(got.count(t) == rows for t in PER_STEP_TOPICS)
    scene = Descriptors(got.channels[SCENE_TOPIC]["schema"])
    px = result.info["people"]["x"]
    for k in (10, rows - 1):
        update = scene.decode(got.messages[SCENE_TOPIC][k][1], "foxglove.SceneUpdate")
        ids = {e["id"] for e in update["entities"]}
        assert {"walker/0", "walker/1"} <= ids
        people = {i for i in ids if i.startswith("person/")}
        assert people == {f"person/0/{j}" for j in range(px.shape[2]) if np.isfinite(px[k, 0, j])}
    assert not np.isfinite(px[10, 0, 2]) and np.isfinite(px[rows - 1, 0, 2])
    signals = json.loads(got.messages[SIGNALS_TOPIC][rows - 1][1])
    assert len(signals["walkers"]) == 2 and "mode" in signals["walkers"][0]


def test_stop_ends_waiting_and_playing(demo):
    """stop() from another thread ends the wait for a client, and a real-time playback
    before its end; close() frees the port."""
    scenario, result = demo
    live = LiveServer(result, scenario, port=0, speed=1.0).start()
    try:
        threading.Timer(0.1, live.stop).start()
        start = time.monotonic()
        assert live.wait_for_client(None) is False
        assert time.monotonic() - start < 5.0
    finally:
        live.close()
    live = LiveServer(result, scenario, port=0, speed=1.0).start()
    port = live.port
    try:
        threading.Timer(0.2, live.stop).start()
        played = live.play()
        assert 0 < played < live.run.rows  # 2 s in real time, stopped after about 0.2 s
    finally:
        live.close()
    deadline = time.monotonic() + 5.0  # closed: the port is free again (the SDK shuts down asynchronously)
    while True:
        try:
            LiveServer(result, scenario, port=port).start().close()
            break
        except PortInUseError:
            assert time.monotonic() < deadline, f"port {port} still in use 5 s after close()"
            time.sleep(0.05)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _port_frees(result, scenario, port: int) -> None:
    deadline = time.monotonic() + 5.0  # (the SDK shuts down asynchronously)
    while True:
        try:
            LiveServer(result, scenario, port=port).start().close()
            return
        except PortInUseError:
            assert time.monotonic() < deadline, f"port {port} still in use 5 s after a failed start"
            time.sleep(0.05)


def test_a_failed_start_leaves_no_server_running(demo, monkeypatch):
    """A failure while building the channels or the static scene closes the server
    (``__exit__`` does not run when ``__enter__`` raises): the port is free again."""
    import sharewalk.live.server as server

    scenario, result = demo
    port = _free_port()
    with monkeypatch.context() as patch:
        patch.setattr(server, "signal_schema", lambda fields: (_ for _ in ()).throw(RuntimeError("bad schema")))
        live = LiveServer(result, scenario, port=port)
        with pytest.raises(RuntimeError, match="bad schema"), live:
            pass
        assert live._server is None
    _port_frees(result, scenario, port)
    live = LiveServer(result, scenario, port=port)
    monkeypatch.setattr(live.run, "static_update", lambda: (_ for _ in ()).throw(ValueError("bad map")))
    with pytest.raises(ValueError, match="bad map"):
        live.start()
    assert live._server is None
    _port_frees(result, scenario, port)


def test_the_sigterm_handler_only_raises():
    """SIGTERM lands on the main thread between bytecodes, possibly inside Event.wait():
    its handler takes no lock (no Event.set(), which would deadlock there), it raises."""
    import os
    import signal

    from sharewalk.live import command

    before = signal.getsignal(signal.SIGTERM)
    event = threading.Event()
    previous = command._on_sigterm()
    try:
        assert previous is before
        with pytest.raises(command.Terminated):
            os.kill(os.getpid(), signal.SIGTERM)
            event.wait(5.0)  # (interrupted by the handler's exception)
        assert not event.is_set()
    finally:
        command._restore_sigterm(previous)
    assert signal.getsignal(signal.SIGTERM) is before


def test_port_in_use_is_an_input_error(demo):
    scenario, result = demo
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(PortInUseError, match=f"--port {port}.*already in use"):
            LiveServer(result, scenario, port=port).start()
        assert issubclass(PortInUseError, InputError)


def test_cli_exits_2_on_a_port_in_use(tmp_path, capsys):
    """``sharewalk run ... --live --port P`` with P taken: exit 2, a clear message."""
    from sharewalk.cli import main

    scenario = tmp_path / "s.toml"
    scenario.write_text('[sim]\nduration_s = 0.5\n[path]\nwaypoints = [[0, 0], [3, 0]]\n'
                        '[vehicle]\nmodel = "braked"\npose = [0.0, 0.0, 0.0]\n[user]\nmodel = "straight"\n'
                        '[controller]\nstrategy = "braking"\n')
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        status = main(["run", str(scenario), "--live", "--port", str(port), "--json", "--out", str(tmp_path / "out")])
    assert status == 2
    err = capsys.readouterr().err
    assert f"127.0.0.1:{port} is already in use" in err and "Traceback" not in err


def test_serve_run_stops_on_sigterm_and_on_no_client(demo):
    """Before a client connects: SIGTERM stops it cleanly (exit 0), and so does the end of
    the wait for a client."""
    import os
    import signal

    from rich.console import Console

    from sharewalk.live.command import serve_run

    scenario, result = demo
    console = Console(record=True, width=200)
    before = signal.getsignal(signal.SIGTERM)
    threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGTERM)).start()
    start = time.monotonic()
    assert serve_run(scenario, result, port=0, speed=1.0, console=console, wait_for_client_s=30.0) == 0
    assert time.monotonic() - start < 10.0
    assert "stopped (SIGTERM) before a client connected" in console.export_text()
    assert signal.getsignal(signal.SIGTERM) is before  # restored
    console = Console(record=True, width=200)
    assert serve_run(scenario, result, port=0, console=console, wait_for_client_s=0.2) == 0
    text = console.export_text()
    assert "ws://127.0.0.1:" in text and "no client connected within 0.2 s" in text


def test_a_late_client_gets_the_map_and_the_last_frame(demo):
    """After the run, hold() keeps serving: a client connecting then gets the static map
    and the last frame (scene and frames), stamped with the last step's time."""
    scenario, result = demo
    live = LiveServer(result, scenario, port=0, speed=math.inf).start()
    thread = threading.Thread(target=live.hold, daemon=True)
    try:
        assert live.play() == live.run.rows  # nobody listens: the SDK drops these
        thread.start()
        got = receive(live.url, set(TOPICS), until_topic=TF_TOPIC, until_count=1)
    finally:
        live.stop()
        if thread.is_alive():
            thread.join(5.0)
        live.close()
    last = log_time_ns(result.log["t"][-1, 0])
    assert got.count(MAP_TOPIC) == 1 and got.count(SCENE_TOPIC) == 1 and got.count(TF_TOPIC) == 1
    assert got.messages[SCENE_TOPIC][0][0] == got.messages[TF_TOPIC][0][0] == last
    assert got.count(SIGNALS_TOPIC) == 0
    assert not thread.is_alive()
