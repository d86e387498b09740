"""Analyses on every core: the per-controller analyses of a request computed in worker processes.

The numerics are bound by the interpreter (many small numpy calls), so threads share one core; worker processes use
all of them. An analysis request's controllers that are not in the analyses cache go in one batch per worker, the
heaviest first to the worker with the least work queued (each worker a process of its own with its own executor);
each controller's answer comes back as JSON bytes, which the request's thread answers as parts of one document. What a
worker receives is the controller's and the plant's request models and the grid (it compiles them, kept in its own
caches); what it returns is the bytes of :func:`.compute.analysis_result` (a file in memory above
:data:`FILE_BYTES`), or the refusal of the core.

Only analyses with margins or closed loops estimated at most :attr:`.compute.Computations.SERIAL_WORK_S` go to the
workers: a started batch cannot be cancelled, and these finish in well under a second. The others run in the
request's thread (cancellable at each controller). A worker that died (killed, out of memory) is replaced and its
controllers are computed in the request's thread.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import tempfile
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from ..core import cancel
from ..core.errors import ResetLabError

_log = logging.getLogger("resetlab")

#: the cache budget of each worker process (:data:`resetlab.core.cache.CACHE_BYTES`): its decompositions and
#: compiled systems; the answers are cached in the server's process
WORKER_CACHE_BYTES = 64 * 1024 * 1024
POLL_S = 0.05
FILE_BYTES = 64 * 1024
SPOOL_DIR = "/dev/shm" if os.path.isdir("/dev/shm") else None  # None: the system's temporary directory


def _init_worker(server_pid: int) -> None:
    """Before a worker imports the numerics: its caches' budget (each cache takes its share when created); Ctrl+C
    in the server's terminal stops the server, which stops its workers (they would print a traceback each); a
    worker exits when its server is gone."""
    from ..core import cache

    cache.CACHE_BYTES = WORKER_CACHE_BYTES
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    cancel.exit_with_parent(server_pid)


def _ready() -> bool:
    """A worker's first task: load the numerics and run what a first analysis would load or compile."""
    import numpy as np

    from ..core.analysis import analyze
    from ..core.params import PRESETS
    from ..core.plants import stage_plant
    from ..core.presets import preset

    plant = stage_plant()
    for p in PRESETS:
        analyze(preset(p), plant, np.array([1.0, 150.0]), 3, with_closed_loop=True)
    return True


def run_task(fn: Callable[..., bytes], args: tuple[Any, ...]) -> tuple[str, Any]:
    """``fn(*args)``: ("ok", bytes), or ("refused", (message, field)) for a core error (exceptions of the core do
    not all survive pickling with their fields)."""
    try:
        return "ok", fn(*args)
    except ResetLabError as exc:
        return "refused", (str(exc), exc.field)


def _in_worker(fn: Callable[..., bytes], args: tuple[Any, ...]) -> tuple[str, Any]:
    """:func:`run_task` in a worker; an answer of :data:`FILE_BYTES` or more comes back as a file in memory
    (:data:`SPOOL_DIR`, tmpfs) that the server's process reads and removes, instead of through the result pipe,
    whose pickling and chunked copies cost the server's process several times more."""
    status, value = run_task(fn, args)
    if status != "ok" or len(value) < FILE_BYTES:
        return status, value
    fd, path = tempfile.mkstemp(prefix="resetlab-", dir=SPOOL_DIR)
    with os.fdopen(fd, "wb") as out:
        out.write(value)
    return "file", path


def _batch(fn: Callable[..., bytes], tasks: list[tuple[Any, ...]]) -> list[tuple[str, Any]]:
    return [_in_worker(fn, args) for args in tasks]


def _discard(fut: Future) -> None:
    """Remove the answer files of a batch nobody waits for any more."""
    if not fut.cancelled() and fut.exception() is None:
        for status, value in fut.result():
            if status == "file":
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(value)


def _collect(result: tuple[str, Any]) -> tuple[str, Any]:
    status, value = result
    if status != "file":
        return result
    try:
        with open(value, "rb") as f:
            return "ok", f.read()
    finally:
        os.unlink(value)


class AnalysisWorkers:
    """``count`` worker processes (spawned, so that no thread state is inherited), started by :meth:`start`."""

    def __init__(self, count: int):
        self.count = count
        self.executors: list[ProcessPoolExecutor | None] = [None] * count
        self.queued = [0.0] * count  # the weight of the tasks queued on each worker
        self.lock = threading.Lock()
        self.ready = threading.Event()
        self.closed = threading.Event()  # shut down: a start still under way stops its workers again

    def start(self) -> None:
        """Spawn the workers and wait for each to load the numerics (about as long as the server's warm-up)."""
        for i in range(self.count):
            self.executors[i] = self._spawn()
        futures = [ex.submit(_ready) for ex in self.executors if ex is not None]
        for f in futures:
            f.result()
        if self.closed.is_set():
            self.shutdown()
            return
        self.ready.set()

    @staticmethod
    def _spawn() -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            1, mp_context=multiprocessing.get_context("spawn"), initializer=_init_worker, initargs=(os.getpid(),)
        )

    def map(
        self, fn: Callable[..., bytes], tasks: Sequence[tuple[Any, ...]], weights: Sequence[float]
    ) -> list[tuple[str, Any]]:
        """``run_task(fn, args)`` for each task, the results in the tasks' order. The tasks go in one batch per
        worker, the heaviest first to the worker with the least work (``weights``, plus the work already queued
        there by other requests). :func:`resetlab.core.cancel.check` is polled while waiting (batches not started
        are then cancelled); the tasks of a worker that died run here."""
        order = sorted(range(len(tasks)), key=lambda k: -weights[k])
        with self.lock:
            load = list(self.queued)
            groups: list[list[int]] = [[] for _ in range(self.count)]
            for k in order:
                i = min(range(self.count), key=load.__getitem__)
                groups[i].append(k)
                load[i] += weights[k]
            for i, g in enumerate(groups):
                self.queued[i] += sum(weights[k] for k in g)
            placed = [(i, g, self._submit(i, fn, [tasks[k] for k in g])) for i, g in enumerate(groups) if g]
        out: list[tuple[str, Any] | None] = [None] * len(tasks)
        collected = 0
        try:
            for i, g, fut in placed:
                while True:
                    cancel.check()
                    try:
                        results = fut.result(timeout=POLL_S)
                        break
                    except TimeoutError:
                        continue
                    except BrokenProcessPool:
                        self._replace(i)
                        results = [run_task(fn, tasks[k]) for k in g]
                        break
                for k, r in zip(g, results, strict=True):
                    out[k] = _collect(r)
                collected += 1
        except cancel.Cancelled:
            for _, _, fut in placed[collected:]:  # not started: dropped; running or done: their files removed
                if not fut.cancel():
                    fut.add_done_callback(_discard)
            raise
        finally:
            with self.lock:
                for i, g, _ in placed:
                    self.queued[i] -= sum(weights[k] for k in g)
        return [r for r in out if r is not None]

    def _submit(self, i: int, fn: Callable[..., bytes], batch: list[tuple[Any, ...]]) -> Future:
        ex = self.executors[i]
        try:
            return ex.submit(_batch, fn, batch) if ex is not None else _failed()
        except BrokenProcessPool:  # found dead by an earlier request
            return _failed()

    def _replace(self, i: int) -> None:
        with self.lock:
            ex = self.executors[i]
            if ex is None or not getattr(ex, "_broken", False):
                return
            _log.error("analysis worker %d died; starting another", i)
            self.executors[i] = self._spawn()
        ex.shutdown(wait=False, cancel_futures=True)

    def shutdown(self) -> None:
        """Stop the workers (each after the batch it runs) and wait for them."""
        self.closed.set()
        self.ready.clear()
        for i, ex in enumerate(self.executors):
            if ex is not None:
                ex.shutdown(wait=True, cancel_futures=True)
                self.executors[i] = None


def _failed() -> Future:
    f: Future = Future()
    f.set_exception(BrokenProcessPool("the worker is not running"))
    return f
