"""Group guidance (thesis chapter 9): several people, each on a robotic walker, guided
together by the social force model.

* :mod:`.params`: the constants of the forces, the cohesion, the automaton and the users;
* :mod:`.field`: the map's obstacles prepared once (repulsion and vortex fields);
* :mod:`.forces`: the social forces of §9.4-9.5, permanent and transient;
* :mod:`.automaton`, :mod:`.controller`: the authority-sharing automaton of §9.6
  (Fig 9.8) and the strategy ``"social_force"``; :mod:`.step`: its compiled step;
* :mod:`.consensus`: the group's centroid, exact or by Metropolis consensus (§9.8.2);
* :mod:`.users`: the cooperative and uncooperative users of §9.8;
* :mod:`.limit_cycles`: the limit cycles around moving people (§9.7);
* :mod:`.people`: moving people: scripted, replayed from recordings, reacting (§9.8.3);
* :mod:`.sim`: the group loop; :mod:`.scenario`: group scenario files.

The walker of (9.1) is :class:`sharewalk.models.acceleration.AccelerationWalker`.
Imports are lazy: ``import sharewalk.group`` loads nothing until a name is used.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_LAZY = {
    "ForceParams": "params", "CohesionParams": "params", "SocialForceParams": "params",
    "GroupUserParams": "params", "GroupOptions": "params",
    "ObstacleField": "field", "SocialForceController": "controller", "GroupUsers": "users",
    "GROUP_USERS": "users", "GroupSimSettings": "sim", "simulate_group": "sim", "polyline_route": "sim",
    "GroupScenario": "scenario", "load_group_scenario": "scenario", "parse_group_scenario": "scenario",
    "simulate_group_scenario": "scenario", "LimitCycleParams": "params",
    "load_recording": "people", "Recording": "people", "ScriptedPerson": "people", "ScriptedPeople": "people",
    "ReplayedPeople": "people", "ReactivePeople": "people", "Crowd": "people", "PedestrianFileError": "people",
}
__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'sharewalk.group' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
