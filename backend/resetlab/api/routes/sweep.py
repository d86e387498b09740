"""Sweep jobs (design maps): a preset's metrics over a grid of one or two of its parameters, in the background on
the local process pool or a Dask cluster; polled and cancelled by id."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse, Response

from ..deps import SweepsDep
from ..errors import refusal
from ..jobs import Busy
from ..schemas import SweepRequest, SweepStarted, SweepStatus
from ..sweeps import SweepJobs
from .common import BODY_REFUSALS, answers, job_answer

router = APIRouter(tags=["sweep"])


@router.post("/api/sweep", status_code=202, responses=answers(SweepStarted, *BODY_REFUSALS, 429, status=202))
def sweep(req: SweepRequest, sweeps: SweepsDep) -> Response:
    """Start a sweep; poll it at ``poll``. The grid, the metrics, the plant and the scenario are checked and the
    work estimated first: a 422 naming the field, or the limit and the estimate; a 429 while too many sweeps run."""
    try:
        job_id, spec, estimate = sweeps.start(req)
    except Busy:
        msg = f"{SweepJobs.MAX_RUNNING} sweeps are running; poll them or try again shortly"
        return refusal(429, ["body"], msg, "busy")
    body = {"job_id": job_id, "poll": f"/api/sweep/{job_id}", "cells": spec.cells, "estimated_work_s": estimate.work_s}
    return JSONResponse(body, status_code=202)


@router.get("/api/sweep/{job_id}", responses=answers(SweepStatus, 404, 422))
def sweep_status(job_id: str, sweeps: SweepsDep) -> Response:
    """A sweep's progress and, once stopped, its values per metric nested by the axes."""
    return job_answer(sweeps.get(job_id), "sweep job")


@router.delete("/api/sweep/{job_id}", responses=answers(SweepStatus, 404, 422))
def sweep_cancel(job_id: str, sweeps: SweepsDep) -> Response:
    """Cancel a sweep: the chunks not started are dropped (status "cancelled", the cells computed kept); the answer
    is its state once stopped. A sweep that has finished is left as it is."""
    return job_answer(sweeps.cancel(job_id), "sweep job")
