"""What the routes share, kept in ``app.state`` by :func:`.app.create_app` and handed to them through ``Depends``.

Tests replace any of them with ``app.dependency_overrides[deps.computations] = lambda: ...``. The dependencies are
async so that FastAPI resolves them on the event loop, not with a trip through its thread pool.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Protocol

from fastapi import Depends
from starlette.requests import HTTPConnection

from ..core.plants import Plant
from .compute import Computations
from .jobs import TuneJobs
from .sweeps import SweepJobs


class StageView(Protocol):
    """What the API uses of :class:`resetlab.viz.StageView` (not imported here: it loads viser)."""

    port: int
    controllers: tuple[str, ...]
    scenario: str
    node_names: list[str]
    names: tuple[str, ...]
    params: dict[str, float | bool | str] | None
    plant_text: str

    def set_design(
        self,
        controllers: tuple[str, str],
        scenario: str,
        params: dict[str, float | bool | str] | None = None,
        plant: Plant | None = None,
        plant_kind: str = "stage",
    ) -> None: ...


@dataclass(frozen=True)
class Settings:
    tune_seconds: float = 300.0
    """tuning jobs stop after this long"""
    live_max_pending: int = 8
    """requests of one /api/live socket computing at once; more are refused with 429"""
    allowed_origins: tuple[str, ...] = ()
    """web origins (``http://host:port``) besides the server's own whose pages may open /api/live"""


async def settings(conn: HTTPConnection) -> Settings:
    return conn.app.state.settings


async def computations(conn: HTTPConnection) -> Computations:
    return conn.app.state.computations


async def jobs(conn: HTTPConnection) -> TuneJobs:
    return conn.app.state.jobs


async def stage_view(conn: HTTPConnection) -> StageView | None:
    """The running 3D stage view (viser), None when the server runs without it."""
    return conn.app.state.stage_view


SettingsDep = Annotated[Settings, Depends(settings)]
ComputationsDep = Annotated[Computations, Depends(computations)]
JobsDep = Annotated[TuneJobs, Depends(jobs)]
StageViewDep = Annotated[StageView | None, Depends(stage_view)]


async def sweeps(conn: HTTPConnection) -> SweepJobs:
    return conn.app.state.sweeps


SweepsDep = Annotated[SweepJobs, Depends(sweeps)]
