"""``sharewalk run SCENARIO.toml --live --speed 50`` end to end: a subprocess serves the
run, a Foxglove WebSocket client on loopback receives every step, Ctrl-C ends it with
exit status 0."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from live_client import receive

from sharewalk.live.channels import PER_STEP_TOPICS, SIGNALS_TOPIC, TOPICS

ROOT = Path(__file__).resolve().parents[2]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_run_live_end_to_end(tmp_path):
    scenario = tmp_path / "demo.toml"
    text = (ROOT / "scenarios" / "demo_lab_guidance.toml").read_text()
    scenario.write_text(text.replace("duration_s = 40.0", "duration_s = 3.0"))
    port = _free_port()
    out = tmp_path / "out" / "demo"  # the default folder (no --out: with --json, no figures drawn)
    proc = subprocess.Popen([sys.executable, "-m", "sharewalk.cli", "run", str(scenario), "--live", "--speed", "50",
                             "--port", str(port), "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "SHAREWALK_DEBUG": ""}, cwd=tmp_path)
    try:
        got = receive(f"ws://127.0.0.1:{port}", set(TOPICS), until_topic=SIGNALS_TOPIC, until_count=None,
                      idle_s=1.5, connect_timeout_s=60.0)
        time.sleep(0.2)
        proc.send_signal(signal.SIGINT)  # Ctrl-C while it serves the last frame
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, stderr
    assert f"ws://127.0.0.1:{port}" in stderr and "sharewalk_layout.json" in stderr
    played = int(re.search(r"played (\d+) steps", stderr).group(1))
    rows = np.load(out / "log.npz")["t"].shape[0]
    assert played == rows > 400  # 3 s at the 7 ms period
    for topic in PER_STEP_TOPICS:
        stamps = [t for t, _ in got.messages[topic]]
        assert len(stamps) == played and np.all(np.diff(stamps) > 0)
    assert "stopped (Ctrl-C)" in stderr and "Traceback" not in stderr
    assert json.loads(stdout)["mean_abs_lateral_error_m"] >= 0
