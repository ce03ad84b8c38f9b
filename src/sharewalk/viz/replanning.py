"""Figures and animation of single-walker runs that re-plan around predicted people
(thesis §3.3, experiment ``reactive-replanning``).

A run of :func:`~sharewalk.sim.simulate_walkers` with a crowd and a re-planner holds the
people in ``result.info["people"]`` (``(T, 1, P)`` arrays ``x``, ``y``, ``vx``, ``vy`` and
``radius_m``) and the re-planner's events in ``result.info["replan_events"]`` (``t``,
``kind`` "replan"/"wait", ``polygon``, ``predicted`` and, for a re-plan, ``path``). Drawn
here:

* :func:`plot_replanning_window`: one panel per mode of the same window: the original
  path (dashed), the re-planned paths, the walker's footprint-centre trajectory, the
  people's tracks and, at the first re-plan (else the first wait), the people then, their
  predicted positions and the obstacle polygon made of them;
* :func:`plot_collision_rates`: grouped bars of the share of windows with a contact per
  strategy and mode;
* :func:`animate_replanning`: an MP4 (``imageio-ffmpeg``) or GIF (Pillow) of one run,
  with the path in force, the people, and the latest prediction and obstacle.

Colours and the MP4 writer are those of :mod:`sharewalk.viz.group`; figures are built
without pyplot (:func:`~sharewalk.viz.plots.subplots`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon

from ..geometry.path import Path
from ..models.walkers import initial_state
from ..sim.result import Result
from .group import (
    ANIMATION_DPI,
    ANIMATION_SIZE,
    MAX_FRAMES,
    PERSON_ARROW_S,
    PERSON_COLOUR,
    PERSON_TRAIL_S,
    _mp4_writer,
    write_frames,
)
from .plots import USER_COLOUR, subplots

ORIGINAL_COLOUR = "0.35"
REPLAN_COLOUR = "tab:green"
PREDICTED_COLOUR = "tab:purple"
OBSTACLE_COLOUR = "tab:orange"
MODE_COLOURS = {"off": "0.55", "constant_velocity": "tab:blue", "social_force": "tab:green"}
MODE_LABELS = {"off": "re-planning off", "constant_velocity": "constant velocity", "social_force": "social force"}


def footprint_track(result: Result, geometry: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(T,)`` footprint-centre positions [m] of walker 0 (NaN once it stopped)."""
    log = result.log
    act = np.asarray(log["active"][:, 0]) > 0.5
    x, y = geometry.footprint_centre(initial_state(np.column_stack([log["x"][:, 0], log["y"][:, 0],
                                                                   log["theta"][:, 0]])))
    return np.where(act, x, np.nan), np.where(act, y, np.nan)


def _people(result: Result) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float] | None:
    people = result.info.get("people")
    if not people or np.asarray(people["x"]).size == 0:
        return None
    px, py, pvx, pvy = (np.asarray(people[k])[:, 0] for k in ("x", "y", "vx", "vy"))
    return px, py, pvx, pvy, float(people.get("radius_m", 0.25))


def _times(result: Result) -> np.ndarray:
    return np.asarray(result.log["t"][:, 0], dtype=float)


def _row(t: np.ndarray, instant: float) -> int:
    return int(min(np.searchsorted(t, instant), len(t) - 1))


def _shown_event(result: Result) -> dict[str, Any] | None:
    events = result.info.get("replan_events") or []
    replans = [e for e in events if e["kind"] == "replan"]
    return replans[0] if replans else (events[0] if events else None)


def _draw_event(ax, event: dict[str, Any], people: Any, t: np.ndarray) -> None:
    """The obstacle polygon, the predicted people and the people at ``event``'s time."""
    poly = np.asarray(event["polygon"], dtype=float)
    if len(poly) >= 3:
        ax.add_patch(Polygon(poly, closed=True, fc=OBSTACLE_COLOUR, ec=OBSTACLE_COLOUR, alpha=0.25, lw=1.0,
                             zorder=2))
    pred = np.asarray(event["predicted"], dtype=float)
    for j in range(pred.shape[0]):
        ax.plot(pred[j, :, 0], pred[j, :, 1], ".-", color=PREDICTED_COLOUR, ms=3, lw=0.8, zorder=5)
    if people is not None:
        px, py, _, _, pr = people
        r = min(_row(t, event["t"]), len(px) - 1)
        for j in range(px.shape[1]):
            if math.isfinite(px[r, j]) and math.isfinite(py[r, j]):
                ax.add_patch(Circle((px[r, j], py[r, j]), pr, fc=PERSON_COLOUR, ec="k", alpha=0.45, lw=0.6,
                                    zorder=4))


def _view(ax, xs: Sequence[np.ndarray], ys: Sequence[np.ndarray], margin: float = 2.0) -> None:
    x = np.concatenate([np.ravel(a) for a in xs])
    y = np.concatenate([np.ravel(a) for a in ys])
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    if len(x):
        ax.set_xlim(x.min() - margin, x.max() + margin)
        ax.set_ylim(y.min() - margin, y.max() + margin)


def plot_replanning_window(results: dict[str, Result], original: Path, *, geometry: Any,
                           title: str | None = None, people_range: float = 6.0) -> Figure:
    """One panel per run of ``results`` (mode -> run of the same window): the original
    path, the re-planned paths, the walker's trajectory, the tracks of the people that
    came within ``people_range`` [m] of the original path and the first re-plan's
    prediction and obstacle (module docstring)."""
    n = len(results)
    fig, axes = subplots(1, n, figsize=(4.6 * n, 5.2), squeeze=False, sharex=True, sharey=True)
    line = original.polyline()
    for ax, (mode, r) in zip(axes[0], results.items(), strict=True):
        t = _times(r)
        ax.plot(line[:, 0], line[:, 1], "--", color=ORIGINAL_COLOUR, lw=1.2, zorder=3)
        events = r.info.get("replan_events") or []
        for e in events:
            if e["kind"] == "replan":
                pl = e["path"].polyline()
                ax.plot(pl[:, 0], pl[:, 1], "-", color=REPLAN_COLOUR, lw=0.9, alpha=0.7, zorder=3)
        fx, fy = footprint_track(r, geometry)
        ax.plot(fx, fy, "-", color=USER_COLOUR, lw=1.8, zorder=6)
        people = _people(r)
        if people is not None:
            px, py = people[0], people[1]
            rows = min(len(px), len(t))
            for j in range(px.shape[1]):
                x, y = px[:rows, j], py[:rows, j]
                ok = np.isfinite(x) & np.isfinite(y)
                if not ok.any():
                    continue
                near = np.min(np.hypot(x[ok, None] - line[None, ::4, 0], y[ok, None] - line[None, ::4, 1]))
                if near < people_range:
                    ax.plot(x, y, "-", color=PERSON_COLOUR, lw=0.6, alpha=0.45, zorder=2)
        shown = _shown_event(r)
        if shown is not None:
            _draw_event(ax, shown, people, t)
        m = r.metrics
        ax.set_title(f"{MODE_LABELS.get(mode, mode)}: {m.get('replans', 0)} re-plans, {m.get('waits', 0)} waits,\n"
                     f"{m['pedestrian_collisions']} contact pairs, min distance "
                     f"{m['min_pedestrian_distance_m'] or float('nan'):.2f} m", fontsize=8)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m]")
        ax.grid(alpha=0.25)
    axes[0, 0].set_ylabel("y [m]")
    centre = 0.5 * (line.min(axis=0) + line.max(axis=0))
    half = 0.5 * float(np.max(line.max(axis=0) - line.min(axis=0))) + people_range / 2
    axes[0, 0].set_xlim(centre[0] - half, centre[0] + half)
    axes[0, 0].set_ylim(centre[1] - half, centre[1] + half)
    handles = [Line2D([], [], color=ORIGINAL_COLOUR, ls="--", label="original path"),
               Line2D([], [], color=REPLAN_COLOUR, label="re-planned paths"),
               Line2D([], [], color=USER_COLOUR, lw=1.8, label="walker (footprint centre)"),
               Line2D([], [], color=PERSON_COLOUR, marker="o", alpha=0.6, lw=0.6,
                      label="people: tracks, and at the first re-plan"),
               Line2D([], [], color=PREDICTED_COLOUR, marker=".", label="predicted people"),
               Patch(color=OBSTACLE_COLOUR, alpha=0.3, label="obstacle of the prediction")]
    fig.legend(handles=handles, fontsize=7, loc="lower center", ncol=6, framealpha=0.85)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0.0, 0.08, 1.0, 0.95))
    return fig


def plot_collision_rates(rates: dict[str, dict[str, float]], *, title: str | None = None) -> Figure:
    """Grouped bars: per strategy (``rates[strategy][mode]``, a share in [0, 1]) the share
    of windows with a pedestrian contact in each mode."""
    strategies = list(rates)
    modes = list(dict.fromkeys(m for r in rates.values() for m in r))
    fig, ax = subplots(figsize=(max(6.0, 1.5 * len(strategies) + 2.0), 4.0))
    width = 0.8 / max(len(modes), 1)
    x = np.arange(len(strategies))
    for k, mode in enumerate(modes):
        values = [100.0 * rates[s].get(mode, np.nan) for s in strategies]
        bars = ax.bar(x + (k - (len(modes) - 1) / 2) * width, values, width, label=MODE_LABELS.get(mode, mode),
                      color=MODE_COLOURS.get(mode, f"C{k}"))
        ax.bar_label(bars, fmt="%.0f", fontsize=7)
    ax.set_xticks(x, [s.replace("_", " ") for s in strategies], fontsize=8)
    ax.set_ylabel("windows with a contact [%]")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def _path_at(result: Result, original: Path, instant: float) -> Path:
    """The path in force at ``instant`` [s]: the last re-plan's before it, else the original."""
    current = original
    for e in result.info.get("replan_events") or []:
        if e["kind"] == "replan" and e["t"] <= instant:
            current = e["path"]
    return current


def animate_replanning(result: Result, path: str | FsPath, original: Path, *, geometry: Any, fps: int = 20,
                       speed: float = 4.0, max_frames: int = MAX_FRAMES, dpi: int = ANIMATION_DPI,
                       title: str | None = None, writer: str | None = None) -> FsPath:
    """Write an animation of one re-planning run: the original path (dashed), the path in
    force, the walker's footprint disc and trail, the people with their trails and
    velocity arrows, and the latest check's predicted people and obstacle. ``speed``
    simulated seconds per second of video, at most ``max_frames`` frames; MP4 when
    ``imageio_ffmpeg`` imports, else a GIF (``writer="gif"`` forces it), the suffix of
    ``path`` set accordingly. Returns the file written."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    path = FsPath(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_mp4 = None if writer == "gif" else _mp4_writer()
    out = path.with_suffix(".mp4" if write_mp4 is not None else ".gif")
    t = _times(result)
    act = np.asarray(result.log["active"][:, 0]) > 0.5
    on = np.flatnonzero(act)
    t_end = float(t[on[-1]]) if len(on) else float(t[-1])
    step = max(speed / fps, (t_end - t[0]) / max(max_frames - 1, 1))
    rows = np.unique([_row(t, s) for s in np.arange(t[0], t_end + 1e-9, step)])
    fx, fy = footprint_track(result, geometry)
    events = sorted(result.info.get("replan_events") or [], key=lambda e: e["t"])
    line = original.polyline()

    fig = Figure(figsize=ANIMATION_SIZE, dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.plot(line[:, 0], line[:, 1], "--", color=ORIGINAL_COLOUR, lw=1.0)
    ax.set_aspect("equal", adjustable="box")
    _view(ax, [line[:, 0], fx], [line[:, 1], fy], margin=3.0)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title, fontsize=9)
    handles = [Line2D([], [], color=ORIGINAL_COLOUR, ls="--", label="original path"),
               Line2D([], [], color=REPLAN_COLOUR, label="path in force"),
               Line2D([], [], color=USER_COLOUR, marker="o", ls="none", label="walker"),
               Line2D([], [], color=PERSON_COLOUR, marker="o", ls="none", label="people"),
               Line2D([], [], color=PREDICTED_COLOUR, marker=".", label="predicted"),
               Patch(color=OBSTACLE_COLOUR, alpha=0.3, label="obstacle")]
    ax.legend(handles=handles, fontsize=6, loc="lower right", ncol=3, framealpha=0.8)
    fig.tight_layout()
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)

    current, = ax.plot([], [], "-", color=REPLAN_COLOUR, lw=1.2, zorder=3, animated=True)
    disc = ax.add_patch(Circle((0.0, 0.0), geometry.footprint_radius, fc=USER_COLOUR, ec="k", alpha=0.6, zorder=6,
                               animated=True))
    trail, = ax.plot([], [], "-", color=USER_COLOUR, lw=1.0, zorder=5, animated=True)
    obstacle = ax.add_patch(Polygon(np.zeros((3, 2)), closed=True, fc=OBSTACLE_COLOUR, ec=OBSTACLE_COLOUR,
                                    alpha=0.25, zorder=2, animated=True))
    predicted, = ax.plot([], [], ".", color=PREDICTED_COLOUR, ms=3, zorder=5, animated=True)
    clock = ax.text(0.01, 0.98, "", transform=ax.transAxes, va="top", fontsize=9, animated=True)
    moving: list[Any] = [obstacle, current, trail, disc, predicted, clock]
    people = _people(result)
    if people is not None:
        px, py, pvx, pvy, pr = people
        m = px.shape[1]
        trail_rows = max(1, int(round(PERSON_TRAIL_S / max(float(t[1] - t[0]) if len(t) > 1 else 1.0, 1e-9))))
        p_discs = [ax.add_patch(Circle((0.0, 0.0), pr, fc=PERSON_COLOUR, ec="k", alpha=0.55, zorder=4,
                                       animated=True)) for _ in range(m)]
        p_trails = [ax.plot([], [], "-", lw=0.7, color=PERSON_COLOUR, alpha=0.5, zorder=2, animated=True)[0]
                    for _ in range(m)]
        p_arrows = ax.quiver(np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), color=PERSON_COLOUR, angles="xy",
                             scale_units="xy", scale=1.0, width=0.003, zorder=8, animated=True)
        moving = [*p_trails, *p_discs, p_arrows, *moving]

    def frames():
        shown_path: Path | None = None
        for r in rows:
            now = float(t[r])
            here_path = _path_at(result, original, now)
            if here_path is not shown_path:
                pl = here_path.polyline()
                current.set_data(pl[:, 0], pl[:, 1])
                shown_path = here_path
            last = [e for e in events if e["t"] <= now]
            fresh = bool(last) and now - last[-1]["t"] <= 2.0
            obstacle.set_visible(fresh)
            predicted.set_visible(fresh)
            if fresh:
                obstacle.set_xy(np.asarray(last[-1]["polygon"], dtype=float))
                pred = np.asarray(last[-1]["predicted"], dtype=float).reshape(-1, 2)
                predicted.set_data(pred[:, 0], pred[:, 1])
            disc.set_visible(bool(act[r]))
            if act[r]:
                disc.center = (float(fx[r]), float(fy[r]))
            trail.set_data(fx[: r + 1], fy[: r + 1])
            if people is not None:
                rr = min(r, len(px) - 1)
                x, y = px[rr], py[rr]
                here = np.isfinite(x) & np.isfinite(y)
                lo = max(0, rr - trail_rows)
                for j in range(m):
                    p_discs[j].set_visible(bool(here[j]))
                    if here[j]:
                        p_discs[j].center = (float(x[j]), float(y[j]))
                    p_trails[j].set_data(px[lo:rr + 1, j], py[lo:rr + 1, j])
                p_arrows.set_offsets(np.column_stack([np.where(here, x, 0.0), np.where(here, y, 0.0)]))
                p_arrows.set_UVC(np.where(here, PERSON_ARROW_S * np.nan_to_num(pvx[rr]), 0.0),
                                 np.where(here, PERSON_ARROW_S * np.nan_to_num(pvy[rr]), 0.0))
            clock.set_text(f"t = {now:5.1f} s")
            canvas.restore_region(background)
            for artist in moving:
                ax.draw_artist(artist)
            yield np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    return write_frames(out, frames(), canvas.get_width_height(), fps, write_mp4)
