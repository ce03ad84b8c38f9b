"""Reactive re-planning around the people the walker predicts (thesis §3.3 and its
references [20], [32]: the ACANTO planner modifies the path on-line "by generating local
modifications still considering user's comfort", reliably because it predicts where
people will walk).

:class:`ReactiveReplanner` is the part the single-walker loop
(:func:`~sharewalk.sim.simulate_walkers`, ``replanner=``) calls at every step; it keeps
its own schedule:

1. **Observing** (every ``history_interval``, 0.4 s: the annotation period the
   predictors are evaluated at, :mod:`sharewalk.prediction`): the people's positions
   join a history of the last ``history`` instants (a person not seen at an instant has
   a NaN row there).
2. **Checking** (every ``period``, 0.5 s): the people are predicted over ``horizon``
   (4.8 s) by the chosen predictor (constant velocity, or the social force with the
   map's walls and the walker as context), and the walker along its current path at its
   present speed (at least ``min_speed``) from its frame abscissa. A person conflicts
   when, at some predicted instant ``tau`` (now included), the footprint disc's centre
   and the person's are closer than the *time-aware clearance* ``R_footprint +
   person_radius + margin + margin_growth tau``: the margin grows with the prediction's
   error, about 0.1 m per second of horizon on ETH (``benchmarks/bench_prediction.py``).
3. **Re-planning** on a conflict: the obstacle is the convex hull of the conflicting
   people's predicted positions at the instants of the conflict (where they will be when
   the walker gets there), each a disc of radius ``person_radius + margin +
   margin_growth tau``; the local detour of :func:`~sharewalk.planning.replan.replan_around`
   replaces the stretch it blocks (the comfort cost and the curvature bound of the
   planner, G1 joints with the old path, the map's obstacles avoided). The detour is
   checked against every predicted person; one that meets somebody is planned again with
   them added (three attempts), and one that still conflicts is taken only if its first
   conflict comes later than the old path's. Where no detour is safe (a person within
   the clearance now, or no way around), the walker **waits**: the path is kept, the
   event counted (``waits``), and until a check finds the way clear (or a detour) the loop
   holds a walker that can stop its user with its own means
   (:meth:`~sharewalk.contract.WalkerPlant.hold_command`: the diff-drive walker's motors,
   wheels at 0; ``wait_time_s``). The braked walker blocks one wheel at a time ((5.1):
   braking turns it, it cannot stop it), the steering and haptic means only steer: those
   walkers go on, and the wait is left to their user.
4. **Handing over**: :meth:`retarget` builds the strategy for the new path
   (``controller_for``, the scenario's own constructor) and moves its dynamic frame's
   abscissa to the new path (:func:`~sharewalk.planning.replan.remap_abscissa`): since
   the detour leaves the old path ahead of the walker, the frame, hence every error the
   strategy sees, is unchanged at the switch.

Metrics: ``replans``, ``added_length_m`` (the detours' added length), ``waits`` and
``replan_checks``; ``info()`` gives every event for the figures (time, kind, the
obstacle polygon, the predicted people).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from .._params import param, validate
from ..contract import FrameCarrying
from ..geometry.path import Path
from ..models.geometry import WalkerGeometry
from ..models.walkers import initial_state
from ..prediction import ConstantVelocity, SceneContext, SocialForcePredictor
from .params import PlannerParams
from .planner import PlanningError
from .replan import remap_abscissa, replan_around

FloatArray = NDArray[np.float64]

#: Detours planned for one conflict: the first, then again with the people the previous
#: one met.
DETOUR_ATTEMPTS = 3

#: ``[replanning] predictor``: the predictors by name.
PREDICTORS: dict[str, Callable[[], Any]] = {"constant_velocity": ConstantVelocity, "social_force": SocialForcePredictor}


@dataclass(frozen=True, kw_only=True)
class ReplanningParams:
    """``[replanning]``: when and how the walker re-plans around predicted people."""

    enabled: bool = param(False, unit="", source="§3.3", doc="re-plan the path around the predicted people")
    predictor: str = param("constant_velocity", unit="", source="§3.3; sharewalk.prediction",
                           doc="how people are predicted", choices=tuple(PREDICTORS))
    horizon: float = param(4.8, unit="s", symbol="", source="the ETH/UCY protocol (12 predictions of 0.4 s)",
                           doc="how far ahead people and the walker are predicted", gt=0.0, le=30.0)
    period: float = param(0.5, unit="s", symbol="", source="chosen (issue 21: every 0.5 s)",
                          doc="time between two checks of the path against the predictions", gt=0.0, le=30.0)
    margin: float = param(0.3, unit="m", symbol="", source="chosen",
                          doc="clearance kept between the walker's footprint and a person's body, now", ge=0.0,
                          le=5.0)
    margin_growth: float = param(0.1, unit="m/s", symbol="", source="chosen (the predictors' ADE grows about "
                                 "0.1-0.15 m per second of horizon on ETH)",
                                 doc="clearance added per second of prediction (a time-aware margin)", ge=0.0,
                                 le=2.0)
    history_interval: float = param(0.4, unit="s", symbol="", source="the annotation period of ETH/UCY",
                                    doc="time between two observations of the people kept for the predictor",
                                    gt=0.0, le=5.0)
    history: int = param(8, unit="", symbol="", source="the ETH/UCY protocol (observe 8)",
                         doc="observations of each person kept for the predictor", ge=2, le=100)
    min_speed: float = param(0.3, unit="m/s", symbol="", source="chosen",
                             doc="the walker is predicted along its path at its speed, at least this", gt=0.0,
                             le=3.0)

    def __post_init__(self) -> None:
        validate(self)

    @property
    def horizon_steps(self) -> int:
        return max(1, int(round(self.horizon / self.history_interval)))


@dataclass
class ReplanState:
    """The re-planner's own record of a run (one walker): the people's history
    (``history``: ``(K, P, 2)``, oldest first, NaN where nobody was seen), its schedule
    and its counts and events."""

    history: FloatArray
    next_sample: float = 0.0
    next_check: float = 0.0
    checks: int = 0
    replans: int = 0
    waits: int = 0
    waiting: bool = False  # the last check found no safe detour: the walker should wait
    added_length: float = 0.0
    events: list[dict[str, Any]] = field(default_factory=list)


def _walls(polygons: list[FloatArray]) -> FloatArray:
    """The edges of polygons as wall segments ``(E, 4)``."""
    segs = [np.column_stack([p, np.roll(p, -1, axis=0)]) for p in (np.asarray(q, dtype=float) for q in polygons)]
    return np.concatenate(segs) if segs else np.zeros((0, 4))


class ReactiveReplanner:
    """Re-plans one walker's path around the people it predicts (module docstring).

    Parameters
    ----------
    params : ReplanningParams
    controller_for : callable
        ``controller_for(path)``: the running strategy built for another path, as the
        scenario built it (parameters, walker geometry, adaptive thresholds).
    geometry : WalkerGeometry
        The walker's dimensions (its footprint disc).
    person_radius : float
        A person's body radius [m].
    map : MapData, optional
        The map the detours must avoid (and whose walls the social-force predictor sees).
    planner_params : PlannerParams, optional
    """

    def __init__(self, params: ReplanningParams, controller_for: Callable[[Path], Any], *,
                 geometry: WalkerGeometry | None = None, person_radius: float = 0.25, map: Any = None,
                 planner_params: PlannerParams | None = None) -> None:
        self.params = params
        self.controller_for = controller_for
        self.geometry = geometry or WalkerGeometry()
        self.person_radius = float(person_radius)
        self.map = map
        self.planner_params = planner_params
        self.predictor = PREDICTORS[params.predictor]()
        self.walls = _walls(map.obstacle_polygons()) if map is not None else np.zeros((0, 4))

    @property
    def period(self) -> float:
        return self.params.period

    def init(self, people: int) -> ReplanState:
        """The state of a run with ``people`` columns of people (the crowd's ``size``)."""
        return ReplanState(np.full((0, int(people), 2), np.nan))

    # ------------------------------------------------------------ the loop's call
    def step(self, state: ReplanState, t: float, pose: tuple[float, float, float], v: float, s: float,
             people: FloatArray | None, path: Path) -> tuple[ReplanState, Path | None]:
        """One control step at time ``t`` [s]: ``pose`` and speed ``v`` of the walker, its
        frame abscissa ``s`` on ``path``, ``people`` ``(P, 4)`` rows ``[x, y, vx, vy]``
        (NaN: nobody). Returns the state and the new path, or ``None`` to keep it."""
        p = self.params
        if people is not None and t >= state.next_sample - 1e-9:
            row = np.asarray(people, dtype=float)[None, :, :2]
            state.history = np.concatenate([state.history, row])[-p.history:]
            state.next_sample = t + p.history_interval
        if t < state.next_check - 1e-9:
            return state, None
        state.next_check = t + p.period
        if people is None or len(state.history) < 2 or not np.isfinite(state.history[-1]).any():
            return state, None
        state.checks += 1
        predicted, taus = self.predict(state.history, pose, v)
        conflict = self.conflicts(predicted, taus, path, s, v)
        state.waiting = False
        if conflict is None:
            return state, None
        persons, k_lo, k_hi = conflict
        event = {"t": float(t), "s": float(s), "people": persons.tolist(), "predicted": predicted[persons]}
        plan, reason, polygon = self.detour(predicted, taus, path, s, v, conflict)
        event["polygon"] = np.asarray(polygon.exterior.coords) if polygon is not None else np.zeros((0, 2))
        if plan is None:
            state.waits += 1
            state.waiting = True
            state.events.append({**event, "kind": "wait", "reason": reason})
            return state, None
        state.replans += 1
        state.added_length += plan.path.length - path.length
        state.events.append({**event, "kind": "replan", "path": plan.path})
        return state, plan.path

    def detour(self, predicted: FloatArray, taus: FloatArray, path: Path, s: float, v: float,
               conflict: tuple[NDArray[np.intp], int, int]) -> tuple[Any, str, Any]:
        """A detour of ``path`` clear of every predicted person, or ``(None, why, obstacle)``.

        The obstacle is made of the conflicting people's discs at the conflicting instants
        (:meth:`obstacle`); a detour that meets somebody else, or the same person at other
        instants, is planned again with their discs added (:data:`DETOUR_ATTEMPTS` in all). A
        detour that still conflicts is taken only if its first conflict comes later than
        the old path's (the walker gains time to re-plan again); else the walker waits."""
        if conflict[1] == 0:  # somebody is within the clearance now: no detour can start
            return None, "a person is already within the clearance", self.obstacle(predicted, taus, *conflict)
        parts = [self.obstacle(predicted, taus, *conflict)]
        best = None
        for _ in range(DETOUR_ATTEMPTS):
            polygon = shapely.unary_union(parts)
            if polygon.geom_type != "Polygon":
                polygon = polygon.convex_hull
            try:
                plan = replan_around(path, polygon, walker_s=float(s), map=self.map, params=self.planner_params,
                                     geometry=self.geometry)
            except PlanningError as exc:
                return best, str(exc), polygon
            if plan.detour is None:  # the obstacle does not block the path after all
                return None, "the obstacle does not block the path", polygon
            again = self.conflicts(predicted, taus, plan.path, s, v)
            if again is None:
                return plan, "", polygon
            if again[1] > conflict[1]:
                best = plan  # later than the old path's: better than waiting
            parts.append(self.obstacle(predicted, taus, *again))
        return best, "every detour meets somebody", polygon

    # ------------------------------------------------------------ the parts of a check
    def predict(self, history: FloatArray, pose: tuple[float, float, float], v: float
                ) -> tuple[FloatArray, FloatArray]:
        """The people's positions now and at the predicted instants ``(P, H + 1, 2)``, and
        those instants ``tau`` [s] from now ``(H + 1,)`` (0 first)."""
        p = self.params
        hist = np.swapaxes(history, 0, 1)  # (P, K, 2)
        seen = np.isfinite(hist[:, :, 0]).sum(axis=1) >= 1
        out = np.full((hist.shape[0], p.horizon_steps + 1, 2), np.nan)
        if seen.any():
            x, y, theta = pose
            robot = np.array([[x, y, v * math.cos(theta), v * math.sin(theta)]])
            ctx = SceneContext(walls=self.walls, robots=robot)
            future = self.predictor.predict(hist[seen], p.horizon_steps, p.history_interval, context=ctx)
            out[seen, 1:] = future
            out[seen, 0] = hist[seen, -1]
        taus = np.arange(p.horizon_steps + 1) * p.history_interval
        return out, taus

    def walker_centres(self, path: Path, s: float, v: float, taus: FloatArray) -> FloatArray:
        """The walker's footprint centre at the instants ``taus`` along ``path`` at its
        speed (at least ``min_speed``): ``(H + 1, 2)``."""
        s_k = np.minimum(s + max(v, self.params.min_speed) * taus, path.length)
        x, y, th = path.pose(s_k)
        cx, cy = self.geometry.footprint_centre(initial_state(np.column_stack([x, y, th])))
        return np.column_stack([cx, cy])

    def clearance_needed(self, taus: FloatArray) -> FloatArray:
        """The time-aware clearance between the centres at each instant [m]."""
        p = self.params
        return self.geometry.footprint_radius + self.person_radius + p.margin + p.margin_growth * taus

    def conflicts(self, predicted: FloatArray, taus: FloatArray, path: Path, s: float, v: float
                  ) -> tuple[NDArray[np.intp], int, int] | None:
        """The conflicting people and the first and last conflicting instants, or None."""
        walker = self.walker_centres(path, s, v, taus)
        d = np.hypot(predicted[:, :, 0] - walker[None, :, 0], predicted[:, :, 1] - walker[None, :, 1])
        hit = d < self.clearance_needed(taus)[None, :]  # NaN (nobody) compares False
        if not hit.any():
            return None
        ks = np.flatnonzero(hit.any(axis=0))
        return np.flatnonzero(hit.any(axis=1)), int(ks[0]), int(ks[-1])

    def obstacle(self, predicted: FloatArray, taus: FloatArray, persons: NDArray[np.intp], k_lo: int, k_hi: int
                 ) -> Any:
        """The convex hull of the conflicting people's discs at the conflict's instants
        (where they will be when the walker gets there)."""
        p = self.params
        discs = []
        for k in range(k_lo, k_hi + 1):
            r = self.person_radius + p.margin + p.margin_growth * taus[k]
            for j in persons:
                if np.isfinite(predicted[j, k]).all():
                    discs.append(shapely.Point(predicted[j, k]).buffer(r, quad_segs=4))
        return shapely.unary_union(discs).convex_hull

    # ------------------------------------------------------------ the hand-over
    def retarget(self, controller: Any, state: Any, old_path: Path, new_path: Path) -> tuple[Any, Any]:
        """The strategy for ``new_path`` and its state with the frame's abscissa remapped
        (module docstring)."""
        if not isinstance(state, FrameCarrying):
            raise TypeError(f"the state of {type(controller).__name__} carries no frame abscissa s: it cannot be "
                            "handed a new path")
        return self.controller_for(new_path), state._replace(s=remap_abscissa(old_path, new_path, state.s))

    def waiting(self, state: ReplanState) -> bool:
        """Whether the walker should wait: the last check found a conflict and no safe
        detour (until a check finds none, or a detour)."""
        return state.waiting

    def metrics(self, state: ReplanState) -> dict[str, Any]:
        return {"replans": state.replans, "added_length_m": state.added_length, "waits": state.waits,
                "replan_checks": state.checks}

    def info(self, state: ReplanState) -> dict[str, Any]:
        return {"replan_events": list(state.events)}
