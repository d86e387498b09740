"""FastAPI application: routes over :mod:`resetlab.core`, errors as 422 with the field path, static UI at /."""

from __future__ import annotations

import asyncio
import hashlib
import logging
import threading
import time
import uuid
from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np
import orjson
from fastapi import FastAPI, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ValidationError
from starlette.concurrency import run_in_threadpool

from .. import __version__
from ..core import closedloop
from ..core.analysis import analyze as core_analyze
from ..core.cache import LRU
from ..core.controller import Controller
from ..core.design import solve_cglp
from ..core.errors import ResetLabError
from ..core.export import export_controller
from ..core.plants import stage_plant
from ..core.presets import PARAMS, PRESETS, structure
from ..core.simulate import FS_HZ, MAX_SAMPLES, Scenario
from ..core.simulate import simulate as core_simulate
from ..core.stability import h_beta
from ..core.table1 import UNIT_UM, vibration_table
from ..core.tuning import tune_cglp
from .schemas import (
    AnalyzeRequest,
    AnalyzeResponse,
    ClosedLoopCheckResponse,
    DesignCglpResponse,
    ErrorResponse,
    ExportResponse,
    ParseErrorResponse,
    HealthResponse,
    PresetsResponse,
    SimulateResponse,
    StabilityResponse,
    TableResponse,
    TuneStarted,
    TuneStatus,
    VizState,
    CglpDesignRequest,
    ClosedLoopCheckRequest,
    ControllerSpec,
    ExportRequest,
    FieldError,
    PlantSpec,
    SimulateRequest,
    StabilityRequest,
    TableRequest,
    TuneRequest,
    VizRequest,
    domain,
)

MAX_BODY_BYTES = 2 * 1024 * 1024
_log = logging.getLogger(__name__)
STATIC_DIR = Path(__file__).resolve().parents[3] / "static"


# ------------------------------------------------------------------------------------------------
# JSON helpers: complex arrays as {"re", "im"}, non-finite values as null


def flist(x) -> np.ndarray:
    """A float array for the response; orjson writes non-finite values as null."""
    return np.ascontiguousarray(np.asarray(x, dtype=float).ravel())


def cjson(z) -> dict[str, np.ndarray]:
    z = np.asarray(z, dtype=complex)
    return {"re": flist(z.real), "im": flist(z.imag)}


def fnum(x) -> float | None:
    return float(x) if x is not None and np.isfinite(x) else None


def dumps(content: Any) -> bytes:
    """JSON with numpy arrays; NaN and infinities become null (never NaN in the output)."""
    return orjson.dumps(content, option=orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS)


def json_response(content: Any) -> Response:
    return Response(dumps(content), media_type="application/json")


def error_detail(exc: Exception) -> list[dict[str, Any]]:
    """The 422 ``detail`` of a refused request: where in the body (``loc``) and why (``msg``)."""
    if isinstance(exc, FieldError):
        return [{"loc": list(exc.loc), "msg": exc.msg, "type": "value_error"}]
    if isinstance(exc, ResetLabError):
        return [
            {"loc": ["body"] + [p for p in (exc.field or "").split(".") if p], "msg": str(exc), "type": "value_error"}
        ]
    # pydantic's errors (RequestValidationError's locs start with "body"), made JSON-safe: inputs may hold
    # non-finite numbers or bytes
    errors = exc.errors()
    prefix = [] if isinstance(exc, RequestValidationError) else ["body"]
    return [
        {"loc": prefix + list(e.get("loc", ())), "msg": e.get("msg", ""), "type": e.get("type", "")} for e in errors
    ]


# ------------------------------------------------------------------------------------------------
# Computations (pure functions of the validated request; cached on its canonical JSON)


# Compiled controllers by their request JSON: the analysis and the simulations of one design compile it once
# and share its decomposition of A (cached on the system), e.g. the step and sine plots after a drag step.
_CONTROLLERS = LRU(256)


def _controller(spec: ControllerSpec, index: int) -> Controller:
    key = spec.model_dump_json()
    hit = _CONTROLLERS.get(key)
    if hit is None:
        hit = spec.to_core(index)
        _CONTROLLERS.put(key, hit)
    return hit


# Analyses are pure functions of (compiled controller, normalisation, plant, grid, harmonics): while a user drags
# one parameter, the controllers it does not enter are served from here.
_ANALYSES = LRU(512)


def _analysis_json(
    c, plant, plant_key: str, f: np.ndarray, harmonics: int, with_closed_loop: bool, with_margins: bool = True
) -> dict[str, Any]:
    s = c.system
    key = (
        s.A.tobytes(),
        s.A.shape,
        s.B.tobytes(),
        s.C.tobytes(),
        s.D.tobytes(),
        s.reset,
        c.normalize,
        c.w_c_rad_s if c.normalize else None,
        plant_key,
        f.tobytes(),
        harmonics,
        with_closed_loop,
        with_margins,
    )
    hit = _ANALYSES.get(key)
    if hit is not None:
        return hit
    a = core_analyze(c, plant, f, harmonics, with_margins, with_closed_loop)
    m, cl = a.margins, a.closed_loop
    out = {
        "gain_scale": a.gain_scale,
        "df": cjson(a.df),
        "hosidf": {str(n): cjson(v) for n, v in a.hosidf.items()},
        "loop": cjson(a.loop),
        "harmonic_loops": {str(n): cjson(v) for n, v in a.harmonic_loops.items()},
        "loop_phase_deg": flist(a.loop_phase_deg) if a.loop_phase_deg is not None else None,
        "sensitivity": cjson(a.sensitivity),
        "undefined_points": int(np.count_nonzero(~np.isfinite(a.loop))),
        "margins": None
        if m is None
        else {
            "crossovers": [{"freq_hz": x.freq_hz, "phase_margin_deg": x.phase_margin_deg} for x in m.crossovers],
            "gain_margins": [{"freq_hz": g.freq_hz, "gain_margin_db": g.gain_margin_db} for g in m.gain_margins],
            "peak_sensitivity_db": fnum(m.peak_sensitivity_db),
            "peak_sensitivity_freq_hz": fnum(m.peak_sensitivity_freq_hz),
            "phase_margin_deg": fnum(m.phase_margin_deg),
        },
    }
    for t, name in (("reference", "closed_loop"), ("disturbance", "closed_loop_disturbance")):
        if t not in cl:
            continue
        out[name] = {
            "e1": cjson(cl[t].e1),
            "harmonics": {str(n): cjson(v) for n, v in cl[t].harmonics.items()},
            "pseudo_sensitivity_db": flist(cl[t].pseudo_sensitivity_db),
            "assumption": closedloop.ASSUMPTION,
        }
    _ANALYSES.put(key, out)
    return out


class _AnalysesFirst:
    """Simulations wait (at most ``max_wait_s``) while analyses run: on a small machine the time plots of a drag
    then do not share the CPU with the frequency plots' analysis, which the user is waiting for."""

    def __init__(self, max_wait_s: float = 0.05):
        self.cond, self.running, self.max_wait_s = threading.Condition(), 0, max_wait_s

    def __enter__(self):
        with self.cond:
            self.running += 1

    def __exit__(self, *exc):
        with self.cond:
            self.running -= 1
            self.cond.notify_all()

    def wait_turn(self) -> None:
        with self.cond:
            self.cond.wait_for(lambda: self.running == 0, timeout=self.max_wait_s)


_analyses_first = _AnalysesFirst()


def _analyze(req: AnalyzeRequest) -> dict[str, Any]:
    with _analyses_first:
        return _analyze_now(req)


def _analyze_now(req: AnalyzeRequest) -> dict[str, Any]:
    plant = req.plant.to_core()
    plant_key = req.plant.model_dump_json()
    f = req.frequencies()
    results = []
    for i, spec in enumerate(req.controllers):
        c = _controller(spec, i)
        try:
            body = _analysis_json(c, plant, plant_key, f, req.harmonics, req.closed_loop, req.margins)
        except ResetLabError as exc:
            raise domain(("controllers", i), exc) from None
        results.append({"id": c.id, "name": c.name} | body)
    return {"freq_hz": flist(f), "results": results}


def _simulate(req: SimulateRequest) -> dict[str, Any]:
    _analyses_first.wait_turn()
    plant = req.plant.to_core()
    controllers = [_controller(s, i) for i, s in enumerate(req.controllers)]
    sc = req.scenario
    try:
        scenario = Scenario(
            sc.kind, sc.target, sc.amplitude, sc.freq_hz, sc.rms, tuple(sc.band_hz), sc.duration_s, sc.seed
        )
        n = int(round(scenario.duration * req.fs_hz)) * len(controllers)
        if n > MAX_SAMPLES:
            raise ResetLabError(
                f"{n:,} simulated samples (duration × fs × controllers) exceed the limit of "
                f"{MAX_SAMPLES:,} per request",
                "scenario.duration_s",
            )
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
        )
    except ResetLabError as exc:
        raise domain((), exc) from None

    def result(r) -> dict[str, Any]:
        out = {
            "id": r.id,
            "name": r.name,
            "stable": r.stable,
            "gain_scale": r.gain_scale,
            "metrics": {k: (fnum(v) if isinstance(v, float) else v) for k, v in r.metrics.items()},
            "t_s": flist(r.t_s),
        }
        for k in ("e", "y", "u"):
            if getattr(r, k) is not None:
                out[k] = flist(getattr(r, k))
        if r.cumulative_psd is not None:
            out["cumulative_psd"] = {
                "freq_hz": flist(r.cumulative_psd["freq_hz"]),
                "value": flist(r.cumulative_psd["value"]),
            }
        return out

    return {"fs_hz": req.fs_hz, "results": [result(r) for r in results]}


def _table(req: TableRequest) -> dict[str, Any]:
    plant = req.plant.to_core()
    try:
        cells = vibration_table(
            plant, duration_s=req.duration_s, quantization_um=req.quantization_um, **(req.params or {})
        )
    except ResetLabError as exc:
        raise domain((), exc) from None
    return {
        "unit": "100 nm",
        "unit_um": UNIT_UM,
        "duration_s": req.duration_s,
        "cells": [{k: (fnum(v) if isinstance(v, float) else v) for k, v in vars(c).items()} for c in cells],
    }


def _model_plant(spec: PlantSpec, why: str):
    """The plant of a request that needs a time-domain model: a measured FRF is refused with a 422 on `plant`."""
    plant = spec.to_core()
    try:
        plant.simulation_model()
    except ResetLabError as exc:
        raise FieldError(("body", "plant"), f"{why}: {exc}") from None
    return plant


def _closed_loop_check(req: ClosedLoopCheckRequest) -> dict[str, Any]:
    plant = _model_plant(req.plant, "the check simulates the loop")
    samples = len(req.controllers) * closedloop.check_samples(req.freq_hz, FS_HZ)
    if samples > MAX_SAMPLES:
        raise FieldError(
            ("body", "freq_hz"),
            f"the check would simulate {samples:,} samples (more than "
            f"{MAX_SAMPLES:,}): fewer controllers or higher frequencies",
        )
    results = []
    for i, spec in enumerate(req.controllers):
        c = _controller(spec, i)
        try:
            pts = closedloop.check(c, plant, req.freq_hz, req.harmonics, req.target)
        except ResetLabError as exc:
            raise domain(("controllers", i), exc) from None
        results.append(
            {
                "id": c.id,
                "name": c.name,
                "points": [
                    {
                        "freq_hz": p.freq_hz,
                        "predicted_peak_db": fnum(20 * np.log10(p.predicted_peak)) if p.predicted_peak > 0 else None,
                        "simulated_peak_db": fnum(20 * np.log10(p.simulated_peak)) if p.simulated_peak > 0 else None,
                        "deviation_db": fnum(p.deviation_db),
                        "resets_per_period": fnum(p.resets_per_period),
                        "resets_as_assumed": p.resets_as_assumed,
                        "stable": p.stable,
                        "predicted_harmonics": {
                            str(n): {"re": v.real, "im": v.imag} for n, v in p.predicted_harmonics.items()
                        },
                        "simulated_harmonics": {
                            str(n): {"re": v.real, "im": v.imag} for n, v in p.simulated_harmonics.items()
                        },
                    }
                    for p in pts
                ],
            }
        )
    return {"assumption": closedloop.ASSUMPTION, "target": req.target, "results": results}


def _design_cglp(req: CglpDesignRequest) -> dict[str, Any]:
    plant = req.plant.to_core()
    try:
        d = solve_cglp(req.target_lead_deg, plant, req.solve_for, **(req.params or {}))
    except ResetLabError as exc:
        raise domain((), exc) from None
    return {
        "solve_for": d.solve_for,
        "value": d.value,
        "lead_deg": d.lead_deg,
        "phase_margin_deg": fnum(d.phase_margin_deg),
        "params": d.params,
    }


def _export(plant_spec: PlantSpec, spec: ControllerSpec, fs_hz: float, name: str):
    plant = plant_spec.to_core()
    c = _controller(spec, 0)
    try:
        return export_controller(c, plant, fs_hz, name)
    except ResetLabError as exc:
        raise domain(("controller",), exc) from None


def _export_files(ex) -> dict[str, str]:
    return {
        f"{ex.name}.h": ex.header,
        f"{ex.name}.c": ex.source,
        f"{ex.name}.json": orjson.dumps(ex.json, option=orjson.OPT_INDENT_2).decode(),
    }


def _stability(req: StabilityRequest) -> dict[str, Any]:
    plant = _model_plant(req.plant, "the stability test needs a model (state space) of the plant")
    results = []
    for i, spec in enumerate(req.controllers):
        c = _controller(spec, i)
        try:
            cert = h_beta(c, plant, req.pade_order)
        except ResetLabError as exc:
            raise domain(("controllers", i), exc) from None
        results.append({"id": c.id, "name": c.name} | vars(cert))
    return {"results": results}


class _Jobs:
    """Background tuning jobs: bounded in number, each in its own thread, polled by id."""

    MAX_RUNNING, KEEP = 2, 16

    def __init__(self, max_seconds: float = 300.0):
        self.MAX_SECONDS = max_seconds
        self.lock = threading.Lock()
        self.jobs: OrderedDict[str, dict[str, Any]] = OrderedDict()

    def start(self, req: TuneRequest) -> str:
        plant = _model_plant(req.plant, "tuning simulates the loop")
        with self.lock:
            if sum(j["status"] == "running" for j in self.jobs.values()) >= self.MAX_RUNNING:
                raise _Busy()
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

        deadline = time.monotonic() + self.MAX_SECONDS

        def progress(frac, trajectory):
            job["progress"] = frac
            job["trajectory"] = [vars(t) for t in trajectory]
            if time.monotonic() > deadline:
                raise ResetLabError(
                    f"tuning stopped after {self.MAX_SECONDS} s (lower maxiter, popsize or duration_s)", "maxiter"
                )

        def run():
            try:
                r = tune_cglp(
                    plant,
                    req.params,
                    req.pm_floor_deg,
                    req.rms,
                    tuple(req.band_hz),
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
                job.update(
                    status="error",
                    error={"loc": ["body"] + [p for p in (exc.field or "").split(".") if p], "msg": str(exc)},
                )
            except Exception as exc:
                job.update(status="error", error={"loc": ["body"], "msg": f"tuning failed: {exc}"})

        threading.Thread(target=run, daemon=True, name=f"tune-{job_id}").start()
        return job_id

    def get(self, job_id: str) -> dict[str, Any] | None:
        with self.lock:
            job = self.jobs.get(job_id)
            return None if job is None else dict(job)


class _LiveSocket:
    """``/api/live``: POST /api/analyze and /api/simulate over one WebSocket, for a tuning session's drags.

    A text message ``{"id": 7, "path": "analyze", "body": {...}}`` (``body`` as for the route) is answered by
    ``{"id": 7, "status": 200, "server_ms": 4.1, "body": {...}}`` or ``{"id": 7, "status": 422, "detail": [...]}``
    (the route's validation, caches, results and errors). Answers go out as they finish, so a simulation does not
    hold up the analysis after it. Without HTTP's per-request work a browser handles an answer as one task
    instead of several (headers, body, promises), each of which waits behind a frame while the user drags.
    """

    # (looked up when called, so tests can replace the module's functions)
    ROUTES = {
        "analyze": (AnalyzeRequest, lambda req: _analyze(req)),
        "simulate": (SimulateRequest, lambda req: _simulate(req)),
    }
    MAX_PENDING = 8  # requests of one socket computing at once; more are refused with 429

    def __init__(self, ws: WebSocket):
        self.ws, self.lock, self.tasks = ws, asyncio.Lock(), set()

    async def serve(self) -> None:
        await self.ws.accept()
        try:
            while True:
                msg = await self.ws.receive()
                if msg["type"] == "websocket.disconnect":
                    break
                self.dispatch(msg.get("text") or msg.get("bytes") or b"")
        except WebSocketDisconnect:
            pass
        finally:
            for task in self.tasks:
                task.cancel()

    def dispatch(self, data: str | bytes) -> None:
        try:
            if len(data) > MAX_BODY_BYTES:
                raise _Refused(413, ["message"], f"message larger than {MAX_BODY_BYTES} bytes")
            try:
                envelope = orjson.loads(data)
            except orjson.JSONDecodeError as exc:
                raise _Refused(400, ["message"], f"not JSON: {exc}") from None
            if not isinstance(envelope, dict):
                raise _Refused(400, ["message"], "a message is an object {id, path, body}")
            msg_id = envelope.get("id")
            if not isinstance(msg_id, int) or isinstance(msg_id, bool):
                raise _Refused(400, ["message", "id"], "id must be an integer")
            if envelope.get("path") not in self.ROUTES:
                raise _Refused(404, ["message", "path"], f"path must be one of {sorted(self.ROUTES)}", msg_id)
            if len(self.tasks) >= self.MAX_PENDING:
                raise _Refused(429, ["message"], f"{self.MAX_PENDING} requests of this socket are running", msg_id)
        except _Refused as exc:
            self.spawn(
                self.send(
                    {
                        "id": exc.msg_id,
                        "status": exc.status,
                        "detail": [{"loc": exc.loc, "msg": exc.msg, "type": "message"}],
                    }
                )
            )
            return
        self.spawn(self.answer(msg_id, *self.ROUTES[envelope["path"]], envelope.get("body")))

    def spawn(self, coro) -> None:
        task = asyncio.ensure_future(coro)
        self.tasks.add(task)
        task.add_done_callback(self.tasks.discard)

    # A drag step's analysis (no margins, no closed-loop harmonics, at most this many controller × frequency values:
    # a few ms) is computed on the event loop. Handing it to the thread pool and back costs two thread wake-ups,
    # each waiting for a core while the browser draws: round trip of a 60 Hz ω_r drag, median of 12 UI-bench
    # passes each, 15.8 ms in the pool, 9.5 ms on the loop.
    INLINE_MAX_VALUES = 4 * 320

    @classmethod
    def _inline(cls, req) -> bool:
        return (
            isinstance(req, AnalyzeRequest)
            and not req.margins
            and not req.closed_loop
            and req.harmonics <= 9
            and len(req.controllers) * len(req.frequencies()) <= cls.INLINE_MAX_VALUES
        )

    async def answer(self, msg_id: int, model, run, body: Any) -> None:
        started = time.perf_counter()
        try:
            req = model.model_validate(body)
            out = dumps(run(req)) if self._inline(req) else await run_in_threadpool(lambda: dumps(run(req)))
        except (ValidationError, FieldError, ResetLabError) as exc:
            await self.send({"id": msg_id, "status": 422, "detail": error_detail(exc)})
            return
        except Exception as exc:  # a bug: answer it (as HTTP's 500 would), never leave the request hanging
            _log.exception("/api/live request %d failed", msg_id)
            await self.send(
                {
                    "id": msg_id,
                    "status": 500,
                    "detail": [{"loc": [], "msg": f"internal error: {exc!r}", "type": "internal"}],
                }
            )
            return
        ms = (time.perf_counter() - started) * 1e3
        # the body is spliced in as serialised, not parsed and written again
        await self.send(b'{"id":%d,"status":200,"server_ms":%.2f,"body":%s}' % (msg_id, ms, out))

    async def send(self, reply: dict[str, Any] | bytes) -> None:
        text = (reply if isinstance(reply, bytes) else dumps(reply)).decode()
        try:
            async with self.lock:
                await self.ws.send_text(text)
        except (WebSocketDisconnect, RuntimeError, OSError):
            pass  # the browser went away; nothing to answer


class _Refused(Exception):
    def __init__(self, status: int, loc: list[str], msg: str, msg_id: int | None = None):
        super().__init__(msg)
        self.status, self.loc, self.msg, self.msg_id = status, loc, msg, msg_id


class _Busy(Exception):
    pass


# ------------------------------------------------------------------------------------------------
# Application


class BodyLimit:
    """ASGI middleware: 413 for bodies over ``limit`` bytes (declared or streamed)."""

    def __init__(self, app, limit: int = MAX_BODY_BYTES):
        self.app, self.limit = app, limit

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        declared = dict(scope.get("headers") or []).get(b"content-length")
        too_big = JSONResponse(
            {
                "detail": [
                    {
                        "loc": ["body"],
                        "msg": f"request body exceeds the limit of {self.limit} bytes (2 MB)",
                        "type": "too_large",
                    }
                ]
            },
            status_code=413,
        )
        if declared is not None and declared.isdigit() and int(declared) > self.limit:
            return await too_big(scope, receive, send)
        seen = 0

        async def counted():
            nonlocal seen
            msg = await receive()
            if msg["type"] == "http.request":
                seen += len(msg.get("body", b""))
                if seen > self.limit:
                    raise _TooLarge()
            return msg

        try:
            return await self.app(scope, counted, send)
        except _TooLarge:
            return await too_big(scope, receive, send)


class ServerTiming:
    """ASGI middleware: a ``Server-Timing: app;dur=<ms>`` header (request received → response started), which
    browsers show in their network panel and expose to the Resource Timing API (the UI latency bench reads it)."""

    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        started = time.perf_counter()

        async def timed(msg):
            if msg["type"] == "http.response.start":
                dur = f"app;dur={(time.perf_counter() - started) * 1e3:.2f}".encode()
                msg = msg | {"headers": list(msg.get("headers", [])) + [(b"server-timing", dur)]}
            await send(msg)

        await self.app(scope, receive, timed)


class ResponseCache:
    """ASGI middleware: identical POST bodies to ``paths`` are answered from memory (200 responses only).

    Analyses are pure functions of the request, so a design viewed by many clients, a reload or a shared
    link costs one computation; the per-controller cache below it covers requests that differ.
    """

    def __init__(self, app, paths=("/api/analyze",), size: int = 64):
        self.app, self.paths, self.cache = app, set(paths), LRU(size)

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http" or scope["method"] != "POST" or scope["path"] not in self.paths:
            return await self.app(scope, receive, send)
        chunks = []
        while True:
            msg = await receive()
            chunks.append(msg.get("body", b""))
            if not msg.get("more_body"):
                break
        body = b"".join(chunks)
        key = (scope["path"], hashlib.sha256(body).digest())
        hit = self.cache.get(key)
        if hit is not None:
            await send(
                {
                    "type": "http.response.start",
                    "status": 200,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(hit)).encode())],
                }
            )
            await send({"type": "http.response.body", "body": hit})
            return
        sent = False

        async def replay():
            nonlocal sent
            if sent:
                return {"type": "http.disconnect"}
            sent = True
            return {"type": "http.request", "body": body, "more_body": False}

        status, parts = 0, []

        async def capture(msg):
            nonlocal status
            if msg["type"] == "http.response.start":
                status = msg["status"]
            elif msg["type"] == "http.response.body":
                parts.append(msg.get("body", b""))
                if not msg.get("more_body") and status == 200:
                    self.cache.put(key, b"".join(parts))
            await send(msg)

        await self.app(scope, replay, capture)


class _TooLarge(Exception):
    pass


_REFUSALS = {
    400: "the body could not be read",
    404: "no such resource",
    413: "request body over the limit (2 MB)",
    422: "refused: where in the request (`loc`) and why (`msg`)",
    429: "too many tuning jobs running",
}


def answers(model: type[BaseModel], *refusals: int, status: int = 200) -> dict[int | str, dict[str, Any]]:
    """The ``responses=`` of a route: its answer's model (documented, not validated: routes return orjson bytes)
    and the refusals it can give, each an :class:`ErrorResponse`."""
    documented: dict[int | str, dict[str, Any]] = {status: {"model": model}}
    for code in refusals:
        documented[code] = {
            "model": ParseErrorResponse if code == 400 else ErrorResponse,
            "description": _REFUSALS[code],
        }
    return documented


EXPORT_FILE_ANSWERS: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "the file, as an attachment",
        "content": {"text/x-c": {"schema": {"type": "string"}}, "application/json": {"schema": {"type": "object"}}},
    },
    422: {"model": ErrorResponse, "description": _REFUSALS[422]},
}


def create_app(static_dir: Path | None = STATIC_DIR, stage_view=None, tune_seconds: float = 300.0) -> FastAPI:
    """The app; ``stage_view`` is the running :class:`resetlab.viz.StageView` (3D view), if any; tuning jobs
    stop after ``tune_seconds``."""
    jobs = _Jobs(tune_seconds)
    app = FastAPI(
        title="ResetLab",
        version=__version__,
        description="Describing functions, harmonics, margins and simulation of reset control loops.",
    )

    @app.exception_handler(FieldError)
    @app.exception_handler(ResetLabError)
    @app.exception_handler(RequestValidationError)
    async def _refused(_: Request, exc: Exception):
        return JSONResponse({"detail": error_detail(exc)}, status_code=422)

    @app.get("/api/health", response_model=None, responses=answers(HealthResponse))
    def health() -> dict[str, str]:
        return {"status": "ok", "version": __version__}

    @app.get("/api/presets", response_model=None, responses=answers(PresetsResponse))
    def presets() -> dict[str, Any]:
        p = stage_plant()
        return {
            "params": {
                k: {"value": v.value, "unit": v.unit, "min": v.min, "max": v.max, "label": v.label}
                for k, v in PARAMS.items()
            },
            "controllers": [{"id": i, "name": n, "structure": structure(i).to_dict()} for i, n in PRESETS.items()],
            "plants": [
                {
                    "kind": "stage",
                    "name": "stage model",
                    "num": list(p.num),
                    "den": list(p.den),
                    "delay_s": p.delay_s,
                    "default": True,
                },
                {"kind": "tf", "name": "custom transfer function", "fields": ["num", "den", "delay_s"]},
                {"kind": "frd", "name": "measured FRF (analysis only)", "fields": ["freq_hz", "re", "im"]},
            ],
        }

    @app.post("/api/analyze", responses=answers(AnalyzeResponse, 422, 413, 400))
    def analyze(req: AnalyzeRequest) -> Response:
        return json_response(_analyze(req))

    @app.post("/api/simulate", responses=answers(SimulateResponse, 422, 413, 400))
    def simulate(req: SimulateRequest) -> Response:
        return json_response(_simulate(req))

    @app.websocket("/api/live")
    async def live(ws: WebSocket) -> None:
        await _LiveSocket(ws).serve()

    @app.post("/api/table", responses=answers(TableResponse, 422, 413, 400))
    def table(req: TableRequest) -> Response:
        return json_response(_table(req))

    @app.post("/api/closed_loop_check", responses=answers(ClosedLoopCheckResponse, 422, 413, 400))
    def closed_loop_check(req: ClosedLoopCheckRequest) -> Response:
        return json_response(_closed_loop_check(req))

    @app.post("/api/design/cglp", responses=answers(DesignCglpResponse, 422, 413, 400))
    def design_cglp(req: CglpDesignRequest) -> Response:
        return json_response(_design_cglp(req))

    @app.get("/api/viz", responses=answers(VizState))
    def viz_state() -> Response:
        """Where the 3D stage view (viser) listens and what it shows; ``port`` null when it is not running."""
        if stage_view is None:
            return json_response({"port": None, "scenarios": [], "controllers": None, "scenario": None})
        from ..viz.stage3d import SCENARIOS

        return json_response(
            {
                "port": stage_view.port,
                "scenarios": list(SCENARIOS),
                "controllers": list(stage_view.controllers),
                "scenario": stage_view.scenario,
                "nodes": len(stage_view.node_names),
            }
        )

    @app.post("/api/viz", responses=answers(VizState, 422, 413, 400))
    def viz_set(req: VizRequest) -> Response:
        if stage_view is None:
            raise FieldError(("body",), "the 3D view is not running (start the server without --no-viser)")
        try:
            stage_view.set_design(tuple(req.controllers), req.scenario)
        except ValueError as exc:
            raise FieldError(("body", "scenario"), str(exc)) from None
        return viz_state()

    @app.post("/api/export", responses=answers(ExportResponse, 422, 413, 400))
    def export(req: ExportRequest) -> Response:
        ex = _export(req.plant, req.controller, req.fs_hz, req.name)
        return json_response(
            {
                "name": ex.name,
                "fs_hz": ex.fs_hz,
                "gain_scale": ex.gain_scale,
                "files": _export_files(ex),
                "json": ex.json,
            }
        )

    @app.get("/api/export/{preset_id}/{filename}", responses=EXPORT_FILE_ANSWERS)
    def export_file(preset_id: str, filename: str, request: Request) -> Response:
        """Download ``resetlab.h``, ``resetlab.c`` or ``resetlab.json`` of a preset on the stage model.

        Query: ``fs_hz`` and any preset parameter by name (e.g. ``?w_r_rad_s=1500&gamma=0.2``)."""
        q = dict(request.query_params)
        try:
            fs = float(q.pop("fs_hz", 10_000.0))
            params = {k: (v.lower() in ("1", "true", "yes") if k == "normalize" else float(v)) for k, v in q.items()}
        except ValueError:
            raise FieldError(("query",), "fs_hz and parameters must be numbers") from None
        stem, _, ext = filename.rpartition(".")
        if ext not in ("h", "c", "json") or not stem:
            raise FieldError(("path", "filename"), "filename must be NAME.h, NAME.c or NAME.json")
        try:
            spec = ControllerSpec(preset=preset_id, params=params)
            req = ExportRequest(controller=spec, fs_hz=fs, name=stem)
        except ValidationError as exc:
            err = exc.errors()[0]
            where = "preset_id" if "preset" in err["loc"] else ("filename" if "name" in err["loc"] else "query")
            raise FieldError(("path", where) if where != "query" else ("query",), err["msg"]) from None
        try:
            text = _export_files(_export(req.plant, req.controller, req.fs_hz, req.name))[filename]
        except FieldError as exc:  # a parameter of the query string
            raise FieldError(("query",) + tuple(exc.loc[-1:]) if "params" in exc.loc else exc.loc, exc.msg) from None
        media = "application/json" if ext == "json" else "text/x-c"
        return Response(text, media_type=media, headers={"Content-Disposition": f'attachment; filename="{filename}"'})

    @app.post("/api/stability", responses=answers(StabilityResponse, 422, 413, 400))
    def stability(req: StabilityRequest) -> Response:
        return json_response(_stability(req))

    @app.post("/api/tune", status_code=202, responses=answers(TuneStarted, 422, 413, 400, 429, status=202))
    def tune(req: TuneRequest) -> Response:
        try:
            job_id = jobs.start(req)
        except _Busy:
            return JSONResponse(
                {
                    "detail": [
                        {
                            "loc": ["body"],
                            "msg": f"{_Jobs.MAX_RUNNING} tuning jobs are running; poll them or try again shortly",
                            "type": "busy",
                        }
                    ]
                },
                status_code=429,
            )
        return JSONResponse({"job_id": job_id, "poll": f"/api/tune/{job_id}"}, status_code=202)

    @app.get("/api/tune/{job_id}", responses=answers(TuneStatus, 404, 422))
    def tune_status(job_id: str) -> Response:
        job = jobs.get(job_id)
        if job is None:
            return JSONResponse(
                {"detail": [{"loc": ["path", "job_id"], "msg": "no such tuning job", "type": "not_found"}]},
                status_code=404,
            )
        return json_response(job)

    app.add_middleware(ResponseCache)
    app.add_middleware(BodyLimit)  # bodies over the limit never reach the cache
    app.add_middleware(ServerTiming)  # outermost: times everything the server does for a request
    if static_dir is not None and Path(static_dir).is_dir():
        app.mount("/", StaticFiles(directory=str(static_dir), html=True), name="static")
    return app
