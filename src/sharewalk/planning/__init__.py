"""Maps and the clothoid path planner (thesis §3.3), with reactive local re-planning.

* :mod:`.maps`: the TOML map format, validation, the bundled maps;
* :mod:`.roadmap`: inflated free space, its medial-axis roadmap, the distance field;
* :mod:`.waypoints`: waypoint selection along the route;
* :mod:`.fitting`: G1 clothoid fitting with comfort-optimal headings;
* :mod:`.feasibility`: the footprint clearance check;
* :mod:`.planner`: :class:`Planner` (one map, its caches, :meth:`~Planner.plan` and
  :meth:`~Planner.replan_around`) and the functions :func:`plan_path`, :func:`prepare`;
  :mod:`.replan`: :func:`replan_around`;
* :mod:`.reactive`: :class:`ReactiveReplanner`, re-planning around the people the walker
  predicts (``[replanning]``).

:class:`MapError` (invalid map) is a :class:`sharewalk.errors.InputError`;
:class:`PlanningError` says why no path can be planned.
"""

from .fitting import comfort_cost, naive_headings
from .maps import MapData, MapError, bundled_maps, load_bundled_map, load_map, parse_map
from .params import PlannerParams
from .planner import Detour, Plan, Planner, PlanningError, plan_path, planner_for, prepare
from .reactive import ReactiveReplanner, ReplanningParams
from .replan import remap_abscissa, replan_around

__all__ = ["Detour", "MapData", "MapError", "Plan", "Planner", "PlannerParams", "PlanningError", "bundled_maps",
           "comfort_cost", "load_bundled_map", "load_map", "naive_headings", "parse_map", "plan_path", "planner_for",
           "prepare", "remap_abscissa", "replan_around", "ReactiveReplanner", "ReplanningParams"]
