"""sharewalk: authority-sharing control of assistive robotic walkers.

The Python API mirrors the CLI::

    import sharewalk
    scenario = sharewalk.load_scenario("scenarios/spline_attitude.toml")
    result = sharewalk.simulate(scenario)
    result.metrics["mean_abs_lateral_error_m"]
"""

from .sim.result import Result
from .sim.scenario import Scenario, ScenarioError, load_scenario, parse_scenario, simulate

__version__ = "0.1.0"

__all__ = ["Result", "Scenario", "ScenarioError", "__version__", "load_scenario",
           "parse_scenario", "simulate"]
