"""Named experiments reproducing the thesis's tables and figures (``sharewalk experiment``)."""

from . import chapter5  # noqa: F401  (registers the chapter-5 experiments)
from .base import EXPERIMENTS, Experiment, ExperimentResult, run_experiment, write_experiment

__all__ = ["EXPERIMENTS", "Experiment", "ExperimentResult", "run_experiment", "write_experiment"]
