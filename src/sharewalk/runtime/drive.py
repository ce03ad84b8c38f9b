"""A scenario run through the runtime: :func:`drive_scenario` (``sharewalk drive``).

The scenario's strategy (the same controller object the simulator steps) runs in a
:class:`~sharewalk.runtime.core.Runtime` against a
:class:`~sharewalk.runtime.simulated.SimulatedWalkerIO` of its plant and user: in wall-clock
time (``realtime=True``, optionally ``speed`` times faster), or on a
:class:`~sharewalk.runtime.simulated.SimClock` as fast as possible, which gives the
trajectory of :func:`sharewalk.sim.scenario.simulate` with the same seed (batch 1).
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable
from typing import Any

from ..errors import InputError
from .core import Runtime, RuntimeParams, RuntimeReport, Tick
from .simulated import SimClock, SimulatedWalkerIO


def runtime_problems(scenario: Any, batch: int | None = None) -> list[tuple[str, str]]:
    """What keeps a scenario from running on the runtime: ``(key, why)`` pairs."""
    out = []
    b = scenario.batch if batch is None else batch
    if b != 1:
        out.append(("sim.batch", f"a walker is one walker: expected 1, got {b}"))
    if scenario.estimator is not None:
        out.append(("localization.model", "the runtime's controller sees the pose the WalkerIO reads (a real "
                    "walker's localization); expected \"truth\" for the simulated walker"))
    if scenario.faults is not None and scenario.faults.any:
        out.append(("faults", "the simulator's fault injection does not run on the runtime (its faults are "
                    "FaultyWalkerIO's); remove [faults]"))
    if scenario.crowd_for is not None:
        out.append(("obstacles_moving", "moving people are not simulated by the runtime's walker; remove "
                    "[[obstacles_moving]] and [pedestrians]"))
    if scenario.replanning is not None and scenario.replanning.enabled:
        out.append(("replanning.enabled", "re-planning is not run by the runtime; set enabled = false"))
    if scenario.settings.stop_at_path_end is False:
        out.append(("sim.stop_at_path_end", "the runtime always ends at the end of the path; expected true"))
    return out


def check_scenario(scenario: Any, batch: int | None = None) -> None:
    """Raise :class:`InputError` naming the keys the runtime cannot run."""
    problems = runtime_problems(scenario, batch)
    if problems:
        raise InputError(problems, scenario.source)


def drive_scenario(scenario: Any, *, seed: int | None = None, realtime: bool = False,
                   duration_s: float | None = None, speed: float = 1.0,
                   on_tick: Callable[[Tick], None] | None = None, stop: threading.Event | None = None,
                   params: RuntimeParams | None = None) -> tuple[RuntimeReport, list[Tick] | None, SimulatedWalkerIO]:
    """Run ``scenario`` through the runtime (module docstring); returns the report, the
    ticks (kept on the simulated clock; ``None`` with ``realtime``, where ``on_tick`` sees
    each one) and the IO. ``duration_s`` defaults to the scenario's, ``params`` to
    :meth:`RuntimeParams.for_scenario` (its ``dt``)."""
    check_scenario(scenario)
    params = params or RuntimeParams.for_scenario(scenario)
    if duration_s is None:
        duration_s = scenario.settings.duration
    if realtime:
        io = SimulatedWalkerIO.from_scenario(scenario, seed=seed)
        runtime = Runtime(scenario.controller, io, scenario.path, params)
        ticks = None
        callback = on_tick
    else:
        clock = SimClock()
        io = SimulatedWalkerIO.from_scenario(scenario, seed=seed, clock=clock)
        runtime = Runtime(scenario.controller, io, scenario.path, params, clock=clock, sleep=clock.sleep)
        kept: list[Tick] = []
        ticks = kept

        def callback(tick: Tick) -> None:
            kept.append(tick)
            if on_tick is not None:
                on_tick(tick)
    try:
        report = runtime.run(duration_s, stop=stop, on_tick=callback, speed=speed if realtime else 1.0)
    finally:
        io.close()
    report.extra.update({"strategy": scenario.strategy, "vehicle": io.vehicle, "realtime": bool(realtime),
                         "plant_time_s": io.t, "scenario": scenario.source})
    return report, ticks, io


def with_duration(scenario: Any, duration_s: float) -> Any:
    """The scenario with ``[sim] duration_s`` replaced (validated as the simulator's)."""
    return scenario.replace(settings=dataclasses.replace(scenario.settings, duration=duration_s))
