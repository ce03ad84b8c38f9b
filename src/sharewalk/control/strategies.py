"""Authority-sharing strategies built on the path-following laws.

``"none"``: the user alone (a plain rollator); ``"path_following"``: the robot always in
control with law (6.2) or Theorem 1 (2.12). Issue-level strategies (braking, haptic,
simulated passivity, variable stiffness) add their own classes with the same contract.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._params import param, validate
from ..geometry.frenet import advance_abscissa, frame_velocity
from ..geometry.path import Path
from ..models.geometry import WalkerGeometry
from .approach import DEFAULT_APPROACH_GAIN, TanhApproach
from .base import Command, ControllerBase, Observation, sanitize
from .laws import FrameState, frame_signals, frame_terms, initial_abscissa


@dataclass(frozen=True, kw_only=True)
class UserOnlyParams:
    """Parameters of the monitoring frame of strategy ``"none"`` (it never acts)."""

    kappa_x: float = param(1.0, unit="1/m", symbol="kappa_x", source="(4.7); plausible range chosen",
                           doc="frame velocity gain", gt=0.0, le=100.0)
    approach_gain: float = param(DEFAULT_APPROACH_GAIN, unit="1/m", symbol="k", source="(4.10); plausible range chosen",
                                 doc="gain of delta(l) used for the logged e_theta", gt=0.0, le=100.0)

    def __post_init__(self) -> None:
        validate(self)


class UserOnly(ControllerBase):
    """Strategy ``"none"``: the robot never acts; the walker is an ordinary rollator.

    It still tracks a dynamic Frenet frame (4.7) so that the same
    signals (``e_theta``, ``l_y``) are logged as for the other strategies.
    """

    actuators: tuple[str, ...] = ()
    imposes_omega = False

    def __init__(self, path: Path, params: UserOnlyParams | None = None,
                 geometry: WalkerGeometry | None = None) -> None:
        del geometry  # the one constructor shape; this strategy needs no walker geometry
        self.path = path
        self.params = params or UserOnlyParams()
        self.approach = TanhApproach(k=self.params.approach_gain)

    def init(self, batch: int, observation: Observation | None = None) -> FrameState:
        return FrameState(initial_abscissa(self.path, batch, observation))

    def step(self, state: FrameState, obs: Observation, dt: float) -> tuple[FrameState, Command]:
        obs, _ = sanitize(obs)
        f = frame_terms(self.path, state.s, obs, self.approach)
        s_dot = obs.v * frame_velocity(f.theta_tilde, f.l_x, self.params.kappa_x)  # (4.7)
        s_next = advance_abscissa(self.path, state.s, s_dot, dt)
        z = np.zeros_like(state.s)
        return FrameState(s_next), Command(authority=z, omega=z, signals=frame_signals(state.s, f))
