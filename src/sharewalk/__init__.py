"""sharewalk: authority-sharing control of assistive robotic walkers.

The Python API mirrors the CLI::

    import sharewalk
    scenario = sharewalk.load_scenario("scenarios/spline_attitude.toml")
    result = sharewalk.simulate(scenario)
    result.metrics["mean_abs_lateral_error_m"]

The names below are imported on first use (PEP 562), so that ``import sharewalk.control``
on a walker's computer loads the control core only, not the scenario layer (pydantic,
shapely, scipy).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

__all__ = ["GroupScenario", "Result", "Scenario", "ScenarioError", "__version__", "load_group_scenario",
           "load_scenario", "parse_group_scenario", "parse_scenario", "simulate", "simulate_group_scenario"]

_LAZY = {"Result": "sim.result", "Scenario": "sim.scenario", "ScenarioError": "sim.scenario",
         "load_scenario": "sim.scenario", "parse_scenario": "sim.scenario", "simulate": "sim.scenario",
         "GroupScenario": "group.scenario", "load_group_scenario": "group.scenario",
         "parse_group_scenario": "group.scenario", "simulate_group_scenario": "group.scenario"}

if TYPE_CHECKING:  # pragma: no cover
    from .group.scenario import GroupScenario, load_group_scenario, parse_group_scenario, simulate_group_scenario
    from .sim.result import Result
    from .sim.scenario import Scenario, ScenarioError, load_scenario, parse_scenario, simulate


#: Subpackages and modules reachable as attributes (``sharewalk.sim``) before their import.
_SUBMODULES = ("contract", "control", "devices", "errors", "experiments", "geometry", "group", "io", "localization",
               "metrics", "models", "noise", "planning", "sim", "testing", "users", "viz", "cli")


def __getattr__(name: str) -> Any:
    from importlib import import_module

    if name in _LAZY:
        value = getattr(import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        return import_module(f".{name}", __name__)
    raise AttributeError(f"module 'sharewalk' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
