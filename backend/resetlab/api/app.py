"""The FastAPI application: the routers over :mod:`resetlab.core`, refusals as 422 with the field path, the UI at /."""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator
from pathlib import Path

from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError
from fastapi.staticfiles import StaticFiles

from .. import __version__
from ..core.errors import ResetLabError
from . import live
from .compute import Computations
from .deps import Settings, StageView
from .errors import FieldError, crashed, refused
from .jobs import TuneJobs
from .middleware import BodyLimit, ResponseCache, ServerTiming
from .routes import ROUTERS
from .sweeps import SweepJobs
from .workers import AnalysisWorkers

STATIC_DIR = Path(__file__).resolve().parents[3] / "static"


@contextlib.asynccontextmanager
async def _lifespan(app: FastAPI) -> AsyncIterator[None]:
    """At the server's shutdown, its analysis workers stop (their semaphores and processes are released)."""
    yield
    workers = app.state.computations.workers
    if workers is not None:
        await asyncio.to_thread(workers.shutdown)


def create_app(
    static_dir: Path | None = STATIC_DIR,
    stage_view: StageView | None = None,
    tune_seconds: float = 300.0,
    allowed_origins: tuple[str, ...] = (),
    analysis_workers: int = 0,
    dask_scheduler: str | None = None,
    sweep_seconds: float = 600.0,
) -> FastAPI:
    """The app; ``stage_view`` is the running :class:`resetlab.viz.StageView` (3D view), if any; tuning jobs
    stop after ``tune_seconds``; pages of ``allowed_origins`` may use /api/live besides the server's own;
    ``analysis_workers`` worker processes compute analyses once started (``app.state.computations.workers.start()``,
    :mod:`.workers`; 0: in the request's thread); sweeps run on the Dask scheduler at ``dask_scheduler`` (else the
    local process pool) and stop after ``sweep_seconds``."""
    app = FastAPI(
        lifespan=_lifespan,
        title="ResetLab",
        version=__version__,
        description="Describing functions, harmonics, margins and simulation of reset control loops.",
    )
    app.state.settings = settings = Settings(tune_seconds=tune_seconds, allowed_origins=allowed_origins)
    workers = AnalysisWorkers(analysis_workers) if analysis_workers > 0 else None
    app.state.computations = Computations(workers)

    app.state.jobs = TuneJobs(settings.tune_seconds)
    app.state.stage_view = stage_view
    app.state.sweeps = SweepJobs(sweep_seconds, dask_scheduler)

    for exc in (FieldError, ResetLabError, RequestValidationError):
        app.add_exception_handler(exc, refused)
    app.add_exception_handler(Exception, crashed)
    for router in ROUTERS:
        app.include_router(router)
    app.include_router(live.router)

    app.add_middleware(ResponseCache)
    app.add_middleware(BodyLimit)  # bodies over the limit never reach the cache
    app.add_middleware(ServerTiming)  # outermost: times everything the server does for a request
    if static_dir is not None and Path(static_dir).is_dir():
        app.mount("/", StaticFiles(directory=str(static_dir), html=True), name="static")
    return app
