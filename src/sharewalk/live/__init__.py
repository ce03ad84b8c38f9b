"""The live Foxglove view of a run: ``sharewalk run SCENARIO.toml --live`` (issue 17, part 4).

A run's log served over the Foxglove WebSocket protocol (``foxglove-sdk``, the extra
``ros``) on 127.0.0.1: the map, the planned path, the walkers' footprints coloured by who
holds the authority, the device events and the moving people as scene entities, the
frames ``map`` -> ``base_link`` (REP-105) and the signals as plots, paced in real time or
faster. Topics, frames and clock: :mod:`sharewalk.live.channels`; the server's life
cycle: :mod:`sharewalk.live.server`; the bundled layout: :mod:`sharewalk.live.layout`.

Python API (what the tests run in a thread with port 0)::

    from sharewalk.live import LiveServer, play
    live = play(result, scenario, port=0, speed=10.0, wait_for_client_s=30.0)

Importing this package imports neither the SDK nor numpy: they load on first use.
"""

from __future__ import annotations

from typing import Any

__all__ = ["LiveServer", "PortInUseError", "SIM_EPOCH_NS", "TOPICS", "layout_path", "play", "serve_run"]

_WHERE = {"LiveServer": "server", "PortInUseError": "server", "play": "server", "SIM_EPOCH_NS": "channels",
          "TOPICS": "channels", "layout_path": "layout", "serve_run": "command"}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
