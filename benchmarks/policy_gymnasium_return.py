"""gymnasium's return for a policy run's ``policy.npz``, on the episodes the run reported its winner on.

    python benchmarks/policy_gymnasium_return.py RUN_DIR [--env HalfCheetah-v5]

Reads the run's ``config.yaml`` (the validation episodes: ``validation_seed``, ``validation_trials``;
``max_steps``) and ``policy.npz``, drives gymnasium's own environment with the numpy forward
function episode by episode, and prints each return, their mean, and the run's reported fitness
(``result.json``) beside it. ``--env`` defaults from the preset's model file.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the checkout's evoframework

from evoframework.problems.mjcf_policy import episode_seeds, forward, load_policy

ENVIRONMENTS = {
    "half_cheetah.xml": "HalfCheetah-v5",
    "hopper.xml": "Hopper-v5",
    "swimmer.xml": "Swimmer-v5",
    "walker2d_v5.xml": "Walker2d-v5",
}


def main() -> None:
    import gymnasium as gym

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--env", help="gymnasium environment id (default: from the preset's model)")
    args = ap.parse_args()
    problem = yaml.safe_load((args.run_dir / "config.yaml").read_text())["problem"]
    env_id = args.env or ENVIRONMENTS[Path(str(problem["model"])).name]
    policy = load_policy(args.run_dir / "policy.npz")
    noisy = problem["normalize"] or problem["reset_noise"]["scale"] > 0
    trials = problem["validation_trials"] if noisy and problem["validation_trials"] else problem["episodes"]
    env = gym.make(env_id, max_episode_steps=problem["max_steps"])
    returns = []
    for seed in episode_seeds(problem["validation_seed"], trials):
        obs, _ = env.reset(seed=int(seed))
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(forward(policy, obs))
            total += reward
            done = terminated or truncated
        returns.append(total)
        print(f"{env_id} seed {int(seed)}: return {total:.6f}")
    reported = json.loads((args.run_dir / "result.json").read_text())["fitness"]
    mean = float(np.mean(returns))
    print(f"gymnasium mean return {mean:.6f}; the run reported {reported:.6f} (difference {mean - reported:+.3g})")


if __name__ == "__main__":
    main()
