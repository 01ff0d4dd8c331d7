"""Evaluator backends beyond the in-process default.

Both split a generation into a few large chunks (per-item submission costs
milliseconds), send the problem to each worker once, and survive faults: a
worker that crashes or hangs fails only its chunks -- after one retry on fresh
workers -- instead of the run. Because problems give every individual the same
random draws for a given seed (common random numbers), results do not depend
on how the batch was chunked.

* :class:`ProcessPoolEvaluator` -- worker processes on this machine.
* :class:`RayEvaluator` -- Ray actors, on this machine or a cluster
  (``pip install "evoframework[ray]"``).
"""

from __future__ import annotations

import abc
import concurrent.futures as cf
import multiprocessing
import os
import pickle
from typing import Any

import numpy as np

from evoframework.errors import ConfigError, require_choice, require_float, require_int
from evoframework.evaluation import EvaluationBatch, Evaluator, Problem, guarded_evaluate

_WORKER_PROBLEM: Problem | None = None


def _init_worker(problem_bytes: bytes) -> None:
    global _WORKER_PROBLEM
    _WORKER_PROBLEM = pickle.loads(problem_bytes)


def _evaluate_chunk(genomes: np.ndarray, seed: int) -> EvaluationBatch:
    assert _WORKER_PROBLEM is not None, "worker was not initialised with a problem"
    return guarded_evaluate(_WORKER_PROBLEM, genomes, seed)


class ChunkedEvaluator(Evaluator):
    """Shared chunking, retry and failure bookkeeping of the parallel backends.

    Subclasses implement :meth:`_evaluate_chunks` (run some chunks, return the
    ones that came back) and :meth:`_reset_workers` (replace broken workers).
    """

    def __init__(self, problem: Problem, seed: int | None, workers: int | None, chunks_per_worker: int, timeout: float | None):
        super().__init__(problem, seed)
        self.workers = None if workers is None else require_int("workers", workers, minimum=1)
        self.chunks_per_worker = require_int("chunks_per_worker", chunks_per_worker, minimum=1)
        self.timeout = None if timeout is None else require_float("timeout", timeout, 0.0, strict_minimum=True)
        try:
            self._problem_bytes = pickle.dumps(problem, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:  # noqa: BLE001
            raise ConfigError("evaluator", f"the problem must be picklable to run in worker processes ({exc})") from None
        self.restarts = 0  #: times the workers were replaced after a fault

    def _run(self, genomes: np.ndarray, seed: int) -> EvaluationBatch:
        nchunks = min(len(genomes), self._worker_count() * self.chunks_per_worker)
        chunks = np.array_split(genomes, max(nchunks, 1))
        results: dict[int, EvaluationBatch] = {}
        for _attempt in range(2):  # one retry on fresh workers
            todo = {i: c for i, c in enumerate(chunks) if i not in results}
            if not todo:
                break
            done = self._evaluate_chunks(todo, seed)
            results.update(done)
            if len(done) < len(todo):
                self._reset_workers()
                self.restarts += 1
        why = "timed out" if self.timeout else "lost its worker"
        parts = [
            results.get(i) or EvaluationBatch.failed(len(c), f"chunk of {len(c)} {why} twice") for i, c in enumerate(chunks)
        ]
        return EvaluationBatch.concatenate(parts)

    @abc.abstractmethod
    def _worker_count(self) -> int:
        """Workers available (sets the number of chunks)."""

    @abc.abstractmethod
    def _evaluate_chunks(self, chunks: dict[int, np.ndarray], seed: int) -> dict[int, EvaluationBatch]:
        """Evaluate the chunks; return those that finished (within the timeout)."""

    @abc.abstractmethod
    def _reset_workers(self) -> None:
        """Drop every worker; the next call starts fresh ones."""

    def __getstate__(self) -> dict[str, Any]:
        raise TypeError(f"{type(self).__name__} holds live workers and is not picklable")


class ProcessPoolEvaluator(ChunkedEvaluator):
    """Evaluate chunks of the population in worker processes.

    Args:
        problem, seed: as :class:`~evoframework.evaluation.Evaluator`.
        workers: processes (``None``: one per CPU).
        chunks_per_worker: chunks each worker gets per generation; more than
            1 balances uneven simulation times.
        timeout: seconds a generation may take before its unfinished chunks
            count as failed and the pool is replaced (``None``: wait forever).
        start_method: ``spawn`` (safe with threaded engines), ``forkserver`` or ``fork``.
    """

    def __init__(
        self,
        problem: Problem,
        seed: int | None = 0,
        workers: int | None = None,
        chunks_per_worker: int = 1,
        timeout: float | None = None,
        start_method: str = "spawn",
    ):
        super().__init__(problem, seed, workers or os.cpu_count() or 1, chunks_per_worker, timeout)
        self.start_method = require_choice("start_method", start_method, ("spawn", "forkserver", "fork"))
        self._pool: cf.ProcessPoolExecutor | None = None

    def _worker_count(self) -> int:
        return self.workers

    def _evaluate_chunks(self, chunks, seed):
        if self._pool is None:
            self._pool = cf.ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=multiprocessing.get_context(self.start_method),
                initializer=_init_worker,
                initargs=(self._problem_bytes,),
            )
        futures = {self._pool.submit(_evaluate_chunk, c, seed): i for i, c in chunks.items()}
        finished, _pending = cf.wait(futures, timeout=self.timeout)
        done = {}
        for future in finished:
            try:
                done[futures[future]] = future.result()
            except Exception:  # noqa: BLE001 - a dead worker: the chunk is retried
                pass
        return done

    def _reset_workers(self) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        for proc in list(getattr(pool, "_processes", {}).values()):  # a hung worker ignores shutdown
            proc.terminate()
        pool.shutdown(wait=False, cancel_futures=True)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        super().close()


class RayEvaluator(ChunkedEvaluator):
    """Evaluate chunks on Ray actors, each holding the problem (sent once, via the object store).

    Args:
        problem, seed: as :class:`~evoframework.evaluation.Evaluator`.
        address: Ray cluster address (``auto``, ``ray://host:10001``); ``None``
            starts a local Ray on this machine.
        workers: actors (``None``: one per CPU of the cluster).
        cpus_per_worker: CPUs each actor reserves (a MuJoCo problem with
            ``threads: 2`` wants 2).
        chunks_per_worker, timeout: as :class:`ProcessPoolEvaluator`.
    """

    def __init__(
        self,
        problem: Problem,
        seed: int | None = 0,
        address: str | None = None,
        workers: int | None = None,
        cpus_per_worker: float = 1.0,
        chunks_per_worker: int = 1,
        timeout: float | None = None,
    ):
        super().__init__(problem, seed, workers, chunks_per_worker, timeout)
        try:
            import ray
        except ImportError:
            raise ConfigError("evaluator", 'the ray backend needs Ray: pip install "evoframework[ray]"') from None
        self._ray = ray
        self.cpus_per_worker = require_float("cpus_per_worker", cpus_per_worker, 0.0, strict_minimum=True)
        self._started_ray = False
        if not ray.is_initialized():
            ray.init(address=address, include_dashboard=False, log_to_driver=False, configure_logging=False)
            self._started_ray = True
        if self.workers is None:
            self.workers = max(1, int(ray.cluster_resources().get("CPU", 1) // self.cpus_per_worker))
        self._problem_ref = ray.put(self._problem_bytes)
        self._actors: list[Any] = []

    def _worker_count(self) -> int:
        return self.workers

    def _ensure_actors(self) -> list[Any]:
        if not self._actors:
            actor = self._ray.remote(num_cpus=self.cpus_per_worker, max_restarts=0)(_RayWorker)
            self._actors = [actor.remote(self._problem_ref) for _ in range(self.workers)]
        return self._actors

    def _evaluate_chunks(self, chunks, seed):
        ray = self._ray
        actors = self._ensure_actors()
        refs = {actors[k % len(actors)].evaluate.remote(c, seed): i for k, (i, c) in enumerate(chunks.items())}
        ready, _pending = ray.wait(list(refs), num_returns=len(refs), timeout=self.timeout)
        done = {}
        for ref in ready:
            try:
                done[refs[ref]] = ray.get(ref)
            except Exception:  # noqa: BLE001 - RayActorError and friends: retried on new actors
                pass
        return done

    def _reset_workers(self) -> None:
        for actor in self._actors:
            self._ray.kill(actor, no_restart=True)
        self._actors = []

    def close(self) -> None:
        self._reset_workers()
        if self._started_ray:
            self._ray.shutdown()
            self._started_ray = False
        super().close()


class _RayWorker:
    """Ray actor body: unpickles the problem once, then evaluates chunks."""

    def __init__(self, problem_bytes: bytes):
        self.problem = pickle.loads(problem_bytes)

    def evaluate(self, genomes: np.ndarray, seed: int) -> EvaluationBatch:
        return guarded_evaluate(self.problem, genomes, seed)

    def pid(self) -> int:
        return os.getpid()
