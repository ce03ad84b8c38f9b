"""A simulated user who responds to the vibrating bracelets (thesis §5.4-§5.5).

Between cues the person drifts like the ``drift`` user (low-pass filtered white noise on
``omega``, §5.3.2). When a bracelet starts vibrating (cue ``psi = +1``: left, "turn
left"; ``-1``: right), the person registers it after a reaction time and then, with
probability ``comply_probability``, turns towards the indicated side at ``turn_rate``
(on top of their drift) until they register that the bracelet stopped. With probability
``confuse_probability`` a complying person misreads the side and turns the wrong way,
as the participant of Exp4 in Fig 5.13 did. A person who ignores a cue drifts on. While
the bracelet keeps vibrating, a person who ignored it or turns the wrong way decides
again after every further reaction time (a vibration that does not stop tells them that
what they do is not what is asked); one who turns the right way goes on turning.

Defaults and their sources:

* ``reaction = 0.5 s``: a vibrotactile choice reaction (which side?) of older adults,
  whose simple reaction times to touch are around 0.3-0.4 s and choice reactions
  markedly longer. The bracelet's own lag (20 ms plus a 35 ms rise, §3.1) is not part of
  it: :class:`~sharewalk.devices.SimulatedBracelets` adds it, so a cue is acted on about
  0.56 s after the controller sends it.
* ``turn_rate = 25 deg/s``: a deliberate, comfortable change of walking direction; far
  gentler than a braked turn (v/R = 200 deg/s at 1 m/s).
* ``comply_probability = 0.85``, ``confuse_probability = 0.05``: most cues are followed,
  and one of the four participants of Fig 5.13 misread them.
* ``spread = 0``: identical users; with ``spread > 0`` every walker of a batch draws its
  own reaction time, turn rate and drift intensity, each scaled by a factor uniform in
  ``[1 - spread, 1 + spread]``, and its own probabilities likewise (clipped to [0, 1]):
  a population for Monte Carlo comparisons (:func:`draw_population`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._params import param, validate
from ..control.base import Observation
from ..geometry.path import Path
from ..noise import RandomStream
from .steering import DriftSteering

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class HapticResponse:
    """How a person responds to the bracelets (the ``[user.haptic]`` table)."""

    reaction: float = param(0.5, unit="s", symbol="", source="older adults' vibrotactile choice reaction",
                            doc="time from a bracelet change to the person acting on it", ge=0.0, le=5.0)
    turn_rate: float = param(math.radians(25.0), unit="rad/s", degrees=True, symbol="",
                             source="chosen (comfortable walking turn)",
                             doc="angular velocity of a complying turn", gt=0.0, le=math.radians(180.0))
    comply_probability: float = param(0.85, unit="", symbol="", source="chosen (§5.5.1)",
                                      doc="probability of following a cue", ge=0.0, le=1.0)
    confuse_probability: float = param(0.05, unit="", symbol="", source="Exp4 of Fig 5.13",
                                       doc="probability that a followed cue is read on the wrong side",
                                       ge=0.0, le=1.0)
    spread: float = param(0.0, unit="", symbol="", source="chosen",
                          doc="relative spread of the parameters across a batch (a population)", ge=0.0, lt=1.0)

    def __post_init__(self) -> None:
        validate(self)


class WalkerTraits(NamedTuple):
    """Per-walker parameters of a population (arrays of shape (B,))."""

    reaction: FloatArray
    turn_rate: FloatArray
    comply: FloatArray
    confuse: FloatArray
    sigma: FloatArray


def draw_population(steering: HapticResponsiveSteering, noise: RandomStream) -> WalkerTraits:
    """Each walker's traits: the nominal values scaled by factors uniform in
    ``[1 - spread, 1 + spread]`` drawn from the walker's own stream."""
    h = steering.haptic
    b = len(noise)

    def factor() -> FloatArray:
        if h.spread == 0.0:
            return np.ones(b)
        return noise.uniform(1.0 - h.spread, 1.0 + h.spread)

    return WalkerTraits(h.reaction * factor(), h.turn_rate * factor(),
                        np.clip(h.comply_probability * factor(), 0.0, 1.0),
                        np.clip(h.confuse_probability * factor(), 0.0, 1.0), steering.sigma * factor())


class HapticUserState(NamedTuple):
    drift: FloatArray  # the drift process omega [rad/s]
    cue: FloatArray  # bracelet value currently felt
    changed_at: FloatArray  # time [s] it last changed
    registered: FloatArray  # the cue the person has reacted to
    response: FloatArray  # -1, 0, +1: the side the person is turning to
    decided_at: FloatArray  # time [s] of the last decision about the current cue
    traits: WalkerTraits


@dataclass(frozen=True, kw_only=True)
class HapticResponsiveSteering(DriftSteering):
    """``"haptic_responsive"``: a drifting user who turns when a bracelet vibrates."""

    haptic: HapticResponse = field(default_factory=HapticResponse)

    def __post_init__(self) -> None:
        validate(self)

    def init(self, batch: int, path: Path, noise: RandomStream, obs: Observation | None) -> HapticUserState:
        traits = draw_population(self, noise)
        z = np.zeros(batch)
        return HapticUserState(np.full(batch, self.bias), z, z, z, z, z, traits)

    def step(self, state: HapticUserState, obs: Observation, dt: float, noise: RandomStream,
             cues: Mapping[str, Any] | None = None) -> tuple[HapticUserState, FloatArray]:
        tr = state.traits
        a = math.exp(-dt / self.tau)
        drift = self.bias + a * (state.drift - self.bias) + tr.sigma * math.sqrt(1.0 - a * a) * noise.next()
        u_comply = noise.uniform_next()
        u_confuse = noise.uniform_next()
        raw = np.asarray((cues or {}).get("bracelet", 0.0), dtype=float) * np.ones_like(drift)
        t = obs.t
        changed = raw != state.cue
        changed_at = np.where(changed, t, state.changed_at)
        new_cue = (t - changed_at >= tr.reaction - 1e-12) & (raw != state.registered)
        # an ignored or misread, still vibrating cue is reconsidered after every reaction time
        again = ((raw != 0) & (raw == state.registered) & (state.response != raw)
                 & (t - state.decided_at >= tr.reaction - 1e-12))
        ready = new_cue | again
        side = np.where(u_confuse < tr.confuse, -raw, raw)
        new_response = np.where((raw != 0) & (u_comply < tr.comply), side, 0.0)
        response = np.where(ready, new_response, state.response)
        registered = np.where(ready, raw, state.registered)
        decided_at = np.where(ready, t, state.decided_at)
        omega = drift + response * tr.turn_rate
        return HapticUserState(drift, raw, changed_at, registered, response, decided_at, tr), omega


def population_table(steering: HapticResponsiveSteering, batch: int, seed: int = 0) -> list[dict[str, float]]:
    """The traits each walker of a batch would draw (for reports), SI units."""
    from ..noise import walker_seeds

    tr = draw_population(steering, RandomStream(walker_seeds(seed, batch)))
    return [{"reaction_s": float(tr.reaction[i]), "turn_rate_radps": float(tr.turn_rate[i]),
             "comply_probability": float(tr.comply[i]), "confuse_probability": float(tr.confuse[i]),
             "sigma_radps": float(tr.sigma[i])} for i in range(batch)]
