"""Sweeps for real: Hydra's basic sweeper with failing jobs, the Optuna sweeper, the joblib launcher."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import signal

import pytest
import yaml
from test_cli import FAST, evo

QUIET = ["plot=false", "replay=false", "progress=off"]


@pytest.mark.slow  # subprocesses
def test_failed_jobs_are_listed_and_the_rest_run_in_job_order(tmp_path):
    # 12 jobs (lexicographic order would be 0, 1, 10, 11, 2, ...), every other one bad input,
    # in nested job folders (hydra.sweep.subdir with a slash)
    proc = evo(
        [
            "-m",
            "seed=range(0,6)",
            "strategy.population_size=10,0",
            "hydra.sweep.dir=sweep",
            "hydra.sweep.subdir=nested/${hydra.job.num}",
        ]
        + QUIET
        + FAST[1:],
        tmp_path,
    )
    # every job ran and the summary lists them, but the sweep says it had failures: bad input's code
    assert proc.returncode == 2, proc.stderr
    rows = list(csv.DictReader(open(tmp_path / "sweep" / "summary.csv")))
    assert [r["job"] for r in rows] == [f"nested/{i}" for i in range(12)]
    good, bad = rows[0::2], rows[1::2]
    assert all(r["status"] == "finished" and float(r["fitness"]) > 0 for r in good)
    assert all("strategy.population_size=10" in r["overrides"] for r in good)
    for r in bad:
        assert r["status"] == "failed" and r["success"] == "False"
        assert "strategy.population_size=0" in r["overrides"]
        assert r["message"] == "strategy.population_size: must be an integer >= 1, got 0", r["message"]
    assert "sweep summary (12 runs, 6 failed)" in proc.stdout
    assert (tmp_path / "sweep" / "summary.png").is_file()
    failure = json.loads((tmp_path / "sweep" / "nested" / "1" / "failed.json").read_text())
    assert failure["exit_code"] == 2 and failure["job"] == 1


@pytest.mark.slow  # subprocesses
def test_optuna_sweep_tunes_two_ga_hyperparameters(tmp_path):
    proc = evo(
        [
            "-m",
            "hydra/sweeper=optuna",
            "hydra.sweeper.n_trials=5",
            "hydra.sweeper.direction=minimize",
            "hydra.sweeper.sampler.seed=0",
            "hydra.sweeper.storage=sqlite:///optuna.db",
            "hydra.sweeper.study_name=gantry",
            "strategy.mutation.rate=interval(0.05,0.5)",
            "strategy.population_size=int(interval(6,12))",
            "hydra.sweep.dir=opt",
        ]
        + QUIET
        + FAST[1:],
        tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    best = yaml.safe_load((tmp_path / "opt" / "optimization_results.yaml").read_text())
    assert set(best["best_params"]) == {"strategy.mutation.rate", "strategy.population_size"}
    rows = list(csv.DictReader(open(tmp_path / "opt" / "summary.csv")))
    assert len(rows) == 5 and all(r["status"] == "finished" for r in rows)
    fitness = [float(r["fitness"]) for r in rows]
    # the sweeper minimised the value each job returned: the run's best fitness
    assert best["best_value"] == pytest.approx(min(fitness), rel=1e-12)
    winner = rows[fitness.index(min(fitness))]["overrides"]
    assert f"strategy.population_size={best['best_params']['strategy.population_size']}" in winner
    # the study lives in the sqlite storage (needs sqlalchemy < 2 with optuna 2.x)
    import optuna

    study = optuna.load_study(study_name="gantry", storage=f"sqlite:///{tmp_path / 'optuna.db'}")
    assert len(study.trials) == 5 and math.isclose(study.best_value, best["best_value"])


@pytest.mark.slow  # subprocesses
def test_joblib_launcher_with_the_process_pool(tmp_path):
    from test_gantry import unstable_gantry

    unstable = unstable_gantry(tmp_path, 'ctrlrange="-100 100"', 'ctrlrange="-100 100" gear="1e200"').model_path
    proc = evo(
        [
            "-m",
            "hydra/launcher=joblib",
            "hydra.launcher.n_jobs=2",
            "evaluator=process_pool",
            "evaluator.workers=2",
            f"problem.model=pkg://evoframework.problems.gantry/gantry.xml,{unstable}",
            "hydra.sweep.dir=jl",
        ]
        + QUIET
        + FAST,
        tmp_path,
    )
    # job 1's model is unstable: every evaluation fails, that job stops by failures (3), the sweep exits 3
    assert proc.returncode == 3, proc.stderr
    rows = list(csv.DictReader(open(tmp_path / "jl" / "summary.csv")))
    assert [r["status"] for r in rows] == ["finished", "failed"], rows
    assert "mjWARN_BADQACC" in rows[1]["message"]
    assert json.loads((tmp_path / "jl" / "1" / "failed.json").read_text())["exit_code"] == 3
    # the run's diagnostics are logged: the failure summary is in the job's run.log, not only on the console
    assert (
        "[WARNING] - failed evaluations: 10 of 10 (mjWARN_BADQACC x10)"
        in (tmp_path / "jl" / "1" / "run.log").read_text()
    )
    history = list(csv.DictReader(open(tmp_path / "jl" / "0" / "history.csv")))
    assert len(history) == 4 and all(int(r["failed"]) == 0 for r in history)  # the pool evaluated everything


@pytest.mark.slow  # subprocesses
def test_optuna_sweep_with_failed_trials_finishes_and_exits_non_zero(tmp_path):
    # a failed job used to return NaN, which made hydra-optuna-sweeper 1.3 tell the trial twice and crash
    proc = evo(
        [
            "-m",
            "hydra/sweeper=optuna",
            "hydra.sweeper.n_trials=3",
            "hydra.sweeper.sampler.seed=0",
            "strategy.population_size=choice(0,6)",
            "campaign.generations=2",
            "problem.time_limit=0.5",
            "problem.threads=1",
            "hydra.sweep.dir=opt",
        ]
        + QUIET,
        tmp_path,
    )
    rows = list(csv.DictReader(open(tmp_path / "opt" / "summary.csv")))
    assert len(rows) == 3
    for r in rows:
        assert r["status"] == ("failed" if "strategy.population_size=0" in r["overrides"] else "finished"), r
    assert {r["status"] for r in rows} == {"failed", "finished"}  # seed 0 draws both
    assert proc.returncode == 2, proc.stderr
    best = yaml.safe_load((tmp_path / "opt" / "optimization_results.yaml").read_text())
    assert best["best_value"] == pytest.approx(min(float(r["fitness"]) for r in rows if r["fitness"]), rel=1e-12)


def _children(pid: int) -> list[int]:
    try:
        return [int(p) for p in open(f"/proc/{pid}/task/{pid}/children").read().split()]
    except OSError:
        return []


@pytest.mark.slow  # subprocesses
def test_submitit_requeued_job_resumes_from_its_checkpoint(tmp_path):
    """A preempted job (SIGUSR2, what Slurm sends before it requeues) continues, not restarts.

    submitit's local executor runs the job under the same signal handling as on
    Slurm: the signal makes submitit checkpoint the job (Hydra's launcher
    resubmits it with the same arguments) and start it again in the same folder.
    """
    import subprocess
    import sys
    import time

    from test_cli import clean_env

    args = [
        "-m",
        "hydra/launcher=submitit_local",
        "hydra.sweep.dir=sub",
        "seed=0",
        "strategy.population_size=10",
        "campaign.generations=60",
        "problem.time_limit=1.0",
        "problem.threads=1",
    ] + QUIET
    proc = subprocess.Popen(
        [sys.executable, "-m", "evoframework", *args],
        cwd=tmp_path,
        env=clean_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    history = tmp_path / "sub" / "0" / "history.csv"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and (not history.is_file() or len(history.read_text().splitlines()) < 6):
            time.sleep(0.1)
        assert history.is_file(), "the job never started"
        controllers = [int(p.name) for p in (tmp_path / "sub" / ".submitit").iterdir() if p.name.isdigit()]
        tasks = [child for pid in controllers for child in _children(pid)]
        assert len(tasks) == 1, (controllers, tasks)
        os.kill(tasks[0], signal.SIGUSR2)  # the process this test started (via submitit), by its pid
        out, err = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    log = (tmp_path / "sub" / "0" / "run.log").read_text()
    resumed = re.search(r"resuming \S+ at generation (\d+)", log)
    assert resumed and int(resumed.group(1)) > 0, log[-2000:]
    rows = list(csv.DictReader(open(history)))
    assert [int(r["generation"]) for r in rows] == list(range(60))  # every generation once
    result = json.loads((tmp_path / "sub" / "0" / "result.json").read_text())
    assert result["evaluations"] == 600 and result["generations_run"] == 60
