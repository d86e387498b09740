"""Design helpers: a CgLp element's parameter for a wanted phase lead."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import Response

from ..deps import ComputationsDep
from ..schemas import CglpDesignRequest, DesignCglpResponse
from ..serialize import json_response
from .common import BODY_REFUSALS, answers

router = APIRouter(tags=["design"])


@router.post("/api/design/cglp", responses=answers(DesignCglpResponse, *BODY_REFUSALS))
def design_cglp(req: CglpDesignRequest, computations: ComputationsDep) -> Response:
    """``w_r_rad_s`` (or ``gamma``) giving the CgLp element ``target_lead_deg`` of phase lead at the crossover;
    the parameters with it and the phase margin they give."""
    return json_response(computations.design_cglp(req))
