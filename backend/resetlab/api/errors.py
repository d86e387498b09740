"""Refusals: where in a request (``loc``) and why (``msg``), as the ``detail`` list of a 4xx body."""

from __future__ import annotations

import math
from typing import Any

from fastapi import Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import ValidationError

from ..core.errors import ResetLabError

Loc = tuple[str | int, ...]


class FieldError(Exception):
    """A domain error with its location in the request (``("body", "controllers", 0, ...)``)."""

    def __init__(self, loc: Loc, msg: str):
        super().__init__(msg)
        self.loc = loc
        self.msg = msg


def field_loc(exc: ResetLabError) -> Loc:
    """The dotted ``field`` of a core error as a location (``"params.k_p"`` → ``("params", "k_p")``)."""
    return tuple(p for p in (exc.field or "").split(".") if p)


def domain(loc_prefix: Loc, exc: ResetLabError) -> FieldError:
    """A core error raised while computing the part of the body at ``loc_prefix``."""
    return FieldError(("body", *loc_prefix, *field_loc(exc)), str(exc))


def error_detail(exc: Exception) -> list[dict[str, Any]]:
    """The 422 ``detail`` of a refused request: where in the body (``loc``) and why (``msg``)."""
    if isinstance(exc, ResetLabError):
        exc = domain((), exc)
    if isinstance(exc, FieldError):
        return [{"loc": list(exc.loc), "msg": exc.msg, "type": "value_error"}]
    if not isinstance(exc, ValidationError | RequestValidationError):
        raise TypeError(f"not a refusal: {exc!r}")
    # pydantic's errors (RequestValidationError's locs start with "body"), made JSON-safe: inputs may hold
    # non-finite numbers or bytes
    prefix = [] if isinstance(exc, RequestValidationError) else ["body"]
    out: list[dict[str, Any]] = []
    for e in exc.errors():
        item: dict[str, Any] = {
            "loc": prefix + list(e.get("loc", ())),
            "msg": e.get("msg", ""),
            "type": e.get("type", ""),
        }
        ctx = bounds_ctx(e.get("ctx"))
        if ctx:
            item["ctx"] = ctx
        out.append(item)
    return out


def bounds_ctx(ctx: Any) -> dict[str, float | int | str]:
    """The JSON-safe part of a pydantic error's ``ctx``: finite numbers and strings (bounds such as ``le``, ``gt``)."""
    if not isinstance(ctx, dict):
        return {}
    safe: dict[str, float | int | str] = {}
    for key, value in ctx.items():
        if isinstance(value, bool):
            continue
        if isinstance(value, str) or (isinstance(value, int | float) and math.isfinite(value)):
            safe[str(key)] = value
    return safe


def refusal(status: int, loc: list[str | int], msg: str, kind: str) -> JSONResponse:
    """A refusal that is not a validation error (413, 404, 429) in the same shape as a 422."""
    return JSONResponse({"detail": [{"loc": loc, "msg": msg, "type": kind}]}, status_code=status)


async def refused(_: Request, exc: Exception) -> JSONResponse:
    """The exception handler of :class:`FieldError`, :class:`ResetLabError` and pydantic's errors: a 422."""
    return JSONResponse({"detail": error_detail(exc)}, status_code=422)
