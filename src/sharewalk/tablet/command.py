"""``sharewalk serve``: the tablet page (ACANTO, thesis §1 and §7.6) on a local web server.

:func:`add_arguments` fills the ``serve`` sub-parser (it imports nothing heavy:
``sharewalk --help`` stays fast); :func:`run_command` checks the options, builds the
:class:`~sharewalk.tablet.session.TabletSession` (map, scenario, simulated walker) and
serves the Starlette app with uvicorn until interrupted. Exit status: 0 stopped by
Ctrl-C (SIGINT) or SIGTERM after a clean shutdown (the walker released), 2 bad input (unknown map, bad scenario, port out of
range, a non-loopback ``--host`` without ``--token``), 1 an internal error (e.g. the
port is taken).
"""

from __future__ import annotations

import argparse
import ipaddress
from typing import Any

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2

#: The default port of ``sharewalk serve`` (that of ``sharewalk run --live`` too).
DEFAULT_PORT = 8765


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``sharewalk serve`` (import nothing heavy here)."""
    parser.add_argument("--map", dest="map", default=None, metavar="lab|department|FILE",
                        help="a bundled map (see `sharewalk maps`) or a map TOML file (default: the scenario's "
                             "map, else lab); the walker starts at that map's start pose")
    parser.add_argument("--scenario", default=None, metavar="S.toml",
                        help="the scenario whose vehicle, simulated user and strategy guide the walker "
                             "(default: the bundled tablet scenario, combined braking and haptic guidance)")
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to bind (default: %(default)s, this machine only; any other needs --token)")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT,
                        help="TCP port, 0 for any free one (default: %(default)s)")
    parser.add_argument("--token", default=None,
                        help="a secret every request must carry (?token=T or the header X-Sharewalk-Token); "
                             "required when --host is not a loopback address")
    parser.add_argument("--speed", type=float, default=1.0,
                        help="simulated seconds per wall-clock second (default: %(default)s, real time)")
    parser.add_argument("--seed", type=int, default=None, help="override the scenario's [sim] seed")


def is_loopback(host: str) -> bool:
    """Whether ``host`` names only this machine (``localhost``, 127.0.0.0/8, ``::1``)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_options(args: argparse.Namespace) -> str | None:
    """The first problem with the plain options (no file read), or ``None``."""
    import math

    if not 0 <= args.port <= 65535:
        return f"--port {args.port}: expected an integer in [0, 65535]"
    if not (math.isfinite(args.speed) and 0.0 < args.speed <= 1000.0):
        return f"--speed {args.speed}: expected a number in (0, 1000]"
    if args.token is not None and (len(args.token) < 8 or not args.token.isprintable() or " " in args.token):
        return "--token: expected at least 8 printable characters without spaces"
    if not is_loopback(args.host) and args.token is None:
        return (f"--host {args.host}: binding an address other than loopback needs --token T "
                f"(every request then carries it)")
    return None


def run_command(args: argparse.Namespace, out_console: Any, err_console: Any) -> int:
    """Run ``sharewalk serve``; return the exit status (0 done, 1 internal or interrupted, 2 bad input)."""
    from ..errors import InputError

    def refuse(message: str) -> int:
        err_console.print(f"error: {message}", markup=False, soft_wrap=True)
        return EXIT_INPUT

    problem = check_options(args)
    if problem is not None:
        return refuse(problem)
    from .session import open_page

    try:
        map_data, scenario = open_page(args.map, args.scenario, seed=args.seed)
    except InputError as exc:
        return refuse(str(exc))
    from .server import TabletServer

    server = TabletServer.create(map_data, scenario, host=args.host, port=args.port, token=args.token,
                                 speed=args.speed)
    try:
        server.start()
    except OSError as exc:
        err_console.print(f"error: cannot listen on {args.host}:{args.port} ({exc})", markup=False)
        return EXIT_INTERNAL
    url = server.url(with_token=True)
    # uvicorn runs in a thread and installs no signal handler: SIGTERM (a supervisor's
    # stop) ends the wait as Ctrl-C does, so that the walker is released before exiting
    previous = _on_sigterm_interrupt()
    try:
        out_console.print(f"tablet page on {url} (map {map_data.name}, strategy "
                          f"{scenario.strategy}, speed x{args.speed:g}); Ctrl-C to stop", markup=False,
                          soft_wrap=True)
        server.wait()
    except KeyboardInterrupt:
        pass
    finally:
        _shield(previous)
        try:
            server.stop()
        finally:
            _restore(previous)
    out_console.print("stopped: the walker is released", markup=False)
    return EXIT_OK


def _on_sigterm_interrupt() -> dict[Any, Any] | None:
    """Make SIGTERM raise ``KeyboardInterrupt`` in the main thread (as SIGINT does);
    returns the previous handlers of both (``None`` off the main thread: nothing changed)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt(signal.Signals(signum).name)

    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGTERM, handler)
    return previous


def _shield(previous: dict[Any, Any] | None) -> None:
    """Ignore SIGINT and SIGTERM while the server stops, so that a second one does not
    cut the release short (only where :func:`_on_sigterm_interrupt` changed them)."""
    import signal

    if previous is not None:
        for sig in previous:
            signal.signal(sig, signal.SIG_IGN)


def _restore(previous: dict[Any, Any] | None) -> None:
    """Back to the handlers before :func:`_on_sigterm_interrupt`."""
    import signal

    for sig, handler in (previous or {}).items():
        signal.signal(sig, handler if handler is not None else signal.SIG_DFL)
