"""Trajectory and error figures of one or several results (side by side)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from ..sim.result import Result


def subplots(*grid: int, figsize: tuple[float, float], **kw: Any) -> tuple[Figure, Any]:
    """A figure and its axes without pyplot: no global figure registry and no backend
    switch (``matplotlib.use``), so figures display inline in Jupyter and nothing leaks."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*grid, **kw)


USER_COLOUR = "tab:blue"
ROBOT_COLOUR = "tab:red"


def _labelled(results: Result | Sequence[Result], labels: Sequence[str] | None):
    rs = [results] if isinstance(results, Result) else list(results)
    if labels is None:
        labels = [r.info.get("strategy", f"run {i}") for i, r in enumerate(rs)]
    return rs, list(labels)


def plot_trajectory(results: Result | Sequence[Result], labels: Sequence[str] | None = None,
                    walkers: int = 5) -> Figure:
    """Path, obstacles and trajectories coloured by who holds the authority (blue: the
    user, red: the robot), one panel per result."""
    rs, labels = _labelled(results, labels)
    fig, axes = subplots(1, len(rs), figsize=(6.0 * len(rs), 5.0), squeeze=False)
    for ax, r, label in zip(axes[0], rs, labels, strict=False):
        pl = r.path.polyline()
        ax.plot(pl[:, 0], pl[:, 1], "k--", lw=1.0, label="path")
        if r.path.waypoints is not None:
            ax.plot(r.path.waypoints[:, 0], r.path.waypoints[:, 1], "ko", ms=3)
        if r.world is not None:
            for poly in r.world.polygons:
                xs, ys = poly.exterior.xy
                ax.fill(xs, ys, color="0.6", alpha=0.8, lw=0)
        for i in range(min(r.batch, walkers)):
            w = r.walker(i)
            if len(w["x"]) < 2:
                continue
            pts = np.column_stack([w["x"], w["y"]])
            segs = np.stack([pts[:-1], pts[1:]], axis=1)
            colours = np.where(w["authority"][:-1, None] > 0, np.array([[0.84, 0.15, 0.16]]),
                               np.array([[0.12, 0.47, 0.71]]))
            ax.add_collection(LineCollection(segs, colors=colours, lw=1.6))
            ax.plot(w["x"][0], w["y"][0], "g^", ms=7)
            _mark_device_events(ax, w, first=i == 0)
            if r.per_walker[i]["collisions"]:
                ax.plot(w["x"][-1], w["y"][-1], "rX", ms=10, label="collision" if i == 0 else None)
        ax.plot([], [], color=USER_COLOUR, lw=2, label="user in control")
        ax.plot([], [], color=ROBOT_COLOUR, lw=2, label="robot in control")
        m = r.metrics
        ax.set_title(f"{label}: mean |l| = {m['mean_abs_lateral_error_m']:.3f} m, "
                     f"robot {100 * m['robot_authority_fraction']:.0f}%", fontsize=10)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.autoscale_view()
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def _onsets(values: np.ndarray) -> np.ndarray:
    """Indices where a device command switches on (or changes side)."""
    prev = np.concatenate([[0.0], values[:-1]])
    return np.flatnonzero((values != 0) & (values != prev))


def _mark_device_events(ax, w: dict, first: bool) -> None:
    """Brake onsets as triangles pointing to the blocked side, bracelet onsets as dots."""
    if "act.brake" in w:
        for side, marker, label in ((1.0, "<", "brake: left wheel"), (-1.0, ">", "brake: right wheel")):
            idx = [i for i in _onsets(w["act.brake"]) if w["act.brake"][i] == side]
            ax.plot(w["x"][idx], w["y"][idx], marker, color="black", ms=6, ls="none",
                    label=label if first and idx else None)
    if "act.bracelet" in w:
        idx = _onsets(w["act.bracelet"])
        colours = np.where(w["act.bracelet"][idx] > 0, "tab:orange", "tab:purple")
        ax.scatter(w["x"][idx], w["y"][idx], s=18, c=list(colours), zorder=3,
                   label="bracelet cue (orange: left, purple: right)" if first and len(idx) else None)


def plot_errors(results: Result | Sequence[Result], labels: Sequence[str] | None = None,
                walker: int = 0) -> Figure:
    """``e_theta`` [deg] and ``l_y`` [m] against time, with the strategy's thresholds
    (hysteresis ``theta_q1``, ``theta_q2``...) drawn as horizontal lines."""
    rs, labels = _labelled(results, labels)
    fig, axes = subplots(2, len(rs), figsize=(6.0 * len(rs), 5.5), squeeze=False, sharex="col")
    for col, (r, label) in enumerate(zip(rs, labels, strict=False)):
        w = r.walker(walker)
        t = w["t"]
        e = w.get("ctrl.e_theta", w["e_theta"])
        ly = w.get("ctrl.l_y", w["l_y"])
        ax = axes[0, col]
        ax.plot(t, np.degrees(e), color="k", lw=1.0, label="e_theta")
        # device commands scaled for visibility, as in Figs 5.12, 5.14 and 5.16
        top = max(10.0, float(np.degrees(np.max(np.abs(e)))) if len(e) else 10.0)
        if "act.brake" in w:
            ax.step(t, 0.9 * top * w["act.brake"], where="post", color="tab:blue", lw=0.9, label="brake (scaled)")
        if "act.bracelet" in w:
            ax.step(t, 0.7 * top * w["act.bracelet"], where="post", color="tab:green", lw=0.9,
                    label="bracelet (scaled)")
        for key, frac, colour in (("ctrl.q", 0.5, "tab:orange"), ("ctrl.p", 0.35, "tab:cyan")):
            if key in w and "act.brake" not in w:  # the hybrid variables of Fig 6.7, scaled
                ax.step(t, frac * top * w[key], where="post", color=colour, lw=0.9,
                        label=f"{key[5:]} (scaled)")
        robot = w["authority"] > 0
        if robot.any():
            ax.fill_between(t, 0, 1, where=robot, transform=ax.get_xaxis_transform(),
                            color=ROBOT_COLOUR, alpha=0.12, lw=0, label="robot in control")
        for name, value in r.info.get("thresholds", {}).items():
            for sign in (1, -1):
                ax.axhline(sign * np.degrees(value), ls=":", lw=1.0, color="tab:purple")
            ax.text(t[0] if len(t) else 0, np.degrees(value), f" {name}", color="tab:purple",
                    fontsize=8, va="bottom")
        ax.set_ylabel("e_theta [deg]")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
        ax = axes[1, col]
        ax.plot(t, ly, color="tab:green", lw=1.0, label="l_y (dynamic frame)")
        ax.plot(t, w["l_y"], color="0.5", lw=0.8, ls="--", label="l (closest point)")
        ax.set_ylabel("l_y [m]")
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def plot_wheel_speeds(results: Result | Sequence[Result], labels: Sequence[str] | None = None,
                      walker: int = 0, last: float | None = None) -> Figure:
    """Right and left rear wheel speeds [rad/s] (Fig 6.8): commanded (thick) and measured
    by the encoders (dash-dotted), robot-in-control windows shaded, ``p`` and ``q``
    scaled. ``last``: show only the last seconds, as the thesis does (30 s)."""
    rs, labels = _labelled(results, labels)
    fig, axes = subplots(2, len(rs), figsize=(6.0 * len(rs), 5.5), squeeze=False, sharex="col")
    for col, (r, label) in enumerate(zip(rs, labels, strict=False)):
        w = r.walker(walker)
        t = w["t"]
        keep = np.ones(len(t), dtype=bool) if last is None or not len(t) else t >= t[-1] - last
        robot = (w["authority"] > 0)[keep]
        for row, side in enumerate(("right", "left")):
            ax = axes[row, col]
            tt = t[keep]
            if f"enc_{side}" in w:
                ax.plot(tt, w[f"enc_{side}"][keep], color="0.4", lw=0.8, ls="-.", label="measured")
            if f"ref_{side}" in w:
                ref = np.where(robot, w[f"ref_{side}"][keep], np.nan)
                ax.plot(tt, ref, color=ROBOT_COLOUR, lw=2.2, label="commanded")
            top = float(np.nanmax(np.abs(w.get(f"wheel_{side}", np.zeros(1))[keep]))) if keep.any() else 1.0
            for key, frac, colour in (("ctrl.q", 0.9, "tab:orange"), ("ctrl.p", 0.7, "tab:cyan")):
                if key in w:
                    ax.step(tt, frac * top * w[key][keep], where="post", color=colour, lw=0.8,
                            label=f"{key[5:]} (scaled)")
            if robot.any():
                ax.fill_between(tt, 0, 1, where=robot, transform=ax.get_xaxis_transform(), color=ROBOT_COLOUR,
                                alpha=0.12, lw=0, label="robot in control")
            ax.set_ylabel(f"omega_{side[0].upper()} [rad/s]")
            ax.grid(alpha=0.3)
            ax.legend(loc="lower right", fontsize=8)
        axes[0, col].set_title(label, fontsize=10)
        axes[1, col].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def save(fig: Figure, path: str) -> None:
    fig.savefig(path, dpi=110)
