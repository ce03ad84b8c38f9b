"""Metrics: pure functions of a simulation log."""

from .columns import Column, WalkerMetrics
from .core import CORE_METRIC_KEYS, aggregate, compute_metrics, walker_metrics

__all__ = ["CORE_METRIC_KEYS", "Column", "WalkerMetrics", "aggregate", "compute_metrics", "walker_metrics"]
