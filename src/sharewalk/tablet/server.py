"""The tablet page's web server: uvicorn serving :func:`~sharewalk.tablet.app.create_app`
in a background thread, on a socket bound before it starts (port 0: any free port,
:attr:`TabletServer.port` tells which)."""

from __future__ import annotations

import socket
import threading
import time
from typing import Any
from urllib.parse import quote

from .app import create_app
from .session import RuntimeGuidance, TabletParams, TabletSession

#: Longest wait for uvicorn to start or to stop [s].
START_TIMEOUT_S = 10.0


class TabletServer:
    """A running (or ready to run) tablet server.

    Parameters
    ----------
    session : TabletSession
        The walker, map and strategy.
    host, port : str, int
        Where to listen (``port`` 0: any free port).
    token : str or None
        The token every request needs (required when ``host`` is not loopback: checked
        by the command).
    """

    def __init__(self, session: TabletSession, *, host: str = "127.0.0.1", port: int = 0,
                 token: str | None = None) -> None:
        self.session = session
        self.host = host
        self.token = token
        self.app = create_app(session, token=token)
        self._port = port
        self._socket: socket.socket | None = None
        self._server: Any = None
        self._thread: threading.Thread | None = None

    @classmethod
    def create(cls, map_data: Any, scenario: Any, *, host: str = "127.0.0.1", port: int = 0,
               token: str | None = None, speed: float = 1.0, seed: int | None = None,
               params: TabletParams | None = None) -> TabletServer:
        """A server for the scenario's simulated walker (:class:`RuntimeGuidance`)."""
        guidance = RuntimeGuidance(scenario, seed=seed)
        return cls(TabletSession(map_data, scenario, guidance, speed=speed, params=params), host=host, port=port,
                   token=token)

    @property
    def port(self) -> int:
        """The bound port (after :meth:`start`)."""
        if self._socket is not None:
            return int(self._socket.getsockname()[1])
        return self._port

    def url(self, *, with_token: bool = False) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        query = f"?token={quote(self.token, safe='')}" if with_token and self.token is not None else ""
        return f"http://{host}:{self.port}/{query}"

    def start(self) -> TabletServer:
        """Bind the socket (``OSError`` if the address is taken) and serve in a thread."""
        import uvicorn

        family = socket.AF_INET6 if ":" in self.host else socket.AF_INET
        sock = socket.socket(family, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((self.host, self._port))
        except OSError:
            sock.close()
            raise
        self._socket = sock
        config = uvicorn.Config(self.app, log_level="warning", access_log=False, lifespan="on",
                                ws="websockets-sansio", ws_max_size=64 * 1024, timeout_graceful_shutdown=2,
                                ws_ping_interval=20.0, ws_ping_timeout=20.0)
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(target=self._server.run, kwargs={"sockets": [sock]}, name="tablet-server",
                                        daemon=True)
        self._thread.start()
        deadline = time.monotonic() + START_TIMEOUT_S
        while not self._server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                port = self.port
                self.stop()
                raise OSError(f"the tablet server did not start on {self.host}:{port}")
            time.sleep(0.01)
        return self

    def wait(self) -> None:
        """Block until the server ends (Ctrl-C raises ``KeyboardInterrupt`` here)."""
        while self._thread is not None and self._thread.is_alive():
            self._thread.join(0.5)

    def stop(self) -> None:
        """Release the walker, close the pages' connections and stop the server."""
        self.session.close()
        if self._server is not None:
            self._server.should_exit = True
        if self._thread is not None:
            self._thread.join(START_TIMEOUT_S)
        if self._socket is not None:
            self._socket.close()
            self._socket = None

    def __enter__(self) -> TabletServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
