"""Moving people the walkers cross (thesis §3.3, §9.7-9.8.3): recordings of real
pedestrians, scripted humans and people who react to the walkers. The group loop of
chapter 9 and the single-walker loop (re-planning around people, §3.3) both take them.

* :func:`load_recording` reads the BIWI/ETH and UCY trajectory files
  (``/work/shared/data/pedestrians/README.md``) into a :class:`Recording`: every
  pedestrian's annotations (every 0.4 s), interpolated linearly in between;
* three people sources behind one protocol, :class:`Crowd`, which the group loop calls:
  :class:`ScriptedPeople` (the predetermined obstacles of §9.8.3 and Fig 9.25: head-on,
  crossing, back and forth), :class:`ReplayedPeople` (each group of a batch replays its
  own time window of a recording, the ETH scenario of §9.8.3) and
  :class:`ReactivePeople` (people pushed by the walkers and by each other with the
  social force of §9.4).

A source's ``observe(state)`` is a ``(G, P, 4)`` array ``[x, y, vx, vy]`` [m, m/s] per
group ``g`` and person column ``p``, NaN rows for the columns nobody occupies (people
not there yet, gone, or padding): ``P = size`` is fixed for the whole run. Groups are
batch-first: the walkers of group ``g`` are rows ``g * group_size ... (g + 1) *
group_size - 1`` of ``walkers_xy``. Every source is deterministic.

Time convention: ``init(groups)`` is the state at ``t = 0``; ``step(state, t, dt, ...)``
returns the state at ``t + dt`` (the time is taken from the arguments, not summed, so
it does not drift).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._params import param, validate
from .errors import InputError
from .kernels import kernel, prange


@dataclass(frozen=True, kw_only=True)
class ForceParams:
    """``[forces]``: the social-force constants (§9.4, §9.5.2).

    Magnitudes: ``|F_a| = kappa_a``; ``|F_obs| = (u0_obs / r_obs) exp(-d_obs / r_obs)``;
    ``|F_h| = (u0_h / r_h) exp(-d_h / r_h)``. The defaults make an obstacle's push equal
    the attraction 0.15 m from the footprint disc (d = 0.55 m), 0.29 at a 1.6 m door's
    centre (each jamb), 0.04 in the middle of a 2.4 m corridor; and another walker's push
    equal the attraction with 0.2 m between two footprint discs (d = 1.0 m), 0.19 at
    1.5 m.
    """

    kappa_a: float = param(1.0, unit="", symbol="kappa_a", source="§9.4 (U_a = kappa_a d_wp); the unit of the field",
                           doc="attraction to the current waypoint: |F_a| = kappa_a", gt=0.0, le=1e3)
    u0_obs: float = param(3.13, unit="", symbol="U_0^obs", source="§9.4; chosen (|F_obs| = kappa_a at d = 0.55 m)",
                          doc="strength of the obstacles' potential U_0 exp(-d/R)", ge=0.0, le=1e4)
    r_obs: float = param(0.2, unit="m", symbol="R_obs", source="§9.4; chosen",
                         doc="range of the obstacles' potential", gt=0.0, le=10.0)
    u0_h: float = param(8.4, unit="", symbol="U_0^h", source="§9.4; chosen (|F_h| = kappa_a at d = 1.0 m)",
                        doc="strength of another walker's potential", ge=0.0, le=1e4)
    r_h: float = param(0.3, unit="m", symbol="R_h", source="§9.4; chosen",
                       doc="range of another walker's potential", gt=0.0, le=10.0)
    vortex: bool = param(True, unit="", source="§9.5.2",
                         doc="add each obstacle's vortex field (its repulsion turned 90 deg towards the waypoint)")
    obstacle_range: float = param(2.5, unit="m", symbol="", source="chosen (exp(-2.5/0.2) = 4e-6 of U_0/R)",
                                  doc="obstacles farther than this exert no force (the field is cut off)",
                                  gt=0.0, le=100.0)

    def __post_init__(self) -> None:
        validate(self)

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: A person's body radius [m]: a walker's footprint within this of a person's centre is a
#: contact (``pedestrian_collisions``).
PERSON_RADIUS_M = 0.25
#: A walker and a person whose centres come within this [m] have met (an encounter).
ENCOUNTER_M = 3.0


#: Annotation interval of the BIWI/ETH and UCY files [s] (README: "2.5 fps").
ANNOTATION_INTERVAL_S = 0.4
#: Default ``max_gap_s``: two annotations of one person farther apart than this (two
#: annotation intervals) are not interpolated; the person is absent in between (the
#: shared files have no such gap; a gap is an annotator's miss, or the person left the
#: scene and came back).
MAX_GAP_S = 0.8
#: ``format`` names of :func:`load_recording`, with their column counts.
FORMATS = {"obsmat": 8, "four_column": 4}
_COLUMNS = {"obsmat": "frame ped_id pos_x pos_z pos_y v_x v_z v_y", "four_column": "frame ped_id x y"}
_MAX_PROBLEMS = 20


class PedestrianFileError(InputError):
    """An invalid pedestrian trajectory file: ``problems`` lists ``("line N", what was
    expected)`` (an empty key for the file as a whole); ``source`` names the file."""


# ----------------------------------------------------------------------- recordings
@dataclass(frozen=True, eq=False)
class Recording:
    """The pedestrians of one recording, each with its annotations sorted by time.

    Pedestrian ``i`` (``ids[i]`` in the file) has the annotation rows
    ``offsets[i] ... offsets[i + 1] - 1`` of the flat arrays ``t`` [s] (``frame /
    frame_rate``, strictly increasing within a pedestrian) and ``xy`` [m] (ground plane,
    in metres after the homography, if any). Between two of its annotations at most
    ``max_gap_s`` apart a pedestrian moves linearly; outside its track and across longer
    gaps it is absent.
    """

    ids: IntArray
    offsets: IntArray
    t: FloatArray
    xy: FloatArray
    frame_rate: float
    max_gap_s: float = MAX_GAP_S
    source: str = "<arrays>"
    _segments: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("ids", "offsets", "t", "xy"):
            getattr(self, name).setflags(write=False)

    # -------------------------------------------------------------- statistics
    @property
    def rows(self) -> int:
        """Annotations (file rows)."""
        return len(self.t)

    @property
    def pedestrians(self) -> int:
        return len(self.ids)

    @property
    def t_start(self) -> float:
        """The first annotation's time [s]."""
        return float(self.t.min())

    @property
    def t_end(self) -> float:
        """The last annotation's time [s]."""
        return float(self.t.max())

    @property
    def duration(self) -> float:
        """``t_end - t_start`` [s]."""
        return self.t_end - self.t_start

    def track(self, i: int) -> tuple[FloatArray, FloatArray]:
        """Times (n,) and positions (n, 2) of pedestrian number ``i`` (not its id)."""
        a, b = self.offsets[i], self.offsets[i + 1]
        return self.t[a:b], self.xy[a:b]

    # -------------------------------------------------------------- positions
    def positions(self, t: float) -> FloatArray:
        """``(P, 4)`` ``[x, y, vx, vy]`` of every pedestrian (rows in the order of
        ``ids``) at time ``t`` [s]; NaN rows for those absent.

        Linear between two annotations at most ``max_gap_s`` apart; the velocity is the
        slope of the current segment, the one starting at the last annotation ``<= t``
        (at a pedestrian's last annotation, or just before a gap, the segment ending
        there; 0 for an isolated annotation). Exact at the annotation times."""
        return _positions_at(self.t, self.xy, self.offsets, float(t), self.max_gap_s)

    def present(self, t: float) -> NDArray[np.bool_]:
        """Which pedestrians are there at time ``t``."""
        return np.isfinite(self.positions(t)[:, 0])

    def transformed(self, rotation_rad: float = 0.0, translation_xy: ArrayLike = (0.0, 0.0),
                    time_offset_s: float = 0.0) -> Recording:
        """The recording in another frame: positions rotated by ``rotation_rad`` about
        the origin, then translated by ``translation_xy`` [m]; times shifted by
        ``time_offset_s`` (``t' = t + time_offset_s``)."""
        c, s = math.cos(rotation_rad), math.sin(rotation_rad)
        tx, ty = (float(v) for v in np.asarray(translation_xy, dtype=float).reshape(2))
        x, y = self.xy[:, 0], self.xy[:, 1]
        xy = np.column_stack([c * x - s * y + tx, s * x + c * y + ty])
        return Recording(ids=self.ids.copy(), offsets=self.offsets.copy(), t=self.t + float(time_offset_s), xy=xy,
                         frame_rate=self.frame_rate, max_gap_s=self.max_gap_s, source=self.source)

    def segments(self) -> dict[str, Any]:
        """The segment tables the replay kernel reads (built once, cached): see
        :func:`_segment_tables`."""
        if not self._segments:
            self._segments.update(_segment_tables(self))
        return self._segments


def _positions_at(t_flat: FloatArray, xy: FloatArray, offsets: IntArray, t: float, max_gap: float) -> FloatArray:
    """:meth:`Recording.positions`, vectorized over the pedestrians."""
    n_ped = len(offsets) - 1
    out = np.full((n_ped, 4), np.nan)
    if n_ped == 0:
        return out
    starts, ends = offsets[:-1], offsets[1:]
    count = np.add.reduceat((t_flat <= t).astype(np.int64), starts)  # annotations <= t per pedestrian
    k = starts + count - 1                                            # the last one <= t
    seen = count > 0
    has_next = seen & (k + 1 < ends)
    kk = np.where(seen, k, 0)
    kn = np.where(has_next, k + 1, kk)
    gap_next = t_flat[kn] - t_flat[kk]
    inside = has_next & (gap_next <= max_gap)                          # on a segment [t_k, t_k+1)
    at_point = seen & ~inside & (t_flat[kk] == t)                       # exactly at an annotation
    # the segment before k, for a point at the end of a track or before a gap
    has_prev = seen & (kk > starts)
    kp = np.where(has_prev, kk - 1, kk)
    gap_prev = t_flat[kk] - t_flat[kp]
    back = at_point & has_prev & (gap_prev <= max_gap)
    with np.errstate(invalid="ignore", divide="ignore"):
        i = np.flatnonzero(inside)
        a, b = kk[i], kn[i]
        dt = t_flat[b] - t_flat[a]
        frac = (t - t_flat[a]) / dt
        d = xy[b] - xy[a]
        out[i, 0:2] = xy[a] + frac[:, None] * d
        out[i, 2:4] = d / dt[:, None]
        exact = i[frac == 0.0]
        out[exact, 0:2] = xy[kk[exact]]
        j = np.flatnonzero(at_point)
        out[j, 0:2] = xy[kk[j]]
        out[j, 2:4] = 0.0
        jb = np.flatnonzero(back)
        out[jb, 2:4] = (xy[kk[jb]] - xy[kp[jb]]) / gap_prev[jb, None]
    return out


def _segment_tables(rec: Recording) -> dict[str, Any]:
    """Segments of every pedestrian and, per interval between consecutive annotation
    times of the recording, the segments that can be active in it.

    A segment is the closed time interval ``[t0, t1]`` between two consecutive
    annotations of one pedestrian at most ``max_gap_s`` apart (its position is
    interpolated and its velocity is its slope), or ``[t_k, t_k]`` for an annotation no
    such segment covers (velocity 0). ``breaks`` are the sorted distinct annotation
    times; the candidates of interval ``k`` (``breaks[k] <= t < breaks[k + 1]``, the
    last one ``t >= breaks[-1]``) are the segments with ``t0 <= breaks[k] <= t1``,
    ``cand_seg[cand_start[k]:cand_start[k + 1]]``, sorted by pedestrian and, within one,
    the later segment first (at an annotation shared by two segments the next segment
    gives the velocity). ``max_present`` is the number of pedestrians there at
    ``breaks[k]``, which is the most present at once anywhere in interval ``k``."""
    t, xy, off = rec.t, rec.xy, rec.offsets
    n_ped = len(off) - 1
    ped_of_row = np.repeat(np.arange(n_ped), np.diff(off))
    nxt = np.arange(1, len(t) + 1)
    same = np.zeros(len(t), dtype=bool)
    same[:-1] = ped_of_row[1:] == ped_of_row[:-1]
    ok = same.copy()
    ok[:-1] &= (t[1:] - t[:-1]) <= rec.max_gap_s
    seg_a = np.flatnonzero(ok)
    seg_b = nxt[seg_a]
    covered = np.zeros(len(t), dtype=bool)
    covered[seg_a] = True
    covered[seg_b] = True
    lone = np.flatnonzero(~covered)
    a = np.concatenate([seg_a, lone])
    b = np.concatenate([seg_b, lone])
    ped = ped_of_row[a]
    order = np.lexsort((-t[a], ped))
    a, b, ped = a[order], b[order], ped[order]
    t0, t1 = t[a], t[b]
    x0, y0, x1, y1 = xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1]
    span = t1 - t0
    with np.errstate(invalid="ignore", divide="ignore"):
        vx = np.where(span > 0, (x1 - x0) / np.where(span > 0, span, 1.0), 0.0)
        vy = np.where(span > 0, (y1 - y0) / np.where(span > 0, span, 1.0), 0.0)
    breaks = np.unique(t)
    i0 = np.searchsorted(breaks, t0)
    i1 = np.searchsorted(breaks, t1)
    reps = i1 - i0 + 1
    seg_rep = np.repeat(np.arange(len(a)), reps)
    first = np.repeat(np.cumsum(reps) - reps, reps)
    k_of = i0[seg_rep] + (np.arange(len(seg_rep)) - first)
    order = np.lexsort((-t0[seg_rep], ped[seg_rep], k_of))
    cand_seg = seg_rep[order].astype(np.int64)
    cand_k = k_of[order]
    cand_start = np.searchsorted(cand_k, np.arange(len(breaks) + 1)).astype(np.int64)
    # pedestrians present at each break: distinct pedestrians among its candidates
    cp = ped[cand_seg]
    new = np.ones(len(cand_seg), dtype=bool)
    new[1:] = (cp[1:] != cp[:-1]) | (cand_k[1:] != cand_k[:-1])
    max_present = np.bincount(cand_k[new], minlength=len(breaks)).astype(np.int64)
    return dict(breaks=breaks, cand_start=cand_start, cand_seg=cand_seg,
                seg=np.ascontiguousarray(np.stack([t0, t1, x0, y0, x1, y1, vx, vy])), seg_ped=ped.astype(np.int64),
                max_present=max_present)


# ----------------------------------------------------------------------- reading files
def _read_homography(homography: ArrayLike | str | os.PathLike[str]) -> FloatArray:
    if isinstance(homography, str | os.PathLike):
        where = os.fspath(homography)
        try:
            with open(where, encoding="utf-8") as fh:
                text = fh.read()
        except OSError as exc:
            raise PedestrianFileError([("", f"cannot read the homography: {exc.strerror or exc}")], where) from None
        rows = [line.split() for line in text.splitlines() if line.strip()]
        try:
            h = np.array([[float(v) for v in r] for r in rows], dtype=float)
        except ValueError:
            raise PedestrianFileError([("", "expected a 3x3 matrix of numbers (3 lines of 3 numbers)")],
                                      where) from None
        if h.shape != (3, 3) or not np.all(np.isfinite(h)):
            raise PedestrianFileError([("", f"expected a 3x3 matrix of finite numbers, got {len(rows)} lines "
                                            f"of {[len(r) for r in rows]} numbers")], where)
        return h
    h = np.asarray(homography, dtype=float)
    if h.shape != (3, 3) or not np.all(np.isfinite(h)):
        raise ValueError(f"homography: expected a 3x3 finite matrix, got shape {h.shape}")
    return h


def _infer_frame_rate(frames: FloatArray, ped_sorted: FloatArray, source: str) -> float:
    same = ped_sorted[1:] == ped_sorted[:-1]
    steps = np.diff(frames)[same]
    if len(steps) == 0:
        raise PedestrianFileError([("", "cannot infer the frame rate: no pedestrian has two annotations; "
                                        "pass frame_rate")], source)
    values, counts = np.unique(steps, return_counts=True)
    step = float(values[np.argmax(counts)])
    return step / ANNOTATION_INTERVAL_S


def load_recording(path: str | os.PathLike[str], *, format: str = "auto", frame_rate: float | None = None,
                   homography: ArrayLike | str | os.PathLike[str] | None = None,
                   max_gap_s: float = MAX_GAP_S) -> Recording:
    """Read a pedestrian trajectory file (README of ``shared/data/pedestrians``).

    ``format``:

    * ``"obsmat"``: 8 whitespace-separated numbers a row, ``frame ped_id pos_x pos_z
      pos_y v_x v_z v_y``; the ground plane is ``(pos_x, pos_y)``, columns 3 and 5 (the
      velocity columns are ignored: velocities are the slopes between annotations);
    * ``"four_column"``: ``frame ped_id x y``, tab or space separated;
    * ``"auto"`` (default): by the column count of the first row (8 or 4).

    Rows may come in any order (``zara01`` is sorted by ped_id, ``eth`` by frame): they
    are sorted by (ped_id, frame). Blank lines are skipped.

    ``frame_rate`` [frames/s]: ``t = frame / frame_rate``. Default: inferred from the
    file as the most common frame step between consecutive annotations of one
    pedestrian divided by the annotation interval of 0.4 s: 6 frames (ETH) give 15 fps,
    10 frames (UCY) 25 fps, as the README says. Pass it for files annotated at another
    interval.

    ``homography``: a 3x3 matrix or the path of an ``H.txt``; the positions are then
    pixels ``(a, b)`` = (row, col) mapped to metres by ``w = H [a b 1]^T``,
    ``(x, y) = (w_1, w_2) / w_3``. The shared files are in metres already (no
    homography).

    Raises :class:`PedestrianFileError` (an :class:`~sharewalk.errors.InputError`)
    naming the file and each bad line: a wrong column count, a non-numeric or
    non-finite value, a non-integer ped_id, two rows of one pedestrian at the same
    frame (frames must be strictly increasing within a pedestrian once sorted), an
    unknown format, an empty file."""
    source = os.fspath(path)
    if format != "auto" and format not in FORMATS:
        raise PedestrianFileError([("format", f"expected one of auto, {', '.join(FORMATS)}, got {format!r}")],
                                  source)
    if frame_rate is not None and not (math.isfinite(frame_rate) and frame_rate > 0.0):
        raise ValueError(f"frame_rate: expected a positive finite number, got {frame_rate!r}")
    if not (math.isfinite(max_gap_s) and max_gap_s > 0.0):
        raise ValueError(f"max_gap_s: expected a positive finite number, got {max_gap_s!r}")
    h = None if homography is None else _read_homography(homography)
    try:
        with open(source, encoding="utf-8", errors="replace") as fh:
            lines = fh.read().splitlines()
    except OSError as exc:
        raise PedestrianFileError([("", f"cannot read the file: {exc.strerror or exc}")], source) from None

    problems: list[tuple[str, str]] = []
    numbers: list[list[float]] = []
    line_no: list[int] = []
    n_cols = FORMATS.get(format)
    fmt = format
    for no, line in enumerate(lines, start=1):
        parts = line.split()
        if not parts:
            continue
        if n_cols is None:  # auto: decided by the first row
            for name, count in FORMATS.items():
                if len(parts) == count:
                    fmt, n_cols = name, count
                    break
            else:
                problems.append((f"line {no}", f"expected 8 columns ({_COLUMNS['obsmat']}) or 4 columns "
                                               f"({_COLUMNS['four_column']}), got {len(parts)}"))
                break
        if len(parts) != n_cols:
            problems.append((f"line {no}", f"expected {n_cols} columns ({_COLUMNS[fmt]}), got {len(parts)}"))
            continue
        try:
            row = [float(v) for v in parts]
        except ValueError:
            bad = next(v for v in parts if not _is_float(v))
            problems.append((f"line {no}", f"expected {n_cols} numbers ({_COLUMNS[fmt]}), got {bad!r}"))
            continue
        if not all(math.isfinite(v) for v in row):
            problems.append((f"line {no}", f"expected finite numbers ({_COLUMNS[fmt]}), got {' '.join(parts)}"))
            continue
        if row[1] != round(row[1]):
            problems.append((f"line {no}", f"expected an integer ped_id, got {parts[1]}"))
            continue
        numbers.append(row)
        line_no.append(no)
    if not numbers and not problems:
        problems.append(("", f"expected rows of {_COLUMNS.get(fmt) or 'numbers'}, got an empty file"))
    if problems:
        _raise(problems, source)

    arr = np.array(numbers, dtype=float)
    lines_arr = np.array(line_no, dtype=np.int64)
    frames, peds = arr[:, 0], arr[:, 1]
    pos = arr[:, [2, 4]] if fmt == "obsmat" else arr[:, [2, 3]]
    order = np.lexsort((frames, peds))
    frames, peds, pos, lines_arr = frames[order], peds[order], pos[order], lines_arr[order]
    dup = np.flatnonzero((peds[1:] == peds[:-1]) & (frames[1:] == frames[:-1]))
    if len(dup):
        _raise([(f"line {lines_arr[i + 1]}", f"expected one row per (frame, ped_id), got frame {frames[i]:g} of "
                                             f"ped_id {peds[i]:g} again (first at line {lines_arr[i]})")
                for i in dup], source)
    if h is not None:
        w = np.column_stack([pos, np.ones(len(pos))]) @ h.T
        with np.errstate(invalid="ignore", divide="ignore"):
            pos = w[:, :2] / w[:, 2:3]
        bad = np.flatnonzero(~np.all(np.isfinite(pos), axis=1))
        if len(bad):
            _raise([(f"line {lines_arr[i]}", "expected a pixel the homography maps to a finite point (w_3 != 0)")
                    for i in bad], source)
    rate = frame_rate if frame_rate is not None else _infer_frame_rate(frames, peds, source)
    ids, first = np.unique(peds, return_index=True)
    offsets = np.append(first, len(peds)).astype(np.int64)
    return Recording(ids=ids.astype(np.int64), offsets=offsets, t=frames / rate, xy=np.ascontiguousarray(pos),
                     frame_rate=float(rate), max_gap_s=float(max_gap_s), source=source)


def _is_float(v: str) -> bool:
    try:
        float(v)
    except ValueError:
        return False
    return True


def _raise(problems: list[tuple[str, str]], source: str) -> None:
    if len(problems) > _MAX_PROBLEMS:
        more = len(problems) - _MAX_PROBLEMS
        problems = problems[:_MAX_PROBLEMS] + [("", f"... and {more} more problems")]
    raise PedestrianFileError(problems, source)


# ----------------------------------------------------------------------- the protocol
@runtime_checkable
class Crowd(Protocol):
    """A source of moving people for a batch of ``G`` groups (module docstring)."""

    size: int  # P, the most people present at once: the columns of observe

    def init(self, groups: int) -> Any: ...

    def step(self, state: Any, t: float, dt: float, walkers_xy: FloatArray, group_size: int) -> Any: ...

    def observe(self, state: Any) -> FloatArray: ...  # (G, P, 4) [x, y, vx, vy]; NaN rows: absent


@dataclass(frozen=True)
class TimeState:
    """The state of a source that depends on time only: ``t`` [s] since the start and
    the number of groups."""

    t: float
    groups: int


# ----------------------------------------------------------------------- scripted people
SCRIPTED_KINDS = ("constant", "back_and_forth", "crossing")


@dataclass(frozen=True)
class ScriptedPerson:
    """A person moving along a predetermined function of time (§9.8.3, Fig 9.25):

    * ``"constant"``: ``p(t) = start + velocity t``, always there;
    * ``"back_and_forth"``: along ``velocity`` from ``start`` for ``period_s``, then back
      to ``start`` for ``period_s``, and so on (velocity ``-velocity`` on the way back,
      from the turning instant on);
    * ``"crossing"``: ``p(t) = start + velocity (t - t_start_s)``, there only for
      ``t_start_s <= t <= t_end_s``.
    """

    kind: str
    start: tuple[float, float]
    velocity: tuple[float, float]
    period_s: float | None = None
    t_start_s: float = 0.0
    t_end_s: float = math.inf

    def __post_init__(self) -> None:
        if self.kind not in SCRIPTED_KINDS:
            raise ValueError(f"kind: expected one of {', '.join(SCRIPTED_KINDS)}, got {self.kind!r}")
        for name in ("start", "velocity"):
            v = tuple(float(c) for c in np.asarray(getattr(self, name), dtype=float).reshape(-1))
            if len(v) != 2 or not all(math.isfinite(c) for c in v):
                raise ValueError(f"{name}: expected two finite numbers, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        if self.kind == "back_and_forth":
            if self.period_s is None or not (math.isfinite(self.period_s) and self.period_s > 0.0):
                raise ValueError(f"period_s: a back_and_forth person needs a positive period, got {self.period_s!r}")
        if not (math.isfinite(self.t_start_s) and self.t_end_s >= self.t_start_s):
            raise ValueError(f"t_start_s, t_end_s: expected a finite start <= end, got {self.t_start_s!r}, "
                             f"{self.t_end_s!r}")

    @classmethod
    def constant(cls, start: ArrayLike, velocity: ArrayLike) -> ScriptedPerson:
        return cls("constant", tuple(np.asarray(start, float)), tuple(np.asarray(velocity, float)))

    @classmethod
    def back_and_forth(cls, start: ArrayLike, velocity: ArrayLike, period_s: float) -> ScriptedPerson:
        return cls("back_and_forth", tuple(np.asarray(start, float)), tuple(np.asarray(velocity, float)),
                   period_s=period_s)

    @classmethod
    def crossing(cls, start: ArrayLike, velocity: ArrayLike, t_start_s: float, t_end_s: float) -> ScriptedPerson:
        return cls("crossing", tuple(np.asarray(start, float)), tuple(np.asarray(velocity, float)),
                   t_start_s=t_start_s, t_end_s=t_end_s)

    def at(self, t: float) -> tuple[float, float, float, float]:
        """``(x, y, vx, vy)`` at time ``t``, NaN when not there."""
        (x0, y0), (vx, vy) = self.start, self.velocity
        if self.kind == "constant":
            return (x0 + vx * t, y0 + vy * t, vx, vy)
        if self.kind == "crossing":
            if not (self.t_start_s <= t <= self.t_end_s):
                return (math.nan,) * 4
            s = t - self.t_start_s
            return (x0 + vx * s, y0 + vy * s, vx, vy)
        period = float(self.period_s)  # back_and_forth
        phase = t % (2.0 * period)
        if phase < period:
            return (x0 + vx * phase, y0 + vy * phase, vx, vy)
        s = 2.0 * period - phase
        return (x0 + vx * s, y0 + vy * s, -vx, -vy)


class ScriptedPeople:
    """The same scripted people (:class:`ScriptedPerson`) for every group; they ignore
    the walkers (the uncooperative obstacles of §9.8.3)."""

    def __init__(self, people: Sequence[ScriptedPerson]) -> None:
        self.people = tuple(people)
        if not all(isinstance(p, ScriptedPerson) for p in self.people):
            raise TypeError("people: expected ScriptedPerson items")
        self.size = len(self.people)

    def init(self, groups: int) -> TimeState:
        return TimeState(0.0, _groups(groups))

    def step(self, state: TimeState, t: float, dt: float, walkers_xy: FloatArray, group_size: int) -> TimeState:
        return TimeState(float(t) + float(dt), state.groups)

    def at(self, t: float) -> FloatArray:
        """``(P, 4)`` at time ``t``."""
        return np.array([p.at(t) for p in self.people], dtype=float).reshape(self.size, 4)

    def observe(self, state: TimeState) -> FloatArray:
        return np.broadcast_to(self.at(state.t), (state.groups, self.size, 4)).copy()


def _groups(groups: int) -> int:
    g = int(groups)
    if g != groups or g < 1:
        raise ValueError(f"groups: expected an integer >= 1, got {groups!r}")
    return g


# ----------------------------------------------------------------------- replayed people
def replay_observe_reference(times: FloatArray, breaks: FloatArray, cand_start: IntArray, cand_seg: IntArray,
                             seg: FloatArray, seg_ped: IntArray, size: int) -> FloatArray:
    """``(G, size, 5)``: for each query time ``times[g]`` the pedestrians present,
    ``[x, y, vx, vy, pedestrian number]`` packed in increasing pedestrian number, NaN
    padding (and the pedestrians beyond ``size`` dropped). Reads the segment table
    ``seg`` (rows ``t0 t1 x0 y0 x1 y1 vx vy``) directly, without the per-interval
    candidates (the kernel uses them)."""
    t0, t1, x0, y0, x1, y1, vx, vy = seg
    g_n = len(times)
    out = np.full((g_n, size, 5), np.nan)
    for g in range(g_n):
        t = times[g]
        on = np.flatnonzero((t0 <= t) & (t <= t1))
        if len(on) == 0:
            continue
        # one segment per pedestrian: the latest-starting one (the table is sorted so)
        ped = seg_ped[on]
        keep = np.ones(len(on), dtype=bool)
        keep[1:] = ped[1:] != ped[:-1]
        on = on[keep][:size]
        span = t1[on] - t0[on]
        with np.errstate(invalid="ignore", divide="ignore"):
            a = np.where(span > 0, (t - t0[on]) / np.where(span > 0, span, 1.0), 0.0)
        px = np.where(t == t1[on], x1[on], np.where(a == 0.0, x0[on], x0[on] + a * (x1[on] - x0[on])))
        py = np.where(t == t1[on], y1[on], np.where(a == 0.0, y0[on], y0[on] + a * (y1[on] - y0[on])))
        n = len(on)
        out[g, :n, 0], out[g, :n, 1] = px, py
        out[g, :n, 2], out[g, :n, 3] = vx[on], vy[on]
        out[g, :n, 4] = seg_ped[on]
    return out


def _replay_example() -> tuple[object, ...]:
    rng = np.random.default_rng(7)
    n_ped, rows = 6, []
    for p in range(n_ped):
        start = int(rng.integers(0, 8))
        n = int(rng.integers(1, 8))
        frames = start + np.arange(n)
        if n > 3:
            frames[n // 2:] += 3  # a gap
        rows += [(f, p, *rng.normal(0, 3, 2)) for f in frames]
    arr = np.array(rows, dtype=float)
    order = np.lexsort((arr[:, 0], arr[:, 1]))
    arr = arr[order]
    ids, first = np.unique(arr[:, 1], return_index=True)
    rec = Recording(ids=ids.astype(np.int64), offsets=np.append(first, len(arr)).astype(np.int64),
                    t=arr[:, 0] * 0.4, xy=np.ascontiguousarray(arr[:, 2:4]), frame_rate=2.5)
    s = rec.segments()
    times = np.concatenate([np.unique(rec.t), rng.uniform(-1.0, 7.0, 40)])
    return (times, s["breaks"], s["cand_start"], s["cand_seg"], s["seg"], s["seg_ped"], 4)


@kernel("group.replay_observe", replay_observe_reference, example=_replay_example)
def replay_observe(times: FloatArray, breaks: FloatArray, cand_start: IntArray, cand_seg: IntArray,
                   seg: FloatArray, seg_ped: IntArray, size: int) -> FloatArray:
    g_n = len(times)
    nb = len(breaks)
    out = np.full((g_n, size, 5), np.nan)
    for g in range(g_n):
        t = times[g]
        if nb == 0 or not (t >= breaks[0]):
            continue
        lo, hi = 0, nb  # the last break <= t
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if breaks[mid] <= t:
                lo = mid
            else:
                hi = mid
        col = 0
        last = -1
        for c in range(cand_start[lo], cand_start[lo + 1]):
            if col >= size:
                break
            s = cand_seg[c]
            p = seg_ped[s]
            if p == last:
                continue
            t0 = seg[0, s]
            t1 = seg[1, s]
            if not (t0 <= t and t <= t1):
                continue
            last = p
            if t == t1:
                px = seg[4, s]
                py = seg[5, s]
            else:
                span = t1 - t0
                a = (t - t0) / span if span > 0 else 0.0
                if a == 0.0:
                    px = seg[2, s]
                    py = seg[3, s]
                else:
                    px = seg[2, s] + a * (seg[4, s] - seg[2, s])
                    py = seg[3, s] + a * (seg[5, s] - seg[3, s])
            out[g, col, 0] = px
            out[g, col, 1] = py
            out[g, col, 2] = seg[6, s]
            out[g, col, 3] = seg[7, s]
            out[g, col, 4] = p
            col += 1
    return out


class ReplayedPeople:
    """Group ``g`` replays ``recording`` from ``window_starts_s[g]`` [s, recording time]:
    at simulation time ``t`` its people are the recording's at ``window_starts_s[g] +
    t``, in the map frame (rotated by ``rotation_rad``, then translated by
    ``translation``). They ignore the walkers (§9.8.3, the ETH scenario). A window that
    runs past the recording's end empties.

    ``size``: the most pedestrians present at once at any recording time from the
    earliest window start on, at most ``max_people``; when more are present, the columns
    hold those of the lowest pedestrian numbers (file order of ped_id).

    ``observe`` runs one compiled kernel (``group.replay_observe``) over the groups,
    reading segment tables built once; :meth:`observe_ids` also gives each column's
    pedestrian number (index into ``recording.ids``, -1 for padding)."""

    def __init__(self, recording: Recording, window_starts_s: Sequence[float], *, rotation_rad: float = 0.0,
                 translation: ArrayLike = (0.0, 0.0), max_people: int | None = None) -> None:
        starts = np.asarray(window_starts_s, dtype=float).reshape(-1)
        if len(starts) == 0 or not np.all(np.isfinite(starts)):
            raise ValueError("window_starts_s: expected one finite start time per group")
        if max_people is not None and int(max_people) < 1:
            raise ValueError(f"max_people: expected an integer >= 1, got {max_people!r}")
        self.recording = recording.transformed(rotation_rad, translation, 0.0) \
            if (rotation_rad or np.any(np.asarray(translation, dtype=float))) else recording
        self.window_starts_s = starts
        self._tables = self.recording.segments()
        breaks, present = self._tables["breaks"], self._tables["max_present"]
        k0 = max(int(np.searchsorted(breaks, starts.min(), side="right")) - 1, 0)
        most = int(present[k0:].max()) if len(present) else 0
        self.size = max(min(most, int(max_people)) if max_people is not None else most, 0)

    def init(self, groups: int) -> TimeState:
        g = _groups(groups)
        if len(self.window_starts_s) not in (1, g):
            raise ValueError(f"groups: {g} groups but {len(self.window_starts_s)} window starts")
        return TimeState(0.0, g)

    def step(self, state: TimeState, t: float, dt: float, walkers_xy: FloatArray, group_size: int) -> TimeState:
        return TimeState(float(t) + float(dt), state.groups)

    def _raw(self, state: TimeState) -> FloatArray:
        starts = self.window_starts_s
        times = starts + state.t if len(starts) == state.groups else np.full(state.groups, starts[0] + state.t)
        s = self._tables
        return replay_observe(times, s["breaks"], s["cand_start"], s["cand_seg"], s["seg"], s["seg_ped"], self.size)

    def observe(self, state: TimeState) -> FloatArray:
        return self._raw(state)[:, :, :4]

    def observe_ids(self, state: TimeState) -> tuple[FloatArray, IntArray]:
        """``observe(state)`` and the ``(G, P)`` pedestrian numbers of its columns."""
        raw = self._raw(state)
        ids = np.where(np.isfinite(raw[:, :, 4]), raw[:, :, 4], -1).astype(np.int64)
        return raw[:, :, :4], ids


# ----------------------------------------------------------------------- reactive people
@dataclass(frozen=True, kw_only=True)
class ReactiveParams:
    """The people of :class:`ReactivePeople`: the social force model [Helbing] with the
    repulsion of §9.4 (``U_0^h exp(-d / R_h)`` of :class:`ForceParams`)."""

    tau_s: float = param(0.5, unit="s", symbol="tau", source="social force model (Helbing & Molnar); chosen",
                         doc="relaxation time towards the desired velocity", gt=0.0, le=100.0)
    force_gain: float = param(1.0, unit="m/s^2", symbol="", source="chosen (|F_h| = 1 at d = 1 m: 1 m/s^2)",
                              doc="acceleration per unit of the (dimensionless) repulsion of §9.4", ge=0.0,
                              le=100.0)
    keep_right: float = param(0.5, unit="", symbol="", source="chosen (like the vortex of §9.5.2)",
                              doc="fraction of the repulsion of someone ahead added to the person's right "
                                  "(breaks the head-on deadlock: people pass on the right)", ge=0.0, le=10.0)
    max_speed_factor: float = param(1.3, unit="", symbol="", source="Helbing & Molnar (v_max = 1.3 v_0)",
                                    doc="speed limit as a multiple of the desired speed", ge=1.0, le=10.0)
    goal_radius: float = param(0.5, unit="m", symbol="", source="chosen",
                               doc="a person this close to their goal leaves", gt=0.0, le=100.0)

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True)
class ReactiveState:
    """``(G, P)`` positions, velocities and presence, and the time ``t`` [s]."""

    x: FloatArray
    y: FloatArray
    vx: FloatArray
    vy: FloatArray
    present: NDArray[np.bool_]
    t: float


def _pair_push(px: FloatArray, py: FloatArray, ex: FloatArray, ey: FloatArray, ox: FloatArray, oy: FloatArray,
               valid: NDArray[np.bool_], u0: float, r: float, keep_right: float) -> tuple[FloatArray, FloatArray]:
    """Sum over the others ``o`` (axis 2, ``valid``) of the repulsion ``(u0/r) exp(-d/r)``
    away from them, plus ``keep_right`` times its magnitude, weighted by how far ahead
    the other is (``max(0, cos)`` to the heading ``e``), to the person's right."""
    dx = px[:, :, None] - ox
    dy = py[:, :, None] - oy
    d = np.hypot(dx, dy)
    ok = valid & (d > 0.0)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        mag = np.where(ok, (u0 / r) * np.exp(-d / r), 0.0)
        inv = np.where(ok, 1.0 / np.where(ok, d, 1.0), 0.0)
    dx, dy = np.where(ok, dx, 0.0), np.where(ok, dy, 0.0)
    ahead = np.maximum(0.0, -(dx * ex[:, :, None] + dy * ey[:, :, None]) * inv)
    side = keep_right * mag * ahead
    fx = (mag * dx * inv).sum(axis=2) + side.sum(axis=2) * ey
    fy = (mag * dy * inv).sum(axis=2) - side.sum(axis=2) * ex
    return fx, fy


def _heading(gx: FloatArray, gy: FloatArray, x: FloatArray,
             y: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The unit vector from ``(x, y)`` to the goals ``(gx, gy)`` (zero at the goal) and the distance."""
    dx, dy = gx[None, :] - x, gy[None, :] - y
    d = np.hypot(dx, dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(d > 0.0, 1.0 / np.where(d > 0.0, d, 1.0), 0.0)
    return dx * inv, dy * inv, d


def reactive_step_reference(x: FloatArray, y: FloatArray, vx: FloatArray, vy: FloatArray,
                            present: NDArray[np.bool_], gx: FloatArray, gy: FloatArray, speeds: FloatArray,
                            wx: FloatArray, wy: FloatArray, tau: float, force_gain: float, keep_right: float,
                            max_speed_factor: float, goal_radius: float, u0: float, r: float,
                            dt: float) -> FloatArray:
    """One step of :class:`ReactivePeople` for ``(G, P)`` people (``present``) and the
    ``(G, W)`` walkers ``wx, wy`` (NaN rows ignored): ``(5, G, P)`` rows ``x, y, vx, vy``
    after the step (who is gone keeps their position, velocity 0) and ``stay`` (1.0 for
    who is still there, 0.0 for who was gone or reached the goal)."""
    groups, size = x.shape
    on = present
    ex, ey, _ = _heading(gx, gy, x, y)
    ax = (speeds * ex - vx) / tau
    ay = (speeds * ey - vy) / tau
    wxx, wyy = wx[:, None, :], wy[:, None, :]
    walker_ok = np.isfinite(wxx) & np.isfinite(wyy)
    hx, hy = _pair_push(x, y, ex, ey, wxx, wyy, np.broadcast_to(walker_ok, (groups, size, wx.shape[1])),
                        u0, r, keep_right)
    others = on[:, None, :] & ~np.eye(size, dtype=bool)[None]
    qx, qy = _pair_push(x, y, ex, ey, x[:, None, :], y[:, None, :], others, u0, r, keep_right)
    ax = ax + force_gain * (hx + qx)
    ay = ay + force_gain * (hy + qy)
    nvx = vx + ax * dt
    nvy = vy + ay * dt
    vmax = max_speed_factor * speeds
    speed = np.hypot(nvx, nvy)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(speed > vmax, vmax / np.where(speed > 0, speed, 1.0), 1.0)
    nvx, nvy = nvx * scale, nvy * scale
    nx, ny = x + nvx * dt, y + nvy * dt
    _, _, dgoal = _heading(gx, gy, nx, ny)
    stay = on & (dgoal > goal_radius)
    return np.stack([np.where(on, nx, x), np.where(on, ny, y), np.where(on, nvx, 0.0), np.where(on, nvy, 0.0),
                     stay.astype(np.float64)])


def _reactive_example() -> tuple[object, ...]:
    """Three groups of 9 people and 3 walkers: people absent from the start, one who
    reaches the goal this step, two at the same spot, one too fast (the speed limit), one
    standing at their goal; walkers close to people, and walker rows of NaN (absent)."""
    rng = np.random.default_rng(11)
    g_n, p_n, w_n = 3, 9, 3
    x = rng.uniform(-3.0, 3.0, (g_n, p_n))
    y = rng.uniform(-3.0, 3.0, (g_n, p_n))
    gx, gy = rng.uniform(-6.0, 6.0, p_n), rng.uniform(-6.0, 6.0, p_n)
    speeds = rng.uniform(0.6, 1.5, p_n)
    speeds[5] = 0.0
    vx, vy = rng.normal(0.0, 1.0, (g_n, p_n)), rng.normal(0.0, 1.0, (g_n, p_n))
    x[:, 1], y[:, 1] = gx[1] - 0.52, gy[1]  # leaves: reaches the goal (radius 0.5) this step
    vx[:, 1], vy[:, 1] = 1.2, 0.0
    x[:, 3], y[:, 3] = x[:, 2], y[:, 2]  # two at one spot (no push between them)
    vx[:, 4], vy[:, 4] = 9.0, -4.0  # over the speed limit
    x[:, 5], y[:, 5] = gx[5], gy[5]  # at the goal, speed 0
    present = np.ones((g_n, p_n), dtype=bool)
    present[0, 6] = present[2, 0] = present[1, 2] = False
    wx = x[:, :w_n] + rng.normal(0.0, 0.4, (g_n, w_n))
    wy = y[:, :w_n] + rng.normal(0.0, 0.4, (g_n, w_n))
    wx[1, 0] = wy[1, 0] = np.nan  # an absent walker
    wx[2, 2] = np.nan
    wx[0, 1], wy[0, 1] = x[0, 7], y[0, 7]  # a walker on a person (d = 0)
    return (x, y, vx, vy, present, gx, gy, speeds, np.ascontiguousarray(wx), np.ascontiguousarray(wy),
            0.5, 1.0, 0.5, 1.3, 0.5, 8.4, 0.3, 0.1)


@kernel("group.reactive_step", reactive_step_reference, example=_reactive_example, parallel=True)
def reactive_step(x: FloatArray, y: FloatArray, vx: FloatArray, vy: FloatArray, present: NDArray[np.bool_],
                  gx: FloatArray, gy: FloatArray, speeds: FloatArray, wx: FloatArray, wy: FloatArray, tau: float,
                  force_gain: float, keep_right: float, max_speed_factor: float, goal_radius: float, u0: float,
                  r: float, dt: float) -> FloatArray:
    g_n, p_n = x.shape
    w_n = wx.shape[1]
    out = np.empty((5, g_n, p_n))
    k0 = u0 / r
    inv_r = 1.0 / r
    for g in prange(g_n):
        ex = np.zeros(p_n)
        ey = np.zeros(p_n)
        fx = np.zeros(p_n)
        fy = np.zeros(p_n)
        side = np.zeros(p_n)
        for i in range(p_n):
            dxg = gx[i] - x[g, i]
            dyg = gy[i] - y[g, i]
            d = math.hypot(dxg, dyg)
            if d > 0.0:
                ex[i] = dxg * (1.0 / d)
                ey[i] = dyg * (1.0 / d)
        for i in range(p_n):
            if not present[g, i]:
                continue
            xi = x[g, i]
            yi = y[g, i]
            exi = ex[i]
            eyi = ey[i]
            for k in range(w_n):  # the walkers push the people (not the other way round)
                ox = wx[g, k]
                oy = wy[g, k]
                if not (math.isfinite(ox) and math.isfinite(oy)):
                    continue
                dx = xi - ox
                dy = yi - oy
                d = math.sqrt(dx * dx + dy * dy)
                if not d > 0.0:
                    continue
                mag = k0 * math.exp(-d * inv_r)
                inv = 1.0 / d
                m = mag * inv
                fx[i] += m * dx
                fy[i] += m * dy
                side[i] += keep_right * mag * max(0.0, -(dx * exi + dy * eyi) * inv)
            for j in range(i + 1, p_n):  # each pair once: the same distance both ways
                if not present[g, j]:
                    continue
                dx = xi - x[g, j]
                dy = yi - y[g, j]
                d = math.sqrt(dx * dx + dy * dy)
                if not d > 0.0:
                    continue
                mag = k0 * math.exp(-d * inv_r)
                inv = 1.0 / d
                m = mag * inv
                fx[i] += m * dx
                fy[i] += m * dy
                fx[j] -= m * dx
                fy[j] -= m * dy
                side[i] += keep_right * mag * max(0.0, -(dx * exi + dy * eyi) * inv)
                side[j] += keep_right * mag * max(0.0, (dx * ex[j] + dy * ey[j]) * inv)
        for i in range(p_n):
            if not present[g, i]:
                out[0, g, i] = x[g, i]
                out[1, g, i] = y[g, i]
                out[2, g, i] = 0.0
                out[3, g, i] = 0.0
                out[4, g, i] = 0.0
                continue
            ax = (speeds[i] * ex[i] - vx[g, i]) / tau + force_gain * (fx[i] + side[i] * ey[i])
            ay = (speeds[i] * ey[i] - vy[g, i]) / tau + force_gain * (fy[i] - side[i] * ex[i])
            nvx = vx[g, i] + ax * dt
            nvy = vy[g, i] + ay * dt
            vmax = max_speed_factor * speeds[i]
            speed = math.hypot(nvx, nvy)
            if speed > vmax:
                scale = vmax / speed
                nvx *= scale
                nvy *= scale
            nx = x[g, i] + nvx * dt
            ny = y[g, i] + nvy * dt
            out[0, g, i] = nx
            out[1, g, i] = ny
            out[2, g, i] = nvx
            out[3, g, i] = nvy
            out[4, g, i] = 1.0 if math.hypot(gx[i] - nx, gy[i] - ny) > goal_radius else 0.0
    return out


class ReactivePeople:
    """People walking from ``starts`` to ``goals`` (``(P, 2)`` [m]) at ``speeds`` (``(P,)``
    [m/s]) who react to the walkers of their own group and to each other: each
    accelerates towards ``speed e_goal`` with the relaxation time ``tau_s`` and is
    pushed by ``force_gain`` times the repulsion ``(U_0^h / R_h) exp(-d / R_h)`` of §9.4
    (``forces``: :class:`ForceParams` ``u0_h``, ``r_h``; ``d`` between centres), plus a
    step to the right for someone ahead (:class:`ReactiveParams`). They start at their
    desired velocity; who reaches the goal (within ``goal_radius``) leaves (NaN). The
    same people for every group; semi-implicit Euler. A step is one compiled kernel
    (``group.reactive_step``, a loop over the groups and the pairs of people; numpy
    reference :func:`reactive_step_reference`)."""

    def __init__(self, starts: ArrayLike, goals: ArrayLike, speeds: ArrayLike, *, forces: ForceParams | None = None,
                 params: ReactiveParams | None = None) -> None:
        s = np.asarray(starts, dtype=float)
        g = np.asarray(goals, dtype=float)
        if s.ndim != 2 or s.shape[1] != 2 or g.shape != s.shape:
            raise ValueError(f"starts, goals: expected two (P, 2) arrays, got {s.shape} and {g.shape}")
        v = np.broadcast_to(np.asarray(speeds, dtype=float), (len(s),)).copy()
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(g)) and np.all(np.isfinite(v)) and np.all(v >= 0)):
            raise ValueError("starts, goals, speeds: expected finite values and speeds >= 0")
        self.starts, self.goals, self.speeds = s, g, v
        self.forces = forces or ForceParams()
        self.params = params or ReactiveParams()
        self.size = len(s)
        self._gx, self._gy = np.ascontiguousarray(g[:, 0]), np.ascontiguousarray(g[:, 1])

    def init(self, groups: int) -> ReactiveState:
        g = _groups(groups)
        x = np.tile(self.starts[:, 0], (g, 1))
        y = np.tile(self.starts[:, 1], (g, 1))
        ex, ey, d = _heading(self._gx, self._gy, x, y)
        return ReactiveState(x, y, self.speeds * ex, self.speeds * ey, d > self.params.goal_radius, 0.0)

    def step(self, state: ReactiveState, t: float, dt: float, walkers_xy: FloatArray,
             group_size: int) -> ReactiveState:
        p, f = self.params, self.forces
        groups = state.x.shape[0]
        w = np.asarray(walkers_xy, dtype=float).reshape(-1, 2)
        if group_size < 0 or len(w) != groups * group_size:
            raise ValueError(f"walkers_xy: expected {groups} x {group_size} rows, got {len(w)}")
        wx = np.ascontiguousarray(w[:, 0]).reshape(groups, group_size)
        wy = np.ascontiguousarray(w[:, 1]).reshape(groups, group_size)
        out = reactive_step(state.x, state.y, state.vx, state.vy, state.present, self._gx, self._gy, self.speeds,
                            wx, wy, float(p.tau_s), float(p.force_gain), float(p.keep_right),
                            float(p.max_speed_factor), float(p.goal_radius), float(f.u0_h), float(f.r_h), float(dt))
        return ReactiveState(out[0], out[1], out[2], out[3], out[4] > 0.5, float(t) + float(dt))

    def observe(self, state: ReactiveState) -> FloatArray:
        out = np.empty(state.x.shape + (4,))
        out[..., 0], out[..., 1], out[..., 2], out[..., 3] = state.x, state.y, state.vx, state.vy
        out[~state.present] = np.nan
        return out

__all__ = ["ANNOTATION_INTERVAL_S", "ENCOUNTER_M", "PERSON_RADIUS_M", "FORMATS", "MAX_GAP_S", "SCRIPTED_KINDS", "Crowd",
           "ForceParams", "PedestrianFileError", "ReactiveParams", "ReactivePeople", "ReactiveState", "Recording",
           "ReplayedPeople", "ScriptedPeople", "ScriptedPerson", "TimeState", "load_recording",
           "reactive_step_reference", "replay_observe_reference"]
