"""Export of a controller as C code and JSON, discretised for a sample rate."""

from __future__ import annotations

from typing import cast

from fastapi import APIRouter, Request
from fastapi.responses import Response
from pydantic import ValidationError

from ...core.presets import CHOICES
from ..deps import ComputationsDep
from ..errors import FieldError
from ..schemas import ControllerSpec, ExportRequest, ExportResponse, PresetId, TFSpec
from ..serialize import export_files, export_json, json_response
from .common import BODY_REFUSALS, Responses, answers, refusals

router = APIRouter(tags=["export"])

FILE_ANSWERS: Responses = {
    200: {
        "description": "the file, as an attachment",
        "content": {"text/x-c": {"schema": {"type": "string"}}, "application/json": {"schema": {"type": "object"}}},
    },
    **refusals(422),
}


@router.post("/api/export", responses=answers(ExportResponse, *BODY_REFUSALS))
def export(req: ExportRequest, computations: ComputationsDep) -> Response:
    """The controller discretised at ``fs_hz`` (Tustin, resets at the sampling instants) as ``NAME.h``, ``NAME.c``
    and ``NAME.json``."""
    return json_response(export_json(computations.export(req)))


@router.get("/api/export/{preset_id}/{filename}", responses=FILE_ANSWERS)
def export_file(preset_id: str, filename: str, request: Request, computations: ComputationsDep) -> Response:
    """Download ``resetlab.h``, ``resetlab.c`` or ``resetlab.json`` of a preset on the stage model.

    Query: ``fs_hz``, ``min_reset_interval_s``, a reset trigger as ``reset_trigger_num`` and ``reset_trigger_den``
    (comma-separated coefficients) and any preset parameter by name (e.g. ``?w_r_rad_s=1500&gamma=0.2``)."""
    q = dict(request.query_params)
    trigger = {k: q.pop(f"reset_trigger_{k}") for k in ("num", "den") if f"reset_trigger_{k}" in q}
    if len(trigger) == 1:
        raise FieldError(("query",), "reset_trigger_num and reset_trigger_den are given together")
    try:
        fs = float(q.pop("fs_hz", 10_000.0))
        interval = float(q.pop("min_reset_interval_s", 0.0))
        coeffs = {k: [float(x) for x in v.split(",")] for k, v in trigger.items()}
        params: dict[str, float | bool | str] = {
            k: (v.lower() in ("1", "true", "yes") if k == "normalize" else v if k in CHOICES else float(v))
            for k, v in q.items()
        }
    except ValueError:
        raise FieldError(
            ("query",), "fs_hz, min_reset_interval_s, the trigger's coefficients and parameters must be numbers"
        ) from None
    stem, _, ext = filename.rpartition(".")
    if ext not in ("h", "c", "json") or not stem:
        raise FieldError(("path", "filename"), "filename must be NAME.h, NAME.c or NAME.json")
    try:
        spec = ControllerSpec(
            preset=cast(PresetId, preset_id), params=params, reset_trigger=TFSpec(**coeffs) if coeffs else None
        )
        req = ExportRequest(controller=spec, fs_hz=fs, name=stem, min_reset_interval_s=interval)
    except ValidationError as exc:
        err = exc.errors()[0]
        if "preset" in err["loc"] or "name" in err["loc"]:
            raise FieldError(("path", "preset_id" if "preset" in err["loc"] else "filename"), err["msg"]) from None
        named = [k for k in ("min_reset_interval_s", "reset_trigger") if k in err["loc"]]
        raise FieldError(("query", *named), err["msg"]) from None
    try:
        text = export_files(computations.export(req))[filename]
    except FieldError as exc:  # a parameter or the trigger of the query string
        if "params" in exc.loc or "reset_trigger" in exc.loc:
            raise FieldError(("query", *exc.loc[-1:]), exc.msg) from None
        raise
    media = "application/json" if ext == "json" else "text/x-c"
    return Response(text, media_type=media, headers={"Content-Disposition": f'attachment; filename="{filename}"'})
