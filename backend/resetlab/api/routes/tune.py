"""Tuning jobs: CgLp-PI²D's w_r and gamma for the least noise RMS above a phase-margin floor, in the background;
polled and cancelled by id."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse, Response

from ..compute import admit, checked_params, model_plant, tune_cost
from ..deps import JobsDep
from ..errors import refusal
from ..jobs import Busy, TuneJobs
from ..schemas import TuneRequest, TuneStarted, TuneStatus
from .common import BODY_REFUSALS, answers, job_answer

router = APIRouter(tags=["tune"])


@router.post("/api/tune", status_code=202, responses=answers(TuneStarted, *BODY_REFUSALS, 429, status=202))
def tune(req: TuneRequest, jobs: JobsDep) -> Response:
    """Start a tuning job; poll it at ``poll``. Its parameters and plant are checked first (a 422, not a job that
    fails later); a 429 while too many jobs are running."""
    params = checked_params(req.params)
    admit(tune_cost(req, model_plant(req.plant, "tuning simulates the loop"), params))
    try:
        job_id = jobs.start(req)
    except Busy:
        msg = f"{TuneJobs.MAX_RUNNING} tuning jobs are running; poll them or try again shortly"
        return refusal(429, ["body"], msg, "busy")
    return JSONResponse({"job_id": job_id, "poll": f"/api/tune/{job_id}"}, status_code=202)


@router.get("/api/tune/{job_id}", responses=answers(TuneStatus, 404, 422))
def tune_status(job_id: str, jobs: JobsDep) -> Response:
    """A tuning job's progress, the trials so far and, once done, the best one and its parameters."""
    return job_answer(jobs.get(job_id), "tuning job")


@router.delete("/api/tune/{job_id}", responses=answers(TuneStatus, 404, 422))
def tune_cancel(job_id: str, jobs: JobsDep) -> Response:
    """Cancel a tuning job: it stops at its next evaluation (status "cancelled", the best design so far kept); the
    answer is its state once stopped. A job that has finished is left as it is."""
    return job_answer(jobs.cancel(job_id), "tuning job")
