"""Hydra schemas of the CMA-ES presets (conf/strategy/{cmaes,sep_cmaes}.yaml; the restart presets: strategies/restarts/config.py).

A wrong type (``strategy.sigma0=abc``) then fails at composition; value checks
(``sigma0 > 0``) stay in the classes, which raise ``ConfigError``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Optional

from omegaconf import MISSING


@dataclass
class CMAESConfig:
    _target_: str = MISSING
    _partial_: bool = False  # true where the preset is another strategy's inner strategy (restarts, coevolution)
    population_size: Optional[int] = MISSING
    sigma0: float = MISSING
    x0: Any = MISSING
    diagonal: Any = MISSING
    bound_handler: str = MISSING
    options: Dict[str, Any] = MISSING
    noise_handling: Any = MISSING  # true/false, checked by CMAES (a bool field would take 5 as true)


def register(cs) -> None:
    cs.store(name="cmaes_schema", node=CMAESConfig)
