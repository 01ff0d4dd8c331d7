"""Figures for run folders: matplotlib's object API on the Agg canvas (no display, no pyplot state)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from evoframework.campaign import GenerationRecord


def new_figure(figsize: tuple[float, float], dpi: int = 110):
    """A matplotlib Figure drawn on the Agg canvas: safe in workers and without a display."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path: str | Path) -> Path:
    """Save atomically (a temporary file renamed into place): never half a PNG."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp)
    tmp.replace(path)
    return path


def plot_history(history: Sequence[GenerationRecord], path: str | Path, sense: str = "min") -> Path:
    """``fitness.png``: generation mean, generation best and best-so-far over generations."""
    gens = [r.generation for r in history]
    fig = new_figure((7, 4))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(gens, [r.mean for r in history], label="generation mean", color="tab:gray", alpha=0.8)
    ax.plot(gens, [r.best for r in history], label="generation best", color="tab:blue")
    ax.plot(gens, [r.best_so_far for r in history], label="best so far", color="tab:red", lw=2)
    # per-population curves of co-evolution (generation_info columns <population>_best)
    for key in dict.fromkeys(k for r in history for k in r.extra if k.endswith("_best")):
        ax.plot(gens, [r.extra.get(key, float("nan")) for r in history], ls="--", lw=1, label=key.replace("_", " "))
    values = [v for r in history for v in (r.best, r.mean, r.best_so_far) if v == v and abs(v) != float("inf")]
    if values and min(values) > 0 and max(values) / min(values) > 20:
        ax.set_yscale("log")  # errors shrink by decades: a linear axis flattens the best curve
    ax.set_xlabel("generation")
    ax.set_ylabel(f"fitness ({'lower' if sense == 'min' else 'higher'} is better)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return save_figure(fig, path)
