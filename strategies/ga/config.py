"""Hydra schema of the GA presets (conf/strategy/ga*.yaml)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional


@dataclass
class GAConfig:
    _target_: str = "evoframework.strategies.ga.GeneticAlgorithm"
    population_size: int = 50
    elitism: int = 1
    offspring: Optional[int] = None
    bounds: str = "clip"
    selection: Any = None
    crossover: Any = None
    mutation: Any = None


def register(cs) -> None:
    cs.store(group="strategy", name="ga_schema", node=GAConfig)
