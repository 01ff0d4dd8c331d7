"""Writing a robustness report (``deploy --robustness``): ``robustness.csv`` and a bar plot of the ratios.

The problem families make the rows (``problems/*/robustness.py``: the winner on
perturbed plants through the runtime); this writes them the same way for all.
"""

from __future__ import annotations

import csv
import os
from typing import Any


def write_robustness(rows: list[dict[str, Any]], out_dir: str, ratio_key: str, xlabel: str) -> None:
    """``robustness.csv`` (one row per perturbation, columns as in the rows) and ``robustness.png``."""
    from evoframework.plotting import new_figure, save_figure

    with open(os.path.join(out_dir, "robustness.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    fig = new_figure((7, 4))
    ax = fig.subplots()
    ax.barh([r["perturbation"] for r in rows][::-1], [r[ratio_key] for r in rows][::-1])
    ax.axvline(1.0, color="k", lw=0.8)
    ax.set_xlabel(xlabel)
    ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    save_figure(fig, os.path.join(out_dir, "robustness.png"))
