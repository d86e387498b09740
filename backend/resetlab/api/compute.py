"""The routes' work: a validated request → the core → the content of its answer (a dict for :func:`.serialize.dumps`).

Also the process-wide caches these share (compiled controllers, per-controller analyses) and the gate that lets a
running analysis go before simulations.
"""

from __future__ import annotations

import contextlib
import functools
import threading
from collections.abc import Collection
from typing import Any

import numpy as np

from ..core import cancel, closedloop, cost, steadystate, trigger_design
from ..core.analysis import PARTS
from ..core.analysis import analyze as core_analyze
from ..core.cache import LRU
from ..core.controller import Controller
from ..core.describing import linear_tail_split
from ..core.design import solve_cglp
from ..core.errors import ResetLabError
from ..core.export import Exported, export_controller
from ..core.loop import scaled_system
from ..core.plants import Plant, no_time_domain_model
from ..core.presets import all_presets, checked_param, preset
from ..core.simulate import FS_HZ, Scenario, check_sample_budget
from ..core.simulate import simulate as core_simulate
from ..core.stability import h_beta
from ..core.table1 import vibration_table
from .errors import FieldError, domain
from .schemas import (
    AnalyzeRequest,
    CglpDesignRequest,
    ClosedLoopCheckRequest,
    ControllerSpec,
    ExportRequest,
    PlantSpec,
    SimulateRequest,
    StabilityRequest,
    TableRequest,
    TriggerDesignRequest,
    TuneRequest,
)
from .serialize import (
    Joined,
    JSONDict,
    analysis_json,
    check_point_json,
    design_json,
    dumps,
    flist,
    simulation_json,
    table_json,
    trigger_design_json,
)
from .workers import AnalysisWorkers, run_task

# Compiled controllers by their request JSON: the analysis and the simulations of one design compile it once
# and share its decomposition of A (cached on the system), e.g. the step and sine plots after a drag step.
_CONTROLLERS = LRU(256)


def _controller_weight(key: str, c: Controller) -> int:
    """A compiled controller's memory, from above: 8 kB, 16 bytes per character of its request (the block tree
    grows with it) and 64 per entry of A. Not by walking its objects: they share systems with other controllers
    whose caches other threads fill meanwhile (approx_bytes of the presets: 6.7-10.3 kB, estimated 10.7-13.3 kB;
    a 40-leaf series: 30 kB, estimated 0.18 MB)."""
    return 8192 + 16 * len(key) + 64 * c.system.n_states**2


def controller(spec: ControllerSpec, index: int) -> Controller:
    """The compiled controller of ``spec`` (``index``: its place in the request, for error locations)."""
    key = spec.model_dump_json()
    hit = _CONTROLLERS.get(key)
    if hit is None:
        hit = spec.to_core(index)
        _CONTROLLERS.put(key, hit, _controller_weight(key, hit))
    return hit


# Analyses are pure functions of (compiled controller, normalisation, plant, grid, harmonics): while a user drags
# one parameter, the controllers it does not enter are served from here.
_ANALYSES = LRU(512, share=3 / 8)


def _analysis_key(c: Controller, plant_key: str, f: np.ndarray, harmonics: int, *flags: Any) -> tuple[Any, ...]:
    normalised_at = c.w_c_rad_s if c.normalize else None
    return (c.id, c.name, c.system.content_key, c.normalize, normalised_at, plant_key, f.tobytes(), harmonics, *flags)


_TARGETS = {"closed_loop": "reference", "closed_loop_disturbance": "disturbance"}


def analysis_result(
    c: Controller,
    plant: Plant,
    f: np.ndarray,
    harmonics: int,
    with_closed_loop: bool,
    with_margins: bool = True,
    include: Collection[str] | None = None,
) -> bytes:
    """The JSON of one controller's result as answered: its id and name, then :func:`.serialize.analysis_json`;
    ``include``: the fields answered (None: all), the others not computed. Also what a worker process runs
    (:mod:`.workers`)."""
    fields = _fields(include)
    if fields is None:
        a = core_analyze(c, plant, f, harmonics, with_margins, with_closed_loop)
    else:
        parts = (fields | ({"loop"} if "undefined_points" in fields else set())) & PARTS
        targets = [t for name, t in _TARGETS.items() if name in fields]
        a = core_analyze(c, plant, f, harmonics, with_margins and "margins" in fields, with_closed_loop, parts, targets)
    return dumps({"id": c.id, "name": c.name} | analysis_json(a, fields))


def analysis_result_of_spec(spec: ControllerSpec, index: int, plant_spec: PlantSpec, *args: Any) -> bytes:
    """:func:`analysis_result` in a worker process: the controller and plant are compiled there from their
    request models (the compiled objects share caches that the server's threads fill meanwhile: pickling them
    could see a dictionary change size), each kept in the worker's caches."""
    return analysis_result(controller(spec, index), _worker_plant(plant_spec.model_dump_json()), *args)


@functools.lru_cache(maxsize=8)
def _worker_plant(plant_json: str) -> Plant:
    return PlantSpec.model_validate_json(plant_json).to_core()


def _run_here(args: tuple[Any, ...]) -> tuple[str, Any]:
    cancel.check()
    return run_task(analysis_result, args)


def _fields(include: Collection[str] | None) -> frozenset[str] | None:
    return None if include is None else frozenset(include)


class AnalysesFirst:
    """Simulations wait (at most ``max_wait_s``) while analyses run: on a small machine the time plots of a drag
    then do not share the CPU with the frequency plots' analysis, which the user is waiting for."""

    def __init__(self, max_wait_s: float = 0.05):
        self.cond, self.running, self.max_wait_s = threading.Condition(), 0, max_wait_s

    def __enter__(self) -> None:
        with self.cond:
            self.running += 1

    def __exit__(self, *exc: object) -> None:
        with self.cond:
            self.running -= 1
            self.cond.notify_all()

    def wait_turn(self) -> None:
        with self.cond:
            self.cond.wait_for(lambda: self.running == 0, timeout=self.max_wait_s)


def model_plant(spec: PlantSpec, why: str) -> Plant:
    """The plant of a request that needs a time-domain model: a measured FRF is refused with a 422 on `plant`."""
    plant = spec.to_core()
    try:
        plant.simulation_model()
    except ResetLabError:
        raise FieldError(("body", "plant"), no_time_domain_model(why)) from None
    return plant


def plant_states(plant: Plant) -> int:
    """The states of a plant's rational part (0 for a measured FRF)."""
    return max(len(getattr(plant, "den", ()) or ()) - 1, 0)


def admit(c: cost.Cost, field: str | None = None) -> cost.Cost:
    """Refuse a request whose estimated cost exceeds the budget (:mod:`resetlab.core.cost`): a 422 on ``body``
    (or ``field``, the part of the request to change) naming the limit, the estimate and the request's shape."""
    try:
        return cost.check(c, field)
    except cost.OverBudget as exc:
        raise domain((), exc) from None


def _shape(c: Controller) -> cost.SystemShape:
    """The controller's size for the cost model: the reset head of a series with a linear tail is what its
    matrix functions are evaluated on (:func:`.describing.linear_tail_split`)."""
    sys = c.system
    try:
        split = linear_tail_split(sys)
    except ResetLabError:  # refused where it is analysed, with its location
        split = None
    extra = cost.trigger_states(sys)  # a shaped reset's trigger filter: a rational function per frequency
    if split is None:
        return cost.system_shape(sys.A, extra) if extra else cost.system_shape(sys.A)
    head = split[0]
    if head is None:
        return cost.system_shape(np.zeros((0, 0)), sys.n_states + extra)
    return cost.system_shape(head.A, sys.n_states - head.n_states + extra)


def analyze_cost(req: AnalyzeRequest) -> cost.Cost:
    """The estimated cost of an analysis (its controllers compiled, from the cache when they were before)."""
    shapes = [_shape(controller(spec, i)) for i, spec in enumerate(req.controllers)]
    plant_coeffs = len(req.plant.den or ()) if req.plant.kind == "tf" else 8
    points = len(req.freq_hz) if req.freq_hz is not None else req.grid.points if req.grid is not None else 0
    return cost.analyze(shapes, plant_coeffs, points, req.harmonics, req.closed_loop, req.margins)


def simulate_cost(req: SimulateRequest, plant: Plant) -> cost.Cost:
    duration = req.scenario.duration_s
    if duration is None:
        duration = 0.1 if req.scenario.kind == "step" else 60.0
    states = [cost.controller_states(controller(spec, i).system) for i, spec in enumerate(req.controllers)]
    samples = round(duration * req.fs_hz)
    return cost.simulate(states, plant_states(plant), samples, req.max_points, req.signals, req.fs_hz)


def table_cost(req: TableRequest, plant: Plant, params: dict[str, Any]) -> cost.Cost:
    try:
        states = [c.system.n_states for c in all_presets(**params)]
    except ResetLabError as exc:
        raise domain((), exc) from None
    samples = round(req.duration_s * FS_HZ)
    return cost.table(states, plant_states(plant), samples, req.quantization_um > 0)


def check_cost(req: ClosedLoopCheckRequest, plant: Plant, ctls: list[Controller]) -> cost.Cost:
    """The closed-loop check's cost: each frequency's most samples in the first settling cap, and whether a
    controller's cap (:func:`.steadystate.settle_cap_s`) adds the long phase."""
    systems = [scaled_system(c, plant)[0] for c in ctls]
    caps = [steadystate.settle_cap_s(s, plant) for s in systems]
    lane_samples = [steadystate.run_samples(float(f), FS_HZ) for f in req.freq_hz]
    long_phase = any(cap > steadystate.MAX_SETTLE_S for cap in caps)
    # a slow controller's lanes step by whole periods of at least a drift window
    periods = [steadystate.discrete_period(float(f), FS_HZ)[0] for f in req.freq_hz]
    steps = [n * -(-steadystate.DRIFT_WINDOW // n) for n in periods]
    states = [cost.controller_states(s) for s in systems]
    return cost.closed_loop_check(states, plant_states(plant), lane_samples, long_phase, req.harmonics, steps)


def tune_cost(req: TuneRequest, plant: Plant, params: dict[str, Any]) -> cost.Cost:
    """One evaluation of a tuning job (the job checks its cancel and time limit between evaluations)."""
    try:
        c = preset("cglp_pi2d", **params)
    except ResetLabError as exc:
        raise domain((), exc) from None
    samples = round(req.duration_s * FS_HZ)
    return cost.tune_evaluation(c.system.n_states, plant_states(plant), samples, _shape(c))


def checked_params(params: dict[str, Any] | None) -> dict[str, Any]:
    """A request's preset parameters checked against the parameter table (names, kinds, ranges) before any call:
    a name that is not a parameter can never reach a function's own arguments."""
    try:
        return {name: checked_param(name, value) for name, value in (params or {}).items()}
    except ResetLabError as exc:
        raise domain((), exc) from None


class Computations:
    """What the routes compute, one method per route; the app holds one (``app.state``, see :mod:`.deps`).

    Each method raises :class:`.errors.FieldError` (a 422) with the location of the part of the request the core
    refused.
    """

    SERIAL_WORK_S = 3.0
    """Analyses with margins or closed loops estimated at most this (:mod:`resetlab.core.cost`: the app's and the
    full analysis) run one at a time: bound by the interpreter lock, two at once each take more than twice as long
    (20 clients with distinct designs: 11 answers/s at once, 19 one at a time). Larger ones, and the drag steps
    (mostly answered from the per-controller cache), run beside them."""

    def __init__(self, workers: AnalysisWorkers | None = None) -> None:
        self.analyses_first = AnalysesFirst()
        self.serial = threading.Lock()
        self.workers = workers

    def analyze(self, req: AnalyzeRequest) -> Joined:
        """The answer made of the cached JSON of each controller's result."""
        small = admit(analyze_cost(req)).work_s <= self.SERIAL_WORK_S
        # the worker processes take the analyses with margins or closed loops; a drag step's lighter ones (a
        # controller or two, mostly from the cache) are answered sooner here than through a worker
        heavy = req.margins or req.closed_loop
        pooled = small and heavy and self.workers is not None and self.workers.ready.is_set()
        one_at_a_time = small and not pooled and heavy
        with self.serial if one_at_a_time else contextlib.nullcontext(), self.analyses_first:
            plant = req.plant.to_core()
            plant_key = req.plant.model_dump_json()
            f = req.frequencies()
            ctls = [controller(spec, i) for i, spec in enumerate(req.controllers)]
            flags = (req.closed_loop, req.margins, _fields(req.include))
            keys = [_analysis_key(c, plant_key, f, req.harmonics, *flags) for c in ctls]
            bodies: list[bytes | None] = [_ANALYSES.get(k) for k in keys]
            options = (req.harmonics, req.closed_loop, req.margins, req.include)
            missing = [i for i, b in enumerate(bodies) if b is None]
            if pooled and missing:
                assert self.workers is not None
                done = self.workers.map(
                    analysis_result_of_spec,
                    [(req.controllers[i], i, req.plant, f, *options) for i in missing],
                    [ctls[i].system.n_states ** 2 + 16 for i in missing],
                )
            else:
                done = [_run_here((ctls[i], plant, f, *options)) for i in missing]
            for i, (status, value) in zip(missing, done, strict=True):
                if status == "refused":
                    raise domain(("controllers", i), ResetLabError(*value)) from None
                bodies[i] = value
                _ANALYSES.put(keys[i], value)
            return Joined({"freq_hz": flist(f)}, "results", [b for b in bodies if b is not None])

    def simulate(self, req: SimulateRequest) -> JSONDict:
        plant = req.plant.to_core()
        self.analyses_first.wait_turn()
        controllers = [controller(s, i) for i, s in enumerate(req.controllers)]
        sc = req.scenario
        try:
            scenario = Scenario(
                sc.kind, sc.target, sc.amplitude, sc.freq_hz, sc.rms, sc.band_hz, sc.duration_s, sc.seed
            )
            # checked before discretising, with the request's own terms
            check_sample_budget(
                round(scenario.duration * req.fs_hz) * len(controllers),
                "scenario.duration_s",
                "{samples:,} simulated samples (duration × fs × controllers) exceed the limit of {limit:,} per request",
            )
        except ResetLabError as exc:
            raise domain((), exc) from None
        admit(simulate_cost(req, plant), "scenario.duration_s")
        try:
            results = core_simulate(
                controllers,
                plant,
                scenario,
                fs_hz=req.fs_hz,
                settle_s=req.settle_s,
                quantization_um=req.quantization_um,
                noise_rms_um=req.noise_rms_um,
                noise_seed=req.noise_seed,
                max_points=req.max_points,
                signals=req.signals,
                min_reset_interval_s=req.min_reset_interval_s,
            )
        except ResetLabError as exc:
            raise domain((), exc) from None
        return {"fs_hz": req.fs_hz, "results": [simulation_json(r) for r in results]}

    def table(self, req: TableRequest) -> JSONDict:
        plant = req.plant.to_core()
        params = checked_params(req.params)
        admit(table_cost(req, plant, params))
        try:
            cells = vibration_table(plant, duration_s=req.duration_s, quantization_um=req.quantization_um, **params)
        except ResetLabError as exc:
            raise domain((), exc) from None
        return table_json(cells, req.duration_s)

    def closed_loop_check(self, req: ClosedLoopCheckRequest) -> JSONDict:
        plant = model_plant(req.plant, "the check simulates the loop")
        try:
            check_sample_budget(
                len(req.controllers) * closedloop.check_samples(req.freq_hz, FS_HZ),
                "freq_hz",
                "the check could simulate up to {samples:,} samples (more than {limit:,}): fewer controllers or "
                "frequencies",
            )
        except ResetLabError as exc:
            raise domain((), exc) from None
        ctls = [controller(spec, i) for i, spec in enumerate(req.controllers)]
        for i, c in enumerate(ctls):
            try:
                scaled_system(c, plant)  # a controller that cannot be normalised is refused by its index
            except ResetLabError as exc:
                raise domain(("controllers", i), exc) from None
        admit(check_cost(req, plant, ctls), "freq_hz")
        try:
            points = closedloop.check_many(
                ctls, plant, req.freq_hz, req.harmonics, req.target, min_reset_interval_s=req.min_reset_interval_s
            )
        except ResetLabError as exc:
            raise domain((), exc) from None
        results = [
            {"id": c.id, "name": c.name, "points": [check_point_json(p) for p in pts]}
            for c, pts in zip(ctls, points, strict=True)
        ]
        return {"assumption": closedloop.ASSUMPTION, "target": req.target, "results": results}

    def design_cglp(self, req: CglpDesignRequest) -> JSONDict:
        admit(cost.fixed("a CgLp design"))
        plant = req.plant.to_core()
        params = checked_params(req.params)
        try:
            d = solve_cglp(req.target_lead_deg, plant, req.solve_for, **params)
        except ResetLabError as exc:
            raise domain((), exc) from None
        return design_json(d)

    def design_trigger(self, req: TriggerDesignRequest) -> JSONDict:
        return design_trigger(req)

    def export(self, req: ExportRequest) -> Exported:
        admit(cost.fixed("an export"))
        plant = req.plant.to_core()
        c = controller(req.controller, 0)
        try:
            return export_controller(c, plant, req.fs_hz, req.name, req.min_reset_interval_s)
        except ResetLabError as exc:
            raise domain(("controller",), exc) from None

    def stability(self, req: StabilityRequest) -> JSONDict:
        plant = model_plant(req.plant, "the stability test needs a model (state space) of the plant")
        extra = plant_states(plant) + (req.pade_order if plant.delay_s > 0 else 0)
        admit(
            cost.stability(
                [cost.controller_states(controller(s, i).system) + extra for i, s in enumerate(req.controllers)]
            )
        )
        results = []
        for i, spec in enumerate(req.controllers):
            cancel.check()
            c = controller(spec, i)
            try:
                cert = h_beta(c, plant, req.pade_order)
            except ResetLabError as exc:
                raise domain(("controllers", i), exc) from None
            results.append({"id": c.id, "name": c.name} | vars(cert))
        return {"results": results}


def design_trigger(req: TriggerDesignRequest) -> JSONDict:
    """The reset-trigger design helper (:func:`.trigger_design.propose`), bounded by the cost model."""
    plant = model_plant(req.plant, "the design helper simulates the loop")
    try:
        band = trigger_design.check_band(req.band_hz)
    except ResetLabError as exc:
        raise FieldError(("body", "band_hz"), str(exc)) from None
    c = controller(req.controller, 0)
    try:
        scaled_system(c, plant)
    except ResetLabError as exc:
        raise domain(("controller",), exc) from None
    # each candidate: the closed-loop prediction of the controller with its first-order trigger (one state more)
    shape = _shape(c)
    shape = cost.SystemShape(shape.states + 1, shape.cluster, shape.tail)
    plant_coeffs = len(req.plant.den or ()) if req.plant.kind == "tf" else 8
    search = cost.analyze([shape], plant_coeffs, trigger_design.SEARCH_POINTS, req.harmonics, True, False)
    report = [float(f) for f in trigger_design.report_freqs_hz(band)]
    check_req = ClosedLoopCheckRequest(
        plant=req.plant, controllers=[req.controller], freq_hz=report, harmonics=req.harmonics
    )
    admit(
        cost.design_trigger(search, trigger_design.search_size(req.kind, band), check_cost(check_req, plant, [c, c])),
        "band_hz",
    )
    try:
        proposal = trigger_design.propose(c, plant, band, req.kind, req.min_reset_interval_s, req.harmonics, req.target)
    except ResetLabError as exc:
        raise domain((), exc) from None
    return trigger_design_json(proposal, band, req.min_reset_interval_s)
