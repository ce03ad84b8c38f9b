"""The standard ETH/UCY evaluation of a pedestrian predictor: windows, ADE and FDE.

The protocol (Pellegrini et al. 2009; Alahi et al. 2016; Gupta et al. 2018):
observe ``obs_steps = 8`` annotations (3.2 s at 0.4 s), predict the next
``pred_steps = 12`` (4.8 s).

Windows
    A window is ``obs_steps + pred_steps`` consecutive annotations of one pedestrian
    (the *target*), each spaced ``interval`` (0.4 s) within ``spacing_tol`` (0.05 s):
    only pedestrians present at all 20 instants are evaluated. Windows start at every
    ``stride``-th annotation of a pedestrian's track (default 1: every annotation, the
    usual overlapping windows), counted from the track's first annotation. The time of
    an annotation is ``frame / frame_rate``; the grids of two people need not coincide
    (ETH's frames advance by 6 at 15 fps but continue at offsets of 3 or 5 mod 6 after
    gaps), so the windows are defined on each pedestrian's own annotations.
Scenes and neighbours
    Targets whose 20 annotation times are the same (to 1 us) form one *scene*,
    predicted in one call. Every other pedestrian with an annotation within
    ``match_tol`` (0.2 s) of at least one of the scene's observed instants is a
    *neighbour*: their observed history (the nearest annotation within ``match_tol`` of
    each instant, the earlier on a tie; NaN rows where there is none) goes into the same
    batch, so that a social-force predictor sees them, but they are not scored.
Errors
    ADE = mean over the targets and the predicted steps of the Euclidean error [m];
    FDE = mean over the targets of the error at the last predicted step [m].

The input is plain arrays (the annotation time, pedestrian id and position of every
row) or any object with the :class:`Tracks` arrays (as
:class:`sharewalk.group.people.Recording`: this module does not import it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .base import FloatArray, Predictor, SceneContext

IntArray = NDArray[np.int64]

#: Observed annotations of the standard protocol (3.2 s).
OBS_STEPS = 8
#: Predicted annotations of the standard protocol (4.8 s).
PRED_STEPS = 12
#: Annotation interval of ETH/UCY [s].
INTERVAL_S = 0.4
#: Two consecutive annotations of a window are ``INTERVAL_S`` apart within this [s].
SPACING_TOL_S = 0.05
#: A neighbour's annotation matches an instant within this [s] (half an interval).
MATCH_TOL_S = 0.2


class Tracks(Protocol):
    """Pedestrian tracks in flat arrays: pedestrian ``i`` (id ``ids[i]``) has the rows
    ``offsets[i] ... offsets[i + 1] - 1`` of ``t`` (M,) [s] and ``xy`` (M, 2) [m]."""

    @property
    def ids(self) -> NDArray[np.integer]: ...

    @property
    def offsets(self) -> NDArray[np.integer]: ...

    @property
    def t(self) -> FloatArray: ...

    @property
    def xy(self) -> FloatArray: ...


@dataclass(frozen=True, eq=False)
class Scene:
    """One prediction call of the evaluation.

    Attributes
    ----------
    times : (obs_steps + pred_steps,) array
        The targets' annotation times [s].
    person_ids : (N,) array
        The pedestrian of each history row: the targets first, then the neighbours.
    history : (N, obs_steps, 2) array
        Observed positions [m] (NaN where a neighbour has no annotation).
    truth : (T, pred_steps, 2) array
        The targets' (rows ``0 ... T - 1``) annotated future positions [m].
    """

    times: FloatArray
    person_ids: IntArray
    history: FloatArray
    truth: FloatArray

    @property
    def targets(self) -> int:
        return self.truth.shape[0]


@dataclass(frozen=True, eq=False)
class Windows:
    """The scenes of a recording under the protocol, with its settings."""

    scenes: tuple[Scene, ...]
    obs_steps: int
    pred_steps: int
    interval: float
    stride: int

    @property
    def windows(self) -> int:
        """Evaluated pedestrian-windows (targets over all scenes)."""
        return sum(s.targets for s in self.scenes)

    @property
    def people(self) -> int:
        """Distinct pedestrians evaluated at least once."""
        if not self.scenes:
            return 0
        return int(np.unique(np.concatenate([s.person_ids[: s.targets] for s in self.scenes])).size)

    @property
    def neighbours(self) -> float:
        """Mean number of neighbours (not scored) per scene."""
        if not self.scenes:
            return 0.0
        return float(np.mean([s.person_ids.size - s.targets for s in self.scenes]))


@dataclass(frozen=True, eq=False)
class Scores:
    """ADE/FDE of a predictor over :class:`Windows`.

    ``ade``/``fde`` [m] (NaN if there is no window); ``per_window_ade``/``per_window_fde``
    (W,) in the order of the scenes and their targets."""

    ade: float
    fde: float
    windows: int
    people: int
    scenes: int
    per_window_ade: FloatArray
    per_window_fde: FloatArray


def rows_of(tracks: Tracks) -> tuple[FloatArray, IntArray, FloatArray]:
    """``(t, person, xy)`` of every row of ``tracks``: the per-row pedestrian id."""
    ids = np.asarray(tracks.ids, dtype=np.int64)
    counts = np.diff(np.asarray(tracks.offsets, dtype=np.int64))
    return np.asarray(tracks.t, dtype=float), np.repeat(ids, counts), np.asarray(tracks.xy, dtype=float)


def windows_from_tracks(tracks: Tracks, **kwargs: float) -> Windows:
    """:func:`make_windows` on the arrays of ``tracks`` (a ``Recording``, say)."""
    t, person, xy = rows_of(tracks)
    return make_windows(t, person, xy, **kwargs)  # type: ignore[arg-type]


def make_windows(t: ArrayLike, person: ArrayLike, xy: ArrayLike, *, obs_steps: int = OBS_STEPS,
                 pred_steps: int = PRED_STEPS, interval: float = INTERVAL_S, spacing_tol: float = SPACING_TOL_S,
                 match_tol: float = MATCH_TOL_S, stride: int = 1) -> Windows:
    """The scenes of the protocol (module docstring) over annotation rows in any order.

    Parameters
    ----------
    t : (M,) array
        Annotation times [s].
    person : (M,) array
        Pedestrian id of each row (integers); no two rows of one pedestrian at one time.
    xy : (M, 2) array
        Positions [m].
    obs_steps, pred_steps : int
        Observed and predicted annotations of a window (8 and 12).
    interval, spacing_tol : float
        Consecutive annotations of a window are ``interval`` apart within ``spacing_tol`` [s].
    match_tol : float
        A neighbour's annotation matches an instant within this [s].
    stride : int
        A window starts at every ``stride``-th annotation of a track.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    person = np.asarray(person).reshape(-1)
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if not (t.size == person.size == xy.shape[0]):
        raise ValueError(f"t, person, xy: expected as many rows, got {t.size}, {person.size}, {xy.shape[0]}")
    if not (np.isfinite(t).all() and np.isfinite(xy).all()):
        raise ValueError("t, xy: expected finite values")
    for name, value, low in (("obs_steps", obs_steps, 1), ("pred_steps", pred_steps, 1), ("stride", stride, 1)):
        if isinstance(value, bool) or int(value) != value or value < low:
            raise ValueError(f"{name}: expected an integer >= {low}, got {value!r}")
    length = obs_steps + pred_steps
    empty = Windows((), obs_steps, pred_steps, interval, stride)
    if t.size < length:
        return empty
    uniq, pidx = np.unique(person, return_inverse=True)
    order = np.lexsort((t, pidx))
    t, pidx, xy = t[order], pidx[order], xy[order]
    if np.any((pidx[1:] == pidx[:-1]) & (t[1:] == t[:-1])):
        raise ValueError("t, person: two rows of one pedestrian at the same time")
    first = np.searchsorted(pidx, np.arange(uniq.size))             # each pedestrian's first row
    last = np.searchsorted(pidx, np.arange(uniq.size), side="right") - 1
    ok = np.zeros(t.size, dtype=bool)
    ok[:-1] = (pidx[1:] == pidx[:-1]) & (np.abs(t[1:] - t[:-1] - interval) <= spacing_tol)
    c = np.concatenate([[0], np.cumsum(ok)])
    n_start = t.size - length + 1
    good = (c[length - 1: length - 1 + n_start] - c[:n_start]) == length - 1
    good &= (np.arange(n_start) - first[pidx[:n_start]]) % stride == 0
    starts = np.flatnonzero(good)
    if starts.size == 0:
        return empty
    rows = starts[:, None] + np.arange(length)[None, :]
    times = t[rows]
    keys = np.round(times * 1e6).astype(np.int64)
    _, scene_of = np.unique(keys, axis=0, return_inverse=True)
    scene_of = scene_of.reshape(-1)
    by_scene = np.argsort(scene_of, kind="stable")
    bounds = np.flatnonzero(np.diff(scene_of[by_scene])) + 1
    t0 = t.min()
    span = t.max() - t0 + 10.0 * (1.0 + match_tol)
    key = pidx * span + (t - t0)                                     # sorted: pedestrian, then time
    t_first, t_last = t[first], t[last]
    scenes = []
    for group in np.split(by_scene, bounds):
        target_rows = rows[group]
        inst = times[group[0], :obs_steps]
        target_p = pidx[target_rows[:, 0]]
        near = (t_first <= inst[-1] + match_tol) & (t_last >= inst[0] - match_tol)
        near[target_p] = False
        others = np.flatnonzero(near)
        hist_t = np.full((others.size, obs_steps, 2), np.nan)
        if others.size:
            q = others[:, None] * span + (inst[None, :] - t0)        # (n, obs) query keys
            hi = np.searchsorted(key, q)
            lo = hi - 1
            hi_c, lo_c = np.minimum(hi, t.size - 1), np.maximum(lo, 0)
            d_hi = np.where((hi < t.size) & (pidx[hi_c] == others[:, None]), np.abs(t[hi_c] - inst), np.inf)
            d_lo = np.where((lo >= 0) & (pidx[lo_c] == others[:, None]), np.abs(t[lo_c] - inst), np.inf)
            pick = np.where(d_lo <= d_hi, lo_c, hi_c)
            dist = np.minimum(d_lo, d_hi)
            hit = dist <= match_tol + 1e-9
            hist_t[hit] = xy[pick[hit]]
            seen = hit.any(axis=1)
            others, hist_t = others[seen], hist_t[seen]
        history = np.concatenate([xy[target_rows[:, :obs_steps]], hist_t], axis=0)
        ids = uniq[np.concatenate([target_p, others])].astype(np.int64)
        scenes.append(Scene(times=times[group[0]].copy(), person_ids=ids, history=history,
                            truth=xy[target_rows[:, obs_steps:]]))
    return Windows(tuple(scenes), obs_steps, pred_steps, interval, stride)


def evaluate(predictor: Predictor, windows: Windows, *, context: SceneContext | None = None) -> Scores:
    """ADE and FDE [m] of ``predictor`` over the scenes of ``windows``.

    Each scene is one ``predictor.predict(history, pred_steps, interval, context=context)``
    call (``context``, e.g. the walls of the scene, is the same for every scene; its
    ``goals``, if any, must be None: the rows change from scene to scene)."""
    if context is not None and context.goals is not None:
        raise ValueError("context.goals: expected None (the people change from scene to scene)")
    ade, fde = [], []
    for scene in windows.scenes:
        pred = predictor.predict(scene.history, windows.pred_steps, windows.interval, context=context)
        err = np.sqrt(((pred[: scene.targets] - scene.truth) ** 2).sum(axis=2))
        ade.append(err.mean(axis=1))
        fde.append(err[:, -1])
    a = np.concatenate(ade) if ade else np.zeros(0)
    f = np.concatenate(fde) if fde else np.zeros(0)
    return Scores(ade=float(a.mean()) if a.size else float("nan"), fde=float(f.mean()) if f.size else float("nan"),
                  windows=int(a.size), people=windows.people, scenes=len(windows.scenes),
                  per_window_ade=a, per_window_fde=f)
