"""Background jobs: bounded in number, each in its own thread, polled by id, cancelled by id (:class:`Jobs`); the
tuning jobs (a job stops at its next evaluation and keeps its best design so far; past its time limit the same way).
The sweep jobs are in :mod:`.sweeps`."""

from __future__ import annotations

import threading
import time
import uuid
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

from ..core.cancel import Cancelled
from ..core.cancel import scope as cancel_scope
from ..core.errors import ResetLabError
from ..core.tuning import StopReason, Trial, tune_cglp
from .compute import model_plant
from .errors import field_loc
from .schemas import TuneRequest


class Busy(Exception):
    """As many jobs as allowed are running."""


class Jobs:
    """Background jobs of one kind: at most ``MAX_RUNNING`` at once, the last ``KEEP`` kept for polling, each in a
    thread with a cancel event; a job's state is a dict its thread updates."""

    MAX_RUNNING, KEEP = 2, 16
    CANCEL_WAIT_S = 5.0
    """How long a cancel waits for the job's thread to stop (a job checks its cancel well within this)."""

    def __init__(self, max_seconds: float):
        self.max_seconds = max_seconds
        self.lock = threading.Lock()
        self.jobs: OrderedDict[str, dict[str, Any]] = OrderedDict()
        self.cancels: dict[str, threading.Event] = {}
        self.threads: dict[str, threading.Thread] = {}

    def _add(self, state: dict[str, Any]) -> tuple[str, dict[str, Any], threading.Event]:
        """A new running job with ``state``: its id, its state dict and its cancel event; :class:`Busy` if
        ``MAX_RUNNING`` run. The oldest finished jobs beyond ``KEEP`` are dropped."""
        with self.lock:
            if sum(j["status"] == "running" for j in self.jobs.values()) >= self.MAX_RUNNING:
                raise Busy()
            job_id = uuid.uuid4().hex[:12]
            self.jobs[job_id] = job = {"status": "running", **state}
            self.cancels[job_id] = cancel = threading.Event()
            while len(self.jobs) > self.KEEP:
                oldest = next(iter(self.jobs))
                if self.jobs[oldest]["status"] == "running":
                    break
                self.jobs.pop(oldest)
                self.cancels.pop(oldest, None)
                self.threads.pop(oldest, None)
        return job_id, job, cancel

    def _run(self, job_id: str, run: Callable[[], None], name: str) -> None:
        thread = threading.Thread(target=run, daemon=True, name=f"{name}-{job_id}")
        with self.lock:
            self.threads[job_id] = thread
        thread.start()

    def cancel(self, job_id: str) -> dict[str, Any] | None:
        """Stop a running job at its next check and wait (at most ``CANCEL_WAIT_S``) for it: its state then, None
        if there is no such job. A job that has finished is left as it is."""
        with self.lock:
            if job_id not in self.jobs:
                return None
            cancel, thread = self.cancels.get(job_id), self.threads.get(job_id)
        if cancel is not None:
            cancel.set()
        if thread is not None:
            thread.join(self.CANCEL_WAIT_S)
        return self.get(job_id)

    def get(self, job_id: str) -> dict[str, Any] | None:
        """A snapshot of the job's state, None if there is no such job (or it was dropped)."""
        with self.lock:
            job = self.jobs.get(job_id)
            return None if job is None else dict(job)


class TuneJobs(Jobs):
    """The tuning jobs of an app; a job's state is a :class:`.schemas.TuneStatus` dict (a job stops at its next
    evaluation)."""

    def __init__(self, max_seconds: float = 300.0):
        super().__init__(max_seconds)

    def start(self, req: TuneRequest) -> str:
        """Start tuning in a thread: the job's id; :class:`Busy` if ``MAX_RUNNING`` jobs are running."""
        plant = model_plant(req.plant, "tuning simulates the loop")
        job_id, job, cancel = self._add(
            {
                "progress": 0.0,
                "trajectory": [],
                "best": None,
                "baseline": None,
                "params": None,
                "message": "",
                "reasons": [],
                "outcome": None,
                "stop_reason": None,
                "active_constraints": [],
                "baseline_pm_shortfall_deg": None,
                "error": None,
            }
        )

        deadline = time.monotonic() + self.max_seconds

        def progress(frac: float, trajectory: list[Trial]) -> None:
            job["progress"] = frac
            job["trajectory"] = [vars(t) for t in trajectory]

        def should_stop() -> StopReason | None:
            if cancel.is_set():
                return "cancelled"
            return "time_limit" if time.monotonic() > deadline else None

        def run() -> None:
            try:
                with cancel_scope(cancel):  # a cancel also stops the evaluation under way at its next chunk
                    r = tune_cglp(
                        plant,
                        req.params,
                        req.pm_floor_deg,
                        req.rms,
                        req.band_hz,
                        req.duration_s,
                        req.seed,
                        req.maxiter,
                        req.popsize,
                        progress=progress,
                        should_stop=should_stop,
                    )
                job.update(
                    best=vars(r.best) if r.best else None,
                    baseline=vars(r.baseline) if r.baseline else None,
                    params=r.params,
                    message=r.message,
                    reasons=r.reasons,
                    outcome=r.outcome,
                    stop_reason=r.stop_reason,
                    active_constraints=r.active_constraints,
                    baseline_pm_shortfall_deg=r.baseline_pm_shortfall_deg,
                    trajectory=[vars(t) for t in r.trajectory],
                )
                job["status"] = "cancelled" if r.stop_reason == "cancelled" else "done"
            except Cancelled:  # during the baseline's evaluation
                job.update(status="cancelled", stop_reason="cancelled", message="cancelled")
            except ResetLabError as exc:
                job.update(status="error", error={"loc": ["body", *field_loc(exc)], "msg": str(exc)})
            except Exception as exc:
                job.update(status="error", error={"loc": ["body"], "msg": f"tuning failed: {exc}"})

        self._run(job_id, run, "tune")
        return job_id
