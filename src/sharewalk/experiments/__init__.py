"""Named experiments reproducing the thesis's tables and figures (``sharewalk experiment``)."""

from . import chapter5, chapter6, chapter7, chapter8, chapter9, chapter9_people  # noqa: F401  (register the experiments)
from .base import EXPERIMENTS, Experiment, ExperimentResult, run_experiment, write_experiment
from .comparison import strategy_comparison  # noqa: F401  (register strategy-comparison)
from .replanning import reactive_replanning  # noqa: F401  (register reactive-replanning)

__all__ = ["EXPERIMENTS", "Experiment", "ExperimentResult", "run_experiment", "write_experiment"]
