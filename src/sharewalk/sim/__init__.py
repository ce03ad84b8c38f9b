"""Simulation: the loop, worlds with obstacles, scenarios, results and log writers."""

from .loop import SimSettings, simulate_walkers
from .result import Result
from .world import World
from .writers import LogWriter, MemoryWriter, NpzWriter

__all__ = ["LogWriter", "MemoryWriter", "NpzWriter", "Result", "SimSettings", "World", "simulate_walkers"]
