"""What the Neato replay's GIF costs: the static figure drawn once (blitting) against every frame drawn whole.

    python benchmarks/bench_neato_gif.py [--repeats 3]

The line-up winner's validation replay (30 trials, the GIF's 4 panels, 60 frames) is animated by
``problems/neato/animation.py`` as it ships -- axes, ticks and legends drawn once, only the robots,
trails and titles per frame -- and, on the same simulation and figure code, with matplotlib's
``FuncAnimation`` + ``PillowWriter``, which draws the whole figure for every frame (what it did
before). Interleaved repeats, the ratio of each pair's times; both GIFs must hold the same frames count.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def whole_figure_gif(fig, draw, frames, path, fps) -> None:
    """Every frame drawn whole: FuncAnimation saved with PillowWriter (no blitting when saving)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    FuncAnimation(fig, draw, frames=frames, blit=False).save(path, writer=PillowWriter(fps=fps))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    from evoframework.problems.neato import animation
    from PIL import Image

    import evoframework

    session = evoframework.compose(["strategy=ga", "problem=neato_lineup", "seed=0", "campaign.generations=1"])
    problem = session.problem.on_validation_starts()
    genome = problem.spec.uniform(np.random.default_rng(0), 1)
    sim = problem.simulate(genome, problem.validation_seed, record=True)
    shipped = animation.write_gif
    times = {"blitted": [], "whole": []}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeats):
            for arm, writer in (("blitted", shipped), ("whole", whole_figure_gif)):
                animation.write_gif = writer
                start = time.perf_counter()
                path = animation.animate_trajectories(sim, problem, Path(tmp) / f"{arm}.gif")
                times[arm].append(time.perf_counter() - start)
                frames = Image.open(path).n_frames
            animation.write_gif = shipped
            print(f"  blitted {times['blitted'][-1]:.2f} s, whole {times['whole'][-1]:.2f} s ({frames} frames)")
    ratios = [w / b for b, w in zip(times["blitted"], times["whole"])]
    print(
        f"line-up validation replay GIF ({sim['path'].shape[0]} trials, 4 panels): blitted "
        f"{statistics.median(times['blitted']):.2f} s, whole figure per frame {statistics.median(times['whole']):.2f} s; "
        f"whole / blitted = {statistics.median(ratios):.1f}x (median of {args.repeats} paired repeats)"
    )


if __name__ == "__main__":
    main()
