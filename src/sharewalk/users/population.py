"""A population of simulated people who act on every walker plant (issue 20 item 2).

The comparison of strategies (``strategy-comparison``, Table 10.1) must change the walker
and not the person. :class:`PopulationUser` is one person per walker of a batch, drawn
once from their own random stream (walker ``i`` uses the child stream ``i +
walker_offset`` of the root seed, :func:`~sharewalk.noise.walker_seeds`), so person ``i``
has the same traits and the same moment-to-moment noise on the braked, the diff-drive
and the front-steering walker, whatever the batch split and the strategy.

Traits (drawn in this order from the person's stream, every factor uniform in
``[1 - spread, 1 + spread]``):

1. the cue response and drift of the fitted chapter-5 participants
   (:class:`~sharewalk.users.haptic.HapticResponsiveSteering` with
   :data:`~sharewalk.experiments.chapter5.FITTED_HAPTIC_RESPONSE`'s values: reaction,
   turn rate, compliance, confusion, drift intensity ``sigma``, release reaction, turn
   growth, lean), by :func:`~sharewalk.users.haptic.draw_population`;
2. the walking pace: a factor on the mean and the amplitude of the oscillating speed of
   the chapter-5 lab participants (0.8 +- 0.3 m/s at 0.3 Hz), and the phase of the
   oscillation, uniform in ``[0, 2 pi)``;
3. the grip on a steering column: factors on the hand stiffness ``K_h`` and damping
   ``B_h`` of the default :class:`~sharewalk.models.walkers.FrontSteeringHardware` (10 N m/rad,
   0.5 N m s/rad; the options ``population.hand_stiffness`` and ``population.hand_damping``,
   not a scenario's ``[vehicle]`` table).

How each trait acts on each plant (the walker decides, not the person):

============  ==========================  ===========================  ===============================
trait         braked (§5)                 diff_drive (§6, §8)          front_steering (§7)
============  ==========================  ===========================  ===============================
drift         the turning rate omega_u    omega_u turns the walker     omega_u sets the angle wanted,
              of the passive walker       (motors off); the motors     phi_u = atan(d omega_u / v),
              (brakes off)                override it when on          clipped to phi_max
cue response  turns on the bracelets'     no bracelets: never cued     no bracelets: never cued
              cues
pace          v, always the person's      v with the motors off; the   v, always the person's
              (5.1)                       motors set it when on
grip          none (no column)            none (no column)             the column torque
                                                                       K_h (phi_u - phi) - B_h phi_dot
============  ==========================  ===========================  ===============================

On the front-steering walker the person is a torque user (``acts_on = "torque"``): the
intent carries the torque and also the turning rate ``omega_u`` the person wants, so a
comfort metric compares what the person wanted with what the walker did on every plant
(:mod:`sharewalk.metrics.comfort`). The grip is the hand model of
:class:`~sharewalk.models.walkers.FrontSteeringHardware`, with each person's gains (drawn
around the :class:`PopulationParams` nominal values).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._params import param, validate
from ..contract import Observation
from ..geometry.path import Path
from ..models.geometry import WalkerGeometry
from ..models.walkers import FrontSteeringHardware, UserIntent
from ..noise import RandomStream, walker_seeds
from .haptic import HapticResponse, HapticResponsiveSteering, HapticUserState, WalkerTraits
from .steering import DriftSteering

FloatArray = NDArray[np.float64]

#: What the person acts on, by plant: a turning rate, or a torque on the steering column.
ACTS_ON = {"unicycle": "omega", "braked": "omega", "diff_drive": "omega", "front_steering": "torque"}

_HW = FrontSteeringHardware()
_DRIFT = DriftSteering()


def _fitted_response() -> HapticResponse:
    """The chapter-5 fitted participants' cue response (45 deg/s, no growth, a 34.5 deg/s
    lean, 0.35 s release; :data:`sharewalk.experiments.chapter5.FITTED_HAPTIC_RESPONSE`,
    repeated here so that the users layer does not import the experiments; a test ties
    the two: tests/users/test_population.py)."""
    return HapticResponse(spread=0.3, release_reaction=0.35, turn_rate=math.radians(45.0),
                          turn_rate_growth=0.0, lean_step=math.radians(34.5))


@dataclass(frozen=True, kw_only=True)
class PopulationParams:
    """The population of :class:`PopulationUser` (option ``population`` of
    ``strategy-comparison``)."""

    sigma: float = param(_DRIFT.sigma, unit="rad/s", symbol="sigma_omega", source="§5.3.2 drift (DriftSteering.sigma)",
                         doc="nominal stationary std of the person's drift in turning rate", ge=0.0, le=5.0)
    tau: float = param(_DRIFT.tau, unit="s", symbol="tau", source="§5.3.2 drift (DriftSteering.tau)",
                       doc="correlation time of the drift", gt=0.0, le=60.0)
    haptic: HapticResponse = field(default_factory=_fitted_response)
    pace_mean: float = param(0.8, unit="m/s", symbol="", source="chapter 5 lab participants "
                             "(chapter5.LAB_SPEED.mean; a test ties them)", doc="nominal mean walking speed", gt=0.0, le=2.0)
    pace_amplitude: float = param(0.3, unit="m/s", symbol="", source="chapter 5 lab "
                                  "participants (chapter5.LAB_SPEED.amplitude; a test ties them)",
                                  doc="nominal amplitude of the speed's oscillation (at most the mean)", ge=0.0,
                                  le=2.0)
    pace_frequency: float = param(0.3, unit="Hz", symbol="", source="§5.3.2 (0.3 Hz; chapter5.LAB_SPEED.frequency)",
                                  doc="frequency of the speed's oscillation", gt=0.0, le=5.0)
    hand_stiffness: float = param(_HW.hand_stiffness, unit="N m/rad", symbol="K_h",
                                  source="FrontSteeringHardware.hand_stiffness",
                                  doc="nominal stiffness of the person's grip on a steering column", gt=0.0,
                                  le=100.0)
    hand_damping: float = param(_HW.hand_damping, unit="N m s/rad", symbol="B_h",
                                source="FrontSteeringHardware.hand_damping",
                                doc="nominal damping of the person's grip", ge=0.0, le=10.0)
    spread: float = param(0.3, unit="", symbol="", source="chapter 5 participants (30 %)",
                          doc="relative spread of every trait across the population (the cue response's own "
                              "spread is replaced by it)", ge=0.0, lt=1.0)

    def __post_init__(self) -> None:
        validate(self)
        if self.pace_amplitude > self.pace_mean:
            from .._params import ParameterError

            raise ParameterError("pace_amplitude", "must not exceed pace_mean (the person never walks backwards)")

    def steering(self) -> HapticResponsiveSteering:
        """The drift and cue response, with the population's spread."""
        return HapticResponsiveSteering(sigma=self.sigma, tau=self.tau,
                                        haptic=dataclasses.replace(self.haptic, spread=self.spread))


class PersonTraits(NamedTuple):
    """Each person's traits, ``(B,)`` arrays [SI]."""

    response: WalkerTraits  # drift and cue response (sharewalk.users.haptic)
    pace_mean: FloatArray
    pace_amplitude: FloatArray
    pace_phase: FloatArray
    hand_stiffness: FloatArray
    hand_damping: FloatArray


class PopulationState(NamedTuple):
    """:class:`PopulationUser`'s state. **Not a pure value**: ``noise`` is advanced by every step."""

    steering: HapticUserState
    traits: PersonTraits
    noise: RandomStream


def draw_traits(params: PopulationParams, steering_state: HapticUserState, noise: RandomStream) -> PersonTraits:
    """The traits after the cue response's (already drawn into ``steering_state``)."""
    b = len(noise)
    s = params.spread

    def factor() -> FloatArray:
        return np.ones(b) if s == 0.0 else noise.uniform(1.0 - s, 1.0 + s)

    pace = factor()
    phase = noise.uniform(0.0, 2.0 * math.pi)
    k_h, b_h = params.hand_stiffness * factor(), params.hand_damping * factor()
    return PersonTraits(steering_state.traits, params.pace_mean * pace, params.pace_amplitude * pace, phase, k_h, b_h)


class PopulationUser:
    """The people of :class:`PopulationParams` on the plant ``plant`` (module docstring).

    ``init(batch, seed, observation, walker_offset)`` / ``step(state, observation, dt,
    cues) -> (state, UserIntent)`` as :class:`~sharewalk.users.user.SimulatedUser`. On a
    torque plant the intent carries both the column torque and the wanted ``omega``.
    """

    def __init__(self, path: Path, params: PopulationParams | None = None, plant: str = "braked",
                 geometry: WalkerGeometry | None = None) -> None:
        if plant not in ACTS_ON:
            raise ValueError(f"plant: expected one of {sorted(ACTS_ON)}, got {plant!r}")
        self.path = path
        self.params = params or PopulationParams()
        self.plant = plant
        self.geometry = geometry or WalkerGeometry()
        self._steering = self.params.steering()

    @property
    def acts_on(self) -> str:
        return ACTS_ON[self.plant]

    def init(self, batch: int, seed: int | np.random.SeedSequence = 0, observation: Observation | None = None,
             walker_offset: int = 0) -> PopulationState:
        noise = RandomStream(walker_seeds(seed, batch, walker_offset))
        st = self._steering.init(batch, self.path, noise, observation)
        return PopulationState(st, draw_traits(self.params, st, noise), noise)

    def traits(self, batch: int, seed: int = 0, walker_offset: int = 0) -> PersonTraits:
        """The traits the people of a batch draw (what :meth:`init` draws)."""
        return self.init(batch, seed, None, walker_offset).traits

    def step(self, state: PopulationState, obs: Observation, dt: float,
             cues: Mapping[str, Any] | None = None) -> tuple[PopulationState, UserIntent]:
        tr = state.traits
        t = obs.t
        wave = np.sin(2.0 * math.pi * self.params.pace_frequency * np.asarray(t, dtype=float) + tr.pace_phase)
        v = np.maximum(tr.pace_mean + tr.pace_amplitude * wave, 0.0)
        steer, omega = self._steering.step(state.steering, obs, dt, state.noise, cues or {})
        new = PopulationState(steer, tr, state.noise)
        if self.acts_on != "torque":
            return new, UserIntent(v, omega)
        g = self.geometry
        moving = v > 1e-6
        phi = obs.phi if obs.phi is not None else np.zeros_like(v)
        phi_rate = obs.phi_rate if obs.phi_rate is not None else np.zeros_like(v)
        wanted = np.where(moving, np.arctan2(g.front_distance * omega, np.where(moving, v, 1.0)), phi)
        wanted = np.clip(wanted, -g.max_steering, g.max_steering)
        torque = tr.hand_stiffness * (wanted - phi) - tr.hand_damping * phi_rate
        return new, UserIntent(v, omega, torque=np.where(np.isfinite(torque), torque, 0.0))


def trait_table(traits: PersonTraits) -> list[dict[str, float]]:
    """One row per person, SI units with the unit in the key (for reports)."""
    r = traits.response
    return [{"drift_sigma_radps": float(r.sigma[i]), "reaction_s": float(r.reaction[i]),
             "turn_rate_radps": float(r.turn_rate[i]), "comply_probability": float(r.comply[i]),
             "confuse_probability": float(r.confuse[i]), "release_reaction_s": float(r.release[i]),
             "lean_step_radps": float(r.lean_step[i]), "pace_mean_mps": float(traits.pace_mean[i]),
             "pace_amplitude_mps": float(traits.pace_amplitude[i]), "pace_phase_rad": float(traits.pace_phase[i]),
             "hand_stiffness_nm_per_rad": float(traits.hand_stiffness[i]),
             "hand_damping_nms_per_rad": float(traits.hand_damping[i])} for i in range(len(traits.pace_mean))]
