"""Checkpoint cost: a long GA run on BBOB f1 with a checkpoint every generation vs none.

    python benchmarks/bench_checkpoint.py              # 3000 generations x 5 paired repeats, flatness to 5000
    python benchmarks/bench_checkpoint.py --quick      # 500 generations, 1 repeat

Every arm writes history.csv (as every run folder does); the checkpoint arms
add the run folder's :class:`~evoframework.hooks.Checkpoint` with
``every=1``, as in a CLI run: checkpoint.evo rewritten in place, made durable
(history.csv and the file fsynced) once a second and at the end.

* ``default``: the CLI's checkpoint, at most one per ``min_interval`` (5 ms):
  a generation of this run takes 0.3 ms, so about one in 15 is written;
* ``every generation``: ``min_interval=0``, a checkpoint after each one.

Reported:

* the wall-time ratio of each checkpoint arm to none (target <= 1.2), the
  median over repeats; the arms of a repeat run one after another, in an
  order that rotates between repeats. The same ratio of CPU time, which other
  processes on a busy machine disturb less (it leaves out waiting for the disk);
* the time of one checkpoint (``every generation``), median over generations
  100-199, 1000-1099, ... up to 4900-4999 of a 5000-generation run (target:
  flat -- a checkpoint holds the state, not the history, so it costs O(state)).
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

import evoframework
from evoframework import Campaign
from evoframework.hooks import Checkpoint, HistoryCSV

OVERRIDES = ["strategy=ga", "problem=bbob", "problem.function=1", "problem.dimension=10", "seed=1"]
#: the checkpoint arms' Checkpoint options (None: no checkpoint)
ARMS = {"off": None, "default": {}, "every generation": {"min_interval": 0}}


class TimedCheckpoint(Checkpoint):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.seconds: list[float] = []

    def save(self, campaign, durable: bool = True) -> None:
        t0 = time.perf_counter()
        super().save(campaign, durable)
        self.seconds.append(time.perf_counter() - t0)


def run(generations: int, options: dict | None, folder: Path) -> tuple[float, float, TimedCheckpoint | None]:
    session = evoframework.compose(OVERRIDES + [f"campaign.generations={generations}"])
    history = HistoryCSV(folder / "history.csv")
    hooks: list = [history]
    timed = None
    if options is not None:
        timed = TimedCheckpoint(folder / "checkpoint.evo", every=1, history=history, **options)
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
    parser.add_argument("--repeats", type=int, default=None, help="repeats (default 5, --quick 1)")
    args = parser.parse_args(argv)
    generations, repeats, long_run = (500, 1, 1000) if args.quick else (3000, 5, 5000)
    repeats = args.repeats or repeats
    names = list(ARMS)
    ratios: dict[str, list[tuple[float, float]]] = {name: [] for name in names[1:]}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeats):
            order = names[r % len(names) :] + names[: r % len(names)]
            arms = {name: run(generations, ARMS[name], Path(tmp) / f"{r}-{name.replace(' ', '_')}") for name in order}
            off, off_cpu, _ = arms["off"]
            line = f"repeat {r}: {generations} generations, checkpoint off {off:.2f} s"
            for name in names[1:]:
                seconds, cpu, timed = arms[name]
                ratios[name].append((seconds / off, cpu / off_cpu))
                line += f"; {name} {seconds:.2f} s, ratio {seconds / off:.3f} (CPU {cpu / off_cpu:.3f}), {len(timed.seconds)} checkpoints"
            print(line)
        for name, pairs in ratios.items():
            wall, cpu = np.median([p[0] for p in pairs]), np.median([p[1] for p in pairs])
            print(f"ratio {name} (median of {repeats}): {wall:.3f}   target <= 1.2   (CPU time: {cpu:.3f})")
        _, _, timed = run(long_run, ARMS["every generation"], Path(tmp) / "long")
        seconds = np.array(timed.seconds[:-1])  # the last is on_end's
        size = os.path.getsize(Path(tmp) / "long" / "checkpoint.evo")
    print(f"checkpoint time by generation ({long_run}-generation run, every generation, checkpoint.evo {size} bytes):")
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
