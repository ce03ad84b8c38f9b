"""The tablet page (``sharewalk serve``, issue 19) under watching pages: update rate and
latency seen by the pages, server CPU per watching page, against a plain broadcaster of
the same messages in the same run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_tablet.py              # 0, 1, 5, 20 pages, 10 s each: about 2 min
    .venv/bin/python benchmarks/bench_tablet.py --quick      # 0, 1, 20 pages, 4 s each
    .venv/bin/python benchmarks/bench_tablet.py --json       # table on stderr, one JSON object on stdout

What is measured
----------------
Each row starts a fresh server in its own process, on 127.0.0.1:

``tablet``
    the tablet server as ``sharewalk serve --map department --speed 1`` builds it
    (:class:`~sharewalk.tablet.server.TabletServer`: Starlette, uvicorn, the runtime
    driving the simulated walker at its 7 ms period). A command ``go`` (``POST
    /api/command``) sends the walker from the entrance to the lab (about 29 m, 36 s), then
    after 1 s the pages connect (``sharewalk.tablet.watchers``: the ``websockets``
    library, in this process) and watch for the window.
``plain``
    the reference: a bare ``websockets`` server that broadcasts the same ``state`` JSON
    (a real one, of the same size, its ``wall_time`` set at each send) to every page at
    the same 20 Hz, and nothing else: the cost of the messages alone.

The server's CPU is ``time.process_time()`` read inside the server process at the start
and end of the window (asked for on its stdin): ``CPU %`` is the share of one core over
the window, and ``CPU per page`` the growth from the row with 0 pages, divided by the
pages, in ms of CPU per second. Latency: from the tick the runtime reported (the state's
``wall_time``) to its arrival at the page, one clock (one machine). It reports; it does not
assert.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import platform
import subprocess
import sys
import threading
import time
from pathlib import Path as FsPath
from typing import Any

ROOT = FsPath(__file__).resolve().parents[1]
RATE_HZ = 20.0


# ------------------------------------------------------------------ the server processes
def _control(report_port: int) -> None:
    """The child's control channel: 'cpu' -> process_time, 'quit' -> exit."""
    print(f"port {report_port}", flush=True)
    for line in sys.stdin:
        cmd = line.strip()
        if cmd == "cpu":
            print(f"cpu {time.process_time():.6f}", flush=True)
        elif cmd == "quit":
            return


def child_tablet() -> None:
    from sharewalk.tablet.server import TabletServer
    from sharewalk.tablet.session import open_page

    map_data, scenario = open_page("department", None)
    server = TabletServer.create(map_data, scenario, host="127.0.0.1", port=0, speed=1.0).start()
    try:
        _control(server.port)
    finally:
        server.stop()


def child_plain() -> None:
    from websockets.asyncio.server import broadcast, serve

    # a real state of the tablet (the same keys and size), re-stamped at each send
    state = {"type": "state", "phase": "guiding", "place": "lab", "x": 21.123456789, "y": 7.312345678,
             "theta": 3.101234567, "v": 0.812345678, "omega": -0.012345678, "t_s": 12.341, "authority": "user",
             "robot_share": 0.0, "brake": 0, "bracelet": 1, "motors": False, "s_m": 7.712345678,
             "remaining_m": 21.212345678, "l_y_m": 0.041234567, "wall_time": 0.0,
             "counts": {"brake": 2, "bracelet": 5, "authority": 4, "motor": 0}}
    clients: set[Any] = set()
    ready = threading.Event()
    port: list[int] = []

    async def handler(ws: Any) -> None:
        await ws.send(json.dumps({"type": "hello"}))
        clients.add(ws)
        try:
            await ws.wait_closed()
        finally:
            clients.discard(ws)

    async def main() -> None:
        async with serve(handler, "127.0.0.1", 0, ping_interval=None) as server:
            port.append(server.sockets[0].getsockname()[1])
            ready.set()
            while True:
                await asyncio.sleep(1.0 / RATE_HZ)
                state["wall_time"] = time.time()
                broadcast(clients, json.dumps(state, separators=(",", ":")))

    thread = threading.Thread(target=asyncio.run, args=(main(),), daemon=True)
    thread.start()
    ready.wait(10)
    _control(port[0])


class Child:
    def __init__(self, kind: str) -> None:
        self.proc = subprocess.Popen([sys.executable, __file__, "--child", kind], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, cwd=ROOT)
        line = self.proc.stdout.readline()
        if not line.startswith("port "):
            raise RuntimeError(f"the {kind} server did not start: {line!r}")
        self.port = int(line.split()[1])

    def cpu(self) -> float:
        self.proc.stdin.write("cpu\n")
        self.proc.stdin.flush()
        return float(self.proc.stdout.readline().split()[1])

    def close(self) -> None:
        try:
            self.proc.stdin.write("quit\n")
            self.proc.stdin.flush()
            self.proc.wait(timeout=15)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()
            self.proc.wait()


# ------------------------------------------------------------------ one row
def measure(kind: str, pages: int, window_s: float) -> dict[str, Any]:
    import httpx

    from sharewalk.tablet.watchers import watch

    child = Child(kind)
    try:
        if kind == "tablet":
            reply = httpx.post(f"http://127.0.0.1:{child.port}/api/command", json={"type": "go", "place": "lab"},
                               timeout=20).json()
            if not reply.get("ok"):
                raise RuntimeError(f"go: {reply}")
        time.sleep(1.0)
        c0, w0 = child.cpu(), time.perf_counter()
        if pages:
            report = asyncio.run(watch(f"ws://127.0.0.1:{child.port}/ws", pages, window_s))
            summary = report.summary()
        else:
            time.sleep(window_s)
            summary = {"rate_hz_per_page": None, "latency_median_ms": None, "latency_p95_ms": None,
                       "latency_max_ms": None, "dropped": 0}
        c1, w1 = child.cpu(), time.perf_counter()
    finally:
        child.close()
    return {"server": kind, "pages": pages, "window_s": w1 - w0, "cpu_fraction": (c1 - c0) / (w1 - w0),
            **{k: summary.get(k) for k in ("rate_hz_per_page", "latency_median_ms", "latency_p95_ms",
                                           "latency_max_ms", "dropped")}}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="0, 1 and 20 pages, 4 s windows")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout (the table on stderr)")
    p.add_argument("--child", choices=("tablet", "plain"), help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child == "tablet":
        child_tablet()
        return 0
    if args.child == "plain":
        child_plain()
        return 0
    pages_list = (0, 1, 20) if args.quick else (0, 1, 5, 20)
    window = 4.0 if args.quick else 10.0
    rows = []
    for kind in ("tablet", "plain"):
        for pages in pages_list:
            row = measure(kind, pages, window)
            rows.append(row)
            print(f"  {kind} {pages} pages: cpu {100 * row['cpu_fraction']:.1f} %", file=sys.stderr, flush=True)
    base = {r["server"]: r["cpu_fraction"] for r in rows if r["pages"] == 0}
    for r in rows:
        r["cpu_ms_per_s_per_page"] = (1000.0 * (r["cpu_fraction"] - base[r["server"]]) / r["pages"]
                                      if r["pages"] else None)

    def f(v: Any, fmt: str) -> str:
        return "-" if v is None else format(v, fmt)

    out = sys.stderr if args.json else sys.stdout
    print(f"\nbench_tablet ({platform.python_implementation()} {platform.python_version()}, "
          f"{'quick' if args.quick else 'full'}; window {window:g} s per row)", file=out)
    header = ("server", "pages", "rate/page [Hz]", "latency median [ms]", "p95 [ms]", "max [ms]", "dropped",
              "server CPU [% core]", "CPU per page [ms/s]")
    print("  ".join(f"{h:>{max(len(h), 7)}}" for h in header), file=out)
    for r in rows:
        cells = (r["server"], str(r["pages"]), f(r["rate_hz_per_page"], ".1f"), f(r["latency_median_ms"], ".1f"),
                 f(r["latency_p95_ms"], ".1f"), f(r["latency_max_ms"], ".1f"), str(r["dropped"]),
                 f(100 * r["cpu_fraction"], ".1f"), f(r["cpu_ms_per_s_per_page"], ".2f"))
        print("  ".join(f"{c:>{max(len(h), 7)}}" for c, h in zip(cells, header, strict=True)), file=out)
    if args.json:
        sys.stdout.write(json.dumps({"mode": "quick" if args.quick else "full", "rows": rows}) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
