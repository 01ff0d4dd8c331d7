"""A gantry controller trained under domain randomisation vs the nominal winner, on perturbed plants.

    python benchmarks/randomized_vs_nominal.py [--problem gantry_velocity] [--generations 50] [--seeds 0 1 2]

Trains CMA-ES (the ``cmaes`` preset) twice per seed with the same budget: once on the nominal plant,
once with ``problem.randomize`` = RANDOMIZE over ``problem.trials`` plants; then runs both winners
through the robustness report (``deploy --robustness``'s perturbed plants, problems/mjcf_pid/robustness.py)
and prints a Markdown table of the IAE on each plant (mean over seeds), nominal winner vs randomised.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the checkout's evoframework

# the robustness report's perturbations as training ranges (its noise is 1 % of the 1 m/s reference)
RANDOMIZE = (
    "{mass: [0.8, 1.2], damping: [0.0, 0.5], friction: [0.0, 0.5], actuator_limit: [0.5, 1.0],"
    " sensor_noise: 0.01, latency_ticks: [0, 2], period_jitter_steps: 1}"
)


def train(problem: str, generations: int, seed: int, randomized: bool, trials: int):
    import evoframework

    overrides = [f"problem={problem}", "strategy=cmaes", f"campaign.generations={generations}", f"seed={seed}"]
    if randomized:
        overrides += [f"problem.randomize={RANDOMIZE}", f"problem.trials={trials}"]
    session = evoframework.compose(overrides)
    result = session.run()
    return session.algorithm.best_genome, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", default="gantry_velocity")
    parser.add_argument("--generations", type=int, default=50)
    parser.add_argument("--trials", type=int, default=4)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    args = parser.parse_args()

    import evoframework

    nominal_problem = evoframework.compose([f"problem={args.problem}"]).problem
    table: dict[str, dict[str, list[float]]] = {}
    for seed in args.seeds:
        for label, randomized in (("nominal winner", False), ("randomised winner", True)):
            start = time.perf_counter()
            genome, result = train(args.problem, args.generations, seed, randomized, args.trials)
            rows = nominal_problem.robustness_report(genome)
            print(
                f"seed {seed} {label}: gains {np.round(genome, 4).tolist()}, {result.evaluations} evaluations, "
                f"{time.perf_counter() - start:.1f} s"
            )
            for row in rows:
                table.setdefault(row["perturbation"], {}).setdefault(label, []).append(row["iae"])

    print(
        f"\n{args.problem}, CMA-ES, {args.generations} generations, seeds {args.seeds}, randomised over "
        f"{args.trials} plants: IAE [m/s * s] on each plant (mean over seeds)\n"
    )
    print("| plant | nominal winner | randomised winner | randomised / nominal |")
    print("|---|---:|---:|---:|")
    for name, by_label in table.items():
        a, b = float(np.mean(by_label["nominal winner"])), float(np.mean(by_label["randomised winner"]))
        print(f"| {name} | {a:.4g} | {b:.4g} | {b / a:.3g} |")
    worst = {
        label: max(float(np.mean(v[label])) for v in table.values())
        for label in ("nominal winner", "randomised winner")
    }
    print(
        f"| worst plant | {worst['nominal winner']:.4g} | {worst['randomised winner']:.4g} | "
        f"{worst['randomised winner'] / worst['nominal winner']:.3g} |"
    )


if __name__ == "__main__":
    main()
