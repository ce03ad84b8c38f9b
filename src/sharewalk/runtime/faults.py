"""A fault-injecting :class:`~sharewalk.runtime.core.WalkerIO` wrapper, for the watchdog's tests.

:class:`FaultyWalkerIO` forwards to an inner IO and, from a given read (or write) on,
injects one fault (:data:`FAULTS`):

* ``"late"``: the read returns ``late_s`` late (it sleeps, or moves a simulated clock);
* ``"exception"``: the read raises :class:`InjectedFault`;
* ``"nan"``: the read's ``field`` (default ``x``) is NaN (``"inf"``: infinite);
* ``"frozen"``: the read repeats the last good observation, its clock frozen too
  (``freeze_clock=False``: values frozen, a fresh ``t``);
* ``"drop"``: writes are silently not forwarded (the walker never applies them; its
  :meth:`acknowledged` count stops, as a device's echoed sequence number would);
* ``"write_error"``: the write raises (a transport that reports the failure).

``count`` limits the fault to that many reads or writes (``None``: for ever).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from ..contract import Command, Observation
from .core import SimulatedTime, WalkerFault

#: The faults :class:`FaultyWalkerIO` injects.
FAULTS = ("late", "exception", "nan", "inf", "frozen", "drop", "write_error")


class InjectedFault(WalkerFault):
    """The fault a :class:`FaultyWalkerIO` raises."""


class FaultyWalkerIO:
    """Wraps ``io`` and injects ``fault`` from read (or write) number ``at`` (0-based)."""

    def __init__(self, io: Any, fault: str, *, at: int = 0, count: int | None = None, late_s: float = 0.05,
                 field: str = "x", freeze_clock: bool = True, sleep: Callable[[float], None] | None = None) -> None:
        if fault not in FAULTS:
            raise ValueError(f"fault: expected one of {list(FAULTS)}, got {fault!r}")
        self.io, self.fault, self.at, self.count = io, fault, int(at), count
        self.late_s, self.field, self.freeze_clock = float(late_s), field, freeze_clock
        self.sleep = sleep or time.sleep
        self.vehicle = io.vehicle
        self.actuators = tuple(io.actuators)
        self.reads = 0
        self.writes = 0
        self.forwarded = 0
        self.injected = 0
        self._last: Observation | None = None

    def _active(self, n: int) -> bool:
        return n >= self.at and (self.count is None or self.injected < self.count)

    def read(self) -> Observation:
        n = self.reads
        self.reads += 1
        if self.fault in ("late", "exception", "nan", "inf", "frozen") and self._active(n):
            self.injected += 1
            if self.fault == "exception":
                raise InjectedFault(f"injected read failure at read {n}")
            if self.fault == "frozen" and self._last is not None:
                if self.freeze_clock:
                    return self._last
                return self._last._replace(t=self.io.read().t)
            if self.fault == "late":
                self.sleep(self.late_s)
            obs = self.io.read()
            if self.fault in ("nan", "inf"):
                import numpy as np

                bad = np.full_like(np.asarray(getattr(obs, self.field), dtype=float), np.nan if self.fault == "nan"
                                   else np.inf)
                obs = obs._replace(**{self.field: bad})
            return obs
        obs = self.io.read()
        self._last = obs
        return obs

    def write(self, command: Command) -> None:
        n = self.writes
        self.writes += 1
        if self.fault in ("drop", "write_error") and self._active(n):
            self.injected += 1
            if self.fault == "write_error":
                raise InjectedFault(f"injected write failure at write {n}")
            return  # dropped: the walker never sees it
        self.io.write(command)
        self.forwarded += 1

    def acknowledged(self) -> int | None:
        """The writes the walker applied (the inner IO's count, else those forwarded)."""
        inner = self.io.acknowledged()
        return self.forwarded if inner is None else int(inner)

    def release(self) -> None:
        self.io.release()

    def close(self) -> None:
        self.io.close()

    def set_time_scale(self, scale: float) -> None:
        if not isinstance(self.io, SimulatedTime):
            raise ValueError("speed != 1 needs a simulated walker")
        self.io.set_time_scale(scale)

    def __getattr__(self, name: str) -> Any:  # pose, set_path... of the inner IO
        if name == "io":
            raise AttributeError(name)
        return getattr(self.io, name)
