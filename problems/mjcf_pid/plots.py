"""Tracking plot of a replayed controller."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np


def plot_tracking(trace: dict[str, np.ndarray], names: Sequence[str], path: str) -> Path:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    t = trace["t"]
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), dpi=110, sharex=True)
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
    out = Path(path)
    fig.savefig(out)
    plt.close(fig)
    return out
