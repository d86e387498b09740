"""Tuning jobs: at most MAX_RUNNING at once, stopped at their deadline or on cancel with the best design so far."""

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


def test_a_job_past_its_deadline_stops_with_the_best_so_far():
    """Past the deadline only the baseline is evaluated: the answer is it (infeasible at 25°), and the time limit."""
    jobs = TuneJobs(max_seconds=0.0)
    job = _finished(jobs, jobs.start(QUICK))
    assert job["status"] == "done" and job["stop_reason"] == "time_limit" and job["error"] is None
    assert len(job["trajectory"]) == 1 and job["outcome"] == "none_feasible" and job["best"] is None
    assert job["params"]["w_r_rad_s"] == job["baseline"]["w_r_rad_s"]
    assert job["reasons"][-1].startswith("Stopped at the time limit after 1 design:")


def test_cancel_stops_a_running_job_and_leaves_a_finished_one():
    jobs = TuneJobs()
    job_id = jobs.start(TuneRequest(maxiter=20, popsize=15, duration_s=1.0))
    job = jobs.cancel(job_id)
    assert job is not None and job["status"] == "cancelled" and job["stop_reason"] == "cancelled"
    assert not jobs.threads[job_id].is_alive()
    assert jobs.cancel(job_id) == job and jobs.cancel("nope") is None


def test_running_jobs_are_bounded_and_polled_as_snapshots():
    jobs = TuneJobs()
    long = TuneRequest(maxiter=20, popsize=15, duration_s=1.0)  # runs for minutes unless cancelled
    started = [jobs.start(long) for _ in range(TuneJobs.MAX_RUNNING)]
    with pytest.raises(Busy):
        jobs.start(QUICK)
    snapshot = jobs.get(started[0])
    assert snapshot is not None and snapshot is not jobs.jobs[started[0]]
    for job_id in started:
        cancelled = jobs.cancel(job_id)
        assert cancelled is not None and cancelled["status"] == "cancelled"
    assert jobs.get("nope") is None
    _finished(jobs, jobs.start(QUICK))  # room again


def test_a_plant_without_a_model_is_refused_before_starting():
    frd = PlantSpec(kind="frd", freq_hz=[1, 2], re=[1, 1], im=[0, 0])
    with pytest.raises(FieldError) as refused:
        TuneJobs().start(TuneRequest(plant=frd))
    assert refused.value.loc == ("body", "plant")
