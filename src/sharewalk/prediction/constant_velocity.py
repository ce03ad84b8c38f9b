"""The constant-velocity predictor: the standard baseline of pedestrian prediction.

Schöller et al. 2020 ("What the constant velocity model can teach us about pedestrian
motion prediction", IEEE RA-L 5(2)) show it is competitive with learned predictors on
ETH/UCY.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._params import ParameterError, param, validate
from .base import FloatArray, SceneContext, check_inputs, current_state


@dataclass(frozen=True, kw_only=True)
class ConstantVelocityParams:
    """Parameters of :class:`ConstantVelocity`."""

    fit_steps: int = param(2, unit="", symbol="", source="the standard baseline (Schöller et al. 2020: last two "
                           "observations)", doc="observations the velocity is fitted on (least squares; 2: the "
                           "difference of the last two)", ge=2, le=1000)

    def __post_init__(self) -> None:
        validate(self)
        if isinstance(self.fit_steps, bool) or int(self.fit_steps) != self.fit_steps:
            raise ParameterError("fit_steps", f"expected an integer, got {self.fit_steps!r}")


@dataclass(frozen=True)
class ConstantVelocity:
    """Each person keeps the velocity of their recent past.

    The velocity is the least-squares slope over the person's last ``fit_steps`` valid
    observations (:func:`~sharewalk.prediction.base.current_state`); the prediction
    starts from the last valid observation, so ``p(now + h dt) = p_last + v (s + h dt)``
    where ``s`` is the time since that observation.

    Missing observations (NaN rows): skipped; the fit uses the last ``fit_steps`` valid
    ones at their true instants. A person seen once stays where they were seen; a person
    never seen gets NaN rows. ``context`` is ignored.
    """

    params: ConstantVelocityParams = ConstantVelocityParams()

    def predict(self, history: ArrayLike, horizon_steps: int, dt: float, *,
                context: SceneContext | None = None) -> FloatArray:
        """``(N, horizon_steps, 2)`` predicted positions [m]; see :class:`~sharewalk.prediction.base.Predictor`."""
        h = check_inputs(history, horizon_steps, dt, context)
        position, velocity, _ = current_state(h, dt, self.params.fit_steps)
        steps = np.arange(1, horizon_steps + 1, dtype=float) * dt
        return position[:, None, :] + velocity[:, None, :] * steps[None, :, None]
