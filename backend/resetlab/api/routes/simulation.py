"""Time-domain simulation of the reset loops, and the paper's vibration table."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import Response

from ..deps import ComputationsDep
from ..schemas import SimulateRequest, SimulateResponse, TableRequest, TableResponse
from ..serialize import json_response
from .common import BODY_REFUSALS, answers, computed

router = APIRouter(tags=["simulation"])


@router.post("/api/simulate", responses=answers(SimulateResponse, *BODY_REFUSALS))
async def simulate(request: Request, req: SimulateRequest, computations: ComputationsDep) -> Response:
    """Simulate each controller in the loop with the plant on a step, sine or noise scenario: its metrics and the
    signals asked for in ``signals`` (decimated to ``max_points``, keeping each bucket's extrema)."""
    return await computed(request, lambda: json_response(computations.simulate(req)))


@router.post("/api/table", responses=answers(TableResponse, *BODY_REFUSALS))
async def table(request: Request, req: TableRequest, computations: ComputationsDep) -> Response:
    """The paper's Table 1 (measured RMS and maximum errors) beside the simulated vibration matrix of the eight
    presets, in units of 100 nm."""
    return await computed(request, lambda: json_response(computations.table(req)))
