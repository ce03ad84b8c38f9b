"""Parameters of the path planner (thesis §3.3) and its reactive re-planning.

The walker's footprint (the disc that covers walker and user, its radius and its offset
ahead of the rear axle) comes from :class:`sharewalk.models.WalkerGeometry`, so its
dimensions live in one place; the planner adds only what is its own.
"""

from __future__ import annotations

from dataclasses import dataclass

from .._params import ParameterError, param, validate


@dataclass(frozen=True, kw_only=True)
class PlannerParams:
    """Safety, comfort and sampling parameters of :func:`sharewalk.planning.plan_path`.

    The thesis describes the planner of its reference [19] (graph search, clothoid
    fitting optimizing comfort, feasibility check, §3.3) but gives no numbers; each value
    below is chosen and justified in its ``doc``.
    """

    safety_margin: float = param(
        0.15, unit="m", symbol="", source="chosen",
        doc="added to the footprint radius when obstacles are inflated for the roadmap, so "
            "passages narrower than 2 (0.4 + 0.15) = 1.1 m are closed; 5 cm more than "
            "min_clearance, so that in the narrowest passage the spline can still deviate "
            "from the route", ge=0.0)
    min_clearance: float = param(
        0.10, unit="m", symbol="", source="chosen",
        doc="clearance the footprint disc (which already covers walker and user) must keep "
            "from every obstacle and wall along the path: the hard limit of the feasibility "
            "check, a margin for localization and tracking errors", ge=0.0)
    preferred_clearance: float = param(
        0.4, unit="m", symbol="", source="chosen",
        doc="clearance the footprint keeps along the chosen clothoid pieces where there is "
            "room (in a bottleneck such as a door, as much as the medial-axis route has "
            "there): room for the user's lateral error around the path", ge=0.0)
    max_curvature: float = param(
        2.0, unit="1/m", symbol="c_max", source="chosen; §5.3 (5.5), (4.10)",
        doc="bound on |c(s)| (a 0.5 m turning radius, for doors): condition (5.5) needs "
            "|gamma| < 1/R = 3.6 1/m for a braked walker (R = b/2, (5.1)), and on the path "
            "gamma = c(s) plus the approach curvature, pi/2 k = 0.79 1/m for the k = 1/2 "
            "of (4.10), which leaves 0.8 1/m for errors; the comfort cost keeps the "
            "curvature far lower wherever there is room", gt=0.0)
    jerk_weight: float = param(
        1.0, unit="m^2", symbol="w", source="chosen",
        doc="weight of the curvature-rate term of the comfort cost "
            "J = int (c^2 + w c'^2) ds; at a constant speed v, J v^3 = int (a_lat^2 + "
            "tau^2 j_lat^2) dt with w = (tau v)^2, so w = 1 m^2 weighs the lateral jerk "
            "over tau = 1 s at 1 m/s, the user speed of the thesis's simulations (ch. 6)",
        ge=0.0)
    sample_spacing: float = param(
        0.02, unit="m", symbol="", source="chosen",
        doc="path sample spacing, also the spacing of the clearance check (the footprint "
            "swept along the path is checked at every sample)", gt=0.0, le=0.05)
    max_refinements: int = param(
        8, unit="", symbol="", source="chosen",
        doc="route nodes the feasibility check may insert as waypoints before it fails",
        ge=0)
    detour_departure: float = param(
        2.0, unit="m", symbol="", source="chosen",
        doc="re-planning: arc length before the blocked stretch where the detour leaves "
            "the path; a gentle 1 m side-step (|c| about 1 1/m) needs about 2 m",
        gt=0.0)
    detour_rejoin: float = param(
        2.0, unit="m", symbol="", source="chosen",
        doc="re-planning: arc length after the blocked stretch where the detour rejoins "
            "the path", gt=0.0)
    detour_min_lead: float = param(
        0.3, unit="m", symbol="", source="chosen",
        doc="re-planning: the detour leaves the path at least this far ahead of the "
            "walker's frame abscissa, so the path under the walker does not change", ge=0.0)

    def __post_init__(self) -> None:
        validate(self)
        if self.min_clearance > self.safety_margin:
            raise ParameterError("min_clearance", f"expected a value <= safety_margin "
                                 f"({self.safety_margin:g} m), got {self.min_clearance!r}")
        if self.preferred_clearance < self.min_clearance:
            raise ParameterError("preferred_clearance", f"expected a value >= min_clearance "
                                 f"({self.min_clearance:g} m), got {self.preferred_clearance!r}")
        if isinstance(self.max_refinements, bool) or not isinstance(self.max_refinements, int):
            raise ParameterError("max_refinements", f"expected an integer, got {self.max_refinements!r}")
