"""The REST routes, one :class:`fastapi.APIRouter` per resource (its tag in /openapi.json)."""

from . import analysis, closed_loop, design, export, meta, simulation, sweep, tune, viz

ROUTERS = [r.router for r in (meta, analysis, simulation, closed_loop, design, export, tune, viz, sweep)]

__all__ = ["ROUTERS"]
