"""Closed-loop checks: the HOSIDF prediction against simulation, and the H_beta stability certificate."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import Response

from ..deps import ComputationsDep
from ..schemas import ClosedLoopCheckRequest, ClosedLoopCheckResponse, StabilityRequest, StabilityResponse
from ..serialize import json_response
from .common import BODY_REFUSALS, answers, computed

router = APIRouter(tags=["closed_loop"])


@router.post("/api/closed_loop_check", responses=answers(ClosedLoopCheckResponse, *BODY_REFUSALS))
async def closed_loop_check(request: Request, req: ClosedLoopCheckRequest, computations: ComputationsDep) -> Response:
    """At each frequency: the closed-loop error peak predicted from the HOSIDFs against the simulated one, and
    whether the loop resets twice per period as the prediction assumes."""
    return await computed(request, lambda: json_response(computations.closed_loop_check(req)))


@router.post("/api/stability", responses=answers(StabilityResponse, *BODY_REFUSALS))
async def stability(request: Request, req: StabilityRequest, computations: ComputationsDep) -> Response:
    """The H_beta condition for each controller on the plant (its delay as a Padé approximation of
    ``pade_order``): certified, or not certified (which does not mean unstable)."""
    return await computed(request, lambda: json_response(computations.stability(req)))
