"""Dimensions of a walker: rear axle, wheels, front steering, footprint."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._params import ParameterError, param, validate

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class WalkerGeometry:
    """Dimensions of the walker. The thesis gives no FriWalk dimensions; these are those
    of a typical rollator (slip 11 of the spec index: plausible, documented, one place)."""

    axle_length: float = param(0.56, unit="m", symbol="b", source="(2.2); plausible range chosen",
                               doc="distance between the rear wheels (above 5 cm: a vanishing axle makes the odometry "
                                   "covariance overflow)", gt=0.05, le=3.0)
    wheel_radius: float = param(0.1, unit="m", symbol="r", source="(2.2); plausible range chosen",
                                doc="rear wheel radius (above 1 cm: a vanishing wheel makes the odometry overflow)",
                                gt=0.01, le=1.0)
    front_distance: float = param(0.6, unit="m", symbol="d", source="(2.3); plausible range chosen",
                                  doc="rear axle to virtual front wheel", gt=0.0, le=3.0)
    front_track: float = param(0.5, unit="m", symbol="w", source="(2.4); plausible range chosen",
                               doc="distance between the front wheels", gt=0.0, le=3.0)
    max_steering: float = param(math.radians(60.0), unit="rad", symbol="phi_max", source="chosen",
                                doc="steering angle limit of the virtual front wheel", gt=0.0,
                                lt=math.pi / 2)
    footprint_radius: float = param(0.4, unit="m", symbol="", source="chosen (value and plausible range)",
                                    doc="radius of the disc that covers walker and user", gt=0.0, le=3.0)
    footprint_offset: float = param(0.2, unit="m", symbol="", source="chosen (value and plausible range)",
                                    doc="footprint centre ahead of the rear axle", ge=0.0, le=3.0)

    def __post_init__(self) -> None:
        validate(self)
        if self.front_track / 2 >= self.front_distance / math.tan(self.max_steering):
            raise ParameterError("max_steering", "the inner front wheel would pass 90 degrees: "
                                 "reduce max_steering or front_track")

    @property
    def semi_axle(self) -> float:
        """``R = b / 2`` [m] (§5.2)."""
        return 0.5 * self.axle_length

    def footprint_centre(self, state: Any) -> tuple[FloatArray, FloatArray]:
        """Centre [m] of the footprint disc used for clearance and collisions."""
        return (state.x + self.footprint_offset * np.cos(state.theta),
                state.y + self.footprint_offset * np.sin(state.theta))


