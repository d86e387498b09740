"""Where a sweep's chunks run: a local process pool (default: one process per core) or a Dask cluster.

Both run the same :func:`.sweep.run_task` on the same chunks (:func:`.sweep.tasks`), so they give the same numbers.
At most two chunks per worker slot are in flight: progress is reported as chunks finish, and a stop (``should_stop``
true, asked every 0.1 s) cancels what has not started and stops waiting, so the work ends within the chunks
running then (each well under a second, :data:`.sweep.FREQ_CHUNK_CELLS`, :data:`.sweep.TIME_CHUNK_LANE_SAMPLES`).

The local pool's processes are started with ``spawn`` (a forked copy of a threaded server can deadlock), live as
long as the interpreter (the first sweep pays their imports, about a second) and can run at a lower CPU priority
(``nice``): the server's pool runs at nice 10, so a sweep takes only the CPU its interactive analyses leave.
"""

from __future__ import annotations

import atexit
import concurrent.futures as cf
import multiprocessing
import os
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from . import cancel
from .sweep import SweepResult, SweepSpec, SweepTask, assemble, empty_arrays, place, run_task, tasks

POLL_S = 0.1
DASK_POLL_S = 0.005
IN_FLIGHT_PER_SLOT = 2


class Executor:
    """The loop shared by the executors; subclasses say how a task is submitted, waited for and cancelled."""

    where = ""

    def slots(self) -> int:  # pragma: no cover - abstract
        raise NotImplementedError

    def submit(self, task: SweepTask) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def wait_any(self, handles: list[Any], timeout_s: float) -> list[Any]:  # pragma: no cover - abstract
        raise NotImplementedError

    def result(self, handle: Any) -> dict[str, np.ndarray]:  # pragma: no cover - abstract
        raise NotImplementedError

    def cancel(self, handles: list[Any]) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def run(
        self,
        spec: SweepSpec,
        progress: Callable[[float], None] | None = None,
        should_stop: Callable[[], bool] | None = None,
    ) -> SweepResult:
        todo = iter(tasks(spec))
        flat = empty_arrays(spec)
        pending: dict[Any, SweepTask] = {}
        done_cells = 0
        window = max(1, IN_FLIGHT_PER_SLOT * self.slots())

        def fill() -> None:
            while len(pending) < window and (t := next(todo, None)) is not None:
                pending[self.submit(t)] = t

        try:
            fill()
            while pending:
                if should_stop is not None and should_stop():
                    self.cancel(list(pending))
                    pending.clear()
                    break
                for h in self.wait_any(list(pending), POLL_S):
                    t = pending.pop(h)
                    place(flat, t, self.result(h))
                    done_cells += t.stop - t.start
                    if progress is not None:
                        progress(done_cells / spec.cells)
                fill()
        except BaseException:
            self.cancel(list(pending))
            raise
        return assemble(spec, flat, done_cells, self.where)


def _init_process(nice: int, server_pid: int) -> None:
    """A pool process: at priority ``nice``, exiting when the process that started the pool is gone."""
    if nice > 0 and hasattr(os, "nice"):
        os.nice(nice)
    cancel.exit_with_parent(server_pid)


class LocalPool(Executor):
    """A process pool on this machine (``workers`` processes, default ``os.cpu_count()``) at CPU priority
    ``nice``; one per (workers, nice) for the interpreter's life (:func:`local_pool`)."""

    def __init__(self, workers: int | None = None, nice: int = 0):
        self.workers = max(1, workers or os.cpu_count() or 1)
        self.nice = nice
        self.where = f"local pool ({self.workers} process{'es' if self.workers != 1 else ''})"
        self._pool: cf.ProcessPoolExecutor | None = None
        self._lock = threading.Lock()

    def pool(self) -> cf.ProcessPoolExecutor:
        with self._lock:
            if self._pool is None:
                self._pool = cf.ProcessPoolExecutor(
                    self.workers,
                    mp_context=multiprocessing.get_context("spawn"),
                    initializer=_init_process,
                    initargs=(self.nice, os.getpid()),
                )
            return self._pool

    def slots(self) -> int:
        return self.workers

    def submit(self, task: SweepTask) -> cf.Future:
        try:
            return self.pool().submit(run_task, task)
        except cf.BrokenExecutor:  # a worker died (killed, out of memory): a fresh pool for this and later sweeps
            self.shutdown()
            return self.pool().submit(run_task, task)

    def wait_any(self, handles: list[Any], timeout_s: float) -> list[Any]:
        done, _ = cf.wait(handles, timeout=timeout_s, return_when=cf.FIRST_COMPLETED)
        return list(done)

    def result(self, handle: Any) -> dict[str, np.ndarray]:
        return handle.result()

    def cancel(self, handles: list[Any]) -> None:
        for h in handles:
            h.cancel()

    def shutdown(self, wait: bool = False) -> None:
        with self._lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=wait, cancel_futures=True)


class DaskExecutor(Executor):
    """A ``dask.distributed.Client``'s cluster: each chunk a task (``pure=False``); the workers need resetlab
    installed (the same version)."""

    def __init__(self, client: Any):
        self.client = client
        self.where = f"dask {getattr(client.scheduler, 'address', '')}".rstrip()

    def slots(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def submit(self, task: SweepTask) -> Any:
        return self.client.submit(run_task, task, pure=False)

    def wait_any(self, handles: list[Any], timeout_s: float) -> list[Any]:
        # the futures' own state (distributed.wait would look for a default client, which this one need not be)
        deadline = time.monotonic() + timeout_s
        while True:
            done = [h for h in handles if h.done()]
            if done or time.monotonic() >= deadline:
                return done
            time.sleep(DASK_POLL_S)

    def result(self, handle: Any) -> dict[str, np.ndarray]:
        return handle.result()

    def cancel(self, handles: list[Any]) -> None:
        if handles:
            self.client.cancel(handles)


_POOLS: dict[tuple[int, int], LocalPool] = {}
_POOLS_LOCK = threading.Lock()


def local_pool(workers: int | None = None, nice: int = 0) -> LocalPool:
    """The interpreter's pool of ``workers`` processes at priority ``nice`` (started on first use)."""
    n = max(1, workers or os.cpu_count() or 1)
    with _POOLS_LOCK:
        pool = _POOLS.get((n, nice))
        if pool is None:
            pool = _POOLS[(n, nice)] = LocalPool(n, nice)
        return pool


@atexit.register
def _shutdown_pools() -> None:
    """Stop the pools' processes before the interpreter tears down the modules their executor's callbacks use."""
    with _POOLS_LOCK:
        pools = list(_POOLS.values())
        _POOLS.clear()
    for pool in pools:
        pool.shutdown(wait=True)


def executor_for(client: Any = None, workers: int | None = None) -> Executor:
    """The Dask executor of ``client`` when given, else the local pool."""
    if client is not None:
        if not hasattr(client, "submit") or not hasattr(client, "nthreads"):
            raise TypeError(f"client must be a dask.distributed.Client, got {type(client).__name__}")
        return DaskExecutor(client)
    return local_pool(workers)


def connect(address: str, timeout_s: float = 10.0) -> Any:
    """A ``dask.distributed.Client`` of the scheduler at ``address`` (``tcp://host:8786``)."""
    from distributed import Client

    return Client(address, timeout=timeout_s, set_as_default=False)


def wait_until(deadline_s: float) -> Callable[[], bool]:
    """A ``should_stop`` that is true once ``time.monotonic()`` passes ``deadline_s``."""
    return lambda: time.monotonic() > deadline_s
