"""The tablet page's HTTP and WebSocket API (Starlette's TestClient): the page and its
assets from the package only, plan, start and stop over the WebSocket, malformed
messages answered with an error, the token, the host and the origin checks."""

from __future__ import annotations

import json
import re

import pytest
from starlette.websockets import WebSocketDisconnect
from tablet_helpers import make_session

from sharewalk.tablet.app import create_app, static_table

TOKEN = "correct-horse-battery"
BASE = "http://127.0.0.1"
WS = "ws://127.0.0.1/ws"


@pytest.fixture(scope="module")
def session():
    s = make_session(speed=5.0)
    yield s
    s.close()


@pytest.fixture
def client(session, test_client_class):
    with test_client_class(create_app(session), base_url=BASE) as c:
        yield c


def receive_until(ws, predicate, limit=5000):
    """Messages until one satisfies ``predicate`` (returned with all of them)."""
    seen = []
    for _ in range(limit):
        msg = ws.receive_json()
        seen.append(msg)
        if predicate(msg):
            return msg, seen
    raise AssertionError(f"no such message in {limit}: last {seen[-3:]}")


def test_the_page_and_its_assets_come_from_the_package(client):
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert "default-src 'none'" in page.headers["content-security-policy"]
    for name in ("app.js", "style.css"):
        assert f'/static/{name}"' in page.text
        asset = client.get(f"/static/{name}")
        assert asset.status_code == 200 and asset.content == static_table()[name][0]
    assert client.get("/static/app.js").headers["content-type"].startswith("text/javascript")
    # no external network: the only URL in any asset is the SVG namespace
    for name, (content, _) in static_table().items():
        urls = set(re.findall(r"https?://[^\s\"')]+", content.decode("utf-8")))
        assert urls <= {"http://www.w3.org/2000/svg"}, (name, urls)


@pytest.mark.parametrize("path", ["/static/../pyproject.toml", "/static/%2e%2e/pyproject.toml",
                                  "/static/..%2fpyproject.toml", "/static/%2e%2e%2f%2e%2e%2fpyproject.toml",
                                  "/static/session.py", "/static/", "/pyproject.toml", "/static/index.html"])
def test_no_path_from_a_request_reaches_the_file_system(client, path):
    response = client.get(path)
    assert response.status_code == 404
    assert "sharewalk" not in response.text and "[project]" not in response.text


def test_state_api_gives_the_map_and_the_walker(client, session):
    data = client.get("/api/state").json()
    assert data["type"] == "hello" and data["map"]["name"] == "lab"
    assert {p["name"] for p in data["map"]["places"]} == set(session.map.places)
    assert [p["label"] for p in data["map"]["places"]][:2] == ["Home", "Middle"]
    assert len(data["map"]["obstacles"]) == 3 and data["strategy"] == "braking_haptic"


def test_malformed_messages_are_answered_and_the_connection_survives(client):
    bad = ["nonsense", "[1, 2]", json.dumps({"type": "fly", "place": "moon"}), json.dumps({"place": "home"}),
           json.dumps({"type": "go"}), json.dumps({"type": "go", "place": "home", "speed": 9}),
           json.dumps({"type": "go", "place": 7}), json.dumps({"type": "stop", "now": True}),
           json.dumps({"type": "go", "place": "x" * 5000}), "{" * 10000, json.dumps({"type": "ping", "id": -1})]
    with client.websocket_connect(WS) as ws:
        assert ws.receive_json()["type"] == "hello"
        for raw in bad:
            ws.send_text(raw)
            reply, _ = receive_until(ws, lambda m: m["type"] in ("error", "ack", "pong"))
            assert reply["type"] == "error" and reply["message"], raw
        ws.send_bytes(b"\xff\xfe\x00garbage")
        assert receive_until(ws, lambda m: m["type"] in ("error", "pong"))[0]["type"] == "error"
        ws.send_json({"type": "ping", "id": 42})
        pong, _ = receive_until(ws, lambda m: m["type"] in ("error", "pong"))
        assert pong == {"type": "pong", "id": 42, "wall_time": pong["wall_time"]}
    # and the HTTP form of the same
    reply = client.post("/api/command", content=b'{"type": "go", "place": "home", "x": 1}',
                        headers={"content-type": "application/json"})
    assert reply.status_code == 400 and "x: unknown key" in reply.json()["message"]
    assert client.post("/api/command", content=b'{"type": "stop"}').status_code == 415


def test_plan_answers_a_path_from_the_walker_without_moving_it(client, session):
    with client.websocket_connect(WS) as ws:
        hello = ws.receive_json()
        ws.send_json({"type": "plan", "place": "corner_ne"})
        plan, _ = receive_until(ws, lambda m: m["type"] == "plan")
        assert plan["ok"] and plan["label"] == "Corner NE" and plan["length_m"] > 5
        assert plan["polyline"][0] == pytest.approx([hello["state"]["x"], hello["state"]["y"]], abs=1e-6)
        assert plan["polyline"][-1] == pytest.approx(session.map.places["corner_ne"], abs=1e-6)
        ws.send_json({"type": "plan", "place": "atlantis"})
        nowhere, _ = receive_until(ws, lambda m: m["type"] == "plan")
        assert not nowhere["ok"] and "Atlantis" in nowhere["text"]
    assert session.snapshot()[1]["phase"] in ("idle", "stopped")


@pytest.mark.slow
def test_go_streams_the_walk_to_arrival_and_stop_releases(client, session):
    with client.websocket_connect(WS) as ws, client.websocket_connect(WS) as watcher:
        for w in (ws, watcher):
            assert w.receive_json()["type"] == "hello"
        ws.send_json({"type": "go", "place": "middle"})
        ack, seen = receive_until(ws, lambda m: m["type"] == "ack")
        assert ack["ok"] and ack["path"]["place"] == "middle"
        arrived, seen = receive_until(watcher, lambda m: m["type"] == "announce" and m["level"] != "info")
        assert arrived["text"] == "You have arrived at Middle.", arrived
        states = [m for m in seen if m["type"] == "state"]
        assert [m["type"] for m in seen].count("path") == 1
        assert len(states) >= 5 and states[-1]["phase"] == "arrived"
        xs = [s["x"] for s in states]
        assert max(xs) - min(xs) > 2.0  # the walker moved across the lab (from x = 1 to 4.5 m)
        kinds = {m["kind"] for m in seen if m["type"] == "event"}
        assert kinds & {"brake", "bracelet", "authority"}
        # updates are throttled to the page's rate
        times = [s["wall_time"] for s in states if s["phase"] == "guiding"]
        rate = (len(times) - 1) / (times[-1] - times[0])
        assert rate <= session.params.update_rate_hz * 1.2
        ws.send_json({"type": "go", "place": "corner_nw"})
        receive_until(ws, lambda m: m["type"] == "ack")
        ws.send_json({"type": "stop"})
        stop, _ = receive_until(ws, lambda m: m["type"] == "ack")
        assert stop["command"] == "stop" and stop["ok"]
        said, _ = receive_until(watcher, lambda m: m["type"] == "announce" and m["text"].startswith("Stopped"))
        assert session.guidance.io.released and session.snapshot()[1]["phase"] == "stopped"


def test_a_token_is_needed_on_every_request_when_set(session, test_client_class):
    app = create_app(session, token=TOKEN)
    with test_client_class(app, base_url="http://10.0.0.7:8765") as c:
        assert c.get("/").status_code == 401
        assert c.get("/static/app.js").status_code == 401
        assert c.get("/?token=wrong-token-value").status_code == 401
        assert c.get("/", headers={"X-Sharewalk-Token": TOKEN + "x"}).status_code == 401
        page = c.get(f"/?token={TOKEN}")
        assert page.status_code == 200 and f"/static/app.js?token={TOKEN}" in page.text
        assert c.get(f"/static/style.css?token={TOKEN}").status_code == 200
        assert c.get("/api/state", headers={"X-Sharewalk-Token": TOKEN}).status_code == 200
        assert c.get("/api/state", headers={"Authorization": f"Bearer {TOKEN}"}).status_code == 200
        assert c.post("/api/command", content=b'{"type":"ping"}',
                      headers={"content-type": "application/json"}).status_code == 401
        for url in ("ws://10.0.0.7:8765/ws", "ws://10.0.0.7:8765/ws?token=nope"):
            # accepted, then closed with 1008 and the reason (a browser sees 1006 for a
            # refused handshake: the page could not tell a wrong token from a server down)
            with pytest.raises(WebSocketDisconnect) as refused, c.websocket_connect(url) as ws:
                ws.receive_json()
            assert refused.value.code == 1008 and "token" in refused.value.reason
        with c.websocket_connect(f"ws://10.0.0.7:8765/ws?token={TOKEN}") as ws:
            assert ws.receive_json()["type"] == "hello"


def test_without_a_token_only_loopback_hosts_and_same_origin_pages(client, session, test_client_class):
    with test_client_class(create_app(session), base_url="http://walker.example.com") as c:
        assert c.get("/").status_code == 403  # a DNS-rebinding page cannot read it
    for origin in ("http://evil.example", "http://[x", "http://127.0.0.1.evil.example"):
        with pytest.raises(WebSocketDisconnect) as refused, client.websocket_connect(
                WS, headers={"origin": origin}) as ws:
            ws.receive_json()
        assert refused.value.code == 1008 and "another site" in refused.value.reason
    with client.websocket_connect(WS, headers={"origin": "http://127.0.0.1"}) as ws:
        assert ws.receive_json()["type"] == "hello"
    reply = client.post("/api/command", content=b'{"type": "stop"}',
                        headers={"content-type": "application/json", "origin": "http://evil.example"})
    assert reply.status_code == 403


def test_actuator_events_are_coalesced_per_update_announcements_never():
    from sharewalk.tablet.app import coalesce

    events = [{"type": "event", "kind": "brake", "value": v, "seq": k} for k, v in enumerate([1, 0, 1, 0, -1])]
    events += [{"type": "announce", "text": "a", "seq": 5}, {"type": "event", "kind": "bracelet", "value": 1, "seq": 6},
               {"type": "announce", "text": "b", "seq": 7}]
    assert [(e["type"], e.get("value"), e["seq"]) for e in coalesce(events)] == [
        ("event", -1, 4), ("announce", None, 5), ("event", 1, 6), ("announce", None, 7)]


def test_no_hover_only_controls():
    css = static_table()["style.css"][0].decode("utf-8")
    assert ":hover" not in css  # every state a finger can reach: :active, aria-pressed, focus
    assert "@media (orientation: portrait)" in css


# ---------------------------------------------------------------- review of issue 19
@pytest.mark.parametrize("host", ["[::1", "[zz]:80", "[x"])
def test_a_malformed_host_is_refused_not_an_error(client, host):
    reply = client.get("/api/state", headers={"host": host})
    assert reply.status_code == 403 and "loopback" in reply.text


@pytest.mark.parametrize("origin", ["http://[x", "http://[zz]:80", "null"])
def test_a_malformed_origin_is_refused_not_an_error(client, origin):
    reply = client.post("/api/command", content=b'{"type": "ping"}',
                        headers={"content-type": "application/json", "origin": origin})
    assert reply.status_code == 403 and reply.json()["type"] == "error"


@pytest.mark.parametrize("host", ["127.0.0.2:8765", "127.9.9.9", "[::1]:8765", "localhost:1"])
def test_every_loopback_host_is_served(session, test_client_class, host):
    """`sharewalk serve --host 127.0.0.2` (accepted as loopback) answers its own address."""
    with test_client_class(create_app(session), base_url=f"http://{host}") as c:
        assert c.get("/api/state").status_code == 200


def test_stop_over_http_with_the_token_header(session, test_client_class):
    """The page's Stop when its WebSocket is down: POST /api/command with the token in
    X-Sharewalk-Token (app.js `stop`), answered with the stop's ack."""
    js = static_table()["app.js"][0].decode("utf-8")
    assert 'fetch("/api/command"' in js and '"X-Sharewalk-Token"' in js
    app = create_app(session, token=TOKEN)
    with test_client_class(app, base_url="http://10.0.0.7:8765") as c:
        reply = c.post("/api/command", content=b'{"type": "stop"}',
                       headers={"content-type": "application/json", "X-Sharewalk-Token": TOKEN,
                                "origin": "http://10.0.0.7:8765"})
        assert reply.status_code == 200 and reply.json()["command"] == "stop" and reply.json()["ok"]
    assert session.guidance.io.released


@pytest.mark.slow
def test_a_stop_is_answered_while_a_go_is_still_planning(session, test_client_class, monkeypatch):
    """On one WebSocket, Go then Stop: the Stop is handled at once (its own task), its
    ack first, and the Go that was planning does not start its run."""
    import time

    real = session.plan_turn

    def slow(place):
        time.sleep(0.6)
        return real(place)
    monkeypatch.setattr(session, "plan_turn", slow)
    with test_client_class(create_app(session), base_url=BASE) as c, c.websocket_connect(WS) as ws:
        assert ws.receive_json()["type"] == "hello"
        ws.send_json({"type": "go", "place": "corner_ne"})
        time.sleep(0.1)
        began = time.monotonic()
        ws.send_json({"type": "stop"})
        stop, _ = receive_until(ws, lambda m: m["type"] == "ack")
        took = time.monotonic() - began
        go, _ = receive_until(ws, lambda m: m["type"] == "ack")
    assert stop["command"] == "stop" and took < 0.45
    assert go["command"] == "go" and not go["ok"] and session.guidance.io.released


def test_a_page_gone_during_the_handshake_is_no_error(session, caplog):
    """The page drops before its hello is sent: the connection ends quietly."""
    import asyncio
    import logging

    app = create_app(session)
    messages = [{"type": "websocket.connect"}]

    async def receive():
        return messages.pop(0) if messages else {"type": "websocket.disconnect", "code": 1001}

    async def send(message):
        if message["type"] == "websocket.send":
            raise OSError("the page went away")

    scope = {"type": "websocket", "path": "/ws", "raw_path": b"/ws", "query_string": b"", "root_path": "",
             "headers": [(b"host", b"127.0.0.1")], "scheme": "ws", "server": ("127.0.0.1", 80),
             "client": ("127.0.0.1", 5000), "subprotocols": [], "state": {}}
    with caplog.at_level(logging.ERROR):
        asyncio.run(app(scope, receive, send))
    assert not [r for r in caplog.records if r.levelno >= logging.ERROR]


def test_the_size_limit_counts_utf8_bytes():
    from sharewalk.tablet.messages import MAX_MESSAGE_BYTES, MessageError, parse_message

    raw = '{"type": "go", "place": "' + "\u00e9" * 2100 + '"}'  # 2127 characters, 4227 bytes
    assert len(raw) < MAX_MESSAGE_BYTES < len(raw.encode("utf-8"))
    with pytest.raises(MessageError, match="message of 4227 bytes: expected at most 4096"):
        parse_message(raw)
    with pytest.raises(MessageError, match="at least 5000 bytes"):
        parse_message("x" * 5000)
