"""Pages that watch one walker: ``N`` WebSocket clients of ``/ws`` recording what a page
sees (the load test and ``benchmarks/bench_tablet.py``).

:func:`watch` connects ``pages`` clients (the ``websockets`` library), has the first one
choose a destination (and the next one of ``places`` each time a walk ends), and for
``duration_s`` records each state's latency, from the tick the runtime reported
(``wall_time``, this machine's clock) to its arrival at the page, and every connection
dropped before the end.
"""

from __future__ import annotations

import asyncio
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any


@dataclass
class WatchReport:
    """What the pages saw."""

    pages: int
    duration_s: float
    connected: int = 0
    dropped: int = 0
    states: list[int] = field(default_factory=list)  # per page, while the walker walked
    latencies_s: list[float] = field(default_factory=list)  # every page's, every state
    announcements: list[str] = field(default_factory=list)  # as the first page saw them
    errors: list[str] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """Counts, the update rate per page [Hz] and the latency percentiles [ms]."""
        lat = sorted(self.latencies_s)

        def pct(q: float) -> float:
            return 1000.0 * lat[min(len(lat) - 1, int(q * (len(lat) - 1) + 0.5))] if lat else math.nan

        return {"pages": self.pages, "duration_s": self.duration_s, "connected": self.connected,
                "dropped": self.dropped, "states": sum(self.states),
                "rate_hz_per_page": (sum(self.states) / self.pages / self.duration_s) if self.pages else 0.0,
                "latency_median_ms": pct(0.5), "latency_p95_ms": pct(0.95), "latency_p99_ms": pct(0.99),
                "latency_max_ms": 1000.0 * lat[-1] if lat else math.nan, "errors": self.errors[:5]}


async def _page(index: int, url: str, report: WatchReport, start: asyncio.Event, deadline: list[float],
                places: Sequence[str]) -> None:
    from websockets.asyncio.client import connect
    from websockets.exceptions import ConnectionClosed

    states = 0
    try:
        async with connect(url, max_size=2**22, open_timeout=20, ping_interval=None) as ws:
            json.loads(await ws.recv())  # hello
            report.connected += 1
            await start.wait()
            k = 0
            if index == 0 and places:
                await ws.send(json.dumps({"type": "go", "place": places[0]}))
            while True:
                left = deadline[0] - time.monotonic()
                if left <= 0:
                    break
                try:
                    raw = await asyncio.wait_for(ws.recv(), timeout=left)
                except TimeoutError:
                    break
                now = time.time()
                msg = json.loads(raw)
                kind = msg.get("type")
                if kind == "state" and msg.get("phase") == "guiding":
                    states += 1
                    report.latencies_s.append(now - float(msg["wall_time"]))
                elif kind == "announce" and index == 0:
                    report.announcements.append(msg["text"])
                    if msg.get("level") in ("success", "error") and places:  # the walk ended: go on
                        k += 1
                        await ws.send(json.dumps({"type": "go", "place": places[k % len(places)]}))
                elif kind == "error":
                    report.errors.append(f"page {index}: {msg.get('message')}")
    except ConnectionClosed as exc:
        report.dropped += 1
        report.errors.append(f"page {index}: connection closed ({exc})")
    except (OSError, TimeoutError) as exc:
        report.dropped += 1
        report.errors.append(f"page {index}: {type(exc).__name__}: {exc}")
    finally:
        report.states.append(states)


async def watch(url: str, pages: int, duration_s: float, *, places: Sequence[str] = ()) -> WatchReport:
    """``pages`` clients of the WebSocket ``url`` (``ws://127.0.0.1:PORT/ws``, with
    ``?token=`` if the server needs it) watching for ``duration_s`` [s]; the first one
    sends ``go`` to ``places[0]`` (then the next place each time a walk ends)."""
    report = WatchReport(pages=pages, duration_s=duration_s)
    start = asyncio.Event()
    deadline = [math.inf]
    tasks = [asyncio.create_task(_page(i, url, report, start, deadline, places)) for i in range(pages)]
    give_up = time.monotonic() + 30.0
    while report.connected + report.dropped < pages and time.monotonic() < give_up:
        await asyncio.sleep(0.02)
    if report.connected < pages:
        report.errors.append(f"{report.connected} of {pages} pages connected")
    deadline[0] = time.monotonic() + duration_s
    start.set()
    await asyncio.gather(*tasks)
    return report
