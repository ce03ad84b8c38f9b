"""Throughput of the live Foxglove view (``sharewalk run --live``, sharewalk.live): the
messages per second a server serves to a connected client at maximum speed, against
encoding the same messages without a server, the same work in the same run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_live.py            # the demo for 60 s, 1 and 10 walkers
    .venv/bin/python benchmarks/bench_live.py --quick    # 10 s of simulated time
    .venv/bin/python benchmarks/bench_live.py --json     # table on stderr, one JSON object on stdout

What is measured
----------------
The bundled demo's braked walker, drifting person and combined guidance (brakes and
bracelets, 7 ms steps) on a 75 m route without a map (the lab is crossed in 13 s),
simulated for ``--duration`` seconds (default 60) with ``B`` = 1 and 10 walkers. Its log is then played:

``served``
    :class:`~sharewalk.live.LiveServer` on 127.0.0.1, port 0, ``speed = inf`` (no
    pacing), a Foxglove WebSocket client (``websockets``, in a thread of this process)
    subscribed to every topic; the time from the first step published to the last
    message received by the client. Messages per second = messages the client received
    (scene, frames, signals and events of every step) / that time.
``encode``
    the plain reference: the same messages built and serialized (``SceneUpdate``,
    ``FrameTransforms`` and ``Log`` with ``.encode()``, the signals with ``json``), no
    server, no socket.

The ratio ``served / encode`` is the share of the encoding rate the server keeps (the
rest is the SDK's channel and WebSocket work, and the client's, which shares the
process's two cores here). It also reports the steps per second, i.e. the highest
``--speed`` the log can be played at without falling behind: ``steps/s * dt``. It
reports; it does not assert.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "live"))

from live_client import receive  # noqa: E402

import sharewalk  # noqa: E402
from sharewalk.live import LiveServer  # noqa: E402
from sharewalk.live.channels import PER_STEP_TOPICS, SIGNALS_TOPIC, TOPICS  # noqa: E402
from sharewalk.live.scene import LiveRun  # noqa: E402
from sharewalk.sim.scenario import parse_scenario, read_scenario_file, simulate  # noqa: E402


def run_demo(duration: float, batch: int):
    """The demo's walker, person and guidance on a 75 m route (the lab is crossed in 13 s:
    too short for a 60 s log), for ``duration`` seconds."""
    data = read_scenario_file(Path(__file__).resolve().parents[1] / "scenarios" / "demo_lab_guidance.toml")
    data["sim"]["duration_s"] = duration
    data.pop("map")
    data["path"] = {"waypoints": [[0.0, 0.0], [25.0, 0.0], [25.0, 25.0], [0.0, 25.0]]}
    data["vehicle"]["pose"] = [0.0, 0.0, 0.0]
    data["sim"]["seed"] = 4
    scenario = parse_scenario(data, source="bench_live")
    return scenario, simulate(scenario, batch=batch)


def encode(result, scenario) -> tuple[int, float]:
    """Messages built and serialized without a server, and the seconds it took."""
    run = LiveRun(result, scenario)
    start = time.perf_counter()
    count = 0
    run.static_update().encode()
    for k in range(run.rows):
        run.scene_update(k).encode()
        run.transforms(k).encode()
        run.signals_json(k)
        count += 3
        for message in run.event_logs(k):
            message.encode()
            count += 1
    return count, time.perf_counter() - start


def served(result, scenario) -> tuple[int, float, int]:
    """Messages the client received, the seconds from the first step to the last message,
    and the rows played."""
    live = LiveServer(result, scenario, port=0, speed=float("inf")).start()
    marks: dict = {}

    def play() -> None:
        if live.wait_for_client(30.0, settle_s=0.2):
            marks["start"] = time.perf_counter()
            marks["played"] = live.play()

    thread = threading.Thread(target=play, daemon=True)
    thread.start()
    try:
        got = receive(live.url, set(TOPICS), until_topic=SIGNALS_TOPIC, until_count=live.run.rows, idle_s=5.0)
        end = time.perf_counter()
        thread.join(30.0)
    finally:
        live.close()
    count = sum(got.count(t) for t in (*PER_STEP_TOPICS, "/sharewalk/events"))
    return count, end - marks["start"], marks["played"]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", type=float, default=60.0, help="simulated seconds (default 60)")
    p.add_argument("--quick", action="store_true", help="10 s of simulated time")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    duration = 10.0 if args.quick else args.duration
    rows = []
    for batch in (1, 10):
        scenario, result = run_demo(duration, batch)
        steps = result.log["t"].shape[0]
        dt = float(np.median(np.diff(result.log["t"][:, 0])))
        n_enc, t_enc = encode(result, scenario)
        n_srv, t_srv, played = served(result, scenario)
        rows.append({"walkers": batch, "steps": steps, "simulated_s": round(float(result.log["t"][-1, 0]), 3),
                     "encode_msgs": n_enc, "encode_msgs_per_s": n_enc / t_enc,
                     "served_msgs": n_srv, "served_msgs_per_s": n_srv / t_srv, "played": played,
                     "served_steps_per_s": played / t_srv, "max_speed": played / t_srv * dt,
                     "ratio": (n_srv / t_srv) / (n_enc / t_enc)})
    out = sys.stderr if args.json else sys.stdout
    print(f"sharewalk {sharewalk.__version__}, Python {platform.python_version()}, {platform.machine()}; "
          f"demo for {duration:g} s, speed = inf", file=out)
    head = ("walkers", "steps", "encode msg/s", "served msg/s", "received", "served/encode", "steps/s", "max --speed")
    print(" | ".join(head), file=out)
    for r in rows:
        print(f"{r['walkers']:>7} | {r['steps']:>5} | {r['encode_msgs_per_s']:>12,.0f} | {r['served_msgs_per_s']:>12,.0f} "
              f"| {r['served_msgs']:>6}/{r['encode_msgs']:<6} | {r['ratio']:>13.2f} | {r['served_steps_per_s']:>7,.0f} "
              f"| {r['max_speed']:>10.1f}", file=out)
    if args.json:
        sys.stdout.write(json.dumps({"duration_s": duration, "rows": rows}) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
