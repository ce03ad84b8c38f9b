"""Metrics: pure functions of a simulation log."""

from .core import CORE_METRIC_KEYS, aggregate, compute_metrics, walker_metrics

__all__ = ["CORE_METRIC_KEYS", "aggregate", "compute_metrics", "walker_metrics"]
