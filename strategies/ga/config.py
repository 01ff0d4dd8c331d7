"""Hydra schema of the GA presets (conf/strategy/ga*.yaml)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

from omegaconf import MISSING


@dataclass
class GAConfig:
    _target_: str = MISSING
    _partial_: bool = False  # true where the preset is another strategy's inner strategy (coevolution)
    population_size: Optional[int] = MISSING  # null only where an outer tier sets it (coevolution)
    elitism: int = MISSING
    offspring: Optional[int] = MISSING
    bounds: str = MISSING
    selection: Any = MISSING
    crossover: Any = MISSING
    mutation: Any = MISSING


def register(cs) -> None:
    cs.store(name="ga_schema", node=GAConfig)
