"""Hydra schemas of the CMA-ES presets (conf/strategy/{cmaes,sep_cmaes,ipop_cmaes,bipop_cmaes}.yaml).

A wrong type (``strategy.sigma0=abc``) then fails at composition; value checks
(``sigma0 > 0``) stay in the classes, which raise ``ConfigError``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, Optional


@dataclass
class CMAESConfig:
    _target_: str = "evoframework.strategies.cmaes.CMAES"
    population_size: Optional[int] = None
    sigma0: float = 0.3
    x0: Any = None
    diagonal: Any = False  # bool or int
    bound_handler: str = "transform"
    options: Dict[str, Any] = field(default_factory=dict)


@dataclass
class RestartsConfig:
    _target_: str = "evoframework.strategies.cmaes.Restarts"
    regime: str = "ipop"
    population_size: Optional[int] = None
    incpopsize: float = 2.0
    max_restarts: int = 9
    max_evaluations: Optional[int] = None
    strategy: Any = None


def register(cs) -> None:
    cs.store(group="strategy", name="cmaes_schema", node=CMAESConfig)
    cs.store(group="strategy", name="restarts_schema", node=RestartsConfig)
