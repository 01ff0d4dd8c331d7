"""GA tier: :class:`GeneticAlgorithm` and its operator objects."""

from .algorithm import GeneticAlgorithm, repair
from .crossover import SBX, Blend, OnePoint, RandomFractionPoint, Uniform
from .mutation import Gaussian, Multiplicative, Polynomial, ScaleOneGene
from .selection import Tournament, Truncation

__all__ = [
    "GeneticAlgorithm",
    "repair",
    "SBX",
    "Blend",
    "OnePoint",
    "RandomFractionPoint",
    "Uniform",
    "Gaussian",
    "Multiplicative",
    "Polynomial",
    "ScaleOneGene",
    "Tournament",
    "Truncation",
]
