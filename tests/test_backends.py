"""Parallel evaluator backends: same numbers as in-process, and faults cost only a retry."""

from __future__ import annotations

import os

import numpy as np
import pytest

from evoframework import EvaluationBatch, Evaluator, FinishReason, GenomeSpec, Problem
from evoframework.backends import ProcessPoolEvaluator, RayEvaluator

from conftest import GANTRY_GOAL, GANTRY_LOOP


def gantry_problem():
    from evoframework.problems.gantry import MODEL
    from evoframework.problems.mjcf_pid import MjcfPidProblem

    return MjcfPidProblem(MODEL, [GANTRY_LOOP], goal=GANTRY_GOAL, time_limit=1.0, threads=1)


class Fragile(Problem):
    """Kills its own worker process on genomes with x > 0.9, hangs on x < -0.9 (in a worker only)."""

    def __init__(self):
        self.spec = GenomeSpec.from_bounds({"x": [-1.0, 1.0]})
        self.home = os.getpid()

    def evaluate(self, genomes, seed):
        if os.getpid() != self.home:
            if (genomes[:, 0] > 0.9).any():
                os._exit(13)
            if (genomes[:, 0] < -0.9).any():
                import time

                time.sleep(60)
        return EvaluationBatch(genomes[:, 0] ** 2, np.full(len(genomes), FinishReason.TIME_LIMIT_REACHED))


def test_process_pool_equals_in_process_and_survives_a_dying_worker():
    problem = gantry_problem()
    genomes = problem.spec.uniform(np.random.default_rng(0), 12)
    expected = Evaluator(problem, seed=5).evaluate(genomes)
    with ProcessPoolEvaluator(problem, seed=5, workers=2, chunks_per_worker=2) as pool:
        got = pool.evaluate(genomes)
        np.testing.assert_array_equal(got.fitness, expected.fitness)
        np.testing.assert_array_equal(got.reason, expected.reason)
        np.testing.assert_array_equal(got.metrics["iae"], expected.metrics["iae"])

    fragile = Fragile()
    x = np.array([[0.1], [0.2], [0.95], [0.3]])
    with ProcessPoolEvaluator(fragile, workers=2, chunks_per_worker=2, timeout=20) as pool:
        r = pool.evaluate(x)
        # the chunk holding 0.95 killed its worker twice; the other chunks came back
        assert np.isnan(r.fitness[2]) and r.reason[2] == FinishReason.CRITICAL_FAILURE
        np.testing.assert_allclose(r.fitness[[0, 1]], [0.01, 0.04])
        assert pool.restarts >= 1 and any("lost its worker" in e or "twice" in e for e in r.errors)
        # and the pool works again afterwards
        np.testing.assert_allclose(pool.evaluate(np.array([[0.5], [0.6]])).fitness, [0.25, 0.36])


def test_process_pool_timeout_fails_only_the_hung_chunk():
    with ProcessPoolEvaluator(Fragile(), workers=2, chunks_per_worker=1) as pool:
        pool.evaluate(np.array([[0.1], [0.2]]))  # start the workers untimed: a loaded CI machine spawns slowly
        pool.timeout = 3.0
        r = pool.evaluate(np.array([[0.1], [-0.95]]))
        assert r.fitness[0] == pytest.approx(0.01)
        assert np.isnan(r.fitness[1]) and "timed out" in r.errors[0]


@pytest.fixture(scope="module")
def ray_local():
    import ray  # in the test extra: a missing Ray fails here rather than skipping

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield ray
    ray.shutdown()


def test_ray_equals_in_process_and_replaces_a_killed_actor(ray_local):
    problem = gantry_problem()
    genomes = problem.spec.uniform(np.random.default_rng(1), 10)
    expected = Evaluator(problem, seed=2).evaluate(genomes)
    ev = RayEvaluator(problem, seed=2, workers=2)
    try:
        np.testing.assert_array_equal(ev.evaluate(genomes).fitness, expected.fitness)
        # kill one actor between generations: its chunk fails, is retried on fresh actors
        ray_local.kill(ev._actors[0], no_restart=True)
        again = Evaluator(problem, seed=3).evaluate(genomes)
        ev.set_state(Evaluator(problem, seed=3).get_state())
        np.testing.assert_array_equal(ev.evaluate(genomes).fitness, again.fitness)
        assert ev.restarts == 1
    finally:
        ev.close()
