"""Tracking plot of a replayed controller."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from evoframework.plotting import new_figure, save_figure


def plot_tracking(trace: dict[str, np.ndarray], names: Sequence[str], path: str) -> Path:
    t = trace["t"]
    fig = new_figure((7, 5))
    axes = fig.subplots(2, 1, sharex=True)
    for i, name in enumerate(names):
        axes[0].plot(t, trace["reference"][:, i], "k--", lw=1, label=f"{name} reference")
        axes[0].plot(t, trace["measured"][:, i], lw=1.5, label=f"{name} measured")
        axes[1].plot(t, trace["command"][:, i], lw=1, label=f"{name} command")
    axes[0].set_ylabel("state")
    axes[1].set_ylabel("command")
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)
