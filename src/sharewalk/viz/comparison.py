"""Figure of ``strategy-comparison`` (Table 10.1 in numbers, issue 20).

:func:`plot_comparison_radar`: a radar of every strategy over accuracy, safety, comfort
and cost (each axis the row's value over the largest of the strategies, so 1 is the
largest of them and the centre is 0: smaller is better on every axis of :data:`RADAR_AXES`;
the robot's share of authority is no merit either way and is not an axis), beside the
comfort index split into its three summands (:mod:`sharewalk.metrics.comfort`). A value a
row does not have (``None``) is a gap in its outline, never drawn as 0 ("best").
Built without pyplot (:func:`~sharewalk.viz.plots.subplots`' figure).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

#: The radar's axes: (row column, label); smaller is better on each.
RADAR_AXES = (("mean_abs_l_y_m", "mean |l_y|"), ("max_abs_l_y_m", "max |l_y|"),
              ("runs_with_contact_percent", "runs with contact"), ("discomfort_index", "discomfort index"),
              ("interventions_per_min", "interventions / min"), ("peak_jerk_mps3", "peak added jerk"),
              ("actuator_units", "actuators"))
#: The summands of the discomfort index (row column, label).
PARTS = (("intent_mismatch", "intent mismatch"), ("intervention_share", "interventions x T_r"),
         ("jerk_share", "peak jerk x T_j^2 / pace"))


def radar_values(rows: Sequence[dict[str, Any]]) -> np.ndarray:
    """``(strategies, axes)``: each axis's values over its largest (0 where all are 0;
    NaN where a row has no value)."""
    raw = np.array([[np.nan if r.get(k) is None else float(r[k]) for k, _ in RADAR_AXES] for r in rows],
                   dtype=float).reshape(len(rows), len(RADAR_AXES))
    known = np.isfinite(raw)
    top = np.where(known, raw, -np.inf).max(axis=0, initial=-np.inf)
    out = np.divide(raw, top, out=np.zeros_like(raw), where=known & (top > 0))
    return np.where(known, out, np.nan)


def plot_comparison_radar(rows: Sequence[dict[str, Any]], title: str = "",
                          radar_exclude: Sequence[str] = ("none",)) -> Figure:
    """The radar and the comfort parts of ``rows`` (one per strategy, the pooled rows).
    The strategies of ``radar_exclude`` are left out of the radar (the plain rollator's
    person wanders metres from the path, which would squash every other accuracy value to
    the centre), not of the bars."""
    fig = Figure(figsize=(15.0, 6.5))
    ax = fig.add_subplot(1, 2, 1, projection="polar")
    all_rows = rows
    rows = [r for r in rows if r["strategy"] not in radar_exclude]
    values = radar_values(rows)
    n = len(RADAR_AXES)
    angles = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    closed = np.concatenate([angles, angles[:1]])
    colours = [f"C{i % 10}" for i in range(len(rows))]
    for row, v, c in zip(rows, values, colours, strict=True):
        ax.plot(closed, np.concatenate([v, v[:1]]), color=c, lw=1.6, label=row["strategy"])
        if np.all(np.isfinite(v)):
            ax.fill(closed, np.concatenate([v, v[:1]]), color=c, alpha=0.06)
    ax.set_xticks(angles)
    ax.set_xticklabels([label for _, label in RADAR_AXES], fontsize=8)
    ax.set_ylim(0.0, 1.05)
    ax.set_yticks([0.25, 0.5, 0.75, 1.0])
    ax.set_yticklabels(["", "0.5", "", "largest"], fontsize=7)
    left_out = f"; without {', '.join(radar_exclude)}" if radar_exclude else ""
    ax.set_title(f"each axis over the largest value (centre: 0, smaller is better{left_out})", fontsize=9, pad=18)
    ax.legend(loc="upper left", bbox_to_anchor=(1.12, 1.12), fontsize=8)
    rows = all_rows
    bars = fig.add_subplot(1, 2, 2)
    names = [r["strategy"] for r in rows]
    y = np.arange(len(rows))
    left = np.zeros(len(rows))
    for (key, label), colour in zip(PARTS, ("tab:blue", "tab:orange", "tab:red"), strict=True):
        part = np.array([float(r.get(key) or 0.0) for r in rows])
        bars.barh(y, part, left=left, color=colour, label=label)
        left += part
    bars.set_yticks(y)
    bars.set_yticklabels(names, fontsize=8)
    bars.invert_yaxis()
    bars.set_xlabel("discomfort index (0: the walker does what the person wants)")
    bars.legend(fontsize=8, loc="lower right")
    bars.grid(axis="x", alpha=0.3)
    fig.subplots_adjust(left=0.05, right=0.97, wspace=0.7)
    if title:
        fig.suptitle(title)
    return fig
