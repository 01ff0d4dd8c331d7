"""Co-evolution tier: :class:`Coevolution` (competitive or cooperative populations scored in teams)."""

from .algorithm import AGGREGATES, MODES, Coevolution, fitness_key

__all__ = ["AGGREGATES", "MODES", "Coevolution", "fitness_key"]
