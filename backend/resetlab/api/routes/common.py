"""What the routers share: the OpenAPI description of their answers and refusals."""

from __future__ import annotations

import asyncio
import logging
import threading
from collections.abc import Callable
from typing import Any

import anyio
from fastapi import Request
from fastapi.responses import Response
from pydantic import BaseModel

from ...core import cancel
from ..errors import refusal
from ..schemas import ErrorResponse, ParseErrorResponse
from ..serialize import JSONDict, json_response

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


DISCONNECT_POLL_S = 0.1
"""how often a computing route looks whether its client is still there"""
_log = logging.getLogger("resetlab")


async def computed(request: Request, work: Callable[[], Response]) -> Response:
    """``work()`` (a computation and its answer) on a worker thread under :func:`.cancel.scope`, while the event
    loop watches the client: when it disconnects, the scope's event is set and the core stops at its next
    :func:`.cancel.check` (within a controller, a chunk of samples). The client is gone then: one info line in the
    log, and an empty 499 that nobody reads."""
    event = threading.Event()

    def run() -> Response:
        with cancel.scope(event):
            return work()

    async def watch() -> None:
        while not event.is_set():
            if await request.is_disconnected():
                event.set()
                return
            await asyncio.sleep(DISCONNECT_POLL_S)

    watcher = asyncio.create_task(watch())
    try:
        return await anyio.to_thread.run_sync(run)
    except cancel.Cancelled:
        _log.info("%s %s: the client disconnected; its computation stopped", request.method, request.url.path)
        return Response(status_code=499)
    finally:
        event.set()
        watcher.cancel()


def job_answer(job: JSONDict | None, what: str) -> Response:
    """A background job's state (:mod:`resetlab.api.jobs`), or a 404 on its id when there is no such ``what``."""
    if job is None:
        return refusal(404, ["path", "job_id"], f"no such {what}", "not_found")
    return json_response(job)
