"""CMA-ES tier: :class:`CMAES` (pycma under the project's base class) and :class:`Restarts` (IPOP / BIPOP)."""

from .algorithm import CMAES
from .restarts import Restarts

__all__ = ["CMAES", "Restarts"]
