"""Figures of simulation results (matplotlib; never imported by the core)."""

from .plots import plot_errors, plot_trajectory

__all__ = ["plot_errors", "plot_trajectory"]
