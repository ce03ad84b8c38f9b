"""The tablet page (``sharewalk serve``): choose a destination, watch the walker guide you.

In the ACANTO workflow (thesis §1, §7.6) the older adult asks the walker, on its tablet,
to be guided somewhere, and the tablet shows where they are, like a navigation system.
This package serves that page from sharewalk itself (no external network):

* :mod:`.session`: :class:`TabletSession`, the walker behind the page (plan a path with
  the clothoid planner of §3.3 from the walker's pose to a named place, run the
  scenario's strategy with :mod:`sharewalk.runtime`, stop, live state and events);
* :mod:`.messages`: the messages of the page, validated with pydantic;
* :mod:`.app`: the Starlette app (the page, its assets from an in-memory table, the
  WebSocket, the token);
* :mod:`.server`: :class:`TabletServer`, uvicorn in a thread;
* :mod:`.command`: ``sharewalk serve``.

Importing this package imports none of them (Starlette and uvicorn load on use).
"""

from __future__ import annotations

from typing import Any

__all__ = ["TabletServer", "TabletSession", "TabletParams", "RuntimeGuidance", "create_app", "open_page"]


def __getattr__(name: str) -> Any:
    if name in ("TabletSession", "TabletParams", "RuntimeGuidance", "open_page"):
        from . import session

        return getattr(session, name)
    if name == "create_app":
        from .app import create_app

        return create_app
    if name == "TabletServer":
        from .server import TabletServer

        return TabletServer
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
