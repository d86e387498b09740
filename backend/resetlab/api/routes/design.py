"""Design helpers: a CgLp element's parameter for a wanted phase lead; a reset trigger for a band."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import Response

from ..deps import ComputationsDep
from ..schemas import CglpDesignRequest, DesignCglpResponse, DesignTriggerResponse, TriggerDesignRequest
from ..serialize import json_response
from .common import BODY_REFUSALS, answers, computed

router = APIRouter(tags=["design"])


@router.post("/api/design/cglp", responses=answers(DesignCglpResponse, *BODY_REFUSALS))
async def design_cglp(request: Request, req: CglpDesignRequest, computations: ComputationsDep) -> Response:
    """``w_r_rad_s`` (or ``gamma``) giving the CgLp element ``target_lead_deg`` of phase lead at the crossover;
    the parameters with it and the phase margin they give."""
    return await computed(request, lambda: json_response(computations.design_cglp(req)))


@router.post("/api/design/trigger", responses=answers(DesignTriggerResponse, *BODY_REFUSALS))
async def design_trigger(request: Request, req: TriggerDesignRequest, computations: ComputationsDep) -> Response:
    """A first-order lead or lag reset trigger C_s for the controller that restores two resets per period over
    ``band_hz`` by the closed-loop prediction, with the smallest change of the DF phase at ω_c; resets per period and
    the error peak without and with it, predicted and simulated (closed-loop check), at frequencies of the band."""
    return await computed(request, lambda: json_response(computations.design_trigger(req)))
