"""The 3D stage view (viser): whether it runs, where it listens, and what it animates: two controllers of the design
(its parameters and plant) on a scenario."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from fastapi.responses import Response

from ...core.errors import ResetLabError
from ..compute import model_plant
from ..deps import StageView, StageViewDep
from ..errors import FieldError, domain, refusal
from ..schemas import VizRequest, VizState
from ..serialize import json_response
from .common import BODY_REFUSALS, answers

router = APIRouter(tags=["viz"])

#: how soon to ask again while the view starts (s): it takes a few seconds after the server answers
RETRY_AFTER_S = 1


def _status(view: StageView | None) -> str:
    """off (the server runs without it), starting (its thread builds it), running, failed; a view without a
    ``status`` (one built before the app) runs."""
    return "off" if view is None else str(getattr(view, "status", "running"))


def _state(view: StageView | None) -> dict[str, Any]:
    status = _status(view)
    if view is None or status != "running":
        error = getattr(view, "error", None) if status == "failed" else None
        return {
            "status": status,
            "port": None,
            "scenarios": [],
            "controllers": None,
            "scenario": None,
            **({"error": error} if error else {}),
        }
    from ...viz.stage3d import SCENARIOS

    return {
        "status": status,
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
    """Whether the 3D stage view (viser) runs (``status``: off, starting, running, failed), where it listens
    (``port``, null unless it runs) and what it shows. It starts a few seconds after the server answers."""
    return json_response(_state(view))


@router.post("/api/viz", responses=answers(VizState, *BODY_REFUSALS, 503))
def viz_set(req: VizRequest, view: StageViewDep) -> Response:
    """Show two preset controllers with the design's parameters on its plant, side by side, on a scenario of the
    view; a 503 (with Retry-After) while it starts, a 422 when it is off or failed, for a measured FRF (no
    time-domain model) or a refused parameter."""
    status = _status(view)
    if status == "starting":
        answer = refusal(503, ["body"], "the 3D view is starting: ask again in a moment", "starting")
        answer.headers["Retry-After"] = str(RETRY_AFTER_S)
        return answer
    if view is None or status != "running":
        reason = getattr(view, "error", None) or "the 3D view is not running (start the server without --no-viser)"
        raise FieldError(("body",), reason)
    plant = model_plant(req.plant, "the 3D view simulates the loop")
    try:
        view.set_design(req.controllers, req.scenario, req.params, plant, req.plant.kind)
    except ResetLabError as exc:
        raise domain(() if (exc.field or "").startswith("params") else ("params",), exc) from None
    except ValueError as exc:
        raise FieldError(("body", "scenario"), str(exc)) from None
    return json_response(_state(view))
