"""Hydra schemas of the ES presets (conf/strategy/{openai_es,pgpe,ars,ars_v1,snes}.yaml).

A wrong type (``strategy.sigma=abc``) then fails at composition; value checks
(``sigma > 0``, an even population) stay in the classes, which raise ``ConfigError``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

from omegaconf import MISSING


@dataclass
class OpenAIESConfig:
    _target_: str = MISSING
    population_size: int = MISSING
    sigma: float = MISSING
    optimizer: Any = MISSING
    weight_decay: float = MISSING
    fitness_shaping: str = MISSING
    x0: Any = MISSING


@dataclass
class PGPEConfig:
    _target_: str = MISSING
    population_size: int = MISSING
    stdev_init: Optional[float] = MISSING
    radius_init: Optional[float] = MISSING
    stdev_learning_rate: float = MISSING
    stdev_max_change: float = MISSING
    optimizer: Any = MISSING
    x0: Any = MISSING


@dataclass
class ARSConfig:
    _target_: str = MISSING
    population_size: int = MISSING
    top_directions: Optional[int] = MISSING
    step_size: float = MISSING
    sigma: float = MISSING
    version: Any = MISSING  # 1 or 2, checked by ARS (an int field would take 1.0 as 1)
    x0: Any = MISSING


@dataclass
class SNESConfig:
    _target_: str = MISSING
    population_size: Optional[int] = MISSING
    stdev_init: float = MISSING
    center_learning_rate: float = MISSING
    stdev_learning_rate: Optional[float] = MISSING
    x0: Any = MISSING


def register(cs) -> None:
    cs.store(name="openai_es_schema", node=OpenAIESConfig)
    cs.store(name="pgpe_schema", node=PGPEConfig)
    cs.store(name="ars_schema", node=ARSConfig)
    cs.store(name="snes_schema", node=SNESConfig)
