"""Hydra schema of the co-evolution presets (conf/strategy/coevolution*.yaml)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass
class CoevolutionConfig:
    _target_: str = "evoframework.strategies.coevolution.Coevolution"
    population_size: int = 20
    opponents: int = 2
    hall_of_fame: int = 2
    mode: str = "competitive"
    aggregate: str = "mean"
    strategy: Any = None


def register(cs) -> None:
    cs.store(group="strategy", name="coevolution_schema", node=CoevolutionConfig)
