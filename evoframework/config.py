"""Config schemas (dataclasses in Hydra's ConfigStore): a wrong type fails at composition.

The top-level schema is here; each strategy tier and problem family may ship a
``config.py`` with ``register(cs)`` storing its own schemas, which the CLI
discovers -- adding a tier never edits this file.
"""

from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field
from typing import Any, Optional

from hydra.core.config_store import ConfigStore


@dataclass
class CampaignConfig:
    generations: int = 60
    convergence_threshold: Optional[float] = None
    checkpoint_every: int = 1
    patience: Optional[int] = None
    max_failed_fraction: float = 1.0
    max_evaluations: Optional[int] = None
    max_seconds: Optional[float] = None
    min_delta: float = 0.0


@dataclass
class RunConfig:
    seed: int = 0
    resume: Optional[str] = None
    progress: str = "auto"  # auto | on | off
    plot: bool = True
    replay: bool = True
    campaign: CampaignConfig = field(default_factory=CampaignConfig)
    strategy: Any = None
    problem: Any = None
    evaluator: Any = None


_registered = False


def register_schemas() -> None:
    """Store the top-level schema and every tier's/family's schemas (once)."""
    global _registered
    if _registered:
        return
    cs = ConfigStore.instance()
    cs.store(name="run_schema", node=RunConfig)
    for parent in ("evoframework.strategies", "evoframework.problems"):
        package = importlib.import_module(parent)
        for info in pkgutil.iter_modules(package.__path__):
            try:
                module = importlib.import_module(f"{parent}.{info.name}.config")
            except ModuleNotFoundError as exc:
                if exc.name and exc.name.endswith(f"{info.name}.config"):
                    continue  # this tier ships no schema
                _warn_broken(parent, info.name, exc)
                continue
            except Exception as exc:  # noqa: BLE001 - one broken plugin must not stop the others
                _warn_broken(parent, info.name, exc)
                continue
            register = getattr(module, "register", None)
            if callable(register):
                register(cs)
    _registered = True


def _warn_broken(parent: str, name: str, exc: BaseException) -> None:
    import sys

    print(f"warning: {parent}.{name} could not be loaded ({type(exc).__name__}: {exc})", file=sys.stderr)
