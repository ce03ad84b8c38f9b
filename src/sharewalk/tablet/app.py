"""The Starlette app of the tablet page: one page, its three assets, a WebSocket, a small JSON API.

Routes:

* ``GET /``: the page (``static/index.html``);
* ``GET /static/{name}``: ``app.js``, ``style.css``... from a fixed in-memory table read
  from the package once (:func:`static_table`): no path from a request reaches the file
  system, an unknown name is a 404;
* ``GET /api/state``: the map, the state and the current path, as JSON;
* ``POST /api/command``: one message of :mod:`sharewalk.tablet.messages` (JSON body),
  answered as on the WebSocket;
* ``WS /ws``: ``hello``, then the state at most ``update_rate_hz`` times a second and
  every event; the page sends its commands on it.

Security: with a ``token``, every HTTP request and WebSocket needs it (``?token=T``,
the header ``X-Sharewalk-Token: T`` or ``Authorization: Bearer T``; compared with
:func:`hmac.compare_digest`), else 401 (a WebSocket is accepted, then closed with 1008
and the reason, so that the page can say "wrong token"). Without a token the server is
for this machine only: the ``Host`` header must name a loopback address (``localhost``,
127.0.0.0/8, ``::1``; against DNS rebinding). A WebSocket or a command whose ``Origin``
is another site is refused (a web page elsewhere cannot drive the walker), and commands
need a JSON body. A malformed ``Host`` or ``Origin`` is refused (403), never an error.

Each WebSocket message is answered in its own task: a ``stop`` is not queued behind a
``go`` still planning.
"""

from __future__ import annotations

import asyncio
import hmac
import html
import json
import logging
import threading
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, quote, urlsplit

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import JSONResponse, PlainTextResponse, Response
from starlette.routing import Route, WebSocketRoute
from starlette.types import ASGIApp, Receive, Scope, Send
from starlette.websockets import WebSocket, WebSocketDisconnect

from .command import is_loopback
from .messages import MAX_MESSAGE_BYTES, GoRequest, MessageError, PingRequest, PlanRequest, error_message, parse_message
from .session import TabletSession, display_name, plain_reason

log = logging.getLogger(__name__)

#: The media types of the static files, by suffix (any other file is not served).
MEDIA_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
               ".css": "text/css; charset=utf-8", ".svg": "image/svg+xml", ".png": "image/png"}

#: Host names that mean this machine (the ``Host`` a page on the tablet itself sends);
#: the guard accepts every loopback address (:func:`~sharewalk.tablet.command.is_loopback`:
#: 127.0.0.0/8 too, as ``sharewalk serve --host`` does).
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")

#: Headers of every response: nothing from another origin, no inline script, no referrer
#: (the page's URL may carry the token).
SECURITY_HEADERS = {
    "Content-Security-Policy": "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self'; "
                               "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Cache-Control": "no-store",
}


def static_table() -> dict[str, tuple[bytes, str]]:
    """``{file name: (content, media type)}`` of the package's ``tablet/static`` folder,
    read once."""
    folder = resources.files("sharewalk.tablet").joinpath("static")
    table: dict[str, tuple[bytes, str]] = {}
    for entry in folder.iterdir():
        suffix = "." + entry.name.rsplit(".", 1)[-1] if "." in entry.name else ""
        if entry.is_file() and suffix in MEDIA_TYPES:
            table[entry.name] = (entry.read_bytes(), MEDIA_TYPES[suffix])
    return table


# ------------------------------------------------------------------ the token and the host
def _header(scope: Scope, name: bytes) -> str | None:
    for key, value in scope.get("headers", ()):
        if key == name:
            return value.decode("latin-1")
    return None


def supplied_token(scope: Scope) -> str | None:
    """The token a request carries: ``?token=``, ``X-Sharewalk-Token`` or ``Authorization: Bearer``."""
    query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
    if query.get("token"):
        return query["token"][0]
    header = _header(scope, b"x-sharewalk-token")
    if header:
        return header
    auth = _header(scope, b"authorization")
    if auth and auth.lower().startswith("bearer "):
        return auth[7:].strip()
    return None


def _host_name(host_header: str | None) -> str:
    """The host name of a ``Host`` header, lower case; ``""`` if missing or malformed
    (``[::1``, ``[zz]:80``: refused, never an error of the server)."""
    if not host_header:
        return ""
    try:
        return (urlsplit(f"//{host_header}").hostname or "").lower()
    except ValueError:
        return ""


def _netloc(url: str) -> str | None:
    """The ``host:port`` of an ``Origin`` header, lower case; ``None`` if malformed."""
    try:
        return urlsplit(url).netloc.lower()
    except ValueError:
        return None


def same_origin(origin: str | None, host_header: str | None) -> bool:
    """Whether a request's ``Origin`` (if any) is this server (its ``Host``)."""
    if origin is None:
        return True
    netloc = _netloc(origin)
    return netloc is not None and netloc != "" and netloc == (host_header or "").lower()


class Guard:
    """ASGI middleware: the token (when set), a loopback ``Host`` (when not), and the
    ``Origin`` of WebSockets."""

    def __init__(self, app: ASGIApp, token: str | None, allowed_hosts: tuple[str, ...] | None) -> None:
        self.app = app
        self.token = token.encode() if token is not None else None
        self.allowed_hosts = allowed_hosts

    def _refusal(self, scope: Scope) -> tuple[int, str] | None:
        if self.token is not None:
            supplied = supplied_token(scope)
            if supplied is None:
                return 401, "this server needs its token: add ?token=T to the address"
            if not hmac.compare_digest(supplied.encode("utf-8", "replace"), self.token):
                return 401, "wrong token"
        elif self.allowed_hosts is not None:
            name = _host_name(_header(scope, b"host"))
            if not (is_loopback(name) or name in self.allowed_hosts):
                return 403, "this server answers only on its loopback address (e.g. http://127.0.0.1:PORT/)"
        if scope["type"] == "websocket" and not same_origin(_header(scope, b"origin"), _header(scope, b"host")):
            return 403, "a page from another site may not connect"
        return None

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        refusal = self._refusal(scope)
        if refusal is None:
            await self.app(scope, receive, send)
            return
        status, text = refusal
        if scope["type"] == "http":
            await PlainTextResponse(text, status_code=status, headers=SECURITY_HEADERS)(scope, receive, send)
        else:  # accepted, then closed with 1008 and the reason: the page can tell a wrong token
            await receive()  # websocket.connect (a refusal before accepting reaches a browser as 1006)
            await send({"type": "websocket.accept"})
            await send({"type": "websocket.close", "code": 1008, "reason": text})


# ------------------------------------------------------------------ broadcasting
class Hub:
    """Wakes every page's sender when the session changes; :meth:`notify` may be called
    from any thread and returns at once (one pending wake-up at most)."""

    def __init__(self) -> None:
        self.loop: asyncio.AbstractEventLoop | None = None
        self.wakers: set[asyncio.Event] = set()
        self._pending = False
        self._lock = threading.Lock()

    def notify(self) -> None:
        loop = self.loop
        if loop is None:
            return
        with self._lock:
            if self._pending:
                return
            self._pending = True
        try:
            loop.call_soon_threadsafe(self._wake)
        except RuntimeError:  # the loop is closed: the server is shutting down
            pass

    def _wake(self) -> None:
        with self._lock:
            self._pending = False
        for waker in self.wakers:
            waker.set()


# ------------------------------------------------------------------ the app
def create_app(session: TabletSession, *, token: str | None = None,
               allowed_hosts: tuple[str, ...] | None = LOOPBACK_HOSTS) -> ASGIApp:
    """The ASGI app of the page for ``session``. ``token``: required on every request
    (``None``: none, and the ``Host`` must be one of ``allowed_hosts``, ``None``: any)."""
    static = static_table()
    hub = Hub()
    period = 1.0 / session.params.update_rate_hz
    query = "" if token is None else "?token=" + quote(token, safe="")
    page = static["index.html"][0].decode("utf-8").replace("{{query}}", html.escape(query)).encode("utf-8")

    async def index(request: Request) -> Response:
        return Response(page, media_type=MEDIA_TYPES[".html"], headers=SECURITY_HEADERS)

    async def asset(request: Request) -> Response:
        entry = static.get(request.path_params["name"])
        if entry is None or request.path_params["name"] == "index.html":
            return PlainTextResponse("not found", status_code=404, headers=SECURITY_HEADERS)
        return Response(entry[0], media_type=entry[1], headers=SECURITY_HEADERS)

    def hello() -> dict[str, Any]:
        version, state = session.snapshot()
        return {"type": "hello", "map": session.map_json(), "state": {"type": "state", **state},
                "path": session.current_path(), "strategy": session.scenario.strategy,
                "update_rate_hz": session.params.update_rate_hz, "speed": session.speed}

    async def api_state(request: Request) -> Response:
        return JSONResponse(hello(), headers=SECURITY_HEADERS)

    async def handle(raw: str | bytes) -> dict[str, Any]:
        try:
            msg = parse_message(raw)
        except MessageError as exc:
            return error_message(str(exc))
        try:
            return await _answer(session, msg)
        except Exception as exc:  # never crash the connection: say what went wrong
            log.exception("tablet command %r failed", msg)
            return error_message(f"internal error while handling {msg.type!r}: {type(exc).__name__}: {exc}")

    async def api_command(request: Request) -> Response:
        content_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if content_type != "application/json":
            return JSONResponse(error_message("expected a JSON body (Content-Type: application/json)"),
                                status_code=415, headers=SECURITY_HEADERS)
        if not same_origin(request.headers.get("origin"), request.headers.get("host")):
            return JSONResponse(error_message("a page from another site may not send commands"), status_code=403,
                                headers=SECURITY_HEADERS)
        body = b""
        async for chunk in request.stream():
            body += chunk
            if len(body) > MAX_MESSAGE_BYTES:
                return JSONResponse(error_message(f"expected at most {MAX_MESSAGE_BYTES} bytes"), status_code=413,
                                    headers=SECURITY_HEADERS)
        reply = await handle(body)
        return JSONResponse(reply, status_code=400 if reply["type"] == "error" else 200, headers=SECURITY_HEADERS)

    async def ws_endpoint(websocket: WebSocket) -> None:
        lock = asyncio.Lock()

        async def send(obj: dict[str, Any]) -> None:
            text = json.dumps(obj, separators=(",", ":"))
            async with lock:
                await websocket.send_text(text)

        waker = asyncio.Event()
        last_seq = session.last_seq
        sender: asyncio.Task[None] | None = None
        replies: set[asyncio.Task[None]] = set()

        async def reply(raw: str | bytes) -> None:
            try:
                await send(await handle(raw))
            except (WebSocketDisconnect, RuntimeError, OSError):
                pass  # the page went away before its answer

        try:
            await websocket.accept()
            await send(hello())
            hub.wakers.add(waker)
            sender = asyncio.create_task(_sender(session, send, waker, last_seq, period))
            while True:
                message = await websocket.receive()
                if message["type"] == "websocket.disconnect":
                    break
                raw = message.get("text")
                if raw is None:
                    raw = message.get("bytes") or b""
                # each message in its own task: a Stop is not queued behind a Go still planning
                task = asyncio.create_task(reply(raw))
                replies.add(task)
                task.add_done_callback(replies.discard)
        except (WebSocketDisconnect, RuntimeError, OSError):
            pass  # the page went away (during the handshake too)
        finally:
            hub.wakers.discard(waker)
            if sender is not None:
                sender.cancel()
            await asyncio.gather(*([sender] if sender is not None else []), *replies, return_exceptions=True)

    async def lifespan(app: Starlette) -> Any:
        hub.loop = asyncio.get_running_loop()
        session.add_listener(hub.notify)
        try:
            yield
        finally:
            session.remove_listener(hub.notify)
            hub.loop = None

    routes = [Route("/", index), Route("/static/{name}", asset), Route("/api/state", api_state),
              Route("/api/command", api_command, methods=["POST"]), WebSocketRoute("/ws", ws_endpoint)]
    app = Starlette(routes=routes, lifespan=_lifespan_context(lifespan))
    return Guard(app, token, None if token is not None else allowed_hosts)


def _lifespan_context(gen: Any) -> Any:
    from contextlib import asynccontextmanager

    return asynccontextmanager(gen)


async def _sender(session: TabletSession, send: Any, waker: asyncio.Event, last_seq: int, period: float) -> None:
    """One page's updates: after each wake-up, the latest state, then the new events, at
    most once per ``period`` (a slow page only delays itself; states in between are skipped)."""
    loop = asyncio.get_running_loop()
    last_version, last_sent = -1, -period
    try:
        while True:
            await waker.wait()
            delay = last_sent + period - loop.time()
            if delay > 0:
                await asyncio.sleep(delay)
            waker.clear()
            last_sent = loop.time()
            version, state = session.snapshot()
            events = session.events_since(last_seq)
            if version != last_version:
                last_version = version
                await send({"type": "state", **state})
            if events:
                last_seq = events[-1]["seq"]
                for event in coalesce(events):
                    await send(event)
    except (WebSocketDisconnect, RuntimeError, OSError):
        return  # the page went away: the receiving side ends the connection


def coalesce(events: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The events one update sends: every ``path`` and ``announce``, and of the actuator
    events (``event``) only the newest of each kind (a chattering brake toggling every
    7 ms sends at most one brake event per update, its latest value), in order."""
    newest = {e["kind"]: e["seq"] for e in events if e["type"] == "event"}
    return [e for e in events if e["type"] != "event" or newest[e["kind"]] == e["seq"]]


async def _answer(session: TabletSession, msg: Any) -> dict[str, Any]:
    from anyio import to_thread

    from ..planning import PlanningError

    if isinstance(msg, PingRequest):
        import time

        return {"type": "pong", "id": msg.id, "wall_time": time.time()}
    if isinstance(msg, PlanRequest):
        try:
            plan = await to_thread.run_sync(session.plan, msg.place)
        except PlanningError as exc:
            return {"type": "plan", "ok": False, "place": msg.place, "detail": str(exc),
                    "text": f"Sorry, I cannot find a safe way to {display_name(msg.place)} from here. "
                            f"{plain_reason(exc.message)}"}
        data = plan.to_json()
        return {"type": "plan", "ok": True, "place": msg.place, "label": display_name(msg.place),
                "polyline": data["polyline"], "length_m": data["length_m"],
                "max_curvature_per_m": data["max_curvature_per_m"], "min_clearance_m": data["min_clearance_m"]}
    if isinstance(msg, GoRequest):
        result = await to_thread.run_sync(session.go, msg.place)
        return {"type": "ack", "command": "go", "place": msg.place, **result}
    result = await to_thread.run_sync(session.stop)
    return {"type": "ack", "command": "stop", **result}
