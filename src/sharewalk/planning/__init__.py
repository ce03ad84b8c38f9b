"""Maps and the clothoid path planner (thesis §3.3), with reactive local re-planning.

* :mod:`.maps`: the TOML map format, validation, the bundled maps;
* :mod:`.roadmap`: inflated free space, its medial-axis roadmap, the distance field;
* :mod:`.waypoints`: waypoint selection along the route;
* :mod:`.fitting`: G1 clothoid fitting with comfort-optimal headings;
* :mod:`.feasibility`: the footprint clearance check;
* :mod:`.planner`: :func:`plan_path`; :mod:`.replan`: :func:`replan_around`.
"""

from .fitting import comfort_cost, naive_headings
from .maps import MapData, MapError, bundled_maps, load_bundled_map, load_map, parse_map
from .params import PlannerParams
from .planner import Detour, Plan, PlanningError, plan_path, prepare
from .replan import remap_abscissa, replan_around

__all__ = ["Detour", "MapData", "MapError", "Plan", "PlannerParams", "PlanningError", "bundled_maps",
           "comfort_cost", "load_bundled_map", "load_map", "naive_headings", "parse_map", "plan_path", "prepare",
           "remap_abscissa", "replan_around"]
