"""Background sweep jobs (design maps): checked and costed when started, run on the app's executor (the local
process pool at a low CPU priority, or the Dask scheduler the server was started with) from a thread of their own,
so neither the event loop nor the analyses' threads do their work; bounded in number and time, polled and cancelled
by id."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..core import cost, steadystate
from ..core.errors import ResetLabError
from ..core.executors import Executor, connect, executor_for, local_pool
from ..core.loop import scaled_system
from ..core.presets import preset
from ..core.simulate import Scenario, check_sample_budget
from ..core.sweep import TIME_METRICS, SweepSpec, make_spec, scenario_samples, span, tasks
from ..core.trigger import make_trigger
from .compute import model_plant, plant_states
from .errors import FieldError, domain, field_loc
from .jobs import Jobs
from .schemas import SweepRange, SweepRequest

POOL_NICE = 10
"""CPU priority of the server's pool processes: the interactive analyses' threads go first"""


def _values(name: str, axis: list[float] | SweepRange) -> list[float]:
    if isinstance(axis, SweepRange):
        try:
            return span(axis.min, axis.max, axis.points, axis.scale)
        except ResetLabError as exc:
            raise domain(("grid", name), exc) from None
    return list(axis)


def sweep_spec(req: SweepRequest) -> SweepSpec:
    """The request as a checked :class:`SweepSpec`: a 422 naming the field otherwise."""
    spec = req.controller
    if spec.preset is None:
        raise FieldError(("body", "controller"), "a sweep varies a preset's parameters: give a preset")
    params: dict[str, Any] = dict(spec.params or {})
    if spec.normalize is not None:
        params["normalize"] = spec.normalize
    if spec.w_c_rad_s is not None:
        params["w_c_rad_s"] = spec.w_c_rad_s
    try:
        trigger = make_trigger(spec.reset_trigger.model_dump()) if spec.reset_trigger is not None else None
    except ResetLabError as exc:
        raise domain(("controller", "reset_trigger"), exc) from None
    try:
        base = preset(spec.preset, reset_trigger=trigger, **params)
    except ResetLabError as exc:
        raise domain(("controller",), exc) from None
    grid = [(name, _values(name, axis)) for name, axis in req.grid.items()]
    timed = bool(set(req.metrics) & set(TIME_METRICS))
    plant = model_plant(req.plant, "the sweep's simulated metrics simulate the loop") if timed else req.plant.to_core()
    scenario = None
    if req.scenario is not None:
        sc = req.scenario
        try:
            scenario = Scenario(
                sc.kind, sc.target, sc.amplitude, sc.freq_hz, sc.rms, sc.band_hz, sc.duration_s, sc.seed
            )
        except ResetLabError as exc:
            raise domain((), exc) from None
    try:
        out = make_spec(base, grid, req.metrics, plant, scenario, req.cl_freq_hz, req.cl_target)
        if scenario is not None and {"rms", "max"} & set(req.metrics):
            check_sample_budget(round(scenario.duration * 10_000.0), "scenario.duration_s")
    except ResetLabError as exc:
        raise domain((), exc) from None
    return out


def sweep_cost(spec: SweepSpec, slots: int) -> cost.Cost:
    """The cost model's estimate of ``spec`` (:func:`.cost.sweep`), refused with a 422 past the sweep budget."""
    c = preset(spec.preset_id, **spec.base)
    sim = (
        round(spec.scenario.duration * 10_000.0)
        if spec.scenario is not None and {"rms", "max"} & set(spec.metrics)
        else 0
    )
    check = scenario_samples(spec) - sim
    long_chunks = 0
    if check:
        cap = steadystate.settle_cap_s(scaled_system(c, spec.plant)[0], spec.plant)
        long_chunks = len(tasks(spec)) if cap > steadystate.MAX_SETTLE_S else 0
    frequency = bool(set(spec.metrics) - set(TIME_METRICS))
    estimate = cost.sweep(
        spec.cells,
        len(spec.metrics),
        frequency,
        c.system.n_states,
        plant_states(spec.plant),
        sim,
        check,
        long_chunks,
        slots,
    )
    try:
        return cost.check_sweep(estimate, slots)
    except cost.OverBudget as exc:
        raise domain((), exc) from None


def nested(a: np.ndarray) -> list[Any]:
    """An axis-shaped array as nested lists (non-finite values become null when serialised)."""
    return a.tolist()


class SweepJobs(Jobs):
    """The sweep jobs of an app; a job's state is a :class:`.schemas.SweepStatus` dict (a job stops within the chunks
    running: well under a second)."""

    def __init__(self, max_seconds: float = 600.0, dask_scheduler: str | None = None, workers: int | None = None):
        super().__init__(max_seconds)
        self.dask_scheduler = dask_scheduler
        self.workers = workers
        self._executor: Executor | None = None

    def executor(self) -> Executor:
        """The local pool (``workers`` processes at nice :data:`POOL_NICE`) or a client of the Dask scheduler,
        made on first use."""
        with self.lock:
            if self._executor is None:
                if self.dask_scheduler:
                    try:
                        client = connect(self.dask_scheduler)
                    except Exception as exc:  # refused, timed out: the request's 422 says so
                        raise FieldError(
                            ("body",), f"cannot reach the Dask scheduler {self.dask_scheduler}: {exc}"
                        ) from None
                    self._executor = executor_for(client)
                else:
                    self._executor = local_pool(self.workers, POOL_NICE)
            return self._executor

    def start(self, req: SweepRequest) -> tuple[str, SweepSpec, cost.Cost]:
        """Check and cost the sweep, then start it: its id, spec and estimate; :class:`Busy` when
        ``MAX_RUNNING`` are running."""
        spec = sweep_spec(req)
        executor = self.executor()
        estimate = sweep_cost(spec, executor.slots())
        job_id, job, cancel = self._add(
            {
                "progress": 0.0,
                "cells": spec.cells,
                "cells_done": 0,
                "axes": [{"name": a.name, "values": list(a.values)} for a in spec.axes],
                "metrics": list(spec.metrics),
                "where": executor.where,
                "elapsed_s": 0.0,
                "result": None,
                "infinite": None,
                "error": None,
            }
        )
        t0 = time.monotonic()
        deadline = t0 + self.max_seconds

        def progress(frac: float) -> None:
            job["progress"] = frac
            job["cells_done"] = round(frac * spec.cells)
            job["elapsed_s"] = time.monotonic() - t0

        def run() -> None:
            try:
                r = executor.run(spec, progress, lambda: cancel.is_set() or time.monotonic() > deadline)
                result = {m: nested(r[m]) for m in spec.metrics}
                infinite = {m: np.argwhere(np.isposinf(r[m])).tolist() for m in spec.metrics if np.isposinf(r[m]).any()}
                status = "done" if r.complete else "cancelled" if cancel.is_set() else "error"
                error = None
                if status == "error":
                    error = {
                        "loc": ["body"],
                        "msg": f"stopped at the time limit ({self.max_seconds:g} s) after {r.cells_done} of "
                        f"{spec.cells} cells",
                    }
                job.update(result=result, infinite=infinite or None, cells_done=r.cells_done, error=error)
                job["status"] = status
            except ResetLabError as exc:
                job.update(status="error", error={"loc": ["body", *field_loc(exc)], "msg": str(exc)})
            except Exception as exc:
                job.update(status="error", error={"loc": ["body"], "msg": f"the sweep failed: {exc}"})
            finally:
                job["elapsed_s"] = time.monotonic() - t0

        self._run(job_id, run, "sweep")
        return job_id, spec, estimate
