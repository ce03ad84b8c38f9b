"""``sharewalk run SCENARIO.toml --live [--port P] [--speed S]``: once the run's outputs
are written, serve it to Foxglove (:func:`serve_run`).

What happens, in order:

1. the server binds ``127.0.0.1:P`` (a port in use: exit 2 with a message naming it) and
   prints ``ws://127.0.0.1:P`` and how to open it and the bundled layout in Foxglove;
2. it waits for the first client to subscribe, at most :data:`WAIT_FOR_CLIENT_S`
   (no client in time: it says so and exits 0; Ctrl-C: exit 0);
3. it plays the run at ``S`` simulated seconds per wall-clock second, printing how many
   steps it played;
4. it keeps serving the last frame (a client connecting now still gets the map and the
   last frame) until Ctrl-C, then stops cleanly: exit 0. SIGTERM stops it the same way,
   at any stage.
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import InputError
from .layout import layout_path

#: Seconds the server waits for the first client before giving up (exit 0).
WAIT_FOR_CLIENT_S = 600.0


def serve_run(scenario: Any, result: Any, *, port: int = 8765, speed: float = 1.0, console: Any = None,
              host: str = "127.0.0.1", wait_for_client_s: float | None = WAIT_FOR_CLIENT_S,
              hold_s: float | None = None) -> int:
    """Serve ``result`` (of ``scenario``) live (module docstring); the exit status (0 done
    or stopped by Ctrl-C; ``InputError`` for a port in use, which the CLI turns into 2).
    ``hold_s``: how long the last frame stays served (None: until Ctrl-C)."""
    from .server import LiveServer

    def say(text: str) -> None:
        if console is not None:
            console.print(text, markup=False, soft_wrap=True)

    try:
        live = LiveServer(result, scenario, host=host, port=port, speed=speed)
    except ValueError as exc:
        raise InputError([("--live", str(exc))]) from None
    with live:  # binds the port (a port in use: PortInUseError, an InputError: exit 2)
        rate = "as fast as possible" if math.isinf(speed) else f"{speed:g}x real time"
        say(f"live: serving {live.run.rows} steps of {live.run.walkers} walker(s) on {live.url} ({rate})")
        say(f"live: in Foxglove, Open connection > Foxglove WebSocket > {live.url}; layout: Layouts > Import "
            f"from file > {layout_path()}")
        previous = _on_sigterm()
        stage = "before a client connected"
        try:
            if not live.wait_for_client(wait_for_client_s):
                say("live: stopped before a client connected" if live.stopped else
                    f"live: no client connected within {wait_for_client_s:g} s; stopping")
                return 0
            stage = ""
            say("live: client connected; playing")
            played = live.play()
            t = live.run.t
            if live.stopped:
                say(f"live: stopped after {played} steps")
                return 0
            say(f"live: played {played} steps ({t[played - 1] - t[0]:.2f} s simulated); serving the last frame "
                "until Ctrl-C" if played else "live: nothing played")
            live.hold(hold_s)
        except KeyboardInterrupt:
            say(f"live: stopped (Ctrl-C) {stage or f'after {live.rows_played} steps'}")
        except Terminated:
            say(f"live: stopped (SIGTERM) {stage or f'after {live.rows_played} steps'}")
        finally:
            _restore_sigterm(previous)
    return 0


class Terminated(BaseException):  # noqa: N818 (a signal, as KeyboardInterrupt)
    """Raised out of the SIGTERM handler, as SIGINT raises :class:`KeyboardInterrupt`."""


def _raise_terminated(signum: int, frame: Any) -> None:
    # Raising (and nothing else): the handler runs on the main thread between bytecodes,
    # possibly inside ``Event.wait()``; taking a lock here (``Event.set()``) could deadlock
    raise Terminated


def _on_sigterm() -> Any:
    """SIGTERM stops the server as Ctrl-C does (exit 0): its handler raises
    :class:`Terminated`. Returns the previous handler, to restore (None off the main
    thread, where no handler can be installed)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _raise_terminated)


def _restore_sigterm(previous: Any) -> None:
    if previous is not None:
        import signal

        signal.signal(signal.SIGTERM, previous)
