"""Simulation: the loop, worlds with obstacles, scenarios and results."""

from .loop import SimSettings, simulate_walkers
from .result import Result
from .world import World

__all__ = ["Result", "SimSettings", "World", "simulate_walkers"]
