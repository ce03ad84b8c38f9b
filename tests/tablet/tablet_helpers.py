"""Helpers of the tablet tests (imported by name: tests/tablet is on sys.path)."""

from __future__ import annotations

import time


def make_session(map_arg=None, scenario=None, *, speed=20.0, seed=None):
    """A session on the simulated walker of the runtime, as `sharewalk serve` builds it."""
    from sharewalk.tablet.session import RuntimeGuidance, TabletSession, open_page

    map_data, sc = open_page(map_arg, scenario, seed=seed)
    return TabletSession(map_data, sc, RuntimeGuidance(sc, seed=seed), speed=speed)


def wait_for(predicate, timeout=20.0, interval=0.01):
    """Poll ``predicate()`` until true (returns it) or ``timeout`` [s] (returns False)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    return False
