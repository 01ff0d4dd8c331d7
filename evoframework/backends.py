"""Evaluator backends beyond the in-process default.

:class:`ProcessPoolEvaluator` spreads a generation over worker processes: the
problem is sent to each worker once (pool initializer), each generation is cut
into a few large chunks (per-item submission costs milliseconds), and a worker
that crashes or hangs fails only its chunk -- after one retry on a fresh pool --
instead of the run. Because problems give every individual the same random
draws for a given seed (common random numbers), the result does not depend on
how the batch was chunked.
"""

from __future__ import annotations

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


class ProcessPoolEvaluator(Evaluator):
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
        super().__init__(problem, seed)
        self.workers = require_int("workers", workers if workers is not None else (os.cpu_count() or 1), minimum=1)
        self.chunks_per_worker = require_int("chunks_per_worker", chunks_per_worker, minimum=1)
        self.timeout = None if timeout is None else require_float("timeout", timeout, 0.0, strict_minimum=True)
        self.start_method = require_choice("start_method", start_method, ("spawn", "forkserver", "fork"))
        try:
            self._problem_bytes = pickle.dumps(problem, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:  # noqa: BLE001
            raise ConfigError("evaluator", f"the problem must be picklable to run in worker processes ({exc})") from None
        self._pool: cf.ProcessPoolExecutor | None = None
        self.restarts = 0

    def _ensure_pool(self) -> cf.ProcessPoolExecutor:
        if self._pool is None:
            self._pool = cf.ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=multiprocessing.get_context(self.start_method),
                initializer=_init_worker,
                initargs=(self._problem_bytes,),
            )
        return self._pool

    def _kill_pool(self) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        for proc in list(getattr(pool, "_processes", {}).values()):  # a hung worker ignores shutdown
            proc.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        self.restarts += 1

    def _run(self, genomes: np.ndarray, seed: int) -> EvaluationBatch:
        nchunks = min(len(genomes), self.workers * self.chunks_per_worker)
        chunks = np.array_split(genomes, max(nchunks, 1))
        results: list[EvaluationBatch | None] = [None] * len(chunks)
        for attempt in range(2):  # one retry on a fresh pool
            todo = [i for i, r in enumerate(results) if r is None]
            if not todo:
                break
            pool = self._ensure_pool()
            futures = {pool.submit(_evaluate_chunk, chunks[i], seed): i for i in todo}
            done, pending = cf.wait(futures, timeout=self.timeout)
            broken = bool(pending)
            for future in done:
                try:
                    results[futures[future]] = future.result()
                except Exception:  # noqa: BLE001 - a dead worker: retry the chunk
                    broken = True
            if broken:
                self._kill_pool()
        for i, r in enumerate(results):
            if r is None:
                why = "timed out" if self.timeout else "worker process died"
                results[i] = EvaluationBatch.failed(len(chunks[i]), f"chunk of {len(chunks[i])} {why} twice")
        return EvaluationBatch.concatenate(results)  # type: ignore[arg-type]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        super().close()

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_pool"] = None
        return state
