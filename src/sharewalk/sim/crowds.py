"""The moving people of a scenario: ``[[obstacles_moving]]`` (scripted people) and
``[pedestrians]`` (a recording, replayed or reacting), read into a
:class:`~sharewalk.people.Crowd`, for group scenarios (chapter 9) and single-walker ones
(re-planning around people, §3.3) alike. Every problem is collected as ``(key, what was
expected)``, with the pedestrian file and its line where the file is at fault.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ..people import (
    SCRIPTED_KINDS,
    ForceParams,
    PedestrianFileError,
    ReactivePeople,
    Recording,
    ReplayedPeople,
    ScriptedPeople,
    ScriptedPerson,
    load_recording,
)
from .config import Problems

#: Keys of an ``[[obstacles_moving]]`` table, and the timing keys of each mode.
_MOVING_KEYS = ("start", "velocity_mps", "mode", "period_s", "t_start_s", "t_end_s")
_MODE_KEYS = {"constant": (), "back_and_forth": ("period_s",), "crossing": ("t_start_s", "t_end_s")}
#: Keys of ``[pedestrians]`` and of its ``transform`` table.
_PEDESTRIAN_KEYS = ("file", "format", "frame_rate_hz", "time_offset_s", "window_step_s", "transform", "reactive",
                    "homography", "max_people")
_TRANSFORM_KEYS = ("x_m", "y_m", "theta_deg")
_PEDESTRIAN_FORMATS = ("auto", "obsmat", "four_column")
#: Fastest speed a simulated person may keep [m/s].
MAX_USER_SPEED = 10.0


def finite_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


# ---------------------------------------------------------------- moving people
class CombinedCrowd:
    """Several :class:`~sharewalk.group.people.Crowd` sources as one: the columns of
    ``observe`` are those of the first source, then the second's, and so on. Each source
    steps on its own (people of one source do not see those of another)."""

    def __init__(self, crowds: list[Any]) -> None:
        self.crowds = tuple(crowds)
        if not self.crowds:
            raise ValueError("crowds: expected at least one source of people")
        self.size = sum(int(c.size) for c in self.crowds)

    def init(self, groups: int) -> tuple[Any, ...]:
        return tuple(c.init(groups) for c in self.crowds)

    def step(self, state: tuple[Any, ...], t: float, dt: float, walkers_xy: np.ndarray, group_size: int
             ) -> tuple[Any, ...]:
        return tuple(c.step(s, t, dt, walkers_xy, group_size) for c, s in zip(self.crowds, state, strict=True))

    def observe(self, state: tuple[Any, ...]) -> np.ndarray:
        return np.concatenate([c.observe(s) for c, s in zip(self.crowds, state, strict=True)], axis=1)


def _parse_xy(raw: Any, key: str, what: str, problems: Problems) -> tuple[float, float] | None:
    """A pair of finite numbers (``what`` names them in the message)."""
    if raw is None:
        problems.append((key, f"missing; expected {what}"))
    elif not isinstance(raw, list) or len(raw) != 2 or not all(finite_number(v) for v in raw):
        problems.append((key, f"expected {what}, two finite numbers, got {raw!r}"))
    else:
        return float(raw[0]), float(raw[1])
    return None


def parse_moving(raw: Any, problems: Problems) -> list[ScriptedPerson]:
    """``[[obstacles_moving]]``: one scripted person per table."""
    if raw is None:
        return []
    if not isinstance(raw, list) or not all(isinstance(p, dict) for p in raw):
        problems.append(("obstacles_moving", "expected an array of tables ([[obstacles_moving]] start = [x_m, y_m], "
                                             "velocity_mps = [vx, vy], mode = ...)"))
        return []
    out = []
    for i, sec in enumerate(raw):
        loc = f"obstacles_moving[{i}]"
        n_problems = len(problems)
        problems.extend((f"{loc}.{k}", f"unknown key; expected one of {list(_MOVING_KEYS)}")
                        for k in sec if k not in _MOVING_KEYS)
        start = _parse_xy(sec.get("start"), f"{loc}.start", "[x_m, y_m]", problems)
        velocity = _parse_xy(sec.get("velocity_mps"), f"{loc}.velocity_mps", "[vx_mps, vy_mps]", problems)
        if velocity is not None and math.hypot(*velocity) > MAX_USER_SPEED:
            problems.append((f"{loc}.velocity_mps", f"expected a speed of at most {MAX_USER_SPEED:g} m/s, got "
                                                    f"{math.hypot(*velocity):g} m/s"))
        mode = sec.get("mode", "constant")
        if not isinstance(mode, str) or mode not in SCRIPTED_KINDS:
            problems.append((f"{loc}.mode", f"expected one of {list(SCRIPTED_KINDS)}, got {mode!r}"))
            continue
        for k in ("period_s", "t_start_s", "t_end_s"):
            if k in sec and k not in _MODE_KEYS[mode]:
                owner = next(m for m, keys in _MODE_KEYS.items() if k in keys)
                problems.append((f"{loc}.{k}", f"only for mode = \"{owner}\"; this person's mode is \"{mode}\""))
        timing: dict[str, float] = {}
        for k in _MODE_KEYS[mode]:
            v = sec.get(k)
            if v is None:
                if k == "period_s":
                    problems.append((f"{loc}.period_s", "missing; a back_and_forth person needs the time of one "
                                                        "way [s], a number > 0"))
                continue
            if not finite_number(v) or (k == "period_s" and v <= 0.0):
                problems.append((f"{loc}.{k}", f"expected a finite number{' > 0' if k == 'period_s' else ''} "
                                               f"[s], got {v!r}"))
                continue
            timing[k] = float(v)
        if mode == "crossing" and timing.get("t_end_s", math.inf) < timing.get("t_start_s", 0.0):
            problems.append((f"{loc}.t_end_s", f"expected t_end_s >= t_start_s (= {timing['t_start_s']:g} s), got "
                                               f"{timing['t_end_s']:g}"))
        if len(problems) > n_problems or start is None or velocity is None:
            continue
        try:
            out.append(ScriptedPerson(mode, start, velocity, **timing))
        except ValueError as exc:  # pragma: no cover - every case is checked above
            problems.append((loc, str(exc)))
    return out


def _resolve(name: str, source: str | None) -> FsPath:
    """A path of the scenario: relative to the scenario's folder, or absolute."""
    path = FsPath(name).expanduser()
    if not path.is_absolute() and source is not None and not source.startswith("<"):
        path = FsPath(source).parent / path
    return path


def _recording_problems(exc: PedestrianFileError, homography: str | None) -> Problems:
    """The pedestrian file's problems under ``pedestrians.file`` (or ``.homography``),
    each naming the pedestrian file and its line."""
    key = "pedestrians.homography" if homography is not None and exc.source == homography else "pedestrians.file"
    if key == "pedestrians.file" and any(k == "format" for k, _ in exc.problems):
        key = "pedestrians.format"
    return [(key, f"{exc.source}: {k}: {msg}" if k else f"{exc.source}: {msg}") for k, msg in exc.problems]


def _median_speeds(rec: Recording) -> np.ndarray:
    """Every pedestrian's median speed between consecutive annotations at most
    ``max_gap_s`` apart [m/s] (0 with a single annotation)."""
    out = np.zeros(rec.pedestrians)
    for i in range(rec.pedestrians):
        t, xy = rec.track(i)
        dt = np.diff(t)
        ok = (dt > 0) & (dt <= rec.max_gap_s)
        if ok.any():
            out[i] = float(np.median(np.hypot(*np.diff(xy, axis=0)[ok].T) / dt[ok]))
    return out


def reactive_people(rec: Recording, t0: float, max_people: int | None, forces: ForceParams | None
                     ) -> ReactivePeople:
    """The recording's people present at ``t0``, each from there to its own last recorded
    position at its recorded median speed, reacting to the walkers."""
    now = rec.positions(t0)
    present = np.flatnonzero(np.isfinite(now[:, 0]))[: max_people]
    goals = np.array([rec.track(int(i))[1][-1] for i in present], dtype=float).reshape(-1, 2)
    return ReactivePeople(now[present, :2], goals, _median_speeds(rec)[present], forces=forces)


def parse_pedestrians(sec: dict[str, Any], source: str | None, duration: float | None,
                       forces: ForceParams | None, problems: Problems) -> Callable[[int], Any] | None:
    """``[pedestrians]``: a recording moving among the walkers, as ``crowd_for(batch)``.

    * ``file`` (required): the trajectory file, relative to the scenario's folder or
      absolute; ``format``: ``"auto"`` (default), ``"obsmat"`` or ``"four_column"``;
      ``frame_rate_hz`` (default: inferred); ``homography``: an ``H.txt`` (relative to
      the scenario) for files in pixels;
    * ``time_offset_s``: the recording's time [s] at the start of the run, for the first
      group (default: its first annotation); group ``g`` of ``batch`` stacked groups
      starts at ``time_offset_s + g * window_step_s`` (default: the run's duration);
    * ``transform = {x_m, y_m, theta_deg}``: the recording rotated by ``theta_deg`` about
      its origin, then translated, into the map frame;
    * ``max_people``: the most people simulated at once (those of the lowest numbers);
    * ``reactive = true``: the people present at ``time_offset_s`` react to the walkers
      instead of replaying the recording, each walking to its own last recorded position
      at its median recorded speed; the same people for every group (no
      ``window_step_s``)."""
    if not sec:
        return None
    problems.extend((f"pedestrians.{k}", f"unknown key; expected one of {list(_PEDESTRIAN_KEYS)}")
                    for k in sec if k not in _PEDESTRIAN_KEYS)
    n_problems = len(problems)
    name = sec.get("file")
    if name is None:
        problems.append(("pedestrians.file", "missing; expected the path of a pedestrian trajectory file (obsmat or "
                                             "frame ped_id x y), relative to the scenario"))
    elif not isinstance(name, str) or not name:
        problems.append(("pedestrians.file", f"expected a path (a string), got {name!r}"))
    fmt = sec.get("format", "auto")
    if fmt not in _PEDESTRIAN_FORMATS:
        problems.append(("pedestrians.format", f"expected one of {list(_PEDESTRIAN_FORMATS)}, got {fmt!r}"))
    rate = sec.get("frame_rate_hz")
    if rate is not None and not (finite_number(rate) and rate > 0.0):
        problems.append(("pedestrians.frame_rate_hz", f"expected a finite number > 0 [frames/s], got {rate!r}"))
    offset = sec.get("time_offset_s")
    if offset is not None and not finite_number(offset):
        problems.append(("pedestrians.time_offset_s", f"expected a finite number [s, recording time], got "
                                                      f"{offset!r}"))
    step = sec.get("window_step_s")
    if step is not None and not (finite_number(step) and step >= 0.0):
        problems.append(("pedestrians.window_step_s", f"expected a finite number >= 0 [s], got {step!r}"))
    reactive = sec.get("reactive", False)
    if not isinstance(reactive, bool):
        problems.append(("pedestrians.reactive", f"expected true or false, got {reactive!r}"))
    elif reactive and step is not None:
        problems.append(("pedestrians.window_step_s", "only for replayed people (reactive = false): reactive "
                                                      "people are the same for every group"))
    most = sec.get("max_people")
    if most is not None and (not isinstance(most, int) or isinstance(most, bool) or most < 1):
        problems.append(("pedestrians.max_people", f"expected an integer >= 1, got {most!r}"))
    transform = sec.get("transform", {})
    x_m = y_m = theta = 0.0
    if not isinstance(transform, dict):
        problems.append(("pedestrians.transform", "expected a table, e.g. transform = { x_m = 2.0, y_m = 0.0, "
                                                  "theta_deg = 90.0 }"))
    else:
        problems.extend((f"pedestrians.transform.{k}", f"unknown key; expected one of {list(_TRANSFORM_KEYS)}")
                        for k in transform if k not in _TRANSFORM_KEYS)
        values = []
        for k in _TRANSFORM_KEYS:
            v = transform.get(k, 0.0)
            if not finite_number(v):
                problems.append((f"pedestrians.transform.{k}", f"expected a finite number, got {v!r}"))
                v = 0.0
            values.append(float(v))
        x_m, y_m, theta = values[0], values[1], math.radians(values[2])
    homography = sec.get("homography")
    if homography is not None and (not isinstance(homography, str) or not homography):
        problems.append(("pedestrians.homography", f"expected the path of an H.txt (a string), got {homography!r}"))
        homography = None
    if len(problems) > n_problems or name is None:
        return None
    h_path = None if homography is None else str(_resolve(homography, source))
    try:
        rec = load_recording(_resolve(name, source), format=fmt, frame_rate=None if rate is None else float(rate),
                             homography=h_path)
    except PedestrianFileError as exc:
        problems.extend(_recording_problems(exc, h_path))
        return None
    start = rec.t_start if offset is None else float(offset)
    if start > rec.t_end:
        problems.append(("pedestrians.time_offset_s", f"{start:g} s is after the end of the recording {rec.source} "
                                                      f"({rec.t_start:g} s to {rec.t_end:g} s); expected at most "
                                                      f"{rec.t_end:g}"))
        return None
    rec = rec.transformed(theta, (x_m, y_m)) if (theta or x_m or y_m) else rec
    if reactive:
        people = reactive_people(rec, start, most, forces)
        return lambda batch: people
    window = float(step) if step is not None else (duration or 0.0)

    def crowd_for(batch: int) -> ReplayedPeople:
        return ReplayedPeople(rec, start + window * np.arange(int(batch)), max_people=most)

    return crowd_for


def crowd_factory(scripted: list[ScriptedPerson], recorded: Callable[[int], Any] | None
                   ) -> Callable[[int], Any] | None:
    """``crowd_for(batch)`` of the scripted and the recorded people (None: nobody)."""
    if not scripted and recorded is None:
        return None
    fixed = ScriptedPeople(scripted) if scripted else None
    if recorded is None:
        return lambda batch: fixed
    if fixed is None:
        return recorded
    return lambda batch: CombinedCrowd([fixed, recorded(batch)])
