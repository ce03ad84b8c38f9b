"""``sharewalk serve``: bad options exit 2 naming them; the server runs, serves the page
on 127.0.0.1 and stops cleanly on Ctrl-C."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path as FsPath

import pytest

from sharewalk.cli import main
from sharewalk.tablet.command import is_loopback


@pytest.mark.parametrize("argv, expected", [
    (["--map", "atlantis"], "--map: expected a bundled map"),
    (["--port", "70000"], "--port 70000: expected an integer in [0, 65535]"),
    (["--port", "-1"], "--port -1"),
    (["--speed", "0"], "--speed 0"),
    (["--speed", "nan"], "--speed nan"),
    (["--host", "0.0.0.0"], "--host 0.0.0.0: binding an address other than loopback needs --token"),
    (["--host", "192.168.1.20", "--token", "short"], "--token: expected at least 8"),
    (["--scenario", "no/such/file.toml"], "--scenario: expected a scenario TOML file"),
])
def test_bad_options_exit_2_naming_them(argv, expected, capsys):
    assert main(["serve", *argv]) == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err


def test_a_bad_scenario_file_is_named_with_its_key(tmp_path, capsys):
    bad = tmp_path / "s.toml"
    bad.write_text('[map]\nname = "lab"\n[path]\nplan_to = "middle"\n[vehicle]\nmodel = "braked"\n'
                   '[user]\nmodel = "straight"\n[controller]\nstrategy = "warp_drive"\n', encoding="utf-8")
    assert main(["serve", "--scenario", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "s.toml" in err and "controller.strategy" in err
    bad.write_text("[map\n", encoding="utf-8")
    assert main(["serve", "--scenario", str(bad)]) == 2
    assert "invalid TOML" in capsys.readouterr().err


def test_an_unparsable_port_exits_2():
    with pytest.raises(SystemExit) as exc:
        main(["serve", "--port", "eighty"])
    assert exc.value.code == 2


def test_loopback_addresses():
    assert is_loopback("127.0.0.1") and is_loopback("127.3.4.5") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.20") and not is_loopback("walker.local")


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_serve_runs_until_ctrl_c_or_sigterm_and_releases_the_walker(tmp_path, sig):
    """Guiding, then SIGINT or SIGTERM (a supervisor's stop; uvicorn in its thread
    installs no handler): the server stops cleanly and releases the walker, exit 0."""
    import httpx

    exe = FsPath(sys.executable).with_name("sharewalk")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "sharewalk.cli"]
    proc = subprocess.Popen(cmd + ["serve", "--port", "0", "--map", "department", "--speed", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "COLUMNS": "200"})
    try:
        line = proc.stdout.readline()
        match = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        assert match, (line, proc.stderr.read() if proc.poll() is not None else "")
        url = match.group(0)
        page = httpx.get(url, timeout=10)
        assert page.status_code == 200 and "Where would you like to go?" in page.text
        state = httpx.get(url + "api/state", timeout=10).json()
        assert state["map"]["name"] == "department" and state["state"]["phase"] == "idle"
        go = httpx.post(url + "api/command", json={"type": "go", "place": "restrooms"}, timeout=10).json()
        assert go["ok"], go
        time.sleep(0.5)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=15)
        assert proc.returncode == 0, err
        assert "stopped: the walker is released" in out, (out, err)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()
