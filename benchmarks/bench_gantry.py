"""Gantry throughput, side by side in one run, same model and thread count.

    python benchmarks/bench_gantry.py [--population 100] [--threads 0] [--campaign]

1. open-loop ``mujoco.rollout`` steps/s: the engine limit (no controller);
2. the project's evaluator: closed-loop PID for the whole population, numpy
   control every tick, ``mujoco.batch.Batch`` stepping the substeps;
3. per-individual Python loops: one MjData, ``mj_step`` and a Python PID,
   individual after individual -- a lean one on raw arrays, and one written
   as user code usually is (named accessors, the reference evaluated per tick).

Targets: (2) >= 0.8 x (1) and >= 4 x (3). ``--campaign`` also times the
default gantry campaign (``python -m evoframework``: target <= 60 s).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import mujoco
import mujoco.rollout
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the checkout's evoframework

from evoframework.problems.gantry import MODEL
from evoframework.problems.mjcf_pid import MjcfPidProblem, Trapezoid

LOOP = {
    "command": "slider_to_cart/effort",
    "state": "slider_to_cart/velocity",
    "reference": {"type": "trapezoid"},
    "gains": {"kp": [0, 200], "ki": [0, 20000], "kd": [-1, 1]},
}


def bench_rollout(model, n, nstep, threads, repeats):
    data = [mujoco.MjData(model) for _ in range(max(1, threads or os.cpu_count()))]
    state0 = np.zeros((n, mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    ctrl = np.random.default_rng(0).uniform(-1, 1, (n, nstep, model.nu))
    with mujoco.rollout.Rollout(nthread=len(data)) as r:
        r.rollout([model] * n, data, state0, ctrl)  # warm-up
        t = time.perf_counter()
        for _ in range(repeats):
            r.rollout([model] * n, data, state0, ctrl)
        dt = time.perf_counter() - t
    return n * nstep * repeats / dt


def bench_evaluator(problem, genomes, repeats):
    problem.evaluate(genomes)  # warm-up (batch creation)
    steps = 0
    t = time.perf_counter()
    for _ in range(repeats):
        r = problem.evaluate(genomes)
        steps += int(np.rint(r.metrics["finish_time"] / problem.model.opt.timestep).sum())
    return steps / (time.perf_counter() - t)


def bench_python_loop(problem, genomes):
    model = problem.model
    data = mujoco.MjData(model)
    ref = Trapezoid().sample(problem._times)
    dt, sub = problem.control_dt, problem.substeps
    steps = 0
    t = time.perf_counter()
    for kp, ki, kd in genomes:
        mujoco.mj_resetData(model, data)
        integral = e_prev = 0.0
        for k in range(problem.ticks):
            if k * dt >= 3.5 and abs(data.qpos[0] - 3.25) <= 0.01:
                break
            e = ref[k] - data.qvel[0]
            integral += e * dt
            u = kp * e + ki * integral + kd * (e - e_prev) / dt
            e_prev = e
            data.ctrl[0] = min(max(u, -100.0), 100.0)
            for _ in range(sub):
                mujoco.mj_step(model, data)
            steps += sub
    return steps / (time.perf_counter() - t)


def bench_named_loop(problem, genomes):
    """Per-individual loop as user code usually reads: named accessors, a reference function call per tick."""
    model = problem.model
    data = mujoco.MjData(model)
    reference = Trapezoid()
    dt, sub = problem.control_dt, problem.substeps
    steps = 0
    t = time.perf_counter()
    for kp, ki, kd in genomes:
        mujoco.mj_resetData(model, data)
        joint, motor = data.joint("slider_to_cart"), data.actuator("slider_to_cart/effort")
        integral = e_prev = 0.0
        for k in range(problem.ticks):
            if k * dt >= reference.duration and abs(joint.qpos[0] - 3.25) <= 0.01:
                break
            e = float(reference.sample(k * dt)) - joint.qvel[0]
            integral += e * dt
            u = kp * e + ki * integral + kd * (e - e_prev) / dt
            e_prev = e
            motor.ctrl[0] = np.clip(u, -100.0, 100.0)
            for _ in range(sub):
                mujoco.mj_step(model, data)
            steps += sub
    return steps / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--population", type=int, default=100)
    ap.add_argument("--threads", type=int, default=0, help="0: all CPUs")
    ap.add_argument("--repeats", type=int, default=5, help="interleaved rounds; the best of each is kept")
    ap.add_argument("--campaign", action="store_true", help="also time the default CLI campaign")
    args = ap.parse_args()
    threads = args.threads or os.cpu_count()
    problem = MjcfPidProblem(
        MODEL,
        [LOOP],
        timestep=0.001,
        time_limit=4.0,
        goal={"state": "slider_to_cart/position", "target": 3.25},
        threads=threads,
        node_name="pid_controller",
    )
    genomes = problem.spec.uniform(np.random.default_rng(1), args.population)
    genomes[: args.population // 2] = [100.0, 10000.0, 0.0]  # half near the optimum: realistic late-run mix
    nstep = problem.ticks * problem.substeps

    # interleaved rounds, best of each: a busy machine slows all three alike
    rollout = evaluator = python_loop = named_loop = 0.0
    few = genomes[: max(4, args.population // 10)]
    for _ in range(args.repeats):
        rollout = max(rollout, bench_rollout(problem.model, args.population, nstep, threads, 1))
        evaluator = max(evaluator, bench_evaluator(problem, genomes, 1))
        python_loop = max(python_loop, bench_python_loop(problem, few))
        named_loop = max(named_loop, bench_named_loop(problem, few))

    print(
        f"gantry, population {args.population}, {threads} thread(s), timestep {problem.model.opt.timestep} s, {problem.substeps} substeps per control tick"
    )
    print(f"{'open-loop mujoco.rollout (engine limit)':<44} {rollout / 1e6:8.3f} M steps/s")
    print(f"{'evoframework evaluator (closed-loop PID)':<44} {evaluator / 1e6:8.3f} M steps/s")
    print(f"{'per-individual Python loop, lean (arrays)':<44} {python_loop / 1e6:8.3f} M steps/s")
    print(f"{'per-individual Python loop, named accessors':<44} {named_loop / 1e6:8.3f} M steps/s")
    print(f"evaluator / rollout limit          = {evaluator / rollout:5.2f}   (target >= 0.80)")
    print(f"evaluator / per-individual, lean   = {evaluator / python_loop:5.2f}   (target >= 4.00)")
    print(f"evaluator / per-individual, named  = {evaluator / named_loop:5.2f}")
    print(
        f"rollout limit / per-individual, lean = {rollout / python_loop:5.2f}   (no closed-loop evaluator can beat this ratio)"
    )
    if args.campaign:
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            proc = subprocess.run(
                [sys.executable, "-m", "evoframework", "hydra.run.dir=run"], cwd=tmp, capture_output=True, text=True
            )
            seconds = time.perf_counter() - t
        best = next((ln for ln in proc.stdout.splitlines() if ln.startswith("best fitness")), proc.stderr.strip())
        print(f"default campaign (python -m evoframework): {seconds:.1f} s wall (target <= 60 s); {best}")


if __name__ == "__main__":
    main()
