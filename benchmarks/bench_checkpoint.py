"""Checkpoint cost: a long GA run on BBOB f1 with a checkpoint every generation vs none.

    python benchmarks/bench_checkpoint.py              # 3000 generations x 3 paired repeats, flatness to 5000
    python benchmarks/bench_checkpoint.py --quick      # 500 generations, 1 repeat

Both arms write history.csv (as every run folder does); the checkpoint arm
adds the run folder's :class:`~evoframework.hooks.Checkpoint` with
``every=1``: checkpoint.evo written atomically every generation, made
durable (history.csv, file and folder fsynced) once a second and at the end,
as in a CLI run. Reported:

* the wall-time ratio, checkpoint every generation / none (target <= 1.2),
  the median over paired repeats run alternately (which arm goes first
  alternates too), and the same ratio of CPU time, which other processes on
  a busy machine disturb less (it leaves out waiting for the disk);
* the time of one checkpoint, median over generations 100-199, 1000-1099,
  ... up to 4900-4999 of a 5000-generation run (target: flat -- a checkpoint
  holds the state, not the history, so it costs O(state)).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import evoframework  # noqa: E402
from evoframework import Campaign  # noqa: E402
from evoframework.hooks import Checkpoint, HistoryCSV  # noqa: E402

OVERRIDES = ["strategy=ga", "problem=bbob", "problem.function=1", "problem.dimension=10", "seed=1"]


class TimedCheckpoint(Checkpoint):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.seconds: list[float] = []

    def save(self, campaign, durable: bool = True) -> None:
        t0 = time.perf_counter()
        super().save(campaign, durable)
        self.seconds.append(time.perf_counter() - t0)


def run(generations: int, checkpoint: bool, folder: Path) -> tuple[float, float, TimedCheckpoint | None]:
    session = evoframework.compose(OVERRIDES + [f"campaign.generations={generations}"])
    history = HistoryCSV(folder / "history.csv")
    hooks: list = [history]
    timed = None
    if checkpoint:
        timed = TimedCheckpoint(folder / "checkpoint.evo", every=1, history=history)
        hooks.append(timed)
    campaign = Campaign(session.algorithm, session.evaluator, generations=generations, hooks=hooks)
    t0, cpu0 = time.perf_counter(), time.process_time()
    campaign.run()
    seconds, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    session.evaluator.close()
    return seconds, cpu, timed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--repeats", type=int, default=None, help="paired repeats (default 5, --quick 1)")
    args = parser.parse_args(argv)
    generations, repeats, long_run = (500, 1, 1000) if args.quick else (3000, 5, 5000)
    repeats = args.repeats or repeats
    ratios, cpu_ratios = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeats):
            arms = {}
            for checkpoint in (False, True) if r % 2 == 0 else (True, False):
                arms[checkpoint] = run(generations, checkpoint, Path(tmp) / f"{'on' if checkpoint else 'off'}{r}")
            (off, off_cpu, _), (on, on_cpu, timed) = arms[False], arms[True]
            ratios.append(on / off)
            cpu_ratios.append(on_cpu / off_cpu)
            print(
                f"repeat {r}: {generations} generations, checkpoint off {off:.2f} s, every generation {on:.2f} s, "
                f"ratio {on / off:.3f} (CPU {on_cpu / off_cpu:.3f}); "
                f"one checkpoint {np.median(timed.seconds) * 1e3:.3f} ms (median)"
            )
        print(
            f"ratio (median of {repeats}): {np.median(ratios):.3f}   target <= 1.2   "
            f"(CPU time: {np.median(cpu_ratios):.3f})"
        )
        _, _, timed = run(long_run, True, Path(tmp) / "long")
        seconds = np.array(timed.seconds[:-1])  # the last is on_end's
        size = os.path.getsize(Path(tmp) / "long" / "checkpoint.evo")
    print(f"checkpoint time by generation ({long_run}-generation run, checkpoint.evo {size} bytes):")
    starts = [100] + list(range(1000, long_run, 1000))
    starts[-1] = min(starts[-1], long_run - 100)
    if long_run - 100 not in starts:
        starts.append(long_run - 100)
    medians = []
    for start in starts:
        m = float(np.median(seconds[start : start + 100]))
        medians.append(m)
        print(f"  generations {start}-{start + 99}: {m * 1e3:.3f} ms")
    print(f"last / first window: {medians[-1] / medians[0]:.2f}   target: flat (about 1)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
