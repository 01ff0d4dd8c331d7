"""Hydra schema of the BBOB preset (``conf/problem/bbob.yaml``): types only, values in the YAML."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List, Optional

from omegaconf import MISSING


@dataclass
class BBOBConfig:
    _target_: str = MISSING
    function: int = MISSING
    dimension: int = MISSING
    instance: int = MISSING
    bounds: Optional[List[float]] = MISSING
    fitness: str = MISSING
    experiment: Any = MISSING  # true/false, checked by BBOBProblem (a bool field would take 5 as true)
    algorithm_name: str = MISSING


def register(cs) -> None:
    cs.store(name="bbob_schema", node=BBOBConfig)
