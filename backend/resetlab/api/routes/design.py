"""Design helpers: a CgLp element's parameter for a wanted phase lead."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import Response

from ..deps import ComputationsDep
from ..schemas import CglpDesignRequest, DesignCglpResponse
from ..serialize import json_response
from .common import BODY_REFUSALS, answers, computed

router = APIRouter(tags=["design"])


@router.post("/api/design/cglp", responses=answers(DesignCglpResponse, *BODY_REFUSALS))
async def design_cglp(request: Request, req: CglpDesignRequest, computations: ComputationsDep) -> Response:
    """``w_r_rad_s`` (or ``gamma``) giving the CgLp element ``target_lead_deg`` of phase lead at the crossover;
    the parameters with it and the phase margin they give."""
    return await computed(request, lambda: json_response(computations.design_cglp(req)))
