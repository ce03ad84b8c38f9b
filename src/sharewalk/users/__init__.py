"""Simulated people: forward-speed profiles, steering behaviours, seeded noise."""

from .noise import NormalStream, walker_seeds
from .speed import SPEED_PROFILES, ConstantSpeed, OscillatingSpeed, StopAndGo
from .steering import STEERING_BEHAVIOURS, DriftSteering, FollowSteering, StraightSteering
from .user import SimulatedUser, UserState

__all__ = [
    "SPEED_PROFILES", "STEERING_BEHAVIOURS", "ConstantSpeed", "DriftSteering", "FollowSteering",
    "NormalStream", "OscillatingSpeed", "SimulatedUser", "StopAndGo", "StraightSteering",
    "UserState", "walker_seeds",
]
