"""The walker behind the tablet page: destinations, guidance runs, live state and events.

A :class:`TabletSession` owns one walker (a :class:`Guidance`: the simulated walker of
:mod:`sharewalk.runtime` in wall-clock time, or hardware through the same interface),
one map and the scenario's strategy. :meth:`~TabletSession.go` plans a path (thesis
§3.3) from the walker's current pose to a named place and starts the guidance in a
thread; :meth:`~TabletSession.stop` releases the walker at once (without waiting for a
``go`` in progress, which then does not start its run). The guidance thread
calls :meth:`~TabletSession.on_tick` every control period: it only copies a few numbers
and appends the actuator transitions (brake, bracelet, motors, authority) to a bounded
event log, then pokes the listeners (which must not block either), so a slow page never
slows the runtime. Pages read :meth:`~TabletSession.snapshot` and
:meth:`~TabletSession.events_since` at their own pace.

Nothing here knows about HTTP: :mod:`sharewalk.tablet.app` serves it.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path as FsPath
from typing import Any, Protocol

from .._params import param
from ..errors import InputError

#: The bundled scenario of the page: the demo's walker, person and combined guidance.
DEFAULT_SCENARIO = "tablet.toml"

#: Where the walker stands when the page starts on a bundled map other than the
#: scenario's (x [m], y [m], heading [deg]): the lab's "home" corner, the department's
#: entrance facing west along the corridor (chosen).
START_POSES_DEG: dict[str, tuple[float, float, float]] = {
    "lab": (1.0, 1.0, 0.0),
    "department": (28.3, 7.3, 180.0),
}


#: Start headings tried, from the walker's own, when no path leaves with the walker's
#: heading [deg] (counter-clockwise positive; chosen: the nearest turns first).
TURN_HEADINGS_DEG = (0.0, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0, 180.0)


@dataclass(frozen=True, kw_only=True)
class TabletParams:
    """Pacing of the page's updates."""

    update_rate_hz: float = param(20.0, unit="Hz", symbol="", source="chosen (smooth on a tablet, "
                                  "light on the server)", doc="most state updates a page receives per second",
                                  gt=0.0, le=200.0)
    event_log: int = param(512, unit="", symbol="", source="chosen",
                           doc="events kept for pages that fall behind (older ones are dropped)", ge=16)
    stop_join_s: float = param(5.0, unit="s", symbol="", source="chosen",
                               doc="longest wait for a guidance thread to end after its stop", gt=0.0)


class Guidance(Protocol):
    """The walker the session drives.

    ``pose`` is the walker's current ``(x [m], y [m], theta [rad])``; ``guide(path,
    controller, stop, on_tick, speed)`` runs the guidance along ``path`` in the calling
    thread until arrival, ``stop`` being set, or a fault, calling ``on_tick(tick)`` every
    period and always releasing the walker at the end; it returns the run's report,
    whose ``reason`` says why it ended (``"arrived"``, ``"stopped"``, or a fault) and
    ``fault`` the fault, if any. ``release(reason)`` frees the walker at once.
    """

    @property
    def pose(self) -> tuple[float, float, float]: ...

    def guide(self, path: Any, controller: Any, stop: threading.Event, on_tick: Callable[[Any], None],
              speed: float) -> Any: ...

    def release(self, reason: str) -> None: ...


def _runtime() -> tuple[Any, Any]:
    """``(Runtime, SimulatedWalkerIO)`` of :mod:`sharewalk.runtime` (imported on use)."""
    from ..runtime import Runtime, SimulatedWalkerIO

    return Runtime, SimulatedWalkerIO


class RuntimeGuidance:
    """A walker driven by the runtime's loop (``sharewalk.runtime.Runtime``, one per
    run) at the scenario's control period (``RuntimeParams.for_scenario``: its ``dt``,
    as ``sharewalk drive``; ``params`` overrides).

    ``io`` is the walker (a ``sharewalk.runtime.WalkerIO`` with a ``pose`` property);
    by default the scenario's simulated walker (``SimulatedWalkerIO.from_scenario``: its
    plant and simulated person, stepped in wall-clock time times ``speed``). One IO for
    the whole session: the walker's state is kept from one destination to the next. A
    simulated IO gets each new path (``set_path``: the person heads along it); the runtime
    re-bases its clock on the wall clock at each run, so that the time the walker stood
    released between two runs is not simulated afterwards in one burst: a released
    simulated walker stands still.
    """

    def __init__(self, scenario: Any, *, io: Any = None, seed: int | None = None, params: Any = None) -> None:
        runtime, io_class = _runtime()
        from ..runtime import RuntimeParams

        self._runtime = runtime
        self.scenario = scenario
        # the scenario's control period (its dt), as `sharewalk drive`
        self.params = params if params is not None else RuntimeParams.for_scenario(scenario)
        self.io = io if io is not None else io_class.from_scenario(scenario, seed=seed)
        self._lock = threading.Lock()
        self.current: Any = None  # the Runtime of the run in progress (one per destination)

    @property
    def pose(self) -> tuple[float, float, float]:
        x, y, theta = self.io.pose
        return float(x), float(y), float(theta)

    def guide(self, path: Any, controller: Any, stop: threading.Event, on_tick: Callable[[Any], None],
              speed: float) -> Any:
        with self._lock:  # one run at a time on the walker
            from ..runtime import SimulatedPerson

            if isinstance(self.io, SimulatedPerson):  # the simulated person heads there too
                self.io.set_path(path)
            runtime = self._runtime(controller, self.io, path, self.params)
            self.current = runtime
            try:
                return runtime.run(stop=stop, on_tick=on_tick, speed=speed)
            finally:
                self.current = None

    def release(self, reason: str) -> None:
        """Release the walker now, from any thread: through the run's Runtime when one
        runs (it then writes no further command), else the IO directly."""
        runtime = self.current
        if runtime is not None:
            runtime.release(reason, fault=False)
        else:
            self.io.release()


def display_name(place: str) -> str:
    """A place's name in plain words: ``room_a`` -> ``Room A``, ``corner_nw`` -> ``Corner NW``."""
    words = [w for w in place.replace("-", " ").replace("_", " ").split() if w]
    return " ".join(w.upper() if len(w) <= 2 else w[:1].upper() + w[1:] for w in words) or place


# ------------------------------------------------------------------ map and scenario
def open_map(name_or_file: str) -> Any:
    """A bundled map by name or a map TOML file (:class:`InputError` naming it otherwise)."""
    from ..planning import bundled_maps, load_bundled_map, load_map

    if name_or_file in bundled_maps():
        return load_bundled_map(name_or_file)
    if not FsPath(name_or_file).is_file():
        raise InputError([("--map", f"expected a bundled map {bundled_maps()} or a map TOML file, "
                                    f"got {name_or_file!r} (no such file)")])
    return load_map(name_or_file)


def _start_pose_deg(map_data: Any) -> tuple[float, float, float]:
    """Where the walker starts on a map: :data:`START_POSES_DEG` for the bundled maps;
    on another map, at its first place, facing its farthest place."""
    if _bundled(map_data) and map_data.name in START_POSES_DEG:
        return START_POSES_DEG[map_data.name]
    places = list(map_data.places.values())
    x, y = places[0]
    fx, fy = max(places, key=lambda p: math.hypot(p[0] - x, p[1] - y))
    return float(x), float(y), math.degrees(math.atan2(fy - y, fx - x))


def _bundled(map_data: Any) -> bool:
    """Whether the map is one of the bundled ones (not a file of the same name)."""
    return str(map_data.source) == f"<bundled map {map_data.name}.toml>"


def _places_by_distance(map_data: Any, x: float, y: float) -> list[str]:
    """The map's places at least 1 m from ``(x, y)``, farthest first."""
    far = [n for n in map_data.places if math.hypot(map_data.places[n][0] - x, map_data.places[n][1] - y) >= 1.0]
    return sorted(far, key=lambda n: -math.hypot(map_data.places[n][0] - x, map_data.places[n][1] - y))


def open_page(map_arg: str | None, scenario_file: str | None, *, seed: int | None = None) -> tuple[Any, Any]:
    """The map and scenario of the page (``sharewalk serve --map --scenario``).

    ``scenario_file`` (``None``: the bundled :data:`DEFAULT_SCENARIO`) gives the vehicle,
    the simulated person and the strategy. ``map_arg`` (a bundled map's name or a map
    file; ``None``: the scenario's ``[map]``, else ``lab``) replaces the scenario's map;
    the scenario's ``[vehicle] pose`` and ``[path] plan_to`` are kept if it was on that
    map, else the walker starts at the map's start pose (:func:`_start_pose_deg`) with a
    first path to the farthest place it reaches (the page replaces it with the first destination
    chosen). Raises :class:`~sharewalk.errors.InputError` naming the option or the file.
    """
    from ..sim.scenario import ScenarioError, parse_scenario, read_scenario_file

    if scenario_file is None:
        import tomllib

        ref = resources.files("sharewalk") / "data" / "scenarios" / DEFAULT_SCENARIO
        data, source = tomllib.loads(ref.read_text(encoding="utf-8")), f"<bundled {DEFAULT_SCENARIO}>"
    else:
        if not FsPath(scenario_file).is_file():
            raise InputError([("--scenario", f"expected a scenario TOML file, got {scenario_file!r} "
                                             f"(no such file)")])
        data, source = read_scenario_file(scenario_file), scenario_file
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    old_map = data.get("map") if isinstance(data.get("map"), dict) else None
    if map_arg is None and old_map is None:
        map_arg = "lab"
    if map_arg is not None:
        map_data = open_map(map_arg)
        same_map = old_map is not None and (
            (old_map.get("name") == map_data.name and _bundled(map_data))
            or (old_map.get("file") is not None and not _bundled(map_data) and scenario_file is not None
                and (FsPath(scenario_file).parent / str(old_map["file"])).resolve()
                == FsPath(map_data.source).resolve()))
        if not same_map:
            data["map"] = ({"name": map_data.name} if _bundled(map_data)
                           else {"file": str(FsPath(map_data.source).resolve())})
            x, y, theta_deg = _start_pose_deg(map_data)
            vehicle = dict(data.get("vehicle") or {})
            vehicle["pose"] = [x, y, theta_deg]
            data["vehicle"] = vehicle
            far = _places_by_distance(map_data, x, y)
            if not far:
                raise InputError([("places", "the tablet page needs at least two places 1 m apart or more")],
                                 str(map_data.source))
            data["path"] = {"plan_to": far}
    sim = dict(data.get("sim") or {})
    if seed is not None:
        sim["seed"] = int(seed)
    sim["batch"] = 1
    data["sim"] = sim
    candidates = data["path"].get("plan_to") if isinstance(data.get("path"), dict) else None
    if isinstance(candidates, list) and candidates and all(isinstance(c, str) for c in candidates):
        scenario = None
        for k, place in enumerate(candidates):  # the farthest place a first path reaches
            try:
                scenario = parse_scenario({**data, "path": {"plan_to": place}}, source=source)
                break
            except ScenarioError as exc:
                if k == len(candidates) - 1 or any(key != "path.plan_to" for key, _ in exc.problems):
                    raise
    else:
        scenario = parse_scenario(data, source=source)
    assert scenario is not None
    if scenario.map_data is None or scenario.controller_for is None:
        raise ScenarioError([("map", "the tablet page needs a map: add [map] name = \"lab\" or file = ...")],
                            source)
    return scenario.map_data, scenario


# ------------------------------------------------------------------ the session
@dataclass
class _Run:
    place: str
    path: Any
    plan: dict[str, Any]
    stop: threading.Event = field(default_factory=threading.Event)
    thread: threading.Thread | None = None
    started_wall: float = field(default_factory=time.time)


class TabletSession:
    """One walker, one map, the scenario's strategy, and the pages watching.

    Parameters
    ----------
    map_data : MapData
        The map the places are on.
    scenario : Scenario
        Its strategy (``controller_for(path)``) and walker footprint.
    guidance : Guidance
        The walker.
    speed : float
        Simulated seconds per wall-clock second (1 for a real walker).
    params : TabletParams
    """

    def __init__(self, map_data: Any, scenario: Any, guidance: Guidance, *, speed: float = 1.0,
                 params: TabletParams | None = None) -> None:
        from ..planning import planner_for

        self.map = map_data
        self.scenario = scenario
        self.guidance = guidance
        self.speed = float(speed)
        self.params = params or TabletParams()
        self.planner = planner_for(map_data, geometry=scenario.walker.geometry).prepare()
        self._lock = threading.RLock()  # commands (go, stop) one at a time
        self._stops = 0  # stop commands so far (a go started before one does not start its run)
        self._start_lock = threading.Lock()  # a run's start against a stop's count (held briefly)
        # a run's end (its thread) against its stop (a command): never both announced;
        # the guidance thread takes only this lock, so a command joining it cannot deadlock
        self._end_lock = threading.Lock()
        self._state_lock = threading.Lock()  # the snapshot and the event log
        self._listeners: list[Callable[[], None]] = []
        self._events: deque[dict[str, Any]] = deque(maxlen=self.params.event_log)
        self._seq = 0
        self._version = 0
        self._run: _Run | None = None
        self._last_actuators: dict[str, int] = {}
        self._last_authority: str | None = None
        self._counts = {"brake": 0, "bracelet": 0, "authority": 0, "motor": 0}
        x, y, theta = guidance.pose
        self._state: dict[str, Any] = {"phase": "idle", "place": None, "x": x, "y": y, "theta": theta, "v": 0.0,
                                       "omega": 0.0, "t_s": 0.0, "authority": "user", "robot_share": 0.0,
                                       "brake": 0, "bracelet": 0, "motors": False, "s_m": 0.0,
                                       "remaining_m": None, "l_y_m": 0.0, "wall_time": time.time(),
                                       "counts": dict(self._counts)}

    # ---------------------------------------------------------------- reading
    def map_json(self) -> dict[str, Any]:
        """The map for the page: boundary, obstacles (name, polygon), places (name, label, x, y)."""
        m = self.map
        return {"name": m.name, "description": m.description,
                "bounds": list(m.bounds()),
                "boundary": None if m.boundary is None else [[float(a), float(b)] for a, b in m.boundary],
                "obstacles": [{"name": n, "polygon": [[float(a), float(b)] for a, b in p]}
                              for n, p in zip(m.obstacle_names, m.obstacles, strict=True)],
                "places": [{"name": n, "label": display_name(n), "x": float(x), "y": float(y)}
                           for n, (x, y) in m.places.items()]}

    def snapshot(self) -> tuple[int, dict[str, Any]]:
        """``(version, state)``: the latest state (a copy) and a counter that grows with every update."""
        with self._state_lock:
            return self._version, dict(self._state)

    @property
    def last_seq(self) -> int:
        """The sequence number of the newest event (0: none yet)."""
        return self._seq

    def events_since(self, seq: int) -> list[dict[str, Any]]:
        """The events newer than ``seq`` still in the log, oldest first."""
        with self._state_lock:
            if seq >= self._seq:
                return []
            return [e for e in self._events if e["seq"] > seq]

    def current_path(self) -> dict[str, Any] | None:
        """The path being followed (``place``, ``label``, ``polyline``, ``length_m``), or None."""
        run = self._run
        if run is None:
            return None
        return {"place": run.place, "label": display_name(run.place), "polyline": run.plan["polyline"],
                "length_m": run.plan["length_m"]}

    def add_listener(self, listener: Callable[[], None]) -> None:
        """Call ``listener()`` after every update (from any thread; it must return at once)."""
        with self._state_lock:
            self._listeners = [*self._listeners, listener]

    def remove_listener(self, listener: Callable[[], None]) -> None:
        with self._state_lock:
            self._listeners = [fn for fn in self._listeners if fn is not listener]

    # ---------------------------------------------------------------- commands
    def _check_place(self, place: str) -> None:
        if place not in self.map.places:
            from ..planning import PlanningError

            raise PlanningError("place", f"{place!r} is not a place of the map {self.map.name}; expected one of "
                                         f"{list(self.map.places)}")

    def plan(self, place: str) -> Any:
        """Plan a path (thesis §3.3) from the walker's current pose to ``place``
        (:class:`~sharewalk.planning.PlanningError` if there is none): see :meth:`plan_turn`."""
        return self.plan_turn(place)[0]

    def plan_turn(self, place: str) -> tuple[Any, float]:
        """``(plan, turn)``: a path from the walker's position to ``place`` and the turn
        [rad] (counter-clockwise positive) it starts with from the walker's heading.

        The path leaves with the walker's heading if the planner finds one; if not (the
        goal is behind, next to a table: no smooth path within the curvature bound), with
        the first of the headings :data:`TURN_HEADINGS_DEG` away from it that works, as a
        person with a rollator turns on the spot before walking on. The first failure is
        raised if none works.
        """
        from ..planning import PlanningError

        self._check_place(place)
        x, y, theta = self.guidance.pose
        first: PlanningError | None = None
        for turn_deg in TURN_HEADINGS_DEG:
            turn = math.radians(turn_deg)
            try:
                return self.planner.plan((x, y, theta + turn), place), turn
            except PlanningError as exc:
                first = first or exc
        assert first is not None
        raise first

    def go(self, place: str) -> dict[str, Any]:
        """Stop the current guidance (releasing the walker), plan from the walker's pose to
        ``place`` and start guiding there. Returns ``{"ok", "text", "path"}``; a path that
        cannot be planned is announced, and leaves the walker released."""
        from ..planning import PlanningError

        generation = self._stops
        with self._lock:
            if place not in self.map.places:
                text = f"There is no place called {place} on this map."
                self._announce(text, "error")
                return {"ok": False, "text": text, "path": None}
            self._stop_run(announce=False)
            label = display_name(place)
            try:
                plan, turn = self.plan_turn(place)
            except PlanningError as exc:
                text = f"Sorry, I cannot find a safe way to {label} from here. {plain_reason(exc.message)}"
                self._set(phase="failed", place=place, remaining_m=None)
                self._announce(text, "error", detail=str(exc))
                return {"ok": False, "text": text, "detail": str(exc), "path": None}
            plan_json = plan.to_json()
            run = _Run(place=place, path=plan.path, plan=plan_json)
            controller = self.scenario.controller_for(plan.path)
            with self._start_lock:
                if self._stops != generation:  # Stop was pressed meanwhile: this run does not start
                    return {"ok": False, "text": "Stopped. The walker is released: you can push it freely.",
                            "path": None}
                self._run = run
            self._last_actuators, self._last_authority = {}, None
            self._set(phase="guiding", place=place, s_m=0.0, remaining_m=float(plan.length_m))
            path = self.current_path()
            self._event({"type": "path", **(path or {})})
            text = f"Going to {label}: {plan.length_m:.0f} metres. {_turn_text(turn)}"
            self._announce(text, "info")
            with self._start_lock:
                if self._stops != generation:
                    run.stop.set()
                    self._set(phase="stopped")
                    return {"ok": False, "text": "Stopped. The walker is released: you can push it freely.",
                            "path": None}
                run.thread = threading.Thread(target=self._guide, args=(run, controller),
                                              name=f"tablet-guide-{place}", daemon=True)
                run.thread.start()
            return {"ok": True, "text": text, "path": path}

    def stop(self) -> dict[str, Any]:
        """Release the walker at once and end the guidance (if any).

        The release comes first, without waiting for a command in progress (a ``go``
        planning or joining the previous run holds the command lock for up to
        ``stop_join_s``): the current run's stop event is set and the walker released
        from this thread, and a ``go`` in progress does not start its run. Then, if no
        ``go`` is in progress, the run's thread is joined; the stop is announced."""
        with self._start_lock:
            self._stops += 1
            run = self._run
        guiding = False
        if run is not None:
            with self._end_lock:
                guiding = not run.stop.is_set()
                run.stop.set()
        self.guidance.release("stop button")
        text = "Stopped. The walker is released: you can push it freely."
        if not self._lock.acquire(blocking=False):  # a go in progress: it will not start its run
            self._set(phase="stopped", robot_share=0.0, authority="user", brake=0, bracelet=0, motors=False)
            self._announce(text, "info")
            return {"ok": True, "text": text}
        try:
            self._stop_run(announce=True, guiding=guiding if self._run is run else None)
        finally:
            self._lock.release()
        return {"ok": True, "text": text}

    def close(self) -> None:
        """Stop the guidance and release the walker (the server is shutting down)."""
        with self._lock:
            self._stop_run(announce=False)
            self.guidance.release("server shutdown")

    def _stop_run(self, *, announce: bool, guiding: bool | None = None) -> None:
        run = self._run
        if run is None:
            if announce:
                self._set(phase="stopped")
                self._announce("Stopped. The walker is released: you can push it freely.", "info")
            return
        with self._end_lock:
            if guiding is None:  # (else the stop command set the event and says)
                guiding = not run.stop.is_set()  # else it arrived, failed or was stopped before
            run.stop.set()
        if run.thread is not None and run.thread is not threading.current_thread():
            run.thread.join(self.params.stop_join_s)
            if run.thread.is_alive():  # the runtime did not end: release the walker from here
                self.guidance.release("stop: the guidance thread did not end")
        if announce:
            self._set(phase="stopped", robot_share=0.0, authority="user", brake=0, bracelet=0, motors=False)
            self._announce("Stopped. The walker is released: you can push it freely." if guiding
                           else "The walker is released.", "info")

    # ---------------------------------------------------------------- the guidance thread
    def _guide(self, run: _Run, controller: Any) -> None:
        label = display_name(run.place)

        def on_tick(tick: Any) -> None:
            if not run.stop.is_set():
                self.on_tick(tick, run)

        try:
            report = self.guidance.guide(run.path, controller, run.stop, on_tick, self.speed)
            reason = str(report.reason)
            fault = report.fault
        except Exception as exc:  # a fault of the walker's software: release and say so
            self.guidance.release(f"guidance error: {exc}")
            reason, fault = "fault", f"{type(exc).__name__}: {exc}"
        with self._end_lock:
            if run.stop.is_set() or self._run is not run:
                return  # stopped by a command: it announces
            run.stop.set()  # ended: a later stop of this run says nothing about it
            if reason == "arrived":
                self._set(phase="arrived", remaining_m=0.0, robot_share=0.0, authority="user", brake=0,
                          bracelet=0, motors=False)
                self._announce(f"You have arrived at {label}.", "success")
            else:
                self._set(phase="failed", robot_share=0.0, authority="user", brake=0, bracelet=0, motors=False)
                why = str(fault if fault else reason)
                self._announce(f"The guidance to {label} has ended: {why.split(' (')[0]}. The walker is released.",
                               "error", detail=why)

    def on_tick(self, tick: Any, run: _Run | None = None) -> None:
        """One control period's tick (from the runtime's thread): update the state,
        log the actuator transitions, poke the listeners. Never blocks on a page."""
        run = run or self._run
        actuators = tick.actuators
        share = _finite(tick.authority)
        authority = "robot" if share > 0.5 else "user"
        brake = _sign(actuators.get("brake", 0.0))
        bracelet = _sign(actuators.get("bracelet", 0.0))
        motor_names = [k for k in actuators if k.startswith(("motor", "steer"))]
        motors = any(abs(_finite(actuators[k])) > 1e-9 for k in motor_names) and share > 0.0
        s_m = _finite(tick.s_m)
        length = float(run.plan["length_m"]) if run is not None else None
        events: list[dict[str, Any]] = []
        t_s = _finite(tick.t_s)
        if self._last_authority is not None and authority != self._last_authority:
            events.append({"type": "event", "kind": "authority", "value": authority, "t_s": t_s,
                           "text": "The walker is steering for you." if authority == "robot"
                           else "You are steering again."})
        self._last_authority = authority
        for kind, value in (("brake", brake), ("bracelet", bracelet), ("motor", int(motors))):
            last = self._last_actuators.get(kind, 0)
            if value != last:
                events.append({"type": "event", "kind": kind, "value": value, "t_s": t_s,
                               "text": _event_text(kind, value)})
                self._last_actuators[kind] = value
        with self._state_lock:
            for e in events:
                if e["kind"] != "authority" and e["value"] == 0:
                    continue  # count onsets only
                self._counts[e["kind"]] += 1
            self._state.update(t_s=t_s, x=_finite(tick.x), y=_finite(tick.y), theta=_finite(tick.theta),
                               v=_finite(tick.v), omega=_finite(tick.omega),
                               authority=authority, robot_share=share, brake=brake, bracelet=bracelet,
                               motors=motors, s_m=s_m,
                               remaining_m=None if length is None else max(0.0, length - s_m),
                               l_y_m=_finite(tick.l_y_m), wall_time=time.time(),
                               counts=dict(self._counts))
            self._version += 1
            for e in events:
                self._seq += 1
                e["seq"] = self._seq
                self._events.append(e)
            listeners = self._listeners
        for fn in listeners:
            fn()

    # ---------------------------------------------------------------- helpers
    def _set(self, **changes: Any) -> None:
        with self._state_lock:
            self._state.update(changes, wall_time=time.time())
            self._version += 1
            listeners = self._listeners
        for fn in listeners:
            fn()

    def _event(self, event: dict[str, Any]) -> None:
        with self._state_lock:
            self._seq += 1
            event["seq"] = self._seq
            self._events.append(event)
            self._version += 1
            listeners = self._listeners
        for fn in listeners:
            fn()

    def _announce(self, text: str, level: str, detail: str | None = None) -> None:
        event = {"type": "announce", "text": text, "level": level, "wall_time": time.time()}
        if detail is not None:
            event["detail"] = detail
        self._event(event)


def _finite(value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        try:
            v = float(value[0])  # a (1,) array
        except (TypeError, ValueError, IndexError, KeyError):
            return 0.0
    return v if math.isfinite(v) else 0.0


def _sign(value: Any) -> int:
    v = _finite(value)
    return 1 if v > 0.5 else -1 if v < -0.5 else 0


def _event_text(kind: str, value: int) -> str:
    if kind == "brake":
        return {1: "Left brake on: the walker turns left.", -1: "Right brake on: the walker turns right.",
                0: "Brakes released."}[value]
    if kind == "bracelet":
        return {1: "Left bracelet vibrates: turn left.", -1: "Right bracelet vibrates: turn right.",
                0: "Bracelets off."}[value]
    return "Motors on: the walker helps you turn." if value else "Motors off."


def _turn_text(turn: float) -> str:
    """What to do first, in plain words, for a path that starts ``turn`` [rad] away from the walker's heading."""
    deg = round(math.degrees(turn))
    if abs(deg) < 30:
        return "Follow the walker's guidance."
    if abs(deg) >= 170:
        return "First turn around, then follow the walker's guidance."
    side = "left" if deg > 0 else "right"
    return f"First turn {side}, about {abs(deg)} degrees, then follow the walker's guidance."


def plain_reason(message: str) -> str:
    """The planner's reason (:class:`~sharewalk.planning.PlanningError`), in plain words."""
    text = message.lower()
    if "unreachable" in text or "no collision-free route" in text:
        return "No passage wide enough for the walker leads there."
    if "inside" in text or "outside" in text:
        return "That place, or where you stand, is not in the free space of the map."
    if "where the walker stands" in text:
        return "You are already there."
    if "no smooth path" in text or "clearance" in text or "curvature" in text:
        return "There is not enough room to turn safely on the way."
    return "The planner found no safe path."
