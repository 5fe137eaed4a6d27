"""Small-scale reproductions of the paper's experiments (``robosr experiment NAME``)."""

from robosr.experiments.questions import EXPERIMENTS, run_experiment
from robosr.experiments.workspace import SCALES, Options, Scale

__all__ = ["EXPERIMENTS", "SCALES", "Options", "Scale", "run_experiment"]
