"""Tuning jobs: at most MAX_RUNNING at once, stopped at their deadline with the error on `maxiter`."""

import time

import pytest

from resetlab.api.errors import FieldError
from resetlab.api.jobs import Busy, TuneJobs
from resetlab.api.schemas import PlantSpec, TuneRequest

QUICK = TuneRequest(maxiter=1, popsize=3, duration_s=1.0)


def _finished(jobs, job_id, timeout_s=60.0):
    for _ in range(int(timeout_s / 0.05)):
        job = jobs.get(job_id)
        if job["status"] != "running":
            return job
        time.sleep(0.05)
    raise AssertionError(f"job {job_id} still running")


def test_a_job_past_its_deadline_stops_with_an_error():
    jobs = TuneJobs(max_seconds=0.0)
    job = _finished(jobs, jobs.start(QUICK))
    assert job["status"] == "error" and job["error"]["loc"] == ["body", "maxiter"] and "stopped" in job["error"]["msg"]


def test_running_jobs_are_bounded_and_polled_as_snapshots():
    jobs = TuneJobs(max_seconds=0.0)  # each stops at its first progress report
    started = [jobs.start(QUICK) for _ in range(TuneJobs.MAX_RUNNING)]
    with pytest.raises(Busy):
        jobs.start(QUICK)
    snapshot = jobs.get(started[0])
    assert snapshot is not None and snapshot is not jobs.jobs[started[0]]
    for job_id in started:
        _finished(jobs, job_id)
    assert jobs.get("nope") is None
    _finished(jobs, jobs.start(QUICK))  # room again


def test_a_plant_without_a_model_is_refused_before_starting():
    frd = PlantSpec(kind="frd", freq_hz=[1, 2], re=[1, 1], im=[0, 0])
    with pytest.raises(FieldError) as refused:
        TuneJobs().start(TuneRequest(plant=frd))
    assert refused.value.loc == ("body", "plant")
