"""Figures of the front-steering walker (thesis chapter 7): stiffness, steering angles,
motor currents and the motor mode ``q``."""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from .plots import subplots

RIGID_COLOUR = "tab:red"


def _shade_rigid(ax, w: dict) -> None:
    q = w.get("ctrl.q", w.get("steer_mode"))
    if q is not None and np.any(q > 0.5):
        ax.fill_between(w["t"], 0, 1, where=q > 0.5, transform=ax.get_xaxis_transform(), color=RIGID_COLOUR,
                        alpha=0.12, lw=0, label="rigid (q = 1)")


def plot_stiffness(runs: Mapping[str, dict]) -> Figure:
    """``kappa_p`` (7.16) against time for each run, in the compliant mode (Fig 7.8)."""
    fig, ax = subplots(figsize=(9, 4))
    for label, w in runs.items():
        kp = np.where(w["ctrl.q"] < 0.5, w["ctrl.kappa_p"], np.nan)
        ax.plot(w["t"], kp, lw=1.2, label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("kappa_p [N m/rad]")
    ax.set_title("stiffness in the compliant mode (q = 0)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_steering(runs: Mapping[str, dict]) -> Figure:
    """``phi`` against ``phi_d`` (7.11) and the mode ``q`` for each run (Figs 7.13, 7.21)."""
    fig, axes = subplots(len(runs), 1, figsize=(9, 2.6 * len(runs)), squeeze=False, sharex=True)
    for ax, (label, w) in zip(axes[:, 0], runs.items(), strict=False):
        ax.plot(w["t"], np.degrees(w["phi"]), color="k", lw=1.1, label="phi")
        if "ctrl.phi_d" in w:
            ax.plot(w["t"], np.degrees(w["ctrl.phi_d"]), color="tab:green", lw=1.0, ls="--", label="phi_d")
        _shade_rigid(ax, w)
        ax.set_ylabel("[deg]")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def plot_currents(runs: Mapping[str, dict]) -> Figure:
    """Right and left motor q-currents, commanded and measured, with the rigid mode shaded
    (Figs 7.14, 7.17)."""
    fig, axes = subplots(len(runs), 1, figsize=(9, 2.8 * len(runs)), squeeze=False, sharex=True)
    for ax, (label, w) in zip(axes[:, 0], runs.items(), strict=False):
        for side, colour in (("right", "tab:blue"), ("left", "tab:orange")):
            ax.plot(w["t"], w[f"i_ref_{side}"], color=colour, lw=1.6, alpha=0.6, label=f"i_{side[0]} commanded")
            ax.plot(w["t"], w[f"i_{side}"], color=colour, lw=0.8, ls="-.", label=f"i_{side[0]} measured")
        _shade_rigid(ax, w)
        ax.set_ylabel("current [A]")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=2)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def plot_reference_angles(runs: Mapping[str, dict], stop: tuple[float, float] | None = None) -> Figure:
    """Commanded reference and actual steering angle of each run (§7.6.1), with the stop."""
    fig, ax = subplots(figsize=(9, 4))
    colours = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    for (label, w), c in zip(runs.items(), colours, strict=False):
        ax.plot(w["t"], np.degrees(w["ctrl.phi_ref"]), color=c, lw=1.0, ls="--", label=f"{label}: reference")
        ax.plot(w["t"], np.degrees(w["phi"]), color=c, lw=1.4, label=f"{label}: phi")
    if stop is not None:
        ax.axvspan(stop[0], stop[0] + stop[1], color="0.85", alpha=0.6, lw=0, label="user stopped")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("steering angle [deg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
