"""Where a sweep's runs execute: local worker processes (the default, no set-up) or a Dask cluster.

Both take the runs still to do, cut them into batches (about eight per worker, so the last batches balance
the load and the results arrive steadily) and yield each batch's outcomes as it finishes, in finishing order.
"""

from __future__ import annotations

import math
import multiprocessing
import os
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

from vsredund.config import Scenario
from vsredund.errors import VsredundError
from vsredund.sweep.engine import Runner, prepare_worker
from vsredund.sweep.worker import Outcome, failed, run_batch

__all__ = ["Backend", "DaskBackend", "LocalBackend", "batches_of"]

Item = tuple[str, Scenario]  # (run_id, scenario)
MAX_BATCH = 32
POOL_RESTARTS = 3  # local: a pool whose worker died is restarted this often before its runs count as errors
DASK_RETRIES = 2  # dask: a batch whose task raised (not a run: those are recorded) is resubmitted this often
# LP_NUM_THREADS: the software rasteriser's (llvmpipe's) threads, read when a process makes its first GL
# context. Measured side by side (docs: *Rendered images*): at 640x480 with 4x MSAA, 1 or 2 threads gave the
# same best iteration, alone (9.0 / 9.0 ms) and as two concurrent workers (12.2 / 9.8 ms best of 3 rounds, the
# rounds spreading 12-21 ms either way) on this 2-core machine under a load of ~7: no measurable gain from a
# second thread, so a worker keeps to its one core like BLAS; a single run keeps llvmpipe's default (one
# thread per core).
_ONE_THREAD = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "LP_NUM_THREADS")


class Backend(Protocol):
    def start(self, runner: Runner) -> None:
        """Begin what takes time before the first run (worker processes, a connection): called before the
        sweep's plan is made, so the two overlap."""

    def run(self, items: Sequence[Item], runner: Runner) -> Iterator[list[Outcome]]: ...

    def close(self) -> None:
        """Release the workers or the connection (after the last run, or on an error or an interrupt)."""


def batches_of(items: Sequence[Item], workers: int) -> list[list[Item]]:
    size = max(1, min(MAX_BATCH, math.ceil(len(items) / (8 * max(1, workers)))))
    return [list(items[i : i + size]) for i in range(0, len(items), size)]


class LocalBackend:
    """`workers` processes that live for the whole sweep (started with spawn: no state inherited by fork).
    Each runs :func:`prepare_worker` once when it starts, i.e. while the parent is still making the plan."""

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise VsredundError(f"--workers must be >= 1, got {workers}")
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None

    def start(self, runner: Runner) -> None:
        # one worker is one core: a BLAS thread pool per worker would oversubscribe the machine
        for name in _ONE_THREAD:
            os.environ.setdefault(name, "1")
        self._pool = self._new_pool(runner)
        for _ in range(self.workers):  # a task per worker makes the pool start every process now
            self._pool.submit(os.getpid)

    def _new_pool(self, runner: Runner) -> ProcessPoolExecutor:
        context = multiprocessing.get_context("spawn")
        return ProcessPoolExecutor(self.workers, mp_context=context, initializer=prepare_worker, initargs=(runner,))

    def run(self, items: Sequence[Item], runner: Runner) -> Iterator[list[Outcome]]:
        pending = dict(enumerate(batches_of(items, self.workers)))
        for _attempt in range(1 + POOL_RESTARTS):
            if not pending:
                return
            if self._pool is None:
                self.start(runner)
            assert self._pool is not None
            futures = {self._pool.submit(run_batch, batch, runner): index for index, batch in pending.items()}
            try:
                for future in as_completed(futures):
                    outcomes = future.result()
                    del pending[futures[future]]
                    yield outcomes
            except BrokenProcessPool:  # a worker died (killed, out of memory): restart the pool
                self.close()
                continue
        for batch in pending.values():
            yield [failed(run_id, f"worker process died {1 + POOL_RESTARTS} times") for run_id, _ in batch]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class DaskBackend:
    """Submits the batches to a running Dask distributed scheduler. A worker that dies takes its task with it;
    the scheduler reschedules the task on another worker (up to its ``distributed.scheduler.allowed-failures``,
    3 by default), and a task that still fails is recorded as errors."""

    def __init__(self, address: str, connect_timeout_s: float = 10.0) -> None:
        self.address = address
        self.connect_timeout_s = connect_timeout_s
        self._client: Any = None

    def start(self, runner: Runner) -> None:
        """Connect now: an unreachable scheduler is refused before the plan is made."""
        try:
            from distributed import Client
        except ImportError:
            raise VsredundError("--scheduler needs Dask distributed: pip install 'vsredund[distributed]'") from None
        try:
            self._client = Client(self.address, timeout=self.connect_timeout_s)
        except (OSError, TimeoutError) as exc:
            raise VsredundError(f"cannot connect to the Dask scheduler at {self.address}: {exc}") from None

    def run(self, items: Sequence[Item], runner: Runner) -> Iterator[list[Outcome]]:
        from distributed import as_completed

        if self._client is None:
            self.start(runner)
        client = self._client
        threads = max(1, sum(client.nthreads().values()))
        batches = batches_of(items, threads)
        futures: dict[Any, list[Item]] = {
            client.submit(run_batch, batch, runner, pure=False, retries=DASK_RETRIES): batch for batch in batches
        }
        for future in as_completed(futures):
            try:
                yield future.result()
            except Exception as exc:  # e.g. KilledWorker: the task's workers died too often
                message = f"dask: {type(exc).__name__}: {exc}"
                yield [failed(run_id, message) for run_id, _ in futures[future]]

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None
