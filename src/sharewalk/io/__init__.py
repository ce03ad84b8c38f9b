"""Output files of runs: metrics JSON, columnar NPZ logs, figures."""

from .outputs import json_ready, load_log, write_outputs

__all__ = ["json_ready", "load_log", "write_outputs"]
