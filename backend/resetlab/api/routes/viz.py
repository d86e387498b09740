"""The 3D stage view (viser): where it listens, and the two controllers and the scenario it animates."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from fastapi.responses import Response

from ..deps import StageView, StageViewDep
from ..errors import FieldError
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
    }


@router.get("/api/viz", responses=answers(VizState))
def viz_state(view: StageViewDep) -> Response:
    """Where the 3D stage view (viser) listens and what it shows; ``port`` null when it is not running."""
    return json_response(_state(view))


@router.post("/api/viz", responses=answers(VizState, *BODY_REFUSALS))
def viz_set(req: VizRequest, view: StageViewDep) -> Response:
    """Show two preset controllers side by side on a scenario of the view; a 422 when it is not running."""
    if view is None:
        raise FieldError(("body",), "the 3D view is not running (start the server without --no-viser)")
    try:
        view.set_design(req.controllers, req.scenario)
    except ValueError as exc:
        raise FieldError(("body", "scenario"), str(exc)) from None
    return json_response(_state(view))
