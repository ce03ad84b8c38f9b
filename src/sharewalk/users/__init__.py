"""Simulated people: forward-speed profiles, steering behaviours, seeded noise."""

from ..noise import NormalStream, RandomStream, walker_seeds
from .haptic import HapticResponse, HapticResponsiveSteering, draw_population, population_table
from .speed import SPEED_PROFILES, ConstantSpeed, OscillatingSpeed, StopAndGo
from .steer_torque import (
    STEER_TORQUE_USERS,
    SteerTorqueConstant,
    SteerTorqueCooperative,
    SteerTorqueStraighten,
)
from .steering import STEERING_BEHAVIOURS, DriftSteering, FollowSteering, PersistentSteering, StraightSteering
from .user import SimulatedUser, UserState

#: ``[user] model`` name -> steering behaviour class.
USER_MODELS = {**STEERING_BEHAVIOURS, "haptic_responsive": HapticResponsiveSteering, **STEER_TORQUE_USERS}

__all__ = [
    "USER_MODELS", "HapticResponse", "HapticResponsiveSteering", "draw_population", "population_table",
    "SPEED_PROFILES", "STEER_TORQUE_USERS", "SteerTorqueConstant", "SteerTorqueCooperative",
    "SteerTorqueStraighten", "STEERING_BEHAVIOURS", "ConstantSpeed", "DriftSteering", "FollowSteering",
    "NormalStream", "RandomStream", "OscillatingSpeed", "PersistentSteering", "SimulatedUser", "StopAndGo",
    "StraightSteering",
    "UserState", "walker_seeds",
]
