"""COCO/BBOB problem family: the 24 noiseless BBOB functions through ``cocoex``."""

from .problem import FUNCTIONS, TARGETS, BBOBProblem
from .targets import BBOBTargets

__all__ = ["BBOBProblem", "BBOBTargets", "FUNCTIONS", "TARGETS"]
