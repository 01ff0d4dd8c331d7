"""Multirun summary: one table across the runs of a sweep (``-m ...``)."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback

COLUMNS = ("job", "overrides", "success", "fitness", "generation", "evaluations", "wall_seconds", "message")


def summarise(sweep_dir: str | Path) -> list[dict[str, Any]]:
    """Rows of every job folder under ``sweep_dir`` that holds a result.json, best first."""
    sweep_dir = Path(sweep_dir)
    rows = []
    for result_file in sorted(sweep_dir.glob("*/result.json")):
        job = result_file.parent
        result = json.loads(result_file.read_text())
        overrides_file = job / ".hydra" / "overrides.yaml"
        overrides = ""
        if overrides_file.is_file():
            import yaml

            overrides = " ".join(yaml.safe_load(overrides_file.read_text()) or [])
        rows.append({"job": job.name, "overrides": overrides, **{k: result.get(k) for k in COLUMNS[2:]}})
    return rows


def write_summary(sweep_dir: str | Path) -> Path | None:
    rows = summarise(sweep_dir)
    if not rows:
        return None
    path = Path(sweep_dir) / "summary.csv"
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    width = max(len(r["overrides"]) for r in rows)
    print(f"\nsweep summary ({len(rows)} runs) -> {path}")
    print(f"{'job':>4}  {'overrides':<{width}}  {'fitness':>12}  {'gen':>4}  {'evals':>7}  {'seconds':>8}")
    for r in rows:
        fit = r["fitness"]
        fit_s = f"{fit:12.6g}" if isinstance(fit, (int, float)) else f"{fit!s:>12}"
        print(f"{r['job']:>4}  {r['overrides']:<{width}}  {fit_s}  {r['generation']:>4}  {r['evaluations']:>7}  {r['wall_seconds']:>8.1f}")
    return path


class SweepSummary(Callback):
    """Hydra callback writing ``summary.csv`` in the sweep folder when a multirun ends."""

    def on_multirun_end(self, config: Any, **kwargs: Any) -> None:
        write_summary(config.hydra.sweep.dir)
