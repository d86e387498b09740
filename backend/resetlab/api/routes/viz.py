"""The 3D stage view (viser): where it listens, and what it animates: two controllers of the design (its parameters
and plant) on a scenario."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from fastapi.responses import Response

from ...core.errors import ResetLabError
from ..compute import model_plant
from ..deps import StageView, StageViewDep
from ..errors import FieldError, domain
from ..schemas import VizRequest, VizState
from ..serialize import json_response
from .common import BODY_REFUSALS, answers

router = APIRouter(tags=["viz"])


def _state(view: StageView | None) -> dict[str, Any]:
    if view is None:
        return {"port": None, "scenarios": [], "controllers": None, "scenario": None}
    from ...viz.stage3d import SCENARIOS

    return {
        "port": view.port,
        "scenarios": list(SCENARIOS),
        "controllers": list(view.controllers),
        "scenario": view.scenario,
        "nodes": len(view.node_names),
        "names": list(view.names),
        **({"params": view.params} if view.params is not None else {}),
        "plant": view.plant_text,
    }


@router.get("/api/viz", responses=answers(VizState))
def viz_state(view: StageViewDep) -> Response:
    """Where the 3D stage view (viser) listens and what it shows; ``port`` null when it is not running."""
    return json_response(_state(view))


@router.post("/api/viz", responses=answers(VizState, *BODY_REFUSALS))
def viz_set(req: VizRequest, view: StageViewDep) -> Response:
    """Show two preset controllers with the design's parameters on its plant, side by side, on a scenario of the
    view; a 422 when it is not running, for a measured FRF (no time-domain model) or a refused parameter."""
    if view is None:
        raise FieldError(("body",), "the 3D view is not running (start the server without --no-viser)")
    plant = model_plant(req.plant, "the 3D view simulates the loop")
    try:
        view.set_design(req.controllers, req.scenario, req.params, plant, req.plant.kind)
    except ResetLabError as exc:
        raise domain(() if (exc.field or "").startswith("params") else ("params",), exc) from None
    except ValueError as exc:
        raise FieldError(("body", "scenario"), str(exc)) from None
    return json_response(_state(view))
