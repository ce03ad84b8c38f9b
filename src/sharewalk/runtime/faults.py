"""A fault-injecting :class:`~sharewalk.runtime.core.WalkerIO` wrapper, for the watchdog's tests.

:class:`FaultyWalkerIO` forwards to an inner IO and, from a given read (or write) on,
injects one fault (:data:`FAULTS`):

* ``"late"``: the read returns ``late_s`` late (it sleeps, or moves a simulated clock);
* ``"exception"``: the read raises :class:`InjectedFault`;
* ``"nan"``: the read's ``field`` (default ``x``) is NaN (``"inf"``: infinite);
* ``"frozen"``: the read repeats the last good observation, its clock frozen too
  (``freeze_clock=False``: values frozen, a fresh ``t``); there is nothing to repeat
  before the first good read, so the fault starts after it;
* ``"drop"``: writes are silently not forwarded (the walker never applies them; its
  :meth:`acknowledged` count stops, as a device's echoed sequence number would);
* ``"write_error"``: the write raises (a transport that reports the failure).

``count`` limits the fault to that many reads or writes (``None``: for ever);
:attr:`FaultyWalkerIO.injected` counts the faults actually injected.

``FaultyWalkerIO(io, ...)`` offers what the inner IO offers beyond :class:`WalkerIO`,
and nothing else: ``set_time_scale`` (:class:`~sharewalk.runtime.core.SimulatedTime`)
and ``set_path`` (:class:`~sharewalk.runtime.core.SimulatedPerson`) only when the inner
IO has them (the constructor returns the matching subclass), ``pose`` always (it raises
``AttributeError`` when the inner IO has none).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..contract import Command, Observation
from ..geometry.path import Path
from .core import SimulatedPerson, SimulatedTime, WalkerFault

#: The faults :class:`FaultyWalkerIO` injects.
FAULTS = ("late", "exception", "nan", "inf", "frozen", "drop", "write_error")

_READ_FAULTS = ("late", "exception", "nan", "inf", "frozen")


class InjectedFault(WalkerFault):
    """The fault a :class:`FaultyWalkerIO` raises."""


class FaultyWalkerIO:
    """Wraps ``io`` and injects ``fault`` from read (or write) number ``at`` (0-based)."""

    def __new__(cls, io: Any, *args: Any, **kwargs: Any) -> FaultyWalkerIO:
        if cls is FaultyWalkerIO:  # the subclass offering what the inner IO offers
            cls = _CLASSES[(isinstance(io, SimulatedTime), isinstance(io, SimulatedPerson))]
        return super().__new__(cls)

    def __init__(self, io: Any, fault: str, *, at: int = 0, count: int | None = None, late_s: float = 0.05,
                 field: str = "x", freeze_clock: bool = True, sleep: Callable[[float], None] | None = None) -> None:
        if fault not in FAULTS:
            raise ValueError(f"fault: expected one of {list(FAULTS)}, got {fault!r}")
        self.io, self.fault, self.at, self.count = io, fault, int(at), count
        self.late_s, self.field, self.freeze_clock = float(late_s), field, freeze_clock
        self.sleep = sleep or time.sleep
        self.vehicle = io.vehicle
        self.actuators = tuple(io.actuators)
        self.has_steering_column = bool(io.has_steering_column)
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
        active = self.fault in _READ_FAULTS and self._active(n)
        if active and self.fault == "frozen" and self._last is not None:
            self.injected += 1
            return self._last if self.freeze_clock else self._last._replace(t=self.io.read().t)
        if active and self.fault != "frozen":
            self.injected += 1
            if self.fault == "exception":
                raise InjectedFault(f"injected read failure at read {n}")
            if self.fault == "late":
                self.sleep(self.late_s)
            obs = self.io.read()
            if self.fault in ("nan", "inf"):
                bad = np.full_like(np.asarray(getattr(obs, self.field), dtype=float),
                                   np.nan if self.fault == "nan" else np.inf)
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

    @property
    def pose(self) -> tuple[float, float, float]:
        """The inner IO's ``pose`` (``AttributeError`` if it has none)."""
        return self.io.pose


class _TimeScale:
    def set_time_scale(self, scale: float) -> None:
        """The inner simulated IO's (:class:`~sharewalk.runtime.core.SimulatedTime`)."""
        self.io.set_time_scale(scale)  # type: ignore[attr-defined]


class _Person:
    def set_path(self, path: Path) -> None:
        """The inner simulated IO's (:class:`~sharewalk.runtime.core.SimulatedPerson`)."""
        self.io.set_path(path)  # type: ignore[attr-defined]


class FaultySimulatedWalkerIO(_TimeScale, _Person, FaultyWalkerIO):
    """A :class:`FaultyWalkerIO` around a simulated walker (time scale and person)."""


class _FaultyTimeScaleIO(_TimeScale, FaultyWalkerIO):
    pass


class _FaultyPersonIO(_Person, FaultyWalkerIO):
    pass


_CLASSES: dict[tuple[bool, bool], type[FaultyWalkerIO]] = {
    (False, False): FaultyWalkerIO, (True, True): FaultySimulatedWalkerIO,
    (True, False): _FaultyTimeScaleIO, (False, True): _FaultyPersonIO,
}
