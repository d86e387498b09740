"""What the routers share: the OpenAPI description of their answers and refusals."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel

from ..schemas import ErrorResponse, ParseErrorResponse

Responses = dict[int | str, dict[str, Any]]

REFUSALS = {
    400: "the body could not be read",
    404: "no such resource",
    413: "request body over the limit (2 MB)",
    422: "refused: where in the request (`loc`) and why (`msg`)",
    429: "too many tuning jobs running",
    503: "not ready yet (the 3D view while it starts): ask again after Retry-After seconds",
}
BODY_REFUSALS = (400, 413, 422)
"""what any route with a JSON body can answer besides its success"""


def refusals(*codes: int) -> Responses:
    """The refusals a route can give, each an :class:`ErrorResponse` (FastAPI's own 400 has a message instead)."""
    return {
        code: {"model": ParseErrorResponse if code == 400 else ErrorResponse, "description": REFUSALS[code]}
        for code in codes
    }


def answers(model: type[BaseModel], *codes: int, status: int = 200) -> Responses:
    """The ``responses=`` of a route: its answer's model (documented, not validated: routes return orjson bytes)
    and its :func:`refusals`."""
    return {status: {"model": model}, **refusals(*codes)}
