"""The real-time runtime: any strategy at its control period against a walker's IO.

:class:`Runtime` (:mod:`.core`) steps the simulator's controller objects every 7 ms
against a :class:`WalkerIO` (read the pose, encoders and steering sensors; write the
actuator commands), with a watchdog that releases the walker on any fault, and measures
the period jitter. :class:`SimulatedWalkerIO` (:mod:`.simulated`) is a scenario's plant
and user in wall-clock time; :class:`FaultyWalkerIO` (:mod:`.faults`) injects faults;
:class:`~sharewalk.runtime.serial.SerialWalkerIO` talks to a FriWalk-like device over a
serial line. The names are loaded lazily (``sharewalk --help`` imports this package).
"""

from __future__ import annotations

from typing import Any

_EXPORTS = {
    "WalkerIO": ".core", "Runtime": ".core", "RuntimeParams": ".core", "RuntimeReport": ".core", "Tick": ".core",
    "WalkerFault": ".core", "WalkerStopped": ".core", "ACTUATOR_BOUNDS": ".core",
    "SimulatedTime": ".core", "SimulatedPerson": ".core",
    "SimulatedWalkerIO": ".simulated", "SimClock": ".simulated", "WalkerCollision": ".simulated",
    "FaultyWalkerIO": ".faults", "InjectedFault": ".faults", "FAULTS": ".faults",
    "drive_scenario": ".drive", "check_scenario": ".drive",
    "SerialWalkerIO": ".serial", "SerialParams": ".serial",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        import importlib

        value = getattr(importlib.import_module(_EXPORTS[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
