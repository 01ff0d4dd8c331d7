"""evoframework: evolve robot controllers in simulation.

From Python: ``evoframework.compose(["strategy=ga", "problem=gantry"]).run()``
runs what ``python -m evoframework strategy=ga problem=gantry`` runs.
Core pieces (this package): :class:`EvolutionaryAlgorithm`, :class:`GenomeSpec`,
:class:`Problem` / :class:`Evaluator`, :class:`Campaign` and its hooks.
Strategy tiers live in ``evoframework.strategies``, problem families in
``evoframework.problems``, Hydra configs in ``evoframework.conf``.
"""

from __future__ import annotations

import os as _os

# In a source checkout strategies/, problems/ and conf/ sit beside this folder
# (an installed wheel maps them inside it, see pyproject.toml). Extending the
# package path makes `evoframework.strategies` importable either way.
_root = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
if not _os.path.isdir(_os.path.join(_os.path.dirname(__file__), "strategies")) and _os.path.isfile(
    _os.path.join(_root, "strategies", "__init__.py")
):
    __path__.append(_root)  # type: ignore[name-defined]

from evoframework.video import choose_gl_backend as _choose_gl_backend

_choose_gl_backend()  # MuJoCo reads MUJOCO_GL at import: offscreen videos on headless machines

from evoframework.algorithm import EvolutionaryAlgorithm
from evoframework.api import Session, compose, load, run
from evoframework.campaign import Campaign, CampaignResult, GenerationRecord, Hook
from evoframework.errors import ConfigError
from evoframework.evaluation import EvaluationBatch, Evaluator, FinishReason, Problem
from evoframework.genome import GenomeSpec
from evoframework.presets import build
from evoframework.teams import fitness_key, win_key

__version__ = "0.2.0"  # pyproject.toml and CHANGELOG.md say the same (tests/test_bad_input.py)

__all__ = [
    "compose",
    "run",
    "load",
    "build",
    "Session",
    "EvolutionaryAlgorithm",
    "Campaign",
    "CampaignResult",
    "GenerationRecord",
    "Hook",
    "ConfigError",
    "EvaluationBatch",
    "Evaluator",
    "FinishReason",
    "Problem",
    "GenomeSpec",
    "fitness_key",
    "win_key",
]
