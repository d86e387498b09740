"""Frequency-domain analysis: DF, HOSIDF, loops, margins and closed-loop harmonics of each controller."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import Response

from ..deps import ComputationsDep
from ..schemas import AnalyzeRequest, AnalyzeResponse
from ..serialize import PartsResponse
from .common import BODY_REFUSALS, answers, computed

router = APIRouter(tags=["analysis"])


@router.post("/api/analyze", responses=answers(AnalyzeResponse, *BODY_REFUSALS))
async def analyze(request: Request, req: AnalyzeRequest, computations: ComputationsDep) -> Response:
    """Describing function, odd higher-order sinusoidal input describing functions, open loop with the plant,
    sensitivity and margins of each controller on a frequency grid; with ``closed_loop``, the closed-loop error
    harmonics for a unit sine reference and disturbance. Identical requests are answered from a cache."""
    return await computed(request, lambda: PartsResponse(computations.analyze(req).parts()))
