"""Evolution-strategies tier for policies with thousands of parameters: OpenAI-ES, PGPE, ARS, SNES (docs/es.md)."""

from .ars import ARS
from .openai_es import OpenAIES
from .optimizers import SGD, Adam, ClipUp, Optimizer
from .pgpe import PGPE
from .snes import SNES

__all__ = ["ARS", "OpenAIES", "PGPE", "SNES", "SGD", "Adam", "ClipUp", "Optimizer"]
