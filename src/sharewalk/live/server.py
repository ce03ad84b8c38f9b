"""The live server: a run played over the Foxglove WebSocket protocol (foxglove-sdk).

Life of a :class:`LiveServer`:

1. :meth:`~LiveServer.start` binds ``host:port`` (127.0.0.1 by default; port 0 picks a
   free one) and advertises the topics of :mod:`.channels`; the static map is published
   at once. A port in use raises :class:`PortInUseError` (an ``InputError``: exit 2).
2. :meth:`~LiveServer.wait_for_client` waits until a client subscribes to a channel (up
   to a timeout, or until :meth:`~LiveServer.stop`), then :data:`SETTLE_S` more so that
   a Foxglove layout's panels have subscribed to their topics before the first step.
3. :meth:`~LiveServer.play` publishes the log row by row, row ``k`` at wall-clock time
   ``start + (t_k - t_0) / speed`` (``speed``: simulated seconds per wall-clock second;
   ``math.inf``: as fast as it can), each message stamped with its simulated time
   (:func:`~sharewalk.live.channels.log_time_ns`). A row already late is sent at once:
   the playback never skips a row, it falls behind instead.
4. :meth:`~LiveServer.hold` keeps serving: a client that subscribes later gets the map
   and the last frame again, until :meth:`~LiveServer.stop` or a timeout.
5. :meth:`~LiveServer.close` stops the server (also as a context manager).

Messages published while no client subscribes to a channel are dropped by the SDK; each
client's outgoing queue holds :attr:`LiveServer.backlog` messages (the SDK drops the
oldest beyond it, for a client slower than the playback).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Any

from ..errors import InputError
from .channels import EVENTS_TOPIC, MAP_TOPIC, SCENE_TOPIC, SIGNALS_TOPIC, TF_TOPIC, log_time_ns, signal_schema
from .scene import LiveRun

DEFAULT_HOST = "127.0.0.1"
#: Wall-clock seconds between the first subscription and the first step played.
SETTLE_S = 0.5
#: Bounds of a client's outgoing queue [messages] (the SDK's default is 1024).
MIN_BACKLOG, MAX_BACKLOG = 1024, 1 << 17


class PortInUseError(InputError):
    """The live server's port is taken (exit status 2)."""


class _Listener:
    """The SDK's server listener: counts subscriptions and flags a resend of the static
    scene (and, once played, the last frame) for a client that subscribes."""

    def __init__(self) -> None:
        self.subscribed = threading.Event()
        self.resend = threading.Event()
        self.lock = threading.Lock()
        self.subscriptions: dict[tuple[int, int], str] = {}

    def on_subscribe(self, client: Any, channel: Any) -> None:
        with self.lock:
            self.subscriptions[(client.id, channel.id)] = channel.topic
        self.resend.set()
        self.subscribed.set()

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        with self.lock:
            self.subscriptions.pop((client.id, channel.id), None)


class LiveServer:
    """A run served over the Foxglove WebSocket protocol (module docstring).

    ``result``: a run with its per-step log (single or group); ``scenario``: its scenario
    (the map's walls, landmarks and places, the walker's geometry), or None. ``speed``
    [simulated s per wall-clock s] > 0, ``math.inf`` for as fast as possible.

    >>> with LiveServer(result, scenario, port=0, speed=10.0) as live:  # doctest: +SKIP
    ...     print(live.url)
    ...     if live.wait_for_client(30.0):
    ...         live.play()
    """

    def __init__(self, result: Any, scenario: Any = None, *, host: str = DEFAULT_HOST, port: int = 8765,
                 speed: float = 1.0, name: str = "sharewalk") -> None:
        if not (speed > 0 and not math.isnan(speed)):
            raise ValueError(f"speed: expected a number > 0 (math.inf: as fast as possible), got {speed!r}")
        if not 0 <= int(port) < 65536:
            raise ValueError(f"port: expected an integer in 0..65535 (0: any free port), got {port!r}")
        self.run = LiveRun(result, scenario)
        self.host, self.requested_port, self.speed, self.name = host, int(port), float(speed), name
        self.backlog = max(MIN_BACKLOG, min(MAX_BACKLOG, 4 * self.run.rows + len(self.run.events) + 16))
        self._stop = threading.Event()
        self._listener = _Listener()
        self._server: Any = None
        self._last_row: int | None = None
        self.rows_played = 0
        #: Messages published per topic (the static map's resends included).
        self.published: dict[str, int] = {t: 0 for t in (MAP_TOPIC, SCENE_TOPIC, TF_TOPIC, SIGNALS_TOPIC, EVENTS_TOPIC)}

    # ------------------------------------------------------------------ life cycle
    def start(self) -> LiveServer:
        import foxglove
        from foxglove.channels import FrameTransformsChannel, LogChannel, SceneUpdateChannel
        from foxglove.websocket import Capability

        static = self.run.static_update()  # (before binding: a failure here leaves no server running)
        self._context = context = foxglove.Context()  # kept: dropping it detaches the server from the channels
        try:
            self._server = foxglove.start_server(name=self.name, host=self.host, port=self.requested_port,
                                                 capabilities=[Capability.Time], server_listener=self._listener,
                                                 context=context, message_backlog_size=self.backlog)
        except RuntimeError as exc:
            if "in use" in str(exc).lower():
                raise PortInUseError([(f"--port {self.requested_port}", f"{self.host}:{self.requested_port} is already in "
                                       "use (another server, or an earlier sharewalk --live?); choose another port")]
                                     ) from None
            raise InputError([("--live", f"cannot serve on {self.host}:{self.requested_port}: {exc}")]) from None
        try:  # the server is bound: whatever fails now closes it (``__exit__`` does not run when ``__enter__`` raises)
            self._map = SceneUpdateChannel(MAP_TOPIC, context=context)
            self._scene = SceneUpdateChannel(SCENE_TOPIC, context=context)
            self._tf = FrameTransformsChannel(TF_TOPIC, context=context)
            self._signals = foxglove.Channel(SIGNALS_TOPIC, schema=signal_schema(self.run.fields), context=context)
            self._events = LogChannel(EVENTS_TOPIC, context=context)
            self._static = static
            self._publish_static()
        except BaseException:
            self.close()
            raise
        return self

    @property
    def port(self) -> int:
        """The port the server listens on (the one chosen for port 0)."""
        self._need_started()
        return int(self._server.port)

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    def stop(self) -> None:
        """Ask :meth:`wait_for_client`, :meth:`play` and :meth:`hold` to return (thread-safe)."""
        self._stop.set()

    @property
    def stopped(self) -> bool:
        return self._stop.is_set()

    def close(self) -> None:
        """Stop playing and close the server (idempotent)."""
        self._stop.set()
        if self._server is not None:
            server, self._server = self._server, None
            server.stop()

    def __enter__(self) -> LiveServer:
        return self.start() if self._server is None else self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def subscriptions(self) -> dict[tuple[int, int], str]:
        """The current subscriptions: ``(client id, channel id)`` -> topic."""
        with self._listener.lock:
            return dict(self._listener.subscriptions)

    # ------------------------------------------------------------------ playing
    def wait_for_client(self, timeout_s: float | None = None, settle_s: float = SETTLE_S) -> bool:
        """Wait until a client subscribes (``timeout_s`` [s]; None: until :meth:`stop`),
        then ``settle_s`` more; whether one did (false on timeout or stop)."""
        self._need_started()
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not self._listener.subscribed.is_set():
            if self._stop.is_set() or (deadline is not None and time.monotonic() >= deadline):
                return False
            self._listener.subscribed.wait(0.05 if deadline is None else max(0.0, min(0.05, deadline - time.monotonic())))
        end = time.monotonic() + settle_s
        while not self._stop.is_set() and time.monotonic() < end:
            self._service()
            self._stop.wait(min(0.02, max(0.0, end - time.monotonic())))
        return not self._stop.is_set()

    def play(self, progress: Callable[[int], None] | None = None) -> int:
        """Publish the log row by row, paced by :attr:`speed` (module docstring); returns
        the rows played (fewer than the log's when :meth:`stop` was called)."""
        self._need_started()
        run = self.run
        t0 = float(run.t[0])
        start = time.monotonic()
        for k in range(run.rows):
            if self._stop.is_set():
                break
            if math.isfinite(self.speed):
                target = start + (float(run.t[k]) - t0) / self.speed
                delay = target - time.monotonic()
                if delay > 0 and self._stop.wait(delay):
                    break
            self._service(last_frame=False)  # the next step is on its way: only the map
            self.publish_row(k)
            if progress is not None:
                progress(k)
        return self.rows_played

    def publish_row(self, k: int) -> None:
        """Publish row ``k``: its scene, frames, signals and events, and the server time."""
        run = self.run
        ns = log_time_ns(run.t[k])
        self._server.broadcast_time(ns)
        self._scene.log(run.scene_update(k), log_time=ns)
        self._tf.log(run.transforms(k), log_time=ns)
        self._signals.log(run.signals_json(k), log_time=ns)
        for message in run.event_logs(k):
            self._events.log(message, log_time=ns)
            self.published[EVENTS_TOPIC] += 1
        for topic in (SCENE_TOPIC, TF_TOPIC, SIGNALS_TOPIC):
            self.published[topic] += 1
        self._last_row = k
        self.rows_played += 1

    def hold(self, timeout_s: float | None = None) -> None:
        """Keep serving after the run (a late client gets the map and the last frame) until
        :meth:`stop` or ``timeout_s`` [s] (None: until :meth:`stop`)."""
        self._need_started()
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not self._stop.is_set():
            if deadline is not None and time.monotonic() >= deadline:
                return
            self._service()
            self._stop.wait(0.05)

    # ------------------------------------------------------------------ internals
    def _service(self, last_frame: bool = True) -> None:
        """Resend the static scene (and, with ``last_frame``, the last frame once one was
        played) after a new subscription."""
        if self._listener.resend.is_set():
            self._listener.resend.clear()
            self._publish_static()
            if last_frame and self._last_row is not None:
                k = self._last_row
                ns = log_time_ns(self.run.t[k])
                self._scene.log(self.run.scene_update(k), log_time=ns)
                self._tf.log(self.run.transforms(k), log_time=ns)
                self._server.broadcast_time(ns)

    def _publish_static(self) -> None:
        self._map.log(self._static, log_time=log_time_ns(self.run.t[0]))
        self.published[MAP_TOPIC] += 1

    def _need_started(self) -> None:
        if self._server is None:
            raise RuntimeError("the live server is not running: call start() first (or use it as a context manager)")


def play(result: Any, scenario: Any = None, *, host: str = DEFAULT_HOST, port: int = 8765, speed: float = 1.0,
         wait_for_client_s: float | None = None, hold_s: float | None = 0.0,
         on_start: Callable[[LiveServer], None] | None = None) -> LiveServer:
    """Serve ``result`` live: start the server, call ``on_start(server)`` (e.g. to print
    its URL or to keep it to :meth:`~LiveServer.stop` it from another thread), wait for a
    client (``wait_for_client_s`` [s], None: until stopped; no client in time: nothing is
    played), play the run at ``speed``, hold the last frame ``hold_s`` [s] (None: until
    stopped) and close. Returns the closed server (``rows_played``, ``published``)."""
    live = LiveServer(result, scenario, host=host, port=port, speed=speed)
    with live:
        if on_start is not None:
            on_start(live)
        if live.wait_for_client(wait_for_client_s):
            live.play()
            if hold_s is None or hold_s > 0:
                live.hold(hold_s)
    return live
