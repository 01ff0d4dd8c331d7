"""Fitness-over-generations plot (matplotlib, Agg: works without a display)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from evoframework.campaign import GenerationRecord


def plot_history(history: Sequence[GenerationRecord], path: str | Path, sense: str = "min") -> Path:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    gens = [r.generation for r in history]
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    ax.plot(gens, [r.mean for r in history], label="generation mean", color="tab:gray", alpha=0.8)
    ax.plot(gens, [r.best for r in history], label="generation best", color="tab:blue")
    ax.plot(gens, [r.best_so_far for r in history], label="best so far", color="tab:red", lw=2)
    values = [v for r in history for v in (r.best, r.mean, r.best_so_far) if v == v and abs(v) != float("inf")]
    if values and min(values) > 0 and max(values) / min(values) > 20:
        ax.set_yscale("log")  # errors shrink by decades: a linear axis flattens the best curve
    ax.set_xlabel("generation")
    ax.set_ylabel(f"fitness ({'lower' if sense == 'min' else 'higher'} is better)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)
    return path
