"""Export of a controller as C code and JSON, discretised for a sample rate."""

from __future__ import annotations

from typing import cast

from fastapi import APIRouter, Request
from fastapi.responses import Response
from pydantic import ValidationError

from ...core.presets import CHOICES
from ..deps import ComputationsDep
from ..errors import FieldError
from ..schemas import ControllerSpec, ExportRequest, ExportResponse, PresetId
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

    Query: ``fs_hz`` and any preset parameter by name (e.g. ``?w_r_rad_s=1500&gamma=0.2``)."""
    q = dict(request.query_params)
    try:
        fs = float(q.pop("fs_hz", 10_000.0))
        params: dict[str, float | bool | str] = {
            k: (v.lower() in ("1", "true", "yes") if k == "normalize" else v if k in CHOICES else float(v))
            for k, v in q.items()
        }
    except ValueError:
        raise FieldError(("query",), "fs_hz and parameters must be numbers") from None
    stem, _, ext = filename.rpartition(".")
    if ext not in ("h", "c", "json") or not stem:
        raise FieldError(("path", "filename"), "filename must be NAME.h, NAME.c or NAME.json")
    try:
        spec = ControllerSpec(preset=cast(PresetId, preset_id), params=params)
        req = ExportRequest(controller=spec, fs_hz=fs, name=stem)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = "preset_id" if "preset" in err["loc"] else ("filename" if "name" in err["loc"] else "query")
        raise FieldError(("path", where) if where != "query" else ("query",), err["msg"]) from None
    try:
        text = export_files(computations.export(req))[filename]
    except FieldError as exc:  # a parameter of the query string
        raise FieldError(("query", *exc.loc[-1:]) if "params" in exc.loc else exc.loc, exc.msg) from None
    media = "application/json" if ext == "json" else "text/x-c"
    return Response(text, media_type=media, headers={"Content-Disposition": f'attachment; filename="{filename}"'})
