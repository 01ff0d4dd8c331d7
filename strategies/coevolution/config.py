"""Hydra schema of the co-evolution presets (conf/strategy/coevolution*.yaml)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from omegaconf import MISSING


@dataclass
class CoevolutionConfig:
    _target_: str = MISSING
    population_size: int = MISSING
    opponents: int = MISSING
    hall_of_fame: int = MISSING
    mode: str = MISSING
    aggregate: str = MISSING
    pairing: str = MISSING
    fitness_sharing: Any = MISSING  # true/false, checked by Coevolution (a bool field would take 5 as true)
    strategy: Any = MISSING


def register(cs) -> None:
    cs.store(name="coevolution_schema", node=CoevolutionConfig)
