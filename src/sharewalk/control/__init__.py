"""Control: approaching angles, path-following laws and authority-sharing strategies."""

from .approach import DEFAULT_APPROACH_GAIN, TanhApproach, check_approach_angle
from .base import Command, Controller, Observation
from .guidance import (
    BrakingGuidance,
    BrakingHapticGuidance,
    BrakingHapticParams,
    BrakingParams,
    ChatteringBraking,
    ChatteringParams,
    GuidanceState,
    HapticGuidance,
    HapticParams,
)
from .laws import (
    AttitudeLaw,
    AttitudeLawParams,
    FrameState,
    SoetantoLaw,
    SoetantoParams,
    attitude_terms,
    frame_terms,
    lyapunov_soetanto,
)
from .passivity import PassivityParams, PassivityState, SimulatedPassivity
from .probabilistic import ProbabilisticParams, ProbabilisticSharing, reliability
from .stiffness import RigidSteering, SteeringState, StiffnessParams, VariableStiffness
from .strategies import UserOnly, UserOnlyParams

__all__ = [
    "DEFAULT_APPROACH_GAIN", "AttitudeLaw", "AttitudeLawParams", "Command", "Controller",
    "BrakingGuidance", "BrakingHapticGuidance", "BrakingHapticParams", "BrakingParams", "ChatteringBraking",
    "ChatteringParams", "GuidanceState", "HapticGuidance", "HapticParams",
    "RigidSteering", "SteeringState", "StiffnessParams", "VariableStiffness",
    "FrameState", "Observation", "PassivityParams", "PassivityState", "ProbabilisticParams",
    "ProbabilisticSharing", "SimulatedPassivity",
    "SoetantoLaw", "SoetantoParams", "TanhApproach", "UserOnly", "UserOnlyParams",
    "attitude_terms", "check_approach_angle", "frame_terms", "lyapunov_soetanto", "reliability",
]
