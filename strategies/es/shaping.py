"""Fitness shaping: costs (lower is better, failures +inf) -> utilities (higher is better).

Rank-based shapings make an update invariant to monotone transformations of
the fitness and harmless to outliers; a failed evaluation (+inf) simply ranks
last. Ties are broken by position (a stable sort), so the shaping is a pure
function of the costs: every backend and every resume computes the same bits.
"""

from __future__ import annotations

import math

import numpy as np


def ranks(cost: np.ndarray) -> np.ndarray:
    """0 for the worst (highest) cost ... n - 1 for the best; ties keep their order."""
    order = np.argsort(-cost, kind="stable")  # worst first
    out = np.empty(len(cost), dtype=float)
    out[order] = np.arange(len(cost), dtype=float)
    return out


def centered_ranks(cost: np.ndarray) -> np.ndarray:
    """Ranks scaled to [-0.5, 0.5], best +0.5 (Salimans et al. 2017, Section 2; their code's ``compute_centered_ranks``)."""
    n = len(cost)
    if n == 1:
        return np.zeros(1)
    return ranks(cost) / (n - 1) - 0.5


def nes_utilities(n: int) -> np.ndarray:
    """NES utilities by rank (index 0 = best): ``max(0, ln(n/2 + 1) - ln k) / sum - 1/n``, k = 1..n.

    Wierstra et al. 2014, "Natural Evolution Strategies", JMLR 15 (fitness shaping; defaults: Table 1).
    They sum to zero, so they also serve as their own baseline.
    """
    k = np.arange(1, n + 1, dtype=float)
    raw = np.maximum(0.0, math.log(n / 2 + 1) - np.log(k))
    return raw / raw.sum() - 1.0 / n


def finite_rewards(cost: np.ndarray) -> np.ndarray:
    """Rewards (= -cost) with failures (+inf cost) set to the worst finite reward (0 if all failed).

    For the updates that use fitness values rather than ranks (ARS): a failed
    evaluation counts as the worst success of its generation, never as a
    number that would swamp the step.
    """
    reward = -np.asarray(cost, dtype=float)
    bad = ~np.isfinite(reward)
    if bad.any():
        good = reward[~bad]
        reward[bad] = good.min() if good.size else 0.0
    return reward
