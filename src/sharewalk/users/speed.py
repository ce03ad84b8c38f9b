"""Forward-speed profiles of simulated users (the walker's ``v`` is always the user's).

Each profile is a frozen parameter dataclass with ``init(batch)`` and
``step(state, t, dt) -> (state, v)``; ``v`` [m/s] is never negative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._params import ParameterError, param, validate

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class ConstantSpeed:
    """``v(t) = mean``."""

    mean: float = param(1.0, unit="m/s", symbol="v_user", source="§6.6 (v_user = 1 m/s)",
                        doc="forward speed", ge=0.0, le=3.0)

    def __post_init__(self) -> None:
        validate(self)

    def init(self, batch: int) -> None:
        return None

    def step(self, state: None, t: float, dt: float, batch: int) -> tuple[None, FloatArray]:
        return None, np.full(batch, self.mean)


@dataclass(frozen=True, kw_only=True)
class OscillatingSpeed:
    """``v(t) = mean + amplitude sin(2 pi f t + phase)``: the walking-like user of
    §5.3.2 (Fig 5.6: mean 1 m/s, amplitude 0.5 m/s, 0.3 Hz)."""

    mean: float = param(1.0, unit="m/s", symbol="", source="§5.3.2", doc="mean speed", gt=0.0, le=3.0)
    amplitude: float = param(0.5, unit="m/s", symbol="", source="§5.3.2", doc="oscillation amplitude (at most the "
                             "mean, itself at most 3 m/s)", ge=0.0, le=3.0)
    frequency: float = param(0.3, unit="Hz", symbol="", source="§5.3.2; plausible range chosen",
                             doc="oscillation frequency", gt=0.0, le=10.0)
    phase: float = param(0.0, unit="rad", symbol="", source="chosen", doc="phase at t = 0 (one turn either way)",
                         ge=-2.0 * math.pi, le=2.0 * math.pi)

    def __post_init__(self) -> None:
        validate(self)
        if self.amplitude > self.mean:
            raise ParameterError("amplitude", f"must not exceed the mean speed {self.mean} m/s "
                                 "(the user never walks backwards)")

    def init(self, batch: int) -> None:
        return None

    def step(self, state: None, t: float | FloatArray, dt: float, batch: int) -> tuple[None, FloatArray]:
        if np.ndim(t):  # each walker's own clock (environments that reset walkers one at a time)
            v = self.mean + self.amplitude * np.sin(2.0 * math.pi * self.frequency * np.asarray(t) + self.phase)
            return None, np.broadcast_to(np.maximum(v, 0.0), (batch,)).astype(float)
        v = self.mean + self.amplitude * math.sin(2.0 * math.pi * self.frequency * t + self.phase)
        return None, np.full(batch, max(v, 0.0))


class StopAndGoState(NamedTuple):
    travelled: FloatArray  # distance walked so far [m]
    next_stop: NDArray[np.int64]  # index of the next stop
    resume_at: FloatArray  # time [s] at which a stopped user walks again (-inf: walking)
    v: FloatArray  # speed of the previous step [m/s]


@dataclass(frozen=True, kw_only=True)
class StopAndGo:
    """Walks at ``mean`` and stands still for ``duration`` seconds each time the distance
    walked reaches a stop ``position`` [m]; ``stops`` is a tuple of
    ``(position_m, duration_s)`` in increasing position (the stop of §7.6.1 is 5 s).
    ``acceleration`` [m/s^2]: how fast the user regains ``mean`` after a stop (and at the
    start); ``None`` walks at ``mean`` at once. ``deceleration`` [m/s^2]: how fast the user
    slows down to stand at a stop position, ``v <= sqrt((b dt / 2)^2 + 2 b (position -
    travelled)) - b dt / 2`` (the speed from which steps ``b dt`` slower cover exactly the
    remaining distance); ``None`` (the default) stops at once."""

    mean: float = param(1.0, unit="m/s", symbol="", source="§7.5", doc="walking speed", gt=0.0, le=3.0)
    stops: tuple[tuple[float, float], ...] = param(((5.0, 5.0),), unit="m, s", symbol="",
                                                   source="§7.6.1 (5 s stop)",
                                                   doc="(position, duration) pairs")
    acceleration: float | None = param(None, unit="m/s^2", symbol="", source="chosen",
                                       doc="speed gained per second after a stop (none: at once; plausible range "
                                           "chosen)", gt=0.0, le=10.0)
    deceleration: float | None = param(None, unit="m/s^2", symbol="", source="chosen",
                                       doc="speed lost per second when braking to stand at a stop (none: stops "
                                           "at once; plausible range chosen)", gt=0.0, le=10.0)

    def __post_init__(self) -> None:
        validate(self)
        prev = -math.inf
        for k, stop in enumerate(self.stops):
            if len(stop) != 2:
                raise ParameterError("stops", f"stop {k} must be [position_m, duration_s]")
            pos, dur = stop
            if not (math.isfinite(pos) and math.isfinite(dur)) or pos < 0 or dur < 0:
                raise ParameterError("stops", f"stop {k} needs a position >= 0 m and a duration >= 0 s")
            if pos <= prev:
                raise ParameterError("stops", "stop positions must increase")
            prev = pos

    def init(self, batch: int) -> StopAndGoState:
        return StopAndGoState(np.zeros(batch), np.zeros(batch, dtype=np.int64),
                              np.full(batch, -math.inf), np.zeros(batch))

    def step(self, state: StopAndGoState, t: float, dt: float,
             batch: int) -> tuple[StopAndGoState, FloatArray]:
        n = len(self.stops)
        positions = np.array([p for p, _ in self.stops] + [math.inf])
        durations = np.array([d for _, d in self.stops] + [0.0])
        nxt = state.next_stop
        resume = state.resume_at
        reached = (nxt < n) & (state.travelled >= positions[nxt])
        resume = np.where(reached, t + durations[nxt], resume)
        nxt = np.where(reached, nxt + 1, nxt)
        v = np.where(t < resume, 0.0, self.mean)
        if self.acceleration is not None:
            v = np.minimum(v, state.v + self.acceleration * dt)
        if self.deceleration is not None:
            remaining = np.maximum(positions[nxt] - state.travelled, 0.0)  # inf when no stop is left
            half = 0.5 * self.deceleration * dt  # v dt + (v - b dt) dt + ... = remaining
            v = np.minimum(v, np.sqrt(half * half + 2.0 * self.deceleration * remaining) - half)
        return StopAndGoState(state.travelled + v * dt, nxt, resume, v), v


SPEED_PROFILES = {"constant": ConstantSpeed, "oscillating": OscillatingSpeed, "stop_and_go": StopAndGo}
