"""Background tuning jobs: bounded in number, each in its own thread, polled by id."""

from __future__ import annotations

import threading
import time
import uuid
from collections import OrderedDict
from typing import Any

from ..core.errors import ResetLabError
from ..core.tuning import Trial, tune_cglp
from .compute import model_plant
from .errors import field_loc
from .schemas import TuneRequest


class Busy(Exception):
    """As many jobs as allowed are running."""


class TuneJobs:
    """The tuning jobs of an app; a job's state is a :class:`.schemas.TuneStatus` dict."""

    MAX_RUNNING, KEEP = 2, 16

    def __init__(self, max_seconds: float = 300.0):
        self.max_seconds = max_seconds
        self.lock = threading.Lock()
        self.jobs: OrderedDict[str, dict[str, Any]] = OrderedDict()

    def start(self, req: TuneRequest) -> str:
        """Start tuning in a thread: the job's id; :class:`Busy` if ``MAX_RUNNING`` jobs are running."""
        plant = model_plant(req.plant, "tuning simulates the loop")
        with self.lock:
            if sum(j["status"] == "running" for j in self.jobs.values()) >= self.MAX_RUNNING:
                raise Busy()
            job_id = uuid.uuid4().hex[:12]
            self.jobs[job_id] = job = {
                "status": "running",
                "progress": 0.0,
                "trajectory": [],
                "best": None,
                "baseline": None,
                "params": None,
                "message": "",
                "error": None,
            }
            while len(self.jobs) > self.KEEP:
                oldest = next(iter(self.jobs))
                if self.jobs[oldest]["status"] == "running":
                    break
                self.jobs.pop(oldest)

        deadline = time.monotonic() + self.max_seconds

        def progress(frac: float, trajectory: list[Trial]) -> None:
            job["progress"] = frac
            job["trajectory"] = [vars(t) for t in trajectory]
            if time.monotonic() > deadline:
                raise ResetLabError(
                    f"tuning stopped after {self.max_seconds} s (lower maxiter, popsize or duration_s)", "maxiter"
                )

        def run() -> None:
            try:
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
                )
                job.update(
                    best=vars(r.best) if r.best else None,
                    baseline=vars(r.baseline) if r.baseline else None,
                    params=r.params,
                    message=r.message,
                    trajectory=[vars(t) for t in r.trajectory],
                )
                job["status"] = "done"
            except ResetLabError as exc:
                job.update(status="error", error={"loc": ["body", *field_loc(exc)], "msg": str(exc)})
            except Exception as exc:
                job.update(status="error", error={"loc": ["body"], "msg": f"tuning failed: {exc}"})

        threading.Thread(target=run, daemon=True, name=f"tune-{job_id}").start()
        return job_id

    def get(self, job_id: str) -> dict[str, Any] | None:
        """A snapshot of the job's state, None if there is no such job (or it was dropped)."""
        with self.lock:
            job = self.jobs.get(job_id)
            return None if job is None else dict(job)
