"""Load: 20 pages (WebSocket clients) watch one walker for 30 s on loopback while it
walks along the department's corridor in real time: no connection dropped, every page
gets the throttled update rate, and the update latency is reported (printed)."""

from __future__ import annotations

import asyncio
import os
import re
import signal
import subprocess
import sys
from pathlib import Path as FsPath

import pytest

from sharewalk.tablet.watchers import watch

PAGES, DURATION_S = 20, 30.0


@pytest.mark.slow
def test_twenty_pages_watch_one_walker_for_thirty_seconds():
    exe = FsPath(sys.executable).with_name("sharewalk")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "sharewalk.cli"]
    # the server in its own process (as in use): the pages do not share its interpreter
    proc = subprocess.Popen(cmd + ["serve", "--port", "0", "--map", "department", "--speed", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "COLUMNS": "200"})
    try:
        match = re.search(r"http://127\.0\.0\.1:(\d+)/", proc.stdout.readline())
        assert match, proc.stderr.read() if proc.poll() is not None else "no URL printed"
        url = f"ws://127.0.0.1:{match.group(1)}/ws"
        # entrance -> lab is about 29 m, 36 s at the person's 0.8 m/s: the walk outlasts the test
        report = asyncio.run(watch(url, PAGES, DURATION_S, places=["lab", "entrance"]))
        s = report.summary()
        print(f"\n{PAGES} pages x {DURATION_S:.0f} s: {s['states']} states, {s['rate_hz_per_page']:.1f} Hz per page, "
              f"latency median {s['latency_median_ms']:.1f} ms, p95 {s['latency_p95_ms']:.1f} ms, "
              f"p99 {s['latency_p99_ms']:.1f} ms, max {s['latency_max_ms']:.1f} ms; dropped {s['dropped']}")
        assert report.connected == PAGES and report.dropped == 0, report.errors
        assert not report.errors, report.errors
        assert report.announcements[0].startswith("Going to Lab"), report.announcements
        assert min(report.states) >= 10.0 * DURATION_S * 0.8, report.states  # >= 10 Hz on every page
        assert max(report.states) <= 20.0 * DURATION_S * 1.1, report.states  # throttled to 20 Hz
        assert s["latency_median_ms"] < 100.0
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
