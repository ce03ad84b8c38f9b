"""Figure of a map with a planned path and its clearance."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from .plots import subplots


def plot_map(ax: Any, m: Any) -> None:
    """Boundary walls, obstacles and named places of a map."""
    if m.boundary is not None:
        b = np.vstack([m.boundary, m.boundary[:1]])
        ax.plot(b[:, 0], b[:, 1], color="k", lw=2.0)
    for poly in m.obstacles:
        ax.fill(poly[:, 0], poly[:, 1], color="0.6", alpha=0.85, lw=0)
    for name, (x, y) in m.places.items():
        ax.plot(x, y, "s", color="tab:purple", ms=5)
        ax.annotate(name, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8, color="tab:purple")


def plot_plan(m: Any, plan: Any, footprint_radius: float = 0.4) -> Figure:
    """The map, the planned path, its waypoints and the band swept by the footprint."""
    fig, ax = subplots(figsize=(7, 6))
    plot_map(ax, m)
    pl = plan.path.polyline()
    th = plan.path.samples.theta
    nx, ny = -np.sin(th), np.cos(th)
    for sign in (1, -1):
        ax.plot(pl[:, 0] + sign * footprint_radius * nx, pl[:, 1] + sign * footprint_radius * ny,
                color="tab:blue", lw=0.6, alpha=0.5)
    ax.plot(pl[:, 0], pl[:, 1], color="tab:blue", lw=1.8, label="planned path")
    wp = np.asarray(plan.waypoints)
    ax.plot(wp[:, 0], wp[:, 1], "o", color="tab:blue", ms=4, label="waypoints")
    ax.plot(pl[0, 0], pl[0, 1], "g^", ms=8, label="start")
    ax.set_title(f"{m.name}: {plan.length_m:.2f} m, clearance {plan.min_clearance_m:.2f} m, "
                 f"max |c| {plan.max_curvature_per_m:.2f} 1/m", fontsize=10)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig
