"""The steering controllers of the §7.6.1 experiment (the steering singularity).

Position loops (velocity mode, ``steer_rate = gain (phi_ref - phi)``) on three steering
references, used by :mod:`sharewalk.experiments.chapter7`:

* :class:`PositionSteering`: ``phi_d`` of (7.11) (this chapter's reference, no variable
  stiffness);
* :class:`SingularSteering`: ``phi_1 = atan(d omega°/v)`` and ``phi_2 = sat(phi_1)`` on
  Soetanto's ``omega°`` (7.21), with :class:`SingularSteeringParams`.

They share the measurement and the finite-command guards of
:mod:`sharewalk.control.stiffness`, and are importable from there as well.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._params import param, validate
from ..geometry.frenet import advance_abscissa
from ..geometry.path import Path
from ..models.geometry import WalkerGeometry
from .approach import TanhApproach
from .base import Command, ControllerBase, Observation, walker_geometry
from .laws import FrameState, SoetantoLaw, SoetantoParams, frame_signals, frame_terms, initial_abscissa
from .stiffness import (
    STEERING_ACTUATORS,
    StiffnessParams,
    _all_finite,
    _approach_param,
    _check_distance,
    _gain,
    _measure,
    _zero_where,
    frame_reference,
)

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

__all__ = ["DEFAULT_POSITION_GAIN", "PositionSteering", "PositionSteeringParams", "SingularSteering",
           "SingularSteeringParams"]

_SOETANTO = SoetantoParams()


#: Gain of the steering-angle loops of §7.6.1 in velocity mode [1/s] (chosen: the thesis gives none).
DEFAULT_POSITION_GAIN = 10.0


@dataclass(frozen=True, kw_only=True)
class SingularSteeringParams:
    """Steering to Soetanto's ``omega°`` (7.21) through ``phi_1 = atan(d omega°/v)`` (§7.6.1).

    ``kappa_x`` is the ``kappa_1`` of (2.12) (the name (7.21) uses); the gains default to
    those of :class:`~sharewalk.control.laws.SoetantoParams`.
    """

    kappa_x: float = _gain(_SOETANTO.kappa1, "1/s", "kappa_x", "(7.21) (kappa_1 of (2.12))",
                           "frame velocity gain on l_x")
    kappa2: float = _gain(_SOETANTO.kappa2, "1/s", "kappa_2", "(7.21)", "attitude error gain")
    kappa3: float = _gain(_SOETANTO.kappa3, "1/m^2", "kappa_3", "(7.21)", "lateral error gain")
    saturation: float | None = param(None, unit="rad", symbol="L", source="§7.6.1: 45 deg for phi_2",
                                     doc="saturation of the steering reference (none: phi_1, 45 deg: phi_2)",
                                     gt=0.0, le=0.5 * math.pi)
    position_gain: float = _gain(DEFAULT_POSITION_GAIN, "1/s", "", "chosen (§7.6.1 gives none)",
                                 "gain of the steering angle loop in velocity mode", le=200.0)
    approach_gain: float = _approach_param()

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True, kw_only=True)
class PositionSteeringParams(StiffnessParams):
    """Case ``"phi_d"`` of §7.6.1: the chapter-7 reference ``phi_d`` (:class:`StiffnessParams`)
    tracked by a position loop of gain ``position_gain``."""

    position_gain: float = _gain(DEFAULT_POSITION_GAIN, "1/s", "", "chosen (§7.6.1 gives none)",
                                 "gain of the steering angle loop in velocity mode", le=200.0)


def _position_command(s_next: FloatArray, frame: dict[str, FloatArray], ok: BoolArray, phi: FloatArray,
                      phi_ref: FloatArray, v: FloatArray, gain: float, d: float,
                      extra: dict[str, FloatArray]) -> tuple[FrameState, Command]:
    """Velocity-mode position loop ``steer_rate = gain (phi_ref - phi)`` on a reference angle
    (``frame``: the frame signals; ``extra``: more signals)."""
    with np.errstate(over="ignore", invalid="ignore"):
        curvature = np.tan(phi_ref) / d
        omega = v * curvature
        rate = gain * (phi_ref - phi)
    ok = _all_finite(ok, [curvature, omega, rate, *extra.values()])
    out = _zero_where(ok, {"authority": np.ones_like(phi), "omega": omega, "curvature": curvature,
                           "steer_rate": rate})
    mode = ok.astype(float)
    signals = dict(frame)
    signals.update(_zero_where(ok, {"phi_ref": phi_ref, "e_phi": phi - phi_ref, **extra}))
    signals = _zero_where(_all_finite(np.ones_like(ok), list(signals.values())), signals)
    actuators = {"steer_mode": mode, "steer_rate": out["steer_rate"], "steer_torque": np.zeros_like(phi)}
    return FrameState(s_next), Command(authority=out["authority"], omega=out["omega"], curvature=out["curvature"],
                                       actuators=actuators, signals=signals)


class PositionSteering(ControllerBase):
    """Case ``"phi_d"`` of §7.6.1: the motors (velocity mode) track ``phi_d`` of (7.11)
    with ``steer_rate = position_gain (phi_d - phi)`` and no variable stiffness.

    Only ``kappa_x``, ``kappa_theta`` and ``approach_gain`` of the :class:`StiffnessParams`
    are used. ``phi_d`` does not depend on ``v``, so a still walker keeps its wheels.
    """

    actuators: tuple[str, ...] = STEERING_ACTUATORS
    imposes_omega = True
    step_metrics = ("steering",)

    def __init__(self, path: Path, params: PositionSteeringParams | StiffnessParams | None = None,
                 geometry: WalkerGeometry | None = None, *, front_distance: float | None = None,
                 position_gain: float | None = None) -> None:
        """``params`` (:class:`PositionSteeringParams`, or plain :class:`StiffnessParams`
        with the default position gain), ``geometry`` for ``d``; the keywords override."""
        self.path = path
        self.params = params or PositionSteeringParams()
        d = front_distance if front_distance is not None else walker_geometry(geometry).front_distance
        self.front_distance = _check_distance(d, "front_distance")
        gain = position_gain if position_gain is not None else getattr(self.params, "position_gain",
                                                                       DEFAULT_POSITION_GAIN)
        self.position_gain = _check_distance(gain, "position_gain")
        self.approach = TanhApproach(k=self.params.approach_gain)

    def init(self, batch: int, observation: Observation | None = None) -> FrameState:
        return FrameState(initial_abscissa(self.path, batch, observation))

    def step(self, state: FrameState, obs: Observation, dt: float) -> tuple[FrameState, Command]:
        p = self.params
        obs, ok, phi, _ = _measure(obs)
        f = frame_terms(self.path, state.s, obs, self.approach)
        with np.errstate(over="ignore", invalid="ignore"):
            ref = frame_reference(f, phi, obs.v, p, self.front_distance)
        s_next = advance_abscissa(self.path, state.s, obs.v * ref.xi_dot, dt)
        return _position_command(s_next, frame_signals(state.s, f), ok, phi, ref.phi_d, obs.v, self.position_gain,
                                 self.front_distance, {"phi_d": ref.phi_d, "phi_d_dot": ref.phi_d_dot})


class SingularSteering(ControllerBase):
    """Cases ``"phi_1"`` and ``"phi_2"`` of §7.6.1: steering to Soetanto's ``omega°`` (7.21).

    ``phi_1 = atan(d omega°/v)``, computed as ``atan2(d omega°, max(v, 0))`` so that a
    still walker gets exactly ``+-90 deg`` (0 if ``omega° = 0``), the singularity of §7.3;
    with ``saturation`` set, ``phi_2 = sat(phi_1)`` (45 deg in §7.6.1). The motors
    (velocity mode) track it with ``steer_rate = position_gain (phi_ref - phi)``. The
    frame and ``omega°`` are those of :class:`~sharewalk.control.laws.SoetantoLaw`.
    """

    actuators: tuple[str, ...] = STEERING_ACTUATORS
    imposes_omega = True
    step_metrics = ("steering",)

    def __init__(self, path: Path, params: SingularSteeringParams | None = None,
                 geometry: WalkerGeometry | None = None, *, front_distance: float | None = None) -> None:
        self.path = path
        self.params = params or SingularSteeringParams()
        d = front_distance if front_distance is not None else walker_geometry(geometry).front_distance
        self.front_distance = _check_distance(d, "front_distance")
        p = self.params
        self._law = SoetantoLaw(path, SoetantoParams(kappa1=p.kappa_x, kappa2=p.kappa2, kappa3=p.kappa3,
                                                     approach_gain=p.approach_gain))

    def init(self, batch: int, observation: Observation | None = None) -> FrameState:
        return self._law.init(batch, observation)

    def step(self, state: FrameState, obs: Observation, dt: float) -> tuple[FrameState, Command]:
        p = self.params
        d = self.front_distance
        clean, ok, phi, _ = _measure(obs)
        law_state, law_cmd = self._law.step(state, clean, dt)
        omega_c = law_cmd.omega
        with np.errstate(over="ignore", invalid="ignore"):
            phi_1 = np.arctan2(d * omega_c, np.maximum(clean.v, 0.0))
        phi_ref = phi_1 if p.saturation is None else np.clip(phi_1, -p.saturation, p.saturation)
        return _position_command(law_state.s, dict(law_cmd.signals), ok, phi, phi_ref, clean.v, p.position_gain, d,
                                 {"phi_1": phi_1, "omega_soetanto": omega_c})
