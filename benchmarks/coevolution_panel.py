"""Does co-evolution beat evolving each side against a fixed opponent? A cross-panel on the walled tag game.

Trains, with the same seed and comparable budgets:

* co-evolution of chaser and runner (the ``coevolution`` preset, hall of fame 2) -- and the
  same without a hall of fame, to see whether the archive reduces cycling (CIAO progress);
* a chaser by the plain GA against the fixed hand-written runner (``problem.fixed_opponent``),
  and a runner by the plain GA against the fixed hand-written chaser.

Then plays every trained chaser against a panel of runners -- random runners, the hand-written
evasion, the co-evolution run's runner champions from across the run -- and every trained
runner against the mirror panel, on held-out starts (an evaluation seed no training used),
with common random numbers (every pairing sees the same starts and noise). Prints the table
quoted in docs/coevolution.md.

    python benchmarks/coevolution_panel.py [--generations 100] [--seed 0] [--trials 32]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the checkout's evoframework

from evoframework.strategies.coevolution.ciao import ciao, subsample

import evoframework

HELD_OUT_SEED = 987_654  # no training run draws this evaluation seed


def gene_list(law: dict[str, float]) -> str:
    return "{" + ",".join(f"{k}:{v}" for k, v in law.items()) + "}"


def timed_run(overrides: list[str]):
    """Compose and run one campaign with no outputs; the session, its result and the wall seconds."""
    session = evoframework.compose([*overrides, "replay=false", "plot=false"])
    t0 = time.perf_counter()
    result = session.run()
    return session, result, time.perf_counter() - t0


def coevolve(generations: int, seed: int, hall: int):
    return timed_run(
        [
            "experiment=tag",
            "evaluator=inprocess",
            f"seed={seed}",
            f"campaign.generations={generations}",
            f"strategy.hall_of_fame={hall}",
        ]
    )


def against_fixed(role: str, fixed_law: dict[str, float], generations: int, seed: int, population: int):
    """A ``role`` trained by the plain GA against the other role fixed to ``fixed_law``; its genome."""
    other = "runner" if role == "chaser" else "chaser"
    session, result, seconds = timed_run(
        [
            "strategy=ga",
            "problem=neato_tag",
            f"seed={seed}",
            f"campaign.generations={generations}",
            f"strategy.population_size={population}",
            f"+problem.fixed_opponent.{other}={gene_list(fixed_law)}",
        ]
    )
    return session.algorithm.best_genome.copy(), result, seconds


def panel_scores(
    problem, chasers: dict[str, np.ndarray], runners: dict[str, np.ndarray]
) -> dict[tuple[str, str], tuple[float, float]]:
    """(capture rate, mean distance) of every chaser x runner group, averaged over the group's members."""
    out = {}
    for cname, c in chasers.items():
        for rname, r in runners.items():
            c2, r2 = np.atleast_2d(c), np.atleast_2d(r)
            teams = problem.team(np.repeat(c2, len(r2), axis=0), np.tile(r2, (len(c2), 1)))
            batch = problem.evaluate(teams, HELD_OUT_SEED)
            out[cname, rname] = (
                float(batch.metrics["capture_rate"].mean()),
                float(batch.metrics["mean_distance"].mean()),
            )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--trials", type=int, default=32, help="held-out starts per pairing")
    args = parser.parse_args()

    co, co_result, co_seconds = coevolve(args.generations, args.seed, hall=2)
    nohall, _, _ = coevolve(args.generations, args.seed, hall=0)
    problem = evoframework.compose(["problem=neato_tag", f"problem.trials={args.trials}"]).problem
    hand = {role: problem.hand_law(role) for role in ("chaser", "runner")}
    groups = problem.team_spec.split_groups()
    (cs, _), (rs, _) = groups["chaser"], groups["runner"]

    # the same evaluation budget per trained side as co-evolution spends on both together, halved
    budget = co.algorithm.evaluations // 2
    population = 40
    ga_generations = max(1, budget // population)
    ga_chaser, _, ga_c_seconds = against_fixed("chaser", hand["runner"], ga_generations, args.seed, population)
    ga_runner, _, ga_r_seconds = against_fixed("runner", hand["chaser"], ga_generations, args.seed, population)

    log = co.algorithm.champion_log
    champions = np.stack([t for _, t in subsample(log, 10)])
    rng = np.random.default_rng(12345)
    random_teams = problem.team_spec.uniform(rng, 20)
    co_final = co.algorithm.best_genome
    chasers = {
        "co-evolved": co_final[cs],
        "GA vs hand runner": ga_chaser,
        "hand pursuit": np.array(list(hand["chaser"].values())),
        "co-evolved, no hall": nohall.algorithm.best_genome[cs],
    }
    runners = {
        "co-evolved": co_final[rs],
        "GA vs hand chaser": ga_runner,
        "hand evasion": np.array(list(hand["runner"].values())),
        "co-evolved, no hall": nohall.algorithm.best_genome[rs],
    }
    runner_panel = {
        "random (20)": random_teams[:, rs],
        "hand evasion": runners["hand evasion"],
        "run's champions (10)": champions[:, rs],
    }
    chaser_panel = {
        "random (20)": random_teams[:, cs],
        "hand pursuit": chasers["hand pursuit"],
        "run's champions (10)": champions[:, cs],
    }

    print(
        f"co-evolution: {args.generations} generations, {co.algorithm.evaluations} team evaluations, {co_seconds:.0f} s; "
        f"GA baselines: {ga_generations} generations x {population} = {ga_generations * population} evaluations each "
        f"({ga_c_seconds:.0f} s, {ga_r_seconds:.0f} s); held-out seed {HELD_OUT_SEED}, {args.trials} starts per pairing"
    )
    for label, session in (("hall of fame 2", co), ("no hall of fame", nohall)):
        out = ciao(problem, np.stack([t for _, t in subsample(session.algorithm.champion_log, 25)]))
        print(
            f"CIAO progress, {label}: {100 * out['progress']:.0f} % "
            f"(chaser {100 * out['progress_by_population']['chaser']:.0f} %, runner {100 * out['progress_by_population']['runner']:.0f} %)"
        )

    def table(title, rows, panel, swap):
        cols = list(panel)
        print(f"\n{title}: capture rate (mean distance [m])")
        print("| " + " | ".join(["", *cols, "panel mean"]) + " |")
        print("|" + "---|" * (len(cols) + 2))
        for name, genes in rows.items():
            scores = (
                panel_scores(problem, {name: genes}, panel) if not swap else panel_scores(problem, panel, {name: genes})
            )
            cells = [scores[(name, c)] if not swap else scores[(c, name)] for c in cols]
            mean_capture = np.mean([s[0] for s in cells])
            mean_dist = np.mean([s[1] for s in cells])
            print(
                "| "
                + " | ".join(
                    [
                        name,
                        *(f"{100 * s[0]:.0f} % ({s[1]:.2f})" for s in cells),
                        f"{100 * mean_capture:.0f} % ({mean_dist:.2f})",
                    ]
                )
                + " |"
            )

    table("Chasers (higher capture is better)", chasers, runner_panel, swap=False)
    table("Runners (lower capture is better)", runners, chaser_panel, swap=True)


if __name__ == "__main__":
    main()
